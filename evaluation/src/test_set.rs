//! Evaluation on a labelled test set (paper section 5): Table 1, Pnet's
//! accuracy at predicting the next step's events, and the greedy decisions
//! whose agreement with the evaluator's label Tables 2 and 3 measure.
//!
//! A test-set step holds s(t), the random action a(t) taken there, the events
//! e(t+1) it led to and the evaluator's label of s(t).

use crate::confusion::Confusion;
use crate::error::{EvalError, Result};
use crate::nets;
use hri_common::model::greedy::{greedy_action, GreedyMode};
use hri_common::model::{DualQnet, Pnet};
use hri_common::reward::round_prediction;
use hri_common::{Action, Events, State, Step, NUM_ACTIONS, NUM_EVENTS};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Table 1: how often Pnet's rounded prediction was right, for all three
/// events at once and for each (handshake, eye contact, smile), beside what
/// always predicting the test set's most common outcome would score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PnetAccuracy {
    pub transitions: usize,
    pub all: f64,
    pub per_event: [f64; NUM_EVENTS],
    /// Always predicting the most frequent event triple.
    pub majority_all: f64,
    /// Always predicting each event's more frequent value.
    pub majority_per_event: [f64; NUM_EVENTS],
    /// What Pnet predicts, beside what happened: a Pnet that has learned
    /// little predicts nearly the same probabilities for every state and action.
    pub spread: PredictionSpread,
}

/// Accuracy of the rounded predictions: all three events right, and each (handshake, eye contact, smile).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EventAccuracy {
    pub all: f64,
    pub events: [f64; NUM_EVENTS],
}

/// The accuracy on the test steps of one action, or of one label.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Breakdown {
    pub what: String,
    pub steps: usize,
    pub accuracy: EventAccuracy,
    /// The majority guess of the same steps: a part the Pnet does not read
    /// at all scores it (None in files written before it was kept).
    #[serde(default)]
    pub majority: Option<EventAccuracy>,
}

/// How Pnet's predictions are spread over the test transitions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PredictionSpread {
    /// Mean predicted probability of each event.
    pub mean: [f64; NUM_EVENTS],
    /// Standard deviation of each event's predicted probability over the transitions.
    pub sd: [f64; NUM_EVENTS],
    /// How often each event happened.
    pub rate: [f64; NUM_EVENTS],
    /// The rounded prediction (event triple) Pnet makes most often, and on what share of the transitions.
    pub top_rounded: [bool; NUM_EVENTS],
    pub top_rounded_share: f64,
}

impl PredictionSpread {
    /// `happened`: how many of the transitions each event followed.
    fn of(predicted: &[[f32; NUM_EVENTS]], happened: [usize; NUM_EVENTS]) -> PredictionSpread {
        let n = predicted.len() as f64;
        let mean: [f64; NUM_EVENTS] = std::array::from_fn(|j| predicted.iter().map(|p| p[j] as f64).sum::<f64>() / n);
        let sd = std::array::from_fn(|j| {
            (predicted.iter().map(|p| (p[j] as f64 - mean[j]).powi(2)).sum::<f64>() / n).sqrt()
        });
        let (top_rounded, count) = most_frequent(predicted.iter().map(|p| round_prediction(*p)));
        PredictionSpread {
            mean,
            sd,
            rate: happened.map(|k| k as f64 / n),
            top_rounded,
            top_rounded_share: count as f64 / n,
        }
    }
}

/// The most frequent event triple and its count; ties go to the smaller
/// triple, so the result does not depend on HashMap order.
fn most_frequent(triples: impl Iterator<Item = [bool; NUM_EVENTS]>) -> ([bool; NUM_EVENTS], usize) {
    let mut counts = std::collections::HashMap::new();
    for t in triples {
        *counts.entry(t).or_insert(0usize) += 1;
    }
    counts.into_iter().max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0))).unwrap_or_default()
}

/// Scores predictions against the events that followed.
pub fn score_predictions(predicted: &[[f32; NUM_EVENTS]], actual: &[Events]) -> Result<PnetAccuracy> {
    if predicted.len() != actual.len() || actual.is_empty() {
        return Err(EvalError::Config(format!(
            "Pnet accuracy needs one prediction per transition and at least one transition, got {} and {}",
            predicted.len(),
            actual.len()
        )));
    }
    let n = actual.len() as f64;
    let (mut all, mut per_event) = (0usize, [0usize; NUM_EVENTS]);
    for (p, e) in predicted.iter().zip(actual) {
        let (p, e) = (round_prediction(*p), e.to_bools());
        all += (p == e) as usize;
        for j in 0..NUM_EVENTS {
            per_event[j] += (p[j] == e[j]) as usize;
        }
    }
    let mut ones = [0usize; NUM_EVENTS];
    for e in actual {
        for (j, b) in e.to_bools().iter().enumerate() {
            ones[j] += *b as usize;
        }
    }
    let (_, majority_triple) = most_frequent(actual.iter().map(|e| e.to_bools()));
    Ok(PnetAccuracy {
        transitions: actual.len(),
        all: all as f64 / n,
        per_event: per_event.map(|k| k as f64 / n),
        majority_all: majority_triple as f64 / n,
        majority_per_event: ones.map(|k| k.max(actual.len() - k) as f64 / n),
        spread: PredictionSpread::of(predicted, ones),
    })
}

