//! REPORT.md: the paper's tables with our numbers and the paper's side by
//! side, the settings, seeds and durations, and the figures.
//!
//! Every cell is `ours (paper)`; with several seeds ours is `mean ± sd`.
//! "Overall" is the micro average, the one the paper's overall cells fit
//! (`crate::confusion`); the macro average is an extra row.

use super::figures::{Figure, Figures};
use super::paper_values as paper;
use super::results::{mean_sd, MeanSd, ModelResult, ReportResults};
use crate::live::LiveTally;
use crate::protocol::ModelSpec;
use crate::protocol::Study;
use crate::test_set::PredictionSpread;
use hri_common::{Action, Events, NUM_ACTIONS};
use hri_learner::stats::EpisodeStats;
use std::fmt::Write;

fn num(m: Option<MeanSd>, digits: usize) -> String {
    match m {
        None => "-".into(),
        Some(MeanSd { mean, sd: Some(sd), .. }) => format!("{mean:.digits$} ± {sd:.digits$}"),
        Some(MeanSd { mean, .. }) => format!("{mean:.digits$}"),
    }
}

/// `m` times `k` (mean and spread).
fn scaled(m: MeanSd, k: f64) -> MeanSd {
    MeanSd { mean: m.mean * k, sd: m.sd.map(|s| s * k), n: m.n }
}

fn pct(m: Option<MeanSd>) -> String {
    num(m.map(|m| scaled(m, 100.0)), 1)
}

fn duration(seconds: f64) -> String {
    let s = seconds.round() as u64;
    match s {
        0..=59 => format!("{s} s"),
        60..=3599 => format!("{} min {:02} s", s / 60, s % 60),
        _ => format!("{} h {:02} min", s / 3600, (s % 3600) / 60),
    }
}

fn shares(v: [f64; NUM_ACTIONS]) -> String {
    Action::ALL
        .iter()
        .map(|a| format!("{} {:.0}%", a.short_name(), 100.0 * v[a.index()]))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The share of each action, averaged over seeds.
fn mean_shares(values: Vec<[f64; NUM_ACTIONS]>) -> [f64; NUM_ACTIONS] {
    std::array::from_fn(|i| mean_sd(values.iter().map(|v| Some(v[i]))).map_or(0.0, |m| m.mean))
}

struct Columns<'a> {
    r: &'a ReportResults,
}

impl Columns<'_> {
    /// A decision metric of a Table 2 column ("random" is the random policy).
    fn decision(
        &self,
        model: &str,
        mode: &str,
        f: impl Fn(&super::results::DecisionResult) -> Option<f64>,
    ) -> Option<MeanSd> {
        if model == "random" {
            self.r.random_over_seeds(|x| f(&x.decisions))
        } else {
            self.r.over_seeds(model, |m| m.decision(mode).and_then(&f))
        }
    }

    fn live(&self, model: &str, f: impl Fn(&LiveTally) -> Option<f64>) -> Option<MeanSd> {
        if model == "random" {
            self.r.random_over_seeds(|x| f(&LiveTally::sum(&x.live)))
        } else {
            self.r.over_seeds(model, |m| f(&m.live_total()))
        }
    }

    fn label(&self, model: &str) -> String {
        self.r.label(model)
    }
}

/// The whole REPORT.md.
pub fn render(r: &ReportResults, figures: &Figures) -> String {
    let c = Columns { r };
    let mut md = String::new();
    introduction(&mut md, r);
    let _ = writeln!(md, "## What it shows\n");
    policy_findings(&mut md, r, &c);
    pnet_findings(&mut md, r, &c);
    md.push('\n');

    settings(&mut md, r);
    ceilings(&mut md, r, &c);
    table1(&mut md, r);
    table2(&mut md, &c);
    table3(&mut md, &c);
    figure5(&mut md, &c);
    study(&mut md, &c, Study::RewardTable, "Figure 11a: the reward tables");
    study(&mut md, &c, Study::Penalty, "Figure 11b: the penalty sweep");
    training(&mut md, r);
    figures_section(&mut md, figures);
    md
}

/// The title, the run's settings and durations, and how to read the cells.
fn introduction(md: &mut String, r: &ReportResults) {
    let p = &r.profile;
    let seeds: Vec<String> = r.seeds.iter().map(|s| s.seed.to_string()).collect();
    let _ = writeln!(md, "# The paper's evaluation, reproduced on the simulated public place\n");
    let _ = writeln!(
        md,
        "Profile `{}`: {}x{} frames, {} episodes of {} x {} transition updates per model, training seeds {}, data seed {}, backend of this run `{}` (each model's in Training). \
         This run took {} (data {}, training {}, evaluation {}{}); each model's training time over all runs is in Training.\n",
        p.name,
        p.frame_size,
        p.frame_size,
        p.episodes,
        p.replays_per_episode,
        p.minibuffer_size,
        seeds.join(", "),
        p.data_seed,
        r.backend,
        duration(r.durations.total),
        duration(r.durations.data),
        duration(r.durations.training),
        duration(r.durations.evaluation),
        if r.durations.evaluation_measured > r.durations.evaluation + 1.0 {
            format!("; its results took {} to measure over all runs", duration(r.durations.evaluation_measured))
        } else {
            String::new()
        },
    );
    let protocol = crate::protocol::models();
    if r.models.len() < protocol.len() {
        let left_out: Vec<&str> =
            protocol.iter().filter(|m| r.spec(&m.name).is_none()).map(|m| m.name.as_str()).collect();
        let _ = writeln!(
            md,
            "**A partial run** (`--models`): {} of the protocol's {} models. Left out: {}; their cells are empty.\n",
            r.models.len(),
            protocol.len(),
            left_out.join(", ")
        );
    }
    if p.name == "quick" {
        let _ = writeln!(
            md,
            "> The `quick` profile exercises every table and plot in minutes. Its models see {} transition updates each \
             (the paper's: 280,000), so its numbers say little about what the method learns; see `docs/` for the `paper` profile.\n",
            p.episodes as usize * p.replays_per_episode * p.minibuffer_size
        );
    }
    let _ = writeln!(
        md,
        "Every cell is `ours (paper)`; with several seeds ours is the mean ± one standard deviation over training seeds \
         (a seed where a value is undefined, e.g. a handshake ratio without attempts, is left out of it). \
         \"Overall\" is the micro average: the four one-vs-rest tables added together. The paper does not name its average, \
         but its overall cells are the micro average of its rows (Table 3: FPR = FNR / 3). The macro average is an extra row.\n"
    );
}

