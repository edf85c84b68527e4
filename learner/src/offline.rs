//! Offline training from a dataset folder, as the paper trained on its 14 days:
//! every recorded step goes into replay memory M, then M episodes of the
//! learning phase run, each followed by a checkpoint.

use crate::backend::{AnyBackend, BackendChoice, LearnerBackend};
use crate::checkpoint::{has_checkpoint, load_latest, save_checkpoint, Checkpoint};
use crate::config::TrainConfig;
use crate::error::{LearnerError, Result};
use crate::replay_memory::{InMemoryReplay, ReplayMemory};
use crate::stats::EpisodeStats;
use crate::trainer::Trainer;
use hri_common::dataset::DatasetReader;
use std::path::PathBuf;
use std::time::Instant;
use tracing::{info, info_span, warn};

/// What to train on, for how long, and where the checkpoints go.
#[derive(Debug, Clone)]
pub struct OfflineRun {
    pub dataset: PathBuf,
    pub out: PathBuf,
    /// Train until this many episodes are done (counting resumed ones).
    pub episodes: u64,
    pub config: TrainConfig,
    /// Continue from the newest checkpoint in `out`, if there is one.
    pub resume: bool,
    pub backend: BackendChoice,
}

/// The result of a run: per-episode statistics, resumed episodes included.
#[derive(Debug, Clone)]
pub struct OfflineOutcome {
    pub history: Vec<EpisodeStats>,
    pub resumed_from: Option<u64>,
    pub steps_in_memory: usize,
    pub checkpoint: Option<PathBuf>,
}

/// Loads every step of a dataset into an in-memory replay, logging progress.
pub fn load_dataset(path: &std::path::Path) -> Result<(InMemoryReplay, usize)> {
    let reader = DatasetReader::open(path)?;
    let frame_size = reader.manifest().frame_size;
    let mut memory = InMemoryReplay::new(reader.len().max(1));
    let started = Instant::now();
    for i in 0..reader.len() {
        memory.insert(reader.read_step(i)?)?;
        if (i + 1) % 1000 == 0 {
            info!(
                loaded = i + 1,
                of = reader.len(),
                elapsed_s = format!("{:.1}", started.elapsed().as_secs_f64()),
                "loading dataset"
            );
        }
    }
    Ok((memory, frame_size))
}

pub fn train_offline(run: &OfflineRun) -> Result<OfflineOutcome> {
    let span = info_span!("train_offline", dataset = %run.dataset.display());
    let _enter = span.enter();
    let (memory, frame_size) = load_dataset(&run.dataset)?;
    if frame_size != run.config.frame_size {
        return Err(LearnerError::Config(format!(
            "the dataset's frames are {frame_size}x{frame_size} but the configuration says frame_size = {}",
            run.config.frame_size
        )));
    }
    info!(steps = memory.len(), sampleable = memory.sampleable(), frame_size, "replay memory ready");

    let (mut trainer, mut history, resumed_from) = start_trainer(&run.out, &run.config, run.resume, &run.backend)?;
    let mut checkpoint = None;
    while trainer.progress().episodes_done < run.episodes {
        let stats = trainer.learning_phase(&memory)?;
        history.push(stats);
        let dir = save_progress(&run.out, &trainer, &run.config, &history)?;
        info!(episode = trainer.progress().episodes_done, of = run.episodes, checkpoint = %dir.display(), "checkpoint written");
        checkpoint = Some(dir);
    }
    Ok(OfflineOutcome { history, resumed_from, steps_in_memory: memory.len(), checkpoint })
}

/// A trainer for `config` on `choice`'s backend: resumed from the newest
/// checkpoint in `out` when `resume` (refusing one trained with another
/// configuration; one written by the other backend loads), fresh otherwise.
/// Returns it, the history so far and the episode resumed from.
pub fn start_trainer(
    out: &std::path::Path,
    config: &TrainConfig,
    resume: bool,
    choice: &BackendChoice,
) -> Result<(Trainer<AnyBackend>, Vec<EpisodeStats>, Option<u64>)> {
    let mut backend = AnyBackend::new(choice, config.frame_size, config.seed)?;
    match if resume { load_latest(out)? } else { None } {
        Some(ckpt) => {
            if &ckpt.config != config {
                return Err(LearnerError::Config(format!(
                    "the checkpoint in {} was trained with another configuration; resume with the same settings or choose a new --out",
                    out.display()
                )));
            }
            if ckpt.backend != backend.name() {
                warn!(saved_by = %ckpt.backend, now = backend.name(), "resuming a checkpoint written by another backend");
            }
            backend.import_state(&ckpt.state, &out.display().to_string())?;
            let done = ckpt.progress.episodes_done;
            info!(episodes_done = done, "resumed from checkpoint");
            Ok((Trainer::resume(backend, config.clone(), ckpt.progress)?, ckpt.history, Some(done)))
        }
        None => {
            if !resume && has_checkpoint(out) {
                warn!(out = %out.display(), "the output folder holds checkpoints; they will be overwritten (use --resume to continue them)");
            }
            Ok((Trainer::new(backend, config.clone())?, Vec::new(), None))
        }
    }
}

/// Writes the trainer's state as the next checkpoint in `out`; returns its folder.
pub fn save_progress<B: LearnerBackend>(
    out: &std::path::Path,
    trainer: &Trainer<B>,
    config: &TrainConfig,
    history: &[EpisodeStats],
) -> Result<PathBuf> {
    let ckpt = Checkpoint {
        backend: trainer.backend().name().to_string(),
        progress: trainer.progress(),
        config: config.clone(),
        history: history.to_vec(),
        state: trainer.backend().export_state()?,
    };
    save_checkpoint(out, &ckpt)
}
