//! `hri-fleet`: the main job. A whole fleet on this machine as separate
//! processes (router, replay service, learner, three simulated robots at
//! three sites and one replay-fed robot, and a monitor serving the fleet's
//! live page), a few episodes of training, and a report. Needs the
//! workspace's binaries beside it (`cargo build --workspace --bins`, or
//! `cargo install` of the crates); the configs are embedded, so it runs from
//! any folder.

use anyhow::{bail, Result};
use clap::Parser;
use hri_broker::profiles;
use hri_launcher::main_job::main_job_sites;
use hri_launcher::processes::Binaries;
use hri_launcher::{run_fleet, FleetOptions};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Parser)]
#[command(name = "hri-fleet", version, about = "Run a whole fleet on this machine and report what it learned")]
struct Cli {
    /// Output folder (logs, replay log, checkpoints, outboxes). Removed first
    /// when it holds an earlier hri-fleet run.
    #[arg(long, default_value = "runs/fleet")]
    out: PathBuf,
    /// A folder of Zenoh configs [default: the local profile, or the secure
    /// one with --secure, embedded in this binary and written to OUT/configs].
    #[arg(long)]
    configs: Option<PathBuf>,
    /// Run on the secure profile: TLS with client certificates, a password
    /// per role and robot, access control that denies by default. A test CA,
    /// certificates and passwords are made for the run in OUT/secrets.
    #[arg(long)]
    secure: bool,
    /// The router's port on 127.0.0.1.
    #[arg(long, default_value_t = 7447)]
    port: u16,
    #[arg(long, default_value_t = 100)]
    frame_size: usize,
    /// Learning phases (weights versions published).
    #[arg(long, default_value_t = 3)]
    episodes: u64,
    /// New steps across the fleet per episode.
    #[arg(long, default_value_t = 200)]
    episode_steps: u64,
    #[arg(long, default_value_t = 200)]
    minibuffer: usize,
    #[arg(long, default_value_t = 3)]
    replays: usize,
    /// Learner settings (TOML) [default: learner/configs/toy-fast.toml,
    /// embedded], which raises the learning rates so learning shows in a few episodes.
    #[arg(long)]
    learner_config: Option<PathBuf>,
    /// Each robot's pace.
    #[arg(long, default_value_t = 10.0)]
    steps_per_second: f64,
    /// Steps recorded (simulated reception) for the replay-fed robot; 0: none.
    #[arg(long, default_value_t = 300)]
    replay_fed_steps: usize,
    /// Seconds the robots go on acting after the last weights.
    #[arg(long, default_value_t = 5)]
    linger_s: u64,
    /// Give up after this many minutes.
    #[arg(long, default_value_t = 30)]
    timeout_min: u64,
    /// Where the monitor serves the fleet's live page and /metrics while it runs.
    #[arg(long, default_value = "127.0.0.1:9180")]
    monitor: SocketAddr,
    /// Run without the monitor.
    #[arg(long)]
    no_monitor: bool,
}

const MARKER: &str = ".hri-fleet-run";

fn main() -> Result<()> {
    hri_messages::telemetry::init_tracing();
    let cli = Cli::parse();
    if cli.out.exists() {
        if !cli.out.join(MARKER).exists() && std::fs::read_dir(&cli.out)?.next().is_some() {
            bail!("{} exists and was not written by hri-fleet: choose another --out", cli.out.display());
        }
        std::fs::remove_dir_all(&cli.out)?;
    }
    std::fs::create_dir_all(&cli.out)?;
    std::fs::write(cli.out.join(MARKER), b"written by hri-fleet\n")?;
    let configs = match cli.configs {
        Some(dir) => dir,
        None => profiles::write_profile(
            if cli.secure { profiles::SECURE } else { profiles::LOCAL },
            &cli.out.join("configs"),
        )?,
    };
    let learner_config = match cli.learner_config {
        Some(file) => file,
        None => {
            let file = cli.out.join("configs").join("toy-fast.toml");
            std::fs::create_dir_all(cli.out.join("configs"))?;
            std::fs::write(&file, hri_learner::config::TOY_FAST)?;
            file
        }
    };
    let options = FleetOptions {
        out: cli.out,
        configs,
        port: cli.port,
        frame_size: cli.frame_size,
        episodes: cli.episodes,
        episode_steps: cli.episode_steps,
        minibuffer: cli.minibuffer,
        replays: cli.replays,
        learner_config: Some(learner_config),
        steps_per_second: cli.steps_per_second,
        sites: main_job_sites(),
        replay_fed_steps: cli.replay_fed_steps,
        linger: Duration::from_secs(cli.linger_s),
        timeout: Duration::from_secs(cli.timeout_min * 60),
        secure: cli.secure,
        beside: None,
        monitor: (!cli.no_monitor).then_some(cli.monitor),
    };
    println!("starting the fleet in {} (logs in {}/logs)", options.out.display(), options.out.display());
    let report = run_fleet(&Binaries::beside_current_exe(), &options)?;
    print!("\n{}", report.render());
    if !report.every_step_stored_once() {
        bail!("some steps are missing from the replay service");
    }
    Ok(())
}