/// What it shows of the policies, computed from the numbers below: F1, live reward and handshake ratio.
fn policy_findings(md: &mut String, r: &ReportResults, c: &Columns) {
    let p = &r.profile;
    let live_steps = p.live_steps_per_scene * r.live_scenes.len();
    let f1 = |m: &str| c.decision(m, if m == "random" { "random" } else { "G-D" }, |d| d.overall.f1);
    let reward = |m: &str| c.live(m, |t| Some(t.total_reward));
    let (im, d, rand) = (f1("qnet_im"), f1("qnet_d"), f1("random"));
    let diff = |a: Option<MeanSd>, b: Option<MeanSd>, digits: usize| match (a, b) {
        (Some(a), Some(b)) => format!("{:+.digits$}", a.mean - b.mean),
        _ => "-".into(),
    };
    let _ = writeln!(
        md,
        "- Test-set overall F1 (G-D): Qnet_im {}, Qnet_d {}, random {}. Qnet_im − Qnet_d = {}, Qnet_im − random = {}. \
         The paper: 0.968, 0.949, 0.238.",
        num(im, 3),
        num(d, 3),
        num(rand, 3),
        diff(im, d, 3),
        diff(im, rand, 3)
    );
    let (lim, ld, lr) = (reward("qnet_im"), reward("qnet_d"), reward("random"));
    let per600 = |m: Option<MeanSd>| num(m.map(|m| scaled(m, 600.0 / live_steps.max(1) as f64)), 1);
    let _ = writeln!(
        md,
        "- Live reward over {live_steps} steps ({} steps in each of {}): Qnet_im {}, Qnet_d {}, random {}; \
         per 600 steps, the paper's count, {}, {} and {}. Qnet_im − random = {}, Qnet_im − Qnet_d = {}. \
         The paper, over 600 steps: Qnet 66, random 17.",
        p.live_steps_per_scene,
        r.live_scenes.join(", "),
        num(lim, 1),
        num(ld, 1),
        num(lr, 1),
        per600(lim),
        per600(ld),
        per600(lr),
        diff(lim, lr, 1),
        diff(lim, ld, 1)
    );
    let ratio = |m: &str| c.live(m, |t| t.handshake_ratio());
    let _ = writeln!(
        md,
        "- Handshake ratio (live; `-`: no handshake attempted): Qnet_im {}, Qnet_d {}, random {}. The paper: 0.514, 0.481, 0.170.",
        num(ratio("qnet_im"), 3),
        num(ratio("qnet_d"), 3),
        num(ratio("random"), 3)
    );
}

/// What it shows of Pnet and the reward study: Pnet's accuracy, wait-hacking and how often #C = 0.
fn pnet_findings(md: &mut String, r: &ReportResults, c: &Columns) {
    let pnet_all = r.over_seeds("qnet_im", |m| m.pnet_test.as_ref().map(|a| a.all));
    let majority = r.over_seeds("qnet_im", |m| m.pnet_test.as_ref().map(|a| a.majority_all));
    let _ = writeln!(
        md,
        "- Pnet predicts all three events right on {}% of the test set, against {}% for always guessing the most common outcome. The paper: 88.9%. Its most frequent rounded prediction is made on {}% of the test transitions (Table 1).",
        pct(pnet_all),
        pct(majority),
        pct(r.over_seeds("qnet_im", |m| m.pnet_test.as_ref().map(|a| a.spread.top_rounded_share)))
    );
    let wait = |m: &str| r.over_seeds(m, |x| x.decision("G-D").map(|d| d.chosen_shares[0]));
    let _ = writeln!(
        md,
        "- Wait-hacking (paper 6.3.2): the share of W among the greedy test-set actions is {}% with penalty 1, {}% with 0.1 (Qnet_im) and {}% with 0.",
        pct(wait("penalty-1")),
        pct(wait("qnet_im")),
        pct(wait("penalty-0"))
    );
    // The penalty only acts where Pnet got all three events wrong (#C = 0): say how often that was.
    let c0_live = c.live("qnet_im", |t| Some(t.by_correct[0] as f64 / t.steps.max(1) as f64));
    let c0_train = r.over_seeds("qnet_im", |m| {
        let h = m.history.last()?;
        let n: u64 = h.reward_histogram.iter().map(|x| x.count).sum();
        let zero: u64 = h.reward_histogram.iter().filter(|x| (x.reward + 0.1).abs() < 1e-6).map(|x| x.count).sum();
        (n > 0).then(|| zero as f64 / n as f64)
    });
    let _ = writeln!(
        md,
        "- #C = 0 (all three events mispredicted, the only case the penalty sweep changes): {}% of Qnet_im's live steps, \
         {}% of the transitions Qnet_im replayed in its last episode.",
        pct(c0_live),
        pct(c0_train)
    );
}

