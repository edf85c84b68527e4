//! The frame ceiling: the best a Pnet can learn from the frames.
//!
//! The paper's Pnet architecture is trained supervised, with Adam, on a
//! stream of fresh random-policy steps of the three presets (each round
//! records new ones and drops the last; none is ever a test step), until a
//! held-out validation set stops improving; the best round's weights are
//! then scored on the test set (the report's: the same scenes, seeds and
//! random policy). Beside it: the majority guess and the hidden oracle (the
//! best possible predictor that knows the hidden world, `hri_sim::oracle`).
//! The oracle is the upper bound of any predictor; the frame ceiling is what
//! the frames let a Pnet reach, and the figure a trained Pnet is read against.
//! It measures the world: it is not tuned, and nothing else trains with it.
//!
//! With [`TrainingSource::ReportData`] the same net, optimiser and scoring
//! train instead on a fixed set, the report's own training data (the steps
//! the `paper` profile's Pnet learns from), one epoch a round. That is not a
//! ceiling but a side run: it tells whether the gap between
//! the paper-schedule Pnet and the frame ceiling is the optimiser and its
//! schedule (Adam on the same data closes it) or the amount of data (it
//! does not). A report refuses it as a frame ceiling.
//!
//! The net trained is the paper's Pnet unless [`CeilingSettings::reader`]
//! names a stronger reader of the same frames ([`crate::reader`]), which a
//! label probe uses to tell frames that do not hold a situation from a net
//! that does not pick it up.

use crate::data::{preset_scenes, scene_seed, simulate_each, Purpose};
use crate::error::{EvalError, Result};
use crate::probe_reading::{by_case, case_lines, CaseReading, ProbeReading, PROBE_OUTPUTS};
use crate::reader::{self, Reader, ReaderKind};
use crate::test_set::{breakdowns, score_predictions, PnetAccuracy};
pub use crate::test_set::{Breakdown, EventAccuracy};
use hri_common::{Action, Events, State, Step, NUM_EVENTS};
use hri_learner::backend::BackendChoice;
use hri_learner::config::AdamConfig;
use hri_learner::replay_memory::{StepKey, Transition};
use hri_sim::oracle::cases::state_cases;
use hri_sim::oracle::ceilings::{weighted_by_states, Accuracy, LabelPredictability, Predictability};
use hri_sim::oracle::fork_scene;
use hri_sim::oracle::OracleSettings;
use hri_sim::place::drawn::{drawn_place_seed, drawn_places, DRAWN_PLACES_SEED};
use hri_sim::place::SimEnvironment;
use hri_sim::policy::RandomPolicy;
use hri_sim::record::collect;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};
use std::borrow::Borrow;
use std::sync::Arc;
use std::time::Instant;
use tracing::info;

/// What Pnet trains on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TrainingSource {
    /// Fresh random-policy steps each round, never seen again: the frame ceiling.
    #[default]
    Fresh,
    /// The report's training data (`data::simulate_each`, `Purpose::Train`,
    /// the report's data seed), this many steps per preset, one shuffled
    /// epoch a round: Pnet on the paper-schedule Pnet's own data.
    ReportData { steps_per_scene: usize },
}

/// What Pnet's three outputs are trained to say (also `hri-frame-ceiling --target`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum PnetTarget {
    /// The next step's events (handshake, eye contact, smile): the ceiling.
    #[default]
    Events,
    /// The evaluators' label of the state itself, one output each for HS,
    /// LTH and H (W: none), the action input kept: a probe of whether the
    /// paper's net reads from the frames what the label reads, apart from
    /// learning how people answer each action. Not a ceiling.
    Label,
}

impl PnetTarget {
    /// What `step` teaches Pnet under this target.
    fn of(self, step: &Step) -> Events {
        match self {
            PnetTarget::Events => step.events,
            PnetTarget::Label => {
                let [handshake, eye_contact, smile] = PROBE_OUTPUTS.map(|a| step.label == Some(a));
                Events { handshake, eye_contact, smile }
            }
        }
    }
}

/// How the ceiling is measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CeilingSettings {
    pub frame_size: usize,
    pub minibatch: usize,
    pub adam: AdamConfig,
    /// Fresh steps (the ceiling) or the report's fixed training data (a side run).
    /// A ceiling written before this field was fresh.
    #[serde(default)]
    pub source: TrainingSource,
    /// The events (a ceiling or a side run) or the label (a probe). A file
    /// written before this field trained on the events.
    #[serde(default)]
    pub target: PnetTarget,
    /// The net trained: the paper's Pnet or a stronger reader (a file
    /// written before this field trained the paper's).
    #[serde(default)]
    pub reader: ReaderKind,
    /// Fresh random-policy steps per round, split evenly over the presets.
    pub round_steps: usize,
    /// Validation steps per preset (held out, recorded once).
    pub validation_steps: usize,
    /// Test steps per preset (the report's test set: 560).
    pub test_steps: usize,
    /// Stop after this many rounds without a better validation accuracy (all three).
    pub patience: usize,
    pub max_rounds: usize,
    /// Stop starting rounds after this many minutes (None: no limit).
    pub max_minutes: Option<f64>,
    /// The report's data seed: the test set is `scene_seed(data_seed, Test, k)`.
    pub data_seed: u64,
    /// Initialises Pnet and shuffles the minibatches.
    pub seed: u64,
    /// Forks per state and action for the hidden oracle.
    pub oracle_forks: usize,
    /// A label probe is also scored on this many places drawn at random
    /// (`hri_sim::place::drawn`, the calibration test's), `test_steps`
    /// random-policy steps each (a file written before this field: none).
    #[serde(default)]
    pub drawn_places: usize,
}

impl Default for CeilingSettings {
    fn default() -> Self {
        CeilingSettings {
            frame_size: 198,
            minibatch: 64,
            adam: AdamConfig::default(),
            source: TrainingSource::Fresh,
            target: PnetTarget::Events,
            reader: ReaderKind::Paper,
            round_steps: 1500,
            validation_steps: 200,
            test_steps: 560,
            patience: 20,
            max_rounds: 200,
            max_minutes: None,
            data_seed: 1,
            seed: 11,
            oracle_forks: 64,
            drawn_places: 0,
        }
    }
}

