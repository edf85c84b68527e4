//! Logging set-up shared by every binary: `tracing` to stderr, filtered by
//! `RUST_LOG` (default `info`), coloured only on a terminal, so stdout stays
//! free for a command's own output.

/// Installs the global subscriber; call once at the start of `main`.
pub fn init_tracing() {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()))
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
}