impl From<&PnetAccuracy> for EventAccuracy {
    fn from(a: &PnetAccuracy) -> EventAccuracy {
        EventAccuracy { all: a.all, events: a.per_event }
    }
}

/// The test set's accuracy over the steps `in_part` puts in each action's
/// part, one [`Breakdown`] per part that has steps.
pub fn breakdowns(
    outputs: &[[f32; NUM_EVENTS]],
    actual: &[Events],
    in_part: impl Fn(usize, Action) -> bool,
) -> Result<Vec<Breakdown>> {
    let mut out = Vec::new();
    for &a in &Action::ALL {
        let part: Vec<usize> = (0..actual.len()).filter(|&i| in_part(i, a)).collect();
        if part.is_empty() {
            continue;
        }
        let (predicted, happened): (Vec<_>, Vec<_>) = part.iter().map(|&i| (outputs[i], actual[i])).unzip();
        let scored = score_predictions(&predicted, &happened)?;
        let majority = EventAccuracy { all: scored.majority_all, events: scored.majority_per_event };
        out.push(Breakdown {
            what: a.short_name().to_string(),
            steps: part.len(),
            accuracy: (&scored).into(),
            majority: Some(majority),
        });
    }
    Ok(out)
}

/// Table 1 for `pnet` on `steps`.
pub fn pnet_accuracy(pnet: &Pnet, steps: &[Step]) -> Result<PnetAccuracy> {
    Ok(pnet_accuracy_by_part(pnet, steps)?.0)
}

/// A Pnet's accuracy on the test set's steps of each action taken and of
/// each evaluators' label, each beside that part's own majority guess: where
/// a Pnet reads the state and where it predicts what always happens there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PnetParts {
    pub by_action: Vec<Breakdown>,
    pub by_label: Vec<Breakdown>,
}

/// Table 1 for `pnet` on `steps`, and its [`PnetParts`] (by label only where the steps have labels).
pub fn pnet_accuracy_by_part(pnet: &Pnet, steps: &[Step]) -> Result<(PnetAccuracy, PnetParts)> {
    let states: Vec<&State> = steps.iter().map(|s| &s.state).collect();
    let actions: Vec<Action> = steps.iter().map(|s| s.action).collect();
    let predicted = nets::predictions(pnet, &states, &actions)?;
    let actual: Vec<Events> = steps.iter().map(|s| s.events).collect();
    let parts = PnetParts {
        by_action: breakdowns(&predicted, &actual, |i, a| actions[i] == a)?,
        by_label: breakdowns(&predicted, &actual, |i, a| steps[i].label == Some(a))?,
    };
    Ok((score_predictions(&predicted, &actual)?, parts))
}

/// The evaluator's label of every step, refusing a test set without labels.
pub fn labels(steps: &[Step]) -> Result<Vec<Action>> {
    steps
        .iter()
        .map(|s| {
            s.label.ok_or_else(|| {
                EvalError::Config(format!(
                    "test step {} of episode {} has no evaluator label: a test set must be recorded with labels (hri-sim test-set)",
                    s.index, s.episode
                ))
            })
        })
        .collect()
}

/// The greedy action of `qnet` in each state, for each of [`GreedyMode::ALL`]
/// (fused G-D, gray only, depth only). Ties are broken by a stream seeded with `seed`.
pub fn greedy_decisions(qnet: &DualQnet, steps: &[Step], seed: u64) -> Result<[Vec<Action>; 3]> {
    let states: Vec<&State> = steps.iter().map(|s| &s.state).collect();
    let q = nets::q_values(qnet, &states)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    Ok(GreedyMode::ALL.map(|mode| q.iter().map(|(g, d)| greedy_action(mode, *g, *d, &mut rng)).collect()))
}

/// The paper's Qnet_rand on the test set: a uniformly random action per state.
pub fn random_decisions(n: usize, seed: u64) -> Vec<Action> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| Action::from_index(rng.random_range(0..NUM_ACTIONS)).expect("index < 4")).collect()
}

