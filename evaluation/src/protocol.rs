//! The protocol: which models are trained on the same recorded data, and the
//! two profiles it runs at.
//!
//! Models (paper 5.3 and 6.3.2):
//! - `qnet_im`: intrinsic reward, neutral table (the paper's model; also the
//!   0.1 point of the penalty sweep);
//! - `qnet_d`: the direct handshake reward of [13];
//! - `strict`, `kind`: the other tables of Table 4 (Figure 11a);
//! - `penalty-0`, `penalty-0.2`, `penalty-0.5`, `penalty-1`: neutral with the
//!   #C = 0 penalty changed (Figure 11b).
//!
//! Every model is trained once per training seed on the same data; the data,
//! the test set and the live scenes come from one data seed, so every model
//! sees the same experiences and meets the same people.

use crate::error::{EvalError, Result};
use hri_common::reward::{RewardMode, RewardTable, Rounding};
use hri_learner::{PnetLoss, TrainConfig};
use serde::{Deserialize, Serialize};

/// Which comparison a model belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Study {
    /// Qnet_im against Qnet_d (Tables 2-3, Figure 5).
    Main,
    /// Strict / neutral / kind (Figure 11a).
    RewardTable,
    /// The #C = 0 penalty (Figure 11b).
    Penalty,
}

/// One model of the protocol.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelSpec {
    /// Folder and key name, e.g. `qnet_im`.
    pub name: String,
    /// How tables and plots call it, e.g. `Qnet_im`.
    pub label: String,
    pub reward: RewardMode,
    pub studies: Vec<Study>,
    /// Its value on the penalty axis of Figure 11b, where it is on it.
    pub penalty: Option<f32>,
}

/// The protocol's models, in the order the report lists them.
pub fn models() -> Vec<ModelSpec> {
    let intrinsic = RewardMode::intrinsic;
    let mut out = vec![
        ModelSpec {
            name: "qnet_im".into(),
            label: "Qnet_im".into(),
            reward: intrinsic(RewardTable::NEUTRAL),
            studies: vec![Study::Main, Study::RewardTable, Study::Penalty],
            penalty: Some(0.1),
        },
        ModelSpec {
            name: "qnet_d".into(),
            label: "Qnet_d".into(),
            reward: RewardMode::Direct,
            studies: vec![Study::Main],
            penalty: None,
        },
        ModelSpec {
            name: "strict".into(),
            label: "strict".into(),
            reward: intrinsic(RewardTable::STRICT),
            studies: vec![Study::RewardTable],
            penalty: None,
        },
        ModelSpec {
            name: "kind".into(),
            label: "kind".into(),
            reward: intrinsic(RewardTable::KIND),
            studies: vec![Study::RewardTable],
            penalty: None,
        },
    ];
    for p in [0.0f32, 0.2, 0.5, 1.0] {
        out.push(ModelSpec {
            name: format!("penalty-{p}"),
            label: format!("penalty {p}"),
            reward: intrinsic(RewardTable::neutral_with_penalty(p)),
            studies: vec![Study::Penalty],
            penalty: Some(p),
        });
    }
    out
}

/// The settings of one report run. The two built-in profiles are [`Profile::quick`]
/// and [`Profile::paper`]; a TOML file with the same keys gives another.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    pub name: String,
    pub frame_size: usize,
    /// Training steps recorded with a random policy in each preset scene.
    pub train_steps_per_scene: usize,
    /// Test-set steps (random policy, evaluator labels) in each preset scene (560 in the paper).
    pub test_steps_per_scene: usize,
    /// Live-evaluation steps of each policy in each preset scene (600 in the paper).
    pub live_steps_per_scene: usize,
    /// M: episodes of the learning phase (14).
    pub episodes: u64,
    /// n: minibuffers per episode (10).
    pub replays_per_episode: usize,
    /// |B| (2000).
    pub minibuffer_size: usize,
    /// Pnet's SGD learning rate (0.00025).
    pub pnet_lr: f64,
    /// Pnet's BCE over a minibatch: `sum` (the author's code; the paper's
    /// reading) or `mean`.
    pub pnet_loss: PnetLoss,
    /// How the intrinsic reward compares Pnet's outputs with the labels:
    /// `one-decimal` (paper 4.3, read literally) or `half`. Every intrinsic
    /// model and the live reward use it.
    pub rounding: Rounding,
    /// Qnet's RMSprop learning rate (0.00025).
    pub qnet_lr: f64,
    /// Seeds the recorded data, the test set and the live scenes.
    pub data_seed: u64,
    /// Each model is trained once per seed (initial weights and sampling).
    pub seeds: Vec<u64>,
    /// Evaluate Qnet_im and Qnet_d live after every episode (the reward-per-episode plot).
    pub live_every_episode: bool,
}

