//! `hri-replay`: the fleet's replay service. Parses arguments and calls the library.

use anyhow::Result;
use clap::{Args, Parser, Subcommand};
use hri_broker::router::wait_for_shutdown;
use hri_broker::ClientArgs;
use hri_common::model::PAPER_FRAME_SIZE;
use hri_learner::replay_service::export::{export, ExportFilter, SOURCES_FILE};
use hri_learner::replay_service::{run_replay, ReplayConfig};
use std::path::PathBuf;
use std::time::Duration;

#[derive(Parser)]
#[command(
    name = "hri-replay",
    version,
    about = "The fleet's replay service: stores every robot's steps, serves minibuffers",
    args_conflicts_with_subcommands = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    serve: ServeArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Write the replay log, or a part of it, as a dataset folder (PNG frames,
    /// steps.csv, manifest.json) that hri-learner train-offline and
    /// hri-report --train-data read. Reads the log without changing it.
    Export(ExportArgs),
}

#[derive(Args)]
struct ExportArgs {
    /// Folder of the replay service's log (its --dir).
    #[arg(long, default_value = "runs/replay")]
    dir: PathBuf,
    /// The new dataset folder (refused if it holds a dataset).
    #[arg(long)]
    out: PathBuf,
    /// Only this site's steps (repeatable).
    #[arg(long = "site")]
    sites: Vec<String>,
    /// Only this robot's steps: `site/robot`, or a robot id at every site taken (repeatable).
    #[arg(long = "robot")]
    robots: Vec<String>,
    /// Only the selected records FROM..TO or FROM.. (from 0, in the order the
    /// log holds them now, oldest first, TO excluded). These are positions in
    /// the log, not the robots' step indices (sources.csv gives those).
    #[arg(long, value_parser = parse_range)]
    records: Option<(u64, Option<u64>)>,
}

fn parse_range(s: &str) -> Result<(u64, Option<u64>), String> {
    let (from, to) = s.split_once("..").ok_or_else(|| format!("{s:?} is not FROM..TO or FROM.. (e.g. 0..5000)"))?;
    let n = |v: &str| v.trim().parse::<u64>().map_err(|e| format!("{v:?} in {s:?}: {e}"));
    Ok((n(from)?, if to.trim().is_empty() { None } else { Some(n(to)?) }))
}

#[derive(Args)]
struct ServeArgs {
    #[command(flatten)]
    client: ClientArgs,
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
    #[arg(long, default_value_t = PAPER_FRAME_SIZE)]
    frame_size: usize,
    /// Milliseconds between log syncs (and acknowledgements).
    #[arg(long, default_value_t = 20)]
    sync_ms: u64,
}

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
