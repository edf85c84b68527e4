//! The report command: runs the protocol end to end and writes a folder.
//!
//! ```text
//! OUT/
//! ├── REPORT.md         the tables, the paper's values beside ours, settings, seeds, durations
//! ├── results.json      every number the report shows ([`results::ReportResults`])
//! ├── profile.toml      the settings it ran with
//! ├── figures/          PNG plots, and decisions/ with contact sheets of right and wrong decisions
//! ├── evaluation/seed-<s>/   a record of each result measured ([`evaluation_record`])
//! └── models/<model>/seed-<s>/   each model's checkpoints (one per episode)
//! ```
//!
//! Pnet is trained once per seed where it can be: the intrinsic models
//! differ only in the reward table, so a later one replays the Pnet tape an
//! earlier one recorded ([`pnet_sharing`]); the Training table says which.
//!
//! Training resumes: a model whose checkpoints already hold every episode is
//! not trained again, and a model stopped mid-way continues from its last
//! episode, so a long `paper` run can span several sessions. The evaluation
//! resumes too: a result whose record was measured from the same weights and
//! settings is taken from it, anything else is measured from the checkpoints.
//!
//! What the evaluation reads at every episode (Qnet_im's Pnet on the test
//! set, the main study's Qnets live) is measured as soon as it can be: the
//! Pnet right after its episode, a Qnet's live runs once Qnet_im's last Pnet
//! (their reward) exists. The run state then keeps the measured file's digest
//! instead of the file, so it holds only the newest checkpoint of each model
//! besides what later models read ([`run_state`]).

pub mod ceilings;
pub mod evaluation_record;
pub mod figures;
pub mod markdown;
pub mod paper_values;
pub mod pnet_sharing;
pub mod results;
pub mod run_state;

use crate::data::{self, scene_seed, Purpose, SceneSteps};
use crate::error::{io, EvalError, Result};
use crate::frame_ceiling::FrameCeiling;
use crate::live::{live_evaluation, LiveTally};
use crate::nets::{load_pnet, load_qnet};
use crate::protocol::{models, ModelSpec, Profile};
use crate::test_set::{
    confusion, greedy_decisions, labels, pnet_accuracy, pnet_accuracy_by_part, random_decisions, PnetAccuracy,
    PnetParts,
};
use evaluation_record::{keep_digest, EvaluationRecords};
use hri_common::model::greedy::GreedyMode;
use hri_common::model::Pnet;
use hri_common::reward::{RewardMode, RewardTable};
use hri_common::{Action, Step};
use hri_learner::backend::{BackendChoice, LearnerBackend};
use hri_learner::checkpoint::{episode_dir, PNET_FILE, QNET_FILE};
use hri_learner::offline::{save_progress, start_trainer};
use hri_learner::replay_memory::{InMemoryReplay, ReplayMemory};
use hri_learner::LearnerError;
use hri_sim::oracle::objectives::agreement;
use hri_sim::place::SceneConfig;
use hri_sim::policy::{Policy, QnetPolicy, RandomPolicy};
use results::{DecisionResult, Durations, ModelResult, RandomResult, ReportResults, SeedResult, SourceSummary};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tracing::{info, info_span, warn};

/// What to run, and where the report goes.
#[derive(Debug, Clone)]
pub struct ReportRun {
    pub profile: Profile,
    pub out: PathBuf,
    /// Dataset folders to train on instead of the simulated recording.
    pub train_data: Vec<PathBuf>,
    /// Labelled dataset folders to test on instead of the simulated test set.
    pub test_data: Vec<PathBuf>,
    /// What the models train with (evaluation always runs the candle nets on the CPU).
    pub backend: BackendChoice,
    /// The protocol's models to run, by name; empty for all of them.
    pub models: Vec<String>,
    /// A folder to keep the run state in ([`run_state`]): the report folder
    /// is filled from it first and it is saved after every episode.
    pub state: Option<PathBuf>,
    /// The JSON `hri-frame-ceiling --json` wrote for this profile's test set:
    /// its figures stand beside Pnet's in Table 1.
    pub frame_ceiling: Option<PathBuf>,
    /// The JSON `hri-frame-ceiling --report-data N --json` wrote for this
    /// profile's training and test data: Pnet with Adam on the same data,
    /// printed under Table 1 as the side run.
    pub pnet_side_run: Option<PathBuf>,
}

/// Counts the report's stages so that progress lines say how far it is.
struct Progress {
    done: usize,
    of: usize,
    started: Instant,
}

