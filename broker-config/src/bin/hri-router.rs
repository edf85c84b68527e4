//! `hri-router`: a Zenoh router with one of the fleet's router configs.

use anyhow::Result;
use clap::Parser;
use hri_broker::router::run_router;
use hri_broker::Endpoints;
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "hri-router", version, about = "The fleet's Zenoh router (a Zenoh session in router mode)")]
struct Cli {
    /// A router config, e.g. broker-config/local/router.json5.
    #[arg(long, default_value = "broker-config/local/router.json5")]
    config: PathBuf,
    /// Listen on these endpoints instead of the config's (repeatable), e.g. tcp/127.0.0.1:7447.
    #[arg(long)]
    listen: Vec<String>,
    /// Connect to these routers instead of the config's (repeatable).
    #[arg(long)]
    connect: Vec<String>,
}

#[tokio::main]
async fn main() -> Result<()> {
    hri_common::telemetry::init_tracing();
    let cli = Cli::parse();
    run_router(&cli.config, &Endpoints { listen: cli.listen, connect: cli.connect }).await?;
    Ok(())
}
