//! A contact sheet of one interaction state: its 8 gray and 8 depth frames side
//! by side with a caption (action, label, events), as a grayscale PNG.
//!
//! The sheet exists so that a person can check a recorded or simulated step at a
//! glance (does the depth agree with the gray image, does the label make sense)
//! without any viewer that understands the dataset format. Its text is a
//! bitmap [`font`] built into embedded-graphics, so it needs no font files and
//! renders identically everywhere.
//!
//! Layout, top to bottom: frame numbers 1..8, the gray row, the depth row (each
//! row labelled at the left, oldest frame left), then the caption lines. Each
//! frame has a 1-pixel mid-gray border so that black or white frames stay
//! visible against the white background.

pub mod font;

use hri_common::{State, Step, FRAMES_PER_STATE};
use std::path::{Path, PathBuf};

/// Background of the sheet.
const BACKGROUND: u8 = 255;
/// Text colour.
const INK: u8 = 0;
/// Frame border colour: mid-gray, so it shows against both black and white frames.
const BORDER_GRAY: u8 = 128;
/// Scale of all text: 6x10 glyphs at 1x are too small to read comfortably.
const TEXT_SCALE: usize = 2;
/// Blank space around the whole sheet.
const MARGIN: usize = 8;
/// Space between neighbouring frames, and between the frame numbers and the first row.
const GAP: usize = 4;
/// Width of the border around each frame.
const BORDER: usize = 1;
/// Space between the row labels and the first frame column.
const LABEL_GAP: usize = 8;
/// Space between the frames and the first caption line.
const CAPTION_GAP: usize = 8;
/// Extra space between caption lines.
const LINE_SPACING: usize = 3 * TEXT_SCALE;
/// Row labels, top row first.
const ROW_LABELS: [&str; 2] = ["GRAY", "DEPTH"];

/// A grayscale image, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sheet {
    pub width: usize,
    pub height: usize,
    /// `width * height` bytes, 0 black, 255 white.
    pub pixels: Vec<u8>,
}

/// Why a sheet could not be encoded or written.
#[derive(Debug, thiserror::Error)]
pub enum ContactSheetError {
    /// The PNG file could not be created or written.
    #[error("i/o error on \"{}\": {source}; check that the folder exists and is writable", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The PNG encoder rejected the image.
    #[error("PNG encoding failed: {0}")]
    Png(#[from] png::EncodingError),
    /// PNG stores sizes as u32; a sheet this large cannot be a PNG.
    #[error("sheet of {width}x{height} pixels is too large for PNG (at most {max} per side)", max = u32::MAX)]
    TooLarge { width: usize, height: usize },
    /// The pixel buffer does not match the stated size (a hand-built `Sheet`).
    #[error("sheet says {width}x{height} pixels but holds {found} bytes")]
    PixelCount { width: usize, height: usize, found: usize },
}

impl Sheet {
    /// The sheet as an 8-bit grayscale PNG file's bytes.
    pub fn encode_png(&self) -> Result<Vec<u8>, ContactSheetError> {
        let too_large = || ContactSheetError::TooLarge { width: self.width, height: self.height };
        let w = u32::try_from(self.width).map_err(|_| too_large())?;
        let h = u32::try_from(self.height).map_err(|_| too_large())?;
        // Checked here so that a mismatched buffer gets a message naming the sizes,
        // not the encoder's generic complaint.
        if self.width.checked_mul(self.height) != Some(self.pixels.len()) {
            return Err(ContactSheetError::PixelCount {
                width: self.width,
                height: self.height,
                found: self.pixels.len(),
            });
        }
        let mut bytes = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut bytes, w, h);
            encoder.set_color(png::ColorType::Grayscale);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header()?;
            writer.write_image_data(&self.pixels)?;
            writer.finish()?;
        }
        Ok(bytes)
    }

    /// Writes the sheet to `path` as a PNG. The image is encoded in memory
    /// first, so an encoding error leaves no file behind.
    pub fn write_png(&self, path: &Path) -> Result<(), ContactSheetError> {
        let bytes = self.encode_png()?;
        std::fs::write(path, bytes).map_err(|source| ContactSheetError::Io { path: path.to_path_buf(), source })
    }
}

