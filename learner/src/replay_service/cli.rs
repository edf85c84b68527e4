//! `hri-replay`'s arguments, declared here so that the launcher builds its
//! command line from this type (a flag renamed here follows there).

use clap::{Args, Parser, Subcommand};
use hri_broker::ClientArgs;
use hri_common::model::PAPER_FRAME_SIZE;
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, Clone, PartialEq, Parser, Serialize)]
#[command(
    name = "hri-replay",
    version,
    about = "The fleet's replay service: stores every robot's steps, serves minibuffers",
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub serve: ServeArgs,
}

/// `hri-replay`'s subcommands (none: serve).
#[derive(Debug, Clone, PartialEq, Subcommand, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Command {
    /// Write the replay log, or a part of it, as a dataset folder (PNG frames,
    /// steps.csv, manifest.json) that hri-learner train-offline and
    /// hri-report --train-data read. Reads the log without changing it.
    Export(ExportArgs),
}

#[derive(Debug, Clone, PartialEq, Args, Serialize)]
pub struct ExportArgs {
    /// Folder of the replay service's log (its --dir).
    #[arg(long, default_value = "runs/replay")]
    pub dir: PathBuf,
    /// The new dataset folder (refused if it holds a dataset).
    #[arg(long)]
    pub out: PathBuf,
    /// Only this site's steps (repeatable).
    #[arg(long = "site")]
    pub sites: Vec<String>,
    /// Only this robot's steps: `site/robot`, or a robot id at every site taken (repeatable).
    #[arg(long = "robot")]
    pub robots: Vec<String>,
    /// Only the selected records FROM..TO or FROM.. (from 0, in the order the
    /// log holds them now, oldest first, TO excluded). These are positions in
    /// the log, not the robots' step indices (sources.csv gives those).
    #[arg(long, value_parser = parse_range)]
    pub records: Option<(u64, Option<u64>)>,
}

fn parse_range(s: &str) -> Result<(u64, Option<u64>), String> {
    let (from, to) = s.split_once("..").ok_or_else(|| format!("{s:?} is not FROM..TO or FROM.. (e.g. 0..5000)"))?;
    let n = |v: &str| v.trim().parse::<u64>().map_err(|e| format!("{v:?} in {s:?}: {e}"));
    Ok((n(from)?, if to.trim().is_empty() { None } else { Some(n(to)?) }))
}

#[derive(Debug, Clone, PartialEq, Args, Serialize)]
pub struct ServeArgs {
    #[command(flatten)]
    pub client: ClientArgs,
    /// The shard's name in the key space.
    #[arg(long, default_value = "main")]
    pub shard: String,
    /// Replay memory capacity in steps (the paper's M held 13,938).
    #[arg(long, default_value_t = 14_000)]
    pub capacity: usize,
    /// Folder of the durable log (created if missing; its steps are loaded on start).
    #[arg(long, default_value = "runs/replay")]
    pub dir: PathBuf,
    /// Steps per log segment.
    #[arg(long, default_value_t = 1000)]
    pub segment_steps: u64,
    /// Frame side of the fleet's steps (the actors' --frame-size); a step of
    /// another size is refused and counted.
    #[arg(long, default_value_t = PAPER_FRAME_SIZE)]
    pub frame_size: usize,
    /// Milliseconds between log syncs (and acknowledgements).
    #[arg(long, default_value_t = 20)]
    pub sync_ms: u64,
}
