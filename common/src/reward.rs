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

    /// g(ê, e): turn each predicted probability into a predicted event by
    /// `rounding`, count the events predicted right, look the count up.
    pub fn reward(&self, predicted: [f32; NUM_EVENTS], actual: Events, rounding: Rounding) -> f32 {
        self.by_correct[rounding.correct(predicted, actual)]
    }
}

impl Default for RewardTable {
    fn default() -> Self {
        Self::NEUTRAL
    }
}

/// How Pnet's outputs are compared with the event detector's 0/1 labels in
/// the reward g. The paper (4.3): "Pnet's output values are rounded off to one
/// significant figure. These values are then compared with the labels"; and
/// (6.3.1) Qnet "assigns the highest q-value to the action through which it
/// is most certain about the future".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Rounding {
    /// The paper read literally: the probability rounded to one decimal must
    /// equal the label, so an event is predicted right only when its
    /// probability is below 0.05 (label 0) or at least 0.95 (label 1). Only a
    /// confident, right prediction counts; 0.1-0.9 is never right.
    OneDecimal,
    /// At 0.5: a probability of at least 0.5 predicts the event. The other
    /// reading, and what this project used before `rounding` was a setting
    /// (checkpoints of that time are read so: `hri_learner::checkpoint`).
    Half,
}

impl Rounding {
    /// Below this, one-decimal rounding gives 0.0 (round half up: 0.05 → 0.1).
    pub const ONE_DECIMAL_ZERO_BELOW: f32 = 0.05;
    /// From this on, one-decimal rounding gives 1.0 (0.95 → 1.0).
    pub const ONE_DECIMAL_ONE_FROM: f32 = 0.95;

    /// The paper's reading (4.3): one decimal.
    pub fn paper() -> Rounding {
        Rounding::OneDecimal
    }

    /// The name in settings files: `one-decimal` or `half`.
    pub fn name(self) -> &'static str {
        match self {
            Rounding::OneDecimal => "one-decimal",
            Rounding::Half => "half",
        }
    }

    /// Whether the prediction `p` of an event counts as right when the event
    /// `happened` or not. The edges are compared as thresholds, not by
    /// computing `(p * 10).round()`: in f32, 0.95 × 10 is 9.4999..., which
    /// would round to 0.9.
    pub fn predicted_right(self, p: f32, happened: bool) -> bool {
        match self {
            Rounding::Half => (p >= 0.5) == happened,
            Rounding::OneDecimal if happened => p >= Self::ONE_DECIMAL_ONE_FROM,
            Rounding::OneDecimal => p < Self::ONE_DECIMAL_ZERO_BELOW,
        }
    }

    /// #C: how many of the three events `predicted` got right under this rounding.
    pub fn correct(self, predicted: [f32; NUM_EVENTS], actual: Events) -> usize {
        predicted.iter().zip(actual.to_bools()).filter(|(p, a)| self.predicted_right(**p, *a)).count()
    }
}

/// Pnet's output thresholded at 0.5: the events it predicts (Table 1's accuracy).
pub fn round_prediction(predicted: [f32; NUM_EVENTS]) -> [bool; NUM_EVENTS] {
    predicted.map(|p| p >= 0.5)
}

/// How many of the three events a 0.5 threshold gets right: Table 1's
/// accuracy, which is an accuracy whatever rounding the reward uses.
pub fn correct_predictions(predicted: [f32; NUM_EVENTS], actual: Events) -> usize {
    Rounding::Half.correct(predicted, actual)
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
    /// Qnet_im: the reward g of the current Pnet's predictions, with this
    /// table and this rounding (the paper's, one decimal, when a file leaves it out).
    Intrinsic {
        table: RewardTable,
        #[serde(default = "Rounding::paper")]
        rounding: Rounding,
    },
    /// Qnet_d: the direct handshake reward; Pnet is not needed.
    Direct,
}

impl Default for RewardMode {
    fn default() -> Self {
        RewardMode::Intrinsic { table: RewardTable::NEUTRAL, rounding: Rounding::OneDecimal }
    }
}

impl RewardMode {
    /// The intrinsic reward with `table`, rounding as the paper reads (one decimal).
    pub fn intrinsic(table: RewardTable) -> RewardMode {
        RewardMode::Intrinsic { table, rounding: Rounding::OneDecimal }
    }

