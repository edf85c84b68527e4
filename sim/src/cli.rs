//! The command-line side of the simulator's tools, shared by `hri-sim` and
//! `hri-actor run`: which environment to act in (`--env` and its settings),
//! and recording one into a dataset folder. An edge of the library, so its
//! errors are `anyhow`'s.

use crate::env::playback::DatasetPlayback;
use crate::env::toy::ToyEnvironment;
use crate::env::Environment;
use crate::place::{SceneConfig, SimEnvironment};
use crate::policy::{Policy, QnetPolicy, RandomPolicy};
use crate::record::{record, summary_lines};
use crate::ToyScene;
use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use hri_common::dataset::{DatasetReader, DatasetWriter};
use hri_common::model::PAPER_FRAME_SIZE;
use std::path::{Path, PathBuf};

/// The kinds of environment (`--env`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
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
#[derive(Debug, Clone, Args)]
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
