//! The libtorch backend (cargo feature `tch`): the same networks, losses and
//! optimisers as the candle backend, run by libtorch 2.13 on the CPU or a
//! CUDA device. The algorithm stays in [`crate::trainer`]; this file only
//! moves tensors.
//!
//! Fresh nets take their initial values from `hri_common::model::NetParams`
//! with the candle backend's seeds, so one seed gives the same starting
//! weights in both backends.

pub mod nets;
#[cfg(test)]
mod parity_tests;

use super::{BackendState, LearnerBackend};
use crate::config::{AdamConfig, PnetLoss, RmsPropConfig};
use crate::error::{LearnerError, Result};
use crate::replay_memory::Transition;
use hri_common::model::input::{write_frames, FrameLayout, FRAME_SCALE};
use hri_common::model::{NetKind, NetParams, Stream, TensorMap, TrunkDims};
use hri_common::Modality;
use hri_common::{State, NUM_ACTIONS, NUM_EVENTS};
use nets::{host, pnet_logits, q_values, rows, Net};
use tch::{Device, Kind, Tensor};

/// `--device`: `cpu`, `cuda` (device 0) or `cuda:N`.
pub fn parse_device(name: &str) -> Result<Device> {
    let device = match name {
        "cpu" => Device::Cpu,
        "cuda" => Device::Cuda(0),
        other => match other.strip_prefix("cuda:").and_then(|n| n.parse::<usize>().ok()) {
            Some(i) => Device::Cuda(i),
            None => return Err(LearnerError::Config(format!("unknown device {other:?}: use cpu, cuda or cuda:N"))),
        },
    };
    if let Device::Cuda(i) = device {
        let n = tch::Cuda::device_count();
        if !tch::Cuda::is_available() || i as i64 >= n {
            return Err(LearnerError::Config(format!(
                "device {name} asked for, but this libtorch sees {n} CUDA device(s) (is the wheel a CUDA build, and a GPU present?)"
            )));
        }
    }
    Ok(device)
}

/// `HRI_TCH_CHANNELS_LAST=0` opts out of the channels-last CPU layout.
pub const CHANNELS_LAST_ENV: &str = "HRI_TCH_CHANNELS_LAST";

/// How the CPU convolutions lay out their tensors in memory (the values and
/// every op's NCHW view are the same either way).
///
/// Channels-last is the CPU default: oneDNN trains the paper's nets 1.7-1.8x
/// as fast here with it (BENCHMARKS.md). Both layouts differ from candle only
/// by f32 rounding; where that rounding decides a discrete choice (which of a
/// max-pool window's near-equal values wins, which side of zero a ReLU input
/// falls), the gradient takes the other path and an RMSprop accumulator can
/// move by up to a tenth of its scale. That happens in both layouts, more
/// often in channels-last, whose sums are ordered further from candle's (the
/// `rounding_flips_*` parity test measures it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TchLayout {
    Nchw,
    ChannelsLast,
}

impl TchLayout {
    /// Channels-last on the CPU unless `HRI_TCH_CHANNELS_LAST=0`; NCHW on CUDA
    /// (channels-last is measured on the CPU only). Other values are warned
    /// about and leave the default.
    pub fn for_device(device: Device) -> TchLayout {
        let value = env_switch(CHANNELS_LAST_ENV, "0 (NCHW) or 1 (channels-last)");
        if device != Device::Cpu {
            if value.is_some() {
                tracing::warn!("{CHANNELS_LAST_ENV} applies to the CPU only; CUDA runs NCHW");
            }
            return TchLayout::Nchw;
        }
        match value {
            Some(false) => TchLayout::Nchw,
            _ => TchLayout::ChannelsLast,
        }
    }
}

/// `HRI_TCH_BF16=1` opts in to bfloat16 convolutions and linear layers.
pub const BF16_ENV: &str = "HRI_TCH_BF16";

/// What the nets' convolutions and linear layers compute in.
///
/// `Bf16` is what PyTorch's CPU autocast does: each conv and linear casts
/// its input, weight and bias to bfloat16 (a differentiable cast), the
/// outputs are cast back to f32, and the weights, gradients and RMSprop or
/// SGD state stay f32. On a CPU with AVX512_BF16, oneDNN then runs bf16
/// kernels. It is opt-in only: bfloat16 keeps 8 bits of mantissa, so losses,
/// rewards and the learned policy differ from f32 runs (BENCHMARKS.md
/// measures by how much on the `quick` report).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TchPrecision {
    F32,
    Bf16,
}

