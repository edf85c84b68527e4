//! The stronger reader of [`super::ReaderKind::Vgg`], in libtorch: a
//! VGG-style stack of 3x3 convolutions at full resolution, then the paper's
//! action stream and FC2, trained with the same Adam and loss as the
//! paper's Pnet in the frame ceiling.

use super::Reader;
use crate::error::{EvalError, Result};
use hri_common::model::arch::{AC1_UNITS, PNET_FC2_UNITS};
use hri_common::model::input::{one_hot_values, write_frames, FrameLayout};
use hri_common::{Modality, State, FRAMES_PER_STATE, NUM_ACTIONS, NUM_EVENTS};
use hri_learner::backend::libtorch::nets::channels_last;
use hri_learner::backend::libtorch::parse_device;
use hri_learner::config::AdamConfig;
use hri_learner::replay_memory::Transition;
use std::collections::HashMap;
use tch::nn::{self, ModuleT, OptimizerConfig};
use tch::{Device, Kind, Tensor};

/// Filters of the five convolutions; each halves the side with a 2x2 max-pool.
pub const FILTERS: [i64; 5] = [16, 32, 64, 64, 128];
/// The image stream's fully connected layer (the paper's FC1 has 256).
pub const FC_UNITS: i64 = 512;

/// The side after the five pools: 198 gives 99, 49, 24, 12, 6.
pub fn final_side(frame_size: usize) -> i64 {
    FILTERS.iter().fold(frame_size as i64, |side, _| side / 2)
}

pub struct VggReader {
    vs: nn::VarStore,
    trunk: nn::SequentialT,
    image_fc: nn::Linear,
    action_fc: nn::Linear,
    fc2: nn::Linear,
    out: nn::Linear,
    /// Made at the first step, with that step's Adam settings.
    optimiser: Option<nn::Optimizer>,
    best: Option<HashMap<String, Tensor>>,
    frame_size: usize,
    device: Device,
}

impl VggReader {
    pub fn new(frame_size: usize, seed: u64, device: &str) -> Result<VggReader> {
        let device = parse_device(device)?;
        if final_side(frame_size) < 1 {
            return Err(EvalError::Config(format!("frame size {frame_size}: the stronger reader needs at least 32")));
        }
        tch::manual_seed(seed as i64);
        let vs = nn::VarStore::new(device);
        let root = vs.root();
        let mut trunk = nn::seq_t();
        let mut inputs = FRAMES_PER_STATE as i64;
        for (i, &filters) in FILTERS.iter().enumerate() {
            let conv = nn::ConvConfig { padding: 1, ..Default::default() };
            trunk = trunk
                .add(nn::conv2d(&root / format!("c{}", i + 1), inputs, filters, 3, conv))
                .add(nn::batch_norm2d(&root / format!("bn{}", i + 1), filters, Default::default()))
                .add_fn(|x| x.relu().max_pool2d_default(2));
            inputs = filters;
        }
        let flat = inputs * final_side(frame_size).pow(2);
        let image_fc = nn::linear(&root / "fc1", flat, FC_UNITS, Default::default());
        let action_fc = nn::linear(&root / "ac1", NUM_ACTIONS as i64, AC1_UNITS as i64, Default::default());
        let fc2 = nn::linear(&root / "fc2", FC_UNITS + AC1_UNITS as i64, PNET_FC2_UNITS as i64, Default::default());
        let out = nn::linear(&root / "out", PNET_FC2_UNITS as i64, NUM_EVENTS as i64, Default::default());
        if device == Device::Cpu {
            // oneDNN's CPU convolutions train faster channels-last (BENCHMARKS.md).
            tch::no_grad(|| -> Result<()> {
                for (_, mut var) in vs.variables() {
                    let laid_out = channels_last(&var)?;
                    var.set_data(&laid_out);
                }
                Ok(())
            })?;
        }
        Ok(VggReader { vs, trunk, image_fc, action_fc, fc2, out, optimiser: None, best: None, frame_size, device })
    }

    /// The gray frames `[B, 8, S, S]` (channels-last on the CPU) and the
    /// one-hot actions `[B, 4]` of `batch`.
    fn inputs(&self, batch: &[&Transition]) -> Result<(Tensor, Tensor)> {
        let states: Vec<&State> = batch.iter().map(|t| t.state.as_ref()).collect();
        let (b, s) = (batch.len() as i64, self.frame_size as i64);
        let mut frames = vec![0f32; batch.len() * State::plane_len(self.frame_size)];
        write_frames(&states, Modality::Gray, FrameLayout::ChannelsLast, &mut frames)?;
        let frames = Tensor::f_from_slice(&frames)?
            .f_reshape([b, s, s, FRAMES_PER_STATE as i64])?
            .f_permute([0, 3, 1, 2])?
            .to_device(self.device);
        let actions = one_hot_values(batch.iter().map(|t| t.action));
        let actions = Tensor::f_from_slice(&actions)?.f_reshape([b, NUM_ACTIONS as i64])?.to_device(self.device);
        Ok((frames, actions))
    }

