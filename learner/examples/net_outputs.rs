//! Dumps what the candle networks of a checkpoint output for the first steps of a
//! dataset, with the exact inputs, so another implementation can be compared
//! against them (`learner/benches/pytorch_parity.py` does so with PyTorch).
//!
//! ```text
//! cargo run --example net_outputs -p hri-learner -- CHECKPOINT_DIR DATASET_DIR STEPS OUT_DIR
//! ```
//!
//! Writes `OUT_DIR/inputs.u8` (per step: 8 gray then 8 depth frames, row-major),
//! `OUT_DIR/actions.u8` (one action index per step) and `OUT_DIR/outputs.json`
//! (frame size, and per step the two streams' q-values and Pnet's probabilities).

use anyhow::{Context, Result};
use hri_common::dataset::DatasetReader;
use hri_common::model::input::{frames_tensor, one_hot};
use hri_common::model::Stream;
use hri_common::Modality;
use hri_learner::backend::candle::CandleBackend;
use hri_learner::backend::LearnerBackend;
use hri_learner::checkpoint::load_checkpoint;
use std::path::PathBuf;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [ckpt, dataset, steps, out] = args.as_slice() else {
        anyhow::bail!("usage: net_outputs CHECKPOINT_DIR DATASET_DIR STEPS OUT_DIR");
    };
    let ckpt = load_checkpoint(&PathBuf::from(ckpt)).context("failed to load checkpoint")?;
    let reader = DatasetReader::open(dataset)?;
    let n: usize = steps.parse().context("STEPS must be a number")?;
    let mut backend = CandleBackend::new(ckpt.config.frame_size, 0)?;
    backend.import_state(&ckpt.state, "checkpoint")?;
    let out = PathBuf::from(out);
    std::fs::create_dir_all(&out)?;
    let (mut inputs, mut actions, mut rows) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..n.min(reader.len()) {
        let step = reader.read_step(i)?;
        inputs.extend_from_slice(&step.state.gray);
        inputs.extend_from_slice(&step.state.depth);
        actions.push(step.action.index() as u8);
        let q = |s: Stream, m: Modality| -> Result<Vec<f32>> {
            let x = frames_tensor(&[&step.state], m)?;
            Ok(backend.qnet().q_values(s, &x)?.flatten_all()?.to_vec1::<f32>()?)
        };
        let gray = frames_tensor(&[&step.state], Modality::Gray)?;
        let p = backend.pnet().probabilities(&gray, &one_hot(&[step.action])?)?.flatten_all()?.to_vec1::<f32>()?;
        rows.push(serde_json::json!({
            "q_gray": q(Stream::Gray, Modality::Gray)?,
            "q_depth": q(Stream::Depth, Modality::Depth)?,
            "pnet": p,
        }));
    }
    std::fs::write(out.join("inputs.u8"), &inputs)?;
    std::fs::write(out.join("actions.u8"), &actions)?;
    let json = serde_json::json!({ "frame_size": ckpt.config.frame_size, "steps": rows });
    std::fs::write(out.join("outputs.json"), serde_json::to_vec_pretty(&json)?)?;
    println!("wrote {} steps to {}", rows.len(), out.display());
    Ok(())
}