impl Progress {
    /// The progress of `run` with `models` models, counted from `started`.
    fn for_run(run: &ReportRun, models: usize, started: Instant) -> Progress {
        let seeds = run.profile.seeds.len();
        let of = 1 + seeds * (2 * models + 1) + 1 + run.test_data.is_empty() as usize;
        Progress { done: 0, of, started }
    }

    fn stage(&mut self, what: &str) {
        self.done += 1;
        info!(
            stage = format!("{}/{}", self.done, self.of),
            elapsed_s = format!("{:.0}", self.started.elapsed().as_secs_f64()),
            "{what}"
        );
    }
}

/// The folder of `model`'s checkpoints at `seed`.
pub fn model_dir(out: &Path, model: &str, seed: u64) -> PathBuf {
    out.join("models").join(model).join(format!("seed-{seed}"))
}

/// Runs the whole protocol and writes the report folder; returns what it measured.
pub fn run_report(run: &ReportRun) -> Result<ReportResults> {
    let started = Instant::now();
    run.profile.validate()?;
    let specs = select_models(&run.models)?;
    let comparisons = read_comparisons(run)?;
    let span = info_span!("report", profile = %run.profile.name);
    let _enter = span.enter();
    prepare_report_folder(run, &specs)?;
    let mut progress = Progress::for_run(run, specs.len(), started);
    let data = record_data(run, &specs, &mut progress)?;
    let training = train_models(run, &specs, data.memory, &data.test, &mut progress)?;
    let evaluation = evaluate_models(run, &specs, &data.test, &training, &mut progress)?;
    let results = ReportResults {
        profile: run.profile.clone(),
        models: specs,
        backend: training.backend,
        train_data: data.train_summary,
        test_data: data.test.summary,
        live_scenes: data.test.live_scenes.iter().map(|s| s.name.clone()).collect(),
        seeds: evaluation.seeds,
        durations: Durations {
            data: data.seconds,
            training: training.seconds,
            evaluation: evaluation.seconds,
            evaluation_measured: evaluation.measured_seconds,
            total: 0.0,
        },
        oracle: data.test.oracle,
        frame_ceiling: comparisons.frame_ceiling,
        pnet_side_run: comparisons.pnet_side_run,
    };
    write_report(run, results, &data.test.steps, &evaluation.sheet_decisions, started, &mut progress)
}

/// The figures measured apart from the run that stand beside its Pnet in Table 1.
struct Comparisons {
    frame_ceiling: Option<FrameCeiling>,
    pnet_side_run: Option<FrameCeiling>,
}

/// Before any work, the comparisons: takes the run, gives the frame ceiling
/// and the Pnet side run it names, read now so that a wrong file is refused
/// before hours of work.
fn read_comparisons(run: &ReportRun) -> Result<Comparisons> {
    let profile = &run.profile;
    // Both were scored on the simulated test set, so neither stands beside a
    // Pnet scored on dataset folders.
    if let (Some(path), false) = (run.frame_ceiling.as_ref().or(run.pnet_side_run.as_ref()), run.test_data.is_empty()) {
        return Err(EvalError::Config(format!(
            "{}: scored on the simulated test set, so it cannot stand beside a Pnet tested on dataset folders",
            path.display()
        )));
    }
    let frame_ceiling = match &run.frame_ceiling {
        Some(path) => Some(crate::frame_ceiling::load_for(
            path,
            profile.frame_size,
            profile.data_seed,
            profile.test_steps_per_scene,
        )?),
        None => None,
    };
    let pnet_side_run = match &run.pnet_side_run {
        Some(path) if !run.train_data.is_empty() => {
            return Err(EvalError::Config(format!(
                "{}: a side run on the simulated training data cannot stand beside Pnet trained on dataset folders",
                path.display()
            )))
        }
        Some(path) => Some(crate::frame_ceiling::load_side_run(
            path,
            profile.frame_size,
            profile.data_seed,
            profile.test_steps_per_scene,
            profile.train_steps_per_scene,
        )?),
        None => None,
    };
    Ok(Comparisons { frame_ceiling, pnet_side_run })
}

/// Before the stages, the report folder: takes the run and its models, and
/// gives a folder restored from the run state, checked to hold models of
/// this run's training data, and holding the profile; the state then holds
/// what the folder does.
fn prepare_report_folder(run: &ReportRun, specs: &[ModelSpec]) -> Result<()> {
    std::fs::create_dir_all(&run.out).map_err(io(&run.out))?;
    if let Some(state) = &run.state {
        run_state::restore(state, &run.out)?;
    }
    check_training_data(run)?;
    let profile_path = run.out.join("profile.toml");
    std::fs::write(&profile_path, run.profile.to_toml()).map_err(io(&profile_path))?;
    if let Some(state) = &run.state {
        // What the report folder holds that the state does not yet (a run started without `--state`).
        run_state::save(&run.out, state, specs, &run.profile)?;
    }
    Ok(())
}

