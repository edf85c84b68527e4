//! `hri-learner`'s arguments, declared here so that the launcher builds its
//! command line from this type (a flag renamed here follows there), and how
//! the training flags become a [`TrainConfig`]. An edge of the library, so
//! its errors are `anyhow`'s.

use crate::backend::BackendChoice;
use crate::TrainConfig;
use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use hri_broker::ClientArgs;
use hri_common::model::PAPER_FRAME_SIZE;
use hri_common::reward::{RewardMode, RewardTable, Rounding};
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, Clone, PartialEq, Parser, Serialize)]
#[command(name = "hri-learner", version, about = "The central learner of the HRI fleet")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// `hri-learner`'s subcommands.
#[derive(Debug, Clone, PartialEq, Subcommand, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Command {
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

#[derive(Debug, Clone, PartialEq, Args, Serialize)]
pub struct TrainOfflineArgs {
    /// Dataset folder (see docs/dataset-format.md).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Output folder for checkpoints.
    #[arg(long)]
    pub out: PathBuf,
    /// Train until this many episodes are done (the paper: 14).
    #[arg(long, default_value_t = 14)]
    pub episodes: u64,
    #[command(flatten)]
    pub settings: Settings,
}

#[derive(Debug, Clone, PartialEq, Args, Serialize)]
pub struct TrainLiveArgs {
    /// Output folder for checkpoints.
    #[arg(long)]
    pub out: PathBuf,
    /// Train until this many episodes are done (the paper: 14).
    #[arg(long, default_value_t = 14)]
    pub episodes: u64,
    /// New steps across the fleet that make an episode (the paper: about 1000 a day).
    #[arg(long, default_value_t = 1000)]
    pub episode_steps: u64,
    /// episodic (Algorithm 1: a learning phase per --episode-steps new steps) or
    /// continuous (phases back to back within --samples-per-insert).
    #[arg(long, default_value = "episodic")]
    pub mode: String,
    /// Continuous mode: transitions replayed per step stored, at most.
    #[arg(long, default_value_t = 8.0)]
    pub samples_per_insert: f64,
    /// Continuous mode: publish weights every this many learning phases.
    #[arg(long, default_value_t = 1)]
    pub publish_every: u64,
    /// Frame side of the fleet's states (the actors' --frame-size).
    #[arg(long, default_value_t = PAPER_FRAME_SIZE)]
    pub frame_size: usize,
    #[command(flatten)]
    pub client: ClientArgs,
    /// The replay shard to sample from.
    #[arg(long, default_value = "main")]
    pub shard: String,
    /// Seconds one replay query may take (a 2000-transition minibuffer at 198x198 is 2.5 GB).
    #[arg(long, default_value_t = 300)]
    pub query_timeout_s: u64,
    /// Sign every weights message with this private key (`hri-learner keygen`);
    /// robots given the public key refuse weights not signed by it.
    #[arg(long)]
    pub signing_key: Option<PathBuf>,
    #[command(flatten)]
    pub settings: Settings,
}

/// Training settings shared by offline and fleet training.
#[derive(Debug, Clone, PartialEq, Args, Serialize)]
pub struct Settings {
    /// TOML file with training settings (keys of `hri-learner default-config`;
    /// missing keys keep the paper's values, the frame size is the dataset's);
    /// flags below override it.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Reward: neutral, strict, kind (intrinsic, Table 4) or direct (Qnet_d).
    #[arg(long)]
    pub reward: Option<String>,
    /// Neutral table with this #C=0 penalty instead (the sweep 0, 0.1, 0.2, 0.5, 1).
    #[arg(long, conflicts_with = "reward")]
    pub penalty: Option<f32>,
    /// Seed of the initial weights and of the sampling.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Minibuffer size |B| (the paper: 2000).
    #[arg(long)]
    pub minibuffer: Option<usize>,
    /// Replays per episode n (the paper: 10).
    #[arg(long)]
    pub replays: Option<usize>,
    /// Continue from the newest checkpoint in --out.
    #[arg(long)]
    pub resume: bool,
    /// Tensor library: candle (pure Rust, the default) or tch (libtorch; needs a build with `--features tch`).
    #[arg(long, default_value = "candle")]
    pub backend: String,
    /// Device: cpu, or cuda / cuda:N with `--backend tch` and a CUDA libtorch.
    #[arg(long, default_value = "cpu")]
    pub device: String,
}

impl Settings {
    /// The tensor library and device the flags name.
    pub fn backend(&self) -> Result<BackendChoice> {
        Ok(BackendChoice { kind: self.backend.parse()?, device: self.device.clone() })
    }

    /// The configuration: the file's (or the paper's) values, then the flags.
    pub fn config(&self, frame_size: usize) -> Result<TrainConfig> {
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
