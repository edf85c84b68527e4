//! The learning phase's settings, with the paper's values as defaults (docs/design.md §2).

use crate::error::{LearnerError, Result};
use hri_common::fleet::messages::MAX_FRAME_SIZE;
use hri_common::model::{TrunkDims, PAPER_FRAME_SIZE};
use hri_common::reward::RewardMode;
use serde::{Deserialize, Serialize};

/// DQN's centred RMSprop, as in MDQN's `NeuralQLearner.lua`:
/// `g = ρ g + (1-ρ) Δ`, `g2 = ρ g2 + (1-ρ) Δ²`, `θ -= lr Δ / sqrt(g2 - g² + ε)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RmsPropConfig {
    pub lr: f64,
    /// ρ (0.95).
    pub decay: f64,
    /// ε, inside the square root (0.01).
    pub epsilon: f64,
}

/// Adam (Kingma and Ba, 2015), for Pnet trained alone as a measurement (the
/// frame ceiling), never in Algorithm 1, whose Pnet takes the author's SGD steps:
/// `m = β1 m + (1-β1) Δ`, `v = β2 v + (1-β2) Δ²`,
/// `θ -= lr m̂ / (sqrt(v̂) + ε)` with `m̂ = m / (1-β1^t)`, `v̂ = v / (1-β2^t)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdamConfig {
    pub lr: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub epsilon: f64,
}

impl Default for AdamConfig {
    fn default() -> Self {
        AdamConfig { lr: 3e-4, beta1: 0.9, beta2: 0.999, epsilon: 1e-8 }
    }
}

impl Default for RmsPropConfig {
    fn default() -> Self {
        RmsPropConfig { lr: 0.00025, decay: 0.95, epsilon: 0.01 }
    }
}

/// How Pnet's BCE is reduced over a minibatch before its SGD step. Over the
/// three events it is always the mean (eq. 8); over the minibatch the paper
/// is silent. The author's MDQN training loop
/// (`Learning-Phase/NeuralQLearner.lua` in
/// ahq1993/Multimodal-Deep-Q-Network-for-Social-Human-Robot-Interaction)
/// accumulates one backward pass per sample into the gradient and steps once,
/// never dividing by the minibatch size: a sum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PnetLoss {
    /// Summed over the minibatch: the author's code, and the paper's reading.
    Sum,
    /// Averaged over the minibatch: a step 1/|m| of the sum's (what this
    /// project did before `pnet_loss` was a setting).
    Mean,
}

impl PnetLoss {
    pub fn name(self) -> &'static str {
        match self {
            PnetLoss::Sum => "sum",
            PnetLoss::Mean => "mean",
        }
    }
}

/// The settings the main job trains with, `configs/toy-fast.toml`: the
/// paper's algorithm with faster learning rates, so that learning shows in a
/// few short episodes. Embedded, so the launcher runs from any folder.
pub const TOY_FAST: &str = include_str!("../configs/toy-fast.toml");

/// Everything Algorithm 1's learning phase needs to know.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Side of the square frames (198 in the paper).
    pub frame_size: usize,
    /// n: minibuffers per episode (10).
    pub replays_per_episode: usize,
    /// |B|: transitions sampled from M per replay, without replacement (2000).
    pub minibuffer_size: usize,
    /// |m|: transitions per SGD step (25).
    pub minibatch_size: usize,
    /// γ (0.9).
    pub gamma: f32,
    /// Pnet's plain SGD learning rate (0.00025).
    pub pnet_lr: f64,
    /// Pnet's BCE over the minibatch: summed (the author's code) or averaged.
    pub pnet_loss: PnetLoss,
    /// Qnet's optimiser, one per stream.
    pub qnet_rmsprop: RmsPropConfig,
    /// TD errors are clipped to [-td_clip, td_clip] (1).
    pub td_clip: f32,
    /// C: the target nets are synced after every C episodes (1).
    pub target_sync_every: u64,
    /// Intrinsic (a reward table) or direct reward.
    pub reward: RewardMode,
    /// Seeds the initial weights and every episode's sampling.
    pub seed: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            frame_size: PAPER_FRAME_SIZE,
            replays_per_episode: 10,
            minibuffer_size: 2000,
            minibatch_size: 25,
            gamma: 0.9,
            pnet_lr: 0.00025,
            pnet_loss: PnetLoss::Sum,
            qnet_rmsprop: RmsPropConfig::default(),
            td_clip: 1.0,
            target_sync_every: 1,
            reward: RewardMode::default(),
            seed: 0,
        }
    }
}