/// What every model trains and is tested on.
struct ReportData {
    train_summary: Vec<SourceSummary>,
    /// The training data, when some model still has episodes to train ([`training_data`]).
    memory: Option<InMemoryReplay>,
    test: TestSet,
    /// What recording the data and forking the oracle took.
    seconds: f64,
}

/// What the evaluation reads: the test set, the live scenes and the oracle.
struct TestSet {
    summary: Vec<SourceSummary>,
    steps: Vec<Step>,
    labels: Vec<Action>,
    /// The scenes the live runs play in.
    live_scenes: Vec<SceneConfig>,
    /// The hidden world of a simulated test set; None on dataset folders.
    oracle: Option<ceilings::ReportOracle>,
}

/// Stage 1, the data: takes the run and its models, gives the training data
/// (kept only where a model still trains), the test set and, on a simulated
/// test set, its oracle.
fn record_data(run: &ReportRun, specs: &[ModelSpec], progress: &mut Progress) -> Result<ReportData> {
    let profile = &run.profile;
    progress.stage("recording the training data and the test set");
    let t = Instant::now();
    let (train_summary, memory) = training_data(run, specs)?;
    let test = if run.test_data.is_empty() {
        data::simulate(profile.frame_size, profile.test_steps_per_scene, profile.data_seed, Purpose::Test)?
    } else {
        data::read_datasets(&run.test_data, profile.frame_size)?
    };
    let summary: Vec<SourceSummary> = test.iter().map(|s| SourceSummary::of(&s.source, &s.steps)).collect();
    let steps: Vec<Step> = test.into_iter().flat_map(|s| s.steps).collect();
    let labels = labels(&steps)?;
    let live_scenes = data::preset_scenes()?;
    let oracle = if run.test_data.is_empty() {
        progress.stage("forking the test set's hidden world (the oracle)");
        let o = ceilings::oracle_of_test_set(profile, specs, &steps)?;
        info!(seconds = format!("{:.1}", o.seconds), "oracle ready");
        Some(o)
    } else {
        None
    };
    let seconds = t.elapsed().as_secs_f64();
    info!(train = train_summary.iter().map(|s| s.steps).sum::<usize>(), test = steps.len(), "data ready");
    let test = TestSet { summary, steps, labels, live_scenes, oracle };
    Ok(ReportData { train_summary, memory, test, seconds })
}

/// What training every model gave.
struct Training {
    /// The seconds each (model, seed) trained in this run; 0 where its checkpoints were complete.
    seconds_by_model: HashMap<(String, u64), f64>,
    /// The backend's name.
    backend: String,
    seconds: f64,
}

/// Stage 2, training: takes the run, its models, the training data and the
/// test set, and trains every model at every seed, resuming what earlier runs
/// left; what each episode is evaluated on is measured as it becomes
/// measurable. Gives the seconds each took; the training data is dropped.
fn train_models(
    run: &ReportRun,
    specs: &[ModelSpec],
    memory: Option<InMemoryReplay>,
    test: &TestSet,
    progress: &mut Progress,
) -> Result<Training> {
    let t = Instant::now();
    let mut seconds_by_model = HashMap::new();
    let mut backend = String::new();
    for &seed in &run.profile.seeds {
        let mut ctx = EvalContext::new(run, seed, &test.live_scenes, &test.steps, &test.labels);
        for (k, spec) in specs.iter().enumerate() {
            progress.stage(&format!("training {} (seed {seed})", spec.name));
            let (secs, name) = train_model(run, spec, seed, memory.as_ref(), &specs[..k], &mut ctx, specs)?;
            seconds_by_model.insert((spec.name.clone(), seed), secs);
            backend = name;
        }
    }
    let seconds = t.elapsed().as_secs_f64();
    // At 198x198 the replay memory is about 10 GB; evaluation reads only the test set.
    drop(memory);
    Ok(Training { seconds_by_model, backend, seconds })
}

/// What evaluating every model gave.
struct Evaluation {
    seeds: Vec<SeedResult>,
    /// Qnet_im's fused decisions at the first seed, for the decision sheets.
    sheet_decisions: Vec<Action>,
    seconds: f64,
    /// What measuring the results took, in this run and the earlier ones whose records it took.
    measured_seconds: f64,
}