/// One round of the learning curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Round {
    pub round: usize,
    pub steps_seen: usize,
    pub train_loss: f64,
    pub validation: EventAccuracy,
    pub seconds: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameCeiling {
    pub settings: CeilingSettings,
    pub backend: String,
    pub curve: Vec<Round>,
    /// The round whose weights were scored on the test set.
    pub best_round: usize,
    /// Why training stopped.
    pub stopped: String,
    pub test_steps: usize,
    pub test: EventAccuracy,
    /// The test set's accuracy by the action taken and by the evaluators'
    /// label (W, LTH, H, HS): where the frames fall short.
    #[serde(default)]
    pub by_action: Vec<Breakdown>,
    #[serde(default)]
    pub by_label: Vec<Breakdown>,
    pub majority: EventAccuracy,
    pub oracle: EventAccuracy,
    /// What knowing only the evaluators' label and the action reaches on the
    /// test states, per place (`Predictability::label_and_action`): observable,
    /// since the label is read from what the frames show. None in a ceiling
    /// written before it was measured.
    #[serde(default)]
    pub label_and_action: Option<EventAccuracy>,
    /// Per label of the test states, the hidden oracle and the label-and-action
    /// predictor (one per place), beside [`FrameCeiling::by_label`]: how much of
    /// a label's shortfall the world's uncertainty explains. Empty in files
    /// written before it was measured.
    #[serde(default)]
    pub by_label_ceilings: Vec<LabelCeiling>,
    /// A label probe's ranking and confusion on the test states (None for
    /// the events, and in probes written before it was kept).
    #[serde(default)]
    pub probe_reading: Option<ProbeReading>,
    /// The same, place by place (the presets' order): whether a label is
    /// read where few people are in view and not where many are.
    #[serde(default)]
    pub probe_reading_by_place: Vec<(String, ProbeReading)>,
    /// The same on places drawn at random inside the presets' ranges
    /// ([`CeilingSettings::drawn_places`]): a probe that reads the presets
    /// must read a new place too.
    #[serde(default)]
    pub probe_reading_drawn: Vec<(String, ProbeReading)>,
    /// A label probe's reading of the test states split by what their label
    /// rests on (one person at a distance, free or busy and how; everyone
    /// busy): which situation it cannot tell from which.
    #[serde(default)]
    pub probe_reading_by_case: Vec<CaseReading>,
}

/// The oracle's figures over the test states of one label, pooled over the places.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LabelCeiling {
    pub what: String,
    pub states: usize,
    pub oracle: EventAccuracy,
    pub label_and_action: EventAccuracy,
}

/// Pools each place's [`LabelPredictability`] by its states, label by label.
fn pool_by_label(places: &[Vec<LabelPredictability>]) -> Vec<LabelCeiling> {
    Action::ALL
        .iter()
        .filter_map(|&label| {
            let parts: Vec<&LabelPredictability> =
                places.iter().flat_map(|p| p.iter().filter(|l| l.label == label)).collect();
            let states: usize = parts.iter().map(|l| l.states).sum();
            (states > 0).then(|| {
                let pooled = |figure: fn(&LabelPredictability) -> Accuracy| {
                    let weighted: Vec<(usize, Accuracy)> = parts.iter().map(|l| (l.states, figure(l))).collect();
                    EventAccuracy::from(&weighted_by_states(&weighted))
                };
                LabelCeiling {
                    what: label.short_name().to_string(),
                    states,
                    oracle: pooled(|l| l.best),
                    label_and_action: pooled(|l| l.label_and_action),
                }
            })
        })
        .collect()
}

/// The seed of preset `k`'s training steps in `round`, or of the validation
/// set (`round` None): a range of their own, far from every seed the report
/// and the oracle use (`data::scene_seed` stays below 1000 per data seed).
pub fn stream_seed(data_seed: u64, round: Option<usize>, k: usize) -> u64 {
    let base = 0x0C31_0000_0000u64 + data_seed.wrapping_mul(1_000_000);
    base + round.map_or(999_000, |r| 10 * r as u64) + k as u64
}

fn record(settings: &CeilingSettings, seeds: impl Fn(usize) -> u64, steps_per_scene: usize) -> Result<Vec<Step>> {
    let mut out = Vec::new();
    for (k, scene) in preset_scenes()?.into_iter().enumerate() {
        let seed = seeds(k);
        let mut env = SimEnvironment::new(scene, settings.frame_size, seed);
        out.extend(collect(&mut env, &mut RandomPolicy::new(seed), steps_per_scene)?.0);
    }
    Ok(out)
}

fn transitions(steps: Vec<Step>, target: PnetTarget) -> Vec<Transition> {
    steps
        .into_iter()
        .enumerate()
        .map(|(i, s)| Transition {
            key: StepKey { stream: 0, episode: s.episode, index: i as u32 },
            events: target.of(&s),
            state: Arc::new(s.state),
            action: s.action,
            // Pnet never reads s(t+1): a terminal transition uploads no second state.
            terminal: true,
            next_state: None,
        })
        .collect()
}

/// One step of the fixed training set, kept without its depth frames: Pnet
/// reads only the gray ones (eq. 8's input; tested below), and the report's
/// 13,938 training steps at 198x198 take 4.4 GB instead of 8.7.
struct GrayStep {
    gray: Vec<u8>,
    action: Action,
    events: Events,
    episode: u32,
}

/// The report's training data, gray frames only.
fn report_data(settings: &CeilingSettings, steps_per_scene: usize) -> Result<Vec<GrayStep>> {
    let mut out = Vec::new();
    simulate_each(settings.frame_size, steps_per_scene, settings.data_seed, Purpose::Train, |scene| {
        out.extend(scene.steps.into_iter().map(|s| GrayStep {
            gray: s.state.gray,
            action: s.action,
            events: s.events,
            episode: s.episode,
        }));
        Ok(())
    })?;
    Ok(out)
}

/// Transitions for one minibatch of the fixed set, with blank depth frames.
fn gray_transitions(frame_size: usize, steps: &[&GrayStep]) -> Vec<Transition> {
    steps
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let depth = vec![255; s.gray.len()];
            let state = State { frame_size, gray: s.gray.clone(), depth };
            Transition {
                key: StepKey { stream: 0, episode: s.episode, index: i as u32 },
                state: Arc::new(state),
                action: s.action,
                events: s.events,
                terminal: true,
                next_state: None,
            }
        })
        .collect()
}