/// The default caption of a step: line 1 "episode E step S", line 2 "action HS   label LTH" (label "-" when None),
/// line 3 "next step events: handshake 1  eye contact 0  smile 1".
///
/// Events are the ones the action led to (e(t+1)), so reading the sheet answers
/// "what did the robot do here, what should it have done, and what happened".
pub fn step_caption(step: &Step) -> Vec<String> {
    let label = step.label.map_or("-", |a| a.short_name());
    let e = step.events;
    vec![
        format!("episode {} step {}", step.episode, step.index),
        format!("action {}   label {}", step.action.short_name(), label),
        format!(
            "next step events: handshake {}  eye contact {}  smile {}",
            u8::from(e.handshake),
            u8::from(e.eye_contact),
            u8::from(e.smile)
        ),
    ]
}

/// Lays out the 8 gray frames in a row, the 8 depth frames in a row below them (oldest left, a small gap between
/// frames, a 1-px mid-gray border around each), row labels "GRAY" and "DEPTH" at the left, frame numbers 1..8
/// above the first row, and `caption` lines of text under the frames, white background, black text.
///
/// Frames are shown at their own size; see [`contact_sheet_scaled`] to enlarge small ones.
pub fn contact_sheet(state: &State, caption: &[String]) -> Sheet {
    contact_sheet_scaled(state, caption, 0)
}

/// Like [`contact_sheet`], but scales frames so each is shown at least `min_side` pixels (nearest-neighbour
/// integer upscale, factor = ceil(min_side / frame_size), at least 1).
///
/// Nearest-neighbour with an integer factor keeps every source pixel a crisp
/// square of its exact value, which is what one wants when inspecting the small
/// frames the networks see.
///
/// A state whose planes are shorter than `frame_size` implies is drawn with the
/// missing frames left blank (white inside their border) rather than panicking:
/// the sheet is a diagnostic tool and is most useful exactly when data is odd.
pub fn contact_sheet_scaled(state: &State, caption: &[String], min_side: usize) -> Sheet {
    let layout = Layout::new(state.frame_size, upscale_factor(state.frame_size, min_side), caption);
    let mut sheet =
        Sheet { width: layout.width, height: layout.height, pixels: vec![BACKGROUND; layout.width * layout.height] };
    let fs = state.frame_size;
    let n = fs * fs;

    for k in 0..FRAMES_PER_STATE {
        let number = (k + 1).to_string();
        let (cell_x, _) = layout.cell_origin(0, k);
        let x = cell_x + (layout.cell_w - font::text_width(&number, TEXT_SCALE)) / 2;
        font::draw_text(&mut sheet.pixels, sheet.width, x, MARGIN, &number, TEXT_SCALE, INK);
    }

    for (row, (label, plane)) in ROW_LABELS.iter().zip([&state.gray, &state.depth]).enumerate() {
        let (_, row_y) = layout.cell_origin(row, 0);
        let y = row_y + (layout.row_h - font::text_height(TEXT_SCALE)) / 2;
        font::draw_text(&mut sheet.pixels, sheet.width, MARGIN, y, label, TEXT_SCALE, INK);
        for k in 0..FRAMES_PER_STATE {
            let (x, y) = layout.frame_origin(row, k);
            draw_border(&mut sheet, x - BORDER, y - BORDER, layout.tile + 2 * BORDER);
            if let Some(frame) = plane.get(k * n..(k + 1) * n) {
                blit_scaled(&mut sheet, x, y, frame, fs, layout.factor);
            }
        }
    }

    for (i, line) in caption.iter().enumerate() {
        let y = layout.caption_y + i * layout.line_h;
        font::draw_text(&mut sheet.pixels, sheet.width, MARGIN, y, line, TEXT_SCALE, INK);
    }
    sheet
}