/// Stage 3, evaluation: takes the run, its models, the test set and the
/// training's seconds, and gives every model's and the random policy's
/// results at every seed, from the checkpoints.
fn evaluate_models(
    run: &ReportRun,
    specs: &[ModelSpec],
    test: &TestSet,
    training: &Training,
    progress: &mut Progress,
) -> Result<Evaluation> {
    let profile = &run.profile;
    let t = Instant::now();
    let mut seeds = Vec::new();
    let mut sheet_decisions = Vec::new();
    let mut measured_seconds = 0.0;
    for &seed in &profile.seeds {
        let mut ctx = EvalContext::new(run, seed, &test.live_scenes, &test.steps, &test.labels);
        if !ctx.find_reference()? {
            // Not there: the error names the checkpoint that is missing.
            final_file(&model_dir(&run.out, "qnet_im", seed), profile.episodes, PNET_FILE)?;
        }
        let mut results = Vec::new();
        for spec in specs {
            progress.stage(&format!("evaluating {} (seed {seed})", spec.name));
            let (mut r, fused) = ctx.evaluate_model(spec)?;
            r.oracle_agreement =
                test.oracle.as_ref().and_then(|o| o.policy_of(spec)).and_then(|p| agreement(&fused, &p.actions));
            if spec.name == "qnet_im" && seed == profile.seeds[0] {
                sheet_decisions = fused;
            }
            r.train_seconds = training.seconds_by_model.get(&(spec.name.clone(), seed)).copied().unwrap_or(0.0);
            results.push(r);
        }
        progress.stage(&format!("evaluating the random policy (seed {seed})"));
        let random = ctx.evaluate_random()?;
        seeds.push(SeedResult { seed, models: results, random });
        measured_seconds += ctx.records.measured_seconds();
    }
    Ok(Evaluation { seeds, sheet_decisions, seconds: t.elapsed().as_secs_f64(), measured_seconds })
}

/// The last stage, the report: takes the results, the test set's steps and
/// Qnet_im's decisions on them, and writes the figures, results.json and
/// REPORT.md; gives the results with the run's total duration.
fn write_report(
    run: &ReportRun,
    mut results: ReportResults,
    test_steps: &[Step],
    sheet_decisions: &[Action],
    started: Instant,
    progress: &mut Progress,
) -> Result<ReportResults> {
    progress.stage("writing figures and REPORT.md");
    let figures = figures::write_figures(&run.out, &results, test_steps, sheet_decisions)?;
    results.durations.total = started.elapsed().as_secs_f64();
    let json = serde_json::to_vec_pretty(&results).map_err(|e| EvalError::Config(format!("results.json: {e}")))?;
    let json_path = run.out.join("results.json");
    std::fs::write(&json_path, json).map_err(io(&json_path))?;
    let md_path = run.out.join("REPORT.md");
    std::fs::write(&md_path, markdown::render(&results, &figures)).map_err(io(&md_path))?;
    info!(report = %md_path.display(), total_s = format!("{:.0}", results.durations.total), "report written");
    if let Some(state) = &run.state {
        info!(
            state = %state.display(),
            "the run is complete: what the report shows is in its folder; take the run state out of the tree \
             (git rm -r), it stays in git history"
        );
    }
    Ok(results)
}

/// What a folder's models were trained on. Resuming checks the training
/// settings (`TrainConfig`) but those do not name the data, so this file does.
#[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct TrainingData {
    frame_size: usize,
    train_steps_per_scene: usize,
    data_seed: u64,
    train_data: Vec<PathBuf>,
}

/// Refuses to reuse a report folder whose models were trained on other data
/// (another data seed, recording length or dataset); records the data otherwise.
fn check_training_data(run: &ReportRun) -> Result<()> {
    let p = &run.profile;
    let now = TrainingData {
        frame_size: p.frame_size,
        train_steps_per_scene: p.train_steps_per_scene,
        data_seed: p.data_seed,
        train_data: run.train_data.clone(),
    };
    let path = run.out.join("training-data.json");
    if path.exists() {
        let text = std::fs::read(&path).map_err(io(&path))?;
        let before: TrainingData = serde_json::from_slice(&text)
            .map_err(|e| EvalError::Config(format!("{} is not readable: {e}", path.display())))?;
        if before != now {
            return Err(EvalError::Config(format!(
                "{} holds models trained on other data ({before:?}); this run asks for {now:?}: choose another --out",
                run.out.display()
            )));
        }
        return Ok(());
    }
    let json = serde_json::to_vec_pretty(&now).map_err(|e| EvalError::Config(e.to_string()))?;
    std::fs::write(&path, json).map_err(io(&path))
}

