//! The fleet's learner (docs/design.md §5), episodic mode: waits until the fleet has
//! put a configured number of new steps into the replay service, runs
//! Algorithm 1's learning phase on minibuffers sampled from it, then
//! checkpoints and publishes weights version N+1 (Qnet for the actors, Pnet
//! for inspection). The checkpoint's `qnet.safetensors` is the broadcast
//! payload, byte for byte. Restarting with `resume` continues from the newest
//! checkpoint, the version counter intact, and publishes it again at once.

use crate::checkpoint::{PNET_FILE, QNET_FILE};
use crate::config::TrainConfig;
use crate::offline::{save_progress, start_trainer};
use crate::replay_memory::{ReplayMemory, StepKey, Transition};
use crate::stats::EpisodeStats;
use crate::{LearnerError, Result};
use hri_broker::Endpoints;
use hri_common::fleet::keys::{alive_key, sample_key, stats_key, LEARNER_EPISODE, PNET, QNET, QNET_LATEST};
use hri_common::fleet::{
    EpisodeReport, ReplayStats, RobotId, SampleChunk, SampleRequest, WeightsMessage, WeightsSigner,
};
use hri_common::{Action, Events};
use rand::RngCore;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tracing::{info, info_span, warn};
use zenoh::qos::CongestionControl;
use zenoh::query::ConsolidationMode;
use zenoh::Wait;

/// When the learner runs a learning phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LiveMode {
    /// Algorithm 1 (docs/design.md §5): one learning phase per `episode_steps` new
    /// steps across the fleet; weights published after each.
    Episodic { episode_steps: u64 },
    /// Ape-X style: learning phases back to back, as long as the transitions
    /// replayed stay within `samples_per_insert` per step stored (Reverb's
    /// limit: a slow fleet is not over-fitted, a fast one not ignored);
    /// weights published every `publish_every` phases.
    Continuous { samples_per_insert: f64, publish_every: u64 },
}

#[derive(Debug, Clone)]
pub struct LiveRun {
    pub zenoh: hri_broker::ConfigSource,
    pub endpoints: Endpoints,
    pub shard: String,
    pub out: PathBuf,
    /// Learning phases to run (in all, counting resumed ones).
    pub episodes: u64,
    pub mode: LiveMode,
    pub config: TrainConfig,
    pub resume: bool,
    /// How long one replay-service query may take.
    pub query_timeout: Duration,
    pub backend: crate::backend::BackendChoice,
    /// Signs every weights message (attachment); None: unsigned.
    pub signer: Option<Arc<WeightsSigner>>,
}

fn zerr(e: impl std::fmt::Display) -> LearnerError {
    LearnerError::Zenoh(e.to_string())
}

/// The replay service, seen as the learning phase's replay memory.
pub struct RemoteReplay {
    session: zenoh::Session,
    shard: String,
    timeout: Duration,
    streams: Mutex<HashMap<RobotId, u32>>,
}

impl RemoteReplay {
    pub fn new(session: zenoh::Session, shard: &str, timeout: Duration) -> RemoteReplay {
        RemoteReplay { session, shard: shard.to_string(), timeout, streams: Mutex::new(HashMap::new()) }
    }

    /// The shard's stats, or None when it does not answer.
    pub fn stats(&self) -> Result<Option<ReplayStats>> {
        let replies = self.session.get(stats_key(&self.shard)).timeout(self.timeout).wait().map_err(zerr)?;
        while let Ok(reply) = replies.recv() {
            if let Ok(sample) = reply.result() {
                return Ok(Some(ReplayStats::from_bytes(&sample.payload().to_bytes())?));
            }
        }
        Ok(None)
    }

    fn stream(&self, robot: &RobotId) -> u32 {
        let mut s = self.streams.lock().expect("streams lock");
        let n = s.len() as u32;
        *s.entry(robot.clone()).or_insert(n)
    }
}

impl ReplayMemory for RemoteReplay {
    fn sampleable(&self) -> usize {
        self.stats().ok().flatten().map_or(0, |s| s.sampleable as usize)
    }

