//! The learning phase of Algorithm 1 (lines 13-23), written once over any
//! [`LearnerBackend`] and any [`ReplayMemory`].
//!
//! Per episode: n replays; each samples a minibuffer B of |B| transitions from
//! M (uniform, without replacement) and walks it in a shuffled order in
//! minibatches of |m|, so no transition repeats within a minibuffer. Per
//! minibatch: one SGD step of Pnet on BCE; rewards from the *updated* Pnet (or
//! the direct reward); for each Qnet stream, Bellman targets from the target
//! net and one RMSprop step. After every C episodes the target nets are synced.
//! The target nets are frozen within a phase, so each transition's target value
//! is computed once, when its minibuffer is drawn ([`crate::target_cache`]).
//! Each phase's time is kept part by part ([`Trainer::last_profile`]).
//!
//! A model that differs from another only in its reward table trains the same
//! Pnet; [`Trainer::learning_phase_recording`] keeps what Pnet did and
//! [`Trainer::learning_phase_replaying`] takes it instead of training Pnet
//! again ([`crate::pnet_tape`] says why that is exact and what is checked).
//!
//! Randomness: episode e's sampling uses a ChaCha stream seeded by (seed, e),
//! so a run resumed from a checkpoint at an episode boundary draws exactly what
//! the uninterrupted run would have drawn.

use crate::backend::LearnerBackend;
use crate::bellman::bellman_targets;
use crate::config::TrainConfig;
use crate::error::{LearnerError, Result};
use crate::pnet_tape::{fingerprint, outcomes_digest, pnet_settings, PnetTape, TapedMinibatch};
use crate::profile::EpisodeProfile;
use crate::replay_memory::{ReplayMemory, Transition};
use crate::stats::{EpisodeStats, StatsAccumulator};
use crate::target_cache::TargetCache;
use hri_common::model::{Stream, TensorMap};
use hri_common::reward::{direct_reward, RewardMode};
use hri_common::NUM_EVENTS;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::borrow::Cow;
use std::collections::VecDeque;
use std::time::Instant;
use tracing::{debug, info, info_span};

/// Where training stands: what a checkpoint must restore besides the tensors.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct TrainerProgress {
    pub episodes_done: u64,
    pub minibatches_done: u64,
    pub transitions_done: u64,
}

pub struct Trainer<B: LearnerBackend> {
    backend: B,
    config: TrainConfig,
    progress: TrainerProgress,
    /// Where the last learning phase's time went.
    profile: EpisodeProfile,
    /// Evaluate the target nets on every minibatch's next states, as the
    /// plain loop does, instead of once per transition and phase: the same
    /// values to f32 rounding, for measuring the saving ([`Trainer::use_plain_targets`]).
    plain_targets: bool,
}

/// The shuffled walk through a minibuffer of `len` transitions: chunks of
/// `batch` positions, each position exactly once (the last chunk may be shorter).
pub fn minibatch_plan(len: usize, batch: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..len).collect();
    order.shuffle(rng);
    order.chunks(batch.max(1)).map(|c| c.to_vec()).collect()
}

/// The RNG of one episode's learning phase.
fn episode_rng(seed: u64, episode: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(episode);
    rng
}

impl<B: LearnerBackend> Trainer<B> {
    pub fn new(backend: B, config: TrainConfig) -> Result<Trainer<B>> {
        config.validate()?;
        Ok(Trainer {
            backend,
            config,
            progress: TrainerProgress::default(),
            profile: EpisodeProfile::default(),
            plain_targets: false,
        })
    }

    /// A trainer that continues from `progress` (restored with the backend's state).
    pub fn resume(backend: B, config: TrainConfig, progress: TrainerProgress) -> Result<Trainer<B>> {
        config.validate()?;
        Ok(Trainer { backend, config, progress, profile: EpisodeProfile::default(), plain_targets: false })
    }