/// The confusion matrix of decisions against labels.
pub fn confusion(labels: &[Action], chosen: &[Action]) -> Confusion {
    assert_eq!(labels.len(), chosen.len(), "one decision per label");
    let mut c = Confusion::default();
    for (l, a) in labels.iter().zip(chosen) {
        c.add(*l, *a);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(h: bool, e: bool, s: bool) -> Events {
        Events { handshake: h, eye_contact: e, smile: s }
    }

    #[test]
    fn pnet_accuracy_counts_rounded_predictions_by_hand() {
        // Four transitions; predictions rounded at 0.5.
        let predicted = [[0.1, 0.9, 0.2], [0.6, 0.4, 0.5], [0.0, 0.0, 0.0], [0.49, 0.51, 0.9]];
        let actual = [ev(false, true, false), ev(true, false, false), ev(false, true, true), ev(false, true, true)];
        let a = score_predictions(&predicted, &actual).unwrap();
        // All right: #1 and #4. Handshake right in all 4; eye contact in 1, 2, 4; smile in 1, 4.
        assert_eq!(a.all, 0.5);
        assert_eq!(a.per_event, [1.0, 0.75, 0.5]);
        // Most frequent triple: (0,1,1) twice. Majorities: handshake 3 of 4 false, eye 3 of 4 true, smile 2/2.
        assert_eq!(a.majority_all, 0.5);
        assert_eq!(a.majority_per_event, [0.75, 0.75, 0.5]);
        assert_eq!(a.transitions, 4);
        let s = &a.spread;
        // Handshake predictions 0.1, 0.6, 0.0, 0.49: mean 0.2975.
        assert!((s.mean[0] - 0.2975).abs() < 1e-6, "{:?}", s.mean);
        assert_eq!(s.rate, [0.25, 0.75, 0.5]);
        // Rounded: (0,1,0), (1,0,1), (0,0,0), (0,1,1): all once, so the smallest triple wins the tie.
        assert_eq!((s.top_rounded, s.top_rounded_share), ([false, false, false], 0.25));
    }

    #[test]
    fn breakdowns_score_each_part_beside_its_own_majority_and_skip_empty_parts() {
        // Steps 0-2 took W, step 3 took HS; no step took LTH or H.
        let predicted = [[0.1, 0.9, 0.2], [0.1, 0.1, 0.1], [0.0, 0.0, 0.0], [0.9, 0.9, 0.9]];
        let actual = [ev(false, true, false), ev(false, true, false), ev(false, false, false), ev(true, true, true)];
        let actions = [Action::Wait, Action::Wait, Action::Wait, Action::Handshake];
        let parts = breakdowns(&predicted, &actual, |i, a| actions[i] == a).unwrap();
        let names: Vec<&str> = parts.iter().map(|b| b.what.as_str()).collect();
        assert_eq!(names, ["W", "HS"]);
        // W: steps 0 and 2 right (2 of 3); eye contact happened in 2 of 3, so
        // its majority guess (eye contact alone) is right in 2 of 3 too.
        assert_eq!(parts[0].steps, 3);
        assert!((parts[0].accuracy.all - 2.0 / 3.0).abs() < 1e-12);
        assert!((parts[0].majority.unwrap().all - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(parts[0].accuracy.events[0], 1.0);
        assert_eq!((parts[1].steps, parts[1].accuracy.all), (1, 1.0));
    }

    #[test]
    fn a_constant_pnet_has_no_spread_and_one_rounded_prediction() {
        let predicted = [[0.15, 0.48, 0.45]; 5];
        let actual = [
            ev(false, true, false),
            ev(false, false, false),
            ev(true, true, true),
            ev(false, false, true),
            ev(false, true, false),
        ];
        let s = score_predictions(&predicted, &actual).unwrap().spread;
        assert!(s.sd.iter().all(|&v| v < 1e-6), "{:?}", s.sd);
        assert!((s.mean[1] - 0.48).abs() < 1e-6);
        assert_eq!((s.top_rounded, s.top_rounded_share), ([false, false, false], 1.0));
        // Smile happened in transitions 3 and 4.
        assert_eq!(s.rate, [0.2, 0.6, 0.4]);
    }

    #[test]
    fn mismatched_or_empty_inputs_are_refused() {
        assert!(score_predictions(&[], &[]).is_err());
        assert!(score_predictions(&[[0.0; 3]], &[]).is_err());
    }

    #[test]
    fn random_decisions_are_seeded_and_cover_every_action() {
        let a = random_decisions(400, 3);
        assert_eq!(a, random_decisions(400, 3));
        assert_ne!(a, random_decisions(400, 4));
        for act in Action::ALL {
            let k = a.iter().filter(|&&x| x == act).count();
            assert!((60..140).contains(&k), "{act}: {k} of 400");
        }
    }

    #[test]
    fn unlabelled_steps_are_refused_by_name() {
        let step = Step {
            episode: 2,
            index: 7,
            state: State::blank(100),
            action: Action::Wait,
            events: Events::default(),
            terminal: false,
            label: None,
        };
        let err = labels(&[step]).unwrap_err().to_string();
        assert!(err.contains("test step 7 of episode 2 has no evaluator label"), "{err}");
    }
}
