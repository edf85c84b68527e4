//! The report's charts as RGB PNGs: a [`canvas`] with lines, boxes and the
//! contact sheet's text (embedded-graphics' built-in bitmap font), and on it
//! grouped [`bar_chart`]s and [`line_chart`]s with axes, ticks and a legend.
//!
//! The charts are laid out here, not by a plotting crate: plotters draws its
//! text through font files (or a system font), and the report's PNGs must
//! come out the same, byte for byte, on every machine.

pub mod axis;
pub mod bar_chart;
pub mod canvas;
pub mod line_chart;

pub use bar_chart::{BarChart, BarSeries};
pub use canvas::{Canvas, Rgb, PALETTE};
pub use line_chart::{LineChart, LineSeries};
