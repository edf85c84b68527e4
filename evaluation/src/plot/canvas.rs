//! An RGB image to draw on, clipped at its edges, and its PNG encoding.

use crate::error::{io, EvalError, Result};
use hri_sim::contact_sheet::font::{ink, text_height, text_width};
use std::path::Path;

pub type Rgb = [u8; 3];

pub const WHITE: Rgb = [255, 255, 255];
pub const BLACK: Rgb = [0, 0, 0];
pub const GRID: Rgb = [225, 225, 225];
pub const AXIS: Rgb = [90, 90, 90];

/// Series colours, chosen to stay distinct for colour-blind readers (Okabe-Ito).
pub const PALETTE: [Rgb; 8] = [
    [0, 114, 178],   // blue
    [230, 159, 0],   // orange
    [0, 158, 115],   // green
    [204, 121, 167], // purple
    [86, 180, 233],  // sky blue
    [213, 94, 0],    // vermillion
    [240, 228, 66],  // yellow
    [100, 100, 100], // gray
];

/// `width x height` RGB pixels, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<u8>,
}

impl Canvas {
    pub fn new(width: usize, height: usize, background: Rgb) -> Canvas {
        let mut pixels = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            pixels.extend_from_slice(&background);
        }
        Canvas { width, height, pixels }
    }

    /// The colour at (x, y); panics outside the image (tests only read inside).
    pub fn get(&self, x: usize, y: usize) -> Rgb {
        let i = (y * self.width + x) * 3;
        [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]]
    }

    /// Sets (x, y) when it is inside the image; anything outside is clipped.
    pub fn set(&mut self, x: i64, y: i64, c: Rgb) {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return;
        }
        let i = (y as usize * self.width + x as usize) * 3;
        self.pixels[i..i + 3].copy_from_slice(&c);
    }

    /// Fills the box with corners (x0, y0) and (x1, y1), both included, in any order.
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        let (xa, xb) = (x0.min(x1).max(0), x0.max(x1).min(self.width as i64 - 1));
        let (ya, yb) = (y0.min(y1).max(0), y0.max(y1).min(self.height as i64 - 1));
        for y in ya..=yb {
            for x in xa..=xb {
                self.set(x, y, c);
            }
        }
    }

    /// A line `thickness` pixels wide (embedded-graphics' Bresenham points,
    /// each a square); `dash` > 0 leaves gaps of that many steps between
    /// dashes of the same length.
    pub fn line(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), c: Rgb, thickness: i64, dash: usize) {
        use embedded_graphics::prelude::Point;
        use embedded_graphics::primitives::{Line, PointsIter};
        let half = thickness / 2;
        let line = Line::new(Point::new(x0 as i32, y0 as i32), Point::new(x1 as i32, y1 as i32));
        for (k, p) in line.points().enumerate() {
            if dash == 0 || (k / dash).is_multiple_of(2) {
                let (x, y) = (i64::from(p.x), i64::from(p.y));
                self.fill_rect(x - half, y - half, x - half + thickness - 1, y - half + thickness - 1, c);
            }
        }
    }

    /// Text with its top-left corner at (x, y), each font pixel `scale` x `scale`.
    pub fn text(&mut self, x: i64, y: i64, text: &str, scale: usize, c: Rgb) {
        let s = scale as i64;
        for (col, row) in ink(text) {
            let (px, py) = (x + col as i64 * s, y + row as i64 * s);
            self.fill_rect(px, py, px + s - 1, py + s - 1, c);
        }
    }

    /// Text centred on `cx`.
    pub fn text_centred(&mut self, cx: i64, y: i64, text: &str, scale: usize, c: Rgb) {
        self.text(cx - text_width(text, scale) as i64 / 2, y, text, scale, c);
    }

    /// Text ending at `right`.
    pub fn text_right(&mut self, right: i64, y: i64, text: &str, scale: usize, c: Rgb) {
        self.text(right - text_width(text, scale) as i64, y, text, scale, c);
    }

    pub fn text_width(text: &str, scale: usize) -> i64 {
        text_width(text, scale) as i64
    }

    pub fn text_height(scale: usize) -> i64 {
        text_height(scale) as i64
    }

    /// Panels one above the other on a white background, as wide as the widest.
    pub fn stack(panels: &[Canvas]) -> Canvas {
        let width = panels.iter().map(|p| p.width).max().unwrap_or(1);
        let height = panels.iter().map(|p| p.height).sum::<usize>().max(1);
        let mut out = Canvas::new(width, height, WHITE);
        let mut top = 0;
        for p in panels {
            for y in 0..p.height {
                let src = &p.pixels[y * p.width * 3..(y + 1) * p.width * 3];
                let start = ((top + y) * width) * 3;
                out.pixels[start..start + src.len()].copy_from_slice(src);
            }
            top += p.height;
        }
        out
    }

    /// The image as an RGB PNG file's bytes.
    pub fn encode_png(&self) -> Result<Vec<u8>> {
        let mut bytes = Vec::new();
        let png_err = |e: png::EncodingError| EvalError::Png { path: "<memory>".into(), reason: e.to_string() };
        {
            let mut encoder = png::Encoder::new(&mut bytes, self.width as u32, self.height as u32);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header().map_err(png_err)?;
            writer.write_image_data(&self.pixels).map_err(png_err)?;
            writer.finish().map_err(png_err)?;
        }
        Ok(bytes)
    }

    pub fn write_png(&self, path: &Path) -> Result<()> {
        let bytes = self.encode_png().map_err(|e| EvalError::Png { path: path.into(), reason: e.to_string() })?;
        std::fs::write(path, bytes).map_err(io(path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drawing_is_clipped_and_the_png_decodes_to_the_same_pixels() {
        let mut c = Canvas::new(40, 20, WHITE);
        c.fill_rect(-5, -5, 4, 4, PALETTE[0]);
        c.line((0, 19), (39, 19), BLACK, 3, 0);
        c.text(30, 10, "W LTH", 2, BLACK);
        c.set(1000, 1000, BLACK);
        assert_eq!(c.get(0, 0), PALETTE[0]);
        assert_eq!(c.get(4, 4), PALETTE[0]);
        assert_eq!(c.get(5, 5), WHITE);
        assert_eq!(c.get(20, 19), BLACK);

        let bytes = c.encode_png().unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height, info.color_type), (40, 20, png::ColorType::Rgb));
        assert_eq!(&buf[..info.buffer_size()], c.pixels.as_slice());
    }

    #[test]
    fn dashed_lines_leave_gaps_and_stacking_keeps_each_panel() {
        let mut c = Canvas::new(30, 3, WHITE);
        c.line((0, 1), (29, 1), BLACK, 1, 4);
        let inked: Vec<bool> = (0..30).map(|x| c.get(x, 1) == BLACK).collect();
        assert!(inked[0..4].iter().all(|&b| b) && inked[4..8].iter().all(|&b| !b) && inked[8]);
        let s = Canvas::stack(&[c.clone(), Canvas::new(10, 2, PALETTE[1])]);
        assert_eq!((s.width, s.height), (30, 5));
        assert_eq!(s.get(0, 1), BLACK);
        assert_eq!(s.get(5, 4), PALETTE[1]);
        assert_eq!(s.get(20, 4), WHITE);
    }
}
