//! The building blocks: a convolution layer (im2col op + bias) and the
//! conv → ReLU → 2x2 max-pool trunk shared by a Qnet stream and Pnet.

use super::arch::{
    TrunkDims, C1_FILTERS, C1_GEOMETRY, C1_KERNEL, C23_GEOMETRY, C2_FILTERS, C2_KERNEL, C3_FILTERS, C3_KERNEL,
};
use super::conv::{add_channel_bias, conv2d_im2col, ConvGeometry};
use super::pool::max_pool_2x2;
use crate::FRAMES_PER_STATE;
use candle_core::{Module, Result, Tensor};
use candle_nn::VarBuilder;

/// A square convolution with bias; weight `[out, in, k, k]`, bias `[out]`.
#[derive(Debug, Clone)]
pub struct Conv {
    weight: Tensor,
    bias: Tensor,
    geometry: ConvGeometry,
}

impl Conv {
    pub fn new(inputs: usize, outputs: usize, kernel: usize, geometry: ConvGeometry, vb: VarBuilder) -> Result<Conv> {
        let weight = vb.get((outputs, inputs, kernel, kernel), "weight")?;
        let bias = vb.get(outputs, "bias")?;
        Ok(Conv { weight, bias, geometry })
    }
}

impl Module for Conv {
    fn forward(&self, x: &Tensor) -> Result<Tensor> {
        add_channel_bias(&conv2d_im2col(x, &self.weight, self.geometry)?, &self.bias)
    }
}

/// C1 → ReLU → S1 → C2 → ReLU → S2 → C3 → ReLU → S3, flattened: `[B, 8, S, S] -> [B, flat]`.
#[derive(Debug, Clone)]
pub struct ConvTrunk {
    c1: Conv,
    c2: Conv,
    c3: Conv,
}

impl ConvTrunk {
    pub fn new(vb: VarBuilder) -> Result<ConvTrunk> {
        Ok(ConvTrunk {
            c1: Conv::new(FRAMES_PER_STATE, C1_FILTERS, C1_KERNEL, C1_GEOMETRY, vb.pp("c1"))?,
            c2: Conv::new(C1_FILTERS, C2_FILTERS, C2_KERNEL, C23_GEOMETRY, vb.pp("c2"))?,
            c3: Conv::new(C2_FILTERS, C3_FILTERS, C3_KERNEL, C23_GEOMETRY, vb.pp("c3"))?,
        })
    }

    /// Checks that an input has the frame size these dims were built for.
    pub fn check_input(dims: &TrunkDims, x: &Tensor) -> Result<()> {
        match x.dims() {
            [_, c, h, w] if *c == FRAMES_PER_STATE && *h == dims.frame_size && *w == dims.frame_size => Ok(()),
            other => candle_core::bail!(
                "expected input [B, {FRAMES_PER_STATE}, {s}, {s}], got {other:?}",
                s = dims.frame_size
            ),
        }
    }
}

impl Module for ConvTrunk {
    fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let x = max_pool_2x2(&self.c1.forward(x)?.relu()?)?;
        let x = max_pool_2x2(&self.c2.forward(&x)?.relu()?)?;
        let x = max_pool_2x2(&self.c3.forward(&x)?.relu()?)?;
        x.flatten_from(1)
    }
}
