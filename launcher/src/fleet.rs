//! A whole fleet on this machine, as separate processes: a router, the
//! replay service, the learner, one simulated actor per site and one
//! replay-fed actor. It trains for a few episodes, lets every robot act on
//! the newest weights, stops the actors (they drain their outboxes), and
//! reports what happened, comparing each robot's steps with what the replay
//! service stored. A monitor (`hri-monitor`) serves the fleet's live page
//! beside it while it runs.
//!
//! [`run_fleet`] reads in one direction: the fleet's identities and
//! secrets, the central processes, the launcher's watch on the learner, the
//! robots, then waiting, stopping and the report.

use crate::clients::{actor_summary, client, monitor_client, replay_stats};
use crate::cmdlines::{learner_args, ActorEnv, ActorSpec, Cmdlines};
use crate::main_job::{robots, REPLAY_FED, SITE_ROBOT};
use crate::monitor::start_monitor;
use crate::processes::{wait_for_port, Binaries, Proc, ProcessError};
use crate::report::{three_places, FleetReport};
use crate::secrets::{make_secrets, SigningKeys};
use hri_broker::acl::{actor_user, LEARNER_USER, REPLAY_USER};
use hri_messages::fleet::keys::LEARNER_EPISODE;
use hri_messages::fleet::{EpisodeReport, RobotId};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tracing::{info, warn};
use zenoh::Wait;

#[derive(Debug, Clone)]
pub struct FleetOptions {
    pub out: PathBuf,
    /// The folder of the json5 configs (broker-config/local).
    pub configs: PathBuf,
    pub port: u16,
    pub frame_size: usize,
    pub episodes: u64,
    pub episode_steps: u64,
    pub minibuffer: usize,
    pub replays: usize,
    pub learner_config: Option<PathBuf>,
    pub steps_per_second: f64,
    /// (site, scene preset) of each simulated actor.
    pub sites: Vec<(String, String)>,
    /// Steps recorded for the replay-fed actor to play back (0: no replay-fed actor).
    pub replay_fed_steps: usize,
    /// After the last weights, how long the actors go on acting.
    pub linger: Duration,
    /// The whole run's limit.
    pub timeout: Duration,
    /// Run on the secure profile (`configs` is then broker-config/secure):
    /// TLS, a password per role and robot, access control. Its secrets are
    /// made for this run by `make-certs.sh` beside the configs.
    pub secure: bool,
    /// A process to run beside the fleet (a test's foreign client).
    pub beside: Option<BesideSpec>,
    /// Where the monitor serves the fleet's page (port 0: any free one); None: no monitor.
    pub monitor: Option<SocketAddr>,
}

/// A process run beside the fleet, not part of it: started once every
/// robot's steps reach the replay service (so every robot is listening),
/// and waited for before the robots stop, so that all it sends meets a
/// running fleet. The fleet fails if it fails.
#[derive(Debug, Clone)]
pub struct BesideSpec {
    /// A binary of the workspace.
    pub bin: String,
    pub args: Vec<String>,
    /// How long it may take.
    pub timeout: Duration,
}

/// The robots of a fleet with these options, simulated ones first.
pub fn fleet_robots(o: &FleetOptions) -> Result<Vec<RobotId>, ProcessError> {
    robots(o.sites.iter().map(|(site, _)| site.as_str()), o.replay_fed_steps > 0)
        .map_err(|e| ProcessError::failed("fleet", e.to_string()))
}

