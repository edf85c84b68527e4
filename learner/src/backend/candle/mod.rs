//! The default backend: the candle networks of `hri_common::model` on the CPU,
//! pure Rust, nothing to install.

pub mod optim;

use super::{BackendState, LearnerBackend};
use crate::config::{AdamConfig, PnetLoss, RmsPropConfig};
use crate::error::Result;
use crate::replay_memory::Transition;
use candle_core::{DType, Device, Tensor};
use hri_common::model::input::{frames_tensor, one_hot};
use hri_common::model::{DualQnet, NetKind, NetParams, Pnet, Stream, TrunkDims};
use hri_common::Modality;
use hri_common::{State, NUM_ACTIONS, NUM_EVENTS};
use optim::{sgd_step, Adam, CentredRmsProp};

/// Pnet, the learning Qnet, the target Qnet and one RMSprop per Qnet stream.
pub struct CandleBackend {
    pnet_params: NetParams,
    pnet: Pnet,
    qnet_params: NetParams,
    qnet: DualQnet,
    target_params: NetParams,
    target: DualQnet,
    /// Indexed like [`Stream::BOTH`].
    rmsprop: [CentredRmsProp; 2],
    /// Pnet's Adam, made by the first Adam step (the frame ceiling only).
    pnet_adam: Option<Adam>,
}

/// A minibatch as tensors: frames `[B, 8, S, S]`, actions `[B, 1]` (u32) and one-hot, events `[B, 3]`.
pub struct CandleBatch {
    gray: Tensor,
    depth: Tensor,
    actions: Tensor,
    actions_one_hot: Tensor,
    events: Tensor,
}

fn stream_modality(s: Stream) -> Modality {
    match s {
        Stream::Gray => Modality::Gray,
        Stream::Depth => Modality::Depth,
    }
}

fn stream_index(s: Stream) -> usize {
    match s {
        Stream::Gray => 0,
        Stream::Depth => 1,
    }
}

impl CandleBackend {
    /// Fresh nets at `frame_size`, initialised from `seed` (Pnet and Qnet from
    /// different streams of it); the target Qnet starts equal to the Qnet.
    pub fn new(frame_size: usize, seed: u64) -> Result<CandleBackend> {
        let dims = TrunkDims::new(frame_size)?;
        let pnet_params = NetParams::new(NetKind::Pnet, dims, seed.wrapping_mul(2))?;
        let qnet_params = NetParams::new(NetKind::Qnet, dims, seed.wrapping_mul(2).wrapping_add(1))?;
        let target_params = NetParams::new(NetKind::Qnet, dims, 0)?;
        target_params.copy_from(&qnet_params)?;
        let stream_vars = |s: Stream| {
            let prefix = format!("{}.", s.prefix());
            qnet_params.vars().into_iter().filter(|(n, _)| n.starts_with(&prefix)).collect::<Vec<_>>()
        };
        let rmsprop =
            [CentredRmsProp::new(stream_vars(Stream::Gray))?, CentredRmsProp::new(stream_vars(Stream::Depth))?];
        Ok(CandleBackend {
            pnet: pnet_params.build_pnet()?,
            qnet: qnet_params.build_qnet()?,
            target: target_params.build_qnet()?,
            pnet_params,
            qnet_params,
            target_params,
            rmsprop,
            pnet_adam: None,
        })
    }

    /// Pnet's BCE(e, Pnet(s, a)) per transition and event, written on the
    /// logits, stable for large |z|: max(z, 0) - z y + log(1 + exp(-|z|)).
    fn pnet_bce(&self, b: &CandleBatch) -> Result<Tensor> {
        let z = self.pnet.logits(&b.gray, &b.actions_one_hot)?;
        Ok(((z.relu()? - (&z * &b.events)?)? + ((z.abs()?.neg()?.exp()? + 1.0)?.log()?))?)
    }

    /// The learning Qnet (what the actors act with).
    pub fn qnet(&self) -> &DualQnet {
        &self.qnet
    }

    pub fn pnet(&self) -> &Pnet {
        &self.pnet
    }
}

impl LearnerBackend for CandleBackend {
    type Batch = CandleBatch;

