//! Recording: run an environment with a policy and write every step to a dataset folder.

use crate::env::{EnvError, Environment};
use crate::policy::{Choice, Policy};
use hri_common::dataset::{DatasetError, DatasetWriter};
use hri_common::model::ModelError;
use hri_common::{Action, Step, NUM_ACTIONS};

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    #[error("policy failed: {0}")]
    Policy(#[from] ModelError),
    /// The sink asked to stop (a shutdown signal): not a failure.
    #[error("stopped")]
    Stopped,
    #[error("{0}")]
    Sink(String),
}

/// What a recording wrote.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecordSummary {
    pub steps: usize,
    pub episodes: usize,
    /// Executed actions, W..HS.
    pub actions: [usize; NUM_ACTIONS],
    /// How often each event occurred: handshake, eye contact, smile.
    pub events: [usize; 3],
    /// The same, by the action executed before it (W..HS).
    pub events_after: [[usize; 3]; NUM_ACTIONS],
    /// The evaluator's labels of the recorded states, W..HS (where the environment labels).
    pub labels: [usize; NUM_ACTIONS],
    /// True when the environment ran out (playback) before `steps`.
    pub exhausted: bool,
    /// True when the sink asked to stop (a shutdown) before `steps`.
    pub stopped: bool,
}

/// Runs `policy` in `env` for up to `steps` steps, writing each to `writer`.
pub fn record(
    env: &mut dyn Environment,
    policy: &mut dyn Policy,
    steps: usize,
    writer: &mut DatasetWriter,
) -> Result<RecordSummary, RecordError> {
    run_policy(env, policy, steps, &mut |step, _| Ok(writer.write_step(&step)?))
}

/// Runs `policy` in `env` for up to `steps` steps and returns the steps.
pub fn collect(
    env: &mut dyn Environment,
    policy: &mut dyn Policy,
    steps: usize,
) -> Result<(Vec<Step>, RecordSummary), RecordError> {
    let mut out = Vec::with_capacity(steps);
    let summary = run_policy(env, policy, steps, &mut |step, _| {
        out.push(step);
        Ok(())
    })?;
    Ok((out, summary))
}

/// The interaction loop: runs `policy` in `env` for up to `steps` steps and
/// hands each step, with the policy's choice, to `sink`. Episodes are numbered from 0 in the order they
/// start; the last step handed over always ends its episode, so a recording
/// never holds a step whose successor is missing.
pub fn run_policy(
    env: &mut dyn Environment,
    policy: &mut dyn Policy,
    steps: usize,
    sink: &mut dyn FnMut(Step, Choice) -> Result<(), RecordError>,
) -> Result<RecordSummary, RecordError> {
    let mut summary = RecordSummary::default();
    if steps == 0 {
        return Ok(summary);
    }
    let mut obs = match env.reset() {
        Ok(o) => o,
        Err(EnvError::Exhausted) => return Ok(RecordSummary { exhausted: true, ..summary }),
        Err(EnvError::Stopped) => return Ok(RecordSummary { stopped: true, ..summary }),
        Err(e) => return Err(e.into()),
    };
    let (mut episode, mut index) = (0u32, 0u32);
    summary.episodes = 1;
    while summary.steps < steps {
        let choice = policy.choose(&obs.state)?;
        env.choose(&choice);
        let out = match env.step(choice.action) {
            Ok(out) => out,
            Err(EnvError::Stopped) => {
                summary.stopped = true;
                break;
            }
            Err(e) => return Err(e.into()),
        };
        let last = summary.steps + 1 == steps;
        let terminal = out.terminal || last;
        let handed = sink(
            Step {
                episode,
                index,
                state: obs.state,
                action: out.executed,
                events: out.events,
                terminal,
                label: obs.label,
            },
            choice,
        );
        match handed {
            Ok(()) => {}
            Err(RecordError::Stopped) => {
                summary.stopped = true;
                break;
            }
            Err(e) => return Err(e),
        }
        if let Some(label) = obs.label {
            summary.labels[label.index()] += 1;
        }
        summary.steps += 1;
        summary.actions[out.executed.index()] += 1;
        for (j, e) in out.events.to_bools().iter().enumerate() {
            summary.events[j] += *e as usize;
            summary.events_after[out.executed.index()][j] += *e as usize;
        }
        if last {
            break;
        }
        obs = match out.next {
            Some(next) => {
                index += 1;
                next
            }
            None => match env.reset() {
                Ok(o) => {
                    episode += 1;
                    index = 0;
                    summary.episodes += 1;
                    o
                }
                Err(EnvError::Exhausted) => {
                    summary.exhausted = true;
                    break;
                }
                Err(EnvError::Stopped) => {
                    summary.stopped = true;
                    break;
                }
                Err(e) => return Err(e.into()),
            },
        };
    }
    Ok(summary)
}

