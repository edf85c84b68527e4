//! Which backend a run trains with, chosen at run time (`--backend`,
//! `--device`): [`AnyBackend`] puts either behind the one [`LearnerBackend`]
//! seam, so the trainer, the checkpoints and the commands are written once.

use super::candle::{CandleBackend, CandleBatch};
use super::{BackendState, LearnerBackend};
use crate::config::{AdamConfig, PnetLoss, RmsPropConfig};
use crate::error::{LearnerError, Result};
use crate::replay_memory::Transition;
use hri_common::model::Stream;
use hri_common::{State, NUM_ACTIONS, NUM_EVENTS};
use serde::{Deserialize, Serialize};

/// A tensor library the learner can train with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackendKind {
    /// Pure Rust, nothing to install (the default).
    #[default]
    Candle,
    /// libtorch through tch: needs the `tch` cargo feature and libtorch 2.13.
    Tch,
}

impl std::str::FromStr for BackendKind {
    type Err = LearnerError;
    fn from_str(s: &str) -> Result<BackendKind> {
        match s {
            "candle" => Ok(BackendKind::Candle),
            "tch" => Ok(BackendKind::Tch),
            other => Err(LearnerError::Config(format!("unknown backend {other:?}: use candle or tch"))),
        }
    }
}

/// The backend and the device it runs on (`cpu`, `cuda`, `cuda:N`; candle runs on the CPU only).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BackendChoice {
    pub kind: BackendKind,
    pub device: String,
}

impl Default for BackendChoice {
    fn default() -> Self {
        BackendChoice { kind: BackendKind::Candle, device: "cpu".into() }
    }
}

/// Whether this build has the libtorch backend.
pub const HAS_TCH: bool = cfg!(feature = "tch");

/// Either backend. A process holds one, so the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
pub enum AnyBackend {
    Candle(CandleBackend),
    #[cfg(feature = "tch")]
    Tch(super::libtorch::TchBackend),
}

pub enum AnyBatch {
    Candle(CandleBatch),
    #[cfg(feature = "tch")]
    Tch(super::libtorch::TchBatch),
}

impl AnyBackend {
    /// Fresh nets of `choice` at `frame_size`, initialised from `seed` (the same
    /// initial weights whichever backend).
    pub fn new(choice: &BackendChoice, frame_size: usize, seed: u64) -> Result<AnyBackend> {
        match choice.kind {
            BackendKind::Candle => {
                if choice.device != "cpu" {
                    return Err(LearnerError::Config(format!(
                        "the candle backend runs on the CPU only (asked for {}); use --backend tch for CUDA",
                        choice.device
                    )));
                }
                Ok(AnyBackend::Candle(CandleBackend::new(frame_size, seed)?))
            }
            #[cfg(feature = "tch")]
            BackendKind::Tch => {
                let device = super::libtorch::parse_device(&choice.device)?;
                Ok(AnyBackend::Tch(super::libtorch::TchBackend::new(frame_size, seed, device)?))
            }
            #[cfg(not(feature = "tch"))]
            BackendKind::Tch => Err(LearnerError::Config(
                "this build has no libtorch backend: build with `--features tch` after the setup in docs/guide.md \
                 (\"The libtorch backend\")"
                    .into(),
            )),
        }
    }
}

/// Calls `$body` with `$b` bound to the inner backend.
macro_rules! each {
    ($self:expr, $b:ident => $body:expr) => {
        match $self {
            AnyBackend::Candle($b) => $body,
            #[cfg(feature = "tch")]
            AnyBackend::Tch($b) => $body,
        }
    };
}

/// Calls `$body` with the backend and the batch of the same kind.
macro_rules! with_batch {
    ($self:expr, $batch:expr, $b:ident, $x:ident => $body:expr) => {
        match ($self, $batch) {
            (AnyBackend::Candle($b), AnyBatch::Candle($x)) => $body,
            #[cfg(feature = "tch")]
            (AnyBackend::Tch($b), AnyBatch::Tch($x)) => $body,
            #[allow(unreachable_patterns)]
            _ => Err(LearnerError::Config("a minibatch was used with another backend than its own".into())),
        }
    };
}

impl LearnerBackend for AnyBackend {
    type Batch = AnyBatch;

