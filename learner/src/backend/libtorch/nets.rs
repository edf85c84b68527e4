//! The paper's networks written once more, as libtorch calls, over named
//! parameters. The names, shapes and layer order are those of
//! `hri_common::model` (the same safetensors files load in both backends);
//! the parity tests check that both give the same outputs and updates.

use crate::error::{LearnerError, Result};
use hri_common::model::arch::{C1_GEOMETRY, C23_GEOMETRY};
use hri_common::model::weights::validate;
use hri_common::model::{HostTensor, NetKind, TensorMap, TrunkDims};
use std::collections::HashMap;
use tch::{Device, Kind, Tensor};

/// A net's parameters on a device, by name, in the order of its shapes.
pub struct Net {
    pub kind: NetKind,
    pub frame_size: usize,
    pub names: Vec<String>,
    pub tensors: Vec<Tensor>,
    index: HashMap<String, usize>,
    /// What its convolutions and linear layers compute in: `Kind::Float`, or
    /// `Kind::BFloat16` (`super::TchPrecision`); the tensors stay f32.
    pub compute: Kind,
}

impl Net {
    /// The tensors of `map` (checked by name, shape and finiteness) on `device`;
    /// `trainable` ones record gradients; with `channels_last` the convolution
    /// weights are laid out channels-last (see [`channels_last`]).
    pub fn from_map(
        kind: NetKind,
        dims: &TrunkDims,
        map: &TensorMap,
        device: Device,
        trainable: bool,
        layout_channels_last: bool,
        source: &str,
    ) -> Result<Net> {
        validate(kind, dims.frame_size, map, source)?;
        let mut names = Vec::new();
        let mut tensors = Vec::new();
        for (name, shape) in kind.shapes(dims) {
            let host = &map[&name];
            let dims: Vec<i64> = shape.iter().map(|&d| d as i64).collect();
            let mut t = Tensor::f_from_slice(&host.data)?.f_reshape(dims.as_slice())?.to_device(device);
            if layout_channels_last {
                t = channels_last(&t)?;
            }
            tensors.push(t.f_set_requires_grad(trainable)?);
            names.push(name);
        }
        let index = names.iter().enumerate().map(|(i, n)| (n.clone(), i)).collect();
        Ok(Net { kind, frame_size: dims.frame_size, names, tensors, index, compute: Kind::Float })
    }

    pub fn get(&self, name: &str) -> &Tensor {
        &self.tensors[self.index[name]]
    }

    pub fn export(&self) -> Result<TensorMap> {
        let mut out = TensorMap::new();
        for (name, t) in self.names.iter().zip(&self.tensors) {
            out.insert(name.clone(), host(t)?);
        }
        Ok(out)
    }

    /// Replaces every value with those of `map` (checked like [`Net::from_map`]).
    pub fn import(&mut self, map: &TensorMap, source: &str) -> Result<()> {
        validate(self.kind, self.frame_size, map, source)?;
        let _guard = tch::no_grad_guard();
        for (name, t) in self.names.iter().zip(self.tensors.iter_mut()) {
            let src = Tensor::f_from_slice(&map[name].data)?.f_reshape(t.size().as_slice())?.to_device(t.device());
            t.f_copy_(&src)?;
        }
        Ok(())
    }

    /// Copies `other`'s values into this net (the target sync).
    pub fn copy_from(&mut self, other: &Net) -> Result<()> {
        let _guard = tch::no_grad_guard();
        for (t, src) in self.tensors.iter_mut().zip(&other.tensors) {
            t.f_copy_(src)?;
        }
        Ok(())
    }

    /// The trainable tensors whose name starts with `prefix` (a Qnet stream, or all of Pnet).
    pub fn indices_with_prefix(&self, prefix: &str) -> Vec<usize> {
        (0..self.names.len()).filter(|&i| self.names[i].starts_with(prefix)).collect()
    }
}

/// A 4-D tensor with the same values laid out channels-last (NHWC in memory,
/// NCHW to every op): oneDNN's CPU convolutions train about 1.7-1.8x as
/// fast in this layout here (BENCHMARKS.md). Other tensors are returned as they are.
/// In-place updates keep the layout.
pub fn channels_last(t: &Tensor) -> Result<Tensor> {
    if t.dim() != 4 {
        return Ok(t.shallow_clone());
    }
    Ok(t.f_permute([0, 2, 3, 1])?.f_contiguous()?.f_permute([0, 3, 1, 2])?)
}

