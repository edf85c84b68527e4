//! The `main` of every binary that runs the nets: [`hri_messages::telemetry`]'s,
//! with candle's element-wise pool kept to one thread first.

use std::fmt::Display;
use std::process::ExitCode;

pub use hri_messages::telemetry::init_tracing;

/// [`hri_messages::telemetry::run_binary`], after candle's element-wise pool
/// is kept to one thread ([`crate::model::threads`]), which must happen
/// before any thread starts.
pub fn run_binary<E: Display>(run: impl FnOnce() -> Result<(), E>) -> ExitCode {
    crate::model::threads::one_elementwise_thread();
    hri_messages::telemetry::run_binary(run)
}