/// The accuracy of `backend`'s Pnet on `data` (rounded at 0.5, as Table 1),
/// with the majority guess beside it: `test_set::score_predictions`, the
/// report's own scoring.
pub fn score(backend: &dyn Reader, data: &[Transition], minibatch: usize) -> Result<PnetAccuracy> {
    let actual: Vec<Events> = data.iter().map(|t| t.events).collect();
    score_predictions(&predict(backend, data, minibatch)?, &actual)
}

/// `backend`'s Pnet outputs (probabilities) for each of `data`.
fn predict(backend: &dyn Reader, data: &[Transition], minibatch: usize) -> Result<Vec<[f32; NUM_EVENTS]>> {
    let mut predicted = Vec::with_capacity(data.len());
    for chunk in data.chunks(minibatch) {
        let refs: Vec<&Transition> = chunk.iter().collect();
        predicted.extend(backend.predict(&refs)?);
    }
    Ok(predicted)
}

impl From<&Accuracy> for EventAccuracy {
    fn from(a: &Accuracy) -> EventAccuracy {
        EventAccuracy { all: a.all, events: a.events }
    }
}

/// Trains and scores the ceiling; `progress` sees each round as it ends.
pub fn measure(
    settings: &CeilingSettings,
    backend: &BackendChoice,
    progress: impl FnMut(&Round),
) -> Result<FrameCeiling> {
    let started = Instant::now();
    // First, so that a net this build cannot train is refused before anything is recorded.
    let mut net = reader::open(settings.reader, backend, settings.frame_size, settings.seed)?;
    let scenes = preset_scenes()?.len();
    info!(frame_size = settings.frame_size, "recording the validation and test sets");
    if settings.target == PnetTarget::Label && settings.source != TrainingSource::Fresh {
        return Err(EvalError::Config(
            "a label probe trains on fresh steps only (the report's data keep no labels)".into(),
        ));
    }
    let validation = transitions(
        record(settings, |k| stream_seed(settings.data_seed, None, k), settings.validation_steps)?,
        settings.target,
    );
    let test_steps = record(settings, |k| scene_seed(settings.data_seed, Purpose::Test, k), settings.test_steps)?;
    let labels: Vec<Option<Action>> = test_steps.iter().map(|s| s.label).collect();
    let test = transitions(test_steps, settings.target);
    let fixed = match settings.source {
        TrainingSource::Fresh => None,
        TrainingSource::ReportData { steps_per_scene } => {
            info!(steps_per_scene, data_seed = settings.data_seed, "recording the report's training data");
            Some(report_data(settings, steps_per_scene)?)
        }
    };
    let training = train_best(settings, net.as_mut(), &validation, fixed, scenes, started, progress)?;
    // One pass of the best weights over the test set; every figure below reads it.
    let outputs = predict(net.as_ref(), &test, settings.minibatch)?;
    let actual: Vec<Events> = test.iter().map(|t| t.events).collect();
    let test_scored = score_predictions(&outputs, &actual)?;
    let (probe_reading, probe_reading_by_place) = if settings.target == PnetTarget::Label {
        let (whole, by_place) = probe_readings(&outputs, &labels, scenes)?;
        (Some(whole), by_place)
    } else {
        (None, Vec::new())
    };
    let probe_reading_drawn =
        if settings.target == PnetTarget::Label { drawn_readings(settings, net.as_ref())? } else { Vec::new() };
    let probe_reading_by_case =
        if settings.target == PnetTarget::Label { case_readings(settings, &outputs, &labels)? } else { Vec::new() };
    let by_action = breakdowns(&outputs, &actual, |i, a| test[i].action == a)?;
    let by_label = breakdowns(&outputs, &actual, |i, a| labels[i] == Some(a))?;
    let oracle = oracle_ceilings(settings)?;
    Ok(FrameCeiling {
        settings: settings.clone(),
        backend: net.numerics(),
        curve: training.curve,
        best_round: training.best_round,
        stopped: training.stopped,
        test_steps: test.len(),
        test: (&test_scored).into(),
        by_action,
        by_label,
        majority: EventAccuracy { all: test_scored.majority_all, events: test_scored.majority_per_event },
        oracle: oracle.best,
        label_and_action: oracle.label_and_action,
        by_label_ceilings: oracle.by_label,
        probe_reading,
        probe_reading_by_place,
        probe_reading_drawn,
        probe_reading_by_case,
    })
}

/// A label probe's reading of the test states by case: the hidden world's
/// run of each preset's test seed, which visits the very states recorded.
fn case_readings(
    settings: &CeilingSettings,
    outputs: &[[f32; NUM_EVENTS]],
    labels: &[Option<Action>],
) -> Result<Vec<CaseReading>> {
    let mut cases = Vec::with_capacity(labels.len());
    for (k, scene) in preset_scenes()?.iter().enumerate() {
        let seed = scene_seed(settings.data_seed, Purpose::Test, k);
        cases.extend(state_cases(scene, seed, settings.test_steps).into_iter().map(|(l, c)| (c.name(), l)));
    }
    let known: Vec<Action> = labels.iter().map(|l| l.unwrap_or(Action::Wait)).collect();
    if cases.iter().map(|(_, l)| *l).ne(known.iter().copied()) {
        return Err(EvalError::Config("the hidden run of the test seeds does not follow the recorded test set".into()));
    }
    Ok(by_case(outputs, &known, &cases))
}

/// A label probe's reading of [`CeilingSettings::drawn_places`] places.
fn drawn_readings(settings: &CeilingSettings, net: &dyn Reader) -> Result<Vec<(String, ProbeReading)>> {
    let mut out = Vec::new();
    for (k, scene) in drawn_places(settings.drawn_places, DRAWN_PLACES_SEED).into_iter().enumerate() {
        let seed = drawn_place_seed(k);
        let name = scene.name.clone();
        let mut env = SimEnvironment::new(scene, settings.frame_size, seed);
        let steps = collect(&mut env, &mut RandomPolicy::new(seed), settings.test_steps)?.0;
        let labels: Vec<Action> = steps.iter().map(|s| s.label.unwrap_or(Action::Wait)).collect();
        let data = transitions(steps, PnetTarget::Label);
        out.push((name, ProbeReading::of(&predict(net, &data, settings.minibatch)?, &labels)));
    }
    Ok(out)
}

