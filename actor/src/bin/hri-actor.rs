//! `hri-actor`: one robot of the fleet. Parses arguments and calls the library.
//! (The simulator's own tools, recording included, are `hri-sim`'s.)

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use hri_actor::fleet::follower::{WeightsTrust, MAX_VERSION_JUMP};
use hri_actor::fleet::{run_actor, ActorRun, EpsilonSchedule, EpsilonScope};
use hri_actor::robot::detector::{DriverDetections, EventDetector, OpenCvDetector};
use hri_actor::robot::{RobotEnvironment, RobotSettings};
use hri_broker::router::wait_for_shutdown;
use hri_broker::ClientArgs;
use hri_common::fleet::{RobotId, WeightsKey};
use hri_sim::cli::{environment, EnvArgs, EnvKind};
use hri_sim::env::Environment;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Steps per episode of a robot, unless --episode-steps says otherwise.
const ROBOT_EPISODE_STEPS: usize = 100;

#[derive(Parser)]
#[command(name = "hri-actor", version, about = "One robot of the HRI fleet")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
enum DetectorKind {
    /// The events of the driver's replies (robot/python runs the paper's OpenCV detector).
    Driver,
    /// The actor's own: the paper's OpenCV detector run here on the frames
    /// received (a child process of --detector-python; robot/python installed).
    Opencv,
}

/// The flags of `--env robot` alone.
#[derive(Args)]
struct RobotArgs {
    /// Robot: seconds a command may take, action and capture included,
    /// before it is sent again.
    #[arg(long, default_value_t = 15.0)]
    robot_timeout_s: f64,
    /// Robot: where eye contact and smile come from.
    #[arg(long, value_enum, default_value = "driver")]
    detector: DetectorKind,
    /// Robot, --detector opencv: a Python with the hri-robot package installed.
    #[arg(long, default_value = "python3")]
    detector_python: PathBuf,
}

#[derive(Subcommand)]
enum Command {
    /// Act as one robot of the fleet: epsilon-greedy with the newest shared
    /// weights, every step to the replay service through a disk-backed outbox.
    Run {
        /// The robot's site (a key segment: letters, digits, '-', '_').
        #[arg(long)]
        site: String,
        /// The robot's id within its site.
        #[arg(long)]
        robot: String,
        #[command(flatten)]
        env: EnvArgs,
        #[command(flatten)]
        robot_io: RobotArgs,
        /// Steps to take, then drain the outbox and stop; 0 = until ctrl-c / SIGTERM.
        #[arg(long, default_value_t = 0)]
        steps: usize,
        /// The outbox folder (kept across restarts: what it holds is sent first).
        #[arg(long)]
        outbox: PathBuf,
        #[command(flatten)]
        client: ClientArgs,
        /// Epsilon decays linearly from 1 to 0.1 over this many steps (paper: 28,000).
        #[arg(long, default_value_t = 28_000)]
        epsilon_steps: u64,
        /// Count the schedule's steps per robot or over the fleet.
        #[arg(long, value_enum, default_value = "robot")]
        epsilon_scope: EpsilonScope,
        /// Pace of acting (a real robot: about 0.1); 0 = as fast as possible.
        #[arg(long, default_value_t = 10.0)]
        steps_per_second: f64,
        /// After the last step, seconds to wait for the outbox to drain.
        #[arg(long, default_value_t = 120)]
        drain_timeout_s: u64,
        /// Seconds between readout lines (steps/s, outbox depth, version).
        #[arg(long, default_value_t = 5)]
        readout_s: u64,
        /// The learner's public key (hex, from `hri-learner keygen`): weights
        /// not signed by it are refused. Without it weights are taken unsigned.
        #[arg(long)]
        weights_key: Option<PathBuf>,
        /// Refuse weights whose version is more than this above the one in use.
        #[arg(long, default_value_t = MAX_VERSION_JUMP)]
        max_version_jump: u64,
    },
}

