//! Pnet, the action-conditional event predictor (paper 3.2, 4.4): the gray trunk to
//! S3 → 256, and the one-hot action → AC1 256 → ReLU, concatenated into FC1 (512)
//! → ReLU → FC2 128 → ReLU → FC3 3 → sigmoid.

use super::arch::{TrunkDims, AC1_UNITS, FC1_UNITS, PNET_FC2_UNITS};
use super::layers::ConvTrunk;
use crate::{NUM_ACTIONS, NUM_EVENTS};
use candle_core::{Module, Result, Tensor};
use candle_nn::{Linear, VarBuilder};

#[derive(Debug, Clone)]
pub struct Pnet {
    dims: TrunkDims,
    trunk: ConvTrunk,
    /// The 256 units of FC1 that come from S3.
    fc1_image: Linear,
    /// The action-encoding stream: the other 256 units of FC1.
    ac1: Linear,
    fc2: Linear,
    fc3: Linear,
}

impl Pnet {
    pub fn new(dims: TrunkDims, vb: VarBuilder) -> Result<Pnet> {
        Ok(Pnet {
            trunk: ConvTrunk::new(vb.clone())?,
            fc1_image: candle_nn::linear(dims.flat(), FC1_UNITS, vb.pp("fc1_image"))?,
            ac1: candle_nn::linear(NUM_ACTIONS, AC1_UNITS, vb.pp("ac1"))?,
            fc2: candle_nn::linear(FC1_UNITS + AC1_UNITS, PNET_FC2_UNITS, vb.pp("fc2"))?,
            fc3: candle_nn::linear(PNET_FC2_UNITS, NUM_EVENTS, vb.pp("fc3"))?,
            dims,
        })
    }

    pub fn dims(&self) -> &TrunkDims {
        &self.dims
    }

    /// Event logits `[B, 3]` (handshake, eye contact, smile) for gray frames
    /// `[B, 8, S, S]` and one-hot actions `[B, 4]`. Training uses the logits
    /// (a numerically stable BCE); [`Pnet::probabilities`] applies the sigmoid.
    pub fn logits(&self, gray: &Tensor, actions_one_hot: &Tensor) -> Result<Tensor> {
        ConvTrunk::check_input(&self.dims, gray)?;
        let image = self.fc1_image.forward(&self.trunk.forward(gray)?)?;
        let action = self.ac1.forward(actions_one_hot)?.relu()?;
        let h = Tensor::cat(&[image, action], 1)?.relu()?;
        let h = self.fc2.forward(&h)?.relu()?;
        self.fc3.forward(&h)
    }

    /// ê(t+1): event probabilities `[B, 3]`.
    pub fn probabilities(&self, gray: &Tensor, actions_one_hot: &Tensor) -> Result<Tensor> {
        candle_nn::ops::sigmoid(&self.logits(gray, actions_one_hot)?)
    }

    /// Every tensor of a Pnet weights file: `c1.weight`, ..., `fc3.bias`.
    pub fn shapes(dims: &TrunkDims) -> Vec<(String, Vec<usize>)> {
        let mut v = dims.trunk_shapes("");
        let mut lin = |name: &str, out: usize, inp: usize| {
            v.push((format!("{name}.weight"), vec![out, inp]));
            v.push((format!("{name}.bias"), vec![out]));
        };
        lin("fc1_image", FC1_UNITS, dims.flat());
        lin("ac1", AC1_UNITS, NUM_ACTIONS);
        lin("fc2", PNET_FC2_UNITS, FC1_UNITS + AC1_UNITS);
        lin("fc3", NUM_EVENTS, PNET_FC2_UNITS);
        v
    }
}
