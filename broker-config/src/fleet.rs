//! The main job: a whole fleet on this machine, as separate processes: a
//! router, the replay service, the learner, one simulated actor per site and
//! one replay-fed actor. It trains for a few episodes, lets every robot act
//! on the newest weights, stops the actors (they drain their outboxes), and
//! reports what happened, comparing each robot's steps with what the replay
//! service stored. A monitor (`hri-monitor`) serves the fleet's live page
//! beside it while it runs.

use crate::acl::{actor_user, LEARNER_USER, MONITOR_USER, REPLAY_USER};
use crate::processes::{start_with_env, wait_for_port, Binaries, Proc, ProcessError};
use crate::session::{load_config, load_config_with, Endpoints, CREDENTIALS_ENV, SECRETS_ENV};
use hri_messages::fleet::keys::{stats_key, LEARNER_EPISODE};
use hri_messages::fleet::RobotId;
use hri_messages::fleet::{ActorSummary, EpisodeReport, ReplayStats};
use std::path::{Path, PathBuf};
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
    /// Where the monitor serves the fleet's page (`hri-monitor --listen`;
    /// port 0: any free one); None: no monitor.
    pub monitor: Option<String>,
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

#[derive(Debug, Clone)]
pub struct FleetReport {
    pub episodes: Vec<EpisodeReport>,
    pub actors: Vec<ActorSummary>,
    pub replay: ReplayStats,
    /// Messages on the learner's episode key that the launcher could not read.
    pub refused_reports: u64,
    /// What the process beside the fleet printed on stdout.
    pub beside_stdout: Option<String>,
    /// The monitor's page, while the fleet ran.
    pub monitor_url: Option<String>,
    pub seconds: f64,
}

impl FleetReport {
    /// The newest weights version the learner published.
    pub fn newest_version(&self) -> u64 {
        self.episodes.iter().map(|e| e.version).max().unwrap_or(0)
    }

    /// Steps the replay service stored from a robot (all its outboxes).
    pub fn stored(&self, site: &str, robot: &str) -> u64 {
        self.replay.robots.iter().filter(|r| r.robot.site == site && r.robot.robot == robot).map(|r| r.stored).sum()
    }

    /// The replay service holds exactly what this robot's outbox sent: the
    /// same position and the same content chain (a digest of every step's
    /// bytes, in order), not only the same count.
    pub fn content_matches(&self, a: &ActorSummary) -> bool {
        self.replay.robots.iter().any(|r| {
            r.robot.site == a.site
                && r.robot.robot == a.robot
                && r.outbox == a.outbox
                && r.next_expected == a.next_seq
                && a.digest.as_deref() == Some(r.digest.as_str())
        })
    }

    /// Every robot's steps are all in the replay service, once, byte for byte.
    pub fn every_step_stored_once(&self) -> bool {
        self.actors
            .iter()
            .all(|a| self.stored(&a.site, &a.robot) == a.steps as u64 && a.outbox_depth == 0 && self.content_matches(a))
            && self.replay.in_memory + self.replay.evicted == self.replay.total_stored()
    }