/// The figures, and the decision sheets of Qnet_im.
fn figures_section(md: &mut String, figures: &Figures) {
    let _ = writeln!(md, "## Figures\n");
    figure_list(md, &figures.plots);
    let _ = writeln!(md, "### Decisions of Qnet_im on the test set (Figs. 6-10)\n");
    let _ = writeln!(md, "Right decisions, one per action where there is one (the paper's Figs. 6-9):\n");
    figure_list(md, &figures.correct);
    let _ = writeln!(md, "Wrong decisions (the paper's Fig. 10):\n");
    figure_list(md, &figures.incorrect);
}

/// Each figure as an image with its caption below it.
fn figure_list(md: &mut String, figures: &[Figure]) {
    for f in figures {
        let _ = writeln!(md, "![{}]({})\n\n{}\n", f.path, f.path, f.caption);
    }
}

fn settings(md: &mut String, r: &ReportResults) {
    let p = &r.profile;
    let _ = writeln!(md, "## Settings\n");
    let _ = writeln!(md, "| setting | here | paper |\n| --- | --- | --- |");
    let rows = [
        ("frame size", format!("{}", p.frame_size), "198"),
        ("training steps", format!("{}", r.train_data.iter().map(|s| s.steps).sum::<usize>()), "13,938"),
        ("test steps", format!("{}", r.test_data.iter().map(|s| s.steps).sum::<usize>()), "560"),
        (
            "live steps per policy",
            format!("{} per scene, {} scenes", p.live_steps_per_scene, r.live_scenes.len()),
            "600",
        ),
        ("episodes M", format!("{}", p.episodes), "14"),
        ("minibuffers per episode n", format!("{}", p.replays_per_episode), "10"),
        ("minibuffer size |B|", format!("{}", p.minibuffer_size), "2000"),
        ("minibatch |m|", "25".into(), "25"),
        ("Pnet SGD learning rate", format!("{}", p.pnet_lr), "0.00025"),
        ("Pnet's BCE over a minibatch", p.pnet_loss.name().into(), "sum (the author's code)"),
        (
            "reward rounding (every intrinsic model and the live reward)",
            p.rounding.name().into(),
            "one-decimal (\"rounded off to one significant figure\")",
        ),
        ("Qnet RMSprop learning rate", format!("{}", p.qnet_lr), "0.00025"),
        ("discount γ", "0.9".into(), "0.9"),
        ("training seeds", r.seeds.iter().map(|s| s.seed.to_string()).collect::<Vec<_>>().join(", "), "-"),
        ("data seed", format!("{}", p.data_seed), "-"),
    ];
    for (k, ours, theirs) in rows {
        let _ = writeln!(md, "| {k} | {ours} | {theirs} |");
    }
    let _ = writeln!(
        md,
        "\nTraining data: random-policy steps recorded in each scene, the same for every model (the paper's came from an \
         epsilon-greedy robot whose epsilon fell from 1 to about 0.55). Test set: random-policy steps with the evaluator's label, other arrivals. \
         Live runs: the same arrivals for every policy; each step is scored with the neutral table, under the rounding above, by the final Pnet of Qnet_im at the same seed.\n"
    );
    let _ = writeln!(md, "| data | steps | actions | events after a step (handshake, eye contact, smile) | evaluator labels |\n| --- | --- | --- | --- | --- |");
    for (kind, sources) in [("train", &r.train_data), ("test", &r.test_data)] {
        for s in sources {
            let ev = format!(
                "{:.0}%, {:.0}%, {:.0}%",
                100.0 * s.event_rates[0],
                100.0 * s.event_rates[1],
                100.0 * s.event_rates[2]
            );
            let labels = s.label_shares.map_or("-".into(), shares);
            let _ =
                writeln!(md, "| {kind}: {} | {} | {} | {ev} | {labels} |", s.source, s.steps, shares(s.action_shares));
        }
    }
    md.push('\n');
}

/// The oracle's section: the calibration of the test set's scenes, and each
/// model's greedy policy against the policy of its own objective.
fn ceilings(md: &mut String, r: &ReportResults, c: &Columns) {
    let Some(o) = &r.oracle else { return };
    let _ = writeln!(
        md,
        "## Ceilings: the oracle on the test set
"
    );
    let _ = writeln!(
        md,
        "The simulator encodes the paper's premise (6.3: people respond predictably to the fitting action; `docs/simulator.md`), \
         so this run checks our implementation of the method, not the premise. The oracle forked the hidden world of each of the {} \
         test states {} times per action ({:.1} s; `hri-sim oracle` prints the same per scene). Best possible accuracies are \
         cross-fitted (the likely outcome from half the forks, scored on the other half).\n",
        o.pooled.states, o.forks, o.seconds
    );
    for line in hri_sim::oracle::table::calibration_lines(&o.scenes) {
        let _ = writeln!(md, "{line}");
    }
    let _ = writeln!(
        md,
        "\nEach model's objective (its reward, rounding `{}`) has a best policy under a perfect predictor: the one-step \
         expected reward's best action (ties to W; Qnet maximises a discounted return, so it may differ where an action \
         changes the next states). Agreement: the share of test states where the model's fused greedy action is that policy's.\n",
        r.profile.rounding.name()
    );
    let _ = writeln!(
        md,
        "| model | oracle policy: F1 overall / macro | its choices W / LTH / H / HS | its handshake ratio | model's F1 overall | model's agreement with it |\n|{}",
        " --- |".repeat(6)
    );
    for spec in &r.models {
        let Some(p) = o.policy_of(spec) else { continue };
        let agreement = mean_sd(r.seeds.iter().filter_map(|s| s.model(&spec.name)).map(|m| m.oracle_agreement));
        let _ = writeln!(
            md,
            "| {} | {} / {} | {} | {} | {} | {} |",
            r.label(&spec.name),
            p.f1_micro().map_or("-".into(), |v| format!("{v:.3}")),
            p.f1_macro().map_or("-".into(), |v| format!("{v:.3}")),
            shares(p.shares),
            p.handshake_ratio.map_or("-".into(), |v| format!("{v:.3}")),
            num(c.decision(&spec.name, "G-D", |d| d.overall.f1), 3),
            pct(agreement),
        );
    }
    md.push('\n');
}

