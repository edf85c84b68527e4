//! What a report run measured, as written to `results.json`: everything the
//! tables and plots are drawn from, per training seed, plus the aggregation
//! over seeds (mean and standard deviation).

use crate::confusion::{Confusion, OneVsRest};
use crate::live::LiveTally;
use crate::protocol::{models, ModelSpec, Profile};
use crate::test_set::{PnetAccuracy, PnetParts};
use hri_common::{Action, NUM_ACTIONS};
use hri_learner::stats::EpisodeStats;
use serde::{Deserialize, Serialize};

/// One action's one-vs-rest metrics (Tables 2-3); `None` where undefined.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActionMetrics {
    pub f1: Option<f64>,
    pub tpr: Option<f64>,
    pub tnr: Option<f64>,
    pub fpr: Option<f64>,
    pub fnr: Option<f64>,
    pub accuracy: Option<f64>,
    pub precision: Option<f64>,
}

impl ActionMetrics {
    fn of(o: &OneVsRest) -> ActionMetrics {
        ActionMetrics {
            f1: o.f1(),
            tpr: o.tpr(),
            tnr: o.tnr(),
            fpr: o.fpr(),
            fnr: o.fnr(),
            accuracy: o.accuracy(),
            precision: o.precision(),
        }
    }

    pub fn values(&self) -> [Option<f64>; 7] {
        [self.f1, self.tpr, self.tnr, self.fpr, self.fnr, self.accuracy, self.precision]
    }
}

/// The decisions of one policy (a model in one greedy mode, or random) on the test set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecisionResult {
    /// `G-D`, `G`, `D`, or `random`.
    pub mode: String,
    pub confusion: Confusion,
    /// W, LTH, H, HS.
    pub per_action: [ActionMetrics; NUM_ACTIONS],
    /// "Overall" as the paper computes it: the micro average (the four
    /// one-vs-rest tables added together; see `crate::confusion`).
    pub overall: ActionMetrics,
    /// Each metric's mean over the four actions (no paper value).
    pub macro_average: ActionMetrics,
    /// F1 averaged with each action weighted by how often it is the label.
    pub weighted_f1: Option<f64>,
    /// The share of states where the chosen action is the label.
    pub exact_accuracy: Option<f64>,
    /// How often each action was chosen, W..HS (wait-hacking shows here).
    pub chosen_shares: [f64; NUM_ACTIONS],
}

impl DecisionResult {
    pub fn new(mode: &str, confusion: Confusion) -> DecisionResult {
        let total = confusion.total().max(1) as f64;
        let chosen = |a: Action| (0..NUM_ACTIONS).map(|l| confusion.counts[l][a.index()]).sum::<u64>() as f64;
        let m = |f: fn(&OneVsRest) -> Option<f64>| confusion.macro_average(f);
        DecisionResult {
            mode: mode.to_string(),
            per_action: Action::ALL.map(|a| ActionMetrics::of(&confusion.one_vs_rest(a))),
            overall: ActionMetrics::of(&confusion.micro()),
            macro_average: ActionMetrics {
                f1: m(OneVsRest::f1),
                tpr: m(OneVsRest::tpr),
                tnr: m(OneVsRest::tnr),
                fpr: m(OneVsRest::fpr),
                fnr: m(OneVsRest::fnr),
                accuracy: m(OneVsRest::accuracy),
                precision: m(OneVsRest::precision),
            },
            weighted_f1: confusion.weighted_average(OneVsRest::f1),
            exact_accuracy: confusion.accuracy(),
            chosen_shares: Action::ALL.map(|a| chosen(a) / total),
            confusion,
        }
    }
}

/// A trained model's results at one seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelResult {
    pub model: String,
    /// Seconds spent training it in this run (0 when its checkpoints were already complete).
    pub train_seconds: f64,
    /// Per-episode training statistics (from the checkpoint, resumed episodes included).
    pub history: Vec<EpisodeStats>,
    /// Table 1 on the test set; `None` for Qnet_d, which trains no Pnet.
    pub pnet_test: Option<PnetAccuracy>,
    /// The same Pnet by the action taken and by the evaluators' label, each
    /// beside its part's majority guess (None for Qnet_d, and in results
    /// written before it was measured).
    #[serde(default)]
    pub pnet_parts: Option<PnetParts>,
    /// Table 1 after each episode (Qnet_im only).
    pub pnet_test_per_episode: Vec<PnetAccuracy>,
    /// G-D, G, D.
    pub decisions: Vec<DecisionResult>,
    /// Greedy (fused) live runs, one per scene.
    pub live: Vec<LiveTally>,
    /// Total live reward over all scenes after each episode (Qnet_im and Qnet_d, when the profile asks).
    pub live_reward_per_episode: Vec<f64>,
    /// The share of test states on which its fused greedy action is the
    /// oracle policy's for its own objective; `None` without an oracle.
    #[serde(default)]
    pub oracle_agreement: Option<f64>,
}

