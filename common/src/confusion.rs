//! The paper's decision metrics (Tables 2 and 3): a 4x4 confusion matrix of
//! the action chosen against the human evaluators' label, and per action the
//! one-vs-rest F1, TPR, TNR, FPR, FNR and accuracy.
//!
//! "Overall" is the micro average: the four one-vs-rest tables added together
//! ([`Confusion::micro`]). The paper does not name its average, but its own
//! overall cells are the micro average of its rows. Table 3's Qnet_d row has
//! FNR 5.12 and FPR 1.70 = 5.12 / 3, with TPR, TNR and accuracy to match.
//! The macro mean of its per-action TPRs would be 91.2, not 94.8. The macro
//! average (each action counting the same) and the support-weighted average
//! are kept as extra rows.

use crate::{Action, NUM_ACTIONS};
use serde::{Deserialize, Serialize};

/// Counts of (label, chosen) pairs: `counts[label][chosen]`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Confusion {
    pub counts: [[u64; NUM_ACTIONS]; NUM_ACTIONS],
}

/// One action against the rest.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OneVsRest {
    pub tp: u64,
    pub fp: u64,
    pub fn_: u64,
    pub tn: u64,
}

fn ratio(num: u64, den: u64) -> Option<f64> {
    (den > 0).then(|| num as f64 / den as f64)
}

impl OneVsRest {
    /// Of the states labelled with the action, the share where it was chosen.
    pub fn tpr(&self) -> Option<f64> {
        ratio(self.tp, self.tp + self.fn_)
    }
    pub fn tnr(&self) -> Option<f64> {
        ratio(self.tn, self.tn + self.fp)
    }
    pub fn fpr(&self) -> Option<f64> {
        ratio(self.fp, self.fp + self.tn)
    }
    pub fn fnr(&self) -> Option<f64> {
        ratio(self.fn_, self.fn_ + self.tp)
    }
    pub fn precision(&self) -> Option<f64> {
        ratio(self.tp, self.tp + self.fp)
    }
    pub fn accuracy(&self) -> Option<f64> {
        ratio(self.tp + self.tn, self.tp + self.fp + self.fn_ + self.tn)
    }
    /// 2TP / (2TP + FP + FN); undefined when the action was neither the label
    /// nor chosen anywhere.
    pub fn f1(&self) -> Option<f64> {
        ratio(2 * self.tp, 2 * self.tp + self.fp + self.fn_)
    }
}

impl Confusion {
    pub fn add(&mut self, label: Action, chosen: Action) {
        self.counts[label.index()][chosen.index()] += 1;
    }

    pub fn total(&self) -> u64 {
        self.counts.iter().flatten().sum()
    }

    /// How often `a` is the label.
    pub fn support(&self, a: Action) -> u64 {
        self.counts[a.index()].iter().sum()
    }

    pub fn one_vs_rest(&self, a: Action) -> OneVsRest {
        let i = a.index();
        let tp = self.counts[i][i];
        let fn_ = self.support(a) - tp;
        let fp = (0..NUM_ACTIONS).map(|r| self.counts[r][i]).sum::<u64>() - tp;
        OneVsRest { tp, fp, fn_, tn: self.total() - tp - fp - fn_ }
    }

    /// The share of states where the chosen action is the label.
    pub fn accuracy(&self) -> Option<f64> {
        ratio((0..NUM_ACTIONS).map(|i| self.counts[i][i]).sum(), self.total())
    }

    /// The four one-vs-rest tables added together (the micro average). Every
    /// wrong decision is one false negative (of its label) and one false
    /// positive (of its choice), so with error rate e: TPR = F1 = 1 - e,
    /// FNR = e, FPR = e / 3, accuracy = 1 - e / 2.
    pub fn micro(&self) -> OneVsRest {
        let mut sum = OneVsRest { tp: 0, fp: 0, fn_: 0, tn: 0 };
        for a in Action::ALL {
            let o = self.one_vs_rest(a);
            sum.tp += o.tp;
            sum.fp += o.fp;
            sum.fn_ += o.fn_;
            sum.tn += o.tn;
        }
        sum
    }

