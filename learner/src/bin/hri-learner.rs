//! `hri-learner`: the learner's commands. Parses arguments and calls the library.

use anyhow::{bail, Context, Result};
use clap::Parser;
use hri_learner::cli::{Cli, Command, TrainLiveArgs, TrainOfflineArgs};
use hri_learner::live::{LiveMode, LiveRun};
use hri_learner::offline::{train_offline, OfflineRun};
use hri_learner::TrainConfig;
use std::process::ExitCode;
use std::time::Duration;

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