impl TrainConfig {
    /// Refuses settings the learning phase cannot run with, naming the setting.
    pub fn validate(&self) -> Result<()> {
        TrunkDims::new(self.frame_size)?;
        if self.frame_size > MAX_FRAME_SIZE {
            return Err(LearnerError::Config(format!(
                "frame_size {} is larger than the supported {MAX_FRAME_SIZE}",
                self.frame_size
            )));
        }
        if let RewardMode::Intrinsic { table, .. } = &self.reward {
            if table.by_correct.iter().any(|r| !r.is_finite()) {
                return Err(LearnerError::Config(format!(
                    "reward table values must be finite, got {:?}",
                    table.by_correct
                )));
            }
        }
        if !self.gamma.is_finite() {
            return Err(LearnerError::Config("gamma must be finite".into()));
        }
        let bad = |msg: String| Err(LearnerError::Config(msg));
        if self.replays_per_episode == 0 {
            return bad("replays_per_episode must be at least 1".into());
        }
        if self.minibatch_size == 0 || self.minibuffer_size < self.minibatch_size {
            return bad(format!(
                "minibatch_size ({}) must be at least 1 and at most minibuffer_size ({})",
                self.minibatch_size, self.minibuffer_size
            ));
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return bad(format!("gamma must be in [0, 1], got {}", self.gamma));
        }
        if self.target_sync_every == 0 {
            return bad("target_sync_every must be at least 1".into());
        }
        if self.td_clip.is_nan() || self.td_clip <= 0.0 {
            return bad(format!("td_clip must be positive, got {}", self.td_clip));
        }
        if !(self.pnet_lr > 0.0 && self.qnet_rmsprop.lr > 0.0 && self.qnet_rmsprop.epsilon > 0.0) {
            return bad("learning rates and the RMSprop epsilon must be positive".into());
        }
        if !(0.0..1.0).contains(&self.qnet_rmsprop.decay) {
            return bad(format!("qnet_rmsprop.decay must be in [0, 1), got {}", self.qnet_rmsprop.decay));
        }
        Ok(())
    }

    /// Transition updates per model per episode: n x |B| (20,000 in the paper).
    pub fn transitions_per_episode(&self) -> usize {
        self.replays_per_episode * self.minibuffer_size
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers() {
        let c = TrainConfig::default();
        assert_eq!((c.replays_per_episode, c.minibuffer_size, c.minibatch_size), (10, 2000, 25));
        assert_eq!((c.gamma, c.pnet_lr, c.td_clip, c.target_sync_every), (0.9, 0.00025, 1.0, 1));
        assert_eq!(c.qnet_rmsprop, RmsPropConfig { lr: 0.00025, decay: 0.95, epsilon: 0.01 });
        assert_eq!(c.transitions_per_episode(), 20_000);
        assert_eq!(c.pnet_loss, PnetLoss::Sum);
        assert_eq!(c.reward.rounding(), Some(hri_common::reward::Rounding::OneDecimal));
        c.validate().unwrap();
        // Missing keys keep the paper's values, these two as well (a version 1
        // checkpoint is upgraded before it is read: checkpoint.rs).
        let partial: TrainConfig = serde_json::from_str(
            r#"{"reward": {"kind": "intrinsic", "table": {"by_correct": [-0.1, 0.0, 0.0, 1.0]}}}"#,
        )
        .unwrap();
        assert_eq!(partial, TrainConfig::default());
    }

    #[test]
    fn bad_settings_are_named() {
        let c = TrainConfig { minibatch_size: 0, ..Default::default() };
        assert!(c.validate().unwrap_err().to_string().contains("minibatch_size"));
        let c = TrainConfig { frame_size: 64, ..Default::default() };
        assert!(c.validate().unwrap_err().to_string().contains("smallest size that works is 100"));
        let c = TrainConfig {
            reward: RewardMode::intrinsic(hri_common::reward::RewardTable::neutral_with_penalty(f32::NAN)),
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("finite"));
        let c: std::result::Result<TrainConfig, _> = serde_json::from_str(r#"{"gama": 0.9}"#);
        assert!(c.unwrap_err().to_string().contains("gama"));
    }
}
