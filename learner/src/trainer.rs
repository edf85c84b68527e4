//! The learning phase of Algorithm 1 (lines 13-23), written once over any
//! [`LearnerBackend`] and any [`ReplayMemory`].
//!
//! Per episode: n replays; each samples a minibuffer B of |B| transitions from
//! M (uniform, without replacement) and walks it in a shuffled order in
//! minibatches of |m|, so no transition repeats within a minibuffer. Per
//! minibatch: one SGD step of Pnet on BCE; rewards from the *updated* Pnet (or
//! the direct reward); for each Qnet stream, Bellman targets from the target
//! net and one RMSprop step. After every C episodes the target nets are synced.
//!
//! Randomness: episode e's sampling uses a ChaCha stream seeded by (seed, e),
//! so a run resumed from a checkpoint at an episode boundary draws exactly what
//! the uninterrupted run would have drawn.

use crate::backend::LearnerBackend;
use crate::bellman::bellman_targets;
use crate::config::TrainConfig;
use crate::error::Result;
use crate::replay_memory::{ReplayMemory, Transition};
use crate::stats::{EpisodeStats, StatsAccumulator};
use hri_common::model::Stream;
use hri_common::reward::{direct_reward, RewardMode};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::Instant;
use tracing::{debug, info, info_span};

/// Where training stands: what a checkpoint must restore besides the tensors.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct TrainerProgress {
    pub episodes_done: u64,
    pub minibatches_done: u64,
    pub transitions_done: u64,
}

pub struct Trainer<B: LearnerBackend> {
    backend: B,
    config: TrainConfig,
    progress: TrainerProgress,
}

/// The shuffled walk through a minibuffer of `len` transitions: chunks of
/// `batch` positions, each position exactly once (the last chunk may be shorter).
pub fn minibatch_plan(len: usize, batch: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..len).collect();
    order.shuffle(rng);
    order.chunks(batch.max(1)).map(|c| c.to_vec()).collect()
}

/// The RNG of one episode's learning phase.
fn episode_rng(seed: u64, episode: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(episode);
    rng
}

impl<B: LearnerBackend> Trainer<B> {
    pub fn new(backend: B, config: TrainConfig) -> Result<Trainer<B>> {
        config.validate()?;
        Ok(Trainer { backend, config, progress: TrainerProgress::default() })
    }

    /// A trainer that continues from `progress` (restored with the backend's state).
    pub fn resume(backend: B, config: TrainConfig, progress: TrainerProgress) -> Result<Trainer<B>> {
        config.validate()?;
        Ok(Trainer { backend, config, progress })
    }

    pub fn backend(&self) -> &B {
        &self.backend
    }

    pub fn config(&self) -> &TrainConfig {
        &self.config
    }

    pub fn progress(&self) -> TrainerProgress {
        self.progress
    }

    /// Runs one episode's learning phase on `memory` and returns its statistics.
    pub fn learning_phase<R: ReplayMemory + ?Sized>(&mut self, memory: &R) -> Result<EpisodeStats> {
        let episode = self.progress.episodes_done + 1;
        let span = info_span!("learning_phase", episode, backend = self.backend.name());
        let _enter = span.enter();
        let started = Instant::now();
        let mut rng = episode_rng(self.config.seed, episode);
        let mut acc = StatsAccumulator::default();
        for replay in 1..=self.config.replays_per_episode {
            let buffer = memory.sample_minibuffer(self.config.minibuffer_size, &mut rng)?;
            for chunk in minibatch_plan(buffer.len(), self.config.minibatch_size, &mut rng) {
                let batch: Vec<&Transition> = chunk.iter().map(|&i| &buffer[i]).collect();
                self.minibatch_update(&batch, &mut acc)?;
            }
            info!(
                replay,
                of = self.config.replays_per_episode,
                minibuffer = buffer.len(),
                elapsed_s = format!("{:.1}", started.elapsed().as_secs_f64()),
                "replay done"
            );
        }
        if episode.is_multiple_of(self.config.target_sync_every) {
            self.backend.sync_target()?;
            debug!("target nets synced");
        }
        self.progress.episodes_done = episode;
        let mut stats = acc.finish(episode, started.elapsed().as_secs_f64());
        stats.backend = Some(self.backend.name().to_string());
        info!(
            transitions = stats.transitions,
            pnet_loss = ?stats.pnet_loss,
            pnet_accuracy = ?stats.pnet_accuracy_all,
            td_gray = stats.mean_abs_td_error[0],
            td_depth = stats.mean_abs_td_error[1],
            max_q_gray = stats.mean_max_q[0],
            max_q_depth = stats.mean_max_q[1],
            mean_reward = stats.mean_reward,
            seconds = format!("{:.1}", stats.seconds),
            "episode learned"
        );
        Ok(stats)
    }

    fn minibatch_update(&mut self, batch: &[&Transition], acc: &mut StatsAccumulator) -> Result<()> {
        let cfg = &self.config;
        let uploaded = self.backend.upload(batch)?;
        let actions: Vec<_> = batch.iter().map(|t| t.action).collect();
        let terminal: Vec<bool> = batch.iter().map(|t| t.terminal).collect();
        let rewards: Vec<f32> = match cfg.reward {
            RewardMode::Intrinsic { table } => {
                let loss = self.backend.pnet_sgd_step(&uploaded, cfg.pnet_lr)?;
                // Algorithm 1 line 20: rewards from the Pnet just updated.
                let predicted = self.backend.pnet_predict(&uploaded)?;
                let events: Vec<_> = batch.iter().map(|t| t.events).collect();
                acc.pnet(loss, &predicted, &events);
                predicted.iter().zip(&events).map(|(p, e)| table.reward(*p, *e)).collect()
            }
            RewardMode::Direct => batch.iter().map(|t| direct_reward(t.action, t.events)).collect(),
        };
        for (i, stream) in Stream::BOTH.into_iter().enumerate() {
            let next_max = self.backend.target_max_q(stream, &uploaded)?;
            let targets = bellman_targets(&rewards, &terminal, &next_max, cfg.gamma);
            let q = self.backend.qnet_step(stream, &uploaded, &targets, cfg.td_clip, &cfg.qnet_rmsprop)?;
            acc.qnet(i, &q, &actions, &targets);
        }
        acc.minibatch(&actions, &rewards);
        self.progress.minibatches_done += 1;
        self.progress.transitions_done += batch.len() as u64;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn minibatches_within_a_minibuffer_never_repeat_a_transition() {
        let mut rng = episode_rng(1, 1);
        for (len, batch) in [(2000, 25), (101, 25), (7, 3), (1, 25)] {
            let plan = minibatch_plan(len, batch, &mut rng);
            let mut seen = HashSet::new();
            for chunk in &plan {
                assert!(chunk.len() <= batch);
                for &i in chunk {
                    assert!(seen.insert(i), "position {i} repeated");
                }
            }
            assert_eq!(seen.len(), len, "every transition of the minibuffer is visited");
            assert_eq!(plan.len(), len.div_ceil(batch));
        }
    }

    #[test]
    fn episodes_draw_different_but_reproducible_streams() {
        let a: Vec<Vec<usize>> = minibatch_plan(50, 10, &mut episode_rng(3, 1));
        let b: Vec<Vec<usize>> = minibatch_plan(50, 10, &mut episode_rng(3, 1));
        let c: Vec<Vec<usize>> = minibatch_plan(50, 10, &mut episode_rng(3, 2));
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
