//! The report's figures: the plots (PNG) and contact sheets of Qnet_im's
//! right and wrong decisions on the test set (the paper's Figs. 6-10).

use super::paper_values;
use super::results::{MeanSd, ModelResult, ReportResults};
use crate::error::{io, EvalError, Result};
use crate::plot::{BarChart, BarSeries, Canvas, LineChart, LineSeries};
use crate::protocol::Study;
use hri_common::{Action, Step, NUM_ACTIONS};
use hri_sim::contact_sheet::contact_sheet_scaled;
use std::path::Path;

/// Frames in the decision sheets are shown at least this many pixels wide.
const SHEET_MIN_SIDE: usize = 150;
/// How many wrong decisions get a sheet.
const INCORRECT_SHEETS: usize = 4;

/// A figure written into the report folder.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Relative to the report folder, e.g. `figures/f1-per-action.png`.
    pub path: String,
    pub caption: String,
}

/// Every figure, by kind.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Figures {
    pub plots: Vec<Figure>,
    pub correct: Vec<Figure>,
    pub incorrect: Vec<Figure>,
}

fn action_groups(overall: bool) -> Vec<String> {
    let mut g: Vec<String> = Action::ALL.iter().map(|a| a.short_name().to_string()).collect();
    if overall {
        g.push("overall".into());
    }
    g
}

fn series(name: &str, cells: Vec<Option<MeanSd>>) -> BarSeries {
    BarSeries {
        name: name.to_string(),
        values: cells.iter().map(|c| c.map(|m| m.mean)).collect(),
        spread: cells.iter().map(|c| c.and_then(|m| m.sd)).collect(),
    }
}

/// F1 per action and overall of `model` in greedy `mode`, over seeds.
fn f1_cells(r: &ReportResults, model: &str, mode: &str) -> Vec<Option<MeanSd>> {
    let mut cells: Vec<Option<MeanSd>> =
        (0..NUM_ACTIONS).map(|i| r.over_seeds(model, |m| m.decision(mode).and_then(|d| d.per_action[i].f1))).collect();
    cells.push(r.over_seeds(model, |m| m.decision(mode).and_then(|d| d.overall.f1)));
    cells
}

fn share_cells(r: &ReportResults, model: &str) -> Vec<Option<MeanSd>> {
    (0..NUM_ACTIONS).map(|i| r.over_seeds(model, |m| m.decision("G-D").map(|d| d.chosen_shares[i]))).collect()
}

fn write(out: &Path, name: &str, canvas: &Canvas, caption: &str, figures: &mut Vec<Figure>) -> Result<()> {
    let path = format!("figures/{name}");
    canvas.write_png(&out.join(&path))?;
    figures.push(Figure { path, caption: caption.to_string() });
    Ok(())
}

/// A study's two panels: F1 per action, and the share of each greedy action.
fn study_figure(r: &ReportResults, study: Study, title: &str) -> Canvas {
    let mut members: Vec<_> = r.models.iter().filter(|m| m.studies.contains(&study)).collect();
    if study == Study::Penalty {
        members.sort_by(|a, b| a.penalty.unwrap_or(0.0).total_cmp(&b.penalty.unwrap_or(0.0)));
    }
    let label = |m: &crate::protocol::ModelSpec| match study {
        Study::Penalty => format!("penalty {}", m.penalty.unwrap_or(0.0)),
        _ if m.name == "qnet_im" => "neutral".to_string(),
        _ => m.label.clone(),
    };
    let f1 = BarChart {
        title: format!("{title}: F1 of the greedy G-D action against the evaluator"),
        y_label: "F1".into(),
        groups: action_groups(true),
        series: members.iter().map(|m| series(&label(m), f1_cells(r, &m.name, "G-D"))).collect(),
        range: (0.0, 1.0),
    };
    let shares = BarChart {
        title: format!("{title}: how often each action is chosen on the test set"),
        y_label: "share".into(),
        groups: action_groups(false),
        series: members.iter().map(|m| series(&label(m), share_cells(r, &m.name))).collect(),
        range: (0.0, 1.0),
    };
    Canvas::stack(&[f1.render(), shares.render()])
}

