//! `hri-actor`: one robot of the fleet. Parses arguments and calls the library.
//! (The simulator's own tools, recording included, are `hri-sim`'s.)

use anyhow::{bail, Context, Result};
use clap::Parser;
use hri_actor::cli::{Cli, Command, DetectorKind, RobotArgs, RunArgs};
use hri_actor::fleet::follower::WeightsTrust;
use hri_actor::fleet::{run_actor, ActorRun, EpsilonSchedule};
use hri_actor::robot::detector::{DriverDetections, EventDetector, OpenCvDetector};
use hri_actor::robot::{RobotEnvironment, RobotSettings};
use hri_broker::router::wait_for_shutdown;
use hri_common::fleet::{RobotId, WeightsKey};
use hri_sim::cli::{environment, EnvArgs, EnvKind};
use hri_sim::env::Environment;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Steps per episode of a robot, unless --episode-steps says otherwise.
const ROBOT_EPISODE_STEPS: usize = 100;

fn main() -> ExitCode {
    hri_common::telemetry::run_binary(|| run(Cli::parse()))
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(RunArgs {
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
        }) => {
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
