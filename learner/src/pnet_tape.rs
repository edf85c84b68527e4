//! A Pnet tape: what Pnet did in one episode's learning phase, so that a model
//! that differs from the recorder only in its reward table trains without
//! training the same Pnet again.
//!
//! Why this is exact: Pnet's updates depend on its initial weights, its
//! settings and the sampled minibatches, never on the reward table or on Qnet
//! (Algorithm 1 steps Pnet first and reads Qnet nowhere). Models that share a
//! seed and differ only in the table therefore train the same Pnet, bit for
//! bit on one backend (the test beside the trainer checks it). The tape holds,
//! per minibatch, the keys of its transitions, Pnet's loss and the updated
//! Pnet's predictions, and fingerprints of Pnet's weights before and after the
//! episode. A trainer replays it only after checking that its own episode
//! would have been the same: the settings, the backend, its Pnet's fingerprint
//! and every minibatch's keys ([`PnetTape::applies_to`], [`PnetTape::check_plan`]).
//!
//! In the report's protocol this leaves one Pnet to train per seed instead of
//! seven (Pnet is about a quarter of an intrinsic episode's time here).

use crate::config::TrainConfig;
use crate::error::{LearnerError, Result};
use crate::replay_memory::{StepKey, Transition};
use hri_common::model::TensorMap;
use hri_common::reward::{RewardMode, RewardTable};
use hri_common::NUM_EVENTS;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The file a recorder writes into its episode's checkpoint folder.
pub const TAPE_FILE: &str = "pnet-tape.bin";
const FORMAT: &str = "hri-pnet-tape";
const FORMAT_VERSION: u32 = 1;

/// One minibatch as the recorder saw it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TapedMinibatch {
    pub keys: Vec<StepKey>,
    /// [`outcomes_digest`] of its transitions: other data under the same keys shows here.
    pub outcomes: u64,
    /// BCE before the step.
    pub loss: f32,
    /// ê(t+1) of the updated Pnet, one per transition (Algorithm 1 line 20).
    pub predicted: Vec<[f32; NUM_EVENTS]>,
}

/// One episode of Pnet's training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PnetTape {
    format: String,
    format_version: u32,
    /// [`crate::backend::LearnerBackend::numerics`] of the backend that ran it: bits match only on the same.
    pub numerics: String,
    /// The recorder's settings with the reward table set aside
    /// ([`pnet_settings`]), as JSON: bincode cannot encode the reward's
    /// tagged enum.
    settings: String,
    /// 1-based.
    pub episode: u64,
    /// [`fingerprint`] of Pnet's weights before the episode and after it.
    pub pnet_before: u64,
    pub pnet_after: u64,
    pub minibatches: Vec<TapedMinibatch>,
}

/// What Pnet's training depends on: `config` with its reward table and
/// rounding replaced by fixed ones (Pnet learns from BCE, never from the
/// reward). Every other setting is kept, so a tape is only shared between
/// models that differ in nothing else.
pub fn pnet_settings(config: &TrainConfig) -> Option<TrainConfig> {
    match config.reward {
        RewardMode::Intrinsic { .. } => {
            Some(TrainConfig { reward: RewardMode::intrinsic(RewardTable::NEUTRAL), ..config.clone() })
        }
        RewardMode::Direct => None,
    }
}

