//! hri-learner: the central learner of the fleet.
//!
//! - [`config`]: the learning phase's settings, the paper's values by default;
//! - [`replay_memory`]: replay memory M as a trait, and the in-memory implementation;
//! - [`backend`]: the narrow seam to a tensor library (forward, backward,
//!   optimiser steps, weight import/export), and the candle backend;
//! - [`trainer`]: Algorithm 1's learning phase, written once over any backend;
//! - [`target_cache`]: each transition's target value computed once a phase;
//!   [`profile`]: where a phase's time went;
//! - [`bellman`]: the Bellman targets; [`stats`]: per-episode statistics;
//! - [`pnet_tape`]: one episode of Pnet's training, replayed by models that differ only in the reward table;
//! - [`checkpoint`]: resumable checkpoints; [`offline`]: training from a dataset folder;
//! - [`live`] (feature `fleet`): the fleet's learner over the replay service;
//! - [`replay_service`]: the fleet's replay service (store, durable log, and
//!   with the feature `fleet` its Zenoh front);
//! - [`cli`] (feature `fleet`): the binaries' arguments.
//!
//! The feature `fleet` (on by default) brings Zenoh and tokio; the evaluation
//! builds without it.
//!
//! The binary `hri-learner` (in `src/bin`) only parses arguments and calls [`offline`].

pub mod backend;
pub mod bellman;
pub mod checkpoint;
#[cfg(feature = "fleet")]
pub mod cli;
pub mod config;
pub mod error;
#[cfg(feature = "fleet")]
pub mod live;
pub mod offline;
pub mod pnet_tape;
pub mod profile;
pub mod replay_memory;
pub mod replay_service;
pub mod stats;
pub mod target_cache;
pub mod trainer;

pub use config::{PnetLoss, RmsPropConfig, TrainConfig};
pub use error::{LearnerError, Result};
