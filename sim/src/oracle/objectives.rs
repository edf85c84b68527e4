//! What each action is worth under a reward, with a perfect predictor: the
//! expected reward of every action in every state, and the policy that takes
//! the best one. For the intrinsic reward the predictor is the oracle's own
//! (each event's probability, cross-fitted as in [`super::ceilings`]); the
//! direct reward needs none.
//!
//! The policy is myopic: it maximises one step's expected reward. Qnet
//! maximises a discounted return (γ = 0.9), so where an action changes the
//! states that follow, its best policy can differ from this one.

use super::forks::{outcome_events, ActionForks, StateForks, OUTCOMES};
use hri_common::confusion::Confusion;
use hri_common::reward::{direct_reward, RewardMode};
use hri_common::{Action, NUM_ACTIONS};
use serde::{Deserialize, Serialize};

/// The expected reward of `a`'s forks under `reward`.
pub fn expected_reward(reward: &RewardMode, a: Action, f: &ActionForks) -> f64 {
    match reward {
        RewardMode::Direct => {
            let counts = f.counts();
            let n = counts.iter().sum::<u32>().max(1) as f64;
            (0..OUTCOMES).map(|c| counts[c] as f64 * direct_reward(a, outcome_events(c)) as f64).sum::<f64>() / n
        }
        RewardMode::Intrinsic { table, rounding } => {
            let mut sum = 0.0;
            for h in 0..2 {
                let p = f.event_probabilities_in(h);
                let test = &f.halves[1 - h];
                let n = test.iter().sum::<u32>().max(1) as f64;
                let r: f64 =
                    (0..OUTCOMES).map(|c| test[c] as f64 * table.reward(p, outcome_events(c), *rounding) as f64).sum();
                sum += r / n / 2.0;
            }
            sum
        }
    }
}

/// The best action of a state under `reward`, with each action's expected
/// reward. Ties go to the lower action (W first): doing nothing when nothing
/// is to be gained.
pub fn best_action(reward: &RewardMode, s: &StateForks) -> (Action, [f64; NUM_ACTIONS]) {
    let values: [f64; NUM_ACTIONS] = std::array::from_fn(|i| {
        let a = Action::ALL[i];
        expected_reward(reward, a, s.of(a))
    });
    let mut best = 0;
    for i in 1..NUM_ACTIONS {
        if values[i] > values[best] + 1e-12 {
            best = i;
        }
    }
    (Action::ALL[best], values)
}

/// The oracle policy of one objective over a run's states.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectivePolicy {
    /// The objective's name, e.g. `neutral, one-decimal` or `direct`.
    pub name: String,
    pub reward: RewardMode,
    /// Mean over states of each action's expected reward, W..HS.
    pub mean_value: [f64; NUM_ACTIONS],
    /// The best action's expected reward, averaged over states.
    pub mean_best: f64,
    /// The share of states in which each action is the best, W..HS.
    pub shares: [f64; NUM_ACTIONS],
    /// Its choices against the evaluator's labels (where the states have them).
    pub confusion: Confusion,
    /// Expected successful / attempted handshakes when it picks HS; `None` if never.
    pub handshake_ratio: Option<f64>,
    /// Its action in each state, in the run's order.
    pub actions: Vec<Action>,
}

impl ObjectivePolicy {
    pub fn of(name: &str, reward: RewardMode, states: &[StateForks]) -> ObjectivePolicy {
        let mut p = ObjectivePolicy {
            name: name.to_string(),
            reward,
            mean_value: [0.0; NUM_ACTIONS],
            mean_best: 0.0,
            shares: [0.0; NUM_ACTIONS],
            confusion: Confusion::default(),
            handshake_ratio: None,
            actions: Vec::with_capacity(states.len()),
        };
        let (mut hs_tries, mut hs_expected) = (0usize, 0.0);
        for s in states {
            let (best, values) = best_action(&reward, s);
            for i in 0..NUM_ACTIONS {
                p.mean_value[i] += values[i];
            }
            p.mean_best += values[best.index()];
            p.shares[best.index()] += 1.0;
            if let Some(label) = s.label {
                p.confusion.add(label, best);
            }
            if best == Action::Handshake {
                hs_tries += 1;
                hs_expected += s.of(Action::Handshake).event_probabilities()[0] as f64;
            }
            p.actions.push(best);
        }
        let n = states.len().max(1) as f64;
        p.mean_value = p.mean_value.map(|v| v / n);
        p.mean_best /= n;
        p.shares = p.shares.map(|v| v / n);
        p.handshake_ratio = (hs_tries > 0).then(|| hs_expected / hs_tries as f64);
        p
    }

    /// Micro-averaged F1 against the labels (the paper's "overall"); `None` without labels.
    pub fn f1_micro(&self) -> Option<f64> {
        self.confusion.micro().f1()
    }

    pub fn f1_macro(&self) -> Option<f64> {
        self.confusion.macro_average(|o| o.f1())
    }
}

/// The share of `chosen` that agrees with `oracle`, state by state.
pub fn agreement(chosen: &[Action], oracle: &[Action]) -> Option<f64> {
    let n = chosen.len().min(oracle.len());
    (n > 0).then(|| chosen.iter().zip(oracle).filter(|(a, b)| a == b).count() as f64 / n as f64)
}