/// The protocol's models named in `names` (all for none), in protocol order.
/// Qnet_im is always among them: its final Pnet scores every live run.
fn select_models(names: &[String]) -> Result<Vec<ModelSpec>> {
    let all = models();
    if names.is_empty() {
        return Ok(all);
    }
    let known: Vec<&str> = all.iter().map(|m| m.name.as_str()).collect();
    if let Some(unknown) = names.iter().find(|n| !known.contains(&n.as_str())) {
        return Err(EvalError::Config(format!("no model {unknown:?} in the protocol; it has {}", known.join(", "))));
    }
    if !names.iter().any(|n| n == "qnet_im") {
        return Err(EvalError::Config(
            "the models must include qnet_im: its final Pnet scores every live run (Figure 5's counting)".into(),
        ));
    }
    Ok(all.into_iter().filter(|m| names.contains(&m.name)).collect())
}

/// The training data's summary and, when some selected model still has
/// episodes to train, the replay memory holding it. When every one is
/// complete (an evaluation-only run), the data is summarised one scene or
/// folder at a time and not kept: at 198x198 it is about 10 GB.
fn training_data(run: &ReportRun, specs: &[ModelSpec]) -> Result<(Vec<SourceSummary>, Option<InMemoryReplay>)> {
    let p = &run.profile;
    let complete =
        |spec: &ModelSpec, seed: u64| final_file(&model_dir(&run.out, &spec.name, seed), p.episodes, QNET_FILE).is_ok();
    let needed = p.seeds.iter().any(|&seed| specs.iter().any(|spec| !complete(spec, seed)));
    let mut summary = Vec::new();
    let mut kept = Vec::new();
    let mut visit = |scene: SceneSteps| -> Result<()> {
        summary.push(SourceSummary::of(&scene.source, &scene.steps));
        if needed {
            kept.push(scene);
        }
        Ok(())
    };
    if run.train_data.is_empty() {
        data::simulate_each(p.frame_size, p.train_steps_per_scene, p.data_seed, Purpose::Train, &mut visit)?;
    } else {
        data::read_each(&run.train_data, p.frame_size, &mut visit)?;
    }
    if !needed {
        info!("every selected model is trained: the training data is summarised, not kept");
        return Ok((summary, None));
    }
    let memory = replay_of(kept)?;
    info!(train = memory.len(), sampleable = memory.sampleable(), "replay memory ready");
    Ok((summary, Some(memory)))
}

/// Replay memory M holding every training step, each source its own stream.
fn replay_of(train: Vec<SceneSteps>) -> Result<InMemoryReplay> {
    let total: usize = train.iter().map(|s| s.steps.len()).sum();
    let mut memory = InMemoryReplay::new(total.max(1));
    for (k, source) in train.into_iter().enumerate() {
        for step in source.steps {
            memory.insert_from(k as u32, step)?;
        }
    }
    Ok(memory)
}

