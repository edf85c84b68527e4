//! `hri-learner`: the learner's commands. Parses arguments and calls the library.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use hri_broker::ClientArgs;
use hri_common::model::PAPER_FRAME_SIZE;
use hri_common::reward::{RewardMode, RewardTable, Rounding};
use hri_learner::backend::BackendChoice;
use hri_learner::live::{LiveMode, LiveRun};
use hri_learner::offline::{train_offline, OfflineRun};
use hri_learner::TrainConfig;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Parser)]
#[command(name = "hri-learner", version, about = "The central learner of the HRI fleet")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Train Pnet and Qnet offline on a dataset folder (Algorithm 1's learning phase,
    /// one checkpoint per episode).
    TrainOffline(TrainOfflineArgs),
    /// Train as the fleet's learner (episodic mode): wait for each episode's new
    /// steps in the replay service, learn, checkpoint, publish weights N+1.
    Train(TrainLiveArgs),
    /// Print the default training configuration as TOML (a starting point for --config).
    DefaultConfig,
    /// Make the learner's weights-signing key pair: {out}/{name}.key (private,
    /// mode 600, for `train --signing-key`) and {out}/{name}.pub (for each
    /// robot's `--weights-key`).
    Keygen {
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value = "weights-signing")]
        name: String,
    },
}

#[derive(Args)]
struct TrainOfflineArgs {
    /// Dataset folder (see docs/dataset-format.md).
    #[arg(long)]
    dataset: PathBuf,
    /// Output folder for checkpoints.
    #[arg(long)]
    out: PathBuf,
    /// Train until this many episodes are done (the paper: 14).
    #[arg(long, default_value_t = 14)]
    episodes: u64,
    #[command(flatten)]
    settings: Settings,
}

#[derive(Args)]
struct TrainLiveArgs {
    /// Output folder for checkpoints.
    #[arg(long)]
    out: PathBuf,
    /// Train until this many episodes are done (the paper: 14).
    #[arg(long, default_value_t = 14)]
    episodes: u64,
    /// New steps across the fleet that make an episode (the paper: about 1000 a day).
    #[arg(long, default_value_t = 1000)]
    episode_steps: u64,
    /// episodic (Algorithm 1: a learning phase per --episode-steps new steps) or
    /// continuous (phases back to back within --samples-per-insert).
    #[arg(long, default_value = "episodic")]
    mode: String,
    /// Continuous mode: transitions replayed per step stored, at most.
    #[arg(long, default_value_t = 8.0)]
    samples_per_insert: f64,
    /// Continuous mode: publish weights every this many learning phases.
    #[arg(long, default_value_t = 1)]
    publish_every: u64,
    /// Frame side of the fleet's states (the actors' --frame-size).
    #[arg(long, default_value_t = PAPER_FRAME_SIZE)]
    frame_size: usize,
    #[command(flatten)]
    client: ClientArgs,
    /// The replay shard to sample from.
    #[arg(long, default_value = "main")]
    shard: String,
    /// Seconds one replay query may take (a 2000-transition minibuffer at 198x198 is 2.5 GB).
    #[arg(long, default_value_t = 300)]
    query_timeout_s: u64,
    /// Sign every weights message with this private key (`hri-learner keygen`);
    /// robots given the public key refuse weights not signed by it.
    #[arg(long)]
    signing_key: Option<PathBuf>,
    #[command(flatten)]
    settings: Settings,
}

/// Training settings shared by offline and fleet training.
#[derive(Args)]
struct Settings {
    /// TOML file with training settings (keys of `hri-learner default-config`;
    /// missing keys keep the paper's values, the frame size is the dataset's);
    /// flags below override it.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Reward: neutral, strict, kind (intrinsic, Table 4) or direct (Qnet_d).
    #[arg(long)]
    reward: Option<String>,
    /// Neutral table with this #C=0 penalty instead (the sweep 0, 0.1, 0.2, 0.5, 1).
    #[arg(long, conflicts_with = "reward")]
    penalty: Option<f32>,
    /// Seed of the initial weights and of the sampling.
    #[arg(long)]
    seed: Option<u64>,
    /// Minibuffer size |B| (the paper: 2000).
    #[arg(long)]
    minibuffer: Option<usize>,
    /// Replays per episode n (the paper: 10).
    #[arg(long)]
    replays: Option<usize>,
    /// Continue from the newest checkpoint in --out.
    #[arg(long)]
    resume: bool,
    /// Tensor library: candle (pure Rust, the default) or tch (libtorch; needs a build with `--features tch`).
    #[arg(long, default_value = "candle")]
    backend: String,
    /// Device: cpu, or cuda / cuda:N with `--backend tch` and a CUDA libtorch.
    #[arg(long, default_value = "cpu")]
    device: String,
}

impl Settings {
    fn backend(&self) -> Result<BackendChoice> {
        Ok(BackendChoice { kind: self.backend.parse()?, device: self.device.clone() })
    }