/// Writes every plot and decision sheet under `out/figures`.
pub fn write_figures(out: &Path, r: &ReportResults, test: &[Step], qnet_im_fused: &[Action]) -> Result<Figures> {
    let dir = out.join("figures").join("decisions");
    std::fs::create_dir_all(&dir).map_err(io(&dir))?;
    let mut figs = Figures::default();
    write(
        out,
        "reward-per-episode.png",
        &reward_per_episode_chart(r).render(),
        "Total reward (neutral table, scored by the final Qnet_im's Pnet) of the greedy policy in the three scenes after each episode, against the random policy (dashed).",
        &mut figs.plots,
    )?;
    write(out, "f1-per-action.png", &f1_per_action_chart(r).render(), "Table 2 as bars: F1 per action and overall (micro average, as the paper) of each model's greedy action, fused and per stream, and of the random policy.", &mut figs.plots)?;
    write(
        out,
        "reward-tables.png",
        &study_figure(r, Study::RewardTable, "Reward tables"),
        "Figure 11a: strict, neutral and kind tables; top F1, bottom the share of each greedy action (wait-hacking shows as a tall W bar).",
        &mut figs.plots,
    )?;
    write(
        out,
        "penalty-sweep.png",
        &study_figure(r, Study::Penalty, "Penalty sweep"),
        "Figure 11b: the #C = 0 penalty of the neutral table from 0 to 1; top F1, bottom the share of each greedy action.",
        &mut figs.plots,
    )?;
    write(
        out,
        "pnet-per-episode.png",
        &Canvas::stack(&[pnet_loss_chart(r).render(), pnet_accuracy_chart(r).render()]),
        "Pnet's training loss, and its accuracy (all three events right) on the replayed minibuffers and on the test set, after each episode; dashed: always guessing the test set's most common outcome, and the levels of Table 1 (the paper's Pnet; the frame ceiling and the hidden oracle where the report has them).",
        &mut figs.plots,
    )?;
    (figs.correct, figs.incorrect) = decision_sheets(out, test, qnet_im_fused)?;
    Ok(figs)
}

/// " (mean of N seeds{extra})" where the report has several seeds, else nothing.
fn mean_of_seeds(r: &ReportResults, extra: &str) -> String {
    let seeds = r.seeds.len();
    if seeds > 1 {
        format!(" (mean of {seeds} seeds{extra})")
    } else {
        String::new()
    }
}

/// `f` of `model` after each episode, averaged over seeds, as (episode, mean) points where defined.
fn per_episode(r: &ReportResults, model: &str, f: impl Fn(&ModelResult, usize) -> Option<f64>) -> Vec<(f64, f64)> {
    (0..r.profile.episodes as usize)
        .filter_map(|e| r.over_seeds(model, |m| f(m, e)).map(|v| ((e + 1) as f64, v.mean)))
        .collect()
}

/// A dashed level at `value` from episode 1 to episode `last`.
fn flat_line(name: &str, value: f64, last: f64) -> LineSeries {
    LineSeries { name: name.into(), points: vec![(1.0, value), (last, value)], dashed: true }
}

/// Figure 5 over episodes: total live reward after each episode, against the random policy.
fn reward_per_episode_chart(r: &ReportResults) -> LineChart {
    let mut lines = Vec::new();
    for name in ["qnet_im", "qnet_d"] {
        let points = per_episode(r, name, |m, e| m.live_reward_per_episode.get(e).copied());
        if !points.is_empty() {
            lines.push(LineSeries { name: r.label(name), points, dashed: false });
        }
    }
    if let Some(random) = r.random_over_seeds(|x| Some(crate::live::LiveTally::sum(&x.live).total_reward)) {
        lines.push(flat_line("random", random.mean, r.profile.episodes.max(1) as f64));
    }
    let steps = r.profile.live_steps_per_scene * r.live_scenes.len();
    LineChart {
        title: format!("Total intrinsic reward over {steps} live steps after each episode{}", mean_of_seeds(r, "")),
        x_label: "episode".into(),
        y_label: "reward".into(),
        series: lines,
        range: None,
    }
}

/// Table 2 as bars: F1 per action of each model's greedy modes and of the random policy.
fn f1_per_action_chart(r: &ReportResults) -> BarChart {
    let mut bars = Vec::new();
    for name in ["qnet_d", "qnet_im"] {
        let label = r.label(name);
        for mode in ["G-D", "G", "D"] {
            bars.push(series(&format!("{label} {mode}"), f1_cells(r, name, mode)));
        }
    }
    let mut random: Vec<Option<MeanSd>> =
        (0..NUM_ACTIONS).map(|i| r.random_over_seeds(|x| x.decisions.per_action[i].f1)).collect();
    random.push(r.random_over_seeds(|x| x.decisions.overall.f1));
    bars.push(series("random", random));
    BarChart {
        title: format!("F1 per action against the evaluator label (Table 2){}", mean_of_seeds(r, ", whiskers: one sd")),
        y_label: "F1".into(),
        groups: action_groups(true),
        series: bars,
        range: (0.0, 1.0),
    }
}