    fn sample_minibuffer(&self, n: usize, rng: &mut dyn RngCore) -> Result<Vec<Transition>> {
        let request = SampleRequest { count: n.clamp(1, u32::MAX as usize) as u32, seed: rng.next_u64() };
        // A reply can be lost on the way without an error anywhere (seen
        // over TLS with several robots streaming: the query ends with chunks
        // missing); the request is asked again, a few times.
        let mut attempt = 1;
        let chunks = loop {
            match self.ask_minibuffer(&request) {
                Err(LearnerError::Replay(reason)) if reason.starts_with("incomplete") && attempt < SAMPLE_ATTEMPTS => {
                    warn!(attempt, reason, "asking the replay service again");
                    std::thread::sleep(Duration::from_secs(attempt as u64));
                    attempt += 1;
                }
                other => break other?,
            }
        };
        let mut out = Vec::with_capacity(n);
        for t in chunks.into_iter().flat_map(|c| c.transitions) {
            let key = StepKey { stream: self.stream(&t.robot), episode: t.episode, index: t.step };
            out.push(Transition {
                key,
                state: Arc::new(t.state.into_state()),
                action: Action::from_index(t.action as usize).unwrap_or(Action::Wait),
                events: Events::from_array(t.events),
                terminal: t.terminal,
                next_state: t.next_state.map(|f| Arc::new(f.into_state())),
            });
        }
        Ok(out)
    }
}

/// Times a minibuffer is asked for before the learning phase fails.
const SAMPLE_ATTEMPTS: u32 = 5;

impl RemoteReplay {
    /// One query for a minibuffer: its chunks in order, or why not.
    fn ask_minibuffer(&self, request: &SampleRequest) -> Result<Vec<SampleChunk>> {
        let replies = self
            .session
            .get(sample_key(&self.shard))
            .payload(request.to_bytes())
            // Every chunk answers under the same key: keep them all.
            .consolidation(ConsolidationMode::None)
            .timeout(self.timeout)
            .wait()
            .map_err(zerr)?;
        let mut chunks: Vec<Option<SampleChunk>> = Vec::new();
        while let Ok(reply) = replies.recv() {
            match reply.result() {
                Ok(sample) => {
                    let chunk = SampleChunk::from_bytes(&sample.payload().to_bytes())?;
                    if chunks.is_empty() {
                        chunks = vec![None; chunk.of as usize];
                    }
                    if chunk.of as usize != chunks.len() {
                        return Err(LearnerError::Replay("sample chunks disagree on their count".into()));
                    }
                    let i = chunk.index as usize;
                    chunks[i] = Some(chunk);
                }
                Err(e) => {
                    return Err(LearnerError::Replay(format!(
                        "the replay service refused the sample: {}",
                        e.payload().try_to_string().unwrap_or_default()
                    )))
                }
            }
        }
        let missing = chunks.iter().filter(|c| c.is_none()).count();
        if chunks.is_empty() || missing > 0 {
            return Err(LearnerError::Replay(format!(
                "incomplete minibuffer from shard {}: {missing} of {} chunks missing (timeout {} s)",
                self.shard,
                chunks.len(),
                self.timeout.as_secs()
            )));
        }
        Ok(chunks.into_iter().flatten().collect())
    }
}

#[derive(Debug, Clone)]
pub struct LiveOutcome {
    pub history: Vec<EpisodeStats>,
    pub resumed_from: Option<u64>,
    pub checkpoint: Option<PathBuf>,
}

/// A weights message and its signature attachment, if signed.
#[derive(Clone)]
struct Signed {
    bytes: Vec<u8>,
    signature: Option<Vec<u8>>,
}

/// The newest Qnet, answered to `hri/v1/model/qnet/latest`.
type Latest = Arc<Mutex<Option<Signed>>>;

fn weights_message(
    dir: &Path,
    file: &str,
    net: &str,
    version: u64,
    frame_size: usize,
    fleet_steps: u64,
) -> Result<Vec<u8>> {
    let path = dir.join(file);
    let safetensors = std::fs::read(&path).map_err(|source| LearnerError::Io { path, source })?;
    Ok(WeightsMessage { net: net.into(), version, frame_size: frame_size as u32, fleet_steps, safetensors }.to_bytes())
}

fn publish(session: &zenoh::Session, key: &str, bytes: Vec<u8>) -> Result<()> {
    session.put(key, bytes).congestion_control(CongestionControl::Block).wait().map_err(zerr)
}

