//! A report folder's run state: the files a later run needs to go on with
//! its training and evaluate it, mirrored into a second folder small enough
//! to commit.
//!
//! Why: the `paper` profile trains for about nine hours, longer than a
//! session, and a session's machine keeps only what was committed. The report
//! folder itself is too big for that (every checkpoint whole is about
//! 1 GB at 198x198), and every byte committed stays in the repository's
//! history, so `--state DIR` keeps in DIR only what is read again:
//!
//! - per model and seed, the newest checkpoint whole: training resumes from
//!   it, and its last one is what the evaluation reads;
//! - every Pnet tape with the Pnet file it ended with: later intrinsic models
//!   replay them ([`super::pnet_sharing`]);
//! - of the files the evaluation reads at every episode
//!   ([`super::evaluated_every_episode`]), those not measured yet; a measured
//!   one is kept as its digest (`FILE.sha256`), which matches its record
//!   ([`super::evaluation_record`]) where the file is gone;
//! - `profile.toml` and `training-data.json`, which say what the models were trained on;
//! - the evaluation's records, so that an evaluation stopped part-way resumes too.
//!
//! Older episodes' Qnet, target-network and optimiser files are left out:
//! nothing reads them again. [`save`] runs after every episode, so the state
//! is never more than the episode in progress behind; [`restore`] fills a new
//! report folder from it before training. When the report is written the
//! run is done, and its state is taken out of the tree (the report says so).

use super::evaluated_every_episode;
use super::evaluation_record::{digest_kept, digest_path, DIGEST_SUFFIX, EVALUATION_DIR};
use crate::error::{io, EvalError, Result};
use crate::protocol::{ModelSpec, Profile};
use hri_learner::checkpoint::{latest_dir, CHECKPOINTS_DIR, LATEST_FILE, PNET_FILE};
use hri_learner::pnet_tape::TAPE_FILE;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use tracing::info;

/// The report folder's top-level files the state keeps.
const TOP_FILES: [&str; 2] = ["profile.toml", "training-data.json"];

/// What one [`save`] or [`restore`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Sync {
    /// Files written (new, or changed since the last save).
    pub copied: usize,
    /// Files the state no longer needs, removed from it.
    pub removed: usize,
    /// Bytes of every file the state holds for the models synced.
    pub bytes: u64,
}

/// The paths, relative to the report folder `out`, that the state keeps for
/// `specs` at the profile's seeds, as they are in `out` now.
pub fn kept_files(out: &Path, specs: &[ModelSpec], profile: &Profile) -> Result<BTreeSet<PathBuf>> {
    let mut kept: BTreeSet<PathBuf> = TOP_FILES.iter().map(PathBuf::from).filter(|f| out.join(f).exists()).collect();
    kept.extend(walk(&out.join(EVALUATION_DIR))?.iter().map(|f| relative(out, f)));
    for spec in specs {
        let every_episode = evaluated_every_episode(spec, profile);
        for &seed in &profile.seeds {
            let dir = super::model_dir(out, &spec.name, seed);
            let Some(latest) = latest_dir(&dir)? else { continue };
            kept.insert(relative(out, &dir.join(LATEST_FILE)));
            for episode in episode_dirs(&dir)? {
                let whole = episode == latest;
                let taped = episode.join(TAPE_FILE).exists();
                for file in files_in(&episode)? {
                    let name = file.file_name().and_then(|n| n.to_str()).unwrap_or_default();
                    if let Some(measured) = name.strip_suffix(DIGEST_SUFFIX) {
                        // A digest whose file is gone (restored from a state) stands for it.
                        if !episode.join(measured).exists() {
                            kept.insert(relative(out, &file));
                        }
                        continue;
                    }
                    if whole || name == TAPE_FILE || (taped && name == PNET_FILE) {
                        kept.insert(relative(out, &file));
                    } else if every_episode.contains(&name) {
                        // Measured already: its digest is enough.
                        let keep = if digest_kept(&file)? { digest_path(&file) } else { file };
                        kept.insert(relative(out, &keep));
                    }
                }
            }
        }
    }
    Ok(kept)
}

