//! Checkpoints: everything needed to continue training exactly where it stopped.
//!
//! ```text
//! OUT/
//! ├── latest                      name of the newest complete checkpoint
//! └── checkpoints/
//!     └── episode-0003/
//!         ├── pnet.safetensors        Pnet (the weights format of hri_common::model::weights)
//!         ├── qnet.safetensors        the learning Qnet, version = episodes done
//!         ├── qnet_target.safetensors the target Qnet
//!         ├── optimiser.safetensors   RMSprop accumulators, `gray/g/...`, `depth/g2/...`
//!         └── trainer.json            progress counters, configuration, per-episode statistics
//! ```
//!
//! A checkpoint is written into a temporary folder and renamed into place, and
//! `latest` is replaced afterwards, so a crash at any point leaves the previous
//! checkpoint usable.

use crate::backend::BackendState;
use crate::config::TrainConfig;
use crate::error::{LearnerError, Result};
use crate::stats::EpisodeStats;
use crate::trainer::TrainerProgress;
use hri_common::model::weights::{
    decode_tensors, encode_tensors, load_weights, save_weights, sync_dir, write_atomically,
};
use hri_common::model::{NetKind, WeightsMeta};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The file in a checkpoint folder's parent that names the newest complete checkpoint.
pub const LATEST_FILE: &str = "latest";
/// The folder, beside `latest`, holding one checkpoint folder per episode.
pub const CHECKPOINTS_DIR: &str = "checkpoints";
const TRAINER_FILE: &str = "trainer.json";
const OPTIMISER_FILE: &str = "optimiser.safetensors";
pub const PNET_FILE: &str = "pnet.safetensors";
pub const QNET_FILE: &str = "qnet.safetensors";
pub const QNET_TARGET_FILE: &str = "qnet_target.safetensors";
const FORMAT: &str = "hri-checkpoint";
/// 2: the configuration names `pnet_loss` and the intrinsic reward's
/// `rounding`. Version 1 files are read as what they ran with: the BCE
/// averaged over the minibatch and rewards rounded at 0.5 ([`upgrade_v1`]).
const FORMAT_VERSION: u32 = 2;

/// One checkpoint in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    pub backend: String,
    pub progress: TrainerProgress,
    pub config: TrainConfig,
    pub history: Vec<EpisodeStats>,
    pub state: BackendState,
}

#[derive(Serialize, Deserialize)]
struct TrainerFile {
    format: String,
    format_version: u32,
    backend: String,
    progress: TrainerProgress,
    config: TrainConfig,
    history: Vec<EpisodeStats>,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> LearnerError + '_ {
    move |source| LearnerError::Io { path: path.to_path_buf(), source }
}

fn bad(path: &Path, reason: impl Into<String>) -> LearnerError {
    LearnerError::Checkpoint { path: path.to_path_buf(), reason: reason.into() }
}

fn episode_name(episode: u64) -> String {
    format!("episode-{episode:04}")
}

/// The folder of the checkpoint written after `episode` episodes (every one is kept).
pub fn episode_dir(out: &Path, episode: u64) -> PathBuf {
    out.join(CHECKPOINTS_DIR).join(episode_name(episode))
}

/// Writes `ckpt` under `out` as `checkpoints/episode-NNNN` and points `latest` at it.
pub fn save_checkpoint(out: &Path, ckpt: &Checkpoint) -> Result<PathBuf> {
    let name = episode_name(ckpt.progress.episodes_done);
    let root = out.join(CHECKPOINTS_DIR);
    std::fs::create_dir_all(&root).map_err(io(&root))?;
    let tmp = root.join(format!("{name}.partial"));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(io(&tmp))?;
    }
    std::fs::create_dir_all(&tmp).map_err(io(&tmp))?;

    let frame_size = ckpt.config.frame_size;
    let version = ckpt.progress.episodes_done;
    save_weights(&tmp.join(PNET_FILE), WeightsMeta { net: NetKind::Pnet, version, frame_size }, &ckpt.state.pnet)?;
    save_weights(&tmp.join(QNET_FILE), WeightsMeta { net: NetKind::Qnet, version, frame_size }, &ckpt.state.qnet)?;
    save_weights(
        &tmp.join(QNET_TARGET_FILE),
        WeightsMeta { net: NetKind::Qnet, version, frame_size },
        &ckpt.state.qnet_target,
    )?;
    let meta = BTreeMap::from([("format".to_string(), "hri-optimiser".to_string())]);
    write_atomically(&tmp.join(OPTIMISER_FILE), &encode_tensors(meta, &ckpt.state.optimiser)?)?;
    let trainer = TrainerFile {
        format: FORMAT.into(),
        format_version: FORMAT_VERSION,
        backend: ckpt.backend.clone(),
        progress: ckpt.progress,
        config: ckpt.config.clone(),
        history: ckpt.history.clone(),
    };
    let json =
        serde_json::to_vec_pretty(&trainer).map_err(|e| bad(&tmp, format!("cannot encode {TRAINER_FILE}: {e}")))?;
    write_atomically(&tmp.join(TRAINER_FILE), &json)?;

    // A checkpoint of the same episode from an earlier run is moved aside, not
    // deleted, until `latest` no longer names it.
    let dir = root.join(&name);
    let old = root.join(format!("{name}.old"));
    if dir.exists() {
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(io(&old))?;
        }
        std::fs::rename(&dir, &old).map_err(io(&dir))?;
    }
    std::fs::rename(&tmp, &dir).map_err(io(&dir))?;
    sync_dir(&root)?;
    write_atomically(&out.join(LATEST_FILE), format!("{CHECKPOINTS_DIR}/{name}\n").as_bytes())?;
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(io(&old))?;
    }
    Ok(dir)
}

