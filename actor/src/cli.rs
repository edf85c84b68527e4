//! `hri-actor`'s arguments, declared here so that the launcher builds its
//! command line from this type (a flag renamed here follows there).

use crate::fleet::follower::MAX_VERSION_JUMP;
use crate::fleet::EpsilonScope;
use clap::{Args, Parser, Subcommand, ValueEnum};
use hri_broker::ClientArgs;
use hri_sim::cli::EnvArgs;
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, Clone, PartialEq, Parser, Serialize)]
#[command(name = "hri-actor", version, about = "One robot of the HRI fleet")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Clone, Copy, PartialEq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DetectorKind {
    /// The events of the driver's replies (robot/python runs the paper's OpenCV detector).
    Driver,
    /// The actor's own: the paper's OpenCV detector run here on the frames
    /// received (a child process of --detector-python; robot/python installed).
    Opencv,
}

/// The flags of `--env robot` alone.
#[derive(Debug, Clone, PartialEq, Args, Serialize)]
pub struct RobotArgs {
    /// Robot: seconds a command may take, action and capture included,
    /// before it is sent again.
    #[arg(long, default_value_t = 15.0)]
    pub robot_timeout_s: f64,
    /// Robot: where eye contact and smile come from.
    #[arg(long, value_enum, default_value = "driver")]
    pub detector: DetectorKind,
    /// Robot, --detector opencv: a Python with the hri-robot package installed.
    #[arg(long, default_value = "python3")]
    pub detector_python: PathBuf,
}

#[derive(Debug, Clone, PartialEq, Subcommand, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Command {
    /// Act as one robot of the fleet: epsilon-greedy with the newest shared
    /// weights, every step to the replay service through a disk-backed outbox.
    Run(RunArgs),
}

/// `hri-actor run`'s flags.
#[derive(Debug, Clone, PartialEq, Args, Serialize)]
pub struct RunArgs {
    /// The robot's site (a key segment: letters, digits, '-', '_').
    #[arg(long)]
    pub site: String,
    /// The robot's id within its site.
    #[arg(long)]
    pub robot: String,
    #[command(flatten)]
    pub env: EnvArgs,
    #[command(flatten)]
    pub robot_io: RobotArgs,
    /// Steps to take, then drain the outbox and stop; 0 = until ctrl-c / SIGTERM.
    #[arg(long, default_value_t = 0)]
    pub steps: usize,
    /// The outbox folder (kept across restarts: what it holds is sent first).
    #[arg(long)]
    pub outbox: PathBuf,
    #[command(flatten)]
    pub client: ClientArgs,
    /// Epsilon decays linearly from 1 to 0.1 over this many steps (paper: 28,000).
    #[arg(long, default_value_t = 28_000)]
    pub epsilon_steps: u64,
    /// Count the schedule's steps per robot or over the fleet.
    #[arg(long, value_enum, default_value = "robot")]
    pub epsilon_scope: EpsilonScope,
    /// Pace of acting (a real robot: about 0.1); 0 = as fast as possible.
    #[arg(long, default_value_t = 10.0)]
    pub steps_per_second: f64,
    /// After the last step, seconds to wait for the outbox to drain.
    #[arg(long, default_value_t = 120)]
    pub drain_timeout_s: u64,
    /// Seconds between readout lines (steps/s, outbox depth, version).
    #[arg(long, default_value_t = 5)]
    pub readout_s: u64,
    /// The learner's public key (hex, from `hri-learner keygen`): weights
    /// not signed by it are refused. Without it weights are taken unsigned.
    #[arg(long)]
    pub weights_key: Option<PathBuf>,
    /// Refuse weights whose version is more than this above the one in use.
    #[arg(long, default_value_t = MAX_VERSION_JUMP)]
    pub max_version_jump: u64,
}