    /// The report as the main job prints it.
    pub fn render(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!("fleet ran {:.0} s\n\n", self.seconds));
        s.push_str(
            "episode  version  transitions  pnet acc  majority  reward  greedy W/LTH/H/HS (gray)  seconds  steps in replay\n",
        );
        let three = |x: Option<f32>| x.map_or("-".to_string(), |a| format!("{a:.3}"));
        for e in &self.episodes {
            let greedy: Vec<String> = e.greedy_shares[0].iter().map(|g| format!("{:.0}%", 100.0 * g)).collect();
            s.push_str(&format!(
                "{:>7}  {:>7}  {:>11}  {:>8}  {:>8}  {:>6.3}  {:>24}  {:>7.1}  {:>15}\n",
                e.version,
                e.version,
                e.transitions,
                three(e.pnet_accuracy),
                three(e.pnet_majority),
                e.mean_reward,
                greedy.join(" "),
                e.seconds,
                e.replay_steps
            ));
        }
        s.push_str(
            "(pnet acc: all three events right on the replayed transitions; majority: always guessing the most common \
             triple on the same ones)\n",
        );
        if !self.episodes.is_empty() && self.episodes.iter().all(|e| (e.mean_reward + 0.1).abs() < 5e-4) {
            s.push_str(
                "(reward -0.100 everywhere: at one decimal a probability counts as right only below 0.05 or from 0.95, \
                 and a young Pnet's are in between, so every step scores g(0) = -0.1)\n",
            );
        }
        s.push_str(
            "\nrobot                     steps  stored in replay  content  steps/s  versions acted with  final version\n",
        );
        for a in &self.actors {
            let versions: Vec<String> = a.versions.iter().map(u64::to_string).collect();
            s.push_str(&format!(
                "{:<24}  {:>5}  {:>16}  {:>7}  {:>7.1}  {:>19}  {:>13}\n",
                format!("{}/{}", a.site, a.robot),
                a.steps,
                self.stored(&a.site, &a.robot),
                if self.content_matches(a) { "same" } else { "DIFFERS" },
                a.steps_per_second,
                if versions.is_empty() { "-".into() } else { versions.join(",") },
                a.final_version
            ));
        }
        let newest = self.newest_version();
        let on_newest = self.actors.iter().filter(|a| a.final_version == newest).count();
        s.push_str(&format!(
            "\nreplay: {} steps stored, {} duplicates dropped, {} refused ({} beyond a robot's window)\n",
            self.replay.total_stored(),
            self.replay.robots.iter().map(|r| r.duplicates).sum::<u64>(),
            self.replay.refused,
            self.replay.beyond_window
        ));
        s.push_str(&format!(
            "refused elsewhere: {} sample requests (replay), {} weights and acknowledgements (robots), {} episode reports (launcher)\n",
            self.replay.refused_requests,
            self.actors.iter().map(|a| a.refused).sum::<u64>(),
            self.refused_reports
        ));
        s.push_str(&format!(
            "{on_newest} of {} robots ended on the newest weights (version {newest})\n",
            self.actors.len()
        ));
        s.push_str(&format!(
            "every step stored exactly once (content compared): {}\n",
            if self.every_step_stored_once() { "yes" } else { "NO" }
        ));
        s
    }
}

fn failed(name: &str, reason: impl Into<String>) -> ProcessError {
    ProcessError::Failed { name: name.into(), reason: reason.into() }
}

/// Reads an actor's summary line from its stdout file.
pub fn actor_summary(p: &Proc) -> Result<ActorSummary, ProcessError> {
    let text = std::fs::read_to_string(&p.stdout).unwrap_or_default();
    match ActorSummary::find_in(&text) {
        Some(Ok(line)) => Ok(line),
        Some(Err(e)) => Err(failed(&p.name, format!("bad summary line: {e}"))),
        None => Err(failed(&p.name, format!("printed no summary; log:\n{}", p.log_tail(15)))),
    }
}

/// What an actor acts in.
#[derive(Debug, Clone)]
pub enum ActorEnv {
    /// A simulated place (a scene preset or file).
    Sim { scene: String },
    /// A recorded dataset played back, again and again.
    Playback { from: PathBuf },
    /// A robot's driver over the robot protocol (docs/robot-protocol.md),
    /// with episodes of `episode_steps` and commands sent again after `timeout_s`.
    Robot { episode_steps: usize, timeout_s: f64 },
}

/// One actor process's settings.
#[derive(Debug, Clone)]
pub struct ActorSpec {
    pub site: String,
    pub robot: String,
    pub env: ActorEnv,
    pub frame_size: usize,
    /// 0: until stopped.
    pub steps: usize,
    pub steps_per_second: f64,
    pub outbox: PathBuf,
    pub seed: u64,
}

/// The learner process's settings.
#[derive(Debug, Clone)]
pub struct LearnerSpec {
    pub out: PathBuf,
    pub episodes: u64,
    pub episode_steps: u64,
    pub frame_size: usize,
    pub minibuffer: usize,
    pub replays: usize,
    pub config: Option<PathBuf>,
    pub resume: bool,
    /// More flags (e.g. `--mode continuous`).
    pub extra: Vec<String>,
}

/// The learner's weights-signing key pair (`hri-learner keygen`).
#[derive(Debug, Clone)]
pub struct SigningKeys {
    /// Given to the learner (`--signing-key`).
    pub private: PathBuf,
    /// Given to every actor (`--weights-key`).
    pub public: PathBuf,
}