impl Profile {
    /// Minutes on two cores: enough to exercise every table and plot; the
    /// numbers say little. The paper's reading of the reward and the loss;
    /// learning rates raised (Pnet 0.002 on the summed loss, which is 0.05 on
    /// the mean, RMSprop 0.001, as the learning test uses) so that 3 short
    /// episodes move the nets at all.
    pub fn quick() -> Profile {
        Profile {
            name: "quick".into(),
            frame_size: 100,
            train_steps_per_scene: 200,
            test_steps_per_scene: 100,
            live_steps_per_scene: 100,
            episodes: 3,
            replays_per_episode: 1,
            minibuffer_size: 100,
            pnet_lr: 0.002,
            pnet_loss: PnetLoss::Sum,
            rounding: Rounding::OneDecimal,
            qnet_lr: 0.001,
            data_seed: 1,
            seeds: vec![1, 2],
            live_every_episode: true,
        }
    }

    /// The paper's settings: 198x198 frames, 13,938 recorded steps (4,646 per
    /// scene), 560 test steps and 600 live steps per scene, 14 episodes of
    /// 10 x 2000 transition updates, both learning rates 0.00025, Pnet's loss
    /// summed over the minibatch and the reward rounded to one decimal (the
    /// paper's words and the author's code), one seed.
    pub fn paper() -> Profile {
        Profile {
            name: "paper".into(),
            frame_size: 198,
            train_steps_per_scene: 4646,
            test_steps_per_scene: 560,
            live_steps_per_scene: 600,
            episodes: 14,
            replays_per_episode: 10,
            minibuffer_size: 2000,
            pnet_lr: 0.00025,
            pnet_loss: PnetLoss::Sum,
            rounding: Rounding::OneDecimal,
            qnet_lr: 0.00025,
            data_seed: 1,
            seeds: vec![1],
            live_every_episode: true,
        }
    }

    /// A built-in profile by name, or a TOML file.
    pub fn load(name_or_path: &str) -> Result<Profile> {
        let profile = match name_or_path {
            "quick" => Profile::quick(),
            "paper" => Profile::paper(),
            path => {
                let text = std::fs::read_to_string(path).map_err(|e| {
                    EvalError::Config(format!(
                        "profile {path:?} is neither `quick` nor `paper`, and cannot be read as a file: {e}"
                    ))
                })?;
                toml::from_str(&text).map_err(|e| EvalError::Config(format!("profile {path}: {e}")))?
            }
        };
        profile.validate()?;
        Ok(profile)
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a profile serialises")
    }

    /// The training configuration of `model` at seed `seed`.
    pub fn train_config(&self, model: &ModelSpec, seed: u64) -> TrainConfig {
        let mut c = TrainConfig {
            frame_size: self.frame_size,
            replays_per_episode: self.replays_per_episode,
            minibuffer_size: self.minibuffer_size,
            pnet_lr: self.pnet_lr,
            pnet_loss: self.pnet_loss,
            reward: model.reward.with_rounding(self.rounding),
            seed,
            ..TrainConfig::default()
        };
        c.qnet_rmsprop.lr = self.qnet_lr;
        c
    }

