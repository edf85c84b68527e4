//! The oracle's ceilings beside the learned figures (docs/design.md §9):
//! `hri_sim::oracle` forks the hidden world of every test-set state, so
//! each Pnet figure has the best possible predictor's beside it, and each
//! Qnet's greedy policy is compared, state by state, with the policy a
//! perfect predictor's reward of the same objective would choose.
//!
//! Only a simulated test set has a hidden world; a report on recorded test
//! data (`--test-data`) has no oracle section.

use crate::data::{preset_scenes, scene_seed, Purpose};
use crate::error::{EvalError, Result};
use crate::protocol::{ModelSpec, Profile};
use hri_common::Step;
use hri_sim::oracle::forks::StateForks;
use hri_sim::oracle::{analyse, fork_scene, objectives_to_print, OracleSettings, SceneOracle};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Forks per state and action: the oracle command's default.
pub const ORACLE_FORKS: usize = 64;

/// What the oracle found on the report's test set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReportOracle {
    pub forks: usize,
    pub seconds: f64,
    /// Scene by scene, with the objectives `hri-sim oracle` prints: the calibration table.
    pub scenes: Vec<SceneOracle>,
    /// The whole test set, in its order, with one objective per model of the
    /// run (its reward under the profile's rounding), named by the model's label.
    pub pooled: SceneOracle,
}

impl ReportOracle {
    /// The oracle policy of `spec`'s objective.
    pub fn policy_of(&self, spec: &ModelSpec) -> Option<&hri_sim::oracle::objectives::ObjectivePolicy> {
        self.pooled.policies.iter().find(|p| p.name == spec.label)
    }
}

/// Forks the states of the simulated test set (the same scenes, seeds and
/// random policy as `data::simulate`), checking that they are the test set's.
pub fn oracle_of_test_set(profile: &Profile, specs: &[ModelSpec], test: &[Step]) -> Result<ReportOracle> {
    let started = Instant::now();
    let mut all: Vec<StateForks> = Vec::with_capacity(test.len());
    let mut scenes = Vec::new();
    for (k, scene) in preset_scenes()?.iter().enumerate() {
        let settings = OracleSettings {
            steps: profile.test_steps_per_scene,
            forks: ORACLE_FORKS,
            seed: scene_seed(profile.data_seed, Purpose::Test, k),
        };
        let states = fork_scene(scene, &settings);
        scenes.push(analyse(&scene.name, &states, ORACLE_FORKS, &objectives_to_print()));
        all.extend(states);
    }
    if all.len() != test.len() {
        return Err(EvalError::Config(format!(
            "the oracle forked {} states, the test set has {}",
            all.len(),
            test.len()
        )));
    }
    if let Some(i) =
        all.iter().zip(test).position(|(f, s)| (f.taken, f.events, f.label) != (s.action, s.events, s.label))
    {
        return Err(EvalError::Config(format!(
            "the oracle's state {i} is not the test set's (action, events or label differ): the simulator and the oracle disagree"
        )));
    }
    let objectives: Vec<(String, hri_common::reward::RewardMode)> =
        specs.iter().map(|m| (m.label.clone(), m.reward.with_rounding(profile.rounding))).collect();
    let pooled = analyse("test set", &all, ORACLE_FORKS, &objectives);
    Ok(ReportOracle { forks: ORACLE_FORKS, seconds: started.elapsed().as_secs_f64(), scenes, pooled })
}