fn sign(signer: &Option<Arc<WeightsSigner>>, bytes: Vec<u8>) -> Signed {
    let signature = signer.as_ref().map(|s| s.sign(&bytes));
    Signed { bytes, signature }
}

fn publish_signed(session: &zenoh::Session, key: &str, m: Signed) -> Result<()> {
    let put = session.put(key, m.bytes).congestion_control(CongestionControl::Block);
    match m.signature {
        Some(sig) => put.attachment(sig).wait(),
        None => put.wait(),
    }
    .map_err(zerr)
}

/// Runs the learner until `run.episodes` learning phases are done.
pub fn train_live(run: &LiveRun) -> Result<LiveOutcome> {
    let span = info_span!("learner", shard = %run.shard);
    let _enter = span.enter();
    let config = hri_broker::load_config(&run.zenoh, &run.endpoints)?;
    let session = zenoh::open(config).wait().map_err(zerr)?;
    let _alive = session.liveliness().declare_token(alive_key("learner", &run.shard)).wait().map_err(zerr)?;
    let latest: Latest = Arc::new(Mutex::new(None));
    let _latest_q = answer_latest(&session, latest.clone())?;
    let replay = RemoteReplay::new(session.clone(), &run.shard, run.query_timeout);
    let (mut trainer, mut history, resumed_from) = start_trainer(&run.out, &run.config, run.resume, &run.backend)?;
    let publisher =
        Publisher { session: &session, latest: &latest, signer: &run.signer, frame_size: run.config.frame_size };
    let mut checkpoint = None;
    if let (Some(done), Some(dir)) = (resumed_from, crate::checkpoint::latest_dir(&run.out)?) {
        publisher.qnet(&dir, done, 0)?;
        info!(version = done, "published the resumed weights");
    }
    let mut last_total = match replay.stats()? {
        Some(s) if resumed_from.is_some() => s.total_stored(),
        _ => 0,
    };
    let mut replayed: u64 = history.iter().map(|h| h.transitions).sum();
    while trainer.progress().episodes_done < run.episodes {
        let stats = wait_for_fleet(run, &replay, last_total, replayed)?;
        let fleet_steps = stats.total_stored();
        last_total = fleet_steps;
        let episode = trainer.learning_phase(&replay)?;
        replayed += episode.transitions;
        history.push(episode.clone());
        let dir = save_progress(&run.out, &trainer, &run.config, &history)?;
        let version = trainer.progress().episodes_done;
        checkpoint = Some(dir.clone());
        if !publishes_after(run, version) {
            continue;
        }
        publisher.qnet(&dir, version, fleet_steps)?;
        publisher.pnet(&dir, version, fleet_steps)?;
        let report = episode_report(&episode, version, fleet_steps, version >= run.episodes);
        publish(&session, LEARNER_EPISODE, report.to_bytes())?;
        info!(version, fleet_steps, checkpoint = %dir.display(), "published weights");
    }
    // Stay a moment so the last broadcast and `latest` queries are served.
    std::thread::sleep(Duration::from_millis(500));
    let _ = session.close().wait();
    Ok(LiveOutcome { history, resumed_from, checkpoint })
}

/// Answers `hri/v1/model/qnet/latest` with the newest Qnet in `latest`, as
/// long as the returned queryable lives.
fn answer_latest(session: &zenoh::Session, latest: Latest) -> Result<zenoh::query::Queryable<()>> {
    session
        .declare_queryable(QNET_LATEST)
        .callback(move |query| {
            if let Some(m) = latest.lock().expect("latest lock").clone() {
                let reply = query.reply(QNET_LATEST, m.bytes);
                let _ = match m.signature {
                    Some(sig) => reply.attachment(sig).wait(),
                    None => reply.wait(),
                };
            }
        })
        .wait()
        .map_err(zerr)
}

/// Publishes the weights of a checkpoint, signed, and keeps the newest Qnet
/// for `latest` queries.
struct Publisher<'a> {
    session: &'a zenoh::Session,
    latest: &'a Latest,
    signer: &'a Option<Arc<WeightsSigner>>,
    frame_size: usize,
}