/// Qnet_im's Pnet: its training loss per episode.
fn pnet_loss_chart(r: &ReportResults) -> LineChart {
    LineChart {
        title: format!("Pnet (of Qnet_im): training BCE per episode{}", mean_of_seeds(r, "")),
        x_label: "episode".into(),
        y_label: "BCE".into(),
        series: vec![LineSeries {
            name: "training loss".into(),
            points: per_episode(r, "qnet_im", |m, e| m.history.get(e).and_then(|h| h.pnet_loss).map(f64::from)),
            dashed: false,
        }],
        range: None,
    }
}

/// Qnet_im's Pnet: its accuracy on the replayed data and the test set per
/// episode, with the levels Table 1 reads it against.
fn pnet_accuracy_chart(r: &ReportResults) -> LineChart {
    let pnet_line = |name: &str, f: &dyn Fn(&ModelResult, usize) -> Option<f64>, dashed: bool| LineSeries {
        name: name.into(),
        points: per_episode(r, "qnet_im", f),
        dashed,
    };
    // The levels Table 1 reads Pnet against, drawn flat over the episodes where they are known.
    let episodes = r.profile.episodes as f64;
    let mut levels = vec![flat_line("the paper's Pnet", paper_values::PNET_ACCURACY[0] / 100.0, episodes)];
    if let Some(c) = &r.frame_ceiling {
        levels.push(flat_line("frame ceiling", c.test.all, episodes));
    }
    if let Some(o) = &r.oracle {
        levels.push(flat_line("hidden oracle", o.pooled.predictability.best.all, episodes));
    }
    LineChart {
        title: "Pnet: all three events right, per episode".into(),
        x_label: "episode".into(),
        y_label: "accuracy".into(),
        series: [
            pnet_line(
                "replayed (training)",
                &|m, e| m.history.get(e).and_then(|h| h.pnet_accuracy_all).map(f64::from),
                false,
            ),
            pnet_line("test set", &|m, e| m.pnet_test_per_episode.get(e).map(|a| a.all), false),
            pnet_line("test set, majority guess", &|m, e| m.pnet_test_per_episode.get(e).map(|a| a.majority_all), true),
        ]
        .into_iter()
        .chain(levels)
        .collect(),
        range: Some((0.0, 1.0)),
    }
}

/// Figs. 6-10: contact sheets of Qnet_im's decisions, one right one per
/// action where there is one, and up to [`INCORRECT_SHEETS`] wrong ones.
fn decision_sheets(out: &Path, test: &[Step], qnet_im_fused: &[Action]) -> Result<(Vec<Figure>, Vec<Figure>)> {
    let label_of = |i: usize| test[i].label.expect("test steps are labelled");
    let mut correct = Vec::new();
    for a in Action::ALL {
        if let Some(i) = (0..test.len()).find(|&i| qnet_im_fused[i] == a && label_of(i) == a) {
            let name = format!("decisions/correct-{}.png", a.short_name());
            correct.push(sheet(out, &name, &test[i], i, qnet_im_fused[i])?);
        }
    }
    let pair = |i: usize| (qnet_im_fused[i], label_of(i));
    let wrong: Vec<usize> = (0..test.len()).filter(|&i| qnet_im_fused[i] != label_of(i)).collect();
    // One of each distinct (chosen, label) pair first, in test order; then any others.
    let mut picked: Vec<usize> = Vec::new();
    for &i in &wrong {
        if picked.len() < INCORRECT_SHEETS && !picked.iter().any(|&j| pair(j) == pair(i)) {
            picked.push(i);
        }
    }
    for &i in &wrong {
        if picked.len() < INCORRECT_SHEETS && !picked.contains(&i) {
            picked.push(i);
        }
    }
    let mut incorrect = Vec::new();
    for i in picked {
        let name = format!("decisions/incorrect-{i}.png");
        incorrect.push(sheet(out, &name, &test[i], i, qnet_im_fused[i])?);
    }
    Ok((correct, incorrect))
}

fn sheet(out: &Path, name: &str, step: &Step, i: usize, chosen: Action) -> Result<Figure> {
    let label = step.label.expect("test steps are labelled");
    let caption = vec![
        format!("Qnet_im (G-D): {}   evaluator: {}", chosen.short_name(), label.short_name()),
        format!("test state {i} (episode {} step {})", step.episode, step.index),
    ];
    let path = format!("figures/{name}");
    contact_sheet_scaled(&step.state, &caption, SHEET_MIN_SIDE)
        .write_png(&out.join(&path))
        .map_err(|e| EvalError::Png { path: out.join(&path), reason: e.to_string() })?;
    Ok(Figure {
        path,
        caption: format!(
            "Qnet_im chose {}, the evaluator {} (test state {i}).",
            chosen.short_name(),
            label.short_name()
        ),
    })
}