/// How training went: the learning curve, the round whose weights were kept, and why it stopped.
struct TrainingRun {
    curve: Vec<Round>,
    best_round: usize,
    stopped: String,
}

/// Trains `net` round by round on `fixed` (one epoch a round) or, for None,
/// on fresh steps, until the validation set stops improving or a limit is
/// reached, and leaves it with the best round's weights.
fn train_best(
    settings: &CeilingSettings,
    net: &mut dyn Reader,
    validation: &[Transition],
    fixed: Option<Vec<GrayStep>>,
    scenes: usize,
    started: Instant,
    mut progress: impl FnMut(&Round),
) -> Result<TrainingRun> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(settings.seed);
    let (mut curve, mut best_round, mut since_best) = (Vec::new(), 0, 0);
    let mut best_acc = f64::NEG_INFINITY;
    let mut steps_seen = 0;
    let stopped = loop {
        let round = curve.len() + 1;
        if round > settings.max_rounds {
            break format!("{} rounds, the most allowed", settings.max_rounds);
        }
        if settings.max_minutes.is_some_and(|m| started.elapsed().as_secs_f64() > 60.0 * m) {
            break format!("the time limit ({} min)", settings.max_minutes.unwrap_or(0.0));
        }
        let round_started = Instant::now();
        let trained = match &fixed {
            Some(fixed) => fixed_epoch(settings, net, fixed, &mut rng)?,
            None => fresh_round(settings, net, round, scenes, &mut rng)?,
        };
        steps_seen += trained.steps;
        let validation_acc = EventAccuracy::from(&score(net, validation, settings.minibatch)?);
        let r = Round {
            round,
            steps_seen,
            train_loss: trained.loss / trained.batches.max(1) as f64,
            validation: validation_acc,
            seconds: round_started.elapsed().as_secs_f64(),
        };
        progress(&r);
        if validation_acc.all > best_acc {
            (best_acc, best_round, since_best) = (validation_acc.all, round, 0);
            net.keep_best()?;
        } else {
            since_best += 1;
        }
        curve.push(r);
        if since_best >= settings.patience {
            break format!("validation did not improve for {} rounds", settings.patience);
        }
    };
    drop(fixed);
    net.restore_best()?;
    Ok(TrainingRun { curve, best_round, stopped })
}

/// What one round trained on, and its summed loss.
struct RoundTrained {
    loss: f64,
    batches: usize,
    steps: usize,
}

/// One epoch of the fixed set, in a new order each round.
fn fixed_epoch(
    settings: &CeilingSettings,
    net: &mut dyn Reader,
    fixed: &[GrayStep],
    rng: &mut rand_chacha::ChaCha8Rng,
) -> Result<RoundTrained> {
    let mut order: Vec<&GrayStep> = fixed.iter().collect();
    order.shuffle(rng);
    let minibatches = order.chunks(settings.minibatch).map(|chunk| gray_transitions(settings.frame_size, chunk));
    let (loss, batches) = adam_steps(net, minibatches, &settings.adam)?;
    Ok(RoundTrained { loss, batches, steps: fixed.len() })
}

/// One round on fresh random-policy steps, recorded for `round` and shuffled.
fn fresh_round(
    settings: &CeilingSettings,
    net: &mut dyn Reader,
    round: usize,
    scenes: usize,
    rng: &mut rand_chacha::ChaCha8Rng,
) -> Result<RoundTrained> {
    let per_scene = settings.round_steps.div_ceil(scenes);
    let mut fresh =
        transitions(record(settings, |k| stream_seed(settings.data_seed, Some(round), k), per_scene)?, settings.target);
    fresh.shuffle(rng);
    let (loss, batches) = adam_steps(net, fresh.chunks(settings.minibatch), &settings.adam)?;
    Ok(RoundTrained { loss, batches, steps: fresh.len() })
}

/// One Adam step of Pnet on each of `batches`: the summed loss and how many steps.
fn adam_steps<B: Borrow<[Transition]>>(
    net: &mut dyn Reader,
    batches: impl Iterator<Item = B>,
    adam: &AdamConfig,
) -> Result<(f64, usize)> {
    let (mut loss, mut count) = (0.0, 0);
    for batch in batches {
        let refs: Vec<&Transition> = batch.borrow().iter().collect();
        loss += net.adam_step(&refs, adam)? as f64;
        count += 1;
    }
    Ok((loss, count))
}

/// A label probe's reading of the test set, whole and place by place.
fn probe_readings(
    outputs: &[[f32; NUM_EVENTS]],
    labels: &[Option<Action>],
    scenes: usize,
) -> Result<(ProbeReading, Vec<(String, ProbeReading)>)> {
    let known: Vec<Action> = labels.iter().map(|l| l.unwrap_or(Action::Wait)).collect();
    let whole = ProbeReading::of(outputs, &known);
    // The test set holds each preset's steps in turn.
    let per_place = labels.len() / scenes.max(1);
    let mut by_place = Vec::new();
    for (k, scene) in preset_scenes()?.iter().enumerate() {
        let part = k * per_place..((k + 1) * per_place).min(labels.len());
        by_place.push((scene.name.clone(), ProbeReading::of(&outputs[part.clone()], &known[part])));
    }
    Ok((whole, by_place))
}

/// The hidden oracle's figures on the test states.
struct OracleCeilings {
    /// The best possible predictor.
    best: EventAccuracy,
    /// Knowing only the label and the action, per place; None for a label probe.
    label_and_action: Option<EventAccuracy>,
    by_label: Vec<LabelCeiling>,
}