/// Runs the fleet (see the module docs).
pub fn run_fleet(bins: &Binaries, o: &FleetOptions) -> Result<FleetReport, ProcessError> {
    let started = Instant::now();
    let logs = o.out.join("logs");
    let cmd = fleet_cmdlines(o)?;
    let central = start_central(bins, o, &cmd)?;
    let session = match &cmd.secrets {
        Some(dir) => monitor_client(&o.configs, &cmd.endpoint, dir)?,
        None => client(&o.configs, &cmd.endpoint)?,
    };
    let watch = LearnerWatch::start(&session)?;
    let specs = actor_specs(bins, o, &cmd)?;
    let mut actors = Vec::new();
    for spec in &specs {
        let id = RobotId::new(&spec.site, &spec.robot).map_err(|e| ProcessError::failed("fleet", e.to_string()))?;
        let name = format!("actor-{}-{}", spec.site, spec.robot);
        actors.push(cmd.start(bins, "hri-actor", &name, &cmd.actor(spec), Some(&actor_user(&id)), &logs)?);
    }
    info!(actors = actors.len(), "fleet running");
    let beside = match &o.beside {
        Some(b) => Some(start_beside(bins, &cmd, &session, b, specs.len(), started + o.timeout, &logs)?),
        None => None,
    };
    let Central { mut router, mut replay, mut learner, monitor: _monitor, monitor_url } = central;
    let status = learner.wait_timeout(o.timeout.saturating_sub(started.elapsed()))?;
    if !status.success() {
        return Err(ProcessError::failed("learner", format!("exited with {status}; log:\n{}", learner.log_tail(15))));
    }
    let beside_stdout = beside.map(|(mut p, timeout)| finish_beside(&mut p, timeout)).transpose()?;
    for p in actors.iter_mut().chain([&mut replay, &mut router]) {
        if !p.running() {
            return Err(ProcessError::failed(&p.name, format!("stopped early; log:\n{}", p.log_tail(15))));
        }
    }
    // Let every robot act on the newest weights for a while, then stop them:
    // each drains its outbox before it exits.
    std::thread::sleep(o.linger);
    let mut lines = Vec::new();
    for a in &mut actors {
        a.terminate(Duration::from_secs(120));
        lines.push(actor_summary(a)?);
    }
    let replay =
        replay_stats(&session, "main").ok_or_else(|| ProcessError::failed("replay", "does not answer stats"))?;
    router.terminate(Duration::from_secs(5));
    Ok(FleetReport {
        episodes: watch.episodes(),
        actors: lines,
        replay,
        refused_reports: watch.refused.load(Ordering::Relaxed),
        beside_stdout,
        monitor_url,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The fleet's identities and command lines: its router endpoint, the
/// weights' signing keys, and on the secure profile its secrets.
fn fleet_cmdlines(o: &FleetOptions) -> Result<Cmdlines, ProcessError> {
    let endpoint = format!("{}/127.0.0.1:{}", if o.secure { "tls" } else { "tcp" }, o.port);
    // Weights travel signed: the learner signs, every robot checks.
    let signing = SigningKeys::generate(&o.out.join("keys"))?;
    let secrets = if o.secure {
        let dir = o.out.join("secrets");
        make_secrets(&o.configs, &dir, &fleet_robots(o)?)?;
        Some(dir)
    } else {
        None
    };
    Ok(Cmdlines { signing: Some(signing), secrets, ..Cmdlines::new(o.configs.clone(), endpoint) })
}

/// The processes every robot talks to.
struct Central {
    router: Proc,
    replay: Proc,
    learner: Proc,
    /// Kept to the end: dropping it stops the monitor.
    monitor: Option<Proc>,
    monitor_url: Option<String>,
}

/// Starts the router (and waits for its port), the replay service, the
/// learner and the monitor.
fn start_central(bins: &Binaries, o: &FleetOptions, cmd: &Cmdlines) -> Result<Central, ProcessError> {
    let logs = o.out.join("logs");
    let router = cmd.start(bins, "hri-router", "router", &cmd.router(), None, &logs)?;
    if !wait_for_port(&format!("127.0.0.1:{}", o.port), Duration::from_secs(20)) {
        let reason = format!("does not listen on port {}; log:\n{}", o.port, router.log_tail(10));
        return Err(ProcessError::failed("router", reason));
    }
    info!(endpoint = cmd.endpoint, "router up");
    let replay_args = cmd.replay(&o.out.join("replay"), o.frame_size);
    let replay = cmd.start(bins, "hri-replay", "replay", &replay_args, Some(REPLAY_USER), &logs)?;
    let mut args = learner_args(o.out.join("learner"), o.episodes, o.episode_steps, o.frame_size);
    args.settings.minibuffer = Some(o.minibuffer);
    args.settings.replays = Some(o.replays);
    args.settings.config = o.learner_config.clone();
    let learner = cmd.start(bins, "hri-learner", "learner", &cmd.learner(&args), Some(LEARNER_USER), &logs)?;
    let (monitor, monitor_url) = match o.monitor {
        // The page is for watching: a fleet whose monitor cannot start (its
        // port taken, say) runs on without it, and says so.
        Some(listen) => match start_monitor(bins, cmd, listen, &logs) {
            Ok((p, url)) => {
                println!("the fleet's page: {url} (metrics: {url}metrics)");
                (Some(p), Some(url))
            }
            Err(e) => {
                println!("the fleet runs without its page: {e}");
                (None, None)
            }
        },
        None => (None, None),
    };
    Ok(Central { router, replay, learner, monitor, monitor_url })
}

/// The launcher's subscription to the learner's episode reports: each is
/// printed as it comes, and kept for the final report.
struct LearnerWatch {
    episodes: Arc<Mutex<Vec<EpisodeReport>>>,
    refused: Arc<AtomicU64>,
    _subscriber: zenoh::pubsub::Subscriber<()>,
}

impl LearnerWatch {
    fn start(session: &zenoh::Session) -> Result<LearnerWatch, ProcessError> {
        let episodes: Arc<Mutex<Vec<EpisodeReport>>> = Arc::default();
        let refused = Arc::new(AtomicU64::new(0));
        let (seen, refusals) = (episodes.clone(), refused.clone());
        let subscriber = session
            .declare_subscriber(LEARNER_EPISODE)
            .callback(move |sample| match EpisodeReport::from_bytes(&sample.payload().to_bytes()) {
                Err(e) => {
                    refusals.fetch_add(1, Ordering::Relaxed);
                    warn!(error = %e, "refused a message on the learner's episode key");
                }
                Ok(e) => {
                    println!("{}", progress_line(&e));
                    seen.lock().expect("episodes lock").push(e);
                }
            })
            .wait()
            .map_err(|e| ProcessError::failed("launcher", e.to_string()))?;
        Ok(LearnerWatch { episodes, refused, _subscriber: subscriber })
    }

    fn episodes(&self) -> Vec<EpisodeReport> {
        self.episodes.lock().expect("episodes lock").clone()
    }
}

/// The line the main job prints when the learner publishes weights.
fn progress_line(e: &EpisodeReport) -> String {
    format!(
        "learner: published weights v{} after {} transitions (pnet accuracy {}, majority guess {}, mean reward {:.3}, {:.1} s; {} steps in replay)",
        e.version,
        e.transitions,
        three_places(e.pnet_accuracy),
        three_places(e.pnet_majority),
        e.mean_reward,
        e.seconds,
        e.replay_steps
    )
}

/// One simulated actor per site, and the replay-fed one (whose recording is made here first).
fn actor_specs(bins: &Binaries, o: &FleetOptions, cmd: &Cmdlines) -> Result<Vec<ActorSpec>, ProcessError> {
    let spec = |site: &str, robot: &str, env: ActorEnv, seed: u64| ActorSpec {
        site: site.into(),
        robot: robot.into(),
        env,
        frame_size: o.frame_size,
        steps: 0,
        steps_per_second: o.steps_per_second,
        outbox: o.out.join("outbox").join(format!("{site}-{robot}")),
        seed,
    };
    let mut specs: Vec<ActorSpec> = o
        .sites
        .iter()
        .enumerate()
        .map(|(i, (site, scene))| spec(site, SITE_ROBOT, ActorEnv::Sim { scene: scene.clone() }, 11 + i as u64))
        .collect();
    if o.replay_fed_steps > 0 {
        let from = record_replay_fed(bins, o, cmd)?;
        specs.push(spec(REPLAY_FED.0, REPLAY_FED.1, ActorEnv::Playback { from }, 7));
    }
    Ok(specs)
}

/// A recording of the simulated reception (`hri-sim record`), for the replay-fed robot to play back as if live.
fn record_replay_fed(bins: &Binaries, o: &FleetOptions, cmd: &Cmdlines) -> Result<PathBuf, ProcessError> {
    let out = o.out.join("replay-fed-source");
    let args = cmd.record(&out, "reception", o.replay_fed_steps, o.frame_size, 99);
    let mut rec = cmd.start(bins, "hri-sim", "record-replay-fed", &args, None, &o.out.join("logs"))?;
    if !rec.wait_timeout(Duration::from_secs(600))?.success() {
        return Err(ProcessError::failed("record-replay-fed", rec.log_tail(10)));
    }
    Ok(out)
}

/// Starts the process beside the fleet once all `robots` have steps in the
/// replay service, unless `deadline` comes first.
fn start_beside(
    bins: &Binaries,
    cmd: &Cmdlines,
    session: &zenoh::Session,
    b: &BesideSpec,
    robots: usize,
    deadline: Instant,
    logs: &std::path::Path,
) -> Result<(Proc, Duration), ProcessError> {
    while replay_stats(session, "main").is_none_or(|st| st.robots.len() < robots) {
        if Instant::now() > deadline {
            return Err(ProcessError::failed("fleet", "the robots' steps never all reached the replay service"));
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    Ok((cmd.start(bins, &b.bin, "beside", &b.args, None, logs)?, b.timeout))
}

/// Waits for the process beside the fleet; what it printed, or its error.
fn finish_beside(p: &mut Proc, timeout: Duration) -> Result<String, ProcessError> {
    let status = p.wait_timeout(timeout)?;
    if !status.success() {
        // Its error comes before any backtrace.
        let log = std::fs::read_to_string(&p.stderr).unwrap_or_default();
        let head: Vec<&str> = log.lines().take(12).collect();
        return Err(ProcessError::failed(&p.name, format!("exited with {status}; log:\n{}", head.join("\n"))));
    }
    Ok(std::fs::read_to_string(&p.stdout).unwrap_or_default())
}