    /// The configuration: the file's (or the paper's) values, then the flags.
    fn config(&self, frame_size: usize) -> Result<TrainConfig> {
        let mut config = match &self.config {
            Some(path) => {
                let text =
                    std::fs::read_to_string(path).with_context(|| format!("failed to read {}", path.display()))?;
                toml::from_str::<TrainConfig>(&text)
                    .with_context(|| format!("invalid configuration {}", path.display()))?
            }
            None => TrainConfig::default(),
        };
        config.frame_size = frame_size;
        // A table from the flags keeps the file's rounding (the paper's when the file has none).
        let rounding = config.reward.rounding().unwrap_or(Rounding::OneDecimal);
        if let Some(name) = &self.reward {
            config.reward = match name.as_str() {
                "direct" => RewardMode::Direct,
                other => match RewardTable::named(other) {
                    Some(table) => RewardMode::intrinsic(table).with_rounding(rounding),
                    None => bail!("unknown --reward {other:?}: expected neutral, strict, kind or direct"),
                },
            };
        }
        if let Some(p) = self.penalty {
            config.reward = RewardMode::intrinsic(RewardTable::neutral_with_penalty(p)).with_rounding(rounding);
        }
        if let Some(seed) = self.seed {
            config.seed = seed;
        }
        if let Some(b) = self.minibuffer {
            config.minibuffer_size = b;
        }
        if let Some(n) = self.replays {
            config.replays_per_episode = n;
        }
        config.validate()?;
        Ok(config)
    }
}

fn main() -> ExitCode {
    hri_common::telemetry::run_binary(|| run(Cli::parse()))
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::DefaultConfig => {
            print!("{}", toml::to_string_pretty(&TrainConfig::default())?);
            Ok(())
        }
        Command::TrainOffline(args) => train(args),
        Command::Train(args) => train_live(args),
        Command::Keygen { out, name } => {
            hri_common::fleet::keys::check_id("key name", &name)?;
            let (private, public) = hri_common::fleet::signing::write_key_pair(&out, &name)?;
            println!("private key: {} (keep it on the learner only)", private.display());
            println!("public key:  {} (give it to every robot: --weights-key)", public.display());
            Ok(())
        }
    }
}

fn train(args: TrainOfflineArgs) -> Result<()> {
    // The frame size is always the dataset's: the nets are built for its frames.
    let manifest = hri_common::dataset::DatasetReader::open(&args.dataset)
        .with_context(|| format!("failed to open dataset {}", args.dataset.display()))?
        .manifest()
        .clone();
    let config = args.settings.config(manifest.frame_size)?;
    let run = OfflineRun {
        dataset: args.dataset,
        out: args.out,
        episodes: args.episodes,
        config,
        resume: args.settings.resume,
        backend: args.settings.backend()?,
    };
    let outcome = train_offline(&run)?;

    println!("trained on {} steps; checkpoints in {}", outcome.steps_in_memory, run.out.display());
    print_history(&outcome.history, outcome.resumed_from, outcome.checkpoint.as_deref());
    Ok(())
}

fn train_live(args: TrainLiveArgs) -> Result<()> {
    hri_common::fleet::keys::check_id("shard", &args.shard)?;
    hri_common::model::TrunkDims::new(args.frame_size)?;
    let config = args.settings.config(args.frame_size)?;
    let run = LiveRun {
        zenoh: args.client.source("learner.json5"),
        endpoints: args.client.endpoints(),
        shard: args.shard,
        out: args.out,
        episodes: args.episodes,
        mode: match args.mode.as_str() {
            "episodic" => LiveMode::Episodic { episode_steps: args.episode_steps.max(1) },
            "continuous" => {
                if !(args.samples_per_insert.is_finite() && args.samples_per_insert > 0.0) {
                    bail!("--samples-per-insert must be > 0, got {}", args.samples_per_insert);
                }
                LiveMode::Continuous {
                    samples_per_insert: args.samples_per_insert,
                    publish_every: args.publish_every.max(1),
                }
            }
            other => bail!("unknown --mode {other:?}: expected episodic or continuous"),
        },
        config,
        resume: args.settings.resume,
        backend: args.settings.backend()?,
        query_timeout: Duration::from_secs(args.query_timeout_s.max(1)),
        signer: args
            .signing_key
            .map(|p| {
                hri_common::fleet::WeightsSigner::load(&p).with_context(|| format!("--signing-key {}", p.display()))
            })
            .transpose()?
            .map(std::sync::Arc::new),
    };
    let outcome = hri_learner::live::train_live(&run)?;
    println!("trained {} episodes from the fleet; checkpoints in {}", outcome.history.len(), run.out.display());
    print_history(&outcome.history, outcome.resumed_from, outcome.checkpoint.as_deref());
    Ok(())
}

fn print_history(
    history: &[hri_learner::stats::EpisodeStats],
    resumed_from: Option<u64>,
    checkpoint: Option<&std::path::Path>,
) {
    if let Some(e) = resumed_from {
        println!("resumed after episode {e}");
    }
    println!(
        "{:>7} {:>11} {:>9} {:>9} {:>9} {:>9} {:>9} {:>8}",
        "episode", "transitions", "pnet loss", "pnet acc", "td gray", "td depth", "reward", "seconds"
    );
    for s in history {
        let opt = |v: Option<f32>| v.map(|x| format!("{x:.4}")).unwrap_or_else(|| "-".into());
        println!(
            "{:>7} {:>11} {:>9} {:>9} {:>9.4} {:>9.4} {:>9.4} {:>8.1}",
            s.episode,
            s.transitions,
            opt(s.pnet_loss),
            opt(s.pnet_accuracy_all),
            s.mean_abs_td_error[0],
            s.mean_abs_td_error[1],
            s.mean_reward,
            s.seconds
        );
    }
    if let Some(c) = checkpoint {
        println!("latest checkpoint: {}", c.display());
    }
}
