//! `hri-frame-ceiling`: the best a Pnet can learn from the simulated frames
//! (`hri_evaluation::frame_ceiling`), beside the majority guess, the hidden
//! oracle and the paper's Pnet.

use anyhow::{Context, Result};
use clap::Parser;
use hri_common::model::PAPER_FRAME_SIZE;
use hri_evaluation::frame_ceiling::{measure, round_line, CeilingSettings, PnetTarget, TrainingSource};
use hri_evaluation::reader::ReaderKind;
use hri_learner::backend::BackendChoice;
use std::path::PathBuf;
use std::process::ExitCode;

/// Train the paper's Pnet supervised (Adam) on fresh random-policy steps of
/// the three presets until a held-out validation set stops improving, then
/// score it on the report's test set.
#[derive(Parser, Debug)]
#[command(name = "hri-frame-ceiling", version)]
struct Cli {
    /// Frame size (the paper: 198).
    #[arg(long, default_value_t = PAPER_FRAME_SIZE)]
    frame_size: usize,
    /// Adam's step size.
    #[arg(long, default_value_t = 3e-4)]
    lr: f64,
    #[arg(long, default_value_t = 64)]
    minibatch: usize,
    /// Fresh random-policy steps per round, over the three presets.
    #[arg(long, default_value_t = 1500)]
    round_steps: usize,
    /// Held-out validation steps per preset.
    #[arg(long, default_value_t = 200)]
    validation_steps: usize,
    /// Test steps per preset (the report's test set: 560, data seed 1).
    #[arg(long, default_value_t = 560)]
    test_steps: usize,
    /// Rounds without a better validation accuracy before stopping (the
    /// first ten or so sit at the majority guess at 198x198).
    #[arg(long, default_value_t = 20)]
    patience: usize,
    #[arg(long, default_value_t = 200)]
    max_rounds: usize,
    /// Start no round after this many minutes.
    #[arg(long)]
    max_minutes: Option<f64>,
    /// Train instead on the report's own training data, this many steps per
    /// preset (the `paper` profile: 4646), one epoch a round: Pnet on the
    /// paper-schedule Pnet's data with Adam, a side run and not a ceiling.
    #[arg(long, value_name = "STEPS_PER_PRESET")]
    report_data: Option<usize>,
    /// What Pnet learns to predict: the next step's events (the ceiling), or
    /// `label`, the evaluators' label of the state (a probe of whether the
    /// net reads the situation from the frames; fresh steps only)
    #[arg(long, value_enum, default_value_t = PnetTarget::Events)]
    target: PnetTarget,
    /// The net trained: the paper's Pnet, or `vgg`, a stronger reader of the
    /// same frames (five 3x3 convolutions at stride 1; a build with
    /// `--features tch` and `--backend tch`), which tells whether the frames
    /// hold what the paper's net does not read.
    #[arg(long, value_enum, default_value_t = ReaderKind::Paper)]
    reader: ReaderKind,
    /// With `--target label`: also score the probe on this many places
    /// drawn at random inside the presets' ranges (the calibration test's),
    /// --test-steps random-policy steps each.
    #[arg(long, default_value_t = 0)]
    drawn_places: usize,
    /// Initialises the net and shuffles its minibatches; the steps it
    /// trains and is scored on stay the data seed's whatever this is, so a
    /// second value measures how far a figure moves from run to run.
    #[arg(long, default_value_t = CeilingSettings::default().seed)]
    seed: u64,
    /// Tensor library: candle or tch (a build with `--features tch`).
    #[arg(long, default_value = "candle")]
    backend: String,
    #[arg(long, default_value = "cpu")]
    device: String,
    /// Also write the curve and the table as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
}

fn main() -> ExitCode {
    hri_common::telemetry::run_binary(|| run(Cli::parse()))
}

fn run(cli: Cli) -> Result<()> {
    if cli.minibatch == 0 || cli.round_steps < cli.minibatch || cli.patience == 0 {
        anyhow::bail!("--minibatch and --patience must be at least 1 and --round-steps at least one minibatch");
    }
    if cli.target == PnetTarget::Label && cli.report_data.is_some() {
        anyhow::bail!("--target label trains on fresh steps only: leave out --report-data");
    }
    if cli.drawn_places > 0 && cli.target != PnetTarget::Label {
        anyhow::bail!("--drawn-places scores a label probe: add --target label");
    }
    if cli.report_data == Some(0) {
        anyhow::bail!("--report-data needs at least one step per preset");
    }
    let mut settings = CeilingSettings {
        frame_size: cli.frame_size,
        minibatch: cli.minibatch,
        round_steps: cli.round_steps,
        validation_steps: cli.validation_steps,
        test_steps: cli.test_steps,
        patience: cli.patience,
        max_rounds: cli.max_rounds,
        max_minutes: cli.max_minutes,
        source: cli
            .report_data
            .map_or(TrainingSource::Fresh, |steps_per_scene| TrainingSource::ReportData { steps_per_scene }),
        target: cli.target,
        reader: cli.reader,
        drawn_places: cli.drawn_places,
        seed: cli.seed,
        ..CeilingSettings::default()
    };
    settings.adam.lr = cli.lr;
    let backend = BackendChoice { kind: cli.backend.parse()?, device: cli.device };
    let ceiling = measure(&settings, &backend, |r| println!("{}", round_line(r, settings.target)))?;
    for line in ceiling.table_lines() {
        println!("{line}");
    }
    if let Some(path) = cli.json {
        std::fs::write(&path, serde_json::to_string_pretty(&ceiling)?)
            .with_context(|| format!("failed to write {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