    fn name(&self) -> &'static str {
        each!(self, b => b.name())
    }

    fn numerics(&self) -> String {
        each!(self, b => b.numerics())
    }

    fn upload(&self, transitions: &[&Transition]) -> Result<AnyBatch> {
        match self {
            AnyBackend::Candle(b) => Ok(AnyBatch::Candle(b.upload(transitions)?)),
            #[cfg(feature = "tch")]
            AnyBackend::Tch(b) => Ok(AnyBatch::Tch(b.upload(transitions)?)),
        }
    }

    fn pnet_sgd_step(&mut self, batch: &AnyBatch, lr: f64, loss: PnetLoss) -> Result<f32> {
        with_batch!(self, batch, b, x => b.pnet_sgd_step(x, lr, loss))
    }

    fn pnet_adam_step(&mut self, batch: &AnyBatch, adam: &AdamConfig) -> Result<f32> {
        with_batch!(self, batch, b, x => b.pnet_adam_step(x, adam))
    }

    fn pnet_predict(&self, batch: &AnyBatch) -> Result<Vec<[f32; NUM_EVENTS]>> {
        with_batch!(self, batch, b, x => b.pnet_predict(x))
    }

    fn target_max_q(&self, stream: Stream, states: &[&State]) -> Result<Vec<f32>> {
        each!(self, b => b.target_max_q(stream, states))
    }

    fn qnet_step(
        &mut self,
        stream: Stream,
        batch: &AnyBatch,
        targets: &[f32],
        td_clip: f32,
        rmsprop: &RmsPropConfig,
    ) -> Result<Vec<[f32; NUM_ACTIONS]>> {
        with_batch!(self, batch, b, x => b.qnet_step(stream, x, targets, td_clip, rmsprop))
    }

    fn sync_target(&mut self) -> Result<()> {
        each!(self, b => b.sync_target())
    }

    fn export_state(&self) -> Result<BackendState> {
        each!(self, b => b.export_state())
    }

    fn import_state(&mut self, state: &BackendState, source_name: &str) -> Result<()> {
        each!(self, b => b.import_state(state, source_name))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choices_are_parsed_and_refused_by_name() {
        assert_eq!("tch".parse::<BackendKind>().unwrap(), BackendKind::Tch);
        assert!("torch".parse::<BackendKind>().unwrap_err().to_string().contains("use candle or tch"));
        let gpu = BackendChoice { kind: BackendKind::Candle, device: "cuda".into() };
        assert!(AnyBackend::new(&gpu, 100, 0).err().unwrap().to_string().contains("CPU only"));
        let tch = BackendChoice { kind: BackendKind::Tch, device: "cpu".into() };
        match AnyBackend::new(&tch, 100, 0) {
            Ok(b) => assert!(HAS_TCH && b.name() == expected_tch_cpu_name(), "{}", b.name()),
            Err(e) => assert!(!HAS_TCH && e.to_string().contains("--features tch"), "{e}"),
        }
    }

    /// The name of a tch CPU backend in the layout this process's environment picks.
    fn expected_tch_cpu_name() -> &'static str {
        #[cfg(feature = "tch")]
        {
            use super::super::libtorch::TchLayout;
            match TchLayout::for_device(tch::Device::Cpu) {
                TchLayout::ChannelsLast => "tch-cpu-channels-last",
                TchLayout::Nchw => "tch-cpu",
            }
        }
        #[cfg(not(feature = "tch"))]
        "no tch in this build"
    }

    #[cfg(feature = "tch")]
    #[test]
    fn tch_devices_are_parsed_and_a_missing_gpu_is_named() {
        let on =
            |device: &str| AnyBackend::new(&BackendChoice { kind: BackendKind::Tch, device: device.into() }, 100, 0);
        assert!(on("gpu0").err().unwrap().to_string().contains("use cpu, cuda or cuda:N"));
        let gpus = tch::Cuda::device_count();
        match on(&format!("cuda:{gpus}")) {
            Err(e) => assert!(e.to_string().contains(&format!("sees {gpus} CUDA device(s)")), "{e}"),
            Ok(_) => panic!("cuda:{gpus} is past the last of {gpus} devices"),
        }
        if gpus > 0 {
            assert_eq!(on("cuda").unwrap().name(), "tch-cuda");
        }
    }
}