/// The integer upscale factor that shows a `frame_size` frame at least `min_side` pixels wide.
/// An empty frame (size 0) cannot be enlarged to anything, so it gets 1.
fn upscale_factor(frame_size: usize, min_side: usize) -> usize {
    if frame_size == 0 {
        1
    } else {
        min_side.div_ceil(frame_size).max(1)
    }
}

/// Where everything goes; computed once so that drawing and the sheet's size
/// cannot disagree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Layout {
    factor: usize,
    /// Side of a frame on the sheet, without its border.
    tile: usize,
    /// Width of one frame column: the bordered frame, or the frame number if wider.
    cell_w: usize,
    /// Height of one frame row: the bordered frame, or the row label if taller.
    row_h: usize,
    /// Left edge of the first frame column.
    grid_x: usize,
    /// Top edge of the gray row.
    grid_y: usize,
    /// Top of the first caption line.
    caption_y: usize,
    /// Distance between the tops of two caption lines.
    line_h: usize,
    width: usize,
    height: usize,
}

impl Layout {
    fn new(frame_size: usize, factor: usize, caption: &[String]) -> Layout {
        let text_h = font::text_height(TEXT_SCALE);
        let tile = frame_size * factor;
        let framed = tile + 2 * BORDER;
        let widest_number = (1..=FRAMES_PER_STATE).map(|k| font::text_width(&k.to_string(), TEXT_SCALE)).max();
        let cell_w = framed.max(widest_number.unwrap_or(0));
        let row_h = framed.max(text_h);
        let label_w = ROW_LABELS.iter().map(|l| font::text_width(l, TEXT_SCALE)).max().unwrap_or(0) + LABEL_GAP;

        let grid_x = MARGIN + label_w;
        let grid_y = MARGIN + text_h + GAP;
        let grid_w = FRAMES_PER_STATE * cell_w + (FRAMES_PER_STATE - 1) * GAP;
        let grid_h = ROW_LABELS.len() * row_h + (ROW_LABELS.len() - 1) * GAP;

        let line_h = text_h + LINE_SPACING;
        let caption_y = grid_y + grid_h + CAPTION_GAP;
        let caption_h = if caption.is_empty() { 0 } else { CAPTION_GAP + caption.len() * line_h - LINE_SPACING };
        let caption_w = caption.iter().map(|l| font::text_width(l, TEXT_SCALE)).max().unwrap_or(0);

        let width = MARGIN + (label_w + grid_w).max(caption_w) + MARGIN;
        let height = grid_y + grid_h + caption_h + MARGIN;
        Layout { factor, tile, cell_w, row_h, grid_x, grid_y, caption_y, line_h, width, height }
    }

    /// Top-left corner of the cell of frame `k` in `row` (0 gray, 1 depth).
    fn cell_origin(&self, row: usize, k: usize) -> (usize, usize) {
        (self.grid_x + k * (self.cell_w + GAP), self.grid_y + row * (self.row_h + GAP))
    }

    /// Top-left corner of the frame's first pixel (inside its border), centred in its cell.
    fn frame_origin(&self, row: usize, k: usize) -> (usize, usize) {
        let framed = self.tile + 2 * BORDER;
        let (cx, cy) = self.cell_origin(row, k);
        (cx + (self.cell_w - framed) / 2 + BORDER, cy + (self.row_h - framed) / 2 + BORDER)
    }
}

/// Draws the outline of the `side` x `side` square at (`x`, `y`).
fn draw_border(sheet: &mut Sheet, x: usize, y: usize, side: usize) {
    if side == 0 {
        return;
    }
    let w = sheet.width;
    for i in 0..side {
        sheet.pixels[y * w + x + i] = BORDER_GRAY;
        sheet.pixels[(y + side - 1) * w + x + i] = BORDER_GRAY;
        sheet.pixels[(y + i) * w + x] = BORDER_GRAY;
        sheet.pixels[(y + i) * w + x + side - 1] = BORDER_GRAY;
    }
}

