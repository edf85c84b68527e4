//! `hri-fleet-bench`: the fleet's transport benchmarks,
//! with real router and replay-service processes, on the local profile and
//! on the secure one, measured in one run so the figures compare as ratios.
//!
//! - **Ingest**: N publisher processes (1, 4, 16), each with a backlog of
//!   step messages in a real outbox, sent by the real uplink (window,
//!   acknowledgements) to the real replay service (log, fsync every 20 ms),
//!   until every step is acknowledged; against raw Zenoh, the same processes
//!   putting the same bytes on the same keys to a bare subscriber. The
//!   1-publisher uplink figure is also the outbox's drain rate after an outage
//!   (its backlog is what an outage leaves). Publishers share the main job's
//!   four robot ids (16 publishers: 4 outboxes per robot), so the secure
//!   profile's ACL and passwords are the main job's.
//! - **Weight broadcast**: signed Qnet weights put on `model/qnet` as the
//!   learner does, to M real actors; from the put to each actor's log line
//!   of the weights checked ("new weights") and of the first step acted with
//!   them ("acting with new weights"), p50 and p99.
//!
//!   cargo build --workspace --bins && cargo run --bin hri-fleet-bench             # paper's 198x198
//!   cargo run --bin hri-fleet-bench -- --frame-size 100 --steps 240 --versions 5  # quicker
//!
//! It builds in the dev profile, which optimises (Cargo.toml): a release
//! build would compile Zenoh again for a quarter of an hour.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use hri_actor::fleet::outbox::Outbox;
use hri_actor::fleet::uplink::run_uplink;
use hri_broker::acl::{actor_user, LEARNER_USER, REPLAY_USER};
use hri_broker::{load_config, Endpoints};
use hri_common::fleet::keys::{ALL_STEPS, QNET};
use hri_common::fleet::{RobotId, WeightsMessage, WeightsSigner};
use hri_common::model::weights::encode_weights;
use hri_common::model::{NetKind, NetParams, TrunkDims, WeightsMeta, PAPER_FRAME_SIZE};
use hri_launcher::argv::{argv, defaults};
use hri_launcher::main_job::main_job_robots;
use hri_launcher::processes::{free_port, wait_for_port, Binaries, Proc};
use hri_launcher::{client, make_secrets, monitor_client, replay_stats, ActorEnv, ActorSpec, Cmdlines};
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use zenoh::qos::CongestionControl;
use zenoh::Wait;

#[derive(Debug, Clone, PartialEq, Parser, Serialize)]
#[command(name = "hri-fleet-bench", about = "The fleet's transport benchmarks: ingest and weight broadcast")]
struct Cli {
    #[command(subcommand)]
    role: Option<Role>,
    /// Frame side of the steps and weights (the paper's 198).
    #[arg(long, default_value_t = PAPER_FRAME_SIZE)]
    frame_size: usize,
    /// Steps in all per ingest run (split among the publishers).
    #[arg(long, default_value_t = 960)]
    steps: u64,
    /// Publisher counts for ingest.
    #[arg(long, value_delimiter = ',', default_value = "1,4,16")]
    publishers: Vec<usize>,
    /// Actors for the broadcast, and their pace.
    #[arg(long, default_value_t = 4)]
    actors: usize,
    #[arg(long, default_value_t = 5.0)]
    actor_steps_per_second: f64,
    /// Weights versions broadcast (one every 3 s).
    #[arg(long, default_value_t = 10)]
    versions: u64,
    /// Where the runs' folders go (emptied first).
    #[arg(long, default_value = "runs/fleet-bench")]
    out: PathBuf,
    /// Only this profile: local or secure (default: both).
    #[arg(long)]
    profile: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Subcommand, Serialize)]
