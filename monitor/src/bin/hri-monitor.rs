//! `hri-monitor`: the fleet's live page and `/metrics`, read-only.

use anyhow::{bail, Result};
use clap::Parser;
use hri_broker::ClientArgs;
use std::net::SocketAddr;

#[derive(Parser)]
#[command(
    name = "hri-monitor",
    version,
    about = "Watch the fleet: a live web page and /metrics, read-only",
    after_help = "On the secure profile: --zenoh broker-config/secure/monitor.json5, with HRI_ZENOH_SECRETS and \
                  HRI_ZENOH_CREDENTIALS (the monitor's user)."
)]
struct Cli {
    #[command(flatten)]
    client: ClientArgs,
    /// Where to serve the page (port 0: any free port, printed at start).
    #[arg(long, default_value = "127.0.0.1:9180")]
    listen: SocketAddr,
    /// The replay shard whose stats to show.
    #[arg(long, default_value = "main")]
    shard: String,
    /// Show the robots' newest frames. Off by default: the frames are people
    /// in public places. On the secure profile the monitor's role may not
    /// read them, so none arrive.
    #[arg(long)]
    frames: bool,
}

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
