//! The oracle's figures as lines for a person: one block per scene, then
//! the calibration table across scenes with its targets.

use super::lone::LoneCase;
use super::targets::{check, check_handshake_ratio, GAP_OVER_MAJORITY_BEFORE};
use super::SceneOracle;
use hri_common::Action;

fn f3(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.3}"))
}

/// One scene's block.
pub fn scene_lines(o: &SceneOracle) -> Vec<String> {
    let mut out = predictability_lines(o);
    out.extend(response_lines(o));
    out.extend(wait_line(o));
    out.extend(lone_line(o));
    out.extend(policy_lines(o));
    out.push(label_shares_line(o));
    out
}

/// `n` as a percentage of `of`.
fn percent(n: usize, of: usize) -> f64 {
    100.0 * n as f64 / of as f64
}

/// The block's head: what can be predicted of the scene's events, overall and by label.
fn predictability_lines(o: &SceneOracle) -> Vec<String> {
    let p = &o.predictability;
    let mut out =
        vec![format!("{}: {} random-policy states, {} forks per state and action", o.scene, o.states, o.forks)];
    out.push(format!(
        "  best possible accuracy (majority guess): all three {:.3} ({:.3}), handshake {:.3} ({:.3}), eye contact {:.3} ({:.3}), smile {:.3} ({:.3})",
        p.best.all, p.majority.all, p.best.events[0], p.majority.events[0], p.best.events[1], p.majority.events[1],
        p.best.events[2], p.majority.events[2]
    ));
    let l = &p.label_and_action;
    out.push(format!(
        "  knowing only the evaluators' label and the action: all three {:.3}, handshake {:.3}, eye contact {:.3}, smile {:.3}",
        l.all, l.events[0], l.events[1], l.events[2]
    ));
    if !o.by_label.is_empty() {
        let parts: Vec<String> = o
            .by_label
            .iter()
            .map(|l| {
                format!("{} ({}) {:.3} / {:.3}", l.label.short_name(), l.states, l.best.all, l.label_and_action.all)
            })
            .collect();
        out.push(format!(
            "  by the evaluators' label, all three, best possible / the label and the action: {}",
            parts.join("; ")
        ));
    }
    out.push(format!(
        "  states in which some action's every event is below 0.05 or at least 0.95: {:.1}%",
        100.0 * p.confident_states
    ));
    let (seen, tried) = o.random_handshakes_seen;
    out.push(format!(
        "  random policy's handshake ratio: {:.3} expected over all states ({seen} of {tried} in the run itself)",
        o.random_handshake_ratio
    ));
    out
}

/// How people answer the label's own action: eye contact after it, and the
/// handshakes of the states labelled HS by the case of the person addressed.
fn response_lines(o: &SceneOracle) -> Vec<String> {
    let e = &o.eye_contact_after_label;
    let mut out = vec![format!(
        "  eye contact in the {} states labelled LTH, H or HS: {:.3} after that action, {:.3} after W ({:.1}x)",
        e.states,
        e.after_label,
        e.after_wait,
        e.ratio()
    )];
    let split = &o.handshake_split;
    out.push(format!(
        "  the {} states labelled HS: handshake rate after HS {:.3}; by the case of the person HS goes to:",
        split.labelled_hs,
        split.handshake_rate()
    ));
    for r in &split.rows {
        out.push(format!(
            "    {:<20} {:>4} states ({:>5.1}%), handshake rate {:.3}, certain either way in {}",
            r.case.name(),
            r.states,
            percent(r.states, split.labelled_hs.max(1)),
            r.handshake_rate,
            r.certain
        ));
    }
    out
}

/// What the people in view do in the states labelled W (none without such states).
fn wait_line(o: &SceneOracle) -> Option<String> {
    let waits = &o.wait_split;
    if waits.labelled_w == 0 {
        return None;
    }
    let rows: Vec<String> =
        waits.rows.iter().map(|r| format!("{} {:.1}%", r.name(), percent(r.states, waits.labelled_w))).collect();
    Some(format!("  the {} states labelled W, by what the people in view do: {}", waits.labelled_w, rows.join("; ")))
}

/// The states in which one person counts, standing far: their cases and how
/// much of them is known (none without such states).
fn lone_line(o: &SceneOracle) -> Option<String> {
    let lone = &o.lone_split;
    if lone.states == 0 {
        return None;
    }
    let rows: Vec<String> =
        lone.rows.iter().map(|(c, n)| format!("{} ({}) {n}", c.name(), c.label().short_name())).collect();
    Some(format!(
        "  the {} states in which one person counts, standing beyond 1.5 m: {}; H in {:.0}% of them, {:.0}% with their gaze known, {:.0}% with what they do known",
        lone.states,
        rows.join(", "),
        100.0 * lone.h_share(),
        100.0 * lone.share(|c| c != LoneCase::FreeLooking),
        100.0 * lone.share(|c| !matches!(c, LoneCase::Busy(_)))
    ))
}