/// Trains `spec` at `seed` until the profile's episodes are done (resuming
/// its checkpoints); returns the seconds it took and the backend's name.
/// An intrinsic model replays the Pnet tape of an episode from one of the
/// models `before` it when one applies ([`pnet_sharing`]), and records its own otherwise.
fn train_model(
    run: &ReportRun,
    spec: &ModelSpec,
    seed: u64,
    memory: Option<&InMemoryReplay>,
    before: &[ModelSpec],
    ctx: &mut EvalContext,
    all: &[ModelSpec],
) -> Result<(f64, String)> {
    let _span = info_span!("train", model = %spec.name, seed).entered();
    let dir = model_dir(&run.out, &spec.name, seed);
    let config = run.profile.train_config(spec, seed);
    let (mut trainer, mut history, resumed) = start_trainer(&dir, &config, true, &run.backend)?;
    let backend = trainer.backend().name().to_string();
    if let Some(done) = resumed {
        info!(episodes_done = done, of = run.profile.episodes, "checkpoints found");
    }
    let intrinsic = matches!(spec.reward, RewardMode::Intrinsic { .. });
    let recorders: Vec<ModelSpec> =
        before.iter().filter(|m| matches!(m.reward, RewardMode::Intrinsic { .. })).cloned().collect();
    let t = Instant::now();
    let mut trained = 0;
    while trainer.progress().episodes_done < run.profile.episodes {
        trained += 1;
        // `training_data` keeps the memory whenever a selected model is incomplete.
        let memory = memory.ok_or_else(|| {
            EvalError::Config(format!("{} has episodes to train but no replay memory was kept", spec.name))
        })?;
        let found = if intrinsic { pnet_sharing::find_tape(&run.out, &recorders, seed, &trainer)? } else { None };
        let replayed = match found {
            Some((from, tape, pnet)) => {
                match trainer.learning_phase_replaying(memory, &tape, &pnet, &from) {
                    Ok(stats) => Some(stats),
                    // Refused before anything was stepped: train Pnet instead.
                    Err(LearnerError::TapeRefused(why)) => {
                        warn!(recorder = %from, why, "not replaying this Pnet tape");
                        None
                    }
                    Err(e) => return Err(e.into()),
                }
            }
            None => None,
        };
        let (stats, tape) = match replayed {
            Some(stats) => (stats, None),
            None if intrinsic => {
                let (stats, tape) = trainer.learning_phase_recording(memory)?;
                (stats, Some(tape))
            }
            None => (trainer.learning_phase(memory)?, None),
        };
        info!(
            episode = stats.episode,
            of = run.profile.episodes,
            seconds = format!("{:.1}", stats.seconds),
            pnet_accuracy = stats.pnet_accuracy_all.map(|a| format!("{a:.3}")).unwrap_or_else(|| "-".into()),
            pnet = stats.pnet_tape.as_ref().map_or(if intrinsic { "own" } else { "none" }, |from| from.as_str()),
            mean_reward = format!("{:.3}", stats.mean_reward),
            "episode trained"
        );
        history.push(stats);
        let ckpt = save_progress(&dir, &trainer, &config, &history)?;
        // After the checkpoint: a tape lost to a crash here only means a later
        // model trains this episode's Pnet itself.
        if let Some(tape) = tape {
            tape.save(&ckpt)?;
        }
        // Qnet_im's last Pnet, when it appears, makes every main-study Qnet's
        // live runs measurable, those of models trained before it too.
        let had_reference = ctx.reference.is_some();
        let models = if ctx.find_reference()? && !had_reference { all } else { std::slice::from_ref(spec) };
        for model in models {
            ctx.measure_trained_episodes(model)?;
        }
        if let Some(state) = &run.state {
            run_state::save(&run.out, state, models, &run.profile)?;
        }
    }
    // 0 says "nothing to train": the checkpoints were complete.
    Ok((if trained > 0 { t.elapsed().as_secs_f64() } else { 0.0 }, backend))
}

/// `file` in the checkpoint of episode `episodes` (the profile's last) in
/// `dir`: a folder trained further by an earlier run is evaluated where this
/// profile stops, not at its newest checkpoint.
fn final_file(dir: &Path, episodes: u64, file: &str) -> Result<PathBuf> {
    let ckpt = episode_dir(dir, episodes);
    if !ckpt.join(file).exists() {
        return Err(EvalError::Config(format!(
            "{} has no checkpoint of episode {episodes} to evaluate",
            dir.display()
        )));
    }
    Ok(ckpt.join(file))
}

/// The checkpoint files the evaluation reads at every episode of `spec`, not
/// only the last: Qnet_im's Pnet (Table 1 per episode) and, where the profile
/// runs them, the main study's Qnets (Figure 5's live reward per episode).
pub fn evaluated_every_episode(spec: &ModelSpec, profile: &Profile) -> Vec<&'static str> {
    let mut files = Vec::new();
    if spec.name == "qnet_im" {
        files.push(PNET_FILE);
    }
    if spec.studies.contains(&crate::protocol::Study::Main) && profile.live_every_episode {
        files.push(QNET_FILE);
    }
    files
}

/// What every evaluation at one seed shares.
struct EvalContext<'a> {
    run: &'a ReportRun,
    seed: u64,
    scenes: &'a [SceneConfig],
    test: &'a [Step],
    labels: &'a [Action],
    /// Qnet_im's final Pnet, the live runs' reward for every policy, once it
    /// is trained ([`EvalContext::find_reference`]).
    reference: Option<(Pnet, PathBuf)>,
    records: EvaluationRecords,
    /// (model, episode, with live runs) measured during this run's training.
    measured: std::cell::RefCell<std::collections::HashSet<(String, u64, bool)>>,
}

