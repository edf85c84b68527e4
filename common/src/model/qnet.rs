//! Qnet: two identical, independently trained streams (grayscale and depth),
//! each the conv trunk → FC1 256 → ReLU → 4 q-values (paper 3.1, 4.5).

use super::arch::{TrunkDims, FC1_UNITS};
use super::input::frames_tensor;
use super::layers::ConvTrunk;
use crate::Modality;
use crate::{State, NUM_ACTIONS};
use candle_core::{Module, Result, Tensor};
use candle_nn::{Linear, VarBuilder};

/// Which of the two Qnet streams.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stream {
    Gray,
    Depth,
}

impl Stream {
    pub const BOTH: [Stream; 2] = [Stream::Gray, Stream::Depth];

    /// The prefix of the stream's tensors in a Qnet weights file.
    pub fn prefix(self) -> &'static str {
        match self {
            Stream::Gray => "gray",
            Stream::Depth => "depth",
        }
    }
}

/// One Qnet stream: `[B, 8, S, S]` frames in [0, 1] → `[B, 4]` q-values.
#[derive(Debug, Clone)]
pub struct QnetStream {
    trunk: ConvTrunk,
    fc1: Linear,
    out: Linear,
}

impl QnetStream {
    pub fn new(dims: &TrunkDims, vb: VarBuilder) -> Result<QnetStream> {
        Ok(QnetStream {
            trunk: ConvTrunk::new(vb.clone())?,
            fc1: candle_nn::linear(dims.flat(), FC1_UNITS, vb.pp("fc1"))?,
            out: candle_nn::linear(FC1_UNITS, NUM_ACTIONS, vb.pp("out"))?,
        })
    }

    /// Names and shapes of the stream's tensors under `prefix` (e.g. `"gray."`).
    pub fn shapes(dims: &TrunkDims, prefix: &str) -> Vec<(String, Vec<usize>)> {
        let mut v = dims.trunk_shapes(prefix);
        v.push((format!("{prefix}fc1.weight"), vec![FC1_UNITS, dims.flat()]));
        v.push((format!("{prefix}fc1.bias"), vec![FC1_UNITS]));
        v.push((format!("{prefix}out.weight"), vec![NUM_ACTIONS, FC1_UNITS]));
        v.push((format!("{prefix}out.bias"), vec![NUM_ACTIONS]));
        v
    }
}

impl Module for QnetStream {
    fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let h = self.fc1.forward(&self.trunk.forward(x)?)?.relu()?;
        self.out.forward(&h)
    }
}

/// The dual-stream Qnet. The streams only meet in the greedy action ([`super::greedy`]).
#[derive(Debug, Clone)]
pub struct DualQnet {
    dims: TrunkDims,
    pub gray: QnetStream,
    pub depth: QnetStream,
}

impl DualQnet {
    pub fn new(dims: TrunkDims, vb: VarBuilder) -> Result<DualQnet> {
        Ok(DualQnet {
            gray: QnetStream::new(&dims, vb.pp(Stream::Gray.prefix()))?,
            depth: QnetStream::new(&dims, vb.pp(Stream::Depth.prefix()))?,
            dims,
        })
    }

    pub fn dims(&self) -> &TrunkDims {
        &self.dims
    }

    pub fn stream(&self, s: Stream) -> &QnetStream {
        match s {
            Stream::Gray => &self.gray,
            Stream::Depth => &self.depth,
        }
    }

    /// Q-values `[B, 4]` of one stream for frames `[B, 8, S, S]`.
    pub fn q_values(&self, s: Stream, frames: &Tensor) -> Result<Tensor> {
        ConvTrunk::check_input(&self.dims, frames)?;
        self.stream(s).forward(frames)
    }

    /// Both streams' q-values of one state, gray then depth: the actor's step.
    /// The streams run side by side: at batch 1 neither keeps both cores
    /// busy alone. Each stream's numbers are the same as when run alone.
    pub fn q_values_of(&self, state: &State) -> super::error::Result<([f32; NUM_ACTIONS], [f32; NUM_ACTIONS])> {
        let one = |s: Stream, m: Modality| -> super::error::Result<[f32; NUM_ACTIONS]> {
            let v = self.q_values(s, &frames_tensor(&[state], m)?)?.flatten_all()?.to_vec1::<f32>()?;
            Ok([v[0], v[1], v[2], v[3]])
        };
        let (gray, depth) = rayon::join(|| one(Stream::Gray, Modality::Gray), || one(Stream::Depth, Modality::Depth));
        Ok((gray?, depth?))
    }

    /// Every tensor of a Qnet weights file: `gray.c1.weight`, ..., `depth.out.bias`.
    pub fn shapes(dims: &TrunkDims) -> Vec<(String, Vec<usize>)> {
        Stream::BOTH.iter().flat_map(|s| QnetStream::shapes(dims, &format!("{}.", s.prefix()))).collect()
    }
}