/// Whether `out` holds a checkpoint pointer at all (without reading it).
pub fn has_checkpoint(out: &Path) -> bool {
    out.join(LATEST_FILE).exists()
}

/// The folder of the newest complete checkpoint under `out`, if any.
pub fn latest_dir(out: &Path) -> Result<Option<PathBuf>> {
    let latest = out.join(LATEST_FILE);
    if !latest.exists() {
        return Ok(None);
    }
    let rel = std::fs::read_to_string(&latest).map_err(io(&latest))?;
    Ok(Some(out.join(rel.trim())))
}

/// The newest complete checkpoint under `out`, or `None` when there is none yet.
pub fn load_latest(out: &Path) -> Result<Option<Checkpoint>> {
    match latest_dir(out)? {
        Some(dir) => load_checkpoint(&dir).map(Some),
        None => Ok(None),
    }
}

/// Reads one checkpoint folder, checking every file.
pub fn load_checkpoint(dir: &Path) -> Result<Checkpoint> {
    let trainer_path = dir.join(TRAINER_FILE);
    let bytes = std::fs::read(&trainer_path).map_err(io(&trainer_path))?;
    let t = read_trainer_file(&bytes).map_err(|e| bad(&trainer_path, e))?;
    if t.format != FORMAT || t.format_version != FORMAT_VERSION {
        return Err(bad(
            &trainer_path,
            format!("format {:?} v{}, expected {FORMAT:?} v{FORMAT_VERSION}", t.format, t.format_version),
        ));
    }
    let net = |file: &str, kind: NetKind| -> Result<_> {
        let (meta, tensors) = load_weights(&dir.join(file))?;
        if meta.net != kind || meta.frame_size != t.config.frame_size || meta.version != t.progress.episodes_done {
            return Err(bad(
                &dir.join(file),
                format!(
                    "holds {} v{} at frame size {}, expected {} v{} at {}",
                    meta.net.name(),
                    meta.version,
                    meta.frame_size,
                    kind.name(),
                    t.progress.episodes_done,
                    t.config.frame_size
                ),
            ));
        }
        Ok(tensors)
    };
    let mut history = t.history;
    fill_recorded_backends(dir, &mut history);
    if history.len() as u64 != t.progress.episodes_done {
        return Err(bad(
            &trainer_path,
            format!("holds {} episode statistics for {} episodes done", history.len(), t.progress.episodes_done),
        ));
    }
    let opt_path = dir.join(OPTIMISER_FILE);
    let opt_bytes = std::fs::read(&opt_path).map_err(io(&opt_path))?;
    let (opt_meta, optimiser) = decode_tensors(&opt_bytes, &opt_path.display().to_string())?;
    if opt_meta.get("format").map(String::as_str) != Some("hri-optimiser") {
        return Err(bad(&opt_path, "not an optimiser state file (metadata format is not \"hri-optimiser\")"));
    }
    Ok(Checkpoint {
        state: BackendState {
            pnet: net(PNET_FILE, NetKind::Pnet)?,
            qnet: net(QNET_FILE, NetKind::Qnet)?,
            qnet_target: net(QNET_TARGET_FILE, NetKind::Qnet)?,
            optimiser,
        },
        backend: t.backend,
        progress: t.progress,
        config: t.config,
        history,
    })
}

/// Parses a trainer file, upgrading a version 1 file first.
fn read_trainer_file(bytes: &[u8]) -> std::result::Result<TrainerFile, String> {
    let mut value: serde_json::Value = serde_json::from_slice(bytes).map_err(|e| format!("not a trainer file: {e}"))?;
    if value.get("format").and_then(|f| f.as_str()) == Some(FORMAT)
        && value.get("format_version").and_then(|v| v.as_u64()) == Some(1)
    {
        upgrade_v1(&mut value);
    }
    serde_json::from_value(value).map_err(|e| format!("not a trainer file: {e}"))
}

