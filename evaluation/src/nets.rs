//! Trained nets, loaded from a checkpoint's safetensors files and run over
//! many states in batches (the test set has hundreds; one at a time would
//! spend most of the time in per-call overhead).

use crate::error::Result;
use hri_common::model::input::{frames_tensor, one_hot};
use hri_common::model::weights::load_weights;
use hri_common::model::{DualQnet, ModelError, NetKind, NetParams, Pnet, Stream, TrunkDims};
use hri_common::Modality;
use hri_common::{Action, State, NUM_ACTIONS, NUM_EVENTS};
use std::path::Path;

/// States per forward pass: large enough to amortise the call, small enough
/// that 16 frames x 198² x 4 bytes x 16 states (40 MB) stays modest.
const BATCH: usize = 16;

fn load(path: &Path, kind: NetKind) -> Result<(NetParams, u64)> {
    let (meta, tensors) = load_weights(path)?;
    let source = path.display().to_string();
    if meta.net != kind {
        return Err(ModelError::BadWeightsFile {
            source_name: source,
            reason: format!("holds a {}, not a {}", meta.net.name(), kind.name()),
        }
        .into());
    }
    let params = NetParams::new(kind, TrunkDims::new(meta.frame_size)?, 0)?;
    params.import(&tensors, &source)?;
    Ok((params, meta.version))
}

/// A Qnet weights file (a checkpoint's `qnet.safetensors`) and its version.
pub fn load_qnet(path: &Path) -> Result<(DualQnet, u64)> {
    let (params, version) = load(path, NetKind::Qnet)?;
    Ok((params.build_qnet()?, version))
}

/// A Pnet weights file (a checkpoint's `pnet.safetensors`).
pub fn load_pnet(path: &Path) -> Result<Pnet> {
    Ok(load(path, NetKind::Pnet)?.0.build_pnet()?)
}

fn rows<const N: usize>(t: candle_core::Tensor) -> Result<Vec<[f32; N]>> {
    Ok(t.to_vec2::<f32>()?.into_iter().map(|r| std::array::from_fn(|i| r[i])).collect())
}

/// Both streams' q-values, gray then depth, for each state.
pub fn q_values(qnet: &DualQnet, states: &[&State]) -> Result<Vec<([f32; NUM_ACTIONS], [f32; NUM_ACTIONS])>> {
    let mut out = Vec::with_capacity(states.len());
    for chunk in states.chunks(BATCH) {
        let gray = rows::<NUM_ACTIONS>(qnet.q_values(Stream::Gray, &frames_tensor(chunk, Modality::Gray)?)?)?;
        let depth = rows::<NUM_ACTIONS>(qnet.q_values(Stream::Depth, &frames_tensor(chunk, Modality::Depth)?)?)?;
        out.extend(gray.into_iter().zip(depth));
    }
    Ok(out)
}

/// ê(t+1) = Pnet(s(t), a(t)) for each pair.
pub fn predictions(pnet: &Pnet, states: &[&State], actions: &[Action]) -> Result<Vec<[f32; NUM_EVENTS]>> {
    assert_eq!(states.len(), actions.len(), "one action per state");
    let mut out = Vec::with_capacity(states.len());
    for (s, a) in states.chunks(BATCH).zip(actions.chunks(BATCH)) {
        out.extend(rows::<NUM_EVENTS>(pnet.probabilities(&frames_tensor(s, Modality::Gray)?, &one_hot(a)?)?)?);
    }
    Ok(out)
}
