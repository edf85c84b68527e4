//! `hri-replay`: the fleet's replay service. Parses arguments and calls the library.

use anyhow::Result;
use clap::Parser;
use hri_broker::router::wait_for_shutdown;
use hri_learner::replay_service::cli::{Cli, Command, ExportArgs, ServeArgs};
use hri_learner::replay_service::export::{export, ExportFilter, SOURCES_FILE};
use hri_learner::replay_service::{run_replay, ReplayConfig};
use std::time::Duration;

fn main() -> Result<()> {
    hri_common::telemetry::init_tracing();
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Export(args)) => run_export(args),
        None => serve(cli.serve),
    }
}

fn run_export(args: ExportArgs) -> Result<()> {
    let filter = ExportFilter { sites: args.sites, robots: args.robots, records: args.records };
    let summary = export(&args.dir, &args.out, &filter, |done, total| {
        if done % 500 == 0 || done == total {
            eprintln!("exported {done} of {total} steps");
        }
    })?;
    println!(
        "wrote {}: {} steps in {} episodes, of the log's {} ({})",
        args.out.display(),
        summary.exported,
        summary.episodes,
        summary.scanned,
        summary.by_robot.iter().map(|(r, n)| format!("{r} {n}")).collect::<Vec<_>>().join(", ")
    );
    for (n, what) in [
        (summary.duplicates, "second records of a step, taken once"),
        (summary.other_frame_size, "steps of another frame size, left out"),
        (summary.unreadable, "records that are not a step, left out"),
    ] {
        if n > 0 {
            println!("  {n} {what}");
        }
    }
    println!("  {SOURCES_FILE} names each episode's site, robot and outbox");
    Ok(())
}

#[tokio::main]
async fn serve(cli: ServeArgs) -> Result<()> {
    let shutdown = wait_for_shutdown();
    hri_common::fleet::keys::check_id("shard", &cli.shard)?;
    let session = hri_broker::open(&cli.client.source("replay.json5"), &cli.client.endpoints()).await?;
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