impl TchPrecision {
    /// F32 unless `HRI_TCH_BF16=1`; other values are warned about and leave f32.
    pub fn from_env() -> TchPrecision {
        match env_switch(BF16_ENV, "0 (f32, the default) or 1 (bfloat16)") {
            Some(true) => TchPrecision::Bf16,
            _ => TchPrecision::F32,
        }
    }

    fn kind(self) -> Kind {
        match self {
            TchPrecision::F32 => Kind::Float,
            TchPrecision::Bf16 => Kind::BFloat16,
        }
    }
}

/// An on/off environment switch: `Some(false)` for `0`, `Some(true)` for `1`,
/// `None` when unset or (with a warning naming `takes`) any other value.
fn env_switch(name: &str, takes: &str) -> Option<bool> {
    match std::env::var(name).ok().as_deref() {
        None => None,
        Some("0") => Some(false),
        Some("1") => Some(true),
        Some(other) => {
            tracing::warn!(value = other, "{name} takes {takes}; ignored");
            None
        }
    }
}

/// Pnet, the learning Qnet, the target Qnet and the RMSprop accumulators, on one device.
pub struct TchBackend {
    device: Device,
    channels_last: bool,
    precision: TchPrecision,
    pnet: Net,
    qnet: Net,
    target: Net,
    /// RMSprop's g and g2 for every Qnet tensor, indexed like `qnet.tensors`.
    g: Vec<Tensor>,
    g2: Vec<Tensor>,
    /// Pnet's Adam moments and step count, made by the first Adam step (the frame ceiling only).
    pnet_adam: Option<(Vec<Tensor>, Vec<Tensor>, i32)>,
}

/// Optimiser state for every tensor of `n`: zeros like each, outside the graph.
fn zeros(n: &Net) -> Result<Vec<Tensor>> {
    n.tensors.iter().map(|t| Ok(t.f_zeros_like()?.f_set_requires_grad(false)?)).collect()
}

/// A minibatch on the device.
pub struct TchBatch {
    gray: Tensor,
    depth: Tensor,
    /// `[B, 1]` i64 action indices.
    actions: Tensor,
    actions_one_hot: Tensor,
    events: Tensor,
}

fn prefix(s: Stream) -> String {
    format!("{}.", s.prefix())
}

impl TchBackend {
    /// Fresh nets at `frame_size` on `device` in the device's default layout
    /// ([`TchLayout::for_device`]), initialised from `seed` exactly as
    /// [`super::candle::CandleBackend::new`] initialises them.
    pub fn new(frame_size: usize, seed: u64, device: Device) -> Result<TchBackend> {
        TchBackend::with_options(frame_size, seed, device, TchLayout::for_device(device), TchPrecision::from_env())
    }

    /// As [`TchBackend::new`], in `layout`, in f32.
    pub fn with_layout(frame_size: usize, seed: u64, device: Device, layout: TchLayout) -> Result<TchBackend> {
        TchBackend::with_options(frame_size, seed, device, layout, TchPrecision::F32)
    }

    /// As [`TchBackend::new`], in `layout`, computing in `precision`.
    pub fn with_options(
        frame_size: usize,
        seed: u64,
        device: Device,
        layout: TchLayout,
        precision: TchPrecision,
    ) -> Result<TchBackend> {
        let dims = TrunkDims::new(frame_size)?;
        let cl = layout == TchLayout::ChannelsLast;
        let pnet = NetParams::new(NetKind::Pnet, dims, seed.wrapping_mul(2))?.export()?;
        let qnet = NetParams::new(NetKind::Qnet, dims, seed.wrapping_mul(2).wrapping_add(1))?.export()?;
        let net = |kind, map, trainable, what| -> Result<Net> {
            let mut n = Net::from_map(kind, &dims, map, device, trainable, cl, what)?;
            n.compute = precision.kind();
            Ok(n)
        };
        let qnet_net = net(NetKind::Qnet, &qnet, true, "initial qnet")?;
        Ok(TchBackend {
            device,
            channels_last: cl,
            precision,
            pnet: net(NetKind::Pnet, &pnet, true, "initial pnet")?,
            target: net(NetKind::Qnet, &qnet, false, "initial qnet")?,
            g: zeros(&qnet_net)?,
            g2: zeros(&qnet_net)?,
            pnet_adam: None,
            qnet: qnet_net,
        })
    }

    pub fn device(&self) -> Device {
        self.device
    }