/// FNV-1a hashing, the one hash of this module.
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }

    fn eat(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// A hash of each transition's action, events and terminal flag, in order.
/// Frames are left out: hashing them would cost about as much as the Pnet
/// step the tape saves. (The report also refuses a folder trained on other data.)
pub fn outcomes_digest(batch: &[&Transition]) -> u64 {
    let mut h = Fnv::new();
    for t in batch {
        let [a, b, c] = t.events.to_bools();
        h.eat(&[t.action.index() as u8, a as u8, b as u8, c as u8, t.terminal as u8]);
    }
    h.0
}

/// FNV-1a over every tensor's name, shape and f32 bits, in name order: equal
/// fingerprints mean the same weights (up to a 64-bit collision).
pub fn fingerprint(tensors: &TensorMap) -> u64 {
    let mut h = Fnv::new();
    for (name, t) in tensors {
        h.eat(name.as_bytes());
        for &d in &t.shape {
            h.eat(&(d as u64).to_le_bytes());
        }
        for &x in &t.data {
            h.eat(&x.to_bits().to_le_bytes());
        }
    }
    h.0
}

impl PnetTape {
    pub(crate) fn new(numerics: &str, settings: TrainConfig, episode: u64, pnet_before: u64) -> PnetTape {
        PnetTape {
            format: FORMAT.into(),
            format_version: FORMAT_VERSION,
            numerics: numerics.into(),
            settings: serde_json::to_string(&settings).expect("a training configuration serialises"),
            episode,
            pnet_before,
            pnet_after: 0,
            minibatches: Vec::new(),
        }
    }

    /// Why this tape cannot stand in for Pnet's training in episode `episode`
    /// of a trainer with `config` on a backend with `numerics` whose Pnet has
    /// fingerprint `pnet_now`; `Ok` when it can.
    pub fn applies_to(&self, config: &TrainConfig, numerics: &str, episode: u64, pnet_now: u64) -> Result<(), String> {
        let Some(settings) = pnet_settings(config) else {
            return Err("the model trains no Pnet (direct reward)".into());
        };
        match serde_json::from_str::<TrainConfig>(&self.settings) {
            Ok(recorded) if recorded == settings => {}
            Ok(_) => return Err("it was recorded with other settings".into()),
            Err(e) => return Err(format!("its settings are unreadable: {e}")),
        }
        if numerics != self.numerics {
            return Err(format!("it was recorded on {}, this model trains on {numerics}", self.numerics));
        }
        if episode != self.episode {
            return Err(format!("it is episode {}'s, not episode {episode}'s", self.episode));
        }
        if pnet_now != self.pnet_before {
            return Err("this model's Pnet is not the one the recording started from".into());
        }
        Ok(())
    }

    /// Checks that `plan` (each minibatch this trainer will step, in order) is
    /// the recorded one: the same transitions by key and outcome.
    pub fn check_plan(&self, plan: &[Vec<&Transition>]) -> Result<()> {
        let mismatch = |what: String| {
            LearnerError::TapeRefused(format!("the tape of episode {} does not match: {what}", self.episode))
        };
        if plan.len() != self.minibatches.len() {
            return Err(mismatch(format!("{} minibatches recorded, {} planned", self.minibatches.len(), plan.len())));
        }
        for (i, (batch, taped)) in plan.iter().zip(&self.minibatches).enumerate() {
            if !batch.iter().map(|t| t.key).eq(taped.keys.iter().copied()) {
                return Err(mismatch(format!("minibatch {i} holds other transitions")));
            }
            if outcomes_digest(batch) != taped.outcomes {
                return Err(mismatch(format!("minibatch {i}'s transitions have other actions or events")));
            }
            if taped.predicted.len() != batch.len() {
                return Err(mismatch(format!("minibatch {i} has {} predictions", taped.predicted.len())));
            }
        }
        Ok(())
    }

    /// Writes the tape as `dir/pnet-tape.bin`, atomically.
    pub fn save(&self, dir: &Path) -> Result<()> {
        let bytes = bincode::serde::encode_to_vec(self, bincode::config::standard())
            .map_err(|e| LearnerError::Config(format!("cannot encode a Pnet tape: {e}")))?;
        hri_common::model::weights::write_atomically(&dir.join(TAPE_FILE), &bytes)?;
        Ok(())
    }

    /// The tape in `dir`, if there is one.
    pub fn load(dir: &Path) -> Result<Option<PnetTape>> {
        let path = dir.join(TAPE_FILE);
        if !path.exists() {
            return Ok(None);
        }
        let bytes = std::fs::read(&path).map_err(|source| LearnerError::Io { path: path.clone(), source })?;
        let bad = |reason: String| LearnerError::Checkpoint { path: path.clone(), reason };
        let (tape, _): (PnetTape, usize) = bincode::serde::decode_from_slice(&bytes, bincode::config::standard())
            .map_err(|e| bad(format!("not a readable Pnet tape: {e}")))?;
        if tape.format != FORMAT || tape.format_version != FORMAT_VERSION {
            return Err(bad(format!(
                "format {} version {}, expected {FORMAT} {FORMAT_VERSION}",
                tape.format, tape.format_version
            )));
        }
        Ok(Some(tape))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hri_common::model::weights::HostTensor;
    use hri_common::{Action, Events, State};

    fn config(table: RewardTable) -> TrainConfig {
        TrainConfig { reward: RewardMode::intrinsic(table), ..TrainConfig::default() }
    }

    fn transition(index: u32, smile: bool) -> Transition {
        let state = std::sync::Arc::new(State::blank(8));
        Transition {
            key: StepKey { stream: 0, episode: 0, index },
            state: state.clone(),
            action: Action::Wait,
            events: Events { handshake: false, eye_contact: true, smile },
            terminal: false,
            next_state: Some(state),
        }
    }

    fn taped(batch: &[&Transition], loss: f32) -> TapedMinibatch {
        TapedMinibatch {
            keys: batch.iter().map(|t| t.key).collect(),
            outcomes: outcomes_digest(batch),
            loss,
            predicted: vec![[0.1, 0.6, 0.2]; batch.len()],
        }
    }

    /// A tape of two minibatches, and the transitions it recorded.
    fn tape() -> (PnetTape, [Transition; 3]) {
        let ts = [transition(3, true), transition(1, false), transition(2, true)];
        let mut t = PnetTape::new("candle-cpu, 2 threads", pnet_settings(&config(RewardTable::STRICT)).unwrap(), 2, 7);
        t.minibatches = vec![taped(&[&ts[0], &ts[1]], 0.5), taped(&[&ts[2]], 0.4)];
        (t, ts)
    }

    #[test]
    fn a_tape_applies_only_to_the_same_pnet_schedule() {
        let (t, _) = tape();
        // Another table is the point of sharing.
        assert_eq!(t.applies_to(&config(RewardTable::KIND), "candle-cpu, 2 threads", 2, 7), Ok(()));
        let other_lr = TrainConfig { pnet_lr: 0.05, ..config(RewardTable::KIND) };
        assert!(t.applies_to(&other_lr, "candle-cpu, 2 threads", 2, 7).unwrap_err().contains("other settings"));
        let other_seed = TrainConfig { seed: 9, ..config(RewardTable::KIND) };
        assert!(t.applies_to(&other_seed, "candle-cpu, 2 threads", 2, 7).is_err());
        let direct = TrainConfig { reward: RewardMode::Direct, ..TrainConfig::default() };
        assert!(t.applies_to(&direct, "candle-cpu, 2 threads", 2, 7).unwrap_err().contains("direct"));
        assert!(t
            .applies_to(&config(RewardTable::KIND), "tch-cpu, 2 threads", 2, 7)
            .unwrap_err()
            .contains("tch-cpu, 2 threads"));
        assert!(t
            .applies_to(&config(RewardTable::KIND), "candle-cpu, 2 threads", 3, 7)
            .unwrap_err()
            .contains("episode 2"));
        assert!(t
            .applies_to(&config(RewardTable::KIND), "candle-cpu, 2 threads", 2, 8)
            .unwrap_err()
            .contains("started from"));
    }

    #[test]
    fn a_plan_with_other_transitions_is_refused() {
        let (t, [a, b, c]) = tape();
        t.check_plan(&[vec![&a, &b], vec![&c]]).unwrap();
        let err = t.check_plan(&[vec![&b, &a], vec![&c]]).unwrap_err().to_string();
        assert!(err.contains("minibatch 0 holds other transitions"), "{err}");
        let err = t.check_plan(&[vec![&a, &b]]).unwrap_err().to_string();
        assert!(err.contains("2 minibatches recorded, 1 planned"), "{err}");
        // The same key with another outcome: other data than the recording's.
        let other = transition(2, false);
        let err = t.check_plan(&[vec![&a, &b], vec![&other]]).unwrap_err().to_string();
        assert!(err.contains("minibatch 1's transitions have other actions or events"), "{err}");
    }

    #[test]
    fn tapes_round_trip_and_a_damaged_one_is_named() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(PnetTape::load(dir.path()).unwrap(), None);
        let (t, _) = tape();
        t.save(dir.path()).unwrap();
        assert_eq!(PnetTape::load(dir.path()).unwrap(), Some(t));
        std::fs::write(dir.path().join(TAPE_FILE), b"not a tape").unwrap();
        let err = PnetTape::load(dir.path()).unwrap_err().to_string();
        assert!(err.contains(TAPE_FILE) && err.contains("not a readable Pnet tape"), "{err}");
    }

    #[test]
    fn fingerprints_see_every_bit_name_and_shape() {
        let map = |name: &str, shape: Vec<usize>, data: Vec<f32>| {
            TensorMap::from([(name.to_string(), HostTensor { shape, data })])
        };
        let a = fingerprint(&map("fc3.weight", vec![2, 1], vec![1.0, 2.0]));
        assert_eq!(a, fingerprint(&map("fc3.weight", vec![2, 1], vec![1.0, 2.0])));
        assert_ne!(a, fingerprint(&map("fc3.weight", vec![2, 1], vec![1.0, f32::from_bits(2.0f32.to_bits() + 1)])));
        assert_ne!(a, fingerprint(&map("fc3.bias", vec![2, 1], vec![1.0, 2.0])));
        assert_ne!(a, fingerprint(&map("fc3.weight", vec![1, 2], vec![1.0, 2.0])));
    }
}