impl SigningKeys {
    /// A fresh pair in `dir` (as `weights-signing.key` / `.pub`).
    pub fn generate(dir: &Path) -> Result<SigningKeys, ProcessError> {
        let (private, public) = hri_messages::fleet::signing::write_key_pair(dir, "weights-signing")
            .map_err(|e| failed("keygen", e.to_string()))?;
        Ok(SigningKeys { private, public })
    }
}

/// Makes a secure fleet's secrets in `dir` with `make-certs.sh` from the
/// `configs` folder (broker-config/secure): a test CA, certificates, a
/// password per user of `robots` and the roles.
pub fn make_secrets(configs: &Path, dir: &Path, robots: &[RobotId]) -> Result<(), ProcessError> {
    let script = configs.join("make-certs.sh");
    let mut cmd = std::process::Command::new("bash");
    cmd.arg(&script).arg(dir).args(robots.iter().map(|r| format!("{}/{}", r.site, r.robot)));
    let out = cmd.output().map_err(|source| ProcessError::Spawn { name: "make-certs".into(), source })?;
    if !out.status.success() {
        return Err(failed(
            "make-certs",
            format!("{} failed: {}", script.display(), String::from_utf8_lossy(&out.stderr).trim()),
        ));
    }
    Ok(())
}

/// The command lines of the fleet's processes, for one router endpoint and config folder.
#[derive(Debug, Clone)]
pub struct Cmdlines {
    pub configs: PathBuf,
    pub endpoint: String,
    /// Weights signed by the learner and checked by the actors; None: unsigned.
    pub signing: Option<SigningKeys>,
    /// A secure fleet's secrets folder (`make-certs.sh`); None: the local profile.
    pub secrets: Option<PathBuf>,
}

impl Cmdlines {
    pub fn new(configs: PathBuf, endpoint: String) -> Cmdlines {
        Cmdlines { configs, endpoint, signing: None, secrets: None }
    }

    /// The environment of a process that logs in as `user` (None: the router).
    pub fn env(&self, user: Option<&str>) -> Vec<(String, String)> {
        let Some(dir) = &self.secrets else { return vec![] };
        let mut env = vec![(SECRETS_ENV.to_string(), dir.display().to_string())];
        if let Some(user) = user {
            env.push((CREDENTIALS_ENV.to_string(), dir.join("credentials").join(user).display().to_string()));
        }
        env
    }

    /// Starts a process of the fleet, logged in as `user`.
    pub fn start(
        &self,
        bins: &Binaries,
        bin: &str,
        name: &str,
        args: &[String],
        user: Option<&str>,
        logs: &Path,
    ) -> Result<Proc, ProcessError> {
        start_with_env(bins, bin, name, args, &self.env(user), logs)
    }

    fn config(&self, file: &str) -> String {
        self.configs.join(file).display().to_string()
    }

    fn client(&self, file: &str) -> Vec<String> {
        vec!["--zenoh".into(), self.config(file), "--connect".into(), self.endpoint.clone()]
    }

    pub fn router(&self) -> Vec<String> {
        vec!["--config".into(), self.config("router.json5"), "--listen".into(), self.endpoint.clone()]
    }

    /// The replay service, storing steps of `frame_size` frames in `dir`.
    pub fn replay(&self, dir: &Path, frame_size: usize) -> Vec<String> {
        let mut a = self.client("replay.json5");
        a.extend(["--dir".into(), dir.display().to_string(), "--capacity".into(), "100000".into()]);
        a.extend(["--frame-size".into(), frame_size.to_string()]);
        a
    }

    pub fn learner(&self, spec: &LearnerSpec) -> Vec<String> {
        let mut a = vec!["train".to_string()];
        a.extend(self.client("learner.json5"));
        for (flag, value) in [
            ("--out", spec.out.display().to_string()),
            ("--episodes", spec.episodes.to_string()),
            ("--episode-steps", spec.episode_steps.to_string()),
            ("--frame-size", spec.frame_size.to_string()),
            ("--minibuffer", spec.minibuffer.to_string()),
            ("--replays", spec.replays.to_string()),
        ] {
            a.extend([flag.to_string(), value]);
        }
        if let Some(c) = &spec.config {
            a.extend(["--config".into(), c.display().to_string()]);
        }
        if spec.resume {
            a.push("--resume".into());
        }
        if let Some(k) = &self.signing {
            a.extend(["--signing-key".into(), k.private.display().to_string()]);
        }
        a.extend(spec.extra.iter().cloned());
        a
    }