    /// Both streams' q-values of the learning Qnet for one state (the actor's
    /// inference, for the benchmark), gray then depth.
    pub fn q_values_of(&self, state: &State) -> Result<([f32; NUM_ACTIONS], [f32; NUM_ACTIONS])> {
        let _guard = tch::no_grad_guard();
        let q = |s: Stream, depth: bool| -> Result<[f32; NUM_ACTIONS]> {
            Ok(rows::<NUM_ACTIONS>(&q_values(&self.qnet, &prefix(s), &self.frames(&[state], depth)?)?)?[0])
        };
        Ok((q(Stream::Gray, false)?, q(Stream::Depth, true)?))
    }

    fn frames(&self, states: &[&State], depth: bool) -> Result<Tensor> {
        let size = self.qnet.frame_size;
        // candle's nets refuse other sizes (`ConvTrunk::check_input`); libtorch would run
        // sizes that give the same FC1 input (100-108 all end at 1x1), so check here.
        if states.is_empty() {
            return Err(LearnerError::Replay("an empty minibatch".into()));
        }
        if let Some(s) = states.iter().find(|s| {
            s.frame_size != size || s.gray.len() != State::plane_len(size) || s.depth.len() != State::plane_len(size)
        }) {
            return Err(LearnerError::Replay(format!(
                "a state of {}x{} frames in a minibatch for nets of {size}x{size}",
                s.frame_size, s.frame_size
            )));
        }
        let modality = if depth { Modality::Depth } else { Modality::Gray };
        let (b, c, s) = (states.len() as i64, hri_common::FRAMES_PER_STATE as i64, size as i64);
        if self.device != Device::Cpu {
            // To the device as u8, a quarter of the bytes, and converted there.
            let mut bytes = Vec::with_capacity(states.len() * State::plane_len(size));
            for st in states {
                bytes.extend_from_slice(if depth { &st.depth } else { &st.gray });
            }
            let x = Tensor::f_from_slice(&bytes)?.f_reshape([b, c, s, s])?.to_device(self.device);
            let mut x = x.f_to_kind(Kind::Float)?;
            let _ = x.f_mul_scalar_(FRAME_SCALE as f64)?;
            return Ok(x);
        }
        // On the CPU, the bytes are written once, as f32 in the nets' layout,
        // straight into the tensor's memory (`write_frames`).
        let (layout, shape) = if self.channels_last {
            (FrameLayout::ChannelsLast, [b, s, s, c])
        } else {
            (FrameLayout::Nchw, [b, c, s, s])
        };
        let mut x = Tensor::f_empty(shape, (Kind::Float, Device::Cpu))?;
        let len = states.len() * State::plane_len(size);
        {
            // SAFETY: `x` was just made, contiguous, of `len` f32s, and nothing
            // else refers to its storage; the slice is dropped before `x` is used.
            let out = unsafe { std::slice::from_raw_parts_mut(x.data_ptr() as *mut f32, len) };
            write_frames(states, modality, layout, out)?;
        }
        if self.channels_last {
            // [B, S, S, 8] viewed as [B, 8, S, S]: exactly channels-last strides.
            x = x.f_permute([0, 3, 1, 2])?;
        }
        Ok(x)
    }

    /// Pnet's BCE per transition and event, the candle backend's stable form:
    /// max(z, 0) - z y + log(1 + exp(-|z|)).
    fn pnet_bce(&self, b: &TchBatch) -> Result<Tensor> {
        let z = pnet_logits(&self.pnet, &b.gray, &b.actions_one_hot)?;
        Ok(z.f_relu()?.f_sub(&z.f_mul(&b.events)?)?.f_add(&z.f_abs()?.f_neg()?.f_exp()?.f_add_scalar(1.0)?.f_log()?)?)
    }

    fn zero_grads(net: &mut Net, which: &[usize]) {
        for &i in which {
            net.tensors[i].zero_grad();
        }
    }
}

impl LearnerBackend for TchBackend {
    type Batch = TchBatch;

