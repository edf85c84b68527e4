//! hri-common: everything the actor and the learner share, and nothing that opens a socket.
//!
//! - [`interaction`] and [`fleet`]: the vocabulary and the messages, defined
//!   in `hri-messages` (which the router and the monitor use without this
//!   crate's neural-net stack) and re-exported here.
//! - [`model`]: the paper's networks in candle (Pnet, the dual-stream Qnet), the
//!   im2col convolution and the max-pool they are built from, greedy fusion, and
//!   safetensors weights with stable names.
//! - [`confusion`]: the decision metrics of Tables 2-3 (F1 and the rest) against evaluator labels.
//! - [`reward`]: the reward function g (strict / neutral / kind / custom tables)
//!   and the direct reward of the Qnet_d baseline.
//! - [`dataset`]: the on-disk dataset folder (PNG frames, a steps table, a manifest).
//! - [`durable`]: the one atomic, durable file write every saved state goes through.
//! - [`telemetry`]: the `main` of every binary that runs the nets.

pub mod confusion;
pub mod dataset;
pub mod durable;
pub mod model;
pub mod reward;
pub mod telemetry;

pub use hri_messages::{fleet, interaction};
pub use interaction::{Action, Events, Modality, State, Step, FRAMES_PER_STATE, NUM_ACTIONS, NUM_EVENTS};