    pub fn backend(&self) -> &B {
        &self.backend
    }

    pub fn config(&self) -> &TrainConfig {
        &self.config
    }

    pub fn progress(&self) -> TrainerProgress {
        self.progress
    }

    /// With `plain`, later phases evaluate the target nets on each minibatch's
    /// next states as the plain loop does (the benchmarks' "before"); by
    /// default each transition's value is computed once a phase.
    pub fn use_plain_targets(&mut self, plain: bool) {
        self.plain_targets = plain;
    }

    /// Where the last learning phase's time went (all zero before the first).
    pub fn last_profile(&self) -> &EpisodeProfile {
        &self.profile
    }

    /// Runs one episode's learning phase on `memory` and returns its statistics.
    pub fn learning_phase<R: ReplayMemory + ?Sized>(&mut self, memory: &R) -> Result<EpisodeStats> {
        Ok(self.phase(memory, PnetSource::Own { record: false })?.0)
    }

    /// [`Trainer::learning_phase`], also returning the episode's [`PnetTape`]
    /// for models that differ from this one only in the reward table.
    pub fn learning_phase_recording<R: ReplayMemory + ?Sized>(
        &mut self,
        memory: &R,
    ) -> Result<(EpisodeStats, PnetTape)> {
        if pnet_settings(&self.config).is_none() {
            return Err(LearnerError::Config("a model with the direct reward trains no Pnet to record".into()));
        }
        let (stats, tape) = self.phase(memory, PnetSource::Own { record: true })?;
        Ok((stats, tape.expect("a recording phase returns its tape")))
    }

    /// The learning phase with Pnet's outputs taken from `tape` instead of
    /// computed; Pnet's weights end as `pnet_after` (the recorder's after the
    /// episode). Refused, before anything is stepped, unless the tape is this
    /// very episode's Pnet training ([`PnetTape::applies_to`], [`PnetTape::check_plan`]).
    /// `source` names the recorder in the statistics.
    pub fn learning_phase_replaying<R: ReplayMemory + ?Sized>(
        &mut self,
        memory: &R,
        tape: &PnetTape,
        pnet_after: &TensorMap,
        source: &str,
    ) -> Result<EpisodeStats> {
        let episode = self.progress.episodes_done + 1;
        let now = fingerprint(&self.backend.export_state()?.pnet);
        tape.applies_to(&self.config, &self.backend.numerics(), episode, now)
            .map_err(|why| LearnerError::TapeRefused(format!("{source}'s tape does not apply: {why}")))?;
        if fingerprint(pnet_after) != tape.pnet_after {
            return Err(LearnerError::TapeRefused(format!(
                "the Pnet weights given with {source}'s tape are not the ones it ended with"
            )));
        }
        let (mut stats, _) = self.phase(memory, PnetSource::Tape(tape))?;
        let mut state = self.backend.export_state()?;
        state.pnet = pnet_after.clone();
        self.backend.import_state(&state, source)?;
        stats.pnet_tape = Some(source.to_string());
        Ok(stats)
    }

