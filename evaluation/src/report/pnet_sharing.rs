//! One Pnet per seed: the protocol's intrinsic models differ only in the
//! reward table, so they train the same Pnet ([`hri_learner::pnet_tape`] says
//! why that is exact). The first of them to train an episode records a tape
//! into its checkpoint; a later one replays it instead of training Pnet
//! again, when the tape applies (same settings, backend, episode and starting
//! Pnet) and the recorder's Pnet file is the one the tape ended with.
//! Otherwise, or when the trainer refuses the tape (its minibatches hold
//! other transitions), the model trains its own Pnet and records a tape in turn.

use crate::error::Result;
use crate::protocol::ModelSpec;
use crate::report::model_dir;
use hri_common::model::weights::load_weights;
use hri_common::model::TensorMap;
use hri_learner::backend::LearnerBackend;
use hri_learner::checkpoint::{episode_dir, PNET_FILE};
use hri_learner::pnet_tape::{fingerprint, PnetTape};
use hri_learner::trainer::Trainer;
use std::path::Path;
use tracing::{info, warn};

/// A tape the next episode of `trainer` can replay, from the first of
/// `recorders` (the models before it in the protocol) that has one that
/// applies: the recorder's name, the tape and the recorder's Pnet after it.
pub fn find_tape<B: LearnerBackend>(
    out: &Path,
    recorders: &[ModelSpec],
    seed: u64,
    trainer: &Trainer<B>,
) -> Result<Option<(String, PnetTape, TensorMap)>> {
    let episode = trainer.progress().episodes_done + 1;
    let now = fingerprint(&trainer.backend().export_state()?.pnet);
    for recorder in recorders {
        let ckpt = episode_dir(&model_dir(out, &recorder.name, seed), episode);
        let tape = match PnetTape::load(&ckpt) {
            Ok(Some(tape)) => tape,
            Ok(None) => continue,
            Err(e) => {
                warn!(recorder = %recorder.name, episode, error = %e, "skipping an unreadable Pnet tape");
                continue;
            }
        };
        if let Err(why) = tape.applies_to(trainer.config(), &trainer.backend().numerics(), episode, now) {
            info!(recorder = %recorder.name, episode, why, "not replaying this Pnet tape");
            continue;
        }
        let pnet = match load_weights(&ckpt.join(PNET_FILE)) {
            Ok((_, pnet)) => pnet,
            Err(e) => {
                warn!(recorder = %recorder.name, episode, error = %e, "its Pnet file is unreadable; not replaying its tape");
                continue;
            }
        };
        if fingerprint(&pnet) != tape.pnet_after {
            warn!(recorder = %recorder.name, episode, "its Pnet file is not the one its tape ended with; not replaying it");
            continue;
        }
        return Ok(Some((recorder.name.clone(), tape, pnet)));
    }
    Ok(None)
}