    /// The monitor, serving its page on `listen` (HOST:PORT), with the
    /// robots' frames only if `frames`.
    pub fn monitor(&self, listen: &str, frames: bool) -> Vec<String> {
        let mut a = self.client("monitor.json5");
        a.extend(["--listen".into(), listen.to_string()]);
        if frames {
            a.push("--frames".into());
        }
        a
    }

    pub fn actor(&self, spec: &ActorSpec) -> Vec<String> {
        let mut a = vec!["run".to_string()];
        a.extend(self.client("actor.json5"));
        a.extend(["--site".into(), spec.site.clone(), "--robot".into(), spec.robot.clone()]);
        match &spec.env {
            ActorEnv::Sim { scene } => a.extend(["--scene".into(), scene.clone()]),
            ActorEnv::Playback { from } => a.extend([
                "--env".into(),
                "playback".into(),
                "--from".into(),
                from.display().to_string(),
                "--looping".into(),
            ]),
            ActorEnv::Robot { episode_steps, timeout_s } => a.extend([
                "--env".into(),
                "robot".into(),
                "--episode-steps".into(),
                episode_steps.to_string(),
                "--robot-timeout-s".into(),
                timeout_s.to_string(),
            ]),
        }
        for (flag, value) in [
            ("--frame-size", spec.frame_size.to_string()),
            ("--steps", spec.steps.to_string()),
            ("--steps-per-second", spec.steps_per_second.to_string()),
            ("--outbox", spec.outbox.display().to_string()),
            ("--seed", spec.seed.to_string()),
        ] {
            a.extend([flag.to_string(), value]);
        }
        if let Some(k) = &self.signing {
            a.extend(["--weights-key".into(), k.public.display().to_string()]);
        }
        a
    }
}

/// Asks the replay shard for its stats.
pub fn replay_stats(session: &zenoh::Session, shard: &str) -> Option<ReplayStats> {
    let replies = session.get(stats_key(shard)).timeout(Duration::from_secs(10)).wait().ok()?;
    while let Ok(reply) = replies.recv() {
        if let Ok(sample) = reply.result() {
            return ReplayStats::from_bytes(&sample.payload().to_bytes()).ok();
        }
    }
    None
}

/// A client session of the launcher itself (to watch the learner and ask the replay service).
pub fn client(configs: &Path, endpoint: &str) -> Result<zenoh::Session, ProcessError> {
    let config =
        load_config(&configs.join("learner.json5"), &Endpoints { listen: vec![], connect: vec![endpoint.into()] })
            .map_err(|e| failed("launcher", e.to_string()))?;
    zenoh::open(config).wait().map_err(|e| failed("launcher", e.to_string()))
}

/// The launcher's session on the secure profile: a monitor (stats, episode
/// reports, liveliness), with the monitor's certificate and password.
pub fn monitor_client(configs: &Path, endpoint: &str, secrets: &Path) -> Result<zenoh::Session, ProcessError> {
    let config = load_config_with(
        &configs.join("monitor.json5"),
        &Endpoints { listen: vec![], connect: vec![endpoint.into()] },
        Some(secrets),
        Some(&secrets.join("credentials").join(MONITOR_USER)),
    )
    .map_err(|e| failed("launcher", e.to_string()))?;
    zenoh::open(config).wait().map_err(|e| failed("launcher", e.to_string()))
}

