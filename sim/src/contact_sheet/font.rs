//! A built-in 5x7 bitmap font for the contact sheet's labels and captions.
//!
//! The font is a hand-written table rather than a font crate so that the sheet
//! needs no font files, looks the same on every machine, and adds no
//! dependency. Each glyph is 7 rows of 5-bit masks, bit 4 (`0b10000`) being the
//! leftmost column. Characters not in the table are drawn as [`UNKNOWN`], a
//! hollow box, so that a missing glyph is visible rather than silently dropped.

/// Width of a glyph in font pixels.
pub const GLYPH_WIDTH: usize = 5;
/// Height of a glyph in font pixels.
pub const GLYPH_HEIGHT: usize = 7;
/// Horizontal distance between the starts of two characters, in font pixels
/// (the glyph plus one column of spacing).
pub const ADVANCE: usize = GLYPH_WIDTH + 1;

/// One glyph: 7 rows, top first, low 5 bits used, bit 4 leftmost.
pub type Glyph = [u8; GLYPH_HEIGHT];

/// The glyph drawn for characters the table does not cover: a hollow box,
/// distinct from every real glyph (checked by a test).
pub const UNKNOWN: Glyph = [0b11111, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b11111];

/// Every character the table covers, in table order; the tests use it to check
/// that each one has a real glyph.
pub const SUPPORTED: &str =
    concat!("ABCDEFGHIJKLMNOPQRSTUVWXYZ", "abcdefghijklmnopqrstuvwxyz", "0123456789", " .,:;-+_/()=%#!?'\"|[]<>*");

