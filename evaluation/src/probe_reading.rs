//! How much of the evaluators' label a label probe reads, beyond
//! "read exactly": a probe whose output for a rare label never passes 0.5
//! may still rank that label's states above the others (it reads the cue,
//! but not surely enough), or not at all (the frames do not show it). Per
//! output, the area under its ROC curve tells the two apart (0.5: no
//! reading; 1.0: every state of the label above every other); per label,
//! what the probe reads the states as shows where they go.

use hri_common::{Action, NUM_EVENTS};
use serde::{Deserialize, Serialize};

/// The labels a probe has an output for, in output order (W has none).
pub const PROBE_OUTPUTS: [Action; NUM_EVENTS] = [Action::Handshake, Action::LookTowardsHuman, Action::WaveHand];

/// What a probe's outputs say of the test states.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProbeReading {
    /// Per output (HS, LTH, H): the area under the ROC curve of the output
    /// against "the state's label is this one" (None where the test set
    /// has no state of the label, or only such states).
    pub auc: [Option<f64>; NUM_EVENTS],
    /// Per output: its mean in the states of its label, and in the others.
    pub mean_in: [f64; NUM_EVENTS],
    pub mean_out: [f64; NUM_EVENTS],
    /// Per label of the test states (W, LTH, H, HS), how many the probe read
    /// as W, LTH, H and HS.
    pub read_as: Vec<ReadAs>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReadAs {
    pub label: String,
    pub steps: usize,
    /// Counts in [`Action::ALL`]'s order (W, LTH, H, HS).
    pub as_label: [usize; 4],
}

/// The label a probe's outputs name: the most engaging one above 0.5 (the
/// evaluators' own order: HS, then LTH, then H), W when none is.
pub fn read_label(outputs: &[f32; NUM_EVENTS]) -> Action {
    PROBE_OUTPUTS.iter().zip(outputs).find(|(_, &p)| p >= 0.5).map_or(Action::Wait, |(&a, _)| a)
}

impl ProbeReading {
    /// From a probe's outputs on the test states and their labels.
    pub fn of(outputs: &[[f32; NUM_EVENTS]], labels: &[Action]) -> ProbeReading {
        assert_eq!(outputs.len(), labels.len(), "one output triple per labelled state");
        let mut auc = [None; NUM_EVENTS];
        let (mut mean_in, mut mean_out) = ([0.0; NUM_EVENTS], [0.0; NUM_EVENTS]);
        for (j, &label) in PROBE_OUTPUTS.iter().enumerate() {
            let scores = |is: bool| -> Vec<f64> {
                outputs.iter().zip(labels).filter(|(_, &l)| (l == label) == is).map(|(o, _)| o[j] as f64).collect()
            };
            let (pos, neg) = (scores(true), scores(false));
            auc[j] = area_under_roc(&pos, &neg);
            mean_in[j] = mean(&pos);
            mean_out[j] = mean(&neg);
        }
        let read_as = Action::ALL
            .iter()
            .filter_map(|&label| {
                let mut as_label = [0; 4];
                let mut steps = 0;
                for (o, _) in outputs.iter().zip(labels).filter(|(_, &l)| l == label) {
                    as_label[read_label(o).index()] += 1;
                    steps += 1;
                }
                (steps > 0).then(|| ReadAs { label: label.short_name().to_string(), steps, as_label })
            })
            .collect();
        ProbeReading { auc, mean_in, mean_out, read_as }
    }

    /// The lines a person reads under the probe's table.
    pub fn lines(&self) -> Vec<String> {
        let mut out =
            vec!["| output | ROC area (0.5: not read) | mean in its label's states | mean in the others |".into()];
        out.push("| --- | --- | --- | --- |".into());
        for (j, label) in PROBE_OUTPUTS.iter().enumerate() {
            let auc = self.auc[j].map_or("-".to_string(), |a| format!("{a:.3}"));
            out.push(format!("| {} | {auc} | {:.3} | {:.3} |", label.short_name(), self.mean_in[j], self.mean_out[j]));
        }
        out.push("| label of the state (steps) | read as W | read as LTH | read as H | read as HS |".into());
        out.push("| --- | --- | --- | --- | --- |".into());
        for r in &self.read_as {
            let cells: Vec<String> = r.as_label.iter().map(|k| k.to_string()).collect();
            out.push(format!("| {} ({}) | {} |", r.label, r.steps, cells.join(" | ")));
        }
        out
    }