    /// The mean of `metric` over the actions where it is defined.
    pub fn macro_average(&self, metric: impl Fn(&OneVsRest) -> Option<f64>) -> Option<f64> {
        let values: Vec<f64> = Action::ALL.iter().filter_map(|&a| metric(&self.one_vs_rest(a))).collect();
        (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
    }

    /// `metric` averaged over the actions, each weighted by its support.
    pub fn weighted_average(&self, metric: impl Fn(&OneVsRest) -> Option<f64>) -> Option<f64> {
        let (mut sum, mut weight) = (0.0, 0u64);
        for a in Action::ALL {
            if let Some(v) = metric(&self.one_vs_rest(a)) {
                sum += v * self.support(a) as f64;
                weight += self.support(a);
            }
        }
        (weight > 0).then(|| sum / weight as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Action::*;

    fn close(a: Option<f64>, b: f64) -> bool {
        a.is_some_and(|a| (a - b).abs() < 1e-12)
    }

    /// Worked by hand: 10 states.
    /// label W: chosen W, W, W, LTH        (4)
    /// label LTH: chosen LTH, LTH, W       (3)
    /// label H: chosen H, HS               (2)
    /// label HS: chosen HS                 (1)
    fn hand_made() -> Confusion {
        let mut c = Confusion::default();
        for (label, chosen) in [
            (Wait, Wait),
            (Wait, Wait),
            (Wait, Wait),
            (Wait, LookTowardsHuman),
            (LookTowardsHuman, LookTowardsHuman),
            (LookTowardsHuman, LookTowardsHuman),
            (LookTowardsHuman, Wait),
            (WaveHand, WaveHand),
            (WaveHand, Handshake),
            (Handshake, Handshake),
        ] {
            c.add(label, chosen);
        }
        c
    }

    #[test]
    fn per_action_counts_and_rates_match_the_hand_computation() {
        let c = hand_made();
        assert_eq!(c.total(), 10);
        // W: TP 3, FN 1 (chose LTH), FP 1 (an LTH state chose W), TN 5.
        assert_eq!(c.one_vs_rest(Wait), OneVsRest { tp: 3, fp: 1, fn_: 1, tn: 5 });
        let w = c.one_vs_rest(Wait);
        assert!(close(w.tpr(), 0.75) && close(w.fnr(), 0.25) && close(w.tnr(), 5.0 / 6.0) && close(w.fpr(), 1.0 / 6.0));
        assert!(close(w.f1(), 0.75) && close(w.accuracy(), 0.8));
        // LTH: TP 2, FN 1, FP 1 -> F1 = 4/6.
        assert!(close(c.one_vs_rest(LookTowardsHuman).f1(), 4.0 / 6.0));
        // H: TP 1, FN 1, FP 0 -> F1 = 2/3, TPR 0.5, FPR 0.
        let h = c.one_vs_rest(WaveHand);
        assert!(close(h.f1(), 2.0 / 3.0) && close(h.tpr(), 0.5) && close(h.fpr(), 0.0));
        // HS: TP 1, FN 0, FP 1 -> F1 = 2/3, TPR 1, FNR 0.
        let hs = c.one_vs_rest(Handshake);
        assert!(close(hs.f1(), 2.0 / 3.0) && close(hs.tpr(), 1.0) && close(hs.fnr(), 0.0));
        assert!(close(c.accuracy(), 0.7));
    }

    #[test]
    fn overall_is_the_macro_or_the_support_weighted_mean() {
        let c = hand_made();
        let f1s = [0.75, 4.0 / 6.0, 2.0 / 3.0, 2.0 / 3.0];
        assert!(close(c.macro_average(OneVsRest::f1), f1s.iter().sum::<f64>() / 4.0));
        let weighted = (0.75 * 4.0 + 4.0 / 6.0 * 3.0 + 2.0 / 3.0 * 2.0 + 2.0 / 3.0) / 10.0;
        assert!(close(c.weighted_average(OneVsRest::f1), weighted));
    }

    #[test]
    fn the_micro_average_reproduces_the_papers_overall_cells() {
        let c = hand_made();
        // hand_made: 10 states, 7 right (see the per-action test), so e = 0.3.
        let m = c.micro();
        assert_eq!((m.tp, m.fn_, m.fp, m.tn), (7, 3, 3, 27));
        assert!(close(m.tpr(), 0.7) && close(m.f1(), 0.7) && close(m.fnr(), 0.3));
        assert!(close(m.fpr(), 0.1) && close(m.accuracy(), 1.0 - 0.15));
        // The paper's Table 3, Qnet_d: e = 5.12% gives its overall TPR 94.8, TNR 98.3,
        // FPR 1.70 and accuracy 97.4 (and Table 2's overall F1 0.949).
        let e = 0.0512f64;
        assert!(((1.0 - e / 3.0) * 100.0 - 98.3).abs() < 0.05 && (e / 3.0 * 100.0 - 1.70).abs() < 0.01);
        assert!(((1.0 - e / 2.0) * 100.0 - 97.4).abs() < 0.05);
    }

    #[test]
    fn a_perfect_policy_scores_one_and_undefined_stays_undefined() {
        let mut c = Confusion::default();
        for a in [Wait, Wait, Handshake] {
            c.add(a, a);
        }
        assert!(close(c.one_vs_rest(Wait).f1(), 1.0) && close(c.accuracy(), 1.0));
        // Never the label, never chosen: F1 and TPR are undefined, not 0 or 1.
        let h = c.one_vs_rest(WaveHand);
        assert_eq!((h.f1(), h.tpr()), (None, None));
        assert!(close(h.tnr(), 1.0));
        assert!(close(c.macro_average(OneVsRest::f1), 1.0));
        assert_eq!(Confusion::default().accuracy(), None);
    }
}
