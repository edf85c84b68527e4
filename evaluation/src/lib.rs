//! hri-evaluation: the paper's evaluation (section 5 and 6.3), reproduced on
//! the simulated public place, and the report command that runs it.
//!
//! - [`confusion`]: the decision metrics of Tables 2-3 (F1, TPR, TNR, FPR, FNR, accuracy);
//! - [`nets`]: trained nets loaded from a checkpoint, run in batches;
//! - [`test_set`]: Table 1 (Pnet accuracy) and the greedy decisions of Tables 2-3;
//! - [`live`]: a policy acting in the simulator, scored as Figure 5 counts reward;
//! - [`data`]: the recorded data the models train on and the labelled test set;
//! - [`protocol`]: which models are trained (Qnet_im, Qnet_d, the reward-table
//!   study, the penalty sweep) and the `quick` / `paper` profiles;
//! - [`report`]: runs the protocol and writes `REPORT.md`, `results.json` and the figures;
//! - [`frame_ceiling`]: the best a Pnet learns from the frames, its side run, and the label probe;
//! - [`reader`]: the net a ceiling or probe trains: the paper's Pnet, or a stronger reader;
//! - [`probe_reading`]: what a label probe's outputs rank and read the test states as;
//! - [`plot`]: the bar and line charts of the report, drawn as PNGs without a font or plotting crate.
//!
//! The binary `hri-report` (in `src/bin`) parses arguments and calls [`report::run_report`].

/// Moved to `hri_common` so the oracle (`hri_sim::oracle`) scores its policies the same way.
pub use hri_common::confusion;
pub mod data;
pub mod error;
pub mod frame_ceiling;
pub mod live;
pub mod nets;
pub mod plot;
pub mod probe_reading;
pub mod protocol;
pub mod reader;
pub mod report;
pub mod test_set;

pub use confusion::{Confusion, OneVsRest};
pub use error::{EvalError, Result};
