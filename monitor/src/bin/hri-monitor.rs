//! `hri-monitor`: the fleet's live page and `/metrics`, read-only.

use anyhow::{bail, Result};
use clap::Parser;
use hri_monitor::cli::Cli;

#[tokio::main]
async fn main() -> Result<()> {
    hri_messages::telemetry::init_tracing();
    let cli = Cli::parse();
    hri_messages::fleet::keys::check_id("shard", &cli.shard)?;
    if !cli.listen.ip().is_loopback() {
        tracing::warn!(listen = %cli.listen, "the page has no login: anyone who reaches this address sees the fleet");
    }
    if cli.frames && std::env::var_os(hri_broker::session::CREDENTIALS_ENV).is_some() {
        tracing::warn!("--frames on a profile with access control: only a role that may read steps gets frames (the monitor role may not)");
    }
    let session = match hri_broker::open(&cli.client.source("monitor.json5"), &cli.client.endpoints()).await {
        Ok(s) => s,
        Err(e) => bail!("{e}"),
    };
    let shutdown = async {
        let mut term =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).expect("SIGTERM handler");
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {},
            _ = term.recv() => {},
        }
    };
    hri_monitor::run(session.clone(), cli.listen, &cli.shard, cli.frames, shutdown).await?;
    let _ = session.close().await;
    Ok(())
}
