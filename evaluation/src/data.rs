//! The data the protocol runs on.
//!
//! By default both come from the simulator's three presets with a random
//! policy: the training data (what the fleet's robots record at epsilon 1) and
//! a labelled test set recorded the same way from other arrivals (the paper's
//! 560 random-policy steps). Either can instead be read from dataset folders
//! (`hri-sim record` / `hri-sim test-set` output, or a user's own data).
//!
//! Seeds: scene `k` of the training data uses `data_seed * 1000 + k`, the test
//! set `data_seed * 1000 + 100 + k`, and the live runs `data_seed * 1000 + 200 + k`,
//! so the three never share arrivals.

use crate::error::{EvalError, Result};
use hri_common::dataset::DatasetReader;
use hri_common::Step;
use hri_sim::place::{SceneConfig, SimEnvironment, PRESETS};
use hri_sim::policy::RandomPolicy;
use hri_sim::record::collect;
use std::path::PathBuf;
use tracing::info;

/// The steps of one source: a simulated scene or a dataset folder.
#[derive(Debug, Clone)]
pub struct SceneSteps {
    pub source: String,
    pub steps: Vec<Step>,
}

/// What a piece of data is for: the seeds differ so the arrivals differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    Train,
    Test,
    Live,
}

/// The seed of scene `k` for `purpose`.
pub fn scene_seed(data_seed: u64, purpose: Purpose, k: usize) -> u64 {
    let offset = match purpose {
        Purpose::Train => 0,
        Purpose::Test => 100,
        Purpose::Live => 200,
    };
    data_seed.wrapping_mul(1000).wrapping_add(offset + k as u64)
}

/// The three preset scenes, in the order of [`PRESETS`].
pub fn preset_scenes() -> Result<Vec<SceneConfig>> {
    Ok(PRESETS.iter().map(|(name, _)| SceneConfig::preset(name)).collect::<Result<_, _>>()?)
}

/// `steps` random-policy steps of each preset scene.
pub fn simulate(frame_size: usize, steps: usize, data_seed: u64, purpose: Purpose) -> Result<Vec<SceneSteps>> {
    let mut out = Vec::new();
    simulate_each(frame_size, steps, data_seed, purpose, |scene| {
        out.push(scene);
        Ok(())
    })?;
    Ok(out)
}

/// As [`simulate`], handing each scene's steps to `visit` as soon as they are
/// recorded, so that a caller that only summarises holds one scene at a time.
pub fn simulate_each(
    frame_size: usize,
    steps: usize,
    data_seed: u64,
    purpose: Purpose,
    mut visit: impl FnMut(SceneSteps) -> Result<()>,
) -> Result<()> {
    for (k, scene) in preset_scenes()?.into_iter().enumerate() {
        let seed = scene_seed(data_seed, purpose, k);
        let mut env = SimEnvironment::new(scene.clone(), frame_size, seed);
        let (steps, _) = collect(&mut env, &mut RandomPolicy::new(seed), steps)?;
        info!(scene = %scene.name, steps = steps.len(), seed, ?purpose, "simulated");
        visit(SceneSteps { source: format!("simulated {} (seed {seed})", scene.name), steps })?;
    }
    Ok(())
}

/// Every step of each dataset folder, refusing frames of another size.
pub fn read_datasets(dirs: &[PathBuf], frame_size: usize) -> Result<Vec<SceneSteps>> {
    let mut out = Vec::new();
    read_each(dirs, frame_size, |dataset| {
        out.push(dataset);
        Ok(())
    })?;
    Ok(out)
}

/// As [`read_datasets`], handing each folder's steps to `visit` as soon as they are read.
pub fn read_each(dirs: &[PathBuf], frame_size: usize, mut visit: impl FnMut(SceneSteps) -> Result<()>) -> Result<()> {
    for dir in dirs {
        let reader = DatasetReader::open(dir)?;
        let found = reader.manifest().frame_size;
        if found != frame_size {
            return Err(EvalError::Config(format!(
                "{} holds {found}x{found} frames but the profile's frame_size is {frame_size}",
                dir.display()
            )));
        }
        if reader.is_empty() {
            return Err(EvalError::Config(format!("{} holds no steps", dir.display())));
        }
        let steps = reader.read_all()?;
        info!(dataset = %dir.display(), steps = steps.len(), "read");
        visit(SceneSteps { source: dir.display().to_string(), steps })?;
    }
    Ok(())
}
