//! `hri-sim`: the simulator's tools. Parses arguments and calls the library:
//! record an environment into a dataset, the paper's test sets, contact
//! sheets, the oracle, the scene presets.

use anyhow::{bail, Context, Result};
use clap::Parser;
use hri_common::dataset::DatasetReader;
use hri_sim::cli::{record_command, Cli, Command, EnvArgs, EnvKind};
use hri_sim::contact_sheet::{contact_sheet_scaled, step_caption};
use hri_sim::oracle::table::{calibration_lines, scene_lines};
use hri_sim::oracle::{analyse, fork_scene, objectives_to_print, OracleSettings};
use hri_sim::place::{SceneConfig, PRESETS};
use std::process::ExitCode;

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