impl Publisher<'_> {
    /// The weights message of `net` from the checkpoint `dir`'s `file`, signed.
    fn signed(&self, dir: &Path, file: &str, net: &str, version: u64, fleet_steps: u64) -> Result<Signed> {
        Ok(sign(self.signer, weights_message(dir, file, net, version, self.frame_size, fleet_steps)?))
    }

    /// Publishes the checkpoint's Qnet as `version`, the newest for `latest` queries too.
    fn qnet(&self, dir: &Path, version: u64, fleet_steps: u64) -> Result<()> {
        let qnet = self.signed(dir, QNET_FILE, "qnet", version, fleet_steps)?;
        *self.latest.lock().expect("latest lock") = Some(qnet.clone());
        publish_signed(self.session, QNET, qnet)
    }

    /// Publishes the checkpoint's Pnet as `version`.
    fn pnet(&self, dir: &Path, version: u64, fleet_steps: u64) -> Result<()> {
        publish_signed(self.session, PNET, self.signed(dir, PNET_FILE, "pnet", version, fleet_steps)?)
    }
}

/// Waits until the mode allows the next learning phase and the replay
/// service holds a minibatch; returns its stats then. `last_total` is the
/// fleet's steps at the last phase, `replayed` the transitions replayed so far.
fn wait_for_fleet(run: &LiveRun, replay: &RemoteReplay, last_total: u64, replayed: u64) -> Result<ReplayStats> {
    let waited = Instant::now();
    let mut last_line = Instant::now() - Duration::from_secs(60);
    loop {
        if let Some(s) = replay.stats()? {
            let enough = s.sampleable >= run.config.minibatch_size as u64;
            let (ready, why) = readiness(run, &s, last_total, replayed);
            if ready && enough {
                return Ok(s);
            }
            if last_line.elapsed() >= Duration::from_secs(5) {
                info!(
                    progress = why,
                    robots = s.robots.len(),
                    waited_s = waited.elapsed().as_secs(),
                    "waiting for the fleet's steps"
                );
                last_line = Instant::now();
            }
        } else if last_line.elapsed() >= Duration::from_secs(5) {
            warn!(shard = %run.shard, "the replay service does not answer");
            last_line = Instant::now();
        }
        std::thread::sleep(Duration::from_millis(500));
    }
}

/// Whether the mode allows the next learning phase with the replay service
/// at `s`, and the progress towards it in words.
fn readiness(run: &LiveRun, s: &ReplayStats, last_total: u64, replayed: u64) -> (bool, String) {
    let total = s.total_stored();
    match run.mode {
        LiveMode::Episodic { episode_steps } => {
            let new = total.saturating_sub(last_total);
            (new >= episode_steps, format!("{new} of {episode_steps} new steps"))
        }
        LiveMode::Continuous { samples_per_insert, .. } => {
            let planned = run.config.replays_per_episode as u64 * (run.config.minibuffer_size as u64).min(s.sampleable);
            let allowed = (samples_per_insert * total as f64) as u64;
            (
                replayed + planned <= allowed,
                format!("{} replayed + {planned} planned, {allowed} allowed by {total} steps", replayed),
            )
        }
    }
}

/// Whether the weights are published after the learning phase that made `version`.
fn publishes_after(run: &LiveRun, version: u64) -> bool {
    match run.mode {
        LiveMode::Episodic { .. } => true,
        LiveMode::Continuous { publish_every, .. } => {
            version.is_multiple_of(publish_every.max(1)) || version >= run.episodes
        }
    }
}

/// The report of the learning phase `episode` that made `version`, with the
/// fleet's steps stored before it; `last` says it is the run's last phase.
fn episode_report(episode: &EpisodeStats, version: u64, fleet_steps: u64, last: bool) -> EpisodeReport {
    EpisodeReport {
        version,
        transitions: episode.transitions,
        pnet_loss: episode.pnet_loss,
        pnet_accuracy: episode.pnet_accuracy_all,
        pnet_majority: episode.pnet_majority_all,
        mean_reward: episode.mean_reward,
        greedy_shares: episode.greedy_action_counts.map(|counts| {
            let n = counts.iter().sum::<u64>().max(1) as f32;
            counts.map(|c| c as f32 / n)
        }),
        mean_abs_td_error: episode.mean_abs_td_error,
        mean_max_q: episode.mean_max_q,
        seconds: episode.seconds as f32,
        replay_steps: fleet_steps,
        last,
    }
}