fn table1(md: &mut String, r: &ReportResults) {
    let _ = writeln!(md, "## Table 1: Pnet accuracy on the test set (%)\n");
    let _ = writeln!(
        md,
        "Pnet of Qnet_im after the last episode, predicting e(t+1) from s(t) and the test set's random a(t). The frame \
         ceiling is the paper's Pnet trained supervised with Adam on fresh random-policy steps until a validation set \
         stopped improving: what the frames let a Pnet learn. Knowing only the evaluators' label and the action (read \
         from what the frames show) is observable too; the oracle knows the hidden world.\n"
    );
    let best = |i: usize| {
        r.oracle.as_ref().map_or("-".to_string(), |o| {
            let b = &o.pooled.predictability.best;
            format!("{:.1}", 100.0 * if i == 0 { b.all } else { b.events[i - 1] })
        })
    };
    let label_and_action = |i: usize| {
        r.oracle.as_ref().map_or("-".to_string(), |o| {
            // One predictor per place, as the frames show which place it is.
            let places: Vec<_> = o.scenes.iter().map(|s| (s.states, s.predictability.label_and_action)).collect();
            let l = hri_sim::oracle::ceilings::weighted_by_states(&places);
            if l.all == 0.0 {
                return "-".to_string();
            }
            format!("{:.1}", 100.0 * if i == 0 { l.all } else { l.events[i - 1] })
        })
    };
    let frames = |i: usize| {
        r.frame_ceiling.as_ref().map_or("-".to_string(), |c| {
            format!("{:.1}", 100.0 * if i == 0 { c.test.all } else { c.test.events[i - 1] })
        })
    };
    let _ = writeln!(
        md,
        "| events | ours (paper) | always the most common outcome | frame ceiling (`hri-frame-ceiling`) | the label and the action only | best possible (the oracle) |\n| --- | --- | --- | --- | --- | --- |"
    );
    let get = |i: usize, majority: bool| {
        r.over_seeds("qnet_im", |m| {
            m.pnet_test.as_ref().map(|a| match (i, majority) {
                (0, false) => a.all,
                (0, true) => a.majority_all,
                (j, false) => a.per_event[j - 1],
                (j, true) => a.majority_per_event[j - 1],
            })
        })
    };
    for (i, name) in std::iter::once("all").chain(Events::NAMES).enumerate() {
        let _ = writeln!(
            md,
            "| {name} | {} ({}) | {} | {} | {} | {} |",
            pct(get(i, false)),
            paper::PNET_ACCURACY[i],
            pct(get(i, true)),
            frames(i),
            label_and_action(i),
            best(i)
        );
    }
    md.push('\n');
    if let Some(line) = side_run_line(r) {
        let _ = writeln!(md, "{line}\n");
    }
    pnet_spread(md, r);
    pnet_parts(md, r);
}

/// Every model's Pnet by the action taken and by the evaluators' label, all
/// three right, beside each part's own majority guess: the parts where a
/// Pnet reads the state stand above their majority, the others at it. This
/// is what says which consequences each model's reward could tell apart.
fn pnet_parts(md: &mut String, r: &ReportResults) {
    let with_parts: Vec<&ModelSpec> = r
        .models
        .iter()
        .filter(|spec| r.seeds.iter().any(|s| s.model(&spec.name).is_some_and(|m| m.pnet_parts.is_some())))
        .collect();
    if with_parts.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "Each model's Pnet on the test set, all three right, by the action taken and by the evaluators' label of the          state (mean over seeds; in brackets, that part's own majority guess: a part at its majority is not read).
"
    );
    let names: Vec<&str> = Action::ALL.iter().map(|a| a.short_name()).collect();
    let mut header = "| model's Pnet |".to_string();
    for by in ["after", "labelled"] {
        for name in &names {
            header.push_str(&format!(" {by} {name} |"));
        }
    }
    let _ = writeln!(
        md,
        "{header}
|{}",
        " --- |".repeat(1 + 2 * names.len())
    );
    for spec in with_parts {
        let mut row = format!("| {} |", r.label(&spec.name));
        for by_label in [false, true] {
            for name in &names {
                let part = |m: &ModelResult| {
                    let parts = m.pnet_parts.as_ref()?;
                    let list = if by_label { &parts.by_label } else { &parts.by_action };
                    list.iter().find(|b| b.what == *name).cloned()
                };
                let all = r.over_seeds(&spec.name, |m| part(m).map(|b| b.accuracy.all));
                let majority = r.over_seeds(&spec.name, |m| part(m).and_then(|b| b.majority).map(|a| a.all));
                row.push_str(&format!(" {} ({}) |", pct(all), pct(majority)));
            }
        }
        let _ = writeln!(md, "{row}");
    }
    md.push('\n');
}

