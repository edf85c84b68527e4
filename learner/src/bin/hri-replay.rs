//! `hri-replay`: the fleet's replay service. Parses arguments and calls the library.

use anyhow::Result;
use clap::Parser;
use hri_broker::router::wait_for_shutdown;
use hri_broker::Endpoints;
use hri_learner::replay_service::{run_replay, ReplayConfig};
use std::path::PathBuf;
use std::time::Duration;

#[derive(Parser)]
#[command(
    name = "hri-replay",
    version,
    about = "The fleet's replay service: stores every robot's steps, serves minibuffers"
)]
struct Cli {
    /// Zenoh client config [default: the local profile's replay.json5, embedded].
    #[arg(long)]
    zenoh: Option<PathBuf>,
    /// Connect to this router instead of the config's (repeatable).
    #[arg(long)]
    connect: Vec<String>,
    /// The shard's name in the key space.
    #[arg(long, default_value = "main")]
    shard: String,
    /// Replay memory capacity in steps (the paper's M held 13,938).
    #[arg(long, default_value_t = 14_000)]
    capacity: usize,
    /// Folder of the durable log (created if missing; its steps are loaded on start).
    #[arg(long, default_value = "runs/replay")]
    dir: PathBuf,
    /// Steps per log segment.
    #[arg(long, default_value_t = 1000)]
    segment_steps: u64,
    /// Frame side of the fleet's steps (the actors' --frame-size); a step of
    /// another size is refused and counted.
    #[arg(long, default_value_t = 198)]
    frame_size: usize,
    /// Milliseconds between log syncs (and acknowledgements).
    #[arg(long, default_value_t = 20)]
    sync_ms: u64,
}

#[tokio::main]
async fn main() -> Result<()> {
    hri_common::telemetry::init_tracing();
    let cli = Cli::parse();
    let shutdown = wait_for_shutdown();
    hri_common::fleet::keys::check_id("shard", &cli.shard)?;
    let zenoh = hri_broker::ConfigSource::given_or_local(cli.zenoh, "replay.json5");
    let session = hri_broker::open(&zenoh, &Endpoints { listen: vec![], connect: cli.connect }).await?;
    let config = ReplayConfig {
        shard: cli.shard,
        capacity: cli.capacity.max(1),
        dir: cli.dir,
        records_per_segment: cli.segment_steps,
        sync_every: Duration::from_millis(cli.sync_ms.max(1)),
        frame_size: cli.frame_size,
    };
    run_replay(session, config, shutdown).await?;
    Ok(())
}