fn main() -> ExitCode {
    hri_common::telemetry::run_binary(|| run(Cli::parse()))
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run {
            site,
            robot,
            env,
            robot_io: robot_args,
            steps,
            outbox,
            client,
            epsilon_steps,
            epsilon_scope,
            steps_per_second,
            drain_timeout_s,
            readout_s,
            weights_key,
            max_version_jump,
        } => {
            let robot = RobotId::new(&site, &robot)?;
            let key = weights_key
                .map(|p| WeightsKey::load(&p).with_context(|| format!("--weights-key {}", p.display())))
                .transpose()?;
            // A robot's environment needs the session: its settings are
            // checked now, the others are made (and checked) now.
            let (local, robot_io) = if env.env == EnvKind::Robot {
                (None, Some(robot_settings(&env, &robot_args, &robot)?))
            } else {
                (Some(environment(&env)?), None)
            };
            if !steps_per_second.is_finite() || steps_per_second < 0.0 {
                bail!("--steps-per-second must be >= 0, got {steps_per_second}");
            }
            let stop = Arc::new(AtomicBool::new(false));
            let run = |environment| ActorRun {
                robot: robot.clone(),
                env: environment,
                steps,
                outbox_dir: outbox,
                schedule: EpsilonSchedule { steps: epsilon_steps, ..EpsilonSchedule::PAPER },
                scope: epsilon_scope,
                steps_per_second,
                seed: env.seed,
                drain_timeout: Duration::from_secs(drain_timeout_s),
                readout_every: Duration::from_secs(readout_s.max(1)),
                trust: WeightsTrust { key, max_version_jump },
            };
            let runtime = tokio::runtime::Runtime::new()?;
            let summary = runtime.block_on(async {
                let flag = stop.clone();
                let shutdown = async move {
                    wait_for_shutdown().await;
                    // A robot's command being sent again gives up too.
                    flag.store(true, Ordering::SeqCst);
                };
                let session = hri_broker::open(&client.source("actor.json5"), &client.endpoints()).await?;
                let (environment, description) = match (local, robot_io) {
                    (Some(made), _) => made,
                    (None, settings) => {
                        robot_environment(&robot_args, settings.expect("checked above"), session.clone(), stop.clone())?
                    }
                };
                tracing::info!(env = %description, "actor starting");
                let summary =
                    run_actor(session.clone(), run(environment), shutdown).await.map_err(anyhow::Error::msg)?;
                let _ = session.close().await;
                anyhow::Ok(summary)
            })?;
            println!("{}", summary.to_line());
            Ok(())
        }
    }
}

/// The robot's settings from the arguments, checked.
fn robot_settings(args: &EnvArgs, io: &RobotArgs, robot: &RobotId) -> Result<RobotSettings> {
    hri_common::model::TrunkDims::new(args.frame_size)?;
    if !(io.robot_timeout_s.is_finite() && io.robot_timeout_s > 0.0) {
        bail!("--robot-timeout-s must be > 0, got {}", io.robot_timeout_s);
    }
    let episode_steps = args.episode_steps.unwrap_or(ROBOT_EPISODE_STEPS);
    if episode_steps == 0 {
        bail!("--episode-steps must be at least 1");
    }
    Ok(RobotSettings {
        robot: robot.clone(),
        frame_size: args.frame_size,
        episode_steps,
        timeout: Duration::from_secs_f64(io.robot_timeout_s),
        max_backoff: Duration::from_secs(2),
    })
}

fn robot_environment(
    args: &RobotArgs,
    settings: RobotSettings,
    session: zenoh::Session,
    stop: Arc<AtomicBool>,
) -> Result<(Box<dyn Environment + Send>, String)> {
    let robot = &settings.robot;
    let detector: Box<dyn EventDetector> = match args.detector {
        DetectorKind::Driver => Box::new(DriverDetections),
        DetectorKind::Opencv => Box::new(OpenCvDetector::start(&args.detector_python)?),
    };
    let description = format!("robot {robot} over {}", robot.io_act_key());
    Ok((Box::new(RobotEnvironment::new(session, settings, detector, stop)), description))
}