/// A model's results from its last checkpoint, as recorded.
#[derive(serde::Serialize, serde::Deserialize)]
struct FinalEvaluation {
    decisions: Vec<DecisionResult>,
    pnet_test: Option<PnetAccuracy>,
    /// The same Pnet by action and by label (None in records written before it was kept).
    #[serde(default)]
    pnet_parts: Option<PnetParts>,
    live: Vec<LiveTally>,
    /// The fused (G-D) decision on each test state, for the decision sheets.
    fused: Vec<Action>,
}

/// Refuses to measure `file` again where the run state kept only its digest.
fn gone_after_measuring(file: &Path) -> Result<()> {
    if file.exists() || !evaluation_record::digest_path(file).exists() {
        return Ok(());
    }
    Err(EvalError::Config(format!(
        "{} must be measured again (other settings, or a later Pnet to reward its live runs), but the run \
         state kept only its digest: a trimmed run cannot be extended; retrain that model (remove its folder)",
        file.display()
    )))
}

impl<'a> EvalContext<'a> {
    fn new(run: &'a ReportRun, seed: u64, scenes: &'a [SceneConfig], test: &'a [Step], labels: &'a [Action]) -> Self {
        let records = EvaluationRecords::new(&run.out, run.state.as_deref(), &run.profile, &run.test_data, seed);
        EvalContext { run, seed, scenes, test, labels, reference: None, records, measured: Default::default() }
    }

    /// Loads Qnet_im's final Pnet if it is trained; whether it is there.
    fn find_reference(&mut self) -> Result<bool> {
        if self.reference.is_none() {
            let dir = model_dir(&self.run.out, "qnet_im", self.seed);
            if let Ok(file) = final_file(&dir, self.run.profile.episodes, PNET_FILE) {
                self.reference = Some((load_pnet(&file)?, file));
            }
        }
        Ok(self.reference.is_some())
    }

    fn reference(&self) -> Result<(&Pnet, &Path)> {
        self.reference.as_ref().map(|(p, f)| (p, f.as_path())).ok_or_else(|| {
            EvalError::Config(format!("Qnet_im (seed {}) has no final Pnet: live runs need its reward", self.seed))
        })
    }

    /// Measures what `spec` is evaluated on at each trained episode before
    /// its last, where it can be measured now (see the module docs).
    fn measure_trained_episodes(&self, spec: &ModelSpec) -> Result<()> {
        let p = &self.run.profile;
        if evaluated_every_episode(spec, p).is_empty() {
            return Ok(());
        }
        let dir = model_dir(&self.run.out, &spec.name, self.seed);
        let with_live = self.reference.is_some();
        for episode in (1..p.episodes).take_while(|&e| episode_dir(&dir, e).exists()) {
            if self.measured.borrow_mut().insert((spec.name.clone(), episode, with_live)) {
                self.episode_figures(spec, episode, with_live)?;
            }
        }
        Ok(())
    }

    /// Table 1's Pnet accuracy and Figure 5's live reward of `spec` after
    /// `episode` (not its last), each where `spec` is evaluated on it; the
    /// live reward only `with_live`. A file measured keeps its digest, and
    /// the run state then need not keep the file.
    fn episode_figures(
        &self,
        spec: &ModelSpec,
        episode: u64,
        with_live: bool,
    ) -> Result<(Option<PnetAccuracy>, Option<f64>)> {
        let every_episode = evaluated_every_episode(spec, &self.run.profile);
        let ep = episode_dir(&model_dir(&self.run.out, &spec.name, self.seed), episode);
        let name = format!("{}-episode-{episode:04}", spec.name);
        let pnet_test = if every_episode.contains(&PNET_FILE) {
            let file = ep.join(PNET_FILE);
            let accuracy = self.records.measured(&format!("{name}-pnet"), &[&file], || {
                gone_after_measuring(&file)?;
                pnet_accuracy(&load_pnet(&file)?, self.test)
            })?;
            keep_digest(&file)?;
            Some(accuracy)
        } else {
            None
        };
        let live_reward = if every_episode.contains(&QNET_FILE) && with_live {
            let file = ep.join(QNET_FILE);
            let (_, reference_file) = self.reference()?;
            let reward = self.records.measured(&format!("{name}-live"), &[&file, reference_file], || {
                gone_after_measuring(&file)?;
                let (q, v) = load_qnet(&file)?;
                Ok(LiveTally::sum(&self.live(&mut QnetPolicy::new(q, v, 0.0, self.seed))?).total_reward)
            })?;
            keep_digest(&file)?;
            Some(reward)
        } else {
            None
        };
        Ok((pnet_test, live_reward))
    }

