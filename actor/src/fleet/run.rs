//! One robot's actor in the fleet: acts in its environment with the newest
//! shared weights (epsilon-greedy, local inference), writes every step to
//! the outbox, and lets the uplink and the weights follower talk to the
//! network in their own tasks.

use super::epsilon::{EpsilonSchedule, EpsilonScope};
use super::follower::{follow_weights, NewWeights, WeightsTrust};
use super::outbox::Outbox;
use super::status::{run_status, StatusBoard};
use super::uplink::run_uplink;
use hri_common::fleet::{ActorSummary, ChoiceInfo, RobotId, StepMessage};
use hri_common::model::ModelError;
use hri_common::State;
use hri_sim::env::Environment;
use hri_sim::policy::{Choice, Policy, QnetPolicy, RandomPolicy};
use hri_sim::record::{run_policy, RecordError, RecordSummary};
use std::future::Future;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tokio::sync::watch;
use tracing::{debug, info, info_span, warn, Instrument};

pub struct ActorRun {
    pub robot: RobotId,
    pub env: Box<dyn Environment + Send>,
    /// Steps to take; 0 = until shut down.
    pub steps: usize,
    pub outbox_dir: PathBuf,
    pub schedule: EpsilonSchedule,
    pub scope: EpsilonScope,
    /// Pace of acting; 0 = as fast as the environment and the net allow.
    pub steps_per_second: f64,
    pub seed: u64,
    /// After the last step, how long to wait for the outbox to drain.
    pub drain_timeout: Duration,
    /// How often to log the readout.
    pub readout_every: Duration,
    /// Whose weights this robot takes, and how far a version may jump.
    pub trust: WeightsTrust,
}

/// Epsilon-greedy over the newest weights, random until the first arrive.
struct FleetPolicy {
    incoming: Receiver<NewWeights>,
    qnet: Option<QnetPolicy>,
    random: RandomPolicy,
    schedule: EpsilonSchedule,
    scope: EpsilonScope,
    seed: u64,
    steps: u64,
    /// Fleet steps at the newest weights, and this robot's steps then.
    fleet_base: (u64, u64),
    versions: Vec<u64>,
}

impl FleetPolicy {
    fn take_new_weights(&mut self) {
        loop {
            match self.incoming.try_recv() {
                Ok(w) => {
                    if self.qnet.as_ref().is_some_and(|p| p.version() >= w.version) {
                        continue;
                    }
                    self.fleet_base = (w.fleet_steps, self.steps);
                    self.versions.push(w.version);
                    // The moment a version starts acting (the broadcast benchmark reads it).
                    info!(version = w.version, "acting with new weights");
                    match &mut self.qnet {
                        Some(p) => p.swap(w.qnet, w.version),
                        None => self.qnet = Some(QnetPolicy::new(w.qnet, w.version, 1.0, self.seed)),
                    }
                }
                Err(TryRecvError::Empty | TryRecvError::Disconnected) => return,
            }
        }
    }

    fn epsilon(&self) -> f64 {
        let count = match self.scope {
            EpsilonScope::Robot => self.steps,
            EpsilonScope::Fleet => self.fleet_base.0 + (self.steps - self.fleet_base.1),
        };
        self.schedule.at(count)
    }
}

impl Policy for FleetPolicy {
    fn choose(&mut self, state: &State) -> Result<Choice, ModelError> {
        // New weights are swapped in between steps, never during one.
        self.take_new_weights();
        let epsilon = self.epsilon();
        self.steps += 1;
        match &mut self.qnet {
            Some(p) => {
                p.set_epsilon(epsilon);
                p.choose(state)
            }
            None => self.random.choose(state),
        }
    }

    fn version(&self) -> u64 {
        self.qnet.as_ref().map_or(0, |p| p.version())
    }
}

fn now_ms() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_millis() as u64)
}