/// The table of each reward's best policy, then where the neutral one-decimal
/// policy and the evaluators part.
fn policy_lines(o: &SceneOracle) -> Vec<String> {
    let mut out = vec![format!(
        "  {:<22} {:>28} | {:>6} | {:>23} | {:>5} {:>5} | {:>8}",
        "best policy of",
        "expected reward W / LTH / H / HS",
        "best",
        "its actions W/LTH/H/HS",
        "F1",
        "macro",
        "HS ratio"
    )];
    for q in &o.policies {
        let v = q.mean_value.map(|v| format!("{v:+.3}")).join(" ");
        let shares = q.shares.map(|s| format!("{:.0}%", 100.0 * s)).join(" ");
        out.push(format!(
            "  {:<22} {:>28} | {:>+6.3} | {:>23} | {:>5} {:>5} | {:>8}",
            q.name,
            v,
            q.mean_best,
            shares,
            f3(q.f1_micro()),
            f3(q.f1_macro()),
            f3(q.handshake_ratio)
        ));
    }
    if let Some(q) = o.policies.iter().find(|q| q.name == "neutral, one-decimal") {
        // counts[label][chosen]: where the premise's policy and the evaluators part.
        let rows: Vec<String> = Action::ALL
            .iter()
            .map(|l| {
                let c = q.confusion.counts[l.index()];
                format!("{} -> {} {} {} {}", l.short_name(), c[0], c[1], c[2], c[3])
            })
            .collect();
        out.push(format!("  neutral, one-decimal: labelled -> chosen W LTH H HS: {}", rows.join("; ")));
    }
    out
}

/// The share of each label among the evaluators' labels.
fn label_shares_line(o: &SceneOracle) -> String {
    let labels: Vec<String> = Action::ALL
        .iter()
        .map(|a| {
            let n = o.labels.iter().filter(|l| *l == a).count();
            format!("{} {:.0}%", a.short_name(), percent(n, o.labels.len().max(1)))
        })
        .collect();
    format!("  evaluator labels: {}", labels.join(", "))
}

/// The calibration table: every target, scene by scene, met or not; then
/// the honest check of the paper's hypothesis (the neutral oracle's F1).
pub fn calibration_lines(oracles: &[SceneOracle]) -> Vec<String> {
    let mut out = Vec::new();
    let names: Vec<&str> = oracles.iter().map(|o| o.scene.as_str()).collect();
    out.push(format!("| figure | {} | target |", names.join(" | ")));
    out.push(format!("|{}", " --- |".repeat(names.len() + 2)));
    let checks: Vec<_> = oracles.iter().map(check).collect();
    for (row, first) in checks.first().map(|c| c.iter().enumerate().collect::<Vec<_>>()).unwrap_or_default() {
        let cells: Vec<String> = checks
            .iter()
            .map(|c| format!("{:.3}{}", c[row].value, if c[row].met { "" } else { " (not met)" }))
            .collect();
        out.push(format!("| {} | {} | {} |", first.figure, cells.join(" | "), first.target));
    }
    let gaps: Vec<String> =
        oracles.iter().map(|o| format!("{:.3}", o.predictability.best.all - o.predictability.majority.all)).collect();
    out.push(format!(
        "| best possible minus majority guess, all three | {} | printed, not held (the calibration asked ≥ {GAP_OVER_MAJORITY_BEFORE}; docs/simulator.md) |",
        gaps.join(" | ")
    ));
    let ratios: Vec<String> = oracles.iter().map(|o| format!("{:.3}", o.random_handshake_ratio)).collect();
    out.push(format!("| random policy's handshake ratio | {} | (over the places, below) |", ratios.join(" | ")));
    let pooled = check_handshake_ratio(oracles);
    let mut cells = vec![format!("{:.3}{}", pooled.value, if pooled.met { "" } else { " (not met)" })];
    cells.resize(oracles.len(), String::new());
    out.push(format!("| {} | {} | {} |", pooled.figure, cells.join(" | "), pooled.target));
    for name in ["neutral, half", "direct"] {
        let cells: Vec<String> =
            oracles.iter().map(|o| f3(o.policies.iter().find(|q| q.name == name).and_then(|q| q.f1_micro()))).collect();
        out.push(format!(
            "| F1 (micro) of the {name} oracle policy against the labels | {} | none (the paper: Qnet_im 0.968, Qnet_d 0.949, random 0.238) |",
            cells.join(" | ")
        ));
    }
    let met = checks.iter().flatten().filter(|c| c.met).count() + pooled.met as usize;
    out.push(format!("\n{met} of {} targets met.", checks.iter().map(|c| c.len()).sum::<usize>() + 1));
    out
}
