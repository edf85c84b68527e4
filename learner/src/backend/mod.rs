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

use crate::config::RmsPropConfig;
use crate::error::Result;
use crate::replay_memory::Transition;
use hri_common::model::{Stream, TensorMap};
use hri_common::{NUM_ACTIONS, NUM_EVENTS};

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

    /// Copies a minibatch's states, next states, actions and events into backend tensors.
    /// A terminal transition's next state may be any state: its target ignores it.
    fn upload(&self, transitions: &[&Transition]) -> Result<Self::Batch>;

    /// One SGD step of Pnet on BCE(e, Pnet(s, a)) averaged over batch and events;
    /// returns the loss before the step.
    fn pnet_sgd_step(&mut self, batch: &Self::Batch, lr: f64) -> Result<f32>;

    /// ê(t+1) = Pnet(s, a) for each transition.
    fn pnet_predict(&self, batch: &Self::Batch) -> Result<Vec<[f32; NUM_EVENTS]>>;

    /// `max_a Q_target(s', a)` of one stream for each transition.
    fn target_max_q(&self, stream: Stream, batch: &Self::Batch) -> Result<Vec<f32>>;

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