    fn live(&self, policy: &mut dyn Policy) -> Result<Vec<LiveTally>> {
        let p = &self.run.profile;
        let (reference, _) = self.reference()?;
        self.scenes
            .iter()
            .enumerate()
            .map(|(k, scene)| {
                let world_seed = scene_seed(p.data_seed, Purpose::Live, k);
                live_evaluation(
                    policy,
                    scene,
                    p.frame_size,
                    p.live_steps_per_scene,
                    world_seed,
                    reference,
                    &RewardTable::NEUTRAL,
                    p.rounding,
                )
            })
            .collect()
    }

    /// The model's results, and its fused (G-D) decision on each test state.
    fn evaluate_model(&self, spec: &ModelSpec) -> Result<(ModelResult, Vec<Action>)> {
        let p = &self.run.profile;
        let dir = model_dir(&self.run.out, &spec.name, self.seed);
        let last = final_file(&dir, p.episodes, QNET_FILE)?;
        let last = last.parent().expect("a checkpoint file is in a folder");
        let ckpt = hri_learner::checkpoint::load_checkpoint(last)?;
        let intrinsic = matches!(spec.reward, RewardMode::Intrinsic { .. });
        let (qnet_file, pnet_file) = (last.join(QNET_FILE), last.join(PNET_FILE));
        let (_, reference_file) = self.reference()?;
        let mut weights = vec![qnet_file.as_path(), reference_file];
        if intrinsic {
            weights.push(&pnet_file);
        }
        let last_eval = self.records.measured(&spec.name, &weights, || {
            let (qnet, version) = load_qnet(&qnet_file)?;
            let chosen = greedy_decisions(&qnet, self.test, self.seed)?;
            let decisions = GreedyMode::ALL
                .iter()
                .zip(&chosen)
                .map(|(mode, chosen)| DecisionResult::new(mode.label(), confusion(self.labels, chosen)))
                .collect();
            // GreedyMode::ALL starts with the fused mode.
            let [fused, _, _] = chosen;
            let (pnet_test, pnet_parts) = if intrinsic {
                let (accuracy, parts) = pnet_accuracy_by_part(&load_pnet(&pnet_file)?, self.test)?;
                (Some(accuracy), Some(parts))
            } else {
                (None, None)
            };
            let live = self.live(&mut QnetPolicy::new(qnet, version, 0.0, self.seed))?;
            Ok(FinalEvaluation { decisions, pnet_test, pnet_parts, live, fused })
        })?;

        let every_episode = evaluated_every_episode(spec, p);
        let mut pnet_test_per_episode = Vec::new();
        let mut live_reward_per_episode = Vec::new();
        for episode in 1..=p.episodes {
            if every_episode.is_empty() {
                break;
            }
            let (pnet_test, live_reward) = if episode == p.episodes {
                // The last episode's checkpoint is the one measured above.
                (
                    last_eval.pnet_test.clone().filter(|_| every_episode.contains(&PNET_FILE)),
                    Some(LiveTally::sum(&last_eval.live).total_reward).filter(|_| every_episode.contains(&QNET_FILE)),
                )
            } else {
                // At 198x198 these are most of a model's evaluation (14 test-set and
                // live runs); usually measured during training already.
                self.episode_figures(spec, episode, true)?
            };
            let pnet = pnet_test.as_ref().map_or("-".into(), |a| format!("{:.3}", a.all));
            let reward = live_reward.map_or("-".into(), |r| format!("{r:.1}"));
            info!(model = %spec.name, episode, of = p.episodes, pnet_test_all = pnet, live_reward = reward, "episode evaluated");
            pnet_test_per_episode.extend(pnet_test);
            live_reward_per_episode.extend(live_reward);
        }
        let result = ModelResult {
            model: spec.name.clone(),
            train_seconds: 0.0,
            history: ckpt.history,
            pnet_test: last_eval.pnet_test,
            pnet_parts: last_eval.pnet_parts,
            pnet_test_per_episode,
            decisions: last_eval.decisions,
            live: last_eval.live,
            live_reward_per_episode,
            oracle_agreement: None,
        };
        Ok((result, last_eval.fused))
    }

    fn evaluate_random(&self) -> Result<RandomResult> {
        let (_, reference_file) = self.reference()?;
        self.records.measured("random", &[reference_file], || {
            // Another stream than the models' tie-breaking, so the two never share draws.
            let chosen = random_decisions(self.test.len(), self.seed.wrapping_add(0x5241_4e44));
            let decisions = DecisionResult::new("random", confusion(self.labels, &chosen));
            let live = self.live(&mut RandomPolicy::new(self.seed))?;
            Ok(RandomResult { decisions, live })
        })
    }
}
