//! hri-monitor: a read-only view of the fleet.
//!
//! It joins the fleet as a client that only reads ([`watch`]): the robots'
//! status, the learner's episode reports, the replay service's stats and
//! who is up (liveliness). What it knows ([`view`]) is served ([`server`]) as
//! a live page, as JSON and as `/metrics` for Prometheus ([`metrics`]). The
//! robots' frames ([`frames`]) are read and shown only with `--frames`.
//!
//! On the secure profile it logs in as the `monitor` role, whose access
//! control lets it read exactly these and put nothing (broker-config/src/acl.rs).

pub mod cli;
pub mod frames;
pub mod metrics;
pub mod server;
pub mod view;
pub mod watch;

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};

#[derive(Debug, thiserror::Error)]
pub enum MonitorError {
    #[error(transparent)]
    Watch(#[from] watch::WatchError),
    #[error("cannot listen on {addr}: {source}")]
    Listen { addr: SocketAddr, source: std::io::Error },
    #[error("the web server stopped: {0}")]
    Serve(std::io::Error),
}

/// Watches the fleet through `session` and serves the page on `listen`
/// until `shutdown` resolves.
pub async fn run(
    session: zenoh::Session,
    listen: SocketAddr,
    shard: &str,
    frames: bool,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> Result<(), MonitorError> {
    let view = Arc::new(Mutex::new(view::FleetView::new(shard, frames)));
    let _watch = watch::watch(&session, view.clone(), shard).await?;
    let listener =
        tokio::net::TcpListener::bind(listen).await.map_err(|source| MonitorError::Listen { addr: listen, source })?;
    let addr = listener.local_addr().map_err(|source| MonitorError::Listen { addr: listen, source })?;
    println!("{}http://{addr}/", hri_messages::fleet::MONITOR_SERVING_MARKER);
    tracing::info!(%addr, frames, "serving the fleet's page and /metrics");
    // On shutdown the event streams end first, so that open pages let the
    // graceful shutdown finish.
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let shutdown = async move {
        shutdown.await;
        let _ = stop_tx.send(true);
    };
    axum::serve(listener, server::router(view, stop_rx))
        .with_graceful_shutdown(shutdown)
        .await
        .map_err(MonitorError::Serve)
}
