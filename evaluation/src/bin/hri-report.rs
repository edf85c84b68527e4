//! `hri-report`: runs the paper's evaluation protocol and writes the report folder.

use anyhow::{Context, Result};
use clap::Parser;
use hri_evaluation::protocol::Profile;
use hri_evaluation::report::{run_report, ReportRun};
use hri_learner::backend::BackendChoice;
use std::path::PathBuf;
use std::process::ExitCode;

/// Train Qnet_im, Qnet_d and the reward-study models on the same data,
/// evaluate them and a random policy on a labelled test set and live in the
/// simulator, and write REPORT.md, results.json and PNG figures.
#[derive(Parser, Debug)]
#[command(name = "hri-report", version)]
struct Cli {
    /// `quick` (minutes, small frames), `paper` (198x198, the paper's schedule), or a profile TOML file.
    #[arg(long, default_value = "quick")]
    profile: String,
    /// The report folder; running again with the same folder resumes training from its checkpoints.
    #[arg(long, default_value = "report")]
    out: PathBuf,
    /// Training seeds, replacing the profile's (e.g. `--seeds 1,2,3`).
    #[arg(long, value_delimiter = ',')]
    seeds: Vec<u64>,
    /// Train on these dataset folders instead of recording in the simulator (repeatable).
    #[arg(long = "train-data")]
    train_data: Vec<PathBuf>,
    /// Test on these labelled dataset folders (`hri-sim test-set`) instead of the simulated test set (repeatable).
    #[arg(long = "test-data")]
    test_data: Vec<PathBuf>,
    /// Tensor library for training: candle (the default) or tch (a build with `--features tch`).
    #[arg(long, default_value = "candle")]
    backend: String,
    /// Training device: cpu, or cuda / cuda:N with `--backend tch`.
    #[arg(long, default_value = "cpu")]
    device: String,
    /// Only these of the protocol's models (e.g. `--models qnet_im,qnet_d`; qnet_im is required,
    /// its Pnet scores the live runs); the report leaves the others' cells empty.
    #[arg(long, value_delimiter = ',')]
    models: Vec<String>,
    /// Keep the run state in this folder too: the files a later run needs to
    /// resume training and evaluate, small enough to commit (a `paper` run
    /// outlasts a machine). The report folder is filled from it first, and it
    /// is saved after every episode.
    #[arg(long)]
    state: Option<PathBuf>,
    /// The frame ceiling of this profile's test set (the JSON of
    /// `hri-frame-ceiling --json`), printed beside Pnet in Table 1.
    #[arg(long)]
    frame_ceiling: Option<PathBuf>,
    /// Pnet trained with Adam on this profile's own training data (the JSON
    /// of `hri-frame-ceiling --report-data N --json`), printed under Table 1.
    #[arg(long)]
    pnet_side_run: Option<PathBuf>,
    /// Print the profile's settings as TOML and exit.
    #[arg(long)]
    print_profile: bool,
}

fn main() -> ExitCode {
    hri_common::telemetry::run_binary(|| run(Cli::parse()))
}

fn run(cli: Cli) -> Result<()> {
    let mut profile = Profile::load(&cli.profile)?;
    if !cli.seeds.is_empty() {
        profile.seeds = cli.seeds;
        profile.validate()?;
    }
    if cli.print_profile {
        print!("{}", profile.to_toml());
        return Ok(());
    }
    let backend = BackendChoice { kind: cli.backend.parse()?, device: cli.device };
    let run = ReportRun {
        profile,
        out: cli.out.clone(),
        train_data: cli.train_data,
        test_data: cli.test_data,
        backend,
        models: cli.models,
        state: cli.state,
        frame_ceiling: cli.frame_ceiling,
        pnet_side_run: cli.pnet_side_run,
    };
    let results = run_report(&run).with_context(|| format!("report into {}", cli.out.display()))?;
    println!("wrote {} ({} s)", cli.out.join("REPORT.md").display(), results.durations.total.round());
    Ok(())
}
