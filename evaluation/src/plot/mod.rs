//! The report's charts as RGB PNGs: a [`canvas`] with lines, boxes and the
//! contact sheet's built-in 5x7 font, and on it grouped [`bar_chart`]s and
//! [`line_chart`]s with axes, ticks and a legend.
//!
//! Drawn by hand, like the contact sheet, so that the report needs no font
//! files or plotting crate and renders the same everywhere.

pub mod axis;
pub mod bar_chart;
pub mod canvas;
pub mod line_chart;

pub use bar_chart::{BarChart, BarSeries};
pub use canvas::{Canvas, Rgb, PALETTE};
pub use line_chart::{LineChart, LineSeries};