/// A version 1 trainer file's configuration names neither `pnet_loss` nor
/// the reward's `rounding`, and meant the BCE averaged over the minibatch and
/// rounding at 0.5: those are written in, so that resuming it with today's
/// defaults (summed, one decimal) is refused as another configuration rather
/// than taken for the same.
fn upgrade_v1(value: &mut serde_json::Value) {
    if let Some(config) = value.get_mut("config").and_then(|c| c.as_object_mut()) {
        config.entry("pnet_loss").or_insert("mean".into());
        if let Some(reward) = config.get_mut("reward").and_then(|r| r.as_object_mut()) {
            if reward.get("kind").and_then(|k| k.as_str()) == Some("intrinsic") {
                reward.entry("rounding").or_insert("half".into());
            }
        }
    }
    value["format_version"] = FORMAT_VERSION.into();
}

/// Histories written before `EpisodeStats::backend` existed name no backend.
/// Every episode's checkpoint is kept and names the backend that wrote it,
/// right after training that episode, so the gap is filled from the sibling
/// folders of `dir`; an entry stays `None` where that folder is gone.
fn fill_recorded_backends(dir: &Path, history: &mut [EpisodeStats]) {
    #[derive(Deserialize)]
    struct WrittenBy {
        backend: String,
    }
    let Some(checkpoints) = dir.parent() else { return };
    for h in history.iter_mut().filter(|h| h.backend.is_none()) {
        let path = checkpoints.join(episode_name(h.episode)).join(TRAINER_FILE);
        let written_by = std::fs::read(&path).ok().and_then(|b| serde_json::from_slice::<WrittenBy>(&b).ok());
        h.backend = written_by.map(|w| w.backend);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(e: u64, backend: Option<&str>) -> EpisodeStats {
        EpisodeStats { backend: backend.map(str::to_string), ..EpisodeStats::blank(e) }
    }

    #[test]
    fn a_version_1_trainer_file_reads_as_the_mean_loss_and_half_rounding_it_ran_with() {
        let file = |version: u32, config: serde_json::Value| {
            serde_json::json!({
                "format": FORMAT, "format_version": version, "backend": "candle-cpu",
                "progress": TrainerProgress::default(), "config": config, "history": [],
            })
            .to_string()
        };
        let v1 =
            serde_json::json!({ "reward": { "kind": "intrinsic", "table": { "by_correct": [-0.1, 0.0, 0.0, 1.0] } } });
        let t = read_trainer_file(file(1, v1).as_bytes()).unwrap();
        assert_eq!(t.format_version, FORMAT_VERSION);
        assert_eq!(t.config.pnet_loss, crate::PnetLoss::Mean);
        assert_eq!(t.config.reward.rounding(), Some(hri_common::reward::Rounding::Half));
        // A direct-reward file gains no rounding; today's files keep theirs.
        let direct =
            read_trainer_file(file(1, serde_json::json!({ "reward": { "kind": "direct" } })).as_bytes()).unwrap();
        assert_eq!((direct.config.pnet_loss, direct.config.reward.rounding()), (crate::PnetLoss::Mean, None));
        let today = serde_json::to_value(TrainConfig::default()).unwrap();
        let t = read_trainer_file(file(FORMAT_VERSION, today).as_bytes()).unwrap();
        assert_eq!(t.config, TrainConfig::default());
    }

    #[test]
    fn histories_without_backends_take_them_from_each_episodes_checkpoint() {
        let out = tempfile::tempdir().unwrap();
        for (e, backend) in [(1, "candle-cpu"), (2, "candle-cpu"), (3, "tch-cpu-channels-last")] {
            let dir = episode_dir(out.path(), e);
            std::fs::create_dir_all(&dir).unwrap();
            let trainer = serde_json::json!({ "format": FORMAT, "backend": backend, "history": [] });
            std::fs::write(dir.join(TRAINER_FILE), trainer.to_string()).unwrap();
        }
        std::fs::remove_file(episode_dir(out.path(), 2).join(TRAINER_FILE)).unwrap();
        let mut history = vec![episode(1, None), episode(2, None), episode(3, None), episode(4, Some("tch-cuda"))];
        fill_recorded_backends(&episode_dir(out.path(), 4), &mut history);
        let names: Vec<Option<&str>> = history.iter().map(|h| h.backend.as_deref()).collect();
        // Episode 2's checkpoint is gone, so it stays unknown; a recorded name is kept.
        assert_eq!(names, [Some("candle-cpu"), None, Some("tch-cpu-channels-last"), Some("tch-cuda")]);
    }
}
