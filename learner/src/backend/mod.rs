//! The one seam between Algorithm 1 and a tensor library.
//!
//! The trainer ([`crate::trainer`]) owns the algorithm: sampling, minibatch
//! walk, rewards, Bellman targets, target sync, statistics. A backend owns the
//! tensors: forward passes, backward passes and optimiser steps, and weight
//! import/export as backend-neutral [`TensorMap`]s with the names of
//! `hri_common::model::weights`. The candle backend is the default; the libtorch
//! backend (feature `tch`) implements the same trait without a second copy of
//! the algorithm; [`choice`] picks one at run time.

pub mod candle;
pub mod choice;
#[cfg(feature = "tch")]
pub mod libtorch;

pub use choice::{AnyBackend, BackendChoice, BackendKind};

use crate::config::{AdamConfig, PnetLoss, RmsPropConfig};
use crate::error::Result;
use crate::replay_memory::Transition;
use hri_common::model::{Stream, TensorMap};
use hri_common::{State, NUM_ACTIONS, NUM_EVENTS};

/// All state a backend needs to resume exactly: nets, target nets, optimiser state.
#[derive(Debug, Clone, PartialEq)]
pub struct BackendState {
    pub pnet: TensorMap,
    pub qnet: TensorMap,
    pub qnet_target: TensorMap,
    /// Optimiser accumulators, e.g. `gray/g/c1.weight`; empty for plain SGD.
    pub optimiser: TensorMap,
}

/// Forward, backward and optimiser steps of Pnet and the two Qnet streams.
pub trait LearnerBackend {
    /// A minibatch in the backend's own memory, uploaded once and used by every call.
    type Batch;

    fn name(&self) -> &'static str;

    /// What decides this backend's floating-point results besides its code:
    /// its name and the threads its kernels split sums over. Two runs with
    /// the same numerics on one machine give the same bits, which a Pnet tape
    /// relies on ([`crate::pnet_tape`]); another machine's CPU may pick other
    /// kernels, and CUDA's are not made deterministic.
    fn numerics(&self) -> String {
        self.name().to_string()
    }

    /// Copies a minibatch's states, actions and events into backend tensors
    /// (the next states go to [`LearnerBackend::target_max_q`] instead).
    fn upload(&self, transitions: &[&Transition]) -> Result<Self::Batch>;

    /// One SGD step of Pnet on BCE(e, Pnet(s, a)), averaged over the events
    /// and reduced over the minibatch by `loss`; returns the mean BCE (per
    /// transition and event) before the step, whatever the reduction, so
    /// that losses compare across settings.
    fn pnet_sgd_step(&mut self, batch: &Self::Batch, lr: f64, loss: PnetLoss) -> Result<f32>;

    /// One Adam step of Pnet on the BCE averaged over the minibatch and the
    /// events (the frame ceiling's optimiser; the first call starts Adam's
    /// moments at zero); returns the mean BCE before the step.
    fn pnet_adam_step(&mut self, batch: &Self::Batch, adam: &AdamConfig) -> Result<f32>;

    /// ê(t+1) = Pnet(s, a) for each transition.
    fn pnet_predict(&self, batch: &Self::Batch) -> Result<Vec<[f32; NUM_EVENTS]>>;

    /// `max_a Q_target(s, a)` of one stream for each of `states` (the next
    /// states s(t+1) of transitions; [`crate::target_cache`] batches them).
    fn target_max_q(&self, stream: Stream, states: &[&State]) -> Result<Vec<f32>>;

    /// One optimiser step of one stream on `(B_k - Q(s_k, a_k))²` with the TD
    /// error clipped to `[-td_clip, td_clip]` and summed over the minibatch (as
    /// DQN does); returns `Q(s, ·)` before the step.
    fn qnet_step(
        &mut self,
        stream: Stream,
        batch: &Self::Batch,
        targets: &[f32],
        td_clip: f32,
        rmsprop: &RmsPropConfig,
    ) -> Result<Vec<[f32; NUM_ACTIONS]>>;

    /// θ̂ ← θ for both streams.
    fn sync_target(&mut self) -> Result<()>;

    fn export_state(&self) -> Result<BackendState>;

    /// Replaces everything with `state`; `source_name` names it in errors.
    fn import_state(&mut self, state: &BackendState, source_name: &str) -> Result<()>;
}

/// Checks, on any backend, that a Pnet step on the loss summed over a
/// minibatch of 25 moves every weight 25 times as far as the step on the
/// mean (the same gradient, scaled: `PnetLoss::Sum` is the author's update),
/// and that both report the same mean BCE. The candle test is below, the
/// libtorch one beside its backend.
#[cfg(test)]
pub(crate) fn check_summed_pnet_loss_is_25_times_the_mean<B: LearnerBackend>(new_backend: impl Fn() -> B, size: usize) {
    use crate::replay_memory::{StepKey, Transition};
    use hri_common::{Action, Events, State};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let transitions: Vec<Transition> = (0..25u32)
        .map(|i| {
            let mut state = State::blank(size);
            rng.fill(state.gray.as_mut_slice());
            rng.fill(state.depth.as_mut_slice());
            let state = std::sync::Arc::new(state);
            Transition {
                key: StepKey { stream: 0, episode: 0, index: i },
                state: state.clone(),
                action: Action::from_index(i as usize % 4).unwrap(),
                events: Events { handshake: i % 7 == 0, eye_contact: i % 2 == 0, smile: i % 3 == 0 },
                terminal: true,
                next_state: None,
            }
        })
        .collect();
    let batch: Vec<&Transition> = transitions.iter().collect();
    let (mut mean, mut sum) = (new_backend(), new_backend());
    let before = mean.export_state().unwrap().pnet;
    // One step from the same weights: Δ = -lr ∇L exactly, so the ratio holds at
    // any rate; this one makes the steps large beside f32's rounding of a weight.
    let lr = 0.01;
    let loss_mean = mean.pnet_sgd_step(&mean.upload(&batch).unwrap(), lr, PnetLoss::Mean).unwrap();
    let loss_sum = sum.pnet_sgd_step(&sum.upload(&batch).unwrap(), lr, PnetLoss::Sum).unwrap();
    assert_eq!(loss_mean, loss_sum, "both report the mean BCE before the step");
    let (after_mean, after_sum) = (mean.export_state().unwrap().pnet, sum.export_state().unwrap().pnet);
    let mut checked = 0;
    for (name, t0) in &before {
        let (m, s) = (&after_mean[name], &after_sum[name]);
        for ((w0, wm), ws) in t0.data.iter().zip(&m.data).zip(&s.data) {
            let (dm, ds) = (wm - w0, ws - w0);
            // Steps too small beside f32's rounding of the weight are skipped.
            if dm.abs() < 1e-4 * w0.abs().max(1e-2) {
                continue;
            }
            let ratio = ds / dm;
            assert!((ratio - 25.0).abs() < 0.25, "{name}: summed step {ds:e} vs mean step {dm:e} (ratio {ratio})");
            checked += 1;
        }
    }
    assert!(checked > 1000, "only {checked} weights moved measurably");
}
