//! `hri-actor`: robot-side commands.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use hri_actor::ToyScene;
use hri_common::dataset::DatasetWriter;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "hri-actor", version, about = "Robot-side commands of the HRI fleet")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Record a dataset folder from the toy scene under a random policy.
    RecordToy {
        /// Dataset folder to create (must not hold a dataset yet).
        #[arg(long)]
        out: PathBuf,
        /// Number of interaction steps.
        #[arg(long, default_value_t = 600)]
        steps: usize,
        /// Steps per episode (the last one of each is terminal).
        #[arg(long, default_value_t = 100)]
        episode_len: usize,
        /// Frame side in pixels (at least 100 for the paper's network).
        #[arg(long, default_value_t = 100)]
        frame_size: usize,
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
    match cli.command {
        Command::RecordToy { out, steps, episode_len, frame_size, seed } => {
            hri_common::model::TrunkDims::new(frame_size)?;
            let mut scene = ToyScene::new(frame_size, seed);
            let mut writer = DatasetWriter::create(&out, frame_size, "toy scene, random policy (hri-actor record-toy)")
                .with_context(|| format!("failed to create dataset {}", out.display()))?;
            let (recorded, persons) = scene.record_random(steps, episode_len);
            for (i, step) in recorded.iter().enumerate() {
                writer.write_step(step)?;
                if (i + 1) % 200 == 0 {
                    tracing::info!(written = i + 1, of = steps, "recording");
                }
            }
            let manifest = writer.finish()?;
            let with_person = persons.iter().filter(|p| **p).count();
            println!(
                "wrote {} steps in {} episodes ({} with a person in view) to {}",
                manifest.steps,
                manifest.episodes,
                with_person,
                out.display()
            );
            Ok(())
        }
    }
}