impl ModelResult {
    pub fn decision(&self, mode: &str) -> Option<&DecisionResult> {
        self.decisions.iter().find(|d| d.mode == mode)
    }

    pub fn live_total(&self) -> LiveTally {
        LiveTally::sum(&self.live)
    }
}

/// The random policy at one seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RandomResult {
    pub decisions: DecisionResult,
    pub live: Vec<LiveTally>,
}

/// Everything measured at one training seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedResult {
    pub seed: u64,
    pub models: Vec<ModelResult>,
    pub random: RandomResult,
}

impl SeedResult {
    pub fn model(&self, name: &str) -> Option<&ModelResult> {
        self.models.iter().find(|m| m.model == name)
    }
}

/// One data source's content: how many steps, and what they hold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SourceSummary {
    pub source: String,
    pub steps: usize,
    /// Executed actions, W..HS, as shares.
    pub action_shares: [f64; NUM_ACTIONS],
    /// Handshake, eye contact, smile after a step, as shares.
    pub event_rates: [f64; 3],
    /// Evaluator labels, W..HS, as shares (test sets).
    pub label_shares: Option<[f64; NUM_ACTIONS]>,
}

impl SourceSummary {
    pub fn of(source: &str, steps: &[hri_common::Step]) -> SourceSummary {
        let n = steps.len().max(1) as f64;
        let share = |f: &dyn Fn(&hri_common::Step) -> bool| steps.iter().filter(|s| f(s)).count() as f64 / n;
        let labelled = steps.iter().all(|s| s.label.is_some()) && !steps.is_empty();
        SourceSummary {
            source: source.to_string(),
            steps: steps.len(),
            action_shares: Action::ALL.map(|a| share(&|s| s.action == a)),
            event_rates: [share(&|s| s.events.handshake), share(&|s| s.events.eye_contact), share(&|s| s.events.smile)],
            label_shares: labelled.then(|| Action::ALL.map(|a| share(&|s| s.label == Some(a)))),
        }
    }
}

/// Wall times of the stages in this run, seconds.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Durations {
    pub data: f64,
    pub training: f64,
    pub evaluation: f64,
    /// What measuring the evaluation's results took, with those an earlier
    /// run measured and this one took from their records.
    #[serde(default)]
    pub evaluation_measured: f64,
    pub total: f64,
}

/// The whole report's measurements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReportResults {
    pub profile: Profile,
    pub models: Vec<ModelSpec>,
    pub backend: String,
    pub train_data: Vec<SourceSummary>,
    pub test_data: Vec<SourceSummary>,
    pub live_scenes: Vec<String>,
    pub seeds: Vec<SeedResult>,
    pub durations: Durations,
    /// The oracle's ceilings on the test set; `None` on recorded test data
    /// (no hidden world to fork) and in reports made before the oracle.
    #[serde(default)]
    pub oracle: Option<super::ceilings::ReportOracle>,
    /// The frame ceiling measured on the same test set (`hri-frame-ceiling`,
    /// given with `--frame-ceiling`); `None` when none was given.
    #[serde(default)]
    pub frame_ceiling: Option<crate::frame_ceiling::FrameCeiling>,
    /// Pnet with Adam on the report's own training data (`hri-frame-ceiling
    /// --report-data`, given with `--pnet-side-run`); `None` when none was given.
    #[serde(default)]
    pub pnet_side_run: Option<crate::frame_ceiling::FrameCeiling>,
}

/// Mean and (sample) standard deviation of the defined values; `None` when none is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanSd {
    pub mean: f64,
    /// `None` with a single value.
    pub sd: Option<f64>,
    pub n: usize,
}

