//! `hri-actor`: robot-side commands. Parses arguments and calls the library.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use hri_actor::fleet::follower::{WeightsTrust, MAX_VERSION_JUMP};
use hri_actor::fleet::{run_actor, ActorRun, EpsilonSchedule, EpsilonScope};
use hri_actor::robot::detector::{DriverDetections, EventDetector, OpenCvDetector};
use hri_actor::robot::{RobotEnvironment, RobotSettings};
use hri_broker::router::wait_for_shutdown;
use hri_broker::ClientArgs;
use hri_common::dataset::{DatasetReader, DatasetWriter};
use hri_common::fleet::{RobotId, WeightsKey};
use hri_common::model::PAPER_FRAME_SIZE;
use hri_sim::contact_sheet::{contact_sheet_scaled, step_caption};
use hri_sim::env::playback::DatasetPlayback;
use hri_sim::env::toy::ToyEnvironment;
use hri_sim::env::Environment;
use hri_sim::oracle::table::{calibration_lines, scene_lines};
use hri_sim::oracle::{analyse, fork_scene, objectives_to_print, OracleSettings};
use hri_sim::place::{SceneConfig, SimEnvironment, PRESETS};
use hri_sim::policy::{Policy, QnetPolicy, RandomPolicy};
use hri_sim::record::{record, summary_lines};
use hri_sim::ToyScene;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Steps per episode of a robot, unless --episode-steps says otherwise.
const ROBOT_EPISODE_STEPS: usize = 100;