    fn phase<R: ReplayMemory + ?Sized>(
        &mut self,
        memory: &R,
        source: PnetSource<'_>,
    ) -> Result<(EpisodeStats, Option<PnetTape>)> {
        let episode = self.progress.episodes_done + 1;
        let taped = matches!(source, PnetSource::Tape(_));
        let span = info_span!("learning_phase", episode, backend = self.backend.name(), pnet_taped = taped);
        let _enter = span.enter();
        let started = Instant::now();
        let mut profile = EpisodeProfile::default();
        let mut rng = episode_rng(self.config.seed, episode);
        let replays_n = self.config.replays_per_episode;
        // Replaying a tape, every minibuffer is drawn first (the same draws in
        // the same order) so the tape is checked against the whole episode
        // before anything is stepped. Otherwise each is drawn before its
        // replay: a remote replay's minibuffer holds its own copies of the
        // frames (2.5 GB at the paper's size), and a live fleet adds steps
        // between replays.
        let (mut drawn, tape_entries) = match source {
            PnetSource::Tape(tape) => {
                let drawn = draw_checked_against(tape, memory, &self.config, &mut rng, &mut profile)?;
                (drawn, Some(tape.minibatches.iter()))
            }
            PnetSource::Own { .. } => (VecDeque::new(), None),
        };
        let recording = self.new_recording(&source, episode)?;
        let mut state = PhaseState {
            acc: StatsAccumulator::default(),
            targets: TargetCache::new(),
            profile,
            recording,
            tape_entries,
        };
        for replay in 1..=replays_n {
            let (buffer, plan) = match drawn.pop_front() {
                Some(ready) => ready,
                None => draw_minibuffer(memory, &self.config, &mut rng, &mut state.profile)?,
            };
            self.replay_minibuffer(&buffer, &plan, &mut state)?;
            info!(
                replay,
                of = replays_n,
                minibuffer = buffer.len(),
                elapsed_s = format!("{:.1}", started.elapsed().as_secs_f64()),
                "replay done"
            );
        }
        self.finish_phase(episode, started, state)
    }

    /// The tape a recording phase keeps, begun with Pnet's weights now (None
    /// unless `source` asks to record).
    fn new_recording(&self, source: &PnetSource<'_>, episode: u64) -> Result<Option<PnetTape>> {
        Ok(match source {
            PnetSource::Own { record: true } => Some(PnetTape::new(
                &self.backend.numerics(),
                pnet_settings(&self.config).expect("checked by learning_phase_recording"),
                episode,
                fingerprint(&self.backend.export_state()?.pnet),
            )),
            _ => None,
        })
    }

    /// One replay of Algorithm 1 (lines 16-22): the minibuffer's target values,
    /// then one update per minibatch of `plan`.
    fn replay_minibuffer(
        &mut self,
        buffer: &[Transition],
        plan: &[Vec<usize>],
        state: &mut PhaseState<'_>,
    ) -> Result<()> {
        if !self.plain_targets {
            let all: Vec<&Transition> = buffer.iter().collect();
            state.profile.time(|p| &mut p.targets_s, || state.targets.fill(&self.backend, &all))?;
        }
        for chunk in plan {
            let batch: Vec<&Transition> = chunk.iter().map(|&i| &buffer[i]).collect();
            if self.plain_targets {
                state.targets.forget();
                state.profile.time(|p| &mut p.targets_s, || state.targets.fill(&self.backend, &batch))?;
            }
            let taped = state.tape_entries.as_mut().map(|t| t.next().expect("checked by check_plan"));
            let work = Minibatch { batch: &batch, targets: &state.targets, taped, record: state.recording.is_some() };
            let recorded = self.minibatch_update(work, &mut state.acc, &mut state.profile)?;
            if let (Some(tape), Some(entry)) = (state.recording.as_mut(), recorded) {
                tape.minibatches.push(entry);
            }
        }
        Ok(())
    }

    /// Closes the learning phase of `episode`, begun at `started`: syncs the
    /// target nets when due, completes the tape, counts the episode done and
    /// returns its statistics.
    fn finish_phase(
        &mut self,
        episode: u64,
        started: Instant,
        state: PhaseState<'_>,
    ) -> Result<(EpisodeStats, Option<PnetTape>)> {
        let PhaseState { acc, targets, mut profile, mut recording, .. } = state;
        if episode.is_multiple_of(self.config.target_sync_every) {
            self.backend.sync_target()?;
            debug!("target nets synced");
        }
        if let Some(tape) = recording.as_mut() {
            tape.pnet_after = fingerprint(&self.backend.export_state()?.pnet);
        }
        self.progress.episodes_done = episode;
        let mut stats = acc.finish(episode, started.elapsed().as_secs_f64());
        stats.backend = Some(self.backend.name().to_string());
        profile.target_states = targets.evaluated();
        profile.transitions = stats.transitions;
        profile.finish(stats.seconds);
        self.profile = profile;
        info!(
            transitions = stats.transitions,
            pnet_loss = ?stats.pnet_loss,
            pnet_accuracy = ?stats.pnet_accuracy_all,
            td_gray = stats.mean_abs_td_error[0],
            td_depth = stats.mean_abs_td_error[1],
            max_q_gray = stats.mean_max_q[0],
            max_q_depth = stats.mean_max_q[1],
            mean_reward = stats.mean_reward,
            seconds = format!("{:.1}", stats.seconds),
            target_states = profile.target_states,
            "episode learned"
        );
        debug!("where the phase's time went:\n{}", profile.table());
        Ok((stats, recording))
    }