pub fn mean_sd(values: impl IntoIterator<Item = Option<f64>>) -> Option<MeanSd> {
    let v: Vec<f64> = values.into_iter().flatten().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let sd = (n > 1).then(|| (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt());
    Some(MeanSd { mean, sd, n })
}

impl ReportResults {
    /// `f` of model `name` at every seed, aggregated.
    pub fn over_seeds(&self, name: &str, f: impl Fn(&ModelResult) -> Option<f64>) -> Option<MeanSd> {
        mean_sd(self.seeds.iter().map(|s| s.model(name).and_then(&f)))
    }

    /// `f` of the random policy at every seed, aggregated.
    pub fn random_over_seeds(&self, f: impl Fn(&RandomResult) -> Option<f64>) -> Option<MeanSd> {
        mean_sd(self.seeds.iter().map(|s| f(&s.random)))
    }

    pub fn spec(&self, name: &str) -> Option<&ModelSpec> {
        self.models.iter().find(|m| m.name == name)
    }

    /// How tables and plots name model `name`: as this run's specs do, or,
    /// for a model left out of the run (`--models`) whose cells show `-`,
    /// as the protocol does, so headers and legends read alike whichever
    /// models ran.
    pub fn label(&self, name: &str) -> String {
        let from = |specs: &[ModelSpec]| specs.iter().find(|s| s.name == name).map(|s| s.label.clone());
        from(&self.models).or_else(|| from(&models())).unwrap_or_else(|| name.to_string())
    }
}

#[cfg(test)]
impl ReportResults {
    /// A `quick` report of Qnet_im with nothing measured yet.
    pub(crate) fn empty_for_tests() -> ReportResults {
        ReportResults {
            profile: Profile::quick(),
            models: models().into_iter().filter(|m| m.name == "qnet_im").collect(),
            backend: String::new(),
            train_data: vec![],
            test_data: vec![],
            live_scenes: vec![],
            seeds: vec![],
            durations: Durations::default(),
            oracle: None,
            frame_ceiling: None,
            pnet_side_run: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Action::*;

    #[test]
    fn a_model_left_out_of_the_run_is_named_as_the_protocol_names_it() {
        let r = ReportResults::empty_for_tests();
        assert_eq!(r.label("qnet_im"), "Qnet_im");
        assert_eq!(r.label("qnet_d"), "Qnet_d");
        assert_eq!(r.label("no-such-model"), "no-such-model");
    }

    #[test]
    fn mean_and_spread_by_hand() {
        let m = mean_sd([Some(1.0), Some(3.0), None]).unwrap();
        assert_eq!((m.mean, m.n), (2.0, 2));
        assert!((m.sd.unwrap() - 2f64.sqrt()).abs() < 1e-12);
        let one = mean_sd([Some(0.5)]).unwrap();
        assert_eq!((one.mean, one.sd), (0.5, None));
        assert_eq!(mean_sd([None, None]), None);
    }

    #[test]
    fn decision_result_reads_shares_and_overall_from_the_confusion() {
        let mut c = Confusion::default();
        // Always Wait on 2 W-labelled and 2 HS-labelled states.
        for (l, a) in [(Wait, Wait), (Wait, Wait), (Handshake, Wait), (Handshake, Wait)] {
            c.add(l, a);
        }
        let d = DecisionResult::new("G-D", c);
        assert_eq!(d.chosen_shares, [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(d.exact_accuracy, Some(0.5));
        // W: tp 2, fp 2 -> F1 = 4 / 6; HS: tp 0, fn 2 -> F1 0; LTH and H never occur -> undefined.
        assert!((d.per_action[0].f1.unwrap() - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(d.per_action[3].f1, Some(0.0));
        assert_eq!((d.per_action[1].f1, d.per_action[2].f1), (None, None));
        assert!((d.macro_average.f1.unwrap() - 1.0 / 3.0).abs() < 1e-12);
        // Micro: 2 right of 4, so F1 = TPR = 0.5 and FPR = 0.5 / 3.
        assert_eq!((d.overall.f1, d.overall.tpr), (Some(0.5), Some(0.5)));
        assert!((d.overall.fpr.unwrap() - 0.5 / 3.0).abs() < 1e-12);
        assert!((d.weighted_f1.unwrap() - 1.0 / 3.0).abs() < 1e-12);
    }
}
