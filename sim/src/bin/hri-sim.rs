//! `hri-sim`: the simulator's tools. Parses arguments and calls the library:
//! record an environment into a dataset, the paper's test sets, contact
//! sheets, the oracle, the scene presets.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use hri_common::dataset::DatasetReader;
use hri_common::model::PAPER_FRAME_SIZE;
use hri_sim::cli::{record_command, EnvArgs, EnvKind};
use hri_sim::contact_sheet::{contact_sheet_scaled, step_caption};
use hri_sim::oracle::table::{calibration_lines, scene_lines};
use hri_sim::oracle::{analyse, fork_scene, objectives_to_print, OracleSettings};
use hri_sim::place::{SceneConfig, PRESETS};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "hri-sim",
    version,
    about = "The simulated public place: recordings, test sets, contact sheets, the oracle"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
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