/// Forks the hidden world of the test states for the events' ceilings. The
/// label is a function of the hidden state: a probe's best possible is
/// reading it exactly, and the events' oracle says nothing of it.
fn oracle_ceilings(settings: &CeilingSettings) -> Result<OracleCeilings> {
    let (mut forked, mut places, mut labels_by_place) = (Vec::new(), Vec::new(), Vec::new());
    let forked_scenes = if settings.target == PnetTarget::Events { preset_scenes()? } else { Vec::new() };
    for (k, scene) in forked_scenes.iter().enumerate() {
        let o = OracleSettings {
            steps: settings.test_steps,
            forks: settings.oracle_forks,
            seed: scene_seed(settings.data_seed, Purpose::Test, k),
        };
        let states = fork_scene(scene, &o);
        places.push((states.len(), Predictability::of(&states).label_and_action));
        labels_by_place.push(LabelPredictability::of(&states));
        forked.extend(states);
    }
    let (best, label_and_action) = if settings.target == PnetTarget::Events {
        let (p, told) = (Predictability::of(&forked), weighted_by_states(&places));
        (EventAccuracy::from(&p.best), Some(EventAccuracy::from(&told)))
    } else {
        (EventAccuracy { all: 1.0, events: [1.0; NUM_EVENTS] }, None)
    };
    Ok(OracleCeilings { best, label_and_action, by_label: pool_by_label(&labels_by_place) })
}

impl FrameCeiling {
    /// The table a person reads: per event and all three, the frame ceiling
    /// beside the majority guess, the hidden oracle and the paper's Pnet.
    pub fn table_lines(&self) -> Vec<String> {
        let paper = [0.889, 0.979, 0.923, 0.919];
        let row = |a: &EventAccuracy| [a.all, a.events[0], a.events[1], a.events[2]];
        let (ceiling, majority, oracle) = (row(&self.test), row(&self.majority), row(&self.oracle));
        let seen = self.curve.last().map_or(0, |r| r.steps_seen);
        if self.settings.target == PnetTarget::Label {
            return self.probe_lines();
        }
        let (what, trained_on) = match self.settings.source {
            TrainingSource::Fresh => ("frame ceiling", format!("{seen} fresh random-policy steps")),
            TrainingSource::ReportData { steps_per_scene } => (
                "Pnet alone on the report's training data",
                format!(
                    "the report's training data ({steps_per_scene} steps per preset, data seed {}), {} epochs ({seen} steps seen)",
                    self.settings.data_seed,
                    self.curve.len()
                ),
            ),
        };
        let mut out = vec![
            self.header(what, &trained_on),
            "| | all three | handshake | eye contact | smile |".into(),
            "| --- | --- | --- | --- | --- |".into(),
        ];
        let trained_row = format!("{what} (test set)");
        let rows = [
            Some(("the paper's Pnet (Table 1)", paper)),
            Some((trained_row.as_str(), ceiling)),
            self.label_and_action.as_ref().map(|l| ("knowing only the label and the action, per place", row(l))),
            Some(("majority guess (test set)", majority)),
            Some(("hidden oracle (best possible)", oracle)),
        ];
        for (name, v) in rows.into_iter().flatten() {
            out.push(format!("| {name} | {:.3} | {:.3} | {:.3} | {:.3} |", v[0], v[1], v[2], v[3]));
        }
        for (name, parts) in [("by the action taken", &self.by_action), ("by the evaluators' label", &self.by_label)] {
            let cells: Vec<String> = parts
                .iter()
                .map(|b| {
                    let a = &b.accuracy;
                    let majority = b.majority.map_or(String::new(), |m| format!(", majority {:.3}", m.all));
                    format!(
                        "{} ({} steps): {:.3} ({:.3} / {:.3} / {:.3}){majority}",
                        b.what, b.steps, a.all, a.events[0], a.events[1], a.events[2]
                    )
                })
                .collect();
            if !cells.is_empty() {
                out.push(format!("{what} {name}, all three (handshake / eye contact / smile): {}", cells.join("; ")));
            }
        }
        if !self.by_label_ceilings.is_empty() {
            let cells: Vec<String> = self
                .by_label_ceilings
                .iter()
                .map(|l| {
                    format!("{} ({} states): {:.3} / {:.3}", l.what, l.states, l.oracle.all, l.label_and_action.all)
                })
                .collect();
            out.push(format!(
                "the same labels, all three, hidden oracle / the label and the action: {}",
                cells.join("; ")
            ));
        }
        if self.settings.source != TrainingSource::Fresh {
            // The targets are the world's (a frame ceiling's), not a side run's.
            return out;
        }
        let met = |i: usize| ceiling[i] >= paper[i];
        out.push(format!(
            "targets: all three >= 0.889 {}, handshake >= 0.979 {} and >= majority + 0.02 {}, eye contact >= 0.923 {}, smile >= 0.919 {}",
            yes(met(0)),
            yes(met(1)),
            yes(ceiling[1] >= majority[1] + 0.02),
            yes(met(2)),
            yes(met(3))
        ));
        out
    }
}

impl FrameCeiling {
    /// The first line of a table: what was trained, on what, and how it stopped.
    fn header(&self, what: &str, trained_on: &str) -> String {
        format!(
            "{what}: {}, {}x{}, the action as input) trained with Adam (lr {}, minibatch {}) on {trained_on}; best validation at round {} of {} (stopped: {}); scored on the {} test steps ({})",
            self.settings.reader.describe(),
            self.settings.frame_size,
            self.settings.frame_size,
            self.settings.adam.lr,
            self.settings.minibatch,
            self.best_round,
            self.curve.len(),
            self.stopped,
            self.test_steps,
            self.backend
        )
    }

    /// A label probe's table: how often the label is read exactly, and each
    /// label's output, beside the majority guess (W for every state).
    fn probe_lines(&self) -> Vec<String> {
        let row =
            |a: &EventAccuracy| format!("{:.3} | {:.3} | {:.3} | {:.3}", a.all, a.events[0], a.events[1], a.events[2]);
        let seen = self.curve.last().map_or(0, |r| r.steps_seen);
        let trained_on = format!("{seen} fresh random-policy steps to say the evaluators' label of the state");
        let mut out = vec![
            self.header("label probe", &trained_on),
            "| | label read exactly | HS or not | LTH or not | H or not |".into(),
            "| --- | --- | --- | --- | --- |".into(),
            format!("| label probe (test set) | {} |", row(&self.test)),
            format!("| majority guess: W everywhere (test set) | {} |", row(&self.majority)),
        ];
        let cells: Vec<String> =
            self.by_label.iter().map(|b| format!("{} ({} steps): {:.3}", b.what, b.steps, b.accuracy.all)).collect();
        if !cells.is_empty() {
            out.push(format!("label probe by the evaluators' label, read exactly: {}", cells.join("; ")));
        }
        if let Some(reading) = &self.probe_reading {
            out.extend(reading.lines());
        }
        for (place, reading) in self.probe_reading_by_place.iter().chain(&self.probe_reading_drawn) {
            out.push(format!("{place}: {}", reading.summary()));
        }
        if !self.probe_reading_by_case.is_empty() {
            out.extend(case_lines(&self.probe_reading_by_case));
        }
        out
    }
}