/// The side run under Table 1: Pnet with Adam on this report's own training
/// data, which says whether the paper schedule or the data keeps our Pnet
/// under the frame ceiling.
fn side_run_line(r: &ReportResults) -> Option<String> {
    let side = r.pnet_side_run.as_ref()?;
    let a = &side.test;
    // Rounds count from 1; round 0 is "no round was best" (nothing scored).
    let seen = side.best_round.checked_sub(1).and_then(|i| side.curve.get(i)).map_or(0, |c| c.steps_seen);
    Some(format!(
        "Side run (`hri-frame-ceiling --report-data`, not the `paper` profile): the same architecture trained with \
         Adam (lr {}, minibatch {}) on this report's own training data reached {:.1} all three (handshake {:.1}, eye \
         contact {:.1}, smile {:.1}) at its best epoch, {} of {} ({} steps seen).",
        side.settings.adam.lr,
        side.settings.minibatch,
        100.0 * a.all,
        100.0 * a.events[0],
        100.0 * a.events[1],
        100.0 * a.events[2],
        side.best_round,
        side.curve.len(),
        seen
    ))
}

/// What Table 1's Pnet predicts, so that an accuracy equal to the majority
/// guess can be told apart from a Pnet that really predicts.
fn pnet_spread(md: &mut String, r: &ReportResults) {
    let _ = writeln!(
        md,
        "What it predicts: the mean predicted probability of each event and its standard deviation over the test transitions, beside how often the event happened.\n"
    );
    let _ = writeln!(
        md,
        "| event | mean prediction | sd over transitions | rate on the test set |\n| --- | --- | --- | --- |"
    );
    let get = |f: &dyn Fn(&PredictionSpread) -> f64| {
        num(r.over_seeds("qnet_im", |m| m.pnet_test.as_ref().map(|a| f(&a.spread))), 3)
    };
    for (j, name) in Events::NAMES.iter().enumerate() {
        let _ = writeln!(md, "| {name} | {} | {} | {} |", get(&|s| s.mean[j]), get(&|s| s.sd[j]), get(&|s| s.rate[j]));
    }
    md.push('\n');
    for seed in &r.seeds {
        if let Some(a) = seed.model("qnet_im").and_then(|m| m.pnet_test.as_ref()) {
            let triple: Vec<&str> =
                Events::NAMES.iter().zip(a.spread.top_rounded).filter_map(|(name, on)| on.then_some(*name)).collect();
            let triple = if triple.is_empty() { "no event".to_string() } else { triple.join(", ") };
            let _ = writeln!(
                md,
                "- Seed {}: its most frequent rounded prediction, {triple}, is made on {:.1}% of the test transitions.",
                seed.seed,
                100.0 * a.spread.top_rounded_share
            );
        }
    }
    md.push('\n');
}

fn table2(md: &mut String, c: &Columns) {
    let _ = writeln!(md, "## Table 2: F1 of the greedy action against the evaluator label\n");
    let header: Vec<String> = paper::F1_COLUMNS
        .iter()
        .map(|(m, mode)| if *m == "random" { "random".to_string() } else { format!("{} {mode}", c.label(m)) })
        .collect();
    let _ = writeln!(md, "| | {} |\n|{}", header.join(" | "), " --- |".repeat(header.len() + 1));
    for (row, name) in std::iter::once("overall").chain(Action::ALL.map(Action::short_name)).enumerate() {
        let cells: Vec<String> = paper::F1_COLUMNS
            .iter()
            .enumerate()
            .map(|(k, (m, mode))| {
                let v = c.decision(m, mode, |d| if row == 0 { d.overall.f1 } else { d.per_action[row - 1].f1 });
                format!("{} ({:.3})", num(v, 3), paper::F1[row][k])
            })
            .collect();
        let _ = writeln!(md, "| {name} | {} |", cells.join(" | "));
    }
    let ratio: Vec<String> = paper::F1_COLUMNS
        .iter()
        .map(|(m, mode)| match (paper::HANDSHAKE_RATIO.iter().find(|(n, _)| n == m), *mode) {
            (Some((_, theirs)), "G-D" | "random") => {
                format!("{} ({theirs:.3})", num(c.live(m, |t| t.handshake_ratio()), 3))
            }
            _ => "-".into(),
        })
        .collect();
    let _ = writeln!(md, "| handshake ratio (live) | {} |", ratio.join(" | "));
    let macro_f1: Vec<String> =
        paper::F1_COLUMNS.iter().map(|(m, mode)| num(c.decision(m, mode, |d| d.macro_average.f1), 3)).collect();
    let _ = writeln!(md, "| macro average (no paper value) | {} |", macro_f1.join(" | "));
    let weighted: Vec<String> =
        paper::F1_COLUMNS.iter().map(|(m, mode)| num(c.decision(m, mode, |d| d.weighted_f1), 3)).collect();
    let _ = writeln!(md, "| support-weighted average (no paper value) | {} |\n", weighted.join(" | "));
}