    fn logits(&self, frames: &Tensor, actions: &Tensor, train: bool) -> Tensor {
        let image = self.trunk.forward_t(frames, train).flatten(1, -1).apply(&self.image_fc).relu();
        let action = actions.apply(&self.action_fc).relu();
        Tensor::cat(&[image, action], 1).apply(&self.fc2).relu().apply(&self.out)
    }

    fn targets(&self, batch: &[&Transition]) -> Result<Tensor> {
        let values: Vec<f32> = batch.iter().flat_map(|t| t.events.as_array()).collect();
        Ok(Tensor::f_from_slice(&values)?.f_reshape([batch.len() as i64, NUM_EVENTS as i64])?.to_device(self.device))
    }
}

impl Reader for VggReader {
    fn numerics(&self) -> String {
        format!(
            "tch-{}-vgg, {} threads",
            if self.device == Device::Cpu { "cpu-channels-last" } else { "cuda" },
            tch::get_num_threads()
        )
    }

    fn adam_step(&mut self, batch: &[&Transition], adam: &AdamConfig) -> Result<f32> {
        if self.optimiser.is_none() {
            let config = nn::Adam { beta1: adam.beta1, beta2: adam.beta2, wd: 0.0, eps: adam.epsilon, amsgrad: false };
            self.optimiser = Some(config.build(&self.vs, adam.lr)?);
        }
        let (frames, actions) = self.inputs(batch)?;
        let targets = self.targets(batch)?;
        let loss = self.logits(&frames, &actions, true).f_binary_cross_entropy_with_logits::<Tensor>(
            &targets,
            None,
            None,
            tch::Reduction::Mean,
        )?;
        let before = loss.f_double_value(&[])? as f32;
        let optimiser = self.optimiser.as_mut().expect("made above");
        optimiser.set_lr(adam.lr);
        optimiser.backward_step(&loss);
        Ok(before)
    }

    fn predict(&self, batch: &[&Transition]) -> Result<Vec<[f32; NUM_EVENTS]>> {
        let (frames, actions) = self.inputs(batch)?;
        let p = tch::no_grad(|| self.logits(&frames, &actions, false).sigmoid()).to_device(Device::Cpu);
        let flat = Vec::<f32>::try_from(p.to_kind(Kind::Float).f_reshape([-1])?)?;
        Ok(flat.chunks(NUM_EVENTS).map(|r| std::array::from_fn(|i| r[i])).collect())
    }

    fn keep_best(&mut self) -> Result<()> {
        // Batch norm's running statistics are variables too, so they are kept.
        self.best = Some(self.vs.variables().into_iter().map(|(name, t)| (name, t.detach().copy())).collect());
        Ok(())
    }

    fn restore_best(&mut self) -> Result<()> {
        let Some(best) = &self.best else { return Ok(()) };
        tch::no_grad(|| -> Result<()> {
            for (name, mut var) in self.vs.variables() {
                var.f_copy_(&best[&name])?;
            }
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hri_common::{Action, Events};
    use hri_learner::replay_memory::StepKey;
    use std::sync::Arc;

    fn transition(frame_size: usize, bright: bool, action: Action) -> Transition {
        let value = if bright { 200 } else { 40 };
        let plane = State::plane_len(frame_size);
        let state = State { frame_size, gray: vec![value; plane], depth: vec![255; plane] };
        Transition {
            key: StepKey { stream: 0, episode: 0, index: 0 },
            state: Arc::new(state),
            action,
            events: Events { handshake: false, eye_contact: bright, smile: false },
            terminal: true,
            next_state: None,
        }
    }

    #[test]
    fn the_paper_size_ends_in_6x6_cells() {
        assert_eq!(final_side(198), 6);
        assert!(VggReader::new(16, 1, "cpu").is_err());
    }

    #[test]
    fn it_learns_what_the_frames_show_and_keeps_its_best_weights() {
        tch::set_num_threads(2);
        let size = 64;
        let mut reader = VggReader::new(size, 3, "cpu").unwrap();
        let data: Vec<Transition> =
            (0..16).map(|i| transition(size, i % 2 == 0, Action::ALL[i % Action::ALL.len()])).collect();
        let batch: Vec<&Transition> = data.iter().collect();
        let adam = AdamConfig { lr: 1e-3, ..AdamConfig::default() };
        let first = reader.adam_step(&batch, &adam).unwrap();
        let mut last = first;
        for _ in 0..40 {
            last = reader.adam_step(&batch, &adam).unwrap();
        }
        assert!(last < first * 0.5, "loss {first} -> {last}");
        let p = reader.predict(&batch).unwrap();
        for (t, p) in data.iter().zip(&p) {
            assert_eq!(p[1] > 0.5, t.events.eye_contact, "{p:?}");
        }
        reader.keep_best().unwrap();
        for _ in 0..5 {
            reader.adam_step(&batch, &AdamConfig { lr: 0.5, ..adam }).unwrap();
        }
        assert_ne!(reader.predict(&batch).unwrap(), p, "a large step moves the outputs");
        reader.restore_best().unwrap();
        assert_eq!(reader.predict(&batch).unwrap(), p, "the kept weights give the kept outputs");
    }
}
