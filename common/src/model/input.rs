//! Turning states and actions into network inputs.

use super::error::{ModelError, Result};
use crate::{Action, State, FRAMES_PER_STATE, NUM_ACTIONS};
use candle_core::{Device, Tensor};

/// Which frames of a state a net reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Modality {
    Gray,
    Depth,
}

/// Frames of a batch of states as `[B, 8, S, S]` f32 in [0, 1] (u8 / 255).
pub fn frames_tensor(states: &[&State], modality: Modality) -> Result<Tensor> {
    let size = states.first().map(|s| s.frame_size).unwrap_or(0);
    let plane = State::plane_len(size);
    let mut data = Vec::with_capacity(states.len() * plane);
    for s in states {
        if s.frame_size != size {
            return Err(ModelError::MixedFrameSize { expected: size, found: s.frame_size });
        }
        let bytes = match modality {
            Modality::Gray => &s.gray,
            Modality::Depth => &s.depth,
        };
        data.extend(bytes.iter().map(|&b| b as f32 * (1.0 / 255.0)));
    }
    Ok(Tensor::from_vec(data, (states.len(), FRAMES_PER_STATE, size, size), &Device::Cpu)?)
}

/// One-hot actions `[B, 4]`.
pub fn one_hot(actions: &[Action]) -> Result<Tensor> {
    let mut data = vec![0f32; actions.len() * NUM_ACTIONS];
    for (i, a) in actions.iter().enumerate() {
        data[i * NUM_ACTIONS + a.index()] = 1.0;
    }
    Ok(Tensor::from_vec(data, (actions.len(), NUM_ACTIONS), &Device::Cpu)?)
}