fn yes(b: bool) -> &'static str {
    if b {
        "met"
    } else {
        "NOT met"
    }
}

/// Reads a frame ceiling written by `hri-frame-ceiling --json`, refusing one
/// measured on another test set than a report's (frame size, data seed,
/// steps per scene): its figures would stand beside the wrong Pnet.
pub fn load_for(path: &std::path::Path, frame_size: usize, data_seed: u64, test_steps: usize) -> Result<FrameCeiling> {
    let c = read_for_test_set(path, frame_size, data_seed, test_steps)?;
    not_a_probe(path, &c)?;
    if let TrainingSource::ReportData { .. } = c.settings.source {
        return Err(EvalError::Config(format!(
            "{}: Pnet trained on the report's own training data, a side run, not a frame ceiling (that trains on fresh steps)",
            path.display()
        )));
    }
    Ok(c)
}

/// Reads a side run written by `hri-frame-ceiling --report-data N --json`
/// for a report whose training data has `train_steps` steps per preset:
/// refused when it is a frame ceiling, or trained on other data or scored on
/// another test set than the report's.
pub fn load_side_run(
    path: &std::path::Path,
    frame_size: usize,
    data_seed: u64,
    test_steps: usize,
    train_steps: usize,
) -> Result<FrameCeiling> {
    let c = read_for_test_set(path, frame_size, data_seed, test_steps)?;
    not_a_probe(path, &c)?;
    match c.settings.source {
        TrainingSource::ReportData { steps_per_scene } if steps_per_scene == train_steps => Ok(c),
        TrainingSource::ReportData { steps_per_scene } => Err(EvalError::Config(format!(
            "{}: trained on {steps_per_scene} training steps per preset; this report's training data has {train_steps}",
            path.display()
        ))),
        TrainingSource::Fresh => Err(EvalError::Config(format!(
            "{}: a frame ceiling (fresh steps), not a side run on the report's training data (--report-data)",
            path.display()
        ))),
    }
}

/// Refuses a label probe where event predictions are asked for.
fn not_a_probe(path: &std::path::Path, c: &FrameCeiling) -> Result<()> {
    match c.settings.target {
        PnetTarget::Events => Ok(()),
        PnetTarget::Label => Err(EvalError::Config(format!(
            "{}: a label probe (Pnet trained to read the state's label), not event predictions",
            path.display()
        ))),
    }
}

fn read_for_test_set(
    path: &std::path::Path,
    frame_size: usize,
    data_seed: u64,
    test_steps: usize,
) -> Result<FrameCeiling> {
    let text = std::fs::read(path).map_err(|e| EvalError::Config(format!("{}: {e}", path.display())))?;
    let c: FrameCeiling = serde_json::from_slice(&text)
        .map_err(|e| EvalError::Config(format!("{}: not a frame ceiling ({e})", path.display())))?;
    let (s, want) = (&c.settings, (frame_size, data_seed, test_steps));
    if (s.frame_size, s.data_seed, s.test_steps) != want {
        return Err(EvalError::Config(format!(
            "{}: measured at {}x{} on data seed {} with {} test steps per scene; this report's test set is {}x{}, data seed {}, {} steps",
            path.display(),
            s.frame_size,
            s.frame_size,
            s.data_seed,
            s.test_steps,
            frame_size,
            frame_size,
            data_seed,
            test_steps
        )));
    }
    Ok(c)
}

