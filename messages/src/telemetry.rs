//! Logging set-up shared by every binary: `tracing` to stderr, filtered by
//! `RUST_LOG` (default `info`), coloured only on a terminal, so stdout stays
//! free for a command's own output.

use std::fmt::Display;
use std::process::ExitCode;

/// Installs the global subscriber; call once at the start of `main`.
pub fn init_tracing() {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()))
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
}

/// The whole `main` of a command-line binary: tracing installed, then `run`;
/// an error is printed on one line to stderr with its chain of causes
/// (`{:#}`, as `anyhow` writes it) and the process exits with failure,
/// rather than Rust's default debug dump of the error. Binaries that run
/// the nets use `hri_common::telemetry::run_binary`, which first settles
/// candle's threads.
pub fn run_binary<E: Display>(run: impl FnOnce() -> Result<(), E>) -> ExitCode {
    init_tracing();
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