/// What a recording holds, as lines for a person: action and label shares,
/// and how often each event followed each action.
pub fn summary_lines(s: &RecordSummary) -> Vec<String> {
    let pct = |k: usize, of: usize| format!("{:.0}%", 100.0 * k as f64 / of.max(1) as f64);
    let shares = |what: &str, counts: &[usize; NUM_ACTIONS]| {
        let parts: Vec<String> =
            Action::ALL.iter().map(|a| format!("{a} {}", pct(counts[a.index()], s.steps))).collect();
        format!("{what}: {}", parts.join(", "))
    };
    let mut lines = vec![shares("actions", &s.actions)];
    if s.labels.iter().sum::<usize>() > 0 {
        lines.push(shares("evaluator labels", &s.labels));
    }
    lines.push(format!("events: handshake {}, eye contact {}, smile {}", s.events[0], s.events[1], s.events[2]));
    for a in Action::ALL {
        let (n, e) = (s.actions[a.index()], s.events_after[a.index()]);
        lines.push(format!(
            "  after {:<3} ({n:>4} steps): handshake {}, eye contact {}, smile {}",
            a.short_name(),
            pct(e[0], n),
            pct(e[1], n),
            pct(e[2], n)
        ));
    }
    lines
}

/// The share of each action in a summary, for printing.
pub fn action_shares(s: &RecordSummary) -> Vec<(Action, f64)> {
    Action::ALL.iter().map(|&a| (a, s.actions[a.index()] as f64 / s.steps.max(1) as f64)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::playback::DatasetPlayback;
    use crate::env::toy::ToyEnvironment;
    use crate::policy::RandomPolicy;
    use crate::toy_scene::ToyScene;
    use hri_common::dataset::DatasetReader;

    #[test]
    fn records_episodes_that_end_terminal_and_plays_them_back_identically() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        let mut env = ToyEnvironment::new(ToyScene::new(100, 1), 4);
        let mut w = DatasetWriter::create(&a, 100, "t").unwrap();
        let s = record(&mut env, &mut RandomPolicy::new(2), 10, &mut w).unwrap();
        w.finish().unwrap();
        assert_eq!((s.steps, s.episodes, s.exhausted), (10, 3, false));
        assert_eq!(s.actions.iter().sum::<usize>(), 10);
        let original = DatasetReader::open(&a).unwrap().read_all().unwrap();
        let terminal: Vec<bool> = original.iter().map(|s| s.terminal).collect();
        assert_eq!(terminal, [false, false, false, true, false, false, false, true, false, true]);

        // Playing the recording back with another policy re-records the same steps.
        let mut playback = DatasetPlayback::new(DatasetReader::open(&a).unwrap());
        let mut w = DatasetWriter::create(&b, 100, "t").unwrap();
        let s2 = record(&mut playback, &mut RandomPolicy::new(99), 100, &mut w).unwrap();
        w.finish().unwrap();
        assert_eq!((s2.steps, s2.episodes, s2.exhausted), (10, 3, true));
        assert_eq!(DatasetReader::open(&b).unwrap().read_all().unwrap(), original);
    }
}