/// Copies the `fs` x `fs` frame to (`x`, `y`), each source pixel a `factor` x `factor` block.
fn blit_scaled(sheet: &mut Sheet, x: usize, y: usize, frame: &[u8], fs: usize, factor: usize) {
    let side = fs * factor;
    for dy in 0..side {
        let src = &frame[(dy / factor) * fs..(dy / factor + 1) * fs];
        let start = (y + dy) * sheet.width + x;
        for (dx, dst) in sheet.pixels[start..start + side].iter_mut().enumerate() {
            *dst = src[dx / factor];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hri_common::{Action, Events};

    /// A state whose gray frame k is constant `k * 30` and depth frame k constant `255 - k * 30`: all 16 values
    /// distinct from each other, from the border gray and (but for depth frame 0) from the background.
    fn constant_state(fs: usize) -> State {
        let n = fs * fs;
        let mut s = State::blank(fs);
        for k in 0..FRAMES_PER_STATE {
            s.gray[k * n..(k + 1) * n].fill((k * 30) as u8);
            s.depth[k * n..(k + 1) * n].fill(255 - (k * 30) as u8);
        }
        s
    }

    fn px(sheet: &Sheet, x: usize, y: usize) -> u8 {
        sheet.pixels[y * sheet.width + x]
    }

    fn caption3() -> Vec<String> {
        vec!["episode 1 step 2".into(), "action HS   label LTH".into(), "events: handshake 1".into()]
    }

    #[test]
    fn upscale_factor_is_ceil_and_at_least_one() {
        assert_eq!(upscale_factor(16, 0), 1);
        assert_eq!(upscale_factor(16, 16), 1);
        assert_eq!(upscale_factor(16, 17), 2);
        assert_eq!(upscale_factor(16, 64), 4);
        assert_eq!(upscale_factor(30, 64), 3);
        assert_eq!(upscale_factor(0, 64), 1);
    }

    #[test]
    fn sheet_size_follows_from_frame_size_scale_and_caption_lines() {
        let s16 = constant_state(16);
        let base = contact_sheet(&s16, &[]);
        // Worked by hand (6x10 glyphs at scale 2): labels "DEPTH" 60 px + 8 gap;
        // 8 cells of 18 px (16 + border) and 7 gaps of 4.
        assert_eq!(base.width, 8 + (60 + 8) + (8 * 18 + 7 * 4) + 8);
        // Margin, numbers 20 px + gap 4, two rows of 20 (the label's height,
        // over the framed 18) with a gap of 4, margin.
        assert_eq!(base.height, 8 + 20 + 4 + (2 * 20 + 4) + 8);
        assert_eq!(base.pixels.len(), base.width * base.height);

        // Upscaling by 4 adds 3 * 16 pixels per frame column; a row grows from
        // the label's 20 to the framed 66.
        let big = contact_sheet_scaled(&s16, &[], 64);
        assert_eq!(big.width - base.width, 8 * 3 * 16);
        assert_eq!(big.height - base.height, 2 * (66 - 20));
        // min_side below the frame size does not shrink.
        assert_eq!(contact_sheet_scaled(&s16, &[], 5), base);

        // Each caption line adds a line height; the first also the gap above the caption.
        let line_h = 20 + LINE_SPACING;
        let one = contact_sheet(&s16, &["x".to_string()]);
        let three = contact_sheet(&s16, &["a".to_string(), "bb".to_string(), "c".to_string()]);
        assert_eq!(one.height, base.height + CAPTION_GAP + 20);
        assert_eq!(three.height, one.height + 2 * line_h);
        assert_eq!(three.width, base.width, "short captions do not widen the sheet");

        // A caption wider than the frames widens the sheet to fit it.
        let long = vec!["W".repeat(100)];
        assert_eq!(contact_sheet(&s16, &long).width, 8 + font::text_width(&long[0], 2) + 8);
    }

    #[test]
    fn gray_row_holds_the_gray_frames_oldest_left() {
        let fs = 12;
        let state = constant_state(fs);
        let sheet = contact_sheet(&state, &caption3());
        let layout = Layout::new(fs, 1, &caption3());
        let mut last_x = 0;
        for k in 0..FRAMES_PER_STATE {
            let (x, y) = layout.frame_origin(0, k);
            assert!(k == 0 || x > last_x, "frame {k} is right of frame {}", k.saturating_sub(1));
            last_x = x;
            for dy in 0..fs {
                for dx in 0..fs {
                    assert_eq!(px(&sheet, x + dx, y + dy), (k * 30) as u8, "gray frame {k} at ({dx},{dy})");
                }
            }
            // The border sits just outside the frame.
            assert_eq!(px(&sheet, x - 1, y - 1), BORDER_GRAY);
            assert_eq!(px(&sheet, x + fs, y + fs), BORDER_GRAY);
            assert_eq!(px(&sheet, x + fs / 2, y - 1), BORDER_GRAY);
        }
        // Independently of the layout: along the middle of the gray row the frame values appear in order.
        let (_, y) = layout.frame_origin(0, 0);
        let row: Vec<u8> = (0..sheet.width).map(|x| px(&sheet, x, y + fs / 2)).collect();
        let firsts: Vec<usize> =
            (0..FRAMES_PER_STATE).map(|k| row.iter().position(|&p| p == (k * 30) as u8).unwrap_or(0)).collect();
        assert!(firsts.windows(2).all(|w| w[0] < w[1]), "frames out of order: {firsts:?}");
    }

    #[test]
    fn depth_row_holds_the_depth_frames_below_the_gray_row() {
        let fs = 10;
        let state = constant_state(fs);
        let sheet = contact_sheet_scaled(&state, &[], 30);
        let layout = Layout::new(fs, 3, &[]);
        for k in 0..FRAMES_PER_STATE {
            let (gx, gy) = layout.frame_origin(0, k);
            let (x, y) = layout.frame_origin(1, k);
            assert_eq!(x, gx, "depth frame {k} is under gray frame {k}");
            assert!(y >= gy + 30 + 2, "depth row is below the gray row");
            for dy in 0..30 {
                for dx in 0..30 {
                    assert_eq!(px(&sheet, x + dx, y + dy), 255 - (k * 30) as u8, "depth frame {k} at ({dx},{dy})");
                }
            }
        }
    }

    #[test]
    fn upscale_is_nearest_neighbour() {
        let fs = 5;
        let mut state = State::blank(fs);
        for (i, p) in state.gray.iter_mut().enumerate() {
            *p = (i % 251) as u8;
        }
        let factor = 3;
        let sheet = contact_sheet_scaled(&state, &[], 13);
        let layout = Layout::new(fs, factor, &[]);
        assert_eq!(layout.tile, 15);
        for k in 0..FRAMES_PER_STATE {
            let frame = state.gray_frame(k);
            let (x, y) = layout.frame_origin(0, k);
            for dy in 0..fs * factor {
                for dx in 0..fs * factor {
                    assert_eq!(px(&sheet, x + dx, y + dy), frame[(dy / factor) * fs + dx / factor]);
                }
            }
        }
    }

    #[test]
    fn caption_renders_ink_only_in_its_band() {
        // Frames at 200 so that every dark pixel on the sheet is text.
        let mut state = State::blank(16);
        state.gray.fill(200);
        state.depth.fill(200);
        let dark_rows = |sheet: &Sheet, from: usize| {
            (from..sheet.height).filter(|&y| (0..sheet.width).any(|x| px(sheet, x, y) < 64)).count()
        };

        let layout = Layout::new(16, 1, &caption3());
        let captioned = contact_sheet(&state, &caption3());
        assert!(dark_rows(&captioned, layout.caption_y) >= 3 * 7 * 2 - 6, "every caption line has ink");
        let band_start = layout.caption_y;
        assert!(dark_rows(&captioned, band_start + layout.line_h * 2) > 0, "third line has ink");

        // Empty caption lines make a band with no ink; no caption makes no band.
        let blank_lines = vec![String::new(); 3];
        let blank = contact_sheet(&state, &blank_lines);
        assert_eq!(blank.height, captioned.height);
        assert_eq!(dark_rows(&blank, band_start), 0);
        let none = contact_sheet(&state, &[]);
        assert!(none.height <= band_start);

        // The labels and numbers are ink too, above the caption band.
        assert!(dark_rows(&none, 0) > 0);
        assert_eq!(px(&none, 0, 0), BACKGROUND);
    }

    #[test]
    fn step_caption_has_the_documented_lines() {
        let step = Step {
            episode: 3,
            index: 12,
            state: State::blank(4),
            action: Action::Handshake,
            events: Events { handshake: true, eye_contact: false, smile: true },
            terminal: false,
            label: Some(Action::LookTowardsHuman),
        };
        assert_eq!(
            step_caption(&step),
            vec!["episode 3 step 12", "action HS   label LTH", "next step events: handshake 1  eye contact 0  smile 1"]
        );
        let unlabelled = Step { label: None, action: Action::Wait, events: Events::default(), ..step.clone() };
        assert_eq!(step_caption(&unlabelled)[1], "action W   label -");
        assert_eq!(step_caption(&unlabelled)[2], "next step events: handshake 0  eye contact 0  smile 0");
        // Every character of a caption is ASCII, so nothing renders as the replacement glyph.
        for line in step_caption(&step) {
            assert!(line.is_ascii(), "{line:?}");
        }
    }

    #[test]
    fn encode_png_round_trips_through_the_decoder() {
        let sheet = contact_sheet_scaled(&constant_state(8), &caption3(), 20);
        let bytes = sheet.encode_png().expect("encodes");
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().expect("png header");
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("png frame");
        assert_eq!((info.width as usize, info.height as usize), (sheet.width, sheet.height));
        assert_eq!(info.color_type, png::ColorType::Grayscale);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        assert_eq!(&buf[..info.buffer_size()], &sheet.pixels[..]);
    }

    #[test]
    fn write_png_writes_the_encoded_bytes_and_reports_the_path() {
        let dir = tempfile::tempdir().expect("tempdir");
        let sheet = contact_sheet(&constant_state(4), &caption3());
        let path = dir.path().join("sheet.png");
        sheet.write_png(&path).expect("writes");
        assert_eq!(std::fs::read(&path).expect("reads back"), sheet.encode_png().expect("encodes"));

        let missing = dir.path().join("no such folder").join("sheet.png");
        match sheet.write_png(&missing) {
            Err(ContactSheetError::Io { path, .. }) => assert_eq!(path, missing),
            other => panic!("expected an i/o error, got {other:?}"),
        }
    }

    #[test]
    fn malformed_sheets_and_states_do_not_panic() {
        let bad = Sheet { width: 3, height: 3, pixels: vec![0; 8] };
        assert!(matches!(bad.encode_png(), Err(ContactSheetError::PixelCount { found: 8, .. })));

        // Planes shorter than the frame size implies: the missing frames stay blank.
        let mut short = constant_state(6);
        short.gray.truncate(36 * 3);
        short.depth.clear();
        let sheet = contact_sheet(&short, &[]);
        let layout = Layout::new(6, 1, &[]);
        let (x, y) = layout.frame_origin(0, 2);
        assert_eq!(px(&sheet, x, y), 60);
        let (x, y) = layout.frame_origin(0, 3);
        assert_eq!(px(&sheet, x, y), BACKGROUND);

        // An empty frame size still gives a sheet of borders and labels.
        let empty = State { frame_size: 0, gray: vec![], depth: vec![] };
        let sheet = contact_sheet_scaled(&empty, &caption3(), 100);
        assert_eq!(sheet.pixels.len(), sheet.width * sheet.height);
        assert!(sheet.encode_png().is_ok());
    }
}
