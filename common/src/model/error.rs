//! Errors of the model layer: a frame size the architecture cannot take, and weights
//! files that do not fit the network.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("frame size {frame_size} is too small for the paper's network: the smallest size that works is {min}")]
    FrameTooSmall { frame_size: usize, min: usize },

    #[error("weights {source_name}: tensor {name:?} is missing (expected shape {expected:?})")]
    MissingTensor { source_name: String, name: String, expected: Vec<usize> },

    #[error("weights {source_name}: tensor {name:?} has shape {found:?}, expected {expected:?} (was it saved for another frame size?)")]
    WrongShape { source_name: String, name: String, expected: Vec<usize>, found: Vec<usize> },

    #[error("weights {source_name}: unexpected tensor {name:?}: this is not a {net} weights file")]
    UnexpectedTensor { source_name: String, name: String, net: &'static str },

    #[error("weights {source_name}: tensor {name:?} holds a non-finite value")]
    NonFinite { source_name: String, name: String },

    #[error("weights {source_name}: {reason}")]
    BadWeightsFile { source_name: String, reason: String },

    #[error("cannot access weights file {path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },

    #[error("states in one batch must share the frame size {expected}, found {found}")]
    MixedFrameSize { expected: usize, found: usize },

    #[error("frames that cannot be a network input: {0}")]
    BadFrames(String),

    #[error(transparent)]
    Candle(#[from] candle_core::Error),
}

pub type Result<T, E = ModelError> = std::result::Result<T, E>;
