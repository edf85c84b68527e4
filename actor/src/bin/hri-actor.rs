//! `hri-actor`: robot-side commands. Parses arguments and calls the library.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use hri_actor::env::playback::DatasetPlayback;
use hri_actor::env::toy::ToyEnvironment;
use hri_actor::env::Environment;
use hri_actor::policy::{Policy, QnetPolicy, RandomPolicy};
use hri_actor::record::{action_shares, record};
use hri_actor::ToyScene;
use hri_common::dataset::{DatasetReader, DatasetWriter};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "hri-actor", version, about = "Robot-side commands of the HRI fleet")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum EnvKind {
    /// The toy scene (actor/src/toy_scene.rs).
    Toy,
    /// A recorded dataset played back (needs --from).
    Playback,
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
        #[arg(long, value_enum, default_value = "toy")]
        env: EnvKind,
        /// The dataset to play back, with --env playback.
        #[arg(long)]
        from: Option<PathBuf>,
        /// Toy scene: frame side in pixels (at least 100 for the paper's network).
        #[arg(long, default_value_t = 100)]
        frame_size: usize,
        /// Toy scene: steps per episode (the last one of each is terminal).
        #[arg(long, default_value_t = 100)]
        episode_len: usize,
        /// Act with this Qnet weights file (e.g. a checkpoint's qnet.safetensors)
        /// instead of uniformly at random.
        #[arg(long)]
        qnet: Option<PathBuf>,
        /// With --qnet: probability of a random action instead of the greedy one.
        #[arg(long, default_value_t = 0.0)]
        epsilon: f64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
}

fn main() -> ExitCode {
    hri_common::telemetry::init_tracing();
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    let Command::Record { out, steps, env, from, frame_size, episode_len, qnet, epsilon, seed } = cli.command;
    let (mut env, description): (Box<dyn Environment>, String) = match (env, from) {
        (EnvKind::Toy, None) => {
            hri_common::model::TrunkDims::new(frame_size)?;
            let scene = ToyScene::new(frame_size, seed);
            (Box::new(ToyEnvironment::new(scene, episode_len)), format!("toy scene (seed {seed})"))
        }
        (EnvKind::Playback, Some(dir)) => {
            let reader = DatasetReader::open(&dir).with_context(|| format!("failed to open {}", dir.display()))?;
            (Box::new(DatasetPlayback::new(reader)), format!("playback of {}", dir.display()))
        }
        (EnvKind::Toy, Some(_)) => bail!("--from is only for --env playback"),
        (EnvKind::Playback, None) => bail!("--env playback needs --from DATASET"),
    };
    if !(0.0..=1.0).contains(&epsilon) {
        bail!("--epsilon must be in [0, 1], got {epsilon}");
    }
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
    let mut writer = DatasetWriter::create(&out, env.frame_size(), &format!("{description}, policy {policy_name}"))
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
    let shares: Vec<String> = action_shares(&summary).iter().map(|(a, s)| format!("{a} {:.0}%", s * 100.0)).collect();
    println!("actions: {}", shares.join(", "));
    println!("events: handshake {}, eye contact {}, smile {}", summary.events[0], summary.events[1], summary.events[2]);
    Ok(())
}
