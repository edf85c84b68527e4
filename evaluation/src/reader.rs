//! The net a frame ceiling or a label probe trains: the paper's Pnet, on any
//! learner backend, or a stronger reader of the same 8 gray frames.
//!
//! The label probe asks whether the paper's net reads a situation from the
//! frames. When it does not, two causes are possible: the frames do not
//! hold the situation, or they hold it and the paper's net does not pick it
//! up. A net that sees the frames at full resolution tells the two apart:
//! if it reads the situation, the frames hold it. [`ReaderKind::Vgg`] is that
//! net ([`vgg`], libtorch only).

use crate::error::{EvalError, Result};
use hri_common::NUM_EVENTS;
#[cfg(feature = "tch")]
use hri_learner::backend::BackendKind;
use hri_learner::backend::{AnyBackend, BackendChoice, BackendState, LearnerBackend};
use hri_learner::config::AdamConfig;
use hri_learner::replay_memory::Transition;
use serde::{Deserialize, Serialize};

#[cfg(feature = "tch")]
pub mod vgg;

/// Which net reads the frames (`hri-frame-ceiling --reader`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ReaderKind {
    /// The paper's Pnet: C1 16x9x9 at stride 3, C2 and C3 32x5x5, each with
    /// a 2x2 max-pool, FC1 256, the action stream AC1 256, FC2 128.
    #[default]
    Paper,
    /// A stronger reader (libtorch only): five 3x3 convolutions at stride 1,
    /// 16, 32, 64, 64 and 128 filters, each followed by batch norm, ReLU and a
    /// 2x2 max-pool, then FC 512 beside the paper's action stream and FC2.
    /// Nothing is strided before the first pool, so a feature of 2-3 pixels
    /// (a phone at 6 m) reaches its own units, where the paper's C1 sums
    /// 9x9 patches every 3 pixels into 16 filters and pools them to 6x6-pixel
    /// cells; five layers see up to 94 pixels, a person with their
    /// surroundings. It costs about 13 times the paper's net per step
    /// (14 against 1.1 ms a state, forward and backward, on this machine's
    /// two cores).
    Vgg,
}

impl ReaderKind {
    /// What the net is, for a table's header.
    pub fn describe(self) -> &'static str {
        match self {
            ReaderKind::Paper => "Pnet (the paper's architecture",
            ReaderKind::Vgg => "a stronger reader (five 3x3 convolutions at stride 1 with batch norm, 16-128 filters",
        }
    }
}

/// What the ceiling's training loop needs of a net.
pub trait Reader {
    /// The tensor library and what decides its floating-point results.
    fn numerics(&self) -> String;
    /// One Adam step on the BCE of the three outputs, averaged over `batch`
    /// and the outputs; returns the loss before the step.
    fn adam_step(&mut self, batch: &[&Transition], adam: &AdamConfig) -> Result<f32>;
    /// The three outputs (probabilities) for each of `batch`.
    fn predict(&self, batch: &[&Transition]) -> Result<Vec<[f32; NUM_EVENTS]>>;
    /// Keeps a copy of the weights as they are now (the best round's).
    fn keep_best(&mut self) -> Result<()>;
    /// Goes back to the weights [`Reader::keep_best`] last kept, if any.
    fn restore_best(&mut self) -> Result<()>;
}

/// The net `kind` on `backend`, initialised from `seed`.
pub fn open(kind: ReaderKind, backend: &BackendChoice, frame_size: usize, seed: u64) -> Result<Box<dyn Reader>> {
    match kind {
        ReaderKind::Paper => Ok(Box::new(PaperPnet { net: AnyBackend::new(backend, frame_size, seed)?, best: None })),
        ReaderKind::Vgg => open_vgg(backend, frame_size, seed),
    }
}

#[cfg(feature = "tch")]
fn open_vgg(backend: &BackendChoice, frame_size: usize, seed: u64) -> Result<Box<dyn Reader>> {
    if backend.kind != BackendKind::Tch {
        return Err(EvalError::Config("--reader vgg is written for libtorch: add --backend tch".into()));
    }
    Ok(Box::new(vgg::VggReader::new(frame_size, seed, &backend.device)?))
}

#[cfg(not(feature = "tch"))]
fn open_vgg(_: &BackendChoice, _: usize, _: u64) -> Result<Box<dyn Reader>> {
    Err(EvalError::Config(
        "--reader vgg needs libtorch: build hri-frame-ceiling with `--features tch` (see the guide, \"The libtorch backend\")"
            .into(),
    ))
}

/// The paper's Pnet on one of the learner's backends.
struct PaperPnet {
    net: AnyBackend,
    best: Option<BackendState>,
}

impl Reader for PaperPnet {
    fn numerics(&self) -> String {
        self.net.numerics()
    }

    fn adam_step(&mut self, batch: &[&Transition], adam: &AdamConfig) -> Result<f32> {
        let uploaded = self.net.upload(batch)?;
        Ok(self.net.pnet_adam_step(&uploaded, adam)?)
    }

    fn predict(&self, batch: &[&Transition]) -> Result<Vec<[f32; NUM_EVENTS]>> {
        Ok(self.net.pnet_predict(&self.net.upload(batch)?)?)
    }

    fn keep_best(&mut self) -> Result<()> {
        self.best = Some(self.net.export_state()?);
        Ok(())
    }

    fn restore_best(&mut self) -> Result<()> {
        if let Some(state) = &self.best {
            self.net.import_state(state, "the best round's weights")?;
        }
        Ok(())
    }
}