    /// Refuses settings the protocol cannot run with, naming the setting.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(EvalError::Config(format!("profile {}: {m}", self.name)));
        if self.seeds.is_empty() {
            return bad("`seeds` must name at least one seed".into());
        }
        let mut seen = self.seeds.clone();
        seen.sort_unstable();
        seen.dedup();
        if seen.len() != self.seeds.len() {
            return bad(format!("`seeds` repeats a seed: {:?}", self.seeds));
        }
        if self.episodes == 0 {
            return bad("`episodes` must be at least 1".into());
        }
        for (key, v) in [
            ("train_steps_per_scene", self.train_steps_per_scene),
            ("test_steps_per_scene", self.test_steps_per_scene),
            ("live_steps_per_scene", self.live_steps_per_scene),
        ] {
            if v < 2 {
                return bad(format!("`{key}` must be at least 2, got {v}"));
            }
        }
        self.train_config(&models()[0], self.seeds[0])
            .validate()
            .map_err(|e| EvalError::Config(format!("profile {}: {e}", self.name)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_protocol_has_the_papers_models_and_sweep() {
        let m = models();
        let names: Vec<&str> = m.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(
            names,
            ["qnet_im", "qnet_d", "strict", "kind", "penalty-0", "penalty-0.2", "penalty-0.5", "penalty-1"]
        );
        // The sweep's points are 0, 0.1 (Qnet_im), 0.2, 0.5, 1 with neutral's other rewards.
        let mut sweep: Vec<(f32, [f32; 4])> = m
            .iter()
            .filter(|m| m.studies.contains(&Study::Penalty))
            .map(|m| match m.reward {
                RewardMode::Intrinsic { table, .. } => (m.penalty.unwrap(), table.by_correct),
                RewardMode::Direct => panic!("direct reward in the sweep"),
            })
            .collect();
        sweep.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert_eq!(sweep.iter().map(|s| s.0).collect::<Vec<_>>(), [0.0, 0.1, 0.2, 0.5, 1.0]);
        for (p, table) in sweep {
            assert_eq!(table, [-p, 0.0, 0.0, 1.0]);
        }
        let tables: Vec<&str> =
            m.iter().filter(|m| m.studies.contains(&Study::RewardTable)).map(|m| m.name.as_str()).collect();
        assert_eq!(tables, ["qnet_im", "strict", "kind"]);
    }

    #[test]
    fn paper_profile_trains_the_papers_schedule() {
        let p = Profile::paper();
        let c = p.train_config(&models()[0], 1);
        assert_eq!(p.episodes as usize * c.transitions_per_episode(), 280_000);
        assert_eq!((c.pnet_lr, c.qnet_rmsprop.lr, c.frame_size), (0.00025, 0.00025, 198));
        assert_eq!((c.pnet_loss, c.reward.rounding()), (PnetLoss::Sum, Some(Rounding::OneDecimal)));
        // The first paper report's profile names what it ran with.
        let old: Profile = toml::from_str(include_str!("../../docs/paper-report/first-run/profile.toml")).unwrap();
        assert_eq!((old.pnet_loss, old.rounding), (PnetLoss::Mean, Rounding::Half));
        // The half-rounding side run differs from the paper profile in its rounding only.
        let half: Profile = toml::from_str(include_str!("../../docs/paper-report/half-rounding/profile.toml")).unwrap();
        assert_eq!(half, Profile { name: "paper-half-rounding".into(), rounding: Rounding::Half, ..Profile::paper() });
        assert_eq!(p.train_steps_per_scene * 3, 13_938);
        p.validate().unwrap();
        Profile::quick().validate().unwrap();
    }

    #[test]
    fn profiles_round_trip_through_toml_and_bad_ones_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("mine.toml");
        let mut p = Profile::quick();
        p.name = "mine".into();
        std::fs::write(&path, p.to_toml()).unwrap();
        assert_eq!(Profile::load(path.to_str().unwrap()).unwrap(), p);

        p.seeds = vec![3, 3];
        std::fs::write(&path, p.to_toml()).unwrap();
        let err = Profile::load(path.to_str().unwrap()).unwrap_err().to_string();
        assert!(err.contains("repeats a seed"), "{err}");
        std::fs::write(&path, "name = 'x'\nframe_sise = 100\n").unwrap();
        let err = Profile::load(path.to_str().unwrap()).unwrap_err().to_string();
        assert!(err.contains("frame_sise"), "{err}");
        let err = Profile::load("nope").unwrap_err().to_string();
        assert!(err.contains("neither `quick` nor `paper`"), "{err}");
    }
}