/// One line of the learning curve.
pub fn round_line(r: &Round, target: PnetTarget) -> String {
    let [all, a, b, c] = match target {
        PnetTarget::Events => {
            let [a, b, c] = Events::NAMES;
            ["all three", a, b, c]
        }
        PnetTarget::Label => ["label read exactly", "HS or not", "LTH or not", "H or not"],
    };
    format!(
        "round {:>3}: {:>7} steps seen, train BCE {:.4}, validation {all} {:.3} ({a} {:.3}, {b} {:.3}, {c} {:.3}), {:.0} s",
        r.round,
        r.steps_seen,
        r.train_loss,
        r.validation.all,
        r.validation.events[0],
        r.validation.events[1],
        r.validation.events[2],
        r.seconds
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn training_streams_never_reuse_a_test_or_report_seed() {
        for data_seed in [1, 2, 77] {
            let report: Vec<u64> = [Purpose::Train, Purpose::Test, Purpose::Live]
                .iter()
                .flat_map(|&p| (0..3).map(move |k| scene_seed(data_seed, p, k)))
                .collect();
            let mut ours: Vec<u64> = (0..3).map(|k| stream_seed(data_seed, None, k)).collect();
            for round in 1..500 {
                ours.extend((0..3).map(|k| stream_seed(data_seed, Some(round), k)));
            }
            assert!(ours.iter().all(|s| !report.contains(s)));
            let mut sorted = ours.clone();
            sorted.sort();
            sorted.dedup();
            assert_eq!(sorted.len(), ours.len(), "every round and preset has its own seed");
        }
    }

    #[test]
    fn a_label_pooled_over_places_weighs_each_place_by_its_states() {
        let acc = |all: f64, e: f64| Accuracy { all, events: [e; NUM_EVENTS] };
        let part = |label, states, best, told| LabelPredictability { label, states, best, label_and_action: told };
        let places = vec![
            vec![
                part(Action::Wait, 30, acc(0.9, 1.0), acc(0.6, 0.8)),
                part(Action::Handshake, 10, acc(1.0, 1.0), acc(1.0, 1.0)),
            ],
            vec![part(Action::Wait, 10, acc(0.5, 0.6), acc(0.2, 0.4))],
        ];
        let pooled = pool_by_label(&places);
        assert_eq!(pooled.iter().map(|l| (l.what.as_str(), l.states)).collect::<Vec<_>>(), [("W", 40), ("HS", 10)]);
        // 30 states at 0.9 and 10 at 0.5, so 0.8; not the places' plain mean 0.7.
        assert!((pooled[0].oracle.all - 0.8).abs() < 1e-12);
        assert!((pooled[0].oracle.events[1] - 0.9).abs() < 1e-12);
        assert!((pooled[0].label_and_action.all - 0.5).abs() < 1e-12);
        assert!((pooled[0].label_and_action.events[2] - 0.7).abs() < 1e-12);
        assert_eq!(pooled[1].oracle, EventAccuracy { all: 1.0, events: [1.0; NUM_EVENTS] });
    }

    #[test]
    fn a_report_refuses_a_ceiling_of_another_test_set() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ceiling.json");
        let c = FrameCeiling {
            settings: CeilingSettings::default(),
            backend: "candle-cpu".into(),
            curve: vec![],
            best_round: 0,
            stopped: "test".into(),
            test_steps: 1680,
            test: EventAccuracy::default(),
            by_action: vec![],
            by_label: vec![],
            majority: EventAccuracy::default(),
            oracle: EventAccuracy::default(),
            label_and_action: None,
            by_label_ceilings: vec![],
            probe_reading: None,
            probe_reading_by_place: vec![],
            probe_reading_drawn: vec![],
            probe_reading_by_case: vec![],
        };
        std::fs::write(&path, serde_json::to_vec(&c).unwrap()).unwrap();
        assert_eq!(load_for(&path, 198, 1, 560).unwrap(), c);
        // The committed ceiling predates the label-and-action figure: it still loads, without it.
        let committed =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/paper-report/frame-ceiling.json");
        assert_eq!(load_for(&committed, 198, 1, 560).unwrap().label_and_action, None);
        let e = load_for(&path, 100, 1, 560).unwrap_err().to_string();
        assert!(e.contains("198x198") && e.contains("100x100"), "{e}");
        std::fs::write(&path, b"{}").unwrap();
        assert!(load_for(&path, 198, 1, 560).unwrap_err().to_string().contains("not a frame ceiling"));
    }

    /// The fixed set keeps no depth frames: Pnet's prediction must not read them.
    #[test]
    fn pnet_reads_only_the_gray_frames() {
        let steps = record(&CeilingSettings { frame_size: 100, ..CeilingSettings::default() }, |_| 5, 4).unwrap();
        let full = transitions(steps.clone(), PnetTarget::Events);
        let gray: Vec<GrayStep> = steps
            .into_iter()
            .map(|s| GrayStep { gray: s.state.gray, action: s.action, events: s.events, episode: s.episode })
            .collect();
        let blanked = gray_transitions(100, &gray.iter().collect::<Vec<_>>());
        assert!(full.iter().zip(&blanked).any(|(a, b)| a.state.depth != b.state.depth), "the depth frames differ");
        let net = reader::open(ReaderKind::Paper, &BackendChoice::default(), 100, 3).unwrap();
        let predict = |t: &[Transition]| net.predict(&t.iter().collect::<Vec<_>>()).unwrap();
        assert_eq!(predict(&full), predict(&blanked));
    }

    /// On the report's data, each round is one epoch of the same steps, and
    /// a report refuses the result as a frame ceiling.
    #[test]
    fn a_side_run_on_the_report_data_trains_epochs_and_is_no_ceiling() {
        let settings = CeilingSettings {
            frame_size: 100,
            source: TrainingSource::ReportData { steps_per_scene: 20 },
            minibatch: 16,
            validation_steps: 8,
            test_steps: 8,
            patience: 5,
            max_rounds: 2,
            oracle_forks: 2,
            ..CeilingSettings::default()
        };
        let c = measure(&settings, &BackendChoice::default(), |_| {}).unwrap();
        assert_eq!(c.curve.iter().map(|r| r.steps_seen).collect::<Vec<_>>(), vec![60, 120]);
        let lines = c.table_lines();
        assert!(
            lines[0].starts_with("Pnet alone on the report's training data") && lines[0].contains("2 epochs"),
            "{}",
            lines[0]
        );
        assert!(!lines.iter().any(|l| l.starts_with("targets:")));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("side.json");
        std::fs::write(&path, serde_json::to_vec(&c).unwrap()).unwrap();
        let e = load_for(&path, 100, 1, 8).unwrap_err().to_string();
        assert!(e.contains("a side run, not a frame ceiling"), "{e}");
        // As a side run it loads for a report of the same training data, and only for one.
        assert_eq!(load_side_run(&path, 100, 1, 8, 20).unwrap(), c);
        let e = load_side_run(&path, 100, 1, 8, 4646).unwrap_err().to_string();
        assert!(e.contains("20 training steps per preset") && e.contains("4646"), "{e}");
        assert!(load_side_run(&path, 100, 2, 8, 20).unwrap_err().to_string().contains("data seed 2"));
        let committed =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/paper-report/frame-ceiling.json");
        let e = load_side_run(&committed, 198, 1, 560, 4646).unwrap_err().to_string();
        assert!(e.contains("a frame ceiling"), "{e}");
        // The committed side run is the paper profile's.
        let side =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/paper-report/pnet-adam/side-run.json");
        assert!(load_side_run(&side, 198, 1, 560, 4646).is_ok());
    }

    /// A label probe trains Pnet's outputs on the state's label: each output
    /// is "this label or not", so each one's majority guess is one minus its
    /// label's share; it prints its own table and is refused where event
    /// predictions are asked for.
    #[test]
    fn a_label_probe_reads_the_state_and_is_no_ceiling() {
        let settings = CeilingSettings {
            frame_size: 100,
            round_steps: 96,
            validation_steps: 16,
            test_steps: 16,
            max_rounds: 2,
            target: PnetTarget::Label,
            drawn_places: 2,
            ..CeilingSettings::default()
        };
        let c = measure(&settings, &BackendChoice::default(), |_| {}).unwrap();
        let drawn: Vec<(&str, usize)> = c
            .probe_reading_drawn
            .iter()
            .map(|(name, r)| (name.as_str(), r.read_as.iter().map(|x| x.steps).sum::<usize>()))
            .collect();
        assert_eq!(drawn, [("drawn-0", 16), ("drawn-1", 16)], "each drawn place's test steps, read");
        let share = |label: &str| {
            c.by_label.iter().find(|b| b.what == label).map_or(0, |b| b.steps) as f64 / c.test_steps as f64
        };
        for (j, label) in ["HS", "LTH", "H"].into_iter().enumerate() {
            assert!((c.majority.events[j] - (1.0 - share(label)).max(share(label))).abs() < 1e-9, "{label}: {c:?}");
        }
        // The most frequent triple is the most frequent label's.
        let most = ["W", "LTH", "H", "HS"].map(share).into_iter().fold(0.0, f64::max);
        assert!((c.majority.all - most).abs() < 1e-9, "{:?} {most}", c.majority);
        assert_eq!((c.oracle.all, c.label_and_action), (1.0, None));
        let reading = c.probe_reading.as_ref().expect("a probe says what it reads the states as");
        let read: usize = reading.read_as.iter().map(|r| r.as_label.iter().sum::<usize>()).sum();
        assert_eq!(read, c.test_steps);
        for r in &reading.read_as {
            let b = c.by_label.iter().find(|b| b.what == r.label).unwrap();
            assert_eq!(r.steps, b.steps, "{r:?}");
        }
        let by_place: usize =
            c.probe_reading_by_place.iter().map(|(_, r)| r.read_as.iter().map(|x| x.steps).sum::<usize>()).sum();
        assert_eq!((c.probe_reading_by_place.len(), by_place), (3, c.test_steps));
        // Every test state falls in one case, of the state's own label.
        let by_case: usize = c.probe_reading_by_case.iter().map(|r| r.steps).sum();
        assert_eq!(by_case, c.test_steps);
        for b in &c.by_label {
            let of_label: usize = c.probe_reading_by_case.iter().filter(|r| r.label == b.what).map(|r| r.steps).sum();
            assert_eq!(of_label, b.steps, "{}", b.what);
        }
        let lines = c.table_lines();
        assert!(lines.iter().any(|l| l.contains("ROC area")), "{lines:?}");
        assert!(lines.iter().any(|l| l.starts_with("reception: ROC area")), "{lines:?}");
        assert!(lines.iter().any(|l| l.starts_with("drawn-1: ROC area")), "{lines:?}");
        assert!(lines[0].starts_with("label probe:") && !lines.iter().any(|l| l.starts_with("targets:")), "{lines:?}");
        let curve = round_line(&c.curve[0], PnetTarget::Label);
        assert!(
            curve.contains("label read exactly") && curve.contains("H or not") && !curve.contains("smile"),
            "{curve}"
        );
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("probe.json");
        std::fs::write(&path, serde_json::to_vec(&c).unwrap()).unwrap();
        for e in [load_for(&path, 100, 1, 16).unwrap_err(), load_side_run(&path, 100, 1, 16, 20).unwrap_err()] {
            assert!(e.to_string().contains("a label probe"), "{e}");
        }
        let fixed = CeilingSettings { source: TrainingSource::ReportData { steps_per_scene: 4 }, ..settings };
        let e = measure(&fixed, &BackendChoice::default(), |_| {}).unwrap_err().to_string();
        assert!(e.contains("fresh steps only"), "{e}");
    }

    /// A small ceiling really trains and scores (the smallest frames the
    /// paper's net takes, two rounds).
    #[test]
    fn a_small_ceiling_trains_and_prints_its_table() {
        let settings = CeilingSettings {
            frame_size: 100,
            round_steps: 96,
            validation_steps: 16,
            test_steps: 16,
            patience: 5,
            max_rounds: 2,
            oracle_forks: 4,
            ..CeilingSettings::default()
        };
        let mut seen = Vec::new();
        let c = measure(&settings, &BackendChoice::default(), |r| seen.push(r.round)).unwrap();
        assert_eq!(seen, vec![1, 2]);
        assert_eq!(c.curve.len(), 2);
        assert!(c.curve[1].train_loss < c.curve[0].train_loss * 1.5);
        assert_eq!(c.test_steps, 48);
        assert!((0.0..=1.0).contains(&c.test.all) && c.oracle.all > 0.0);
        let told = c.label_and_action.expect("measured");
        assert!(told.all > 0.0 && told.all <= c.oracle.all + 0.05);
        assert!(c.table_lines().iter().any(|l| l.starts_with("| knowing only the label and the action")));
        assert!(c.table_lines().iter().any(|l| l.starts_with("| frame ceiling")));
        // Every test step is in one action's part, and every labelled one in one label's.
        assert_eq!(c.by_action.iter().map(|b| b.steps).sum::<usize>(), 48);
        assert_eq!(c.by_label.iter().map(|b| b.steps).sum::<usize>(), 48);
        assert!(c.table_lines().iter().any(|l| l.contains("by the evaluators' label") && l.contains(", majority ")));
        // Each part's majority guess: no triple is more frequent than its own
        // value of any one event, and each event's majority is at least half.
        for b in c.by_action.iter().chain(&c.by_label) {
            let m = b.majority.expect("measured");
            assert!(m.events.iter().all(|&e| e >= 0.5 && m.all <= e + 1e-12), "{b:?}");
        }
        // The oracle's figures per label cover the same labelled test states.
        let (pnet, oracle): (Vec<_>, Vec<_>) = (
            c.by_label.iter().map(|b| (b.what.clone(), b.steps)).collect(),
            c.by_label_ceilings.iter().map(|l| (l.what.clone(), l.states)).collect(),
        );
        assert_eq!(pnet, oracle);
        // Pooled back by their states, the labels' figures are the whole test set's.
        let n = c.by_label_ceilings.iter().map(|l| l.states).sum::<usize>() as f64;
        let mean = |f: &dyn Fn(&LabelCeiling) -> f64| {
            c.by_label_ceilings.iter().map(|l| l.states as f64 * f(l)).sum::<f64>() / n
        };
        assert!(
            (mean(&|l| l.oracle.all) - c.oracle.all).abs() < 1e-9,
            "{} vs {}",
            mean(&|l| l.oracle.all),
            c.oracle.all
        );
        assert!((mean(&|l| l.label_and_action.all) - told.all).abs() < 1e-9);
        assert!(c.table_lines().iter().any(|l| l.starts_with("the same labels, all three, hidden oracle")));
    }
}
