//! The paper's networks in candle (CPU), and their weights.
//!
//! - [`arch`]: layer sizes and the dimensions a frame size gives (FC1 derived, too-small sizes refused);
//! - [`conv`], [`pool`]: the im2col convolution (C1 by its input's phases, `conv_phases`)
//!   and the 2x2 max-pool, both with their own backward;
//! - [`layers`]: a convolution layer and the conv-ReLU-pool trunk;
//! - [`qnet`], [`pnet`]: the dual-stream Qnet and the action-conditional Pnet;
//! - [`greedy`]: stream fusion and the greedy action;
//! - [`input`]: states and actions as tensors; [`threads`]: how the nets use the CPU's threads;
//! - [`params`]: the trainable tensors of a net, deterministic init, import/export;
//! - [`weights`]: safetensors files with stable names and metadata.

pub mod arch;
pub mod conv;
mod conv_phases;
pub mod error;
pub mod greedy;
pub mod input;
pub mod layers;
pub mod params;
pub mod pnet;
pub mod pool;
pub mod qnet;
pub mod simd;
pub mod threads;
pub mod weights;

pub use arch::{TrunkDims, PAPER_FRAME_SIZE};
pub use error::ModelError;
pub use greedy::GreedyMode;
pub use params::NetParams;
pub use pnet::Pnet;
pub use qnet::{DualQnet, Stream};
pub use weights::{HostTensor, NetKind, TensorMap, WeightsMeta};

/// A state whose neighbouring bytes differ, for the model's unit tests.
#[cfg(test)]
pub(crate) fn noise_state(size: usize, seed: u8) -> crate::State {
    let mut s = crate::State::blank(size);
    for (i, b) in s.gray.iter_mut().enumerate() {
        *b = (i as u8).wrapping_mul(31).wrapping_add(seed);
    }
    for (i, b) in s.depth.iter_mut().enumerate() {
        *b = (i as u8).wrapping_mul(17).wrapping_add(seed.wrapping_mul(3));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Action, Modality, State};

    fn output_shapes(size: usize) {
        let dims = TrunkDims::new(size).unwrap();
        let q = NetParams::new(NetKind::Qnet, dims, 1).unwrap().build_qnet().unwrap();
        let p = NetParams::new(NetKind::Pnet, dims, 2).unwrap().build_pnet().unwrap();
        let states = [noise_state(size, 1), noise_state(size, 2)];
        let refs: Vec<&State> = states.iter().collect();
        let gray = input::frames_tensor(&refs, Modality::Gray).unwrap();
        let depth = input::frames_tensor(&refs, Modality::Depth).unwrap();
        assert_eq!(q.q_values(Stream::Gray, &gray).unwrap().dims(), &[2, 4]);
        assert_eq!(q.q_values(Stream::Depth, &depth).unwrap().dims(), &[2, 4]);
        let acts = input::one_hot(&[Action::Wait, Action::Handshake]).unwrap();
        let e = p.probabilities(&gray, &acts).unwrap();
        assert_eq!(e.dims(), &[2, 3]);
        let v = e.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        assert!(v.iter().all(|x| (0.0..=1.0).contains(x)));
    }

    #[test]
    fn output_shapes_at_paper_size() {
        output_shapes(PAPER_FRAME_SIZE);
    }

    #[test]
    fn output_shapes_at_smallest_size() {
        output_shapes(TrunkDims::min_frame_size());
    }

    #[test]
    fn a_net_refuses_frames_of_another_size() {
        let q = NetParams::new(NetKind::Qnet, TrunkDims::new(100).unwrap(), 1).unwrap().build_qnet().unwrap();
        let s = noise_state(101, 0);
        let x = input::frames_tensor(&[&s], Modality::Gray).unwrap();
        assert!(q.q_values(Stream::Gray, &x).is_err());
    }

    #[test]
    fn same_seed_same_weights_other_seed_other_weights() {
        let dims = TrunkDims::new(100).unwrap();
        let a = NetParams::new(NetKind::Pnet, dims, 5).unwrap().export().unwrap();
        let b = NetParams::new(NetKind::Pnet, dims, 5).unwrap().export().unwrap();
        let c = NetParams::new(NetKind::Pnet, dims, 6).unwrap().export().unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn safetensors_round_trip_gives_identical_q_values() {
        let dims = TrunkDims::new(100).unwrap();
        let params = NetParams::new(NetKind::Qnet, dims, 11).unwrap();
        let meta = WeightsMeta { net: NetKind::Qnet, version: 7, frame_size: 100 };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("qnet.safetensors");
        weights::save_weights(&path, meta, &params.export().unwrap()).unwrap();
        let (meta2, tensors) = weights::load_weights(&path).unwrap();
        assert_eq!(meta2, meta);
        let loaded = NetParams::new(NetKind::Qnet, dims, 999).unwrap();
        loaded.import(&tensors, "qnet.safetensors").unwrap();
        let s = noise_state(100, 3);
        for (stream, m) in [(Stream::Gray, Modality::Gray), (Stream::Depth, Modality::Depth)] {
            let x = input::frames_tensor(&[&s], m).unwrap();
            let a = params.build_qnet().unwrap().q_values(stream, &x).unwrap().to_vec2::<f32>().unwrap();
            let b = loaded.build_qnet().unwrap().q_values(stream, &x).unwrap().to_vec2::<f32>().unwrap();
            assert_eq!(a, b);
        }
    }

    #[test]
    fn missing_or_misshapen_tensors_are_clear_errors() {
        let dims = TrunkDims::new(100).unwrap();
        let params = NetParams::new(NetKind::Qnet, dims, 1).unwrap();
        let mut t = params.export().unwrap();
        t.remove("depth.fc1.bias");
        let err = params.import(&t, "file.safetensors").unwrap_err();
        assert!(err.to_string().contains("\"depth.fc1.bias\" is missing"), "{err}");

        // Weights for 198 do not fit a net for 100: FC1 has another input size.
        let big = NetParams::new(NetKind::Qnet, TrunkDims::new(198).unwrap(), 1).unwrap().export().unwrap();
        let err = params.import(&big, "big.safetensors").unwrap_err();
        assert!(matches!(err, ModelError::WrongShape { ref name, .. } if name == "gray.fc1.weight"), "{err}");

        // A Pnet file is not a Qnet file.
        let meta = WeightsMeta { net: NetKind::Pnet, version: 1, frame_size: 100 };
        let pnet = NetParams::new(NetKind::Pnet, dims, 1).unwrap().export().unwrap();
        let bytes = weights::encode_weights(meta, &pnet).unwrap();
        let (m, tensors) = weights::decode_weights(&bytes, "p").unwrap();
        assert_eq!(m.net, NetKind::Pnet);
        assert!(params.import(&tensors, "p").is_err());

        // NaN weights are refused.
        let mut t = params.export().unwrap();
        t.get_mut("gray.out.bias").unwrap().data[0] = f32::NAN;
        assert!(matches!(params.import(&t, "nan").unwrap_err(), ModelError::NonFinite { .. }));
        assert!(weights::decode_weights(b"not safetensors", "junk").is_err());
    }
}