/// Runs the actor until it has taken its steps (and drained) or `shutdown` resolves.
pub async fn run_actor(
    session: zenoh::Session,
    run: ActorRun,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> Result<ActorSummary, String> {
    let span = info_span!("actor", site = %run.robot.site, robot = %run.robot.robot);
    act(session, run, shutdown).instrument(span).await
}

async fn act(
    session: zenoh::Session,
    run: ActorRun,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> Result<ActorSummary, String> {
    let ActorRun {
        robot,
        env,
        steps,
        outbox_dir,
        schedule,
        scope,
        steps_per_second,
        seed,
        drain_timeout,
        readout_every,
        trust,
    } = run;
    match &trust.key {
        Some(key) => info!(key = key.id_hex(), "weights are taken only when signed by the learner's key"),
        None => warn!("no learner key configured: weights are taken unsigned (pass --weights-key)"),
    }
    let outbox = Arc::new(Mutex::new(Outbox::open(&outbox_dir).map_err(|e| e.to_string())?));
    {
        let o = outbox.lock().expect("outbox lock");
        info!(outbox = o.id(), pending = o.depth(), next_seq = o.next_seq(), "outbox open");
    }
    let _alive = session.liveliness().declare_token(robot.alive_key()).await.map_err(|e| e.to_string())?;
    let (weights_tx, weights_rx) = std::sync::mpsc::channel();
    let network = NetworkTasks::start(&session, &robot, &outbox, trust, env.frame_size(), weights_tx);
    let stopping = Arc::new(AtomicBool::new(false));
    let flag = stopping.clone();
    let shutdown_watch = tokio::spawn(async move {
        shutdown.await;
        flag.store(true, Ordering::SeqCst);
    });
    let policy = FleetPolicy {
        incoming: weights_rx,
        qnet: None,
        random: RandomPolicy::new(seed),
        schedule,
        scope,
        seed,
        steps: 0,
        fleet_base: (0, 0),
        versions: Vec::new(),
    };
    let sink = StepSink {
        // Episodes continue the outbox's numbering: a restart never reuses (episode, step).
        episode_base: outbox.lock().expect("outbox lock").episodes(),
        outbox: outbox.clone(),
        robot: robot.clone(),
        board: network.board.clone(),
        stopping,
        steps_per_second,
        readout_every,
        started: Instant::now(),
        last_readout: (Instant::now(), 0),
        taken: 0,
    };
    let span = tracing::Span::current();
    let acting = tokio::task::spawn_blocking(move || {
        let _span = span.enter();
        act_until_done(env, policy, sink, steps)
    });
    let acted = acting.await.map_err(|e| e.to_string())?;
    let summary = acted.result.as_ref().map_err(|e| e.to_string())?;
    if summary.stopped {
        info!(steps = summary.steps, "stopped by a signal");
    }
    let refused = network.refused.clone();
    let resends = network.drain_and_stop(drain_timeout).await?;
    shutdown_watch.abort();
    let o = outbox.lock().expect("outbox lock");
    Ok(actor_summary(&robot, summary, &acted, &o, resends, refused.load(Ordering::Relaxed)))
}

/// The actor's tasks on the network: the weights follower, the uplink that
/// sends the outbox, and the status put for monitors.
struct NetworkTasks {
    follower: tokio::task::JoinHandle<()>,
    uplink: tokio::task::JoinHandle<Result<u64, String>>,
    stop_uplink: watch::Sender<bool>,
    status: tokio::task::JoinHandle<()>,
    stop_status: watch::Sender<bool>,
    board: Arc<Mutex<StatusBoard>>,
    /// Messages refused by the follower and the uplink, for the summary.
    refused: Arc<AtomicU64>,
}

impl NetworkTasks {
    fn start(
        session: &zenoh::Session,
        robot: &RobotId,
        outbox: &Arc<Mutex<Outbox>>,
        trust: WeightsTrust,
        frame_size: usize,
        weights: std::sync::mpsc::Sender<NewWeights>,
    ) -> NetworkTasks {
        let refused = Arc::new(AtomicU64::new(0));
        let follower = tokio::spawn(follow_weights(session.clone(), trust, frame_size, weights, refused.clone()));
        let (stop_uplink, stop_rx) = watch::channel(false);
        let uplink = tokio::spawn(run_uplink(session.clone(), robot.clone(), outbox.clone(), stop_rx, refused.clone()));
        // The status goes on while the outbox drains, and says its last depth.
        let board = Arc::new(Mutex::new(StatusBoard::default()));
        let (stop_status, status_rx) = watch::channel(false);
        let status = tokio::spawn(run_status(session.clone(), robot.clone(), board.clone(), outbox.clone(), status_rx));
        NetworkTasks { follower, uplink, stop_uplink, status, stop_status, board, refused }
    }

    /// Lets the uplink drain the outbox (at most `timeout`), then stops the
    /// tasks; the uplink's count of steps sent again.
    async fn drain_and_stop(self, timeout: Duration) -> Result<u64, String> {
        let _ = self.stop_uplink.send(true);
        let resends = match tokio::time::timeout(timeout, self.uplink).await {
            Ok(Ok(Ok(n))) => n,
            Ok(Ok(Err(e))) => return Err(format!("uplink failed: {e}")),
            Ok(Err(e)) => return Err(format!("uplink task failed: {e}")),
            Err(_) => {
                warn!(
                    timeout_s = timeout.as_secs(),
                    "the outbox did not drain in time; its steps stay on disk for the next start"
                );
                0
            }
        };
        self.follower.abort();
        let _ = self.stop_status.send(true);
        let _ = tokio::time::timeout(Duration::from_secs(2), self.status).await;
        Ok(resends)
    }
}

/// What the acting loop does with each step: numbers its episode on from the
/// outbox's, writes it to the outbox, updates the status, logs a readout now
/// and then, and keeps the pace.
struct StepSink {
    outbox: Arc<Mutex<Outbox>>,
    robot: RobotId,
    board: Arc<Mutex<StatusBoard>>,
    stopping: Arc<AtomicBool>,
    episode_base: u32,
    steps_per_second: f64,
    readout_every: Duration,
    started: Instant,
    /// When the last readout was, and the steps taken then.
    last_readout: (Instant, usize),
    taken: usize,
}

impl StepSink {
    fn record(&mut self, mut step: hri_common::Step, choice: Choice) -> Result<(), RecordError> {
        if self.stopping.load(Ordering::SeqCst) {
            return Err(RecordError::Stopped);
        }
        step.episode += self.episode_base;
        let span = tracing::debug_span!("step", episode = step.episode, index = step.index, version = choice.version);
        let _e = span.enter();
        let info = ChoiceInfo { greedy: choice.greedy, epsilon: choice.epsilon as f32, policy_version: choice.version };
        let mut o = self.outbox.lock().expect("outbox lock");
        if step.index == 0 {
            o.start_episode(step.episode).map_err(|e| RecordError::Sink(e.to_string()))?;
        }
        let outbox_id = o.id();
        let robot = &self.robot;
        let seq = o
            .push(|seq| StepMessage::new(robot.clone(), outbox_id, seq, &step, info, now_ms()).to_bytes())
            .map_err(|e| RecordError::Sink(e.to_string()))?;
        let depth = o.depth();
        drop(o);
        self.board.lock().expect("status lock").step(step.action, step.events, choice.version, choice.epsilon);
        debug!(seq, action = %step.action, greedy = choice.greedy, "step");
        self.taken += 1;
        self.readout(depth, &choice);
        self.keep_pace();
        Ok(())
    }

    /// Logs steps per second, outbox depth, version and epsilon every `readout_every`.
    fn readout(&mut self, depth: usize, choice: &Choice) {
        let (at, taken_then) = self.last_readout;
        if at.elapsed() < self.readout_every {
            return;
        }
        let rate = (self.taken - taken_then) as f64 / at.elapsed().as_secs_f64();
        info!(
            steps = self.taken,
            steps_per_s = format!("{rate:.1}"),
            outbox = depth,
            version = choice.version,
            epsilon = format!("{:.3}", choice.epsilon),
            "readout"
        );
        self.last_readout = (Instant::now(), self.taken);
    }

    /// Sleeps until the next step is due at `steps_per_second` (0: never).
    fn keep_pace(&self) {
        if self.steps_per_second > 0.0 {
            let due = self.started + Duration::from_secs_f64(self.taken as f64 / self.steps_per_second);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
    }
}

/// What the acting loop ended with.
struct Acted {
    result: Result<RecordSummary, RecordError>,
    versions: Vec<u64>,
    final_version: u64,
    seconds: f64,
    robot_io: Option<hri_common::fleet::RobotIoCounts>,
}

/// Acts for `steps` steps (0: until stopped), each into `sink`.
fn act_until_done(
    mut env: Box<dyn Environment + Send>,
    mut policy: FleetPolicy,
    mut sink: StepSink,
    steps: usize,
) -> Acted {
    let limit = if steps == 0 { usize::MAX } else { steps };
    let result = run_policy(env.as_mut(), &mut policy, limit, &mut |step, choice| sink.record(step, choice));
    Acted {
        result,
        final_version: policy.version(),
        versions: policy.versions,
        seconds: sink.started.elapsed().as_secs_f64(),
        robot_io: env.robot_io(),
    }
}

/// The summary line's content, from what was acted and what the outbox holds.
fn actor_summary(
    robot: &RobotId,
    summary: &RecordSummary,
    acted: &Acted,
    o: &Outbox,
    resends: u64,
    refused: u64,
) -> ActorSummary {
    let taken = o.next_seq() as usize;
    ActorSummary {
        site: robot.site.clone(),
        robot: robot.robot.clone(),
        steps: summary.steps,
        episodes: summary.episodes,
        actions: summary.actions,
        events: summary.events,
        versions: acted.versions.clone(),
        final_version: acted.final_version,
        steps_per_second: if acted.seconds > 0.0 { summary.steps as f64 / acted.seconds } else { 0.0 },
        outbox_depth: o.depth(),
        acknowledged: o.acked().min(taken as u64),
        resends,
        outbox: o.id(),
        next_seq: o.next_seq(),
        digest: o.chain().map(|c| c.hex()),
        refused,
        robot_io: acted.robot_io.clone(),
    }
}