    /// One line: each output's ROC area, and what each label's states are read as.
    pub fn summary(&self) -> String {
        let areas: Vec<String> = PROBE_OUTPUTS
            .iter()
            .zip(&self.auc)
            .map(|(l, a)| format!("{} {}", l.short_name(), a.map_or("-".to_string(), |a| format!("{a:.3}"))))
            .collect();
        let reads: Vec<String> = self
            .read_as
            .iter()
            .map(|r| {
                let cells: Vec<String> = r.as_label.iter().map(|k| k.to_string()).collect();
                format!("{} ({}) {}", r.label, r.steps, cells.join("/"))
            })
            .collect();
        format!("ROC area {}; read as W/LTH/H/HS: {}", areas.join(", "), reads.join(", "))
    }
}

/// What a probe read in the test states of one case (what their label
/// rests on: `hri_sim::oracle::cases`), and how far apart it holds them from
/// each output's own label: a free person's H from a talker's W, say.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseReading {
    pub case: String,
    /// The evaluators' label of the case's states.
    pub label: String,
    pub steps: usize,
    /// Counts in [`Action::ALL`]'s order (W, LTH, H, HS).
    pub as_label: [usize; 4],
    /// Per output (HS, LTH, H): its mean in the case's states.
    pub mean: [f64; NUM_EVENTS],
    /// Per output: the area under the ROC curve of the output between the
    /// states of its own label (all cases) and this case's; None where the
    /// case has that label.
    pub auc_against: [Option<f64>; NUM_EVENTS],
}

/// The probe's reading of each case, most frequent first; `cases` names
/// each test state's case and its label.
pub fn by_case(outputs: &[[f32; NUM_EVENTS]], labels: &[Action], cases: &[(String, Action)]) -> Vec<CaseReading> {
    assert_eq!((outputs.len(), labels.len()), (cases.len(), cases.len()), "one case per labelled state");
    let mut names: Vec<(&str, Action, usize)> = Vec::new();
    for (name, label) in cases {
        match names.iter_mut().find(|(n, _, _)| n == name) {
            Some(row) => row.2 += 1,
            None => names.push((name, *label, 1)),
        }
    }
    names.sort_by(|a, b| b.2.cmp(&a.2).then_with(|| a.0.cmp(b.0)));
    let output = |j: usize, keep: &dyn Fn(usize) -> bool| -> Vec<f64> {
        (0..outputs.len()).filter(|&i| keep(i)).map(|i| outputs[i][j] as f64).collect()
    };
    names
        .into_iter()
        .map(|(name, label, steps)| {
            let of_case = |i: usize| cases[i].0 == name;
            let mut as_label = [0; 4];
            for o in (0..outputs.len()).filter(|&i| of_case(i)).map(|i| &outputs[i]) {
                as_label[read_label(o).index()] += 1;
            }
            let mean = std::array::from_fn(|j| self::mean(&output(j, &of_case)));
            let auc_against = std::array::from_fn(|j| {
                let own = PROBE_OUTPUTS[j];
                (label != own)
                    .then(|| area_under_roc(&output(j, &|i| labels[i] == own), &output(j, &of_case)))
                    .flatten()
            });
            CaseReading {
                case: name.to_string(),
                label: label.short_name().to_string(),
                steps,
                as_label,
                mean,
                auc_against,
            }
        })
        .collect()
}

