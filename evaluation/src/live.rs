//! Live evaluation (paper 5.2, Figure 5 and the handshake ratio of Table 2):
//! a policy acts in the simulated place, and every step is scored the way the
//! paper counts reward: the reference Pnet predicts e(t+1) from s(t) and a(t),
//! and the neutral table (Table 4) turns the number of events predicted right
//! (under the profile's rounding) into a reward. The same Pnet scores every policy, so the totals compare
//! the policies, not the Pnets.

use crate::error::Result;
use crate::nets;
use hri_common::model::Pnet;
use hri_common::reward::{RewardTable, Rounding};
use hri_common::{Action, Events, NUM_ACTIONS, NUM_EVENTS};
use hri_sim::place::{SceneConfig, SimEnvironment};
use hri_sim::policy::Policy;
use hri_sim::record::{run_policy, RecordError};
use serde::{Deserialize, Serialize};

/// What a policy did in one scene.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LiveTally {
    pub scene: String,
    pub steps: u64,
    /// The sum of the per-step rewards.
    pub total_reward: f64,
    /// Steps by #C, the number of events the reference Pnet predicted right (0..=3).
    pub by_correct: [u64; NUM_EVENTS + 1],
    /// Executed actions, W..HS.
    pub actions: [u64; NUM_ACTIONS],
    /// Handshake, eye contact and smile after each step.
    pub events: [u64; NUM_EVENTS],
    pub handshakes_attempted: u64,
    pub handshakes_successful: u64,
}

impl LiveTally {
    /// Adds one step: the executed action, what followed, and the reference
    /// Pnet's prediction of it.
    pub fn add(
        &mut self,
        table: &RewardTable,
        rounding: Rounding,
        action: Action,
        events: Events,
        predicted: [f32; NUM_EVENTS],
    ) {
        self.steps += 1;
        let correct = rounding.correct(predicted, events);
        self.by_correct[correct] += 1;
        self.total_reward += table.by_correct[correct] as f64;
        self.actions[action.index()] += 1;
        for (j, e) in events.to_bools().iter().enumerate() {
            self.events[j] += *e as u64;
        }
        if action == Action::Handshake {
            self.handshakes_attempted += 1;
            self.handshakes_successful += events.handshake as u64;
        }
    }

    /// Successful / attempted handshakes; `None` when none was attempted.
    pub fn handshake_ratio(&self) -> Option<f64> {
        (self.handshakes_attempted > 0).then(|| self.handshakes_successful as f64 / self.handshakes_attempted as f64)
    }

    /// The share of each executed action, W..HS.
    pub fn action_shares(&self) -> [f64; NUM_ACTIONS] {
        self.actions.map(|k| k as f64 / self.steps.max(1) as f64)
    }

    /// Several scenes' tallies as one (scene names joined by "+").
    pub fn sum(parts: &[LiveTally]) -> LiveTally {
        let mut t = LiveTally {
            scene: parts.iter().map(|p| p.scene.as_str()).collect::<Vec<_>>().join("+"),
            ..Default::default()
        };
        for p in parts {
            t.steps += p.steps;
            t.total_reward += p.total_reward;
            t.handshakes_attempted += p.handshakes_attempted;
            t.handshakes_successful += p.handshakes_successful;
            for i in 0..=NUM_EVENTS {
                t.by_correct[i] += p.by_correct[i];
            }
            for i in 0..NUM_ACTIONS {
                t.actions[i] += p.actions[i];
            }
            for i in 0..NUM_EVENTS {
                t.events[i] += p.events[i];
            }
        }
        t
    }
}

/// Runs `policy` for `steps` steps in `scene` (seeded with `seed`, so every
/// policy meets the same arrivals) and scores each step with `pnet`, `table` and `rounding`.
pub fn live_evaluation(
    policy: &mut dyn Policy,
    scene: &SceneConfig,
    frame_size: usize,
    steps: usize,
    seed: u64,
    pnet: &Pnet,
    table: &RewardTable,
    rounding: Rounding,
) -> Result<LiveTally> {
    let mut env = SimEnvironment::new(scene.clone(), frame_size, seed);
    let mut tally = LiveTally { scene: scene.name.clone(), ..Default::default() };
    run_policy(&mut env, policy, steps, &mut |step, _choice| {
        let predicted = nets::predictions(pnet, &[&step.state], &[step.action])
            .map_err(|e| RecordError::Sink(format!("scoring with the reference Pnet: {e}")))?;
        tally.add(table, rounding, step.action, step.events, predicted[0]);
        Ok(())
    })?;
    Ok(tally)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tally_counts_reward_handshakes_and_actions_by_hand() {
        let t = RewardTable::NEUTRAL;
        let h = Rounding::Half;
        let mut tally = LiveTally::default();
        let hs = Events { handshake: true, eye_contact: true, smile: false };
        let none = Events::default();
        // HS that worked, predicted all right: +1.
        tally.add(&t, h, Action::Handshake, hs, [0.9, 0.8, 0.1]);
        // HS that failed, Pnet predicted a handshake and eye contact: #C = 1 (smile) -> 0.
        tally.add(&t, h, Action::Handshake, none, [0.9, 0.8, 0.1]);
        // W, nothing happened, Pnet predicted eye contact, handshake and smile: #C = 0 -> -0.1.
        tally.add(&t, h, Action::Wait, none, [0.7, 0.7, 0.7]);
        assert_eq!(tally.steps, 3);
        // The table holds f32: -0.1 is -0.1 only to f32 precision.
        assert!((tally.total_reward - 0.9).abs() < 1e-6, "{}", tally.total_reward);
        assert_eq!(tally.by_correct, [1, 1, 0, 1]);
        assert_eq!(tally.actions, [1, 0, 0, 2]);
        assert_eq!(tally.events, [1, 1, 0]);
        assert_eq!(tally.handshake_ratio(), Some(0.5));
        assert_eq!(LiveTally::default().handshake_ratio(), None);

        let both = LiveTally::sum(&[tally.clone(), tally]);
        assert_eq!((both.steps, both.handshakes_attempted, both.handshakes_successful), (6, 4, 2));
        assert!((both.total_reward - 1.8).abs() < 1e-6);
        assert_eq!(both.action_shares(), [2.0 / 6.0, 0.0, 0.0, 4.0 / 6.0]);

        // One-decimal rounding counts only confident predictions: the first
        // step's 0.9 and 0.8 are no longer right (#C = 1: the smile's 0.1 is
        // not below 0.05 either, so #C = 0 -> -0.1); 0.97 / 0.96 / 0.01 is.
        let mut strict = LiveTally::default();
        strict.add(&t, Rounding::OneDecimal, Action::Handshake, hs, [0.9, 0.8, 0.1]);
        strict.add(&t, Rounding::OneDecimal, Action::Handshake, hs, [0.97, 0.96, 0.01]);
        assert_eq!(strict.by_correct, [1, 0, 0, 1]);
        assert!((strict.total_reward - 0.9).abs() < 1e-6, "{}", strict.total_reward);
    }
}
