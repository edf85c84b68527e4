//! How predictable the next step is: the best accuracy any predictor of the
//! events could reach from the hidden state and the action, the majority
//! guess beside it, and how often some action's outcome is certain.

use super::forks::{event_probabilities, ActionForks, StateForks, OUTCOMES};
use hri_common::{Action, NUM_ACTIONS, NUM_EVENTS};
use serde::{Deserialize, Serialize};

/// "Predictable with confidence": each event's probability below this or at
/// least 1 minus it (the one-decimal rounding's edges, 0.05 and 0.95).
pub const CONFIDENT: f32 = 0.05;

/// Accuracies over a run's states, each action counted once per state (the
/// expectation under the random policy, which picks each with 1/4).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Accuracy {
    /// All three events right.
    pub all: f64,
    /// Handshake, eye contact, smile.
    pub events: [f64; NUM_EVENTS],
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Predictability {
    /// The best possible predictor: it knows the hidden state and predicts
    /// the most likely outcome. Cross-fitted (the likely outcome from one
    /// half of the forks, scored on the other), so it is an accuracy a
    /// predictor can reach, not an overestimate.
    pub best: Accuracy,
    /// Always the same guess: the most frequent outcome over the run.
    pub majority: Accuracy,
    /// A predictor that knows only the evaluator's label of the state and the
    /// action: the most likely outcome of each (label, action) over the run.
    /// The label is read from what the frames show (`sim::evaluator`), so this
    /// is a ceiling of what is observable, coarse as the four labels are: a
    /// Pnet that reads the label off the frames reaches it, and one that
    /// reads more can pass it. Cross-fitted as `best`. Over several places,
    /// take it per place and weigh the places ([`weighted_by_states`]): the background
    /// shows which place it is. (Zero in figures written before it was measured.)
    #[serde(default)]
    pub label_and_action: Accuracy,
    /// States in which some action's every event is below 0.05 or at least 0.95.
    pub confident_states: f64,
}

impl Predictability {
    pub fn of(states: &[StateForks]) -> Predictability {
        let (mut best, mut pooled, mut confident) = (Accuracy::default(), [0u64; OUTCOMES], 0usize);
        for s in states {
            for f in &s.by_action {
                let a = best_accuracy(f);
                best.all += a.all;
                for j in 0..NUM_EVENTS {
                    best.events[j] += a.events[j];
                }
                for (c, n) in f.counts().iter().enumerate() {
                    pooled[c] += *n as u64;
                }
            }
            confident += s.by_action.iter().any(|f| is_confident(f.event_probabilities())) as usize;
        }
        let n = (states.len() * NUM_ACTIONS).max(1) as f64;
        best.all /= n;
        best.events = best.events.map(|e| e / n);
        let total = pooled.iter().sum::<u64>().max(1) as f64;
        let rates = event_probabilities(&pooled.map(|c| c as u32));
        let majority = Accuracy {
            all: *pooled.iter().max().unwrap_or(&0) as f64 / total,
            events: rates.map(|r| (r as f64).max(1.0 - r as f64)),
        };
        Predictability {
            best,
            majority,
            label_and_action: label_and_action_accuracy(states),
            confident_states: confident as f64 / states.len().max(1) as f64,
        }
    }
}

/// The best possible and the label-and-action accuracy over the states the
/// evaluators gave one label: where in a place the frames' figures fall short.
/// Both pool per (label, action) or per state, so these are the pooled
/// figures restricted to the label's states.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LabelPredictability {
    pub label: Action,
    pub states: usize,
    pub best: Accuracy,
    pub label_and_action: Accuracy,
}

impl LabelPredictability {
    /// One per label the states have, in the order W, LTH, H, HS.
    pub fn of(states: &[StateForks]) -> Vec<LabelPredictability> {
        Action::ALL
            .iter()
            .filter_map(|&label| {
                let part: Vec<StateForks> = states.iter().filter(|s| s.label == Some(label)).cloned().collect();
                (!part.is_empty()).then(|| {
                    let p = Predictability::of(&part);
                    LabelPredictability {
                        label,
                        states: part.len(),
                        best: p.best,
                        label_and_action: p.label_and_action,
                    }
                })
            })
            .collect()
    }
}

