//! hri-messages: what the fleet's processes say to each other, and nothing
//! that computes or opens a socket.
//!
//! It stands apart from `hri-common` so that the processes that only relay
//! or show messages (the router, the monitor) build without the neural-net
//! stack (candle, gemm, rayon).
//!
//! - [`interaction`]: actions, events, states and steps: the vocabulary of the paper.
//! - [`fleet`]: the fleet's key space, wire format and messages, the weights'
//!   signatures and the steps' content chain.
//! - [`telemetry`]: the `tracing` set-up and the `main` every command-line binary uses.

pub mod fleet;
pub mod interaction;
pub mod telemetry;

pub use interaction::{Action, Events, Modality, State, Step, FRAMES_PER_STATE, NUM_ACTIONS, NUM_EVENTS};
