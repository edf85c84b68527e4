//! Errors of the learner library.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum LearnerError {
    #[error(transparent)]
    Model(#[from] hri_common::model::ModelError),

    #[error("tensor computation failed: {0}")]
    Candle(#[from] candle_core::Error),

    #[error(transparent)]
    Dataset(#[from] hri_common::dataset::DatasetError),

    #[error("replay memory: {0}")]
    Replay(String),

    #[error("checkpoint {path}: {reason}")]
    Checkpoint { path: PathBuf, reason: String },

    #[error("cannot access {path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },

    #[error("invalid training configuration: {0}")]
    Config(String),

    /// A Pnet tape does not stand in for this episode; nothing was stepped.
    #[error("Pnet tape refused: {0}")]
    TapeRefused(String),

    #[error(transparent)]
    Log(#[from] crate::replay_service::log::LogError),

    #[error(transparent)]
    Wire(#[from] hri_common::fleet::WireError),

    #[cfg(feature = "fleet")]
    #[error(transparent)]
    Session(#[from] hri_broker::SessionError),

    #[error("zenoh: {0}")]
    Zenoh(String),

    /// libtorch refused an operation (the `tch` backend).
    #[cfg(feature = "tch")]
    #[error("libtorch: {0}")]
    Tch(#[from] tch::TchError),
}

pub type Result<T, E = LearnerError> = std::result::Result<T, E>;