    /// The rounding of an intrinsic reward; `None` for the direct one.
    pub fn rounding(&self) -> Option<Rounding> {
        match self {
            RewardMode::Intrinsic { rounding, .. } => Some(*rounding),
            RewardMode::Direct => None,
        }
    }

    /// The same reward with another rounding (the direct reward has none).
    pub fn with_rounding(self, rounding: Rounding) -> RewardMode {
        match self {
            RewardMode::Intrinsic { table, .. } => RewardMode::Intrinsic { table, rounding },
            RewardMode::Direct => RewardMode::Direct,
        }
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
            let half = Rounding::Half;
            assert_eq!(RewardTable::STRICT.reward(p, events, half), [-0.1, -0.1, -0.1, 1.0][c]);
            assert_eq!(RewardTable::NEUTRAL.reward(p, events, half), [-0.1, 0.0, 0.0, 1.0][c]);
            assert_eq!(RewardTable::KIND.reward(p, events, half), [-0.1, 0.8, 0.9, 1.0][c]);
        }
    }

    #[test]
    fn half_rounding_is_at_one_half() {
        let half = Rounding::Half;
        assert_eq!(round_prediction([0.5, 0.49999, 0.0]), [true, false, false]);
        assert_eq!(RewardTable::NEUTRAL.reward([0.5, 0.5, 0.5], ALL, half), 1.0);
        assert_eq!(RewardTable::NEUTRAL.reward([0.4999, 0.4999, 0.4999], NONE, half), 1.0);
        assert_eq!(RewardTable::NEUTRAL.reward([0.5, 0.5, 0.5], NONE, half), -0.1);
    }

    #[test]
    fn one_decimal_rounding_counts_only_predictions_within_005_of_the_label() {
        let r = Rounding::OneDecimal;
        // 0.049 rounds to 0.0, 0.05 to 0.1: only the first is a right "no event".
        assert!(r.predicted_right(0.049, false));
        assert!(!r.predicted_right(0.05, false));
        // 0.95 rounds to 1.0 (not 0.9, as f32's 0.95 * 10 = 9.4999... would), 0.951 too.
        assert!(r.predicted_right(0.95, true));
        assert!(r.predicted_right(0.951, true));
        assert!(!r.predicted_right(0.949, true));
        // Neither edge predicts the other label.
        assert!(!r.predicted_right(0.049, true) && !r.predicted_right(0.951, false));
        // A base-rate Pnet (nothing below 0.05 or above 0.95) gets #C = 0 whatever happens.
        let base_rate = [0.2, 0.45, 0.4];
        for e in [NONE, ALL, Events { eye_contact: true, ..NONE }] {
            assert_eq!(r.correct(base_rate, e), 0);
            assert_eq!(RewardTable::NEUTRAL.reward(base_rate, e, r), -0.1);
        }
        // ... where rounding at 0.5 rewards it for the same steps.
        assert_eq!(RewardTable::NEUTRAL.reward(base_rate, NONE, Rounding::Half), 1.0);
        assert_eq!(RewardTable::NEUTRAL.reward([0.01, 0.97, 0.04], Events { eye_contact: true, ..NONE }, r), 1.0);
    }

    #[test]
    fn rounding_reads_and_writes_by_name_and_is_the_papers_when_left_out() {
        let m: RewardMode =
            serde_json::from_str(r#"{"kind": "intrinsic", "table": {"by_correct": [-0.1, 0.0, 0.0, 1.0]}}"#).unwrap();
        assert_eq!(m, RewardMode::Intrinsic { table: RewardTable::NEUTRAL, rounding: Rounding::OneDecimal });
        let json = serde_json::to_string(&RewardMode::intrinsic(RewardTable::KIND)).unwrap();
        assert!(json.contains(r#""rounding":"one-decimal""#), "{json}");
        assert_eq!(RewardMode::default(), RewardMode::intrinsic(RewardTable::NEUTRAL));
        assert_eq!(RewardMode::Direct.with_rounding(Rounding::Half), RewardMode::Direct);
    }

    #[test]
    fn penalty_sweep_is_one_value() {
        for p in [0.0, 0.1, 0.2, 0.5, 1.0] {
            let t = RewardTable::neutral_with_penalty(p);
            for r in [Rounding::Half, Rounding::OneDecimal] {
                assert_eq!(t.reward([1.0; 3], NONE, r), -p);
                assert_eq!(t.reward([1.0; 3], ALL, r), 1.0);
                assert_eq!(t.reward([1.0, 0.0, 0.0], ALL, r), 0.0);
            }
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