/// The mean of figures over parts of a run, each `(states, figure)` weighted
/// by its states: [`Predictability::label_and_action`] over several places
/// (one predictor per place), or one label's figures pooled over places.
pub fn weighted_by_states(parts: &[(usize, Accuracy)]) -> Accuracy {
    let n = parts.iter().map(|(k, _)| *k).sum::<usize>().max(1) as f64;
    let mut out = Accuracy::default();
    for (k, a) in parts {
        let w = *k as f64 / n;
        out.all += w * a.all;
        for j in 0..NUM_EVENTS {
            out.events[j] += w * a.events[j];
        }
    }
    out
}

/// See [`Predictability::label_and_action`]: the outcomes pooled per (label,
/// action) from one half of every state's forks, scored on the other half.
fn label_and_action_accuracy(states: &[StateForks]) -> Accuracy {
    let group = |s: &StateForks, a: usize| s.label.map_or(0, |l| 1 + l.index()) * NUM_ACTIONS + a;
    let groups = (1 + NUM_ACTIONS) * NUM_ACTIONS;
    let mut acc = Accuracy::default();
    for h in 0..2 {
        let mut pooled = vec![[0u32; OUTCOMES]; groups];
        for s in states {
            for (a, f) in s.by_action.iter().enumerate() {
                for (sum, n) in pooled[group(s, a)].iter_mut().zip(&f.halves[h]) {
                    *sum += n;
                }
            }
        }
        for s in states {
            for (a, f) in s.by_action.iter().enumerate() {
                let (train, test) = (&pooled[group(s, a)], &f.halves[1 - h]);
                let scored = score_half(train, test);
                acc.all += scored.all / 2.0;
                for j in 0..NUM_EVENTS {
                    acc.events[j] += scored.events[j] / 2.0;
                }
            }
        }
    }
    let n = (states.len() * NUM_ACTIONS).max(1) as f64;
    Accuracy { all: acc.all / n, events: acc.events.map(|e| e / n) }
}

/// The accuracy on the outcomes `test` of predicting the most likely joint
/// outcome of `train` (ties: the lowest code, "nothing" first) and each event
/// where `train` has it at least half the time.
fn score_half(train: &[u32; OUTCOMES], test: &[u32; OUTCOMES]) -> Accuracy {
    let n = test.iter().sum::<u32>().max(1) as f64;
    let mode = (0..OUTCOMES).max_by_key(|&c| (train[c], std::cmp::Reverse(c))).unwrap_or(0);
    let p = event_probabilities(train);
    Accuracy {
        all: test[mode] as f64 / n,
        events: std::array::from_fn(|j| {
            let predicted = p[j] >= 0.5;
            (0..OUTCOMES).filter(|c| (c >> j & 1 == 1) == predicted).map(|c| test[c]).sum::<u32>() as f64 / n
        }),
    }
}

/// Whether every event of `p` is certain within [`CONFIDENT`].
pub fn is_confident(p: [f32; NUM_EVENTS]) -> bool {
    p.iter().all(|&q| q < CONFIDENT || q >= 1.0 - CONFIDENT)
}

/// The best predictor's accuracy on one action's forks, cross-fitted: the mode
/// of each half scored on the other half, averaged.
pub fn best_accuracy(f: &ActionForks) -> Accuracy {
    let mut acc = Accuracy::default();
    for h in 0..2 {
        let scored = score_half(&f.halves[h], &f.halves[1 - h]);
        acc.all += scored.all / 2.0;
        for j in 0..NUM_EVENTS {
            acc.events[j] += scored.events[j] / 2.0;
        }
    }
    acc
}

/// Whether the events are informative: in states the evaluator labels LTH, H
/// or HS, how often eye contact follows that action and how often it follows
/// W (mean probabilities over those states).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EyeContactAfterLabel {
    pub states: usize,
    pub after_label: f64,
    pub after_wait: f64,
}

impl EyeContactAfterLabel {
    pub fn of(states: &[StateForks]) -> EyeContactAfterLabel {
        let (mut n, mut label, mut wait) = (0, 0.0, 0.0);
        for s in states {
            let Some(l) = s.label.filter(|l| *l != Action::Wait) else { continue };
            n += 1;
            label += s.of(l).event_probabilities()[1] as f64;
            wait += s.of(Action::Wait).event_probabilities()[1] as f64;
        }
        let d = n.max(1) as f64;
        EyeContactAfterLabel { states: n, after_label: label / d, after_wait: wait / d }
    }

    /// after_label / after_wait (infinite when eye contact never follows W).
    pub fn ratio(&self) -> f64 {
        self.after_label / self.after_wait
    }
}