/// Runs the fleet (see the module docs).
pub fn run_fleet(bins: &Binaries, o: &FleetOptions) -> Result<FleetReport, ProcessError> {
    let started = Instant::now();
    let logs = o.out.join("logs");
    let endpoint = format!("{}/127.0.0.1:{}", if o.secure { "tls" } else { "tcp" }, o.port);
    // Weights travel signed: the learner signs, every robot checks.
    let signing = SigningKeys::generate(&o.out.join("keys"))?;
    let mut robots: Vec<RobotId> = o
        .sites
        .iter()
        .map(|(site, _)| RobotId::new(site, "pepper-1"))
        .collect::<Result<_, _>>()
        .map_err(|e| failed("fleet", e.to_string()))?;
    if o.replay_fed_steps > 0 {
        robots.push(RobotId::new("lab", "replay-1").expect("a valid id"));
    }
    let secrets = if o.secure {
        let dir = o.out.join("secrets");
        make_secrets(&o.configs, &dir, &robots)?;
        Some(dir)
    } else {
        None
    };
    let cmd = Cmdlines {
        configs: o.configs.clone(),
        endpoint: endpoint.clone(),
        signing: Some(signing),
        secrets: secrets.clone(),
    };
    let mut router = cmd.start(bins, "hri-router", "router", &cmd.router(), None, &logs)?;
    if !wait_for_port(&format!("127.0.0.1:{}", o.port), Duration::from_secs(20)) {
        return Err(failed("router", format!("does not listen on port {}; log:\n{}", o.port, router.log_tail(10))));
    }
    info!(endpoint, "router up");
    let mut replay = cmd.start(
        bins,
        "hri-replay",
        "replay",
        &cmd.replay(&o.out.join("replay"), o.frame_size),
        Some(REPLAY_USER),
        &logs,
    )?;
    let spec = LearnerSpec {
        out: o.out.join("learner"),
        episodes: o.episodes,
        episode_steps: o.episode_steps,
        frame_size: o.frame_size,
        minibuffer: o.minibuffer,
        replays: o.replays,
        config: o.learner_config.clone(),
        resume: false,
        extra: vec![],
    };
    let mut learner = cmd.start(bins, "hri-learner", "learner", &cmd.learner(&spec), Some(LEARNER_USER), &logs)?;
    let (_monitor, monitor_url) = match &o.monitor {
        // The page is for watching: a fleet whose monitor cannot start (its
        // port taken, say) runs on without it, and says so.
        Some(listen) => match start_monitor(bins, &cmd, listen, &logs) {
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

    let session = match &secrets {
        Some(dir) => monitor_client(&o.configs, &endpoint, dir)?,
        None => client(&o.configs, &endpoint)?,
    };
    let episodes: Arc<Mutex<Vec<EpisodeReport>>> = Arc::default();
    let refused_reports = Arc::new(AtomicU64::new(0));
    let seen = episodes.clone();
    let refused = refused_reports.clone();
    let _watch = session
        .declare_subscriber(LEARNER_EPISODE)
        .callback(move |sample| match EpisodeReport::from_bytes(&sample.payload().to_bytes()) {
            Err(e) => {
                refused.fetch_add(1, Ordering::Relaxed);
                warn!(error = %e, "refused a message on the learner's episode key");
            }
            Ok(e) => {
                let three = |x: Option<f32>| x.map_or("-".to_string(), |a| format!("{a:.3}"));
                println!(
                    "learner: published weights v{} after {} transitions (pnet accuracy {}, majority guess {}, mean reward {:.3}, {:.1} s; {} steps in replay)",
                    e.version,
                    e.transitions,
                    three(e.pnet_accuracy),
                    three(e.pnet_majority),
                    e.mean_reward,
                    e.seconds,
                    e.replay_steps
                );
                seen.lock().expect("episodes lock").push(e);
            }
        })
        .wait()
        .map_err(|e| failed("launcher", e.to_string()))?;

    let mut specs: Vec<ActorSpec> = o
        .sites
        .iter()
        .enumerate()
        .map(|(i, (site, scene))| ActorSpec {
            site: site.clone(),
            robot: "pepper-1".into(),
            env: ActorEnv::Sim { scene: scene.clone() },
            frame_size: o.frame_size,
            steps: 0,
            steps_per_second: o.steps_per_second,
            outbox: o.out.join("outbox").join(format!("{site}-pepper-1")),
            seed: 11 + i as u64,
        })
        .collect();
    if o.replay_fed_steps > 0 {
        // A recording of the simulated reception, played back as if live.
        let source = o.out.join("replay-fed-source");
        let record: Vec<String> = [
            "record",
            "--scene",
            "reception",
            "--frame-size",
            &o.frame_size.to_string(),
            "--steps",
            &o.replay_fed_steps.to_string(),
            "--seed",
            "99",
            "--out",
            &source.display().to_string(),
        ]
        .iter()
        .map(|a| a.to_string())
        .collect();
        let mut rec = cmd.start(bins, "hri-sim", "record-replay-fed", &record, None, &logs)?;
        if !rec.wait_timeout(Duration::from_secs(600))?.success() {
            return Err(failed("record-replay-fed", rec.log_tail(10)));
        }
        specs.push(ActorSpec {
            site: "lab".into(),
            robot: "replay-1".into(),
            env: ActorEnv::Playback { from: source },
            frame_size: o.frame_size,
            steps: 0,
            steps_per_second: o.steps_per_second,
            outbox: o.out.join("outbox").join("lab-replay-1"),
            seed: 7,
        });
    }
    let mut actors = Vec::new();
    for spec in &specs {
        let user = actor_user(&RobotId::new(&spec.site, &spec.robot).map_err(|e| failed("fleet", e.to_string()))?);
        let name = format!("actor-{}-{}", spec.site, spec.robot);
        actors.push(cmd.start(bins, "hri-actor", &name, &cmd.actor(spec), Some(&user), &logs)?);
    }
    info!(actors = actors.len(), "fleet running");
    let mut beside = match &o.beside {
        Some(b) => {
            while replay_stats(&session, "main").is_none_or(|st| st.robots.len() < specs.len()) {
                if started.elapsed() > o.timeout {
                    return Err(failed("fleet", "the robots' steps never all reached the replay service"));
                }
                std::thread::sleep(Duration::from_millis(200));
            }
            Some((cmd.start(bins, &b.bin, "beside", &b.args, None, &logs)?, b.timeout))
        }
        None => None,
    };

    let remaining = o.timeout.saturating_sub(started.elapsed());
    let status = learner.wait_timeout(remaining)?;
    if !status.success() {
        return Err(failed("learner", format!("exited with {status}; log:\n{}", learner.log_tail(15))));
    }
    let beside_stdout = match &mut beside {
        Some((p, timeout)) => {
            let status = p.wait_timeout(*timeout)?;
            if !status.success() {
                // Its error comes before any backtrace.
                let log = std::fs::read_to_string(&p.stderr).unwrap_or_default();
                let head: Vec<&str> = log.lines().take(12).collect();
                return Err(failed(&p.name, format!("exited with {status}; log:\n{}", head.join("\n"))));
            }
            Some(std::fs::read_to_string(&p.stdout).unwrap_or_default())
        }
        None => None,
    };
    for p in actors.iter_mut().chain([&mut replay, &mut router]) {
        if !p.running() {
            return Err(failed(&p.name, format!("stopped early; log:\n{}", p.log_tail(15))));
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
    let replay = replay_stats(&session, "main").ok_or_else(|| failed("replay", "does not answer stats"))?;
    let episodes = episodes.lock().expect("episodes lock").clone();
    router.terminate(Duration::from_secs(5));
    Ok(FleetReport {
        episodes,
        actors: lines,
        replay,
        refused_reports: refused_reports.load(Ordering::Relaxed),
        beside_stdout,
        monitor_url,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Starts a monitor serving on `listen` (without frames) and waits for the
/// address it prints.
pub fn start_monitor(
    bins: &Binaries,
    cmd: &Cmdlines,
    listen: &str,
    logs: &Path,
) -> Result<(Proc, String), ProcessError> {
    start_monitor_named(bins, cmd, "monitor", &cmd.monitor(listen, false), logs)
}

/// Starts a monitor process `name` with `args` ([`Cmdlines::monitor`]) and
/// waits for the address it prints.
pub fn start_monitor_named(
    bins: &Binaries,
    cmd: &Cmdlines,
    name: &str,
    args: &[String],
    logs: &Path,
) -> Result<(Proc, String), ProcessError> {
    let listen = args.iter().skip_while(|a| *a != "--listen").nth(1).cloned().unwrap_or_default();
    let mut p = cmd.start(bins, "hri-monitor", name, args, Some(MONITOR_USER), logs)?;
    let started = Instant::now();
    loop {
        let stdout = std::fs::read_to_string(&p.stdout).unwrap_or_default();
        if let Some(url) = hri_messages::fleet::monitor_address(&stdout) {
            return Ok((p, url));
        }
        if !p.running() || started.elapsed() > Duration::from_secs(30) {
            return Err(failed(name, format!("did not start serving on {listen}; log:\n{}", p.log_tail(10))));
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}