/// The lines a person reads: per case, what its states were read as, and
/// how far the H and LTH outputs hold them apart from their own labels.
pub fn case_lines(rows: &[CaseReading]) -> Vec<String> {
    let mut out = vec![
        "| case (label, steps) | read as W / LTH / H / HS | mean H output | H's ROC area, H states against these | mean LTH output | LTH's ROC area, LTH states against these |".into(),
        "| --- | --- | --- | --- | --- | --- |".into(),
    ];
    let area = |a: Option<f64>| a.map_or("-".to_string(), |a| format!("{a:.3}"));
    for r in rows {
        let reads: Vec<String> = r.as_label.iter().map(|k| k.to_string()).collect();
        out.push(format!(
            "| {} ({}, {}) | {} | {:.3} | {} | {:.3} | {} |",
            r.case,
            r.label,
            r.steps,
            reads.join(" / "),
            r.mean[2],
            area(r.auc_against[2]),
            r.mean[1],
            area(r.auc_against[1])
        ));
    }
    out
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// The probability that a positive scores above a negative (ties count
/// half): the area under the ROC curve. None without both kinds.
pub fn area_under_roc(positives: &[f64], negatives: &[f64]) -> Option<f64> {
    if positives.is_empty() || negatives.is_empty() {
        return None;
    }
    // Rank all scores together; the positives' rank sum gives the
    // Mann-Whitney U, with tied scores sharing their mean rank.
    let mut all: Vec<(f64, bool)> =
        positives.iter().map(|&s| (s, true)).chain(negatives.iter().map(|&s| (s, false))).collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut rank_sum = 0.0;
    let mut i = 0;
    while i < all.len() {
        let mut k = i;
        while k + 1 < all.len() && all[k + 1].0 == all[i].0 {
            k += 1;
        }
        let mean_rank = (i + k) as f64 / 2.0 + 1.0;
        rank_sum += mean_rank * all[i..=k].iter().filter(|(_, p)| *p).count() as f64;
        i = k + 1;
    }
    let (p, n) = (positives.len() as f64, negatives.len() as f64);
    Some((rank_sum - p * (p + 1.0) / 2.0) / (p * n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_roc_area_ranks_positives_against_negatives() {
        assert_eq!(area_under_roc(&[0.9, 0.8], &[0.1, 0.2, 0.3]), Some(1.0));
        assert_eq!(area_under_roc(&[0.1], &[0.9, 0.8]), Some(0.0));
        // A constant output reads nothing: every pair is a tie.
        assert_eq!(area_under_roc(&[0.2, 0.2], &[0.2, 0.2, 0.2]), Some(0.5));
        // One of the two positives above the one negative, the other tied with it.
        assert_eq!(area_under_roc(&[0.7, 0.4], &[0.4]), Some(0.75));
        assert_eq!(area_under_roc(&[], &[0.4]), None);
    }

    #[test]
    fn a_probe_below_one_half_can_still_rank_its_label_first() {
        use Action::*;
        // H's output never passes 0.5 but is higher in the H states: read as
        // W, yet ranked first (area 1).
        let outputs = [[0.9, 0.1, 0.0], [0.1, 0.6, 0.2], [0.0, 0.0, 0.4], [0.0, 0.1, 0.3], [0.0, 0.0, 0.1]];
        let labels = [Handshake, LookTowardsHuman, WaveHand, WaveHand, Wait];
        let r = ProbeReading::of(&outputs, &labels);
        assert_eq!(r.auc, [Some(1.0), Some(1.0), Some(1.0)]);
        assert!((r.mean_in[2] - 0.35).abs() < 1e-6 && (r.mean_out[2] - 0.1).abs() < 1e-6, "{r:?}");
        let h = r.read_as.iter().find(|x| x.label == "H").unwrap();
        assert_eq!((h.steps, h.as_label), (2, [2, 0, 0, 0]));
        let hs = r.read_as.iter().find(|x| x.label == "HS").unwrap();
        assert_eq!(hs.as_label, [0, 0, 0, 1]);
        assert_eq!(read_label(&[0.6, 0.7, 0.9]), Handshake);
        let lines = r.lines();
        assert!(lines.iter().any(|l| l.starts_with("| H (2) | 2 | 0 | 0 | 0 |")), "{lines:?}");
        let line = r.summary();
        assert!(line.starts_with("ROC area HS 1.000, LTH 1.000, H 1.000;") && line.contains("H (2) 2/0/0/0"), "{line}");
    }

    #[test]
    fn a_case_is_held_apart_from_each_outputs_own_label() {
        use Action::*;
        let outputs = [[0.0, 0.0, 0.9], [0.0, 0.0, 0.7], [0.0, 0.0, 0.8], [0.0, 0.0, 0.1], [0.0, 0.6, 0.0]];
        let labels = [WaveHand, WaveHand, Wait, Wait, LookTowardsHuman];
        let cases: Vec<(String, Action)> = [
            ("free", WaveHand),
            ("free", WaveHand),
            ("talking", Wait),
            ("nobody", Wait),
            ("looking", LookTowardsHuman),
        ]
        .iter()
        .map(|(n, l)| (n.to_string(), *l))
        .collect();
        let rows = by_case(&outputs, &labels, &cases);
        assert_eq!(rows[0].case, "free");
        let talking = rows.iter().find(|r| r.case == "talking").unwrap();
        // Read as H, and ranked between the two free states: area 0.5.
        assert_eq!((talking.steps, talking.as_label), (1, [0, 0, 1, 0]));
        assert_eq!(talking.auc_against[2], Some(0.5));
        let nobody = rows.iter().find(|r| r.case == "nobody").unwrap();
        assert_eq!(nobody.auc_against[2], Some(1.0));
        // A case of the output's own label is not held against itself.
        assert_eq!(rows[0].auc_against[2], None);
        assert!((rows[0].mean[2] - 0.8).abs() < 1e-6);
        let lines = case_lines(&rows);
        assert!(lines.iter().any(|l| l.starts_with("| talking (W, 1) | 0 / 0 / 1 / 0 | 0.800 | 0.500 |")), "{lines:?}");
    }
}