    fn name(&self) -> &'static str {
        match (self.device, self.channels_last, self.precision) {
            (Device::Cpu, false, TchPrecision::F32) => "tch-cpu",
            (Device::Cpu, true, TchPrecision::F32) => "tch-cpu-channels-last",
            (Device::Cpu, false, TchPrecision::Bf16) => "tch-cpu-bf16",
            (Device::Cpu, true, TchPrecision::Bf16) => "tch-cpu-channels-last-bf16",
            (_, _, TchPrecision::F32) => "tch-cuda",
            (_, _, TchPrecision::Bf16) => "tch-cuda-bf16",
        }
    }

    fn numerics(&self) -> String {
        format!("{}, {} threads", self.name(), tch::get_num_threads())
    }

    fn upload(&self, transitions: &[&Transition]) -> Result<TchBatch> {
        let states: Vec<&State> = transitions.iter().map(|t| t.state.as_ref()).collect();
        let n = transitions.len() as i64;
        let idx: Vec<i64> = transitions.iter().map(|t| t.action.index() as i64).collect();
        let one_hot = hri_common::model::input::one_hot_values(transitions.iter().map(|t| t.action));
        let events: Vec<f32> = transitions.iter().flat_map(|t| t.events.as_array()).collect();
        let on = |v: Tensor| v.to_device(self.device);
        Ok(TchBatch {
            gray: self.frames(&states, false)?,
            depth: self.frames(&states, true)?,
            actions: on(Tensor::f_from_slice(&idx)?.f_reshape([n, 1])?),
            actions_one_hot: on(Tensor::f_from_slice(&one_hot)?.f_reshape([n, NUM_ACTIONS as i64])?),
            events: on(Tensor::f_from_slice(&events)?.f_reshape([n, NUM_EVENTS as i64])?),
        })
    }

    fn pnet_sgd_step(&mut self, b: &TchBatch, lr: f64, reduction: PnetLoss) -> Result<f32> {
        let all: Vec<usize> = (0..self.pnet.tensors.len()).collect();
        Self::zero_grads(&mut self.pnet, &all);
        let per = self.pnet_bce(b)?;
        let loss = match reduction {
            PnetLoss::Mean => per.f_mean(Kind::Float)?,
            // Mean over the events (eq. 8), summed over the minibatch: the
            // mean over both times the minibatch's size.
            PnetLoss::Sum => per.f_mean(Kind::Float)?.f_mul_scalar(per.size()[0] as f64)?,
        };
        loss.f_backward()?;
        let _guard = tch::no_grad_guard();
        for t in self.pnet.tensors.iter_mut() {
            let step = t.grad().f_mul_scalar(lr)?;
            let _ = t.f_sub_(&step)?;
        }
        Ok(host(&per.f_mean(Kind::Float)?)?.data[0])
    }

    fn pnet_adam_step(&mut self, b: &TchBatch, adam: &AdamConfig) -> Result<f32> {
        let all: Vec<usize> = (0..self.pnet.tensors.len()).collect();
        Self::zero_grads(&mut self.pnet, &all);
        let mean = self.pnet_bce(b)?.f_mean(Kind::Float)?;
        mean.f_backward()?;
        let _guard = tch::no_grad_guard();
        if self.pnet_adam.is_none() {
            self.pnet_adam = Some((zeros(&self.pnet)?, zeros(&self.pnet)?, 0));
        }
        let (m, v, t) = self.pnet_adam.as_mut().expect("made above");
        *t += 1;
        let (c1, c2) = (1.0 - adam.beta1.powi(*t), 1.0 - adam.beta2.powi(*t));
        for (i, w) in self.pnet.tensors.iter_mut().enumerate() {
            let g = w.grad();
            m[i] = m[i].f_mul_scalar(adam.beta1)?.f_add(&g.f_mul_scalar(1.0 - adam.beta1)?)?;
            v[i] = v[i].f_mul_scalar(adam.beta2)?.f_add(&g.f_mul(&g)?.f_mul_scalar(1.0 - adam.beta2)?)?;
            let denom = v[i].f_div_scalar(c2)?.f_sqrt()?.f_add_scalar(adam.epsilon)?;
            let step = m[i].f_div_scalar(c1)?.f_div(&denom)?.f_mul_scalar(adam.lr)?;
            let _ = w.f_sub_(&step)?;
        }
        Ok(host(&mean)?.data[0])
    }

    fn pnet_predict(&self, b: &TchBatch) -> Result<Vec<[f32; NUM_EVENTS]>> {
        let _guard = tch::no_grad_guard();
        rows::<NUM_EVENTS>(&pnet_logits(&self.pnet, &b.gray, &b.actions_one_hot)?.f_sigmoid()?)
    }

    fn target_max_q(&self, stream: Stream, states: &[&State]) -> Result<Vec<f32>> {
        let _guard = tch::no_grad_guard();
        let next = self.frames(states, stream == Stream::Depth)?;
        Ok(host(&q_values(&self.target, &prefix(stream), &next)?.f_amax([1], false)?)?.data)
    }

    fn qnet_step(
        &mut self,
        stream: Stream,
        b: &TchBatch,
        targets: &[f32],
        td_clip: f32,
        rmsprop: &RmsPropConfig,
    ) -> Result<Vec<[f32; NUM_ACTIONS]>> {
        let frames = match stream {
            Stream::Gray => &b.gray,
            Stream::Depth => &b.depth,
        };
        let p = prefix(stream);
        let which = self.qnet.indices_with_prefix(&p);
        Self::zero_grads(&mut self.qnet, &which);
        let q = q_values(&self.qnet, &p, frames)?;
        let q_taken = q.f_gather(1, &b.actions, false)?.f_squeeze_dim(1)?;
        let targets = Tensor::f_from_slice(targets)?.to_device(self.device);
        // As in the candle backend: the clipped TD error is a constant of the step.
        let delta = targets.f_sub(&q_taken.f_detach()?)?.f_clamp(-td_clip as f64, td_clip as f64)?;
        delta.f_mul(&q_taken)?.f_sum(Kind::Float)?.f_neg()?.f_backward()?;
        let _guard = tch::no_grad_guard();
        let rho = rmsprop.decay;
        for &i in &which {
            // In place, the candle optimiser's operations in its order (`candle/optim.rs`):
            // g = rho g + (1 - rho) d; g2 = rho g2 + (1 - rho) d^2; p -= lr d / sqrt(g2 - g^2 + eps).
            let d = self.qnet.tensors[i].grad();
            let _ = self.g[i].f_mul_scalar_(rho)?.f_add_(&d.f_mul_scalar(1.0 - rho)?)?;
            let _ = self.g2[i].f_mul_scalar_(rho)?.f_add_(&d.f_square()?.f_mul_scalar_(1.0 - rho)?)?;
            let mut denom = self.g2[i].f_sub(&self.g[i].f_square()?)?;
            let _ = denom.f_add_scalar_(rmsprop.epsilon)?.f_sqrt_()?;
            let mut step = d.f_div(&denom)?;
            let _ = step.f_mul_scalar_(rmsprop.lr)?;
            let _ = self.qnet.tensors[i].f_sub_(&step)?;
        }
        rows::<NUM_ACTIONS>(&q.f_detach()?)
    }

    fn sync_target(&mut self) -> Result<()> {
        self.target.copy_from(&self.qnet)
    }

    fn export_state(&self) -> Result<BackendState> {
        // The candle backend's optimiser names: `gray/g/gray.c1.weight`, ...
        let mut optimiser = TensorMap::new();
        for (i, name) in self.qnet.names.iter().enumerate() {
            let stream = name.split('.').next().unwrap_or_default();
            optimiser.insert(format!("{stream}/g/{name}"), host(&self.g[i])?);
            optimiser.insert(format!("{stream}/g2/{name}"), host(&self.g2[i])?);
        }
        Ok(BackendState {
            pnet: self.pnet.export()?,
            qnet: self.qnet.export()?,
            qnet_target: self.target.export()?,
            optimiser,
        })
    }

    fn import_state(&mut self, state: &BackendState, source_name: &str) -> Result<()> {
        self.pnet.import(&state.pnet, &format!("{source_name} (pnet)"))?;
        self.qnet.import(&state.qnet, &format!("{source_name} (qnet)"))?;
        self.target.import(&state.qnet_target, &format!("{source_name} (qnet target)"))?;
        for (i, name) in self.qnet.names.iter().enumerate() {
            let stream = name.split('.').next().unwrap_or_default();
            for (kind, slot) in [("g", &mut self.g), ("g2", &mut self.g2)] {
                let key = format!("{stream}/{kind}/{name}");
                let t = state.optimiser.get(&key).ok_or_else(|| LearnerError::Checkpoint {
                    path: source_name.into(),
                    reason: format!("optimiser tensor {key:?} is missing"),
                })?;
                let expected: Vec<usize> = slot[i].size().iter().map(|&d| d as usize).collect();
                if t.shape != expected {
                    return Err(LearnerError::Checkpoint {
                        path: source_name.into(),
                        reason: format!("optimiser tensor {key:?} has shape {:?}, expected {expected:?}", t.shape),
                    });
                }
                let dims: Vec<i64> = t.shape.iter().map(|&d| d as i64).collect();
                let imported = Tensor::f_from_slice(&t.data)?.f_reshape(dims.as_slice())?.to_device(self.device);
                // In the layout of the weight it follows (`zeros_like` gives fresh ones that layout).
                slot[i] = if self.channels_last { nets::channels_last(&imported)? } else { imported };
            }
        }
        Ok(())
    }
}
