//! Turning states and actions into network inputs.

use super::error::{ModelError, Result};
use crate::{Action, Modality, State, FRAMES_PER_STATE, NUM_ACTIONS};
use candle_core::{Device, Tensor};
use rayon::prelude::*;

/// The scale from a frame's byte to a network input: `u8 as f32 * (1/255)`,
/// in f32, in every backend, so that the same frame gives the same input bits.
pub const FRAME_SCALE: f32 = 1.0 / 255.0;

/// How a batch of frames lies in memory. The values are the same; only the
/// order of the f32s differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameLayout {
    /// `[B, 8, S, S]`: each frame a plane (candle, libtorch NCHW).
    Nchw,
    /// `[B, S, S, 8]`: a pixel's 8 frames side by side (libtorch's
    /// channels-last, which oneDNN trains faster on this CPU).
    ChannelsLast,
}

/// Writes the frames of `states` into `out` as f32 in [0, 1], in `layout`,
/// one state per rayon task.
///
/// This is the whole conversion from bytes to a network input in one pass
/// over memory: the learner's minibatches are 25 states of 8 frames, 31 MB
/// of f32 a modality at 198x198, and converting them in several passes (a
/// u8 copy, a reorder, a cast, a scale) made the upload a fifth of a
/// training step.
pub fn write_frames(states: &[&State], modality: Modality, layout: FrameLayout, out: &mut [f32]) -> Result<()> {
    let size = states.first().map(|s| s.frame_size).unwrap_or(0);
    let plane = State::plane_len(size);
    if let Some(s) = states.iter().find(|s| s.frame_size != size) {
        return Err(ModelError::MixedFrameSize { expected: size, found: s.frame_size });
    }
    if out.len() != states.len() * plane {
        return Err(ModelError::BadFrames(format!(
            "{} states of {size}x{size} frames need {} values, the buffer holds {}",
            states.len(),
            states.len() * plane,
            out.len()
        )));
    }
    if plane == 0 {
        return Ok(());
    }
    let pixels = size * size;
    out.par_chunks_mut(plane).zip(states.par_iter()).try_for_each(|(dst, s)| {
        let bytes = s.frames(modality);
        if bytes.len() != plane {
            return Err(ModelError::BadFrames(format!(
                "a {size}x{size} state holds {} bytes of frames, not {plane}",
                bytes.len()
            )));
        }
        match layout {
            FrameLayout::Nchw => {
                for (d, &b) in dst.iter_mut().zip(bytes.iter()) {
                    *d = b as f32 * FRAME_SCALE;
                }
            }
            FrameLayout::ChannelsLast => {
                let frames: [&[u8]; FRAMES_PER_STATE] = std::array::from_fn(|c| &bytes[c * pixels..(c + 1) * pixels]);
                for (p, px) in dst.chunks_exact_mut(FRAMES_PER_STATE).enumerate() {
                    for (c, d) in px.iter_mut().enumerate() {
                        *d = frames[c][p] as f32 * FRAME_SCALE;
                    }
                }
            }
        }
        Ok(())
    })
}

/// Frames of a batch of states as `[B, 8, S, S]` f32 in [0, 1] (u8 / 255).
pub fn frames_tensor(states: &[&State], modality: Modality) -> Result<Tensor> {
    let size = states.first().map(|s| s.frame_size).unwrap_or(0);
    let mut data = vec![0f32; states.len() * State::plane_len(size)];
    write_frames(states, modality, FrameLayout::Nchw, &mut data)?;
    Ok(Tensor::from_vec(data, (states.len(), FRAMES_PER_STATE, size, size), &Device::Cpu)?)
}

/// One-hot actions, row by row (`[B, 4]` flattened): every backend's action input.
pub fn one_hot_values(actions: impl ExactSizeIterator<Item = Action>) -> Vec<f32> {
    let mut data = vec![0f32; actions.len() * NUM_ACTIONS];
    for (i, a) in actions.enumerate() {
        data[i * NUM_ACTIONS + a.index()] = 1.0;
    }
    data
}

/// One-hot actions `[B, 4]`.
pub fn one_hot(actions: &[Action]) -> Result<Tensor> {
    let data = one_hot_values(actions.iter().copied());
    Ok(Tensor::from_vec(data, (actions.len(), NUM_ACTIONS), &Device::Cpu)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::noise_state as varied;

    #[test]
    fn both_layouts_hold_each_byte_scaled_where_its_layout_puts_it() {
        let size = 5;
        let states = [varied(size, 1), varied(size, 2), varied(size, 250)];
        let refs: Vec<&State> = states.iter().collect();
        let plane = State::plane_len(size);
        for modality in [Modality::Gray, Modality::Depth] {
            let mut nchw = vec![f32::NAN; refs.len() * plane];
            let mut nhwc = vec![f32::NAN; refs.len() * plane];
            write_frames(&refs, modality, FrameLayout::Nchw, &mut nchw).unwrap();
            write_frames(&refs, modality, FrameLayout::ChannelsLast, &mut nhwc).unwrap();
            for (b, s) in states.iter().enumerate() {
                let bytes = if modality == Modality::Gray { &s.gray } else { &s.depth };
                for c in 0..FRAMES_PER_STATE {
                    for p in 0..size * size {
                        let want = bytes[c * size * size + p] as f32 * (1.0f32 / 255.0);
                        let at_nchw = nchw[b * plane + c * size * size + p];
                        let at_nhwc = nhwc[b * plane + p * FRAMES_PER_STATE + c];
                        assert_eq!(at_nchw.to_bits(), want.to_bits(), "NCHW state {b} frame {c} pixel {p}");
                        assert_eq!(at_nhwc.to_bits(), want.to_bits(), "channels-last state {b} frame {c} pixel {p}");
                    }
                }
            }
        }
    }

    #[test]
    fn frames_tensor_is_the_nchw_layout() {
        let states = [varied(4, 9), varied(4, 10)];
        let refs: Vec<&State> = states.iter().collect();
        let t = frames_tensor(&refs, Modality::Depth).unwrap();
        assert_eq!(t.dims(), &[2, FRAMES_PER_STATE, 4, 4]);
        let mut want = vec![0f32; 2 * State::plane_len(4)];
        write_frames(&refs, Modality::Depth, FrameLayout::Nchw, &mut want).unwrap();
        assert_eq!(t.flatten_all().unwrap().to_vec1::<f32>().unwrap(), want);
        // Byte 1 of the first state's depth: 1 * 17 + 3 * 9.
        assert_eq!(want[1], 44.0 * (1.0f32 / 255.0));
    }

    #[test]
    fn mixed_sizes_short_frames_and_a_wrong_buffer_are_refused() {
        let (a, b) = (varied(4, 1), varied(5, 1));
        let mut out = vec![0f32; 2 * State::plane_len(4)];
        let err = write_frames(&[&a, &b], Modality::Gray, FrameLayout::Nchw, &mut out).unwrap_err();
        assert!(matches!(err, ModelError::MixedFrameSize { expected: 4, found: 5 }), "{err}");
        let mut short = varied(4, 1);
        short.gray.pop();
        let err = write_frames(&[&a, &short], Modality::Gray, FrameLayout::ChannelsLast, &mut out).unwrap_err();
        assert!(err.to_string().contains("holds 127 bytes of frames, not 128"), "{err}");
        let err = write_frames(&[&a], Modality::Gray, FrameLayout::Nchw, &mut out).unwrap_err();
        assert!(err.to_string().contains("need 128 values, the buffer holds 256"), "{err}");
    }
}
