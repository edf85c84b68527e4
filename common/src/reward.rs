//! Rewards for Qnet: the intrinsic reward g of Pnet's predictions (paper 4.3,
//! Table 4) and the direct reward of the Qnet_d baseline (paper 5.3).
//!
//! Transitions store events, never rewards: rewards are computed at training
//! time from the current Pnet (Algorithm 1, line 20).

use crate::{Action, Events, NUM_EVENTS};
use serde::{Deserialize, Serialize};

/// Rewards for 0, 1, 2 and 3 correctly predicted events (#C).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RewardTable {
    pub by_correct: [f32; NUM_EVENTS + 1],
}

impl RewardTable {
    /// Table 4, "strict".
    pub const STRICT: RewardTable = RewardTable { by_correct: [-0.1, -0.1, -0.1, 1.0] };
    /// Table 4, "neutral": the paper's choice and our default.
    pub const NEUTRAL: RewardTable = RewardTable { by_correct: [-0.1, 0.0, 0.0, 1.0] };
    /// Table 4, "kind".
    pub const KIND: RewardTable = RewardTable { by_correct: [-0.1, 0.8, 0.9, 1.0] };

    /// Neutral with the #C = 0 penalty set to `-penalty` (the sweep of paper 6.3.2:
    /// 0, 0.1, 0.2, 0.5, 1).
    pub fn neutral_with_penalty(penalty: f32) -> RewardTable {
        RewardTable { by_correct: [-penalty, 0.0, 0.0, 1.0] }
    }

    /// A table by name (`strict`, `neutral`, `kind`), or `None`.
    pub fn named(name: &str) -> Option<RewardTable> {
        match name {
            "strict" => Some(Self::STRICT),
            "neutral" => Some(Self::NEUTRAL),
            "kind" => Some(Self::KIND),
            _ => None,
        }
    }

    /// g(ê, e): round each predicted probability (≥ 0.5 → 1), count the events
    /// predicted right, look the count up.
    pub fn reward(&self, predicted: [f32; NUM_EVENTS], actual: Events) -> f32 {
        self.by_correct[correct_predictions(predicted, actual)]
    }
}

impl Default for RewardTable {
    fn default() -> Self {
        Self::NEUTRAL
    }
}

/// Pnet's output rounded at 0.5: the events it predicts.
pub fn round_prediction(predicted: [f32; NUM_EVENTS]) -> [bool; NUM_EVENTS] {
    predicted.map(|p| p >= 0.5)
}

/// #C: how many of the three events Pnet predicted right.
pub fn correct_predictions(predicted: [f32; NUM_EVENTS], actual: Events) -> usize {
    round_prediction(predicted).iter().zip(actual.to_bools()).filter(|(p, a)| **p == *a).count()
}

/// The direct reward of Qnet_d: a handshake after HS earns 1, HS without one
/// costs 0.1, any other action earns 0.
pub fn direct_reward(action: Action, events: Events) -> f32 {
    match (action, events.handshake) {
        (Action::Handshake, true) => 1.0,
        (Action::Handshake, false) => -0.1,
        _ => 0.0,
    }
}

/// How Qnet is rewarded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RewardMode {
    /// Qnet_im: the reward g of the current Pnet's predictions, with this table.
    Intrinsic { table: RewardTable },
    /// Qnet_d: the direct handshake reward; Pnet is not needed.
    Direct,
}

impl Default for RewardMode {
    fn default() -> Self {
        RewardMode::Intrinsic { table: RewardTable::NEUTRAL }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NONE: Events = Events { handshake: false, eye_contact: false, smile: false };
    const ALL: Events = Events { handshake: true, eye_contact: true, smile: true };

    #[test]
    fn each_table_row_by_number_of_correct_events() {
        // predictions [0.9, 0.2, 0.6] round to [1, 0, 1].
        let p = [0.9, 0.2, 0.6];
        let cases = [
            (Events { handshake: false, eye_contact: true, smile: false }, 0),
            (Events { handshake: true, eye_contact: true, smile: false }, 1),
            (Events { handshake: true, eye_contact: true, smile: true }, 2),
            (Events { handshake: true, eye_contact: false, smile: true }, 3),
        ];
        for (events, c) in cases {
            assert_eq!(correct_predictions(p, events), c);
            assert_eq!(RewardTable::STRICT.reward(p, events), [-0.1, -0.1, -0.1, 1.0][c]);
            assert_eq!(RewardTable::NEUTRAL.reward(p, events), [-0.1, 0.0, 0.0, 1.0][c]);
            assert_eq!(RewardTable::KIND.reward(p, events), [-0.1, 0.8, 0.9, 1.0][c]);
        }
    }

    #[test]
    fn rounding_is_at_one_half() {
        assert_eq!(round_prediction([0.5, 0.49999, 0.0]), [true, false, false]);
        assert_eq!(RewardTable::NEUTRAL.reward([0.5, 0.5, 0.5], ALL), 1.0);
        assert_eq!(RewardTable::NEUTRAL.reward([0.4999, 0.4999, 0.4999], NONE), 1.0);
        assert_eq!(RewardTable::NEUTRAL.reward([0.5, 0.5, 0.5], NONE), -0.1);
    }

    #[test]
    fn penalty_sweep_is_one_value() {
        for p in [0.0, 0.1, 0.2, 0.5, 1.0] {
            let t = RewardTable::neutral_with_penalty(p);
            assert_eq!(t.reward([1.0; 3], NONE), -p);
            assert_eq!(t.reward([1.0; 3], ALL), 1.0);
            assert_eq!(t.reward([1.0, 0.0, 0.0], ALL), 0.0);
        }
        assert_eq!(RewardTable::neutral_with_penalty(0.1), RewardTable::NEUTRAL);
        assert_eq!(RewardTable::named("kind"), Some(RewardTable::KIND));
        assert_eq!(RewardTable::named("generous"), None);
    }

    #[test]
    fn direct_reward_of_qnet_d() {
        let shake = Events { handshake: true, ..NONE };
        assert_eq!(direct_reward(Action::Handshake, shake), 1.0);
        assert_eq!(direct_reward(Action::Handshake, NONE), -0.1);
        assert_eq!(direct_reward(Action::Handshake, Events { eye_contact: true, smile: true, ..NONE }), -0.1);
        for a in [Action::Wait, Action::LookTowardsHuman, Action::WaveHand] {
            assert_eq!(direct_reward(a, shake), 0.0);
            assert_eq!(direct_reward(a, NONE), 0.0);
        }
    }
}