#[derive(Parser)]
#[command(name = "hri-actor", version, about = "Robot-side commands of the HRI fleet")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
enum EnvKind {
    /// The simulated public place (--scene picks it).
    Sim,
    /// The toy scene (sim/src/toy_scene.rs).
    Toy,
    /// A recorded dataset played back (needs --from).
    Playback,
    /// A real robot (or the fake one of robot/python) over the robot
    /// protocol, docs/robot-protocol.md: `hri-actor run` only.
    Robot,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
enum DetectorKind {
    /// The events of the driver's replies (robot/python runs the paper's OpenCV detector).
    Driver,
    /// The actor's own: the paper's OpenCV detector run here on the frames
    /// received (a child process of --detector-python; robot/python installed).
    Opencv,
}

#[derive(Args)]
struct EnvArgs {
    #[arg(long, value_enum, default_value = "sim")]
    env: EnvKind,
    /// Sim: a preset (cafeteria, reception, common-room) or a scene TOML file.
    #[arg(long, default_value = "cafeteria")]
    scene: String,
    /// The dataset to play back, with --env playback.
    #[arg(long)]
    from: Option<PathBuf>,
    /// Playback: start again from the first step when the recording ends.
    #[arg(long)]
    looping: bool,
    /// Sim and toy: frame side in pixels (at least 100 for the paper's network).
    #[arg(long, default_value_t = PAPER_FRAME_SIZE)]
    frame_size: usize,
    /// Steps per episode (the last one of each is terminal): the scene's
    /// `episode.steps` for the sim, 100 for the toy scene.
    #[arg(long)]
    episode_steps: Option<usize>,
    /// Seeds the environment and the policy.
    #[arg(long, default_value_t = 1)]
    seed: u64,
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
    /// Run an environment with a policy and write every step to a dataset folder.
    Record {
        /// Dataset folder to create (must not hold a dataset yet).
        #[arg(long)]
        out: PathBuf,
        /// Number of interaction steps (playback stops earlier when the recording ends).
        #[arg(long, default_value_t = 600)]
        steps: usize,
        #[command(flatten)]
        env: EnvArgs,
        /// Act with this Qnet weights file (e.g. a checkpoint's qnet.safetensors)
        /// instead of uniformly at random.
        #[arg(long)]
        qnet: Option<PathBuf>,
        /// With --qnet: probability of a random action instead of the greedy one.
        #[arg(long, default_value_t = 0.0)]
        epsilon: f64,
    },
    /// Record the paper's test set (560 random-policy steps, evaluator labels)
    /// for each scene, into OUT/<scene name>/.
    TestSet {
        #[arg(long)]
        out: PathBuf,
        /// Scenes (presets or TOML files); all three presets when left out.
        #[arg(long = "scene")]
        scenes: Vec<String>,
        #[arg(long, default_value_t = 560)]
        steps: usize,
        #[arg(long, default_value_t = PAPER_FRAME_SIZE)]
        frame_size: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Write a contact sheet (PNG) of one recorded state: its 8 gray and 8 depth
    /// frames with the action, the events and the label under them.
    ContactSheet {
        /// The dataset folder.
        #[arg(long)]
        dataset: PathBuf,
        #[arg(long, default_value_t = 0)]
        episode: u32,
        /// Step within the episode.
        #[arg(long, default_value_t = 0)]
        step: u32,
        #[arg(long)]
        out: PathBuf,
        /// Show each frame at least this many pixels wide (nearest-neighbour upscale).
        #[arg(long, default_value_t = 0)]
        min_side: usize,
    },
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
    /// What a perfect predictor could know of a scene: fork the hidden world
    /// of each random-policy state many times per action (nothing rendered)
    /// and print the best possible accuracies, each reward's best policy and
    /// the calibration targets (docs/simulator.md).
    Oracle {
        /// Scenes (presets or TOML files); all three presets when left out.
        #[arg(long = "scene")]
        scenes: Vec<String>,
        /// Random-policy states per scene (the paper's test set: 560).
        #[arg(long, default_value_t = 560)]
        steps: usize,
        /// Forks per state and action (an even number: half estimate, half score).
        #[arg(long, default_value_t = 64)]
        forks: usize,
        /// Seeds the scene and the policy, as `test-set --seed` does; several
        /// (`--seed 1 --seed 2`) pool their runs' states.
        #[arg(long = "seed", default_values_t = [1u64])]
        seeds: Vec<u64>,
        /// Also write the figures as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Print a scene preset's TOML, to copy and edit for your own place.
    Scene {
        /// A preset name, or a TOML file to check.
        name: String,
    },
}

fn main() -> ExitCode {
    hri_common::telemetry::run_binary(|| run(Cli::parse()))
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Record { out, steps, env, qnet, epsilon } => record_command(&out, steps, &env, qnet, epsilon),
        Command::TestSet { out, scenes, steps, frame_size, seed } => {
            let scenes = if scenes.is_empty() { PRESETS.iter().map(|(n, _)| n.to_string()).collect() } else { scenes };
            // Check every scene, and that their folders differ, before recording any.
            let mut names = Vec::new();
            for scene in &scenes {
                let name = SceneConfig::load(scene)?.name;
                if names.contains(&name) {
                    bail!("two scenes are named {name:?}: each test set goes to OUT/<scene name>/");
                }
                names.push(name);
            }
            for (scene, name) in scenes.into_iter().zip(names) {
                let dir = out.join(name);
                let env = EnvArgs {
                    env: EnvKind::Sim,
                    scene,
                    from: None,
                    looping: false,
                    frame_size,
                    episode_steps: None,
                    seed,
                    robot_timeout_s: 15.0,
                    detector: DetectorKind::Driver,
                    detector_python: "python3".into(),
                };
                record_command(&dir, steps, &env, None, 0.0)?;
            }
            Ok(())
        }
        Command::ContactSheet { dataset, episode, step, out, min_side } => {
            let reader =
                DatasetReader::open(&dataset).with_context(|| format!("failed to open {}", dataset.display()))?;
            let i = reader
                .rows()
                .iter()
                .position(|r| r.episode == episode && r.step == step)
                .with_context(|| format!("{} has no step {step} in episode {episode}", dataset.display()))?;
            let found = reader.read_step(i)?;
            let sheet = contact_sheet_scaled(&found.state, &step_caption(&found), min_side);
            sheet.write_png(&out)?;
            println!("wrote {} ({}x{})", out.display(), sheet.width, sheet.height);
            Ok(())
        }
        Command::Run {
            site,
            robot,
            env,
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
                (None, Some(robot_settings(&env, &robot)?))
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
                        robot_environment(&env, settings.expect("checked above"), session.clone(), stop.clone())?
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
        Command::Oracle { scenes, steps, forks, seeds, json } => {
            if forks < 2 || forks % 2 != 0 {
                bail!("--forks must be an even number of at least 2, got {forks}");
            }
            if steps == 0 {
                bail!("--steps must be at least 1");
            }
            let scenes = if scenes.is_empty() { PRESETS.iter().map(|(n, _)| n.to_string()).collect() } else { scenes };
            let configs = scenes.iter().map(|s| SceneConfig::load(s)).collect::<Result<Vec<_>, _>>()?;
            let mut oracles = Vec::new();
            for config in &configs {
                let started = std::time::Instant::now();
                let states: Vec<_> =
                    seeds.iter().flat_map(|&seed| fork_scene(config, &OracleSettings { steps, forks, seed })).collect();
                let o = analyse(&config.name, &states, forks, &objectives_to_print());
                for line in scene_lines(&o) {
                    println!("{line}");
                }
                println!("  ({:.1} s)\n", started.elapsed().as_secs_f64());
                oracles.push(o);
            }
            for line in calibration_lines(&oracles) {
                println!("{line}");
            }
            if let Some(path) = json {
                std::fs::write(&path, serde_json::to_string_pretty(&oracles)?)
                    .with_context(|| format!("failed to write {}", path.display()))?;
                println!("wrote {}", path.display());
            }
            Ok(())
        }
        Command::Scene { name } => {
            let config = SceneConfig::load(&name)?;
            match PRESETS.iter().find(|(n, _)| *n == name) {
                Some((_, text)) => print!("{text}"),
                None => println!("{name}: a valid scene ({})", config.description),
            }
            Ok(())
        }
    }
}

fn environment(args: &EnvArgs) -> Result<(Box<dyn Environment + Send>, String)> {
    Ok(match (args.env, &args.from) {
        (EnvKind::Sim, None) => {
            hri_common::model::TrunkDims::new(args.frame_size)?;
            let mut config = SceneConfig::load(&args.scene)?;
            if let Some(n) = args.episode_steps {
                config.episode.steps = n;
                config.validate("--episode-steps")?;
            }
            let name = format!("simulated {} (seed {})", config.name, args.seed);
            (Box::new(SimEnvironment::new(config, args.frame_size, args.seed)), name)
        }
        (EnvKind::Toy, None) => {
            hri_common::model::TrunkDims::new(args.frame_size)?;
            let scene = ToyScene::new(args.frame_size, args.seed);
            let len = args.episode_steps.unwrap_or(100);
            (Box::new(ToyEnvironment::new(scene, len)), format!("toy scene (seed {})", args.seed))
        }
        (EnvKind::Playback, Some(dir)) => {
            let reader = DatasetReader::open(dir).with_context(|| format!("failed to open {}", dir.display()))?;
            let playback =
                if args.looping { DatasetPlayback::new(reader).looping() } else { DatasetPlayback::new(reader) };
            (Box::new(playback), format!("playback of {}", dir.display()))
        }
        (EnvKind::Robot, None) => bail!("--env robot acts in the fleet: use `hri-actor run --env robot`"),
        (_, Some(_)) => bail!("--from is only for --env playback"),
        (EnvKind::Playback, None) => bail!("--env playback needs --from DATASET"),
    })
}

/// The robot's settings from the arguments, checked.
fn robot_settings(args: &EnvArgs, robot: &RobotId) -> Result<RobotSettings> {
    hri_common::model::TrunkDims::new(args.frame_size)?;
    if !(args.robot_timeout_s.is_finite() && args.robot_timeout_s > 0.0) {
        bail!("--robot-timeout-s must be > 0, got {}", args.robot_timeout_s);
    }
    let episode_steps = args.episode_steps.unwrap_or(ROBOT_EPISODE_STEPS);
    if episode_steps == 0 {
        bail!("--episode-steps must be at least 1");
    }
    Ok(RobotSettings {
        robot: robot.clone(),
        frame_size: args.frame_size,
        episode_steps,
        timeout: Duration::from_secs_f64(args.robot_timeout_s),
        max_backoff: Duration::from_secs(2),
    })
}

fn robot_environment(
    args: &EnvArgs,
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

fn record_command(out: &Path, steps: usize, env_args: &EnvArgs, qnet: Option<PathBuf>, epsilon: f64) -> Result<()> {
    let (mut env, description) = environment(env_args)?;
    if !(0.0..=1.0).contains(&epsilon) {
        bail!("--epsilon must be in [0, 1], got {epsilon}");
    }
    let seed = env_args.seed;
    let (mut policy, policy_name): (Box<dyn Policy>, String) = match qnet {
        Some(path) => {
            let p = QnetPolicy::from_file(&path, epsilon, seed)
                .with_context(|| format!("failed to load Qnet weights {}", path.display()))?;
            if p.frame_size() != env.frame_size() {
                bail!(
                    "the Qnet takes {0}x{0} frames but the environment produces {1}x{1}",
                    p.frame_size(),
                    env.frame_size()
                );
            }
            let name = format!("qnet v{} (epsilon {epsilon})", p.version());
            (Box::new(p), name)
        }
        None => (Box::new(RandomPolicy::new(seed)), "random".to_string()),
    };
    let mut writer = DatasetWriter::create(out, env.frame_size(), &format!("{description}, policy {policy_name}"))
        .with_context(|| format!("failed to create dataset {}", out.display()))?;
    let summary = record(env.as_mut(), policy.as_mut(), steps, &mut writer)?;
    let manifest = writer.finish()?;
    println!(
        "wrote {} steps in {} episodes to {} ({description}, policy {policy_name})",
        manifest.steps,
        manifest.episodes,
        out.display()
    );
    if summary.exhausted {
        println!("the recording ended before {steps} steps");
    }
    for line in summary_lines(&summary) {
        println!("{line}");
    }
    Ok(())
}