#[serde(rename_all = "kebab-case")]
enum Role {
    /// (internal) One publisher: waits for the go file, then sends its steps.
    Publish {
        #[arg(long)]
        zenoh: PathBuf,
        #[arg(long)]
        connect: String,
        #[arg(long)]
        robot: String,
        /// uplink (outbox, window, acks) or raw (puts only).
        #[arg(long)]
        mode: String,
        #[arg(long)]
        steps: u64,
        #[arg(long)]
        frame_size: usize,
        #[arg(long)]
        dir: PathBuf,
        #[arg(long)]
        go: PathBuf,
    },
    /// (internal) A bare subscriber on every step key, counting.
    Count {
        #[arg(long)]
        zenoh: PathBuf,
        #[arg(long)]
        connect: String,
        #[arg(long)]
        expect: u64,
        #[arg(long)]
        ready: PathBuf,
    },
}

fn now_us() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_micros() as u64)
}

fn step_bytes(robot: &RobotId, outbox: u64, seq: u64, frame_size: usize) -> Vec<u8> {
    hri_common::fleet::StepMessage::blank(robot, outbox, seq, frame_size).to_bytes()
}

/// Waits for `path` to exist (polled every 0.5 ms: the go signal).
fn wait_for_file(path: &Path, timeout: Duration) -> Result<()> {
    let started = Instant::now();
    while !path.exists() {
        if started.elapsed() > timeout {
            bail!("{} did not appear in {} s", path.display(), timeout.as_secs());
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    Ok(())
}

fn open_session(zenoh: &Path, connect: &str) -> Result<zenoh::Session> {
    let config = load_config(zenoh, &Endpoints { listen: vec![], connect: vec![connect.into()] })?;
    zenoh::open(config).wait().map_err(|e| anyhow::anyhow!("{e}"))
}

/// The publisher process: prints `BENCH-DONE {unix µs when its last step was acknowledged or put}`.
fn publish(
    zenoh: &Path,
    connect: &str,
    robot: &str,
    mode: &str,
    steps: u64,
    frame_size: usize,
    dir: &Path,
    go: &Path,
) -> Result<()> {
    let (site, name) = robot.split_once('/').context("SITE/ROBOT")?;
    let robot = RobotId::new(site, name)?;
    let session = open_session(zenoh, connect)?;
    match mode {
        "uplink" => {
            let mut outbox = Outbox::open(dir)?;
            let id = outbox.id();
            for _ in 0..steps {
                outbox.push(|seq| step_bytes(&robot, id, seq, frame_size))?;
            }
            let outbox = Arc::new(Mutex::new(outbox));
            let runtime = tokio::runtime::Builder::new_multi_thread().enable_all().build()?;
            let (_stop_tx, stop) = tokio::sync::watch::channel(true);
            // Ready: the outbox holds the backlog an outage would leave.
            std::fs::write(dir.join("ready"), b"")?;
            wait_for_file(go, Duration::from_secs(600))?;
            let refused = Arc::new(AtomicU64::new(0));
            runtime
                .block_on(run_uplink(session.clone(), robot, outbox.clone(), stop, refused))
                .map_err(|e| anyhow::anyhow!(e))?;
            if outbox.lock().expect("outbox").depth() != 0 {
                bail!("the uplink stopped with steps unacknowledged");
            }
        }
        "raw" => {
            let bytes = step_bytes(&robot, 1, 0, frame_size);
            let publisher = session
                .declare_publisher(robot.step_key())
                .congestion_control(CongestionControl::Block)
                .wait()
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            std::fs::create_dir_all(dir)?;
            std::fs::write(dir.join("ready"), b"")?;
            wait_for_file(go, Duration::from_secs(600))?;
            for _ in 0..steps {
                publisher.put(bytes.clone()).wait().map_err(|e| anyhow::anyhow!("{e}"))?;
            }
        }
        other => bail!("--mode {other}: uplink or raw"),
    }
    println!("BENCH-DONE {}", now_us());
    // Let the last puts leave before the session closes.
    std::thread::sleep(Duration::from_millis(500));
    Ok(())
}

/// The bare subscriber: prints `BENCH-COUNTED {unix µs when the expected count arrived}`.
fn count(zenoh: &Path, connect: &str, expect: u64, ready: &Path) -> Result<()> {
    let session = open_session(zenoh, connect)?;
    let done = Arc::new(Mutex::new(None::<u64>));
    let (n, d) = (Arc::new(AtomicU64::new(0)), done.clone());
    let seen = n.clone();
    let _sub = session
        .declare_subscriber(ALL_STEPS)
        .callback(move |_| {
            if seen.fetch_add(1, Ordering::SeqCst) + 1 == expect {
                *d.lock().expect("done") = Some(now_us());
            }
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    std::fs::write(ready, b"")?;
    let started = Instant::now();
    loop {
        if let Some(t) = *done.lock().expect("done") {
            println!("BENCH-COUNTED {t}");
            return Ok(());
        }
        if started.elapsed() > Duration::from_secs(600) {
            bail!("received {} of {expect}", n.load(Ordering::SeqCst));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// A router and its command lines, local or secure.
struct Fleet {
    cmd: Cmdlines,
    bins: Binaries,
    dir: PathBuf,
    _router: Proc,
}

impl Fleet {
    fn start(bins: &Binaries, dir: &Path, secure: bool) -> Result<Fleet> {
        let _ = std::fs::remove_dir_all(dir);
        std::fs::create_dir_all(dir)?;
        let port = free_port();
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../broker-config");
        let (configs, scheme) = if secure { (root.join("secure"), "tls") } else { (root.join("local"), "tcp") };
        let mut cmd = Cmdlines::new(configs.clone(), format!("{scheme}/127.0.0.1:{port}"));
        if secure {
            let robots = main_job_robots();
            make_secrets(&configs, &dir.join("secrets"), &robots)?;
            cmd.secrets = Some(dir.join("secrets"));
        }
        let router = cmd.start(bins, "hri-router", "router", &cmd.router(), None, &dir.join("logs"))?;
        if !wait_for_port(&format!("127.0.0.1:{port}"), Duration::from_secs(20)) {
            bail!("the router does not listen: {}", router.log_tail(10));
        }
        Ok(Fleet { cmd, bins: bins.clone(), dir: dir.to_path_buf(), _router: router })
    }

    fn logs(&self) -> PathBuf {
        self.dir.join("logs")
    }

    fn monitor(&self) -> Result<zenoh::Session> {
        Ok(match &self.cmd.secrets {
            Some(s) => monitor_client(&self.cmd.configs, &self.cmd.endpoint, s)?,
            None => client(&self.cmd.configs, &self.cmd.endpoint)?,
        })
    }
}

fn robot(i: usize) -> RobotId {
    let robots = main_job_robots();
    robots[i % robots.len()].clone()
}

/// This binary's command line for one of its internal roles.
fn role_args(role: Role) -> Result<Vec<String>> {
    Ok(argv(&Cli { role: Some(role), ..defaults() })?)
}

fn stdout_line(p: &Proc, marker: &str) -> Result<u64> {
    let text = std::fs::read_to_string(&p.stdout).unwrap_or_default();
    text.lines()
        .find_map(|l| l.strip_prefix(marker))
        .with_context(|| format!("{} printed no {marker}; log:\n{}", p.name, p.log_tail(10)))?
        .trim()
        .parse()
        .context("a time")
}

/// One ingest run: seconds from go to the last step stored (uplink) or received (raw).
fn ingest(f: &Fleet, mode: &str, publishers: usize, steps: u64, frame_size: usize) -> Result<f64> {
    let run = f.dir.join(format!("{mode}-{publishers}"));
    let per = steps / publishers as u64;
    let go = run.join("go");
    std::fs::create_dir_all(&run)?;
    let mut receiver = match mode {
        "uplink" => start_replay(f, &run, publishers, frame_size)?,
        _ => start_counter(f, &run, publishers, per * publishers as u64)?,
    };
    let mut pubs = Vec::new();
    for i in 0..publishers {
        let r = robot(i);
        let role = Role::Publish {
            zenoh: f.cmd.configs.join("actor.json5"),
            connect: f.cmd.endpoint.clone(),
            robot: format!("{}/{}", r.site, r.robot),
            mode: mode.into(),
            steps: per,
            frame_size,
            dir: run.join(format!("pub-{i}")),
            go: go.clone(),
        };
        let name = format!("{mode}-{publishers}-pub-{i}");
        pubs.push(f.cmd.start(
            &f.bins,
            "hri-fleet-bench",
            &name,
            &role_args(role)?,
            Some(&actor_user(&r)),
            &f.logs(),
        )?);
    }
    for (i, p) in pubs.iter().enumerate() {
        wait_for_file(&run.join(format!("pub-{i}")).join("ready"), Duration::from_secs(300))
            .with_context(|| format!("publisher {i} never got ready: {}", p.log_tail(10)))?;
    }
    let go_at = now_us();
    std::fs::write(&go, b"")?;
    let mut done = 0u64;
    for p in pubs.iter_mut() {
        if !p.wait_timeout(Duration::from_secs(600))?.success() {
            bail!("{} failed: {}", p.name, p.log_tail(10));
        }
        done = done.max(stdout_line(p, "BENCH-DONE ")?);
    }
    if mode == "raw" {
        if !receiver.wait_timeout(Duration::from_secs(600))?.success() {
            bail!("the counter failed: {}", receiver.log_tail(10));
        }
        done = stdout_line(&receiver, "BENCH-COUNTED ")?;
    } else {
        let stats = replay_stats(&f.monitor()?, "main").context("no stats")?;
        if stats.total_stored() != per * publishers as u64 {
            bail!("the replay service stored {} of {}", stats.total_stored(), per * publishers as u64);
        }
    }
    drop(receiver);
    // Each run writes its steps twice (outbox and log): keep the disk.
    let _ = std::fs::remove_dir_all(&run);
    Ok((done.saturating_sub(go_at)) as f64 / 1e6)
}

/// The uplink runs' receiver: a replay service, up once it answers stats.
fn start_replay(f: &Fleet, run: &Path, publishers: usize, frame_size: usize) -> Result<Proc> {
    let args = f.cmd.replay(&run.join("replay"), frame_size);
    let name = format!("replay-{publishers}");
    let replay = f.cmd.start(&f.bins, "hri-replay", &name, &args, Some(REPLAY_USER), &f.logs())?;
    let monitor = f.monitor()?;
    let started = Instant::now();
    while replay_stats(&monitor, "main").is_none() {
        if started.elapsed() > Duration::from_secs(30) {
            bail!("the replay service does not answer");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    Ok(replay)
}

/// The raw runs' receiver: a bare subscriber counting to `expect`, up once it says it is ready.
fn start_counter(f: &Fleet, run: &Path, publishers: usize, expect: u64) -> Result<Proc> {
    let ready = run.join("counter-ready");
    let role = Role::Count {
        zenoh: f.cmd.configs.join("replay.json5"),
        connect: f.cmd.endpoint.clone(),
        expect,
        ready: ready.clone(),
    };
    let name = format!("count-{publishers}");
    let counter = f.cmd.start(&f.bins, "hri-fleet-bench", &name, &role_args(role)?, Some(REPLAY_USER), &f.logs())?;
    wait_for_file(&ready, Duration::from_secs(60)).with_context(|| counter.log_tail(10))?;
    Ok(counter)
}

/// Unix µs of a tracing line's timestamp (`2026-12-16T13:08:46.898273Z ...`).
fn log_time_us(line: &str) -> Option<u64> {
    let t = line.get(..27)?;
    let num = |a: usize, b: usize| t.get(a..b)?.parse::<i64>().ok();
    let (y, m, d) = (num(0, 4)?, num(5, 7)?, num(8, 10)?);
    let (hh, mm, ss, us) = (num(11, 13)?, num(14, 16)?, num(17, 19)?, num(20, 26)?);
    // Days from the civil date (Howard Hinnant's algorithm).
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let doy = (153 * ((m + 9) % 12) + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146_097 + doe - 719_468;
    Some((((days * 24 + hh) * 60 + mm) * 60 + ss) as u64 * 1_000_000 + us as u64)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() as f64 - 1.0) * p).round() as usize]
}

/// The broadcast run: (checked, swapped) latencies in ms, from the put.
fn broadcast(f: &Fleet, cli: &Cli) -> Result<(Vec<f64>, Vec<f64>, usize)> {
    let keys = hri_launcher::SigningKeys::generate(&f.dir.join("keys"))?;
    let mut cmd = f.cmd.clone();
    cmd.signing = Some(keys.clone());
    let replay_args = cmd.replay(&f.dir.join("replay-broadcast"), cli.frame_size);
    let _replay = cmd.start(&f.bins, "hri-replay", "replay-broadcast", &replay_args, Some(REPLAY_USER), &f.logs())?;
    let mut actors = start_broadcast_actors(f, &cmd, cli)?;
    let session = match &f.cmd.secrets {
        Some(s) => {
            let config = hri_broker::load_config_with(
                &f.cmd.configs.join("learner.json5"),
                &Endpoints { listen: vec![], connect: vec![f.cmd.endpoint.clone()] },
                Some(s),
                Some(&s.join("credentials").join(LEARNER_USER)),
            )?;
            zenoh::open(config).wait().map_err(|e| anyhow::anyhow!("{e}"))?
        }
        None => open_session(&f.cmd.configs.join("learner.json5"), &f.cmd.endpoint)?,
    };
    let (put_at, bytes_per_message) = put_versions(&session, &WeightsSigner::load(&keys.private)?, cli)?;
    let (mut checked, mut swapped) = (Vec::new(), Vec::new());
    for a in actors.iter_mut() {
        a.terminate(Duration::from_secs(60));
        let log = std::fs::read_to_string(&a.stderr).unwrap_or_default();
        let (c, s) = latencies(&log, &put_at);
        checked.extend(c);
        swapped.extend(s);
    }
    checked.sort_by(f64::total_cmp);
    swapped.sort_by(f64::total_cmp);
    Ok((checked, swapped, bytes_per_message))
}

/// The broadcast's actors, once each one's steps reach the replay service.
fn start_broadcast_actors(f: &Fleet, cmd: &Cmdlines, cli: &Cli) -> Result<Vec<Proc>> {
    let mut actors = Vec::new();
    for i in 0..cli.actors.min(main_job_robots().len()) {
        let r = robot(i);
        let spec = ActorSpec {
            site: r.site.clone(),
            robot: r.robot.clone(),
            env: ActorEnv::Sim { scene: "reception".into() },
            frame_size: cli.frame_size,
            steps: 0,
            steps_per_second: cli.actor_steps_per_second,
            outbox: f.dir.join(format!("broadcast-outbox-{i}")),
            seed: i as u64,
        };
        let name = format!("broadcast-actor-{i}");
        actors.push(cmd.start(&f.bins, "hri-actor", &name, &cmd.actor(&spec), Some(&actor_user(&r)), &f.logs())?);
    }
    let monitor = f.monitor()?;
    let started = Instant::now();
    while replay_stats(&monitor, "main").is_none_or(|s| s.robots.len() < actors.len()) {
        if started.elapsed() > Duration::from_secs(120) {
            bail!("the actors did not all start");
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    Ok(actors)
}

/// Puts `cli.versions` signed Qnet weights on the learner's key, 3 to 4 s
/// apart; when each was put (unix µs), and one message's size.
fn put_versions(session: &zenoh::Session, signer: &WeightsSigner, cli: &Cli) -> Result<(Vec<u64>, usize)> {
    let mut jitter = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut put_at = Vec::new();
    let mut bytes_per_message = 0;
    for version in 1..=cli.versions {
        let tensors = NetParams::new(NetKind::Qnet, TrunkDims::new(cli.frame_size)?, version)?.export()?;
        let meta = WeightsMeta { net: NetKind::Qnet, version, frame_size: cli.frame_size };
        let m = WeightsMessage {
            net: "qnet".into(),
            version,
            frame_size: cli.frame_size as u32,
            fleet_steps: 0,
            safetensors: encode_weights(meta, &tensors)?,
        }
        .to_bytes();
        let sig = signer.sign(&m);
        bytes_per_message = m.len();
        put_at.push(now_us());
        session
            .put(QNET, m)
            .attachment(sig)
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        // 3 to 4 s apart, at random: a fixed period would put every version
        // at the same phase of the actors' step clock.
        std::thread::sleep(Duration::from_millis(3000 + jitter.random_range(0..1000)));
    }
    Ok((put_at, bytes_per_message))
}

/// From an actor's log: ms from each version's put to its "new weights"
/// line (checked) and to its "acting with new weights" line (swapped).
fn latencies(log: &str, put_at: &[u64]) -> (Vec<f64>, Vec<f64>) {
    let (mut checked, mut swapped) = (Vec::new(), Vec::new());
    for line in log.lines() {
        let version =
            line.split_whitespace().find_map(|w| w.strip_prefix("version=")).and_then(|v| v.parse::<u64>().ok());
        let (Some(v), Some(t)) = (version, log_time_us(line)) else { continue };
        if v == 0 || v as usize > put_at.len() {
            continue;
        }
        let ms = (t as f64 - put_at[v as usize - 1] as f64) / 1000.0;
        if line.contains("acting with new weights") {
            swapped.push(ms);
        } else if line.contains("new weights") && (line.contains("via=\"broadcast\"") || line.contains("via=broadcast"))
        {
            checked.push(ms);
        }
    }
    (checked, swapped)
}

fn run_all(cli: &Cli) -> Result<()> {
    let bins = Binaries::beside_current_exe();
    let profiles: Vec<bool> = match cli.profile.as_deref() {
        None => vec![false, true],
        Some("local") => vec![false],
        Some("secure") => vec![true],
        Some(p) => bail!("--profile {p}: local or secure"),
    };
    let step_len = step_bytes(&robot(0), 1, 0, cli.frame_size).len();
    println!(
        "{} steps of {} bytes ({}x{} frames) per ingest run; {} actors at {} steps/s for the broadcast\n",
        cli.steps, step_len, cli.frame_size, cli.frame_size, cli.actors, cli.actor_steps_per_second
    );
    println!("profile  path    publishers  seconds  steps/s     MB/s");
    let mut broadcasts = Vec::new();
    for secure in profiles {
        let name = if secure { "secure" } else { "local" };
        let f = Fleet::start(&bins, &cli.out.join(name), secure)?;
        for &n in &cli.publishers {
            for mode in ["raw", "uplink"] {
                let total = (cli.steps / n as u64) * n as u64;
                let s = ingest(&f, mode, n, total, cli.frame_size)?;
                println!(
                    "{name:<7}  {mode:<6}  {n:>10}  {s:>7.2}  {:>7.0}  {:>7.1}",
                    total as f64 / s,
                    total as f64 * step_len as f64 / s / 1e6
                );
            }
        }
        broadcasts.push((name, broadcast(&f, cli)?));
    }
    println!("\nweights broadcast: from the put to each actor's log line, ms");
    println!("profile  message bytes  samples  checked p50  checked p99  swapped p50  swapped p99");
    for (name, (checked, swapped, bytes)) in broadcasts {
        println!(
            "{name:<7}  {bytes:>13}  {:>7}  {:>11.1}  {:>11.1}  {:>11.1}  {:>11.1}",
            swapped.len(),
            percentile(&checked, 0.5),
            percentile(&checked, 0.99),
            percentile(&swapped, 0.5),
            percentile(&swapped, 0.99)
        );
    }
    Ok(())
}

fn main() -> Result<()> {
    hri_common::telemetry::init_tracing();
    let cli = Cli::parse();
    match &cli.role {
        Some(Role::Publish { zenoh, connect, robot, mode, steps, frame_size, dir, go }) => {
            publish(zenoh, connect, robot, mode, *steps, *frame_size, dir, go)
        }
        Some(Role::Count { zenoh, connect, expect, ready }) => count(zenoh, connect, *expect, ready),
        None => run_all(&cli),
    }
}
