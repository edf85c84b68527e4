//! The contact sheet's and the report charts' text: embedded-graphics'
//! built-in 6x10 monospace font (ASCII), scaled by whole pixels.
//!
//! A bitmap font built into a maintained crate, not a font file: the sheets
//! and charts need nothing installed, and render the same pixels on every
//! machine (the tests compare PNGs byte for byte). A character outside ASCII
//! is drawn as the font's replacement glyph, `?`, so it shows rather than
//! vanishing.

use embedded_graphics::mono_font::ascii::FONT_6X10;
use embedded_graphics::mono_font::{MonoFont, MonoTextStyle};
use embedded_graphics::pixelcolor::BinaryColor;
use embedded_graphics::prelude::*;
use embedded_graphics::text::{Baseline, Text};

/// The font.
pub const FONT: &MonoFont<'static> = &FONT_6X10;

/// Horizontal distance between the starts of two characters, in font
/// pixels (each glyph cell holds its own spacing column).
pub const ADVANCE: usize = FONT_6X10.character_size.width as usize;

/// Height of a line, in font pixels.
pub const LINE_HEIGHT: usize = FONT_6X10.character_size.height as usize;

/// Width in image pixels of `text` drawn at `scale`: one [`ADVANCE`] per
/// character. Saturates instead of overflowing, so absurd inputs cannot panic.
pub fn text_width(text: &str, scale: usize) -> usize {
    text.chars().count().saturating_mul(ADVANCE).saturating_mul(scale)
}

/// Height in image pixels of one line of text drawn at `scale`.
pub fn text_height(scale: usize) -> usize {
    LINE_HEIGHT.saturating_mul(scale)
}

/// The font pixels `text` sets, as (column, row) from its top-left corner.
pub fn ink(text: &str) -> Vec<(usize, usize)> {
    let mut found = Ink(Vec::new());
    let style = MonoTextStyle::new(FONT, BinaryColor::On);
    // Drawing into `Ink` cannot fail (its error type is Infallible).
    let _ = Text::with_baseline(text, Point::zero(), style, Baseline::Top).draw(&mut found);
    found.0
}

/// A draw target that only notes where ink falls.
struct Ink(Vec<(usize, usize)>);

impl OriginDimensions for Ink {
    fn size(&self) -> Size {
        Size::new(u32::MAX, u32::MAX)
    }
}

impl DrawTarget for Ink {
    type Color = BinaryColor;
    type Error = std::convert::Infallible;

    fn draw_iter<I: IntoIterator<Item = Pixel<BinaryColor>>>(&mut self, pixels: I) -> Result<(), Self::Error> {
        for Pixel(p, c) in pixels {
            if c.is_on() && p.x >= 0 && p.y >= 0 {
                self.0.push((p.x as usize, p.y as usize));
            }
        }
        Ok(())
    }
}

/// Draws `text` into the row-major 8-bit image `pixels` of the given `width`,
/// with its top-left corner at (`x`, `y`), each font pixel an `scale` x `scale`
/// block of value `ink`. Only set font pixels are written, so the background
/// shows through.
///
/// Whatever falls outside the image is clipped: captions may be longer than the
/// sheet or placed near its edge, and a label must never bring the program down.
/// The image height is `pixels.len() / width`; a trailing partial row is left
/// alone.
pub fn draw_text(pixels: &mut [u8], width: usize, x: usize, y: usize, text: &str, scale: usize, ink_value: u8) {
    if width == 0 || scale == 0 {
        return;
    }
    let height = pixels.len() / width;
    if y >= height || x >= width {
        return;
    }
    for (col, row) in ink(text) {
        let px = x.saturating_add(col.saturating_mul(scale));
        let py = y.saturating_add(row.saturating_mul(scale));
        fill_block(pixels, width, height, px, py, scale, ink_value);
    }
}

/// Fills the `scale` x `scale` block at (`x`, `y`), clipped to the image.
fn fill_block(pixels: &mut [u8], width: usize, height: usize, x: usize, y: usize, scale: usize, ink: u8) {
    if x >= width || y >= height {
        return;
    }
    let x_end = x.saturating_add(scale).min(width);
    let y_end = y.saturating_add(scale).min(height);
    for py in y..y_end {
        let row = py * width;
        pixels[row + x..row + x_end].fill(ink);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The characters the contact sheet and the charts write.
    const USED: &str = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789 .,:;-+_/()=%#!?'\"|[]<>*";

    #[test]
    fn every_used_character_has_ink_and_none_reads_as_another() {
        let mut seen = std::collections::HashMap::new();
        for c in USED.chars().filter(|c| *c != ' ') {
            let mut glyph = ink(&c.to_string());
            glyph.sort();
            assert!(!glyph.is_empty(), "{c:?} draws nothing");
            assert!(glyph.iter().all(|&(x, y)| x < ADVANCE && y < LINE_HEIGHT), "{c:?} leaves its cell");
            if let Some(other) = seen.insert(glyph, c) {
                panic!("{c:?} and {other:?} share a glyph");
            }
        }
        assert!(ink(" ").is_empty());
    }

    #[test]
    fn a_character_outside_ascii_shows_as_the_replacement_glyph() {
        assert_eq!(ink("\u{e9}"), ink("?"));
    }

    #[test]
    fn text_width_counts_characters() {
        assert_eq!(text_width("", 2), 0);
        assert_eq!(text_width("A", 1), ADVANCE);
        assert_eq!(text_width("AB", 2), 4 * ADVANCE);
        assert_eq!(text_width("\u{e9}\u{e9}", 3), 6 * ADVANCE, "width counts chars, not bytes");
        assert_eq!(text_width("A", usize::MAX), usize::MAX);
    }

    #[test]
    fn draw_text_sets_exactly_the_glyph_pixels_scaled() {
        let (w, h) = (20, 24);
        let mut px = vec![255u8; w * h];
        draw_text(&mut px, w, 1, 1, "L", 2, 0);
        let glyph = ink("L");
        assert_eq!(px.iter().filter(|&&p| p == 0).count(), glyph.len() * 4, "each font pixel a 2x2 block");
        for (col, row) in glyph {
            assert_eq!(px[(1 + 2 * row) * w + 1 + 2 * col], 0);
        }
        assert_eq!(px[0], 255, "nothing above or left of the origin");
    }

    #[test]
    fn draw_text_clips_at_edges_without_panicking() {
        let (w, h) = (10, 6);
        let mut px = vec![255u8; w * h];
        // Runs off the right and bottom edges.
        draw_text(&mut px, w, 4, 0, "HELLO WORLD \u{e9}", 3, 0);
        assert!(px.contains(&0), "the visible part of the H is drawn");
        // Fully outside, huge coordinates and scales, degenerate images.
        draw_text(&mut px, w, 10, 0, "A", 1, 0);
        draw_text(&mut px, w, 0, 6, "A", 1, 0);
        draw_text(&mut px, w, usize::MAX, usize::MAX, "A", usize::MAX, 0);
        draw_text(&mut px, w, usize::MAX - 1, 0, "AAAA", 2, 0);
        draw_text(&mut px, w, 0, 0, "A", usize::MAX, 0);
        draw_text(&mut px, 0, 0, 0, "A", 1, 0);
        draw_text(&mut [], 5, 0, 0, "A", 1, 0);
        draw_text(&mut px[..7], 3, 0, 0, "A", 1, 0); // trailing partial row
    }

    #[test]
    fn draw_text_with_zero_scale_draws_nothing() {
        let mut px = vec![255u8; 100];
        draw_text(&mut px, 10, 0, 0, "A", 0, 0);
        assert!(px.iter().all(|&p| p == 255));
    }
}
