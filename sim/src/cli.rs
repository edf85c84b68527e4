//! The command-line side of the simulator's tools: `hri-sim`'s arguments,
//! which environment to act in (`--env` and its settings, shared with
//! `hri-actor run`), and recording one into a dataset folder. An edge of the library, so its
//! errors are `anyhow`'s.

use crate::env::playback::DatasetPlayback;
use crate::env::toy::ToyEnvironment;
use crate::env::Environment;
use crate::place::{SceneConfig, SimEnvironment};
use crate::policy::{Policy, QnetPolicy, RandomPolicy};
use crate::record::{record, summary_lines};
use crate::ToyScene;
use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use hri_common::dataset::{DatasetReader, DatasetWriter};
use hri_common::model::PAPER_FRAME_SIZE;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// `hri-sim`'s arguments (the launcher builds its `record` from them).
#[derive(Debug, Clone, PartialEq, Parser, Serialize)]
#[command(
    name = "hri-sim",
    version,
    about = "The simulated public place: recordings, test sets, contact sheets, the oracle"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// `hri-sim`'s subcommands.
#[derive(Debug, Clone, PartialEq, Subcommand, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Command {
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

/// The kinds of environment (`--env`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EnvKind {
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

/// Which environment to act in, and its settings: the flags of
/// `hri-sim record` and `hri-actor run`, declared once.
#[derive(Debug, Clone, PartialEq, Args, Serialize)]
pub struct EnvArgs {
    #[arg(long, value_enum, default_value = "sim")]
    pub env: EnvKind,
    /// Sim: a preset (cafeteria, reception, common-room) or a scene TOML file.
    #[arg(long, default_value = "cafeteria")]
    pub scene: String,
    /// The dataset to play back, with --env playback.
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Playback: start again from the first step when the recording ends.
    #[arg(long)]
    pub looping: bool,
    /// Sim and toy: frame side in pixels (at least 100 for the paper's network).
    #[arg(long, default_value_t = PAPER_FRAME_SIZE)]
    pub frame_size: usize,
    /// Steps per episode (the last one of each is terminal): the scene's
    /// `episode.steps` for the sim, 100 for the toy scene.
    #[arg(long)]
    pub episode_steps: Option<usize>,
    /// Seeds the environment and the policy.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Makes the environment `args` name, with a line that describes it;
/// `--env robot` is refused here (the robot's environment needs the fleet's
/// session: `hri-actor run`).
pub fn environment(args: &EnvArgs) -> Result<(Box<dyn Environment + Send>, String)> {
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

/// `hri-sim record`: runs the environment with a random policy, or the
/// Qnet of `qnet` with `epsilon`, for `steps` steps into a new dataset at `out`.
pub fn record_command(out: &Path, steps: usize, env_args: &EnvArgs, qnet: Option<PathBuf>, epsilon: f64) -> Result<()> {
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