    fn name(&self) -> &'static str {
        "candle-cpu"
    }

    fn numerics(&self) -> String {
        format!("{}, {} threads", self.name(), candle_core::utils::get_num_threads())
    }

    fn upload(&self, transitions: &[&Transition]) -> Result<CandleBatch> {
        let states: Vec<&State> = transitions.iter().map(|t| t.state.as_ref()).collect();
        let actions: Vec<_> = transitions.iter().map(|t| t.action).collect();
        let idx: Vec<u32> = actions.iter().map(|a| a.index() as u32).collect();
        let events: Vec<f32> = transitions.iter().flat_map(|t| t.events.as_array()).collect();
        let n = transitions.len();
        Ok(CandleBatch {
            gray: frames_tensor(&states, Modality::Gray)?,
            depth: frames_tensor(&states, Modality::Depth)?,
            actions: Tensor::from_vec(idx, (n, 1), &Device::Cpu)?,
            actions_one_hot: one_hot(&actions)?,
            events: Tensor::from_vec(events, (n, NUM_EVENTS), &Device::Cpu)?,
        })
    }

    fn pnet_sgd_step(&mut self, b: &CandleBatch, lr: f64, reduction: PnetLoss) -> Result<f32> {
        let per = self.pnet_bce(b)?;
        let mean = per.mean_all()?;
        let loss = match reduction {
            PnetLoss::Mean => mean.clone(),
            // Mean over the events (eq. 8), summed over the minibatch: the
            // mean over both times the minibatch's size.
            PnetLoss::Sum => (&mean * per.dim(0)? as f64)?,
        };
        let grads = loss.backward()?;
        sgd_step(&self.pnet_params.vars(), &grads, lr)?;
        Ok(mean.to_scalar::<f32>()?)
    }

    fn pnet_adam_step(&mut self, b: &CandleBatch, adam: &AdamConfig) -> Result<f32> {
        let mean = self.pnet_bce(b)?.mean_all()?;
        let grads = mean.backward()?;
        if self.pnet_adam.is_none() {
            self.pnet_adam = Some(Adam::new(self.pnet_params.vars())?);
        }
        self.pnet_adam.as_mut().expect("made above").step(&grads, adam)?;
        Ok(mean.to_scalar::<f32>()?)
    }

    fn pnet_predict(&self, b: &CandleBatch) -> Result<Vec<[f32; NUM_EVENTS]>> {
        let p = self.pnet.probabilities(&b.gray, &b.actions_one_hot)?.detach();
        Ok(p.to_vec2::<f32>()?.into_iter().map(|r| [r[0], r[1], r[2]]).collect())
    }

    fn target_max_q(&self, stream: Stream, states: &[&State]) -> Result<Vec<f32>> {
        let next = frames_tensor(states, stream_modality(stream))?;
        Ok(self.target.q_values(stream, &next)?.detach().max(1)?.to_vec1::<f32>()?)
    }

    fn qnet_step(
        &mut self,
        stream: Stream,
        b: &CandleBatch,
        targets: &[f32],
        td_clip: f32,
        rmsprop: &RmsPropConfig,
    ) -> Result<Vec<[f32; NUM_ACTIONS]>> {
        let frames = match stream {
            Stream::Gray => &b.gray,
            Stream::Depth => &b.depth,
        };
        let q = self.qnet.q_values(stream, frames)?;
        let q_taken = q.gather(&b.actions, 1)?.squeeze(1)?;
        let targets = Tensor::from_slice(targets, targets.len(), &Device::Cpu)?;
        // The clipped TD error is a constant of the step: the gradient is
        // -Σ clip(B - Q) ∇Q, DQN's update of the squared loss with error clipping.
        let delta = (targets - q_taken.detach())?.clamp(-td_clip, td_clip)?;
        let surrogate = (delta * &q_taken)?.sum_all()?.neg()?;
        let grads = surrogate.backward()?;
        self.rmsprop[stream_index(stream)].step(&grads, rmsprop)?;
        let q = q.detach().to_dtype(DType::F32)?.to_vec2::<f32>()?;
        Ok(q.into_iter().map(|r| [r[0], r[1], r[2], r[3]]).collect())
    }

    fn sync_target(&mut self) -> Result<()> {
        self.target_params.copy_from(&self.qnet_params)?;
        Ok(())
    }

    fn export_state(&self) -> Result<BackendState> {
        let mut optimiser = self.rmsprop[0].export("gray/")?;
        optimiser.extend(self.rmsprop[1].export("depth/")?);
        Ok(BackendState {
            pnet: self.pnet_params.export()?,
            qnet: self.qnet_params.export()?,
            qnet_target: self.target_params.export()?,
            optimiser,
        })
    }

    fn import_state(&mut self, state: &BackendState, source_name: &str) -> Result<()> {
        self.pnet_params.import(&state.pnet, &format!("{source_name} (pnet)"))?;
        self.qnet_params.import(&state.qnet, &format!("{source_name} (qnet)"))?;
        self.target_params.import(&state.qnet_target, &format!("{source_name} (qnet target)"))?;
        self.rmsprop[0].import(&state.optimiser, "gray/", source_name)?;
        self.rmsprop[1].import(&state.optimiser, "depth/", source_name)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_summed_pnet_loss_steps_25_times_the_mean_on_a_minibatch_of_25() {
        super::super::check_summed_pnet_loss_is_25_times_the_mean(|| super::CandleBackend::new(100, 4).unwrap(), 100);
    }
}