    /// One minibatch of Algorithm 1 (lines 18-22). With `taped`, Pnet's loss
    /// and predictions are the tape's and Pnet is not stepped. With `record`,
    /// returns what a tape records of it (`None` for the direct reward).
    fn minibatch_update(
        &mut self,
        work: Minibatch<'_>,
        acc: &mut StatsAccumulator,
        profile: &mut EpisodeProfile,
    ) -> Result<Option<TapedMinibatch>> {
        let Minibatch { batch, targets: target_values, taped, record } = work;
        let cfg = &self.config;
        let backend = &mut self.backend;
        let uploaded = profile.time(|p| &mut p.upload_s, || backend.upload(batch))?;
        let actions: Vec<_> = batch.iter().map(|t| t.action).collect();
        let terminal: Vec<bool> = batch.iter().map(|t| t.terminal).collect();
        let mut recorded = None;
        let rewards: Vec<f32> = match cfg.reward {
            RewardMode::Intrinsic { table, rounding } => {
                let (loss, predicted): (f32, Cow<[[f32; NUM_EVENTS]]>) = match taped {
                    Some(t) => (t.loss, Cow::Borrowed(&t.predicted)),
                    None => {
                        let loss = profile.time(
                            |p| &mut p.pnet_step_s,
                            || backend.pnet_sgd_step(&uploaded, cfg.pnet_lr, cfg.pnet_loss),
                        )?;
                        // Algorithm 1 line 20: rewards from the Pnet just updated.
                        let predicted = profile.time(|p| &mut p.pnet_predict_s, || backend.pnet_predict(&uploaded))?;
                        (loss, Cow::Owned(predicted))
                    }
                };
                let events: Vec<_> = batch.iter().map(|t| t.events).collect();
                acc.pnet(loss, &predicted, &events);
                let rewards = predicted.iter().zip(&events).map(|(p, e)| table.reward(*p, *e, rounding)).collect();
                if record {
                    recorded = Some(TapedMinibatch {
                        keys: batch.iter().map(|t| t.key).collect(),
                        outcomes: outcomes_digest(batch),
                        loss,
                        predicted: predicted.into_owned(),
                    });
                }
                rewards
            }
            RewardMode::Direct => batch.iter().map(|t| direct_reward(t.action, t.events)).collect(),
        };
        for (i, stream) in Stream::BOTH.into_iter().enumerate() {
            let next_max = target_values.next_max(stream, batch);
            let targets = bellman_targets(&rewards, &terminal, &next_max, cfg.gamma);
            let step_s = &mut profile.qnet_step_s[i];
            let started = Instant::now();
            let q = backend.qnet_step(stream, &uploaded, &targets, cfg.td_clip, &cfg.qnet_rmsprop)?;
            *step_s += started.elapsed().as_secs_f64();
            acc.qnet(i, &q, &actions, &targets);
        }
        acc.minibatch(&actions, &rewards);
        self.progress.minibatches_done += 1;
        self.progress.transitions_done += batch.len() as u64;
        Ok(recorded)
    }
}