/// Mirrors the run state of `specs` from the report folder `out` into
/// `state`: copies what is new or changed, removes what is no longer kept
/// (only within those models' folders: a run of some models leaves the
/// others' state alone). Each file is written whole before it replaces the
/// old one, and the `latest` pointers last, so an interrupted save leaves a
/// state that still resumes.
pub fn save(out: &Path, state: &Path, specs: &[ModelSpec], profile: &Profile) -> Result<Sync> {
    let kept = kept_files(out, specs, profile)?;
    let mut sync = Sync::default();
    let (pointers, files): (Vec<&PathBuf>, Vec<&PathBuf>) =
        kept.iter().partition(|f| f.file_name().is_some_and(|n| n == LATEST_FILE));
    for rel in files.into_iter().chain(pointers) {
        let (from, to) = (out.join(rel), state.join(rel));
        let bytes = std::fs::read(&from).map_err(io(&from))?;
        sync.bytes += bytes.len() as u64;
        if std::fs::read(&to).ok().as_deref() != Some(&bytes[..]) {
            write_whole(&to, &bytes)?;
            sync.copied += 1;
        }
    }
    for spec in specs {
        for &seed in &profile.seeds {
            let dir = super::model_dir(state, &spec.name, seed);
            for file in walk(&dir)? {
                if !kept.contains(&relative(state, &file)) {
                    std::fs::remove_file(&file).map_err(io(&file))?;
                    sync.removed += 1;
                }
            }
            remove_empty_dirs(&dir)?;
        }
    }
    info!(state = %state.display(), copied = sync.copied, removed = sync.removed, mb = sync.bytes / 1_000_000, "run state saved");
    Ok(sync)
}

/// Fills the report folder `out` from `state`: copies every file `out` lacks.
/// A `latest` pointer in both is taken from the one naming the later
/// episode, and `out`'s `profile.toml` and evaluation records are kept (a
/// record names its inputs, so a stale one is measured again anyway); any
/// other file in both must be the same, or the two folders hold different
/// runs and this refuses, naming the file.
pub fn restore(state: &Path, out: &Path) -> Result<Sync> {
    let mut sync = Sync::default();
    if !state.exists() {
        return Ok(sync);
    }
    let files = walk(state)?;
    let (pointers, files): (Vec<PathBuf>, Vec<PathBuf>) =
        files.into_iter().partition(|f| f.file_name().is_some_and(|n| n == LATEST_FILE));
    for from in files.into_iter().chain(pointers) {
        let rel = relative(state, &from);
        let to = out.join(&rel);
        let bytes = std::fs::read(&from).map_err(io(&from))?;
        sync.bytes += bytes.len() as u64;
        let here = match std::fs::read(&to) {
            Ok(here) => here,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                write_whole(&to, &bytes)?;
                sync.copied += 1;
                continue;
            }
            Err(e) => return Err(io(&to)(e)),
        };
        // The run rewrites its profile.toml with the settings it runs with.
        if here == bytes || rel == Path::new(TOP_FILES[0]) || rel.starts_with(EVALUATION_DIR) {
            continue;
        }
        if rel.file_name().is_some_and(|n| n == LATEST_FILE) {
            if pointer_episode(&bytes) > pointer_episode(&here) {
                write_whole(&to, &bytes)?;
                sync.copied += 1;
            }
            continue;
        }
        return Err(EvalError::Config(format!(
            "{} and {} differ: the report folder and the run state hold different runs; move one aside",
            to.display(),
            from.display()
        )));
    }
    info!(state = %state.display(), copied = sync.copied, mb = sync.bytes / 1_000_000, "run state restored");
    Ok(sync)
}

/// The episode a `latest` pointer names (`checkpoints/episode-NNNN`), 0 when unreadable.
fn pointer_episode(bytes: &[u8]) -> u64 {
    std::str::from_utf8(bytes)
        .ok()
        .and_then(|s| s.trim().rsplit("episode-").next().and_then(|n| n.parse().ok()))
        .unwrap_or(0)
}

