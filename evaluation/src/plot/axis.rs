//! What bar and line charts share: a value axis with round ticks, the plot
//! area's frame, the title and the legend.

use super::canvas::{Canvas, Rgb, AXIS, BLACK, GRID, WHITE};

pub const WIDTH: usize = 960;
pub const HEIGHT: usize = 480;
pub const TEXT: usize = 2;
const LEFT: i64 = 80;
const RIGHT: i64 = 20;
const TOP_TITLE: i64 = 10;
const BOTTOM: i64 = 60;

/// Tick values from `lo` to `hi` at a round step (1, 2 or 5 times a power of ten).
pub fn ticks(lo: f64, hi: f64, about: usize) -> Vec<f64> {
    if hi <= lo || !lo.is_finite() || !hi.is_finite() {
        return vec![lo];
    }
    let raw = (hi - lo) / about.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// A range that holds every value and zero, widened to round tick values.
pub fn nice_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if hi - lo < 1e-9 {
        hi = lo + 1.0;
    }
    let t = ticks(lo, hi, 5);
    let step = if t.len() > 1 { t[1] - t[0] } else { hi - lo };
    let lo = if t.first().is_some_and(|f| *f > lo + 1e-12) { t[0] - step } else { lo };
    let hi = if t.last().is_some_and(|l| *l < hi - 1e-12) { t[t.len() - 1] + step } else { hi };
    (lo, hi)
}

/// Formats a tick: as few decimals as the step needs.
pub fn tick_label(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 { 0 } else { (-step.log10().floor()) as usize };
    format!("{v:.decimals$}")
}

/// The plot area of a chart and the mapping from values to pixel rows.
pub struct Frame {
    pub left: i64,
    pub right: i64,
    pub top: i64,
    pub bottom: i64,
    pub lo: f64,
    pub hi: f64,
}

impl Frame {
    /// The pixel row of value `v`, clamped to the plot area.
    pub fn y(&self, v: f64) -> i64 {
        let t = ((v - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0);
        self.bottom - (t * (self.bottom - self.top) as f64).round() as i64
    }
}

/// Draws the background, title, legend and value axis (grid lines, tick
/// labels, axis name) and returns the canvas and the plot area.
pub fn frame(title: &str, y_label: &str, legend: &[(String, Rgb)], (lo, hi): (f64, f64)) -> (Canvas, Frame) {
    let mut c = Canvas::new(WIDTH, HEIGHT, WHITE);
    let line_h = Canvas::text_height(TEXT) + 8;
    let usable = WIDTH as i64 - LEFT - RIGHT;
    // The title wraps at spaces so that long ones stay inside the image.
    let mut y = TOP_TITLE;
    let mut line = String::new();
    for word in title.split(' ') {
        let candidate = if line.is_empty() { word.to_string() } else { format!("{line} {word}") };
        if Canvas::text_width(&candidate, TEXT) > usable && !line.is_empty() {
            c.text(LEFT, y, &line, TEXT, BLACK);
            y += line_h;
            line = word.to_string();
        } else {
            line = candidate;
        }
    }
    c.text(LEFT, y, &line, TEXT, BLACK);
    // The legend flows in rows under the title.
    let mut x = LEFT;
    y += line_h + 4;
    for (name, colour) in legend {
        let w = 16 + 6 + Canvas::text_width(name, TEXT) + 18;
        if x + w > WIDTH as i64 - RIGHT && x > LEFT {
            x = LEFT;
            y += line_h;
        }
        c.fill_rect(x, y, x + 15, y + Canvas::text_height(TEXT) - 1, *colour);
        c.text(x + 22, y, name, TEXT, BLACK);
        x += w;
    }
    // The axis name on its own row, above the top tick label.
    y += line_h + 4;
    c.text(4, y, y_label, TEXT, AXIS);
    let f =
        Frame { left: LEFT, right: WIDTH as i64 - RIGHT, top: y + line_h + 6, bottom: HEIGHT as i64 - BOTTOM, lo, hi };
    let t = ticks(lo, hi, 5);
    let step = if t.len() > 1 { t[1] - t[0] } else { 1.0 };
    for v in &t {
        let py = f.y(*v);
        c.line((f.left, py), (f.right, py), GRID, 1, 0);
        c.text_right(f.left - 8, py - Canvas::text_height(TEXT) / 2, &tick_label(*v, step), TEXT, BLACK);
    }
    c.line((f.left, f.top), (f.left, f.bottom), AXIS, 1, 0);
    c.line((f.left, f.y(0.0f64.clamp(lo, hi))), (f.right, f.y(0.0f64.clamp(lo, hi))), AXIS, 1, 0);
    (c, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_ranges_hold_the_data_and_zero() {
        let t = ticks(0.0, 1.0, 5);
        assert_eq!(t.len(), 6);
        assert!(t.iter().zip([0.0, 0.2, 0.4, 0.6, 0.8, 1.0]).all(|(a, b)| (a - b).abs() < 1e-12), "{t:?}");
        assert_eq!(ticks(-10.0, 60.0, 5), [0.0, 20.0, 40.0, 60.0]);
        let (lo, hi) = nice_range([3.0, 47.0].into_iter());
        assert_eq!((lo, hi), (0.0, 50.0));
        let (lo, hi) = nice_range([-7.5, 12.0].into_iter());
        assert!(lo <= -7.5 && hi >= 12.0 && lo < 0.0, "{lo} {hi}");
        assert_eq!(nice_range(std::iter::empty()), (0.0, 1.0));
        assert_eq!(tick_label(0.4, 0.2), "0.4");
        assert_eq!(tick_label(20.0, 10.0), "20");
    }
}
