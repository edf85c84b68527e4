//! A recorded dataset played back as if live ("replay-fed"): it yields the
//! recorded states, and answers each action with the recorded action and
//! events, ignoring the policy's choice but keeping it, so a policy can be
//! compared with what was done.

use super::{EnvError, Environment, Observation, Outcome};
use hri_common::dataset::DatasetReader;
use hri_common::{Action, Step};

pub struct DatasetPlayback {
    reader: DatasetReader,
    /// Index of the step whose state was observed last.
    current: Option<(usize, Step)>,
    next_index: usize,
    /// (dataset row, the policy's choice, the recorded action), in order.
    choices: Vec<(usize, Action, Action)>,
    /// Start again from the first row when the recording ends.
    looping: bool,
}

impl DatasetPlayback {
    pub fn new(reader: DatasetReader) -> DatasetPlayback {
        DatasetPlayback { reader, current: None, next_index: 0, choices: Vec::new(), looping: false }
    }

    /// Plays the recording again and again (a replay-fed robot that keeps going).
    pub fn looping(mut self) -> DatasetPlayback {
        self.looping = true;
        self
    }

    /// Every choice the policy made so far: (row, chosen, recorded).
    pub fn choices(&self) -> &[(usize, Action, Action)] {
        &self.choices
    }

    fn load(&mut self) -> Result<Observation, EnvError> {
        if self.next_index >= self.reader.len() {
            if !self.looping || self.reader.is_empty() {
                return Err(EnvError::Exhausted);
            }
            self.next_index = 0;
        }
        let i = self.next_index;
        let step = self.reader.read_step(i)?;
        self.next_index += 1;
        let obs = Observation { state: step.state.clone(), label: step.label };
        self.current = Some((i, step));
        Ok(obs)
    }
}

impl Environment for DatasetPlayback {
    fn frame_size(&self) -> usize {
        self.reader.manifest().frame_size
    }

    /// Starts at the next recorded step; a recording that stopped mid-episode
    /// continues from where the last episode was left.
    fn reset(&mut self) -> Result<Observation, EnvError> {
        self.load()
    }

    fn step(&mut self, chosen: Action) -> Result<Outcome, EnvError> {
        let (row, step) = self.current.take().ok_or_else(|| EnvError::Protocol("step before reset".into()))?;
        self.choices.push((row, chosen, step.action));
        // The recording's next row continues the episode unless this step was terminal
        // or the recording ends (then the episode ends here too).
        let continues = !step.terminal
            && self.next_index < self.reader.len()
            && self.reader.row(self.next_index).episode == step.episode;
        let next = if continues { Some(self.load()?) } else { None };
        Ok(Outcome { executed: step.action, events: step.events, terminal: next.is_none(), next })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::toy::ToyEnvironment;
    use crate::policy::RandomPolicy;
    use crate::record::collect;
    use crate::toy_scene::ToyScene;
    use hri_common::dataset::DatasetWriter;

    #[test]
    fn plays_back_the_recorded_steps_and_keeps_the_policys_choices() {
        let dir = tempfile::tempdir().unwrap();
        let mut toy = ToyEnvironment::new(ToyScene::new(100, 3), 3);
        let (steps, _) = collect(&mut toy, &mut RandomPolicy::new(3), 5).unwrap();
        let mut w = DatasetWriter::create(dir.path(), 100, "playback test").unwrap();
        for s in &steps {
            w.write_step(s).unwrap();
        }
        w.finish().unwrap();
        let mut env = DatasetPlayback::new(DatasetReader::open(dir.path()).unwrap());
        assert_eq!(env.frame_size(), 100);

        let mut seen = Vec::new();
        let mut obs = env.reset().unwrap();
        loop {
            let out = env.step(Action::Wait).unwrap();
            seen.push((obs.state.clone(), out.executed, out.events, out.terminal));
            match out.next {
                Some(next) => obs = next,
                None => match env.reset() {
                    Ok(o) => obs = o,
                    Err(EnvError::Exhausted) => break,
                    Err(e) => panic!("{e}"),
                },
            }
        }
        assert_eq!(seen.len(), 5);
        for (s, (state, action, events, terminal)) in steps.iter().zip(&seen) {
            assert_eq!((&s.state, s.action, s.events, s.terminal), (state, *action, *events, *terminal));
        }
        assert_eq!(env.choices().len(), 5);
        assert!(env.choices().iter().all(|(_, chosen, _)| *chosen == Action::Wait));
        assert!(matches!(env.step(Action::Wait), Err(EnvError::Protocol(_))));
    }
}