/// A tensor copied to the host as f32.
pub fn host(t: &Tensor) -> Result<HostTensor> {
    let shape: Vec<usize> = t.size().iter().map(|&d| d as usize).collect();
    let flat = t.f_detach()?.to_device(Device::Cpu).to_kind(Kind::Float).f_reshape([-1])?;
    let data = Vec::<f32>::try_from(&flat).map_err(LearnerError::from)?;
    Ok(HostTensor { shape, data })
}

/// Rows of a `[B, N]` tensor, copied to the host.
pub fn rows<const N: usize>(t: &Tensor) -> Result<Vec<[f32; N]>> {
    let h = host(t)?;
    Ok(h.data.chunks(N).map(|r| std::array::from_fn(|i| r[i])).collect())
}

/// `t` in the net's compute precision: a differentiable cast, so that the
/// gradients reach the f32 weights, as under PyTorch's autocast.
fn cast(net: &Net, t: &Tensor) -> Result<Tensor> {
    if t.kind() == net.compute {
        Ok(t.shallow_clone())
    } else {
        Ok(t.f_to_kind(net.compute)?)
    }
}

/// A net's output as f32, whatever it computed in.
fn output(t: Tensor) -> Result<Tensor> {
    if t.kind() == Kind::Float {
        Ok(t)
    } else {
        Ok(t.f_to_kind(Kind::Float)?)
    }
}

fn conv(net: &Net, prefix: &str, layer: &str, x: &Tensor, stride: usize, padding: usize) -> Result<Tensor> {
    let w = cast(net, net.get(&format!("{prefix}{layer}.weight")))?;
    let b = cast(net, net.get(&format!("{prefix}{layer}.bias")))?;
    let (s, p) = (stride as i64, padding as i64);
    Ok(cast(net, x)?.f_conv2d(&w, Some(&b), [s, s], [p, p], [1, 1], 1)?)
}

fn pool(x: &Tensor) -> Result<Tensor> {
    Ok(x.f_max_pool2d([2, 2], [2, 2], [0, 0], [1, 1], false)?)
}

fn linear(net: &Net, name: &str, x: &Tensor) -> Result<Tensor> {
    let w = cast(net, net.get(&format!("{name}.weight")))?;
    let b = cast(net, net.get(&format!("{name}.bias")))?;
    Ok(cast(net, x)?.f_linear(&w, Some(&b))?)
}

/// C1 → ReLU → S1 → C2 → ReLU → S2 → C3 → ReLU → S3, flattened.
fn trunk(net: &Net, prefix: &str, x: &Tensor) -> Result<Tensor> {
    let x = pool(&conv(net, prefix, "c1", x, C1_GEOMETRY.stride, C1_GEOMETRY.padding)?.f_relu()?)?;
    let x = pool(&conv(net, prefix, "c2", &x, C23_GEOMETRY.stride, C23_GEOMETRY.padding)?.f_relu()?)?;
    let x = pool(&conv(net, prefix, "c3", &x, C23_GEOMETRY.stride, C23_GEOMETRY.padding)?.f_relu()?)?;
    Ok(x.f_flatten(1, -1)?)
}

/// One Qnet stream (`prefix` `gray.` or `depth.`): frames `[B, 8, S, S]` → q-values `[B, 4]`.
pub fn q_values(net: &Net, prefix: &str, frames: &Tensor) -> Result<Tensor> {
    let h = linear(net, &format!("{prefix}fc1"), &trunk(net, prefix, frames)?)?.f_relu()?;
    output(linear(net, &format!("{prefix}out"), &h)?)
}

/// Pnet's event logits `[B, 3]` for gray frames and one-hot actions.
pub fn pnet_logits(net: &Net, gray: &Tensor, actions_one_hot: &Tensor) -> Result<Tensor> {
    let image = linear(net, "fc1_image", &trunk(net, "", gray)?)?;
    let action = linear(net, "ac1", actions_one_hot)?.f_relu()?;
    let h = Tensor::f_cat(&[image, action], 1)?.f_relu()?;
    let h = linear(net, "fc2", &h)?.f_relu()?;
    output(linear(net, "fc3", &h)?)
}
