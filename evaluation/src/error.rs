//! Errors of the evaluation, each naming what it was doing.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error(transparent)]
    Model(#[from] hri_common::model::ModelError),
    #[error(transparent)]
    Learner(#[from] hri_learner::LearnerError),
    #[error(transparent)]
    Dataset(#[from] hri_common::dataset::DatasetError),
    #[error(transparent)]
    Scene(#[from] hri_sim::place::SceneConfigError),
    #[error("recording in the simulator failed: {0}")]
    Record(#[from] hri_sim::record::RecordError),
    #[error("tensor operation failed: {0}")]
    Tensor(#[from] candle_core::Error),
    #[cfg(feature = "tch")]
    #[error("libtorch failed: {0}")]
    Torch(#[from] tch::TchError),
    #[error("i/o error on \"{}\": {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("PNG encoding failed for \"{}\": {reason}", path.display())]
    Png { path: PathBuf, reason: String },
    /// A profile or input the report cannot run with; the message names the setting.
    #[error("{0}")]
    Config(String),
}

pub type Result<T, E = EvalError> = std::result::Result<T, E>;

/// Wraps an i/o error with the path it happened on.
pub fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> EvalError + '_ {
    move |source| EvalError::Io { path: path.to_path_buf(), source }
}