/// The complete episode folders of a model's checkpoints (not `.partial` or `.old` ones).
fn episode_dirs(model_dir: &Path) -> Result<Vec<PathBuf>> {
    let root = model_dir.join(CHECKPOINTS_DIR);
    let mut dirs = Vec::new();
    for entry in std::fs::read_dir(&root).map_err(io(&root))? {
        let path = entry.map_err(io(&root))?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        if path.is_dir() && name.starts_with("episode-") && !name.contains('.') {
            dirs.push(path);
        }
    }
    dirs.sort();
    Ok(dirs)
}

fn files_in(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io(dir))? {
        let path = entry.map_err(io(dir))?.path();
        if path.is_file() && !is_temporary(&path) {
            files.push(path);
        }
    }
    Ok(files)
}

/// A file a crashed durable write left behind: never part of the state.
fn is_temporary(path: &Path) -> bool {
    path.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.ends_with(hri_common::durable::TMP_SUFFIX))
}

/// Every file under `dir`, none when it does not exist.
fn walk(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    if !dir.exists() {
        return Ok(files);
    }
    for entry in std::fs::read_dir(dir).map_err(io(dir))? {
        let path = entry.map_err(io(dir))?.path();
        if path.is_dir() {
            files.extend(walk(&path)?);
        } else if !is_temporary(&path) {
            files.push(path);
        }
    }
    Ok(files)
}

fn remove_empty_dirs(dir: &Path) -> Result<()> {
    if !dir.is_dir() {
        return Ok(());
    }
    for entry in std::fs::read_dir(dir).map_err(io(dir))? {
        let path = entry.map_err(io(dir))?.path();
        if path.is_dir() {
            remove_empty_dirs(&path)?;
        }
    }
    if std::fs::read_dir(dir).map_err(io(dir))?.next().is_none() {
        std::fs::remove_dir(dir).map_err(io(dir))?;
    }
    Ok(())
}

fn relative(root: &Path, path: &Path) -> PathBuf {
    path.strip_prefix(root).expect("a path under its root").to_path_buf()
}