#[rustfmt::skip]
const GLYPHS: &[(char, Glyph)] = &[
    ('A', [0b01110, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001]),
    ('B', [0b11110, 0b10001, 0b10001, 0b11110, 0b10001, 0b10001, 0b11110]),
    ('C', [0b01110, 0b10001, 0b10000, 0b10000, 0b10000, 0b10001, 0b01110]),
    ('D', [0b11100, 0b10010, 0b10001, 0b10001, 0b10001, 0b10010, 0b11100]),
    ('E', [0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b11111]),
    ('F', [0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b10000]),
    ('G', [0b01110, 0b10001, 0b10000, 0b10111, 0b10001, 0b10001, 0b01111]),
    ('H', [0b10001, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001]),
    ('I', [0b01110, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110]),
    ('J', [0b00111, 0b00010, 0b00010, 0b00010, 0b00010, 0b10010, 0b01100]),
    ('K', [0b10001, 0b10010, 0b10100, 0b11000, 0b10100, 0b10010, 0b10001]),
    ('L', [0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b11111]),
    ('M', [0b10001, 0b11011, 0b10101, 0b10101, 0b10001, 0b10001, 0b10001]),
    ('N', [0b10001, 0b10001, 0b11001, 0b10101, 0b10011, 0b10001, 0b10001]),
    ('O', [0b01110, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110]),
    ('P', [0b11110, 0b10001, 0b10001, 0b11110, 0b10000, 0b10000, 0b10000]),
    ('Q', [0b01110, 0b10001, 0b10001, 0b10001, 0b10101, 0b10010, 0b01101]),
    ('R', [0b11110, 0b10001, 0b10001, 0b11110, 0b10100, 0b10010, 0b10001]),
    ('S', [0b01111, 0b10000, 0b10000, 0b01110, 0b00001, 0b00001, 0b11110]),
    ('T', [0b11111, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100]),
    ('U', [0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110]),
    ('V', [0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01010, 0b00100]),
    ('W', [0b10001, 0b10001, 0b10001, 0b10101, 0b10101, 0b10101, 0b01010]),
    ('X', [0b10001, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001, 0b10001]),
    ('Y', [0b10001, 0b10001, 0b10001, 0b01010, 0b00100, 0b00100, 0b00100]),
    ('Z', [0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0b11111]),
    ('a', [0b00000, 0b00000, 0b01110, 0b00001, 0b01111, 0b10001, 0b01111]),
    ('b', [0b10000, 0b10000, 0b10110, 0b11001, 0b10001, 0b10001, 0b11110]),
    ('c', [0b00000, 0b00000, 0b01110, 0b10000, 0b10000, 0b10001, 0b01110]),
    ('d', [0b00001, 0b00001, 0b01101, 0b10011, 0b10001, 0b10001, 0b01111]),
    ('e', [0b00000, 0b00000, 0b01110, 0b10001, 0b11111, 0b10000, 0b01110]),
    ('f', [0b00110, 0b01001, 0b01000, 0b11100, 0b01000, 0b01000, 0b01000]),
    ('g', [0b00000, 0b01111, 0b10001, 0b10001, 0b01111, 0b00001, 0b01110]),
    ('h', [0b10000, 0b10000, 0b10110, 0b11001, 0b10001, 0b10001, 0b10001]),
    ('i', [0b00100, 0b00000, 0b01100, 0b00100, 0b00100, 0b00100, 0b01110]),
    ('j', [0b00010, 0b00000, 0b00110, 0b00010, 0b00010, 0b10010, 0b01100]),
    ('k', [0b10000, 0b10000, 0b10010, 0b10100, 0b11000, 0b10100, 0b10010]),
    ('l', [0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110]),
    ('m', [0b00000, 0b00000, 0b11010, 0b10101, 0b10101, 0b10001, 0b10001]),
    ('n', [0b00000, 0b00000, 0b10110, 0b11001, 0b10001, 0b10001, 0b10001]),
    ('o', [0b00000, 0b00000, 0b01110, 0b10001, 0b10001, 0b10001, 0b01110]),
    ('p', [0b00000, 0b00000, 0b11110, 0b10001, 0b11110, 0b10000, 0b10000]),
    ('q', [0b00000, 0b00000, 0b01101, 0b10011, 0b01111, 0b00001, 0b00001]),
    ('r', [0b00000, 0b00000, 0b10110, 0b11001, 0b10000, 0b10000, 0b10000]),
    ('s', [0b00000, 0b00000, 0b01110, 0b10000, 0b01110, 0b00001, 0b11110]),
    ('t', [0b01000, 0b01000, 0b11100, 0b01000, 0b01000, 0b01001, 0b00110]),
    ('u', [0b00000, 0b00000, 0b10001, 0b10001, 0b10001, 0b10011, 0b01101]),
    ('v', [0b00000, 0b00000, 0b10001, 0b10001, 0b10001, 0b01010, 0b00100]),
    ('w', [0b00000, 0b00000, 0b10001, 0b10001, 0b10101, 0b10101, 0b01010]),
    ('x', [0b00000, 0b00000, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001]),
    ('y', [0b00000, 0b00000, 0b10001, 0b10001, 0b01111, 0b00001, 0b01110]),
    ('z', [0b00000, 0b00000, 0b11111, 0b00010, 0b00100, 0b01000, 0b11111]),
    // The zero is dotted-slashed so it cannot be mistaken for an O.
    ('0', [0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110]),
    ('1', [0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110]),
    ('2', [0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111]),
    ('3', [0b11111, 0b00010, 0b00100, 0b00010, 0b00001, 0b10001, 0b01110]),
    ('4', [0b00010, 0b00110, 0b01010, 0b10010, 0b11111, 0b00010, 0b00010]),
    ('5', [0b11111, 0b10000, 0b11110, 0b00001, 0b00001, 0b10001, 0b01110]),
    ('6', [0b00110, 0b01000, 0b10000, 0b11110, 0b10001, 0b10001, 0b01110]),
    ('7', [0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b01000, 0b01000]),
    ('8', [0b01110, 0b10001, 0b10001, 0b01110, 0b10001, 0b10001, 0b01110]),
    ('9', [0b01110, 0b10001, 0b10001, 0b01111, 0b00001, 0b00010, 0b01100]),
    (' ', [0b00000, 0b00000, 0b00000, 0b00000, 0b00000, 0b00000, 0b00000]),
    ('.', [0b00000, 0b00000, 0b00000, 0b00000, 0b00000, 0b01100, 0b01100]),
    (',', [0b00000, 0b00000, 0b00000, 0b00000, 0b01100, 0b00100, 0b01000]),
    (':', [0b00000, 0b01100, 0b01100, 0b00000, 0b01100, 0b01100, 0b00000]),
    (';', [0b00000, 0b01100, 0b01100, 0b00000, 0b01100, 0b00100, 0b01000]),
    ('-', [0b00000, 0b00000, 0b00000, 0b11111, 0b00000, 0b00000, 0b00000]),
    ('+', [0b00000, 0b00100, 0b00100, 0b11111, 0b00100, 0b00100, 0b00000]),
    ('_', [0b00000, 0b00000, 0b00000, 0b00000, 0b00000, 0b00000, 0b11111]),
    ('/', [0b00000, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0b00000]),
    ('(', [0b00010, 0b00100, 0b01000, 0b01000, 0b01000, 0b00100, 0b00010]),
    (')', [0b01000, 0b00100, 0b00010, 0b00010, 0b00010, 0b00100, 0b01000]),
    ('=', [0b00000, 0b00000, 0b11111, 0b00000, 0b11111, 0b00000, 0b00000]),
    ('%', [0b11000, 0b11001, 0b00010, 0b00100, 0b01000, 0b10011, 0b00011]),
    ('#', [0b01010, 0b01010, 0b11111, 0b01010, 0b11111, 0b01010, 0b01010]),
    ('!', [0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00000, 0b00100]),
    ('?', [0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b00000, 0b00100]),
    ('\'', [0b00100, 0b00100, 0b00000, 0b00000, 0b00000, 0b00000, 0b00000]),
    ('"', [0b01010, 0b01010, 0b00000, 0b00000, 0b00000, 0b00000, 0b00000]),
    ('|', [0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100]),
    ('[', [0b01110, 0b01000, 0b01000, 0b01000, 0b01000, 0b01000, 0b01110]),
    (']', [0b01110, 0b00010, 0b00010, 0b00010, 0b00010, 0b00010, 0b01110]),
    ('<', [0b00010, 0b00100, 0b01000, 0b10000, 0b01000, 0b00100, 0b00010]),
    ('>', [0b01000, 0b00100, 0b00010, 0b00001, 0b00010, 0b00100, 0b01000]),
    ('*', [0b00000, 0b00100, 0b10101, 0b01110, 0b10101, 0b00100, 0b00000]),
];

