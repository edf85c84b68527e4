//! The project's router: a Zenoh session in router mode with one of the
//! router configs, so a fresh machine needs nothing but cargo (`cargo install
//! zenohd` takes ~26 min on 2 cores). `zenohd -c FILE` with the same file
//! does the same job where it is installed.

use crate::profiles::ConfigSource;
use crate::session::{open, Endpoints, SessionError};
use tracing::info;

/// Runs a router until ctrl-c or SIGTERM.
pub async fn run_router(config: &ConfigSource, endpoints: &Endpoints) -> Result<(), SessionError> {
    // Before anything else, so a stop request that comes early is not lost.
    let shutdown = wait_for_shutdown();
    let mode = crate::session::load_config(config, endpoints)?.get_json("mode").unwrap_or_default();
    if mode.trim() != "\"router\"" {
        return Err(SessionError::Config {
            path: config.shown(),
            reason: format!("mode is {mode}, a router config needs mode: \"router\""),
        });
    }
    let session = open(config, endpoints).await?;
    let _token = session
        .liveliness()
        .declare_token(hri_keys_alive_router(&session))
        .await
        .map_err(|e| SessionError::Open(e.to_string()))?;
    info!(zid = %session.zid(), config = %config.shown(), "router up");
    shutdown.await;
    info!("router shutting down");
    session.close().await.map_err(|e| SessionError::Open(e.to_string()))
}

fn hri_keys_alive_router(session: &zenoh::Session) -> String {
    format!("hri/v1/alive/router/{}", session.zid())
}

/// A future that resolves on ctrl-c or SIGTERM. The SIGTERM handler is
/// installed when this is called (inside a tokio runtime), not when the
/// future is first polled, so a signal that comes early is not lost.
pub fn wait_for_shutdown() -> impl std::future::Future<Output = ()> + Send + 'static {
    #[cfg(unix)]
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).expect("SIGTERM handler");
    async move {
        #[cfg(unix)]
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {}
            _ = term.recv() => {}
        }
        #[cfg(not(unix))]
        let _ = tokio::signal::ctrl_c().await;
    }
}
