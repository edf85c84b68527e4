//! Grouped bars: one group per category (an action, "overall"), one bar per
//! series (a model) in each, with an optional spread drawn as a whisker.

use super::axis::{frame, TEXT};
use super::canvas::{Canvas, BLACK, PALETTE};

/// One series: a value per group (`None`: undefined, drawn as "-"), and
/// optionally its spread (one standard deviation over seeds).
#[derive(Debug, Clone, PartialEq)]
pub struct BarSeries {
    pub name: String,
    pub values: Vec<Option<f64>>,
    pub spread: Vec<Option<f64>>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct BarChart {
    pub title: String,
    pub y_label: String,
    pub groups: Vec<String>,
    pub series: Vec<BarSeries>,
    /// The value axis; F1 and shares use (0, 1).
    pub range: (f64, f64),
}

impl BarChart {
    pub fn render(&self) -> Canvas {
        let legend: Vec<(String, _)> =
            self.series.iter().enumerate().map(|(i, s)| (s.name.clone(), PALETTE[i % PALETTE.len()])).collect();
        let (mut c, f) = frame(&self.title, &self.y_label, &legend, self.range);
        let groups = self.groups.len().max(1) as i64;
        let group_w = (f.right - f.left) / groups;
        let bars = self.series.len().max(1) as i64;
        let bar_w = ((group_w - 16) / bars).max(2);
        for (g, name) in self.groups.iter().enumerate() {
            let gx = f.left + g as i64 * group_w + 8;
            for (i, s) in self.series.iter().enumerate() {
                let x0 = gx + i as i64 * bar_w;
                let x1 = x0 + bar_w - 2;
                match s.values.get(g).copied().flatten() {
                    Some(v) => {
                        let colour = PALETTE[i % PALETTE.len()];
                        c.fill_rect(x0, f.y(0.0f64.clamp(f.lo, f.hi)), x1, f.y(v), colour);
                        if let Some(sd) = s.spread.get(g).copied().flatten() {
                            let mid = (x0 + x1) / 2;
                            let (top, bottom) = (f.y(v + sd), f.y(v - sd));
                            c.line((mid, top), (mid, bottom), BLACK, 1, 0);
                            c.line((mid - 3, top), (mid + 3, top), BLACK, 1, 0);
                            c.line((mid - 3, bottom), (mid + 3, bottom), BLACK, 1, 0);
                        }
                    }
                    None => c.text_centred((x0 + x1) / 2, f.y(0.0f64.clamp(f.lo, f.hi)) - 18, "-", TEXT, BLACK),
                }
            }
            c.text_centred(gx + (bars * bar_w) / 2, f.bottom + 10, name, TEXT, BLACK);
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::canvas::WHITE;

    #[test]
    fn bars_reach_their_values_and_missing_ones_are_not_drawn() {
        let chart = BarChart {
            title: "F1".into(),
            y_label: "F1".into(),
            groups: vec!["W".into(), "HS".into()],
            series: vec![
                BarSeries { name: "a".into(), values: vec![Some(1.0), Some(0.5)], spread: vec![None, None] },
                BarSeries { name: "b".into(), values: vec![None, Some(0.25)], spread: vec![None, None] },
            ],
            range: (0.0, 1.0),
        };
        let c = chart.render();
        // Find each bar's column by its colour on the row just above the baseline.
        let (_, f) = frame("F1", "F1", &[("a".into(), PALETTE[0]), ("b".into(), PALETTE[1])], (0.0, 1.0));
        let row = f.y(0.0) - 1;
        let columns = |colour| (0..c.width).filter(|&x| c.get(x, row as usize) == colour).collect::<Vec<_>>();
        let (a, b) = (columns(PALETTE[0]), columns(PALETTE[1]));
        assert!(!a.is_empty() && !b.is_empty());
        let height =
            |x: usize, colour| (f.top as usize..=f.bottom as usize).filter(|&y| c.get(x, y) == colour).count() as i64;
        let full = f.y(0.0) - f.y(1.0) + 1;
        // Series a: 1.0 in group W (left half), 0.5 in group HS.
        let (a_w, a_hs) = (a[0], *a.last().unwrap());
        assert!(a_w < c.width / 2 && a_hs > c.width / 2);
        assert!((height(a_w, PALETTE[0]) - full).abs() <= 1);
        assert!((height(a_hs, PALETTE[0]) - (full + 1) / 2).abs() <= 1);
        // Series b has no bar in group W, and a quarter-height one in HS.
        assert!(b.iter().all(|&x| x > c.width / 2));
        assert!((height(b[0], PALETTE[1]) - (full + 3) / 4).abs() <= 1);
        assert_eq!(c.get(c.width - 1, c.height - 1), WHITE);
    }
}