/// The glyph of `c`, or `None` when the table does not cover it.
pub fn glyph(c: char) -> Option<&'static Glyph> {
    GLYPHS.iter().find(|(g, _)| *g == c).map(|(_, bits)| bits)
}

/// The glyph drawn for `c`: its own, or [`UNKNOWN`].
pub fn glyph_or_unknown(c: char) -> &'static Glyph {
    glyph(c).unwrap_or(&UNKNOWN)
}

/// Width in image pixels of `text` drawn at `scale`: one [`ADVANCE`] per
/// character, minus the trailing spacing column so that centring is exact.
/// Saturates instead of overflowing, so absurd inputs cannot panic.
pub fn text_width(text: &str, scale: usize) -> usize {
    let n = text.chars().count();
    if n == 0 {
        return 0;
    }
    n.saturating_mul(ADVANCE).saturating_sub(1).saturating_mul(scale)
}

/// Height in image pixels of one line of text drawn at `scale`.
pub fn text_height(scale: usize) -> usize {
    GLYPH_HEIGHT.saturating_mul(scale)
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
pub fn draw_text(pixels: &mut [u8], width: usize, x: usize, y: usize, text: &str, scale: usize, ink: u8) {
    if width == 0 || scale == 0 {
        return;
    }
    let height = pixels.len() / width;
    if y >= height {
        return;
    }
    let step = ADVANCE.saturating_mul(scale);
    for (i, c) in text.chars().enumerate() {
        let gx = match i.checked_mul(step).and_then(|dx| x.checked_add(dx)) {
            Some(gx) if gx < width => gx,
            // Characters only move right, so once one is off the image all the rest are.
            _ => break,
        };
        let bits = glyph_or_unknown(c);
        for (row, mask) in bits.iter().enumerate() {
            for col in 0..GLYPH_WIDTH {
                if mask & (0b10000 >> col) != 0 {
                    let px = gx.saturating_add(col.saturating_mul(scale));
                    let py = y.saturating_add(row.saturating_mul(scale));
                    fill_block(pixels, width, height, px, py, scale, ink);
                }
            }
        }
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

    /// The characters the contact sheet is promised to render (the brief's list).
    const REQUIRED: &str = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789 .,:;-+_/()=%#!?'\"|";

    #[test]
    fn every_listed_character_has_a_real_glyph() {
        for c in REQUIRED.chars().chain(SUPPORTED.chars()) {
            let g = glyph(c).unwrap_or_else(|| panic!("no glyph for {c:?}"));
            assert_ne!(*g, UNKNOWN, "glyph of {c:?} is the unknown box");
            assert!(g.iter().all(|row| *row < 0b100000), "glyph of {c:?} is wider than 5 columns");
        }
        assert_eq!(SUPPORTED.chars().count(), GLYPHS.len(), "SUPPORTED and the table disagree");
    }

    #[test]
    fn glyphs_are_pairwise_distinct() {
        // Distinct bitmaps mean no two characters read the same (e.g. 0/O, 1/l/I/|).
        for (i, (a, ga)) in GLYPHS.iter().enumerate() {
            for (b, gb) in &GLYPHS[i + 1..] {
                assert_ne!(ga, gb, "{a:?} and {b:?} share a glyph");
            }
        }
    }

    #[test]
    fn unknown_characters_fall_back_to_the_box() {
        assert!(glyph('\u{e9}').is_none());
        assert_eq!(*glyph_or_unknown('\u{e9}'), UNKNOWN);
        assert_eq!(*glyph_or_unknown('~'), UNKNOWN);
    }

    #[test]
    fn text_width_counts_characters_without_trailing_space() {
        assert_eq!(text_width("", 2), 0);
        assert_eq!(text_width("A", 1), 5);
        assert_eq!(text_width("AB", 1), 11);
        assert_eq!(text_width("AB", 2), 22);
        assert_eq!(text_width("\u{e9}\u{e9}", 3), 33, "width counts chars, not bytes");
        assert_eq!(text_width("A", usize::MAX), usize::MAX);
    }

    #[test]
    fn draw_text_sets_exactly_the_glyph_pixels() {
        let (w, h) = (12, 16);
        let mut px = vec![255u8; w * h];
        draw_text(&mut px, w, 1, 1, "L", 2, 0);
        // 'L' is the left column (rows 0..6) plus the bottom row.
        let expected_ink = (7 + 4) * 4; // 11 font pixels, each 2x2
        assert_eq!(px.iter().filter(|&&p| p == 0).count(), expected_ink);
        assert_eq!(px[w + 1], 0, "top-left of the L");
        assert_eq!(px[w + 3], 255, "right of the L's stem");
        assert_eq!(px[(1 + 13) * w + 1 + 9], 0, "bottom-right of the L's foot");
        assert_eq!(px[0], 255, "nothing above or left of the origin");
    }

    #[test]
    fn draw_text_clips_at_edges_without_panicking() {
        let (w, h) = (10, 6);
        let mut px = vec![255u8; w * h];
        // Runs off the right and bottom edges.
        draw_text(&mut px, w, 7, 3, "HELLO WORLD \u{e9}", 3, 0);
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
        let mut one = [255u8; 1];
        draw_text(&mut one, 1, 0, 0, "E", 4, 0); // only the top-left font pixel shows
        assert_eq!(one, [0]);
    }

    #[test]
    fn draw_text_with_zero_scale_draws_nothing() {
        let mut px = vec![255u8; 100];
        draw_text(&mut px, 10, 0, 0, "A", 0, 0);
        assert!(px.iter().all(|&p| p == 255));
    }
}