/// Writes `bytes` over `to` whole and durably ([`hri_common::durable::write_file`]),
/// making its folder first.
pub(super) fn write_whole(to: &Path, bytes: &[u8]) -> Result<()> {
    let parent = to.parent().expect("a file has a folder");
    std::fs::create_dir_all(parent).map_err(io(parent))?;
    hri_common::durable::write_file(to, bytes).map_err(|e| io(&e.path.clone())(e.into()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::models;
    use hri_learner::checkpoint::{episode_dir, QNET_FILE};

    const FULL: [&str; 5] =
        ["pnet.safetensors", "qnet.safetensors", "qnet_target.safetensors", "optimiser.safetensors", "trainer.json"];

    /// A model folder with `episodes` checkpoints in the layout the trainer writes, tapes where asked.
    fn fake_model(out: &Path, model: &str, episodes: u64, taped: bool) {
        let dir = super::super::model_dir(out, model, 1);
        for e in 1..=episodes {
            let ep = episode_dir(&dir, e);
            std::fs::create_dir_all(&ep).unwrap();
            for f in FULL {
                std::fs::write(ep.join(f), format!("{model} {e} {f}")).unwrap();
            }
            if taped {
                std::fs::write(ep.join(TAPE_FILE), format!("{model} tape {e}")).unwrap();
            }
        }
        std::fs::write(dir.join(LATEST_FILE), format!("checkpoints/episode-{episodes:04}\n")).unwrap();
    }

    fn profile() -> Profile {
        Profile { seeds: vec![1], live_every_episode: true, ..Profile::quick() }
    }

    fn spec(name: &str) -> ModelSpec {
        models().into_iter().find(|m| m.name == name).unwrap()
    }

    fn rel(model: &str, episode: u64, file: &str) -> PathBuf {
        PathBuf::from(format!("models/{model}/seed-1/checkpoints/episode-{episode:04}/{file}"))
    }

    #[test]
    fn the_state_keeps_the_newest_checkpoint_tapes_and_what_every_episode_evaluates() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        fake_model(&out, "qnet_im", 3, true);
        fake_model(&out, "qnet_d", 3, false);
        fake_model(&out, "kind", 3, false);
        std::fs::write(out.join("profile.toml"), "x").unwrap();
        std::fs::create_dir_all(out.join("evaluation/seed-1")).unwrap();
        std::fs::write(out.join("evaluation/seed-1/random.json"), "{}").unwrap();
        let specs = [spec("qnet_im"), spec("qnet_d"), spec("kind")];
        let kept = kept_files(&out, &specs, &profile()).unwrap();

        for model in ["qnet_im", "qnet_d", "kind"] {
            for f in FULL {
                assert!(kept.contains(&rel(model, 3, f)), "{model}'s newest checkpoint whole: {f}");
            }
            assert!(kept.contains(&PathBuf::from(format!("models/{model}/seed-1/latest"))));
        }
        // Older episodes: Qnet_im's tape, Pnet (the tape's and Table 1's) and
        // Qnet (Figure 5); Qnet_d's Qnet; nothing of kind's.
        for e in 1..=2 {
            for f in [TAPE_FILE, PNET_FILE, QNET_FILE] {
                assert!(kept.contains(&rel("qnet_im", e, f)), "qnet_im {e} {f}");
            }
            assert!(kept.contains(&rel("qnet_d", e, QNET_FILE)));
            assert!(!kept.contains(&rel("qnet_d", e, PNET_FILE)));
            for f in FULL {
                assert!(!kept.contains(&rel("kind", e, f)), "kind {e} {f}");
                if f != PNET_FILE && f != QNET_FILE {
                    assert!(!kept.contains(&rel("qnet_im", e, f)), "qnet_im {e} {f}");
                }
            }
        }
        assert!(kept.contains(&PathBuf::from("profile.toml")));
        assert!(kept.contains(&PathBuf::from("evaluation/seed-1/random.json")), "the evaluation's records");
        assert!(!kept.contains(&PathBuf::from("training-data.json")), "only files that exist");
    }

    #[test]
    fn a_measured_file_is_kept_as_its_digest_and_only_the_newest_checkpoint_whole() {
        use super::super::evaluation_record::keep_digest;
        let dir = tempfile::tempdir().unwrap();
        let (out, state) = (dir.path().join("out"), dir.path().join("state"));
        fake_model(&out, "qnet_im", 3, true);
        fake_model(&out, "qnet_d", 3, false);
        let specs = [spec("qnet_im"), spec("qnet_d")];
        let file = |model: &str, e: u64, f: &str| out.join(rel(model, e, f));
        for e in 1..=2 {
            keep_digest(&file("qnet_d", e, QNET_FILE)).unwrap();
            keep_digest(&file("qnet_im", e, QNET_FILE)).unwrap();
            keep_digest(&file("qnet_im", e, PNET_FILE)).unwrap();
        }
        let digest = |model: &str, e: u64, f: &str| rel(model, e, &format!("{f}{DIGEST_SUFFIX}"));
        let kept = kept_files(&out, &specs, &profile()).unwrap();
        for e in 1..=2 {
            assert!(!kept.contains(&rel("qnet_d", e, QNET_FILE)) && kept.contains(&digest("qnet_d", e, QNET_FILE)));
            assert!(!kept.contains(&rel("qnet_im", e, QNET_FILE)) && kept.contains(&digest("qnet_im", e, QNET_FILE)));
            // A tape's Pnet is read by later models: kept, measured or not.
            assert!(kept.contains(&rel("qnet_im", e, PNET_FILE)) && kept.contains(&rel("qnet_im", e, TAPE_FILE)));
        }
        // Of checkpoint files proper, only the newest episode's.
        let checkpoints = |kept: &BTreeSet<PathBuf>| {
            kept.iter().filter(|f| f.extension().is_some_and(|x| x == "safetensors" || x == "json")).count()
        };
        assert_eq!(checkpoints(&kept), 2 * FULL.len() + 2, "the newest of each model, and the two tapes' Pnets");

        // On a new machine the digests stand for the files, and the state stays as small.
        save(&out, &state, &specs, &profile()).unwrap();
        let fresh = dir.path().join("fresh");
        restore(&state, &fresh).unwrap();
        assert!(!fresh.join(rel("qnet_d", 1, QNET_FILE)).exists());
        assert_eq!(kept_files(&fresh, &specs, &profile()).unwrap(), kept);
        // A file trained again after its digest was kept is not measured: the file is kept.
        std::fs::write(file("qnet_d", 1, QNET_FILE), "retrained").unwrap();
        assert!(kept_files(&out, &specs, &profile()).unwrap().contains(&rel("qnet_d", 1, QNET_FILE)));
    }

    #[test]
    fn saving_again_copies_what_changed_and_drops_what_is_no_longer_kept() {
        let dir = tempfile::tempdir().unwrap();
        let (out, state) = (dir.path().join("out"), dir.path().join("state"));
        let specs = [spec("kind")];
        fake_model(&out, "kind", 1, false);
        let first = save(&out, &state, &specs, &profile()).unwrap();
        assert_eq!((first.copied, first.removed), (6, 0), "{first:?}");
        assert_eq!(save(&out, &state, &specs, &profile()).unwrap().copied, 0, "nothing changed");

        // Episode 2: its checkpoint is the newest, episode 1's is no longer needed.
        fake_model(&out, "kind", 2, false);
        let second = save(&out, &state, &specs, &profile()).unwrap();
        assert_eq!((second.copied, second.removed), (6, 5), "{second:?}");
        assert!(!state.join("models/kind/seed-1/checkpoints/episode-0001").exists(), "its empty folder goes too");
        assert_eq!(
            std::fs::read_to_string(state.join("models/kind/seed-1/latest")).unwrap(),
            "checkpoints/episode-0002\n"
        );

        // A run of other models leaves this one's state alone.
        fake_model(&out, "strict", 1, true);
        let other = save(&out, &state, &[spec("strict")], &profile()).unwrap();
        assert_eq!(other.removed, 0);
        assert!(state.join(rel("kind", 2, "optimiser.safetensors")).exists());
    }

    #[test]
    fn a_new_report_folder_is_filled_from_the_state_and_a_different_run_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let (out, state) = (dir.path().join("out"), dir.path().join("state"));
        let specs = [spec("qnet_im")];
        fake_model(&out, "qnet_im", 2, true);
        save(&out, &state, &specs, &profile()).unwrap();

        let fresh = dir.path().join("fresh");
        let restored = restore(&state, &fresh).unwrap();
        assert_eq!(restored.copied, walk(&state).unwrap().len());
        assert_eq!(kept_files(&fresh, &specs, &profile()).unwrap(), kept_files(&out, &specs, &profile()).unwrap());
        assert_eq!(restore(&state, &fresh).unwrap().copied, 0, "a second restore finds everything there");
        assert_eq!(restore(&dir.path().join("none"), &fresh).unwrap(), Sync::default(), "no state yet");

        // A folder a later episode already reached keeps its pointer.
        let ahead = dir.path().join("ahead");
        // (fake_model writes the same bytes for the same episode.)
        fake_model(&ahead, "qnet_im", 3, true);
        restore(&state, &ahead).unwrap();
        assert_eq!(
            std::fs::read_to_string(ahead.join("models/qnet_im/seed-1/latest")).unwrap(),
            "checkpoints/episode-0003\n"
        );

        // An evaluation record that differs is left as it is: records name their inputs.
        std::fs::create_dir_all(state.join("evaluation/seed-1")).unwrap();
        std::fs::write(state.join("evaluation/seed-1/qnet_im.json"), "older").unwrap();
        std::fs::create_dir_all(fresh.join("evaluation/seed-1")).unwrap();
        std::fs::write(fresh.join("evaluation/seed-1/qnet_im.json"), "newer").unwrap();
        restore(&state, &fresh).unwrap();
        assert_eq!(std::fs::read_to_string(fresh.join("evaluation/seed-1/qnet_im.json")).unwrap(), "newer");

        // Another run's weights under the same name.
        std::fs::write(fresh.join(rel("qnet_im", 1, PNET_FILE)), "other").unwrap();
        let err = restore(&state, &fresh).unwrap_err().to_string();
        assert!(err.contains("hold different runs") && err.contains("episode-0001"), "{err}");
    }
}