/// A minibuffer and its shuffled walk in minibatches ([`minibatch_plan`]).
type Drawn = (Vec<Transition>, Vec<Vec<usize>>);

/// Draws one minibuffer from `memory` and its minibatch plan, timed as sampling.
fn draw_minibuffer<R: ReplayMemory + ?Sized>(
    memory: &R,
    config: &TrainConfig,
    rng: &mut ChaCha8Rng,
    profile: &mut EpisodeProfile,
) -> Result<Drawn> {
    profile.time(
        |p| &mut p.sample_s,
        || {
            let buffer = memory.sample_minibuffer(config.minibuffer_size, rng)?;
            let plan = minibatch_plan(buffer.len(), config.minibatch_size, rng);
            Ok((buffer, plan))
        },
    )
}

/// Draws every minibuffer of the episode, in order, and checks `tape`
/// against their minibatches before anything is stepped.
fn draw_checked_against<R: ReplayMemory + ?Sized>(
    tape: &PnetTape,
    memory: &R,
    config: &TrainConfig,
    rng: &mut ChaCha8Rng,
    profile: &mut EpisodeProfile,
) -> Result<VecDeque<Drawn>> {
    let mut drawn = VecDeque::new();
    for _ in 0..config.replays_per_episode {
        drawn.push_back(draw_minibuffer(memory, config, rng, profile)?);
    }
    let plan: Vec<Vec<&Transition>> =
        drawn.iter().flat_map(|(buffer, plan)| plan.iter().map(|c| c.iter().map(|&i| &buffer[i]).collect())).collect();
    tape.check_plan(&plan)?;
    Ok(drawn)
}

/// What a learning phase gathers as it goes, replay after replay.
struct PhaseState<'t> {
    acc: StatsAccumulator,
    /// The phase's target values.
    targets: TargetCache,
    profile: EpisodeProfile,
    /// The tape being recorded, if any.
    recording: Option<PnetTape>,
    /// The replayed tape's minibatches still to come, if any.
    tape_entries: Option<std::slice::Iter<'t, TapedMinibatch>>,
}

/// One minibatch's work for [`Trainer::minibatch_update`].
struct Minibatch<'a> {
    batch: &'a [&'a Transition],
    /// The phase's target values; the batch's transitions are filled in.
    targets: &'a TargetCache,
    /// Pnet's loss and outputs from a tape instead of a step.
    taped: Option<&'a TapedMinibatch>,
    /// Whether to return what a tape records of this minibatch.
    record: bool,
}

/// Where a learning phase's Pnet outputs come from.
enum PnetSource<'t> {
    /// Pnet is stepped (intrinsic reward); with `record`, a tape is kept.
    Own { record: bool },
    /// The recorder's outputs; Pnet is not stepped.
    Tape(&'t PnetTape),
}

