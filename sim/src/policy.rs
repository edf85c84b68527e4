//! How an actor chooses actions: uniformly at random, or (epsilon-)greedy on a
//! Qnet's fused streams.

use hri_common::model::greedy::{greedy_action, GreedyMode};
use hri_common::model::weights::{decode_weights, load_weights, TensorMap, WeightsMeta};
use hri_common::model::{DualQnet, ModelError, NetKind, NetParams, TrunkDims};
use hri_common::{Action, State, NUM_ACTIONS};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// One decision: the action, whether it was the greedy one, the epsilon in
/// force and the weights version acted with (0: no weights, random).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Choice {
    pub action: Action,
    pub greedy: bool,
    pub epsilon: f64,
    pub version: u64,
}

pub trait Policy {
    fn choose(&mut self, state: &State) -> Result<Choice, ModelError>;
    /// The weights version acted with (0 for a random policy).
    fn version(&self) -> u64;
}

/// Uniform over the four actions (the paper's Qnet_rand and its test-set policy).
pub struct RandomPolicy {
    rng: ChaCha8Rng,
}

/// A policy's random stream: its own ChaCha stream of `seed`, so that a policy
/// and an environment given the same seed never draw the same numbers.
fn policy_rng(seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(0x706f_6c69_6379); // "policy"
    rng
}

impl RandomPolicy {
    pub fn new(seed: u64) -> RandomPolicy {
        RandomPolicy { rng: policy_rng(seed) }
    }
}

impl Policy for RandomPolicy {
    fn choose(&mut self, _state: &State) -> Result<Choice, ModelError> {
        let action = Action::from_index(self.rng.random_range(0..NUM_ACTIONS)).expect("index < 4");
        Ok(Choice { action, greedy: false, epsilon: 1.0, version: 0 })
    }

    fn version(&self) -> u64 {
        0
    }
}

/// With probability epsilon a random action, otherwise the greedy action of the
/// fused Qnet streams (Algorithm 1, line 9).
pub struct QnetPolicy {
    qnet: DualQnet,
    version: u64,
    epsilon: f64,
    mode: GreedyMode,
    rng: ChaCha8Rng,
}

impl QnetPolicy {
    /// Loads a Qnet weights file (e.g. a checkpoint's `qnet.safetensors`).
    pub fn from_file(path: &Path, epsilon: f64, seed: u64) -> Result<QnetPolicy, ModelError> {
        let (meta, tensors) = load_weights(path)?;
        let (qnet, version) = build_qnet(meta, &tensors, &path.display().to_string())?;
        Ok(QnetPolicy { qnet, version, epsilon, mode: GreedyMode::Fused, rng: policy_rng(seed) })
    }

    /// A policy from a safetensors payload (the learner's broadcast).
    pub fn from_bytes(bytes: &[u8], source: &str, epsilon: f64, seed: u64) -> Result<QnetPolicy, ModelError> {
        let (qnet, version) = checked_qnet(bytes, source)?;
        Ok(QnetPolicy { qnet, version, epsilon, mode: GreedyMode::Fused, rng: policy_rng(seed) })
    }

    /// A policy acting with `qnet` (weights `version`).
    pub fn new(qnet: DualQnet, version: u64, epsilon: f64, seed: u64) -> QnetPolicy {
        QnetPolicy { qnet, version, epsilon, mode: GreedyMode::Fused, rng: policy_rng(seed) }
    }

    /// Swaps in other weights, keeping the random stream and epsilon.
    pub fn swap(&mut self, qnet: DualQnet, version: u64) {
        self.qnet = qnet;
        self.version = version;
    }

    pub fn set_epsilon(&mut self, epsilon: f64) {
        self.epsilon = epsilon.clamp(0.0, 1.0);
    }

    pub fn frame_size(&self) -> usize {
        self.qnet.dims().frame_size
    }
}

/// Decodes and checks Qnet weights (names, shapes, finite values) and builds the net.
pub fn checked_qnet(bytes: &[u8], source: &str) -> Result<(DualQnet, u64), ModelError> {
    let (meta, tensors) = decode_weights(bytes, source)?;
    build_qnet(meta, &tensors, source)
}

fn build_qnet(meta: WeightsMeta, tensors: &TensorMap, source: &str) -> Result<(DualQnet, u64), ModelError> {
    if meta.net != NetKind::Qnet {
        return Err(ModelError::BadWeightsFile {
            source_name: source.to_string(),
            reason: format!("holds a {}, not a qnet", meta.net.name()),
        });
    }
    let params = NetParams::new(NetKind::Qnet, TrunkDims::new(meta.frame_size)?, 0)?;
    params.import(tensors, source)?;
    Ok((params.build_qnet()?, meta.version))
}

impl Policy for QnetPolicy {
    fn choose(&mut self, state: &State) -> Result<Choice, ModelError> {
        if self.epsilon > 0.0 && self.rng.random_bool(self.epsilon.min(1.0)) {
            let action = Action::from_index(self.rng.random_range(0..NUM_ACTIONS)).expect("index < 4");
            return Ok(Choice { action, greedy: false, epsilon: self.epsilon, version: self.version });
        }
        let (gray, depth) = self.qnet.q_values_of(state)?;
        let action = greedy_action(self.mode, gray, depth, &mut self.rng);
        Ok(Choice { action, greedy: true, epsilon: self.epsilon, version: self.version })
    }

    fn version(&self) -> u64 {
        self.version
    }
}