fn table3(md: &mut String, c: &Columns) {
    let _ = writeln!(md, "## Table 3: one-vs-rest rates of the fused (G-D) decisions (%)\n");
    let _ = writeln!(
        md,
        "| | Qnet_d TPR | TNR | FPR | FNR | Acc | Qnet_im TPR | TNR | FPR | FNR | Acc |\n|{}",
        " --- |".repeat(11)
    );
    for (row, name) in std::iter::once("overall").chain(Action::ALL.map(Action::short_name)).enumerate() {
        let mut cells = Vec::new();
        for (model, theirs) in [("qnet_d", &paper::CONFUSION_QNET_D), ("qnet_im", &paper::CONFUSION_QNET_IM)] {
            for k in 0..5 {
                let v = c.decision(model, "G-D", |d| {
                    let m = if row == 0 { d.overall } else { d.per_action[row - 1] };
                    [m.tpr, m.tnr, m.fpr, m.fnr, m.accuracy][k]
                });
                cells.push(format!("{} ({})", pct(v), theirs[row][k]));
            }
        }
        let _ = writeln!(md, "| {name} | {} |", cells.join(" | "));
    }
    let mut cells = Vec::new();
    for model in ["qnet_d", "qnet_im"] {
        for k in 0..5 {
            let v = c.decision(model, "G-D", |d| {
                let m = d.macro_average;
                [m.tpr, m.tnr, m.fpr, m.fnr, m.accuracy][k]
            });
            cells.push(format!("{} (-)", pct(v)));
        }
    }
    let _ = writeln!(md, "| macro average (no paper value) | {} |", cells.join(" | "));
    md.push('\n');
}

fn figure5(md: &mut String, c: &Columns) {
    let r = c.r;
    let _ = writeln!(md, "## Figure 5: reward over the live steps\n");
    let _ = writeln!(md, "Greedy (fused) policies and the random policy, {} steps in each scene; reward by the neutral table as the paper counts it. \
        The paper's totals are over {} steps.\n", r.profile.live_steps_per_scene, paper::LIVE_STEPS);
    let scenes = &r.live_scenes;
    let _ = writeln!(
        md,
        "| policy | {} | total (paper) | handshakes (successful / attempted) | actions | steps by #C = 0 / 1 / 2 / 3 |\n|{}",
        scenes.join(" | "),
        " --- |".repeat(scenes.len() + 5)
    );
    for m in ["qnet_im", "qnet_d", "random"] {
        if m != "random" && r.spec(m).is_none() {
            continue; // left out of a partial run (`--models`)
        }
        let per_scene: Vec<String> = (0..scenes.len())
            .map(|k| {
                let v = if m == "random" {
                    r.random_over_seeds(|x| x.live.get(k).map(|t| t.total_reward))
                } else {
                    r.over_seeds(m, |x| x.live.get(k).map(|t| t.total_reward))
                };
                num(v, 1)
            })
            .collect();
        let theirs = paper::LIVE_REWARD.iter().find(|(n, _)| *n == m).map_or("-".into(), |(_, v)| format!("{v}"));
        let totals: Vec<LiveTally> = if m == "random" {
            r.seeds.iter().map(|s| LiveTally::sum(&s.random.live)).collect()
        } else {
            r.seeds.iter().filter_map(|s| s.model(m)).map(ModelResult::live_total).collect()
        };
        let hs: Vec<String> =
            totals.iter().map(|t| format!("{} / {}", t.handshakes_successful, t.handshakes_attempted)).collect();
        let acts = mean_shares(totals.iter().map(|t| t.action_shares()).collect());
        let by_c: Vec<String> = totals.iter().map(|t| t.by_correct.map(|k| k.to_string()).join(" / ")).collect();
        let label = if m == "random" { "random".to_string() } else { c.label(m) };
        let _ = writeln!(
            md,
            "| {label} | {} | {} ({theirs}) | {} | {} | {} |",
            per_scene.join(" | "),
            num(c.live(m, |t| Some(t.total_reward)), 1),
            hs.join("; "),
            shares(acts),
            by_c.join("; ")
        );
    }
    md.push('\n');
}

fn study(md: &mut String, c: &Columns, study: Study, title: &str) {
    let r = c.r;
    let _ = writeln!(md, "## {title}\n");
    let _ = writeln!(
        md,
        "Each model's greedy fused action on the test set: F1, and how often it chooses each action (wait-hacking is a large W share); \
         live: total reward (neutral table, the reference Pnet) and the executed actions.\n"
    );
    let _ = writeln!(md, "| model | reward table (#C = 0, 1, 2, 3) | overall F1 | F1 W / LTH / H / HS | test-set choices | live reward | live actions |\n|{}", " --- |".repeat(7));
    let mut members: Vec<_> = r.models.iter().filter(|m| m.studies.contains(&study)).collect();
    if study == Study::Penalty {
        members.sort_by(|a, b| a.penalty.unwrap_or(0.0).total_cmp(&b.penalty.unwrap_or(0.0)));
    }
    for m in members {
        let table = match m.reward {
            hri_common::reward::RewardMode::Intrinsic { table, .. } => {
                table.by_correct.iter().map(|v| format!("{v}")).collect::<Vec<_>>().join(", ")
            }
            hri_common::reward::RewardMode::Direct => "direct".into(),
        };
        let per_action: Vec<String> =
            (0..NUM_ACTIONS).map(|i| num(c.decision(&m.name, "G-D", |d| d.per_action[i].f1), 2)).collect();
        let chosen = mean_shares(
            r.seeds
                .iter()
                .filter_map(|s| s.model(&m.name))
                .filter_map(|x| x.decision("G-D"))
                .map(|d| d.chosen_shares)
                .collect(),
        );
        let live = mean_shares(
            r.seeds.iter().filter_map(|s| s.model(&m.name)).map(|x| x.live_total().action_shares()).collect(),
        );
        let name = if m.name == "qnet_im" { "neutral (Qnet_im)".to_string() } else { m.label.clone() };
        let _ = writeln!(
            md,
            "| {name} | {table} | {} | {} | {} | {} | {} |",
            num(c.decision(&m.name, "G-D", |d| d.overall.f1), 3),
            per_action.join(" / "),
            shares(chosen),
            num(c.live(&m.name, |t| Some(t.total_reward)), 1),
            shares(live)
        );
    }
    md.push('\n');
}