/// Checks, on any backend, what [`Trainer::learning_phase_replaying`]
/// promises; the candle test is below, the libtorch one beside its backend.
#[cfg(test)]
pub(crate) fn check_replaying_equals_own_training<B: LearnerBackend>(new_backend: impl Fn() -> B) {
    use crate::replay_memory::InMemoryReplay;
    use crate::stats::EpisodeStats;
    use hri_common::reward::RewardTable;
    use hri_common::{Action, Events, State, Step};
    use rand::Rng;

    const SIZE: usize = 100;
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let steps: Vec<Step> = (0..60)
        .map(|i| {
            let mut state = State::blank(SIZE);
            rng.fill(state.gray.as_mut_slice());
            rng.fill(state.depth.as_mut_slice());
            let events = Events {
                handshake: rng.random_bool(0.2),
                eye_contact: rng.random_bool(0.5),
                smile: rng.random_bool(0.5),
            };
            let action = Action::from_index(rng.random_range(0..4)).unwrap();
            Step { episode: 0, index: i, state, action, events, terminal: i == 59, label: None }
        })
        .collect();
    let memory = InMemoryReplay::from_steps(steps).unwrap();
    let trainer = |table| {
        let config = TrainConfig {
            frame_size: SIZE,
            replays_per_episode: 2,
            minibuffer_size: 50,
            minibatch_size: 25,
            // 0.05 on the mean, as the learning test: the summed loss (the default) takes 1/25 of it.
            pnet_lr: 0.002,
            // Rounded at 0.5: on these random events no Pnet is confident, so
            // one-decimal rounding would give every table the same -0.1 and
            // the check below that the tables differ would be vacuous.
            reward: RewardMode::intrinsic(table).with_rounding(hri_common::reward::Rounding::Half),
            seed: 5,
            ..TrainConfig::default()
        };
        Trainer::new(new_backend(), config).unwrap()
    };
    let (mut strict, mut kind_own, mut kind_taped) =
        (trainer(RewardTable::STRICT), trainer(RewardTable::KIND), trainer(RewardTable::KIND));
    let timeless = |s: &EpisodeStats| EpisodeStats { seconds: 0.0, pnet_tape: None, ..s.clone() };
    let mut tapes = Vec::new();
    for episode in 1..=2 {
        let (recorded, tape) = strict.learning_phase_recording(&memory).unwrap();
        let own = kind_own.learning_phase(&memory).unwrap();
        let pnet_after = strict.backend().export_state().unwrap().pnet;
        let taped = kind_taped.learning_phase_replaying(&memory, &tape, &pnet_after, "strict").unwrap();
        // Bit for bit: nets, target nets, optimiser state, statistics.
        assert_eq!(kind_taped.backend().export_state().unwrap(), kind_own.backend().export_state().unwrap());
        assert_eq!(kind_taped.progress(), kind_own.progress());
        assert_eq!(timeless(&taped), timeless(&own), "episode {episode}");
        assert_eq!(taped.pnet_tape.as_deref(), Some("strict"));
        // The tables differ, so the Qnets learned from other rewards: the check above is not vacuous.
        assert_eq!(recorded.pnet_loss, own.pnet_loss);
        assert_ne!(recorded.reward_histogram, own.reward_histogram);
        assert_ne!(strict.backend().export_state().unwrap().qnet, kind_own.backend().export_state().unwrap().qnet);
        tapes.push((tape, pnet_after));
    }
    // A tape stands in only for its own episode, and is refused before anything changes.
    let before = kind_taped.backend().export_state().unwrap();
    let (tape, pnet_after) = &tapes[1];
    let err = kind_taped.learning_phase_replaying(&memory, tape, pnet_after, "strict").unwrap_err();
    assert!(matches!(err, LearnerError::TapeRefused(_)), "a refusal the caller can fall back on: {err:?}");
    assert!(err.to_string().contains("episode 2's, not episode 3's"), "{err}");
    assert_eq!(kind_taped.backend().export_state().unwrap(), before);
    assert_eq!(kind_taped.progress().episodes_done, 2);
    let direct = TrainConfig { reward: RewardMode::Direct, ..strict.config().clone() };
    let err = Trainer::new(new_backend(), direct).unwrap().learning_phase_recording(&memory).unwrap_err();
    assert!(err.to_string().contains("direct reward"), "{err}");
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn replaying_a_pnet_tape_trains_exactly_what_training_pnet_again_would() {
        check_replaying_equals_own_training(|| crate::backend::candle::CandleBackend::new(100, 5).unwrap());
    }

    /// The phase with each transition's target value computed once equals the
    /// plain loop's phase (targets on every minibatch): the same statistics and
    /// weights to 1e-6, with fewer target-net evaluations.
    #[test]
    fn target_values_computed_once_a_phase_train_what_the_plain_loop_trains() {
        use crate::replay_memory::InMemoryReplay;
        use hri_common::{Action, Events, State, Step};
        use rand::Rng;
        const SIZE: usize = 100;
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let steps: Vec<Step> = (0..80u32)
            .map(|i| {
                let mut state = State::blank(SIZE);
                rng.fill(state.gray.as_mut_slice());
                rng.fill(state.depth.as_mut_slice());
                let events =
                    Events { handshake: rng.random_bool(0.2), eye_contact: rng.random_bool(0.5), smile: false };
                let action = Action::from_index(rng.random_range(0..4)).unwrap();
                Step { episode: i / 40, index: i % 40, state, action, events, terminal: i % 40 == 39, label: None }
            })
            .collect();
        let memory = InMemoryReplay::from_steps(steps).unwrap();
        let config = TrainConfig {
            frame_size: SIZE,
            replays_per_episode: 3,
            minibuffer_size: 50,
            minibatch_size: 25,
            pnet_lr: 0.002,
            seed: 4,
            ..TrainConfig::default()
        };
        let new =
            || Trainer::new(crate::backend::candle::CandleBackend::new(SIZE, 6).unwrap(), config.clone()).unwrap();
        let (mut cached, mut plain) = (new(), new());
        plain.use_plain_targets(true);
        for _ in 0..2 {
            let (a, b) = (cached.learning_phase(&memory).unwrap(), plain.learning_phase(&memory).unwrap());
            assert_eq!(
                (a.transitions, a.pnet_loss, &a.reward_histogram),
                (b.transitions, b.pnet_loss, &b.reward_histogram)
            );
            for s in 0..2 {
                assert!((a.mean_abs_td_error[s] - b.mean_abs_td_error[s]).abs() < 1e-6, "{a:?} vs {b:?}");
                assert!((a.mean_max_q[s] - b.mean_max_q[s]).abs() < 1e-6, "{a:?} vs {b:?}");
            }
            // 150 transitions a phase from 80 steps (2 terminal): the plain loop
            // evaluates every non-terminal one drawn (at most 2 terminals a minibuffer).
            let (pa, pb) = (cached.last_profile(), plain.last_profile());
            assert!(pb.target_states >= 144, "{pb:?}");
            assert!(pa.target_states <= 78, "at most each non-terminal once: {pa:?}");
        }
        let (a, b) = (cached.backend().export_state().unwrap(), plain.backend().export_state().unwrap());
        let mut worst = 0f32;
        for (name, t) in a.qnet.iter().chain(&a.optimiser) {
            let u = b.qnet.get(name).or_else(|| b.optimiser.get(name)).unwrap();
            for (x, y) in t.data.iter().zip(&u.data) {
                worst = worst.max((x - y).abs());
            }
        }
        assert!(worst < 1e-6, "weights or accumulators differ by {worst}");
        assert_eq!(a.pnet, b.pnet, "Pnet does not read the targets");
    }

    #[test]
    fn minibatches_within_a_minibuffer_never_repeat_a_transition() {
        let mut rng = episode_rng(1, 1);
        for (len, batch) in [(2000, 25), (101, 25), (7, 3), (1, 25)] {
            let plan = minibatch_plan(len, batch, &mut rng);
            let mut seen = HashSet::new();
            for chunk in &plan {
                assert!(chunk.len() <= batch);
                for &i in chunk {
                    assert!(seen.insert(i), "position {i} repeated");
                }
            }
            assert_eq!(seen.len(), len, "every transition of the minibuffer is visited");
            assert_eq!(plan.len(), len.div_ceil(batch));
        }
    }

    #[test]
    fn episodes_draw_different_but_reproducible_streams() {
        let a: Vec<Vec<usize>> = minibatch_plan(50, 10, &mut episode_rng(3, 1));
        let b: Vec<Vec<usize>> = minibatch_plan(50, 10, &mut episode_rng(3, 1));
        let c: Vec<Vec<usize>> = minibatch_plan(50, 10, &mut episode_rng(3, 2));
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
