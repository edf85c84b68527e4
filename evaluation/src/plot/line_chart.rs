//! Lines over a numeric x axis (episodes), each point marked.

use super::axis::{frame, nice_range, tick_label, ticks, TEXT};
use super::canvas::{Canvas, AXIS, BLACK, PALETTE};

#[derive(Debug, Clone, PartialEq)]
pub struct LineSeries {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// Dashed: a reference level rather than a measured curve (the random policy).
    pub dashed: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<LineSeries>,
    /// The value axis; `None` fits the data (and zero).
    pub range: Option<(f64, f64)>,
}

impl LineChart {
    pub fn render(&self) -> Canvas {
        let legend: Vec<(String, _)> =
            self.series.iter().enumerate().map(|(i, s)| (s.name.clone(), PALETTE[i % PALETTE.len()])).collect();
        let range =
            self.range.unwrap_or_else(|| nice_range(self.series.iter().flat_map(|s| s.points.iter().map(|p| p.1))));
        let (mut c, f) = frame(&self.title, &self.y_label, &legend, range);
        let xs = || self.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)).filter(|x| x.is_finite());
        let (x_lo, x_hi) = (xs().fold(f64::INFINITY, f64::min), xs().fold(f64::NEG_INFINITY, f64::max));
        let (x_lo, x_hi) = if x_lo.is_finite() { (x_lo, x_hi.max(x_lo + 1.0)) } else { (0.0, 1.0) };
        let px = |x: f64| f.left + 10 + ((x - x_lo) / (x_hi - x_lo) * (f.right - f.left - 20) as f64).round() as i64;
        let mut t = ticks(x_lo, x_hi, 10);
        // Episodes are whole numbers: no tick between them.
        if xs().all(|x| x.fract() == 0.0) && t.len() > 1 && t[1] - t[0] < 1.0 {
            t = (x_lo as i64..=x_hi as i64).map(|x| x as f64).collect();
        }
        let step = if t.len() > 1 { t[1] - t[0] } else { 1.0 };
        for x in &t {
            c.line((px(*x), f.bottom), (px(*x), f.bottom + 4), AXIS, 1, 0);
            c.text_centred(px(*x), f.bottom + 10, &tick_label(*x, step), TEXT, BLACK);
        }
        c.text_centred((f.left + f.right) / 2, f.bottom + 32, &self.x_label, TEXT, AXIS);
        for (i, s) in self.series.iter().enumerate() {
            let colour = PALETTE[i % PALETTE.len()];
            let pts: Vec<(i64, i64)> =
                s.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).map(|p| (px(p.0), f.y(p.1))).collect();
            for w in pts.windows(2) {
                c.line(w[0], w[1], colour, 3, if s.dashed { 6 } else { 0 });
            }
            for p in &pts {
                c.fill_rect(p.0 - 3, p.1 - 3, p.0 + 3, p.1 + 3, colour);
            }
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_are_marked_where_their_values_are() {
        let chart = LineChart {
            title: "reward".into(),
            x_label: "episode".into(),
            y_label: "reward".into(),
            series: vec![LineSeries { name: "q".into(), points: vec![(1.0, 0.0), (2.0, 10.0)], dashed: false }],
            range: Some((0.0, 10.0)),
        };
        let c = chart.render();
        let (_, f) = frame("reward", "reward", &[("q".into(), PALETTE[0])], (0.0, 10.0));
        // The second point's marker sits on the top of the plot area, at the right end.
        let (x, y) = ((f.right - 10) as usize, f.y(10.0) as usize);
        assert_eq!(c.get(x, y), PALETTE[0]);
        assert_eq!(c.get((f.left + 10) as usize, f.y(0.0) as usize), PALETTE[0]);
        // Half-way along the line it is half-way up.
        let mid_x = ((f.left + f.right) / 2) as usize;
        let column: Vec<usize> = (0..c.height).filter(|&y| c.get(mid_x, y) == PALETTE[0]).collect();
        let mid_y = f.y(5.0) as usize;
        assert!(column.iter().any(|&y| y.abs_diff(mid_y) <= 2), "{column:?} vs {mid_y}");
    }
}