/// Which backend trained which episodes, e.g. `candle-cpu 1-5, tch-cpu 6-14`.
fn backend_runs(history: &[EpisodeStats]) -> String {
    episode_runs(history, |h| h.backend.clone().unwrap_or_else(|| "not recorded".into()))
}

/// Where each episode's Pnet came from, e.g. `own 1-3, strict's tape 4-14`.
fn pnet_runs(history: &[EpisodeStats]) -> String {
    episode_runs(history, |h| match (&h.pnet_tape, h.pnet_loss) {
        (Some(from), _) => format!("{from}'s tape"),
        (None, Some(_)) => "own".into(),
        (None, None) => "none".into(),
    })
}

/// Each backend's median and fastest episode, e.g. `tch-cpu: 4 min 33 s, 4 min 27 s`.
/// The total of a long run mixes episodes that shared the machine with builds
/// and tests; the fastest is the nearest to an episode's cost on an idle one.
fn episode_times(history: &[EpisodeStats]) -> String {
    let mut by_backend: Vec<(String, Vec<f64>)> = Vec::new();
    for h in history {
        let name = h.backend.clone().unwrap_or_else(|| "not recorded".into());
        match by_backend.iter_mut().find(|(b, _)| *b == name) {
            Some((_, times)) => times.push(h.seconds),
            None => by_backend.push((name, vec![h.seconds])),
        }
    }
    let parts: Vec<String> = by_backend
        .into_iter()
        .map(|(name, mut times)| {
            times.sort_by(f64::total_cmp);
            let n = times.len();
            let median = if n % 2 == 1 { times[n / 2] } else { (times[n / 2 - 1] + times[n / 2]) / 2.0 };
            format!("{name}: {}, {}", duration(median), duration(times[0]))
        })
        .collect();
    if parts.is_empty() {
        "-".into()
    } else {
        parts.join("; ")
    }
}

/// Consecutive episodes with the same `label`, each run as `label from-to`.
fn episode_runs(history: &[EpisodeStats], label: impl Fn(&EpisodeStats) -> String) -> String {
    let mut runs: Vec<(String, u64, u64)> = Vec::new();
    for h in history {
        let name = label(h);
        match runs.last_mut() {
            Some((last, _, to)) if *last == name => *to = h.episode,
            _ => runs.push((name, h.episode, h.episode)),
        }
    }
    let runs: Vec<String> = runs
        .into_iter()
        .map(|(name, from, to)| if from == to { format!("{name} {from}") } else { format!("{name} {from}-{to}") })
        .collect();
    if runs.is_empty() {
        "-".into()
    } else {
        runs.join(", ")
    }
}

fn training(md: &mut String, r: &ReportResults) {
    let _ = writeln!(md, "## Training\n");
    let _ = writeln!(md, "| model | seed | episodes | transition updates | training time, all episodes | an episode: median, fastest | trained in this run | backend (episodes) | Pnet (episodes) | last episode: Pnet accuracy (replayed), mean reward, mean max-Q (G, D) |\n|{}", " --- |".repeat(10));
    for s in &r.seeds {
        for m in &s.models {
            let last = m.history.last();
            let transitions: u64 = m.history.iter().map(|h| h.transitions).sum();
            let summary = last.map_or("-".into(), |h| {
                format!(
                    "{}, {:.3}, {:.3} / {:.3}",
                    h.pnet_accuracy_all.map_or("-".into(), |a| format!("{:.1}%", 100.0 * a)),
                    h.mean_reward,
                    h.mean_max_q[0],
                    h.mean_max_q[1]
                )
            });
            let trained =
                if m.train_seconds > 0.0 { duration(m.train_seconds) } else { "no (checkpoints complete)".into() };
            let all_episodes: f64 = m.history.iter().map(|h| h.seconds).sum();
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                m.model,
                s.seed,
                m.history.len(),
                transitions,
                duration(all_episodes),
                episode_times(&m.history),
                trained,
                backend_runs(&m.history),
                pnet_runs(&m.history),
                summary
            );
        }
    }
    let _ = writeln!(
        md,
        "\nAn episode's time: the median and the fastest per backend. Some episodes shared the machine with builds or \
         tests and took longer, so the fastest is the nearest to an episode's cost on an idle machine.\n"
    );
    let _ = writeln!(
        md,
        "Pnet: `own` episodes trained the model's Pnet; `X's tape` episodes replayed what model X's Pnet did in that \
         episode instead of training the same Pnet again. The intrinsic models differ only in the reward table, and Pnet's \
         training reads neither the table nor Qnet, so on one machine's CPU the result is the same bit for bit (a test \
         checks it on both backends); a tape is replayed only after its settings, backend and thread count, episode, \
         starting Pnet and every minibatch's transitions are checked."
    );
    md.push('\n');
}

#[cfg(test)]
mod tests {
    use super::{backend_runs, episode_times, pnet_parts, pnet_runs, side_run_line};
    use hri_learner::stats::EpisodeStats;

    #[test]
    fn backend_runs_name_each_backend_with_its_episodes() {
        let episode = |e: u64, backend: Option<&str>| EpisodeStats {
            backend: backend.map(str::to_string),
            ..EpisodeStats::blank(e)
        };
        let history = vec![
            episode(1, None),
            episode(2, Some("candle-cpu")),
            episode(3, Some("candle-cpu")),
            episode(4, Some("tch-cpu-channels-last")),
        ];
        assert_eq!(backend_runs(&history), "not recorded 1, candle-cpu 2-3, tch-cpu-channels-last 4");
        assert_eq!(backend_runs(&[]), "-");
    }

    #[test]
    fn episode_times_give_each_backends_median_and_fastest() {
        let episode = |e: u64, seconds: f64, backend: &str| EpisodeStats {
            seconds,
            backend: Some(backend.to_string()),
            ..EpisodeStats::blank(e)
        };
        // candle: 3 episodes, median 500 s; tch: 4, median (270 + 280) / 2 = 275 s.
        let history = vec![
            episode(1, 600.0, "candle-cpu"),
            episode(2, 400.0, "candle-cpu"),
            episode(3, 500.0, "candle-cpu"),
            episode(4, 900.0, "tch-cpu"),
            episode(5, 270.0, "tch-cpu"),
            episode(6, 265.0, "tch-cpu"),
            episode(7, 280.0, "tch-cpu"),
        ];
        assert_eq!(episode_times(&history), "candle-cpu: 8 min 20 s, 6 min 40 s; tch-cpu: 4 min 35 s, 4 min 25 s");
        assert_eq!(episode_times(&[]), "-");
    }

    #[test]
    fn pnet_runs_say_which_episodes_replayed_a_tape() {
        let episode = |e: u64, loss: Option<f32>, tape: Option<&str>| EpisodeStats {
            pnet_loss: loss,
            pnet_tape: tape.map(str::to_string),
            ..EpisodeStats::blank(e)
        };
        let history = vec![
            episode(1, Some(0.6), None),
            episode(2, Some(0.5), Some("strict")),
            episode(3, Some(0.5), Some("strict")),
        ];
        assert_eq!(pnet_runs(&history), "own 1, strict's tape 2-3");
        assert_eq!(pnet_runs(&[episode(1, None, None)]), "none 1");
    }

    #[test]
    fn every_pnet_is_shown_by_action_and_by_label_beside_each_parts_majority() {
        use crate::report::results::{DecisionResult, ModelResult, RandomResult, SeedResult};
        use crate::test_set::{Breakdown, EventAccuracy, PnetParts};
        let part = |what: &str, all: f64, majority: f64| Breakdown {
            what: what.into(),
            steps: 10,
            accuracy: EventAccuracy { all, events: [all; 3] },
            majority: Some(EventAccuracy { all: majority, events: [majority; 3] }),
        };
        let seed = |seed: u64, h: f64| SeedResult {
            seed,
            models: vec![ModelResult {
                model: "qnet_im".into(),
                train_seconds: 0.0,
                history: vec![],
                pnet_test: None,
                pnet_parts: Some(PnetParts {
                    by_action: vec![part("W", 0.9, 0.9), part("H", h, 0.5)],
                    by_label: vec![part("H", 0.6, 0.6)],
                }),
                pnet_test_per_episode: vec![],
                decisions: vec![],
                live: vec![],
                live_reward_per_episode: vec![],
                oracle_agreement: None,
            }],
            random: RandomResult { decisions: DecisionResult::new("random", Default::default()), live: vec![] },
        };
        let mut r = crate::report::results::ReportResults::empty_for_tests();
        let mut md = String::new();
        pnet_parts(&mut md, &r);
        assert_eq!(md, "", "no model with a Pnet, no table");
        r.seeds = vec![seed(1, 0.7), seed(2, 0.8)];
        pnet_parts(&mut md, &r);
        let row = md.lines().find(|l| l.starts_with("| Qnet_im |")).unwrap_or_else(|| panic!("{md}"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        // cells[1] names the model; then after W, after LTH (no steps), after
        // H (two seeds), after HS, and labelled W, LTH, H, HS.
        assert_eq!(cells[2], "90.0 ± 0.0 (90.0 ± 0.0)", "{row}");
        assert_eq!(cells[3], "- (-)", "{row}");
        assert_eq!(cells[4], "75.0 ± 7.1 (50.0 ± 0.0)", "{row}");
        assert_eq!(cells[8], "60.0 ± 0.0 (60.0 ± 0.0)", "{row}");
        assert!(md.contains("| model's Pnet | after W | after LTH | after H | after HS | labelled W |"), "{md}");
    }

    #[test]
    fn a_side_run_is_printed_with_its_best_epoch() {
        let mut r = crate::report::results::ReportResults::empty_for_tests();
        assert_eq!(side_run_line(&r), None);
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/paper-report/pnet-adam/side-run.json");
        r.pnet_side_run = Some(crate::frame_ceiling::load_side_run(&path, 198, 1, 560, 4646).unwrap());
        let line = side_run_line(&r).unwrap();
        assert!(line.contains("reached 82.6 all three (handshake 98.9, eye contact 87.8, smile 89.6)"), "{line}");
        assert!(line.contains("best epoch, 16 of 24 (223008 steps seen)"), "{line}");
    }
}
