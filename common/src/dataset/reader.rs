//! Reading a dataset folder: the manifest and the whole steps table up front,
//! the frames of a step on demand.

use std::collections::HashSet;
use std::fs::File;
use std::io::{BufReader, ErrorKind};
use std::path::{Path, PathBuf};

use crate::interaction::{Modality, State, Step};

use super::error::DatasetError;
use super::manifest::{Manifest, MANIFEST_FILE};
use super::steps::{frame_path, StepRow, CSV_HEADER, STEPS_FILE};

/// A validated dataset folder.
///
/// [`open`](DatasetReader::open) reads `manifest.json` and all of `steps.csv`,
/// so that a malformed table fails at once rather than hours into training;
/// frames are only loaded by [`read_step`](DatasetReader::read_step), as they
/// are most of the bytes.
///
/// Errors about a step report the **line of `steps.csv`** as an editor shows
/// it: the header is line 1, so row `i` (0-based, as [`row`](DatasetReader::row)
/// and [`read_step`](DatasetReader::read_step) count) is line `i + 2`; see
/// [`DatasetReader::csv_line`].
#[derive(Debug, Clone)]
pub struct DatasetReader {
    dir: PathBuf,
    manifest: Manifest,
    rows: Vec<StepRow>,
}

impl DatasetReader {
    /// Opens the dataset in `dir`: reads and validates `manifest.json`, parses
    /// every row of `steps.csv` and checks that
    ///
    /// - the header is exactly the documented one,
    /// - every field parses (short action names, `0`/`1`, empty or a short
    ///   name as label),
    /// - the steps of an episode are contiguous with strictly increasing
    ///   indices (so every (episode, step) pair is unique),
    /// - every row has a label when the manifest says `has_labels`,
    /// - the manifest's `steps` and `episodes` match the table.
    ///
    /// A folder without `manifest.json` is refused: the writer writes it last,
    /// so its absence means the recording never finished.
    pub fn open(dir: impl AsRef<Path>) -> Result<DatasetReader, DatasetError> {
        let dir = dir.as_ref().to_path_buf();
        let manifest = read_manifest(&dir)?;
        let rows = read_rows(&dir, &manifest)?;

        let manifest_error = |reason: String| DatasetError::Manifest { path: dir.join(MANIFEST_FILE), reason };
        if rows.len() != manifest.steps {
            return Err(manifest_error(format!(
                "it says steps: {} but {STEPS_FILE} has {} data rows; \
                 the table was cut short or edited, restore it or fix the count",
                manifest.steps,
                rows.len()
            )));
        }
        // Contiguity was checked row by row, so episodes are the runs of rows.
        let episodes = rows.iter().zip(rows.iter().skip(1)).filter(|(a, b)| a.episode != b.episode).count()
            + usize::from(!rows.is_empty());
        if episodes != manifest.episodes {
            return Err(manifest_error(format!(
                "it says episodes: {} but {STEPS_FILE} holds {episodes} episodes; \
                 restore the table or fix the count",
                manifest.episodes
            )));
        }
        Ok(DatasetReader { dir, manifest, rows })
    }

    /// The dataset folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// Number of steps (data rows of `steps.csv`).
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The metadata of step row `i` (0-based, in file order), without frames.
    ///
    /// # Panics
    /// When `i >= self.len()`, like slice indexing.
    pub fn row(&self, i: usize) -> &StepRow {
        &self.rows[i]
    }

    /// All rows, in file order.
    pub fn rows(&self) -> &[StepRow] {
        &self.rows
    }

    /// The line of `steps.csv` that holds row `i`: `i + 2`, the header being line 1.
    pub fn csv_line(i: usize) -> usize {
        i + 2
    }

    /// Loads step row `i` with its 16 frames, checking that each PNG exists, is
    /// 8-bit grayscale and is `frame_size` x `frame_size`.
    ///
    /// # Panics
    /// When `i >= self.len()`, like slice indexing.
    pub fn read_step(&self, i: usize) -> Result<Step, DatasetError> {
        let row = self.rows[i];
        let line = Self::csv_line(i);
        let size = self.manifest.frame_size;
        let n = size * size;
        let mut state = State::blank(size);
        for modality in Modality::ALL {
            let plane = state.frames_mut(modality);
            for (f, frame) in plane.chunks_exact_mut(n).enumerate() {
                let path = self.dir.join(frame_path(row.episode, row.step, modality, f));
                read_png(&path, size, frame, line)?;
            }
        }
        Ok(Step {
            episode: row.episode,
            index: row.step,
            state,
            action: row.action,
            events: row.events,
            terminal: row.terminal,
            label: row.label,
        })
    }

    /// Loads every step, in file order; stops at the first error.
    pub fn read_all(&self) -> Result<Vec<Step>, DatasetError> {
        (0..self.len()).map(|i| self.read_step(i)).collect()
    }
}

fn read_manifest(dir: &Path) -> Result<Manifest, DatasetError> {
    let path = dir.join(MANIFEST_FILE);
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == ErrorKind::NotFound => {
            return Err(DatasetError::Manifest {
                reason: format!(
                    "the file is missing: \"{}\" is not a dataset folder, or its recording never \
                     finished (the writer writes {MANIFEST_FILE} last); re-record or pick another folder",
                    dir.display()
                ),
                path,
            })
        }
        Err(source) => return Err(DatasetError::Io { path, source }),
    };
    let manifest: Manifest = serde_json::from_str(&text)
        .map_err(|e| DatasetError::Manifest { path: path.clone(), reason: format!("not a valid manifest: {e}") })?;
    manifest.validate().map_err(|reason| DatasetError::Manifest { path, reason })?;
    Ok(manifest)
}

fn read_rows(dir: &Path, manifest: &Manifest) -> Result<Vec<StepRow>, DatasetError> {
    let path = dir.join(STEPS_FILE);
    let text = std::fs::read_to_string(&path).map_err(|source| DatasetError::Io { path: path.clone(), source })?;
    let bad = |line: usize, reason: String| DatasetError::BadRow { path: path.clone(), line, reason };

    // Tolerate CRLF (the file may have passed through a spreadsheet) and the
    // final line break, nothing more.
    let mut lines: Vec<&str> = text.split('\n').map(|l| l.strip_suffix('\r').unwrap_or(l)).collect();
    if lines.last() == Some(&"") {
        lines.pop();
    }
    match lines.first() {
        None => return Err(bad(1, format!("the file is empty, expected the header {CSV_HEADER:?}"))),
        Some(&header) if header != CSV_HEADER => {
            return Err(bad(1, format!("header is {header:?}, expected exactly {CSV_HEADER:?}")))
        }
        Some(_) => {}
    }

    let mut rows = Vec::with_capacity(lines.len() - 1);
    let mut closed = HashSet::new();
    for (i, text) in lines[1..].iter().enumerate() {
        let line = DatasetReader::csv_line(i);
        if text.is_empty() {
            return Err(bad(line, "empty line; remove it".into()));
        }
        let row = StepRow::parse_csv(text).map_err(|reason| bad(line, reason))?;
        if let Some(prev) = rows.last().copied() {
            let StepRow { episode, step, .. } = prev;
            if row.episode == episode && row.step <= step {
                let what = if row.step == step { "duplicates" } else { "comes after" };
                return Err(bad(
                    line,
                    format!(
                        "episode {} step {} {what} step {step} on line {}; \
                         steps of an episode must have strictly increasing indices",
                        row.episode,
                        row.step,
                        line - 1
                    ),
                ));
            }
            if row.episode != episode {
                closed.insert(episode);
                if closed.contains(&row.episode) {
                    return Err(bad(
                        line,
                        format!(
                            "episode {} appears again after other episodes; \
                             the rows of an episode must be contiguous",
                            row.episode
                        ),
                    ));
                }
            }
        }
        if manifest.has_labels && row.label.is_none() {
            return Err(bad(
                line,
                format!("label is empty but {MANIFEST_FILE} says has_labels: true; label the step or fix the manifest"),
            ));
        }
        rows.push(row);
    }
    Ok(rows)
}

/// Decodes the PNG at `path` into `out` (`size * size` bytes).
fn read_png(path: &Path, size: usize, out: &mut [u8], line: usize) -> Result<(), DatasetError> {
    let file = File::open(path).map_err(|source| match source.kind() {
        ErrorKind::NotFound => DatasetError::MissingFrame { path: path.to_path_buf(), row: line },
        _ => DatasetError::Io { path: path.to_path_buf(), source },
    })?;
    let bad = |reason: String| DatasetError::BadFrame { path: path.to_path_buf(), row: line, reason };

    let mut decoder = png::Decoder::new(BufReader::new(file));
    // No expansion or stripping: the bytes on disk are the bytes of the state,
    // and anything but 8-bit gray must be reported, not silently converted.
    decoder.set_transformations(png::Transformations::IDENTITY);
    let mut reader = decoder
        .read_info()
        .map_err(|e| bad(format!("not a readable png ({e}); re-export it as an 8-bit grayscale png")))?;
    let info = reader.info();
    if (info.width as usize, info.height as usize) != (size, size) {
        return Err(DatasetError::FrameSize {
            path: path.to_path_buf(),
            row: line,
            expected: size,
            found_width: info.width,
            found_height: info.height,
        });
    }
    if info.color_type != png::ColorType::Grayscale || info.bit_depth != png::BitDepth::Eight {
        return Err(bad(format!(
            "it is {:?} with {} bits per sample, expected 8-bit grayscale; re-export it as such",
            info.color_type, info.bit_depth as u8
        )));
    }
    if reader.output_buffer_size() != out.len() {
        return Err(bad(format!("it decodes to {} bytes, expected {}", reader.output_buffer_size(), out.len())));
    }
    reader.next_frame(out).map_err(|e| bad(format!("corrupt image data ({e}); restore or re-export the file")))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::DatasetWriter;
    use crate::interaction::{Action, Events};
    use rand::rngs::StdRng;
    use rand::{Rng, RngCore, SeedableRng};
    use std::fs;

    const SIZE: usize = 5;

    fn random_step(rng: &mut StdRng, episode: u32, index: u32, label: Option<Action>) -> Step {
        let mut state = State::blank(SIZE);
        rng.fill_bytes(&mut state.gray);
        rng.fill_bytes(&mut state.depth);
        Step {
            episode,
            index,
            state,
            action: Action::from_index(rng.random_range(0..4)).unwrap(),
            events: Events::from_array(rng.random()),
            terminal: rng.random(),
            label,
        }
    }

    /// Episode 1 steps 0..3, episode 4 steps 0 and 2 (rows 0..5, lines 2..7).
    fn steps(labels: impl Fn(usize) -> Option<Action>) -> Vec<Step> {
        let mut rng = StdRng::seed_from_u64(7);
        [(1, 0), (1, 1), (1, 2), (4, 0), (4, 2)]
            .into_iter()
            .enumerate()
            .map(|(k, (ep, st))| random_step(&mut rng, ep, st, labels(k)))
            .collect()
    }

    fn write(dir: &Path, steps: &[Step]) -> Manifest {
        let mut w = DatasetWriter::create(dir, SIZE, "reader test").unwrap();
        for s in steps {
            w.write_step(s).unwrap();
        }
        w.finish().unwrap()
    }

    /// A finished, unlabelled 5-step dataset.
    fn dataset() -> (tempfile::TempDir, Vec<Step>) {
        let tmp = tempfile::tempdir().unwrap();
        let steps = steps(|_| None);
        write(tmp.path(), &steps);
        (tmp, steps)
    }

    fn edit_csv(dir: &Path, edit: impl FnOnce(&mut Vec<String>)) {
        let path = dir.join(STEPS_FILE);
        let mut lines: Vec<String> = fs::read_to_string(&path).unwrap().lines().map(String::from).collect();
        edit(&mut lines);
        fs::write(&path, lines.join("\n") + "\n").unwrap();
    }

    fn edit_manifest(dir: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
        let path = dir.join(MANIFEST_FILE);
        let mut v: serde_json::Value = serde_json::from_str(&fs::read_to_string(&path).unwrap()).unwrap();
        edit(&mut v);
        fs::write(&path, v.to_string()).unwrap();
    }

    fn write_png(path: &Path, w: u32, h: u32, color: png::ColorType, depth: png::BitDepth) {
        let samples = match color {
            png::ColorType::Rgb => 3,
            _ => 1,
        };
        let bytes = (w * h) as usize * samples * if depth == png::BitDepth::Sixteen { 2 } else { 1 };
        let mut enc = png::Encoder::new(fs::File::create(path).unwrap(), w, h);
        enc.set_color(color);
        enc.set_depth(depth);
        let mut writer = enc.write_header().unwrap();
        writer.write_image_data(&vec![9u8; bytes]).unwrap();
        writer.finish().unwrap();
    }

    fn bad_row(err: DatasetError) -> (PathBuf, usize, String) {
        match err {
            DatasetError::BadRow { path, line, reason } => (path, line, reason),
            other => panic!("expected BadRow, got {other:?}"),
        }
    }

    #[test]
    fn round_trip_is_byte_identical() {
        let (tmp, steps) = dataset();
        let r = DatasetReader::open(tmp.path()).unwrap();
        assert_eq!(r.len(), 5);
        assert!(!r.is_empty());
        let m = r.manifest();
        assert_eq!((m.steps, m.episodes, m.frame_size, m.has_labels), (5, 2, SIZE, false));
        assert_eq!(m.description, "reader test");
        for (i, s) in steps.iter().enumerate() {
            assert_eq!(*r.row(i), StepRow::of(s));
        }
        assert_eq!(r.read_all().unwrap(), steps);
        assert_eq!(r.read_step(3).unwrap(), steps[3]);
    }

    #[test]
    fn labels_round_trip_present_partial_and_absent() {
        let tmp = tempfile::tempdir().unwrap();
        let all = steps(|k| Action::from_index(k % 4));
        assert!(write(&tmp.path().join("all"), &all).has_labels);
        let r = DatasetReader::open(tmp.path().join("all")).unwrap();
        assert!(r.manifest().has_labels);
        assert_eq!(r.read_all().unwrap(), all);

        let partial = steps(|k| (k == 2).then_some(Action::Handshake));
        assert!(!write(&tmp.path().join("partial"), &partial).has_labels);
        let r = DatasetReader::open(tmp.path().join("partial")).unwrap();
        assert!(!r.manifest().has_labels);
        assert_eq!(r.row(2).label, Some(Action::Handshake));
        assert_eq!(r.row(1).label, None);
        assert_eq!(r.read_all().unwrap(), partial);
    }

    #[test]
    fn empty_dataset_opens() {
        let tmp = tempfile::tempdir().unwrap();
        write(tmp.path(), &[]);
        let r = DatasetReader::open(tmp.path()).unwrap();
        assert!(r.is_empty());
        assert!(r.read_all().unwrap().is_empty());
    }

    #[test]
    fn crlf_line_ends_are_accepted() {
        let (tmp, steps) = dataset();
        let path = tmp.path().join(STEPS_FILE);
        let text = fs::read_to_string(&path).unwrap().replace('\n', "\r\n");
        fs::write(&path, text).unwrap();
        assert_eq!(DatasetReader::open(tmp.path()).unwrap().read_all().unwrap(), steps);
    }

    #[test]
    fn deleted_frame_is_reported_with_file_and_line() {
        let (tmp, _) = dataset();
        let gone = tmp.path().join("frames/ep0004/depth_000000_3.png");
        fs::remove_file(&gone).unwrap();
        // Frames are loaded lazily: the table still opens.
        let r = DatasetReader::open(tmp.path()).unwrap();
        r.read_step(2).unwrap();
        let err = r.read_step(3).unwrap_err();
        let msg = err.to_string();
        match err {
            DatasetError::MissingFrame { path, row } => {
                assert_eq!(path, gone);
                assert_eq!(row, 5); // row index 3, line 5
            }
            other => panic!("expected MissingFrame, got {other:?}"),
        }
        assert!(msg.contains("depth_000000_3.png") && msg.contains("line 5"), "{msg}");
        assert!(matches!(r.read_all(), Err(DatasetError::MissingFrame { row: 5, .. })));
    }

    #[test]
    fn frame_of_wrong_size_is_reported() {
        let (tmp, _) = dataset();
        let path = tmp.path().join("frames/ep0001/gray_000001_7.png");
        write_png(&path, SIZE as u32, SIZE as u32 + 1, png::ColorType::Grayscale, png::BitDepth::Eight);
        let r = DatasetReader::open(tmp.path()).unwrap();
        match r.read_step(1).unwrap_err() {
            DatasetError::FrameSize { path: p, row, expected, found_width, found_height } => {
                assert_eq!(p, path);
                assert_eq!((row, expected, found_width, found_height), (3, SIZE, 5, 6));
            }
            other => panic!("expected FrameSize, got {other:?}"),
        }
    }

    #[test]
    fn frames_that_are_not_8_bit_gray_png_are_reported() {
        let (tmp, _) = dataset();
        let path = tmp.path().join("frames/ep0001/gray_000000_0.png");
        let s = SIZE as u32;
        let good = fs::read(&path).unwrap();
        let r = DatasetReader::open(tmp.path()).unwrap();
        let reason = |r: &DatasetReader| match r.read_step(0).unwrap_err() {
            DatasetError::BadFrame { path: p, row, reason } => {
                assert_eq!((p.as_path(), row), (path.as_path(), 2));
                reason
            }
            other => panic!("expected BadFrame, got {other:?}"),
        };

        write_png(&path, s, s, png::ColorType::Rgb, png::BitDepth::Eight);
        assert!(reason(&r).contains("Rgb with 8 bits"), "{}", reason(&r));
        write_png(&path, s, s, png::ColorType::Grayscale, png::BitDepth::Sixteen);
        assert!(reason(&r).contains("Grayscale with 16 bits"), "{}", reason(&r));
        fs::write(&path, b"not a png at all").unwrap();
        assert!(reason(&r).contains("not a readable png"), "{}", reason(&r));
        fs::write(&path, &good[..good.len() - 20]).unwrap(); // truncated inside IDAT/IEND
        let why = reason(&r);
        assert!(why.contains("corrupt image data") || why.contains("not a readable png"), "{why}");
        fs::write(&path, &good).unwrap();
        r.read_step(0).unwrap();
    }

    #[test]
    fn bad_csv_fields_name_file_line_and_value() {
        for (column, value, expected) in
            [(2, "XX", "column action: \"XX\""), (4, "2", "column eye_contact: \"2\" is not 0 or 1")]
        {
            let (tmp, _) = dataset();
            edit_csv(tmp.path(), |lines| {
                let mut fields: Vec<&str> = lines[4].split(',').collect();
                fields[column] = value;
                lines[4] = fields.join(",");
            });
            let err = DatasetReader::open(tmp.path()).unwrap_err();
            let msg = err.to_string();
            let (path, line, reason) = bad_row(err);
            assert_eq!(path, tmp.path().join("steps.csv"));
            assert_eq!(line, 5); // lines[4] is the fifth line of the file
            assert!(reason.contains(expected), "{reason}");
            assert!(msg.contains("steps.csv\" line 5") && msg.contains(&format!("\"{value}\"")), "{msg}");
        }
    }

    #[test]
    fn wrong_header_is_line_1() {
        let (tmp, _) = dataset();
        edit_csv(tmp.path(), |lines| lines[0] = lines[0].replace("eye_contact", "eyes"));
        let (_, line, reason) = bad_row(DatasetReader::open(tmp.path()).unwrap_err());
        assert_eq!(line, 1);
        assert!(reason.contains("header is \"episode,step,action,handshake,eyes,"), "{reason}");

        fs::write(tmp.path().join(STEPS_FILE), "").unwrap();
        let (_, line, reason) = bad_row(DatasetReader::open(tmp.path()).unwrap_err());
        assert_eq!(line, 1);
        assert!(reason.contains("empty"), "{reason}");
    }

    #[test]
    fn step_count_must_match_the_manifest() {
        let (tmp, _) = dataset();
        edit_csv(tmp.path(), |lines| {
            lines.pop();
        });
        let err = DatasetReader::open(tmp.path()).unwrap_err();
        match &err {
            DatasetError::Manifest { path, reason } => {
                assert_eq!(*path, tmp.path().join("manifest.json"));
                assert!(reason.contains("steps: 5 but steps.csv has 4 data rows"), "{reason}");
            }
            other => panic!("expected Manifest, got {other:?}"),
        }

        let (tmp, _) = dataset();
        edit_manifest(tmp.path(), |m| m["episodes"] = 3.into());
        let err = DatasetReader::open(tmp.path()).unwrap_err();
        assert!(matches!(&err, DatasetError::Manifest { reason, .. } if reason.contains("episodes: 3 but")), "{err}");
    }

    #[test]
    fn order_and_uniqueness_are_checked() {
        let (tmp, _) = dataset();
        edit_csv(tmp.path(), |lines| lines[2] = lines[1].clone()); // line 3 repeats line 2
        let (_, line, reason) = bad_row(DatasetReader::open(tmp.path()).unwrap_err());
        assert_eq!(line, 3);
        assert!(reason.contains("episode 1 step 0 duplicates step 0 on line 2"), "{reason}");

        let (tmp, _) = dataset();
        edit_csv(tmp.path(), |lines| lines.swap(2, 3)); // steps 1, 2 of episode 1 swapped
        let (_, line, reason) = bad_row(DatasetReader::open(tmp.path()).unwrap_err());
        assert_eq!(line, 4);
        assert!(reason.contains("step 1 comes after step 2"), "{reason}");

        let (tmp, _) = dataset();
        edit_csv(tmp.path(), |lines| lines.swap(3, 4)); // episode 4 step 0 between episode 1 rows
        let (_, line, reason) = bad_row(DatasetReader::open(tmp.path()).unwrap_err());
        assert_eq!(line, 5);
        assert!(reason.contains("episode 1 appears again"), "{reason}");

        let (tmp, _) = dataset();
        edit_csv(tmp.path(), |lines| lines.insert(3, String::new()));
        let (_, line, reason) = bad_row(DatasetReader::open(tmp.path()).unwrap_err());
        assert_eq!((line, reason.as_str()), (4, "empty line; remove it"));
    }

    #[test]
    fn has_labels_requires_every_label() {
        let tmp = tempfile::tempdir().unwrap();
        write(tmp.path(), &steps(|_| Some(Action::Wait)));
        edit_csv(tmp.path(), |lines| lines[5] = lines[5].trim_end_matches('W').to_owned());
        let (_, line, reason) = bad_row(DatasetReader::open(tmp.path()).unwrap_err());
        assert_eq!(line, 6);
        assert!(reason.contains("has_labels: true"), "{reason}");
    }

    #[test]
    fn missing_or_bad_manifest_is_refused() {
        let (tmp, _) = dataset();
        fs::remove_file(tmp.path().join(MANIFEST_FILE)).unwrap();
        let err = DatasetReader::open(tmp.path()).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(&err, DatasetError::Manifest { path, .. } if path.ends_with("manifest.json")), "{err}");
        assert!(msg.contains("missing") && msg.contains("never finished"), "{msg}");

        // An unfinished recording looks the same.
        let unfinished = tmp.path().join("unfinished");
        let mut w = DatasetWriter::create(&unfinished, SIZE, "").unwrap();
        w.write_step(&steps(|_| None)[0]).unwrap();
        drop(w);
        assert!(matches!(DatasetReader::open(&unfinished), Err(DatasetError::Manifest { .. })));

        let (tmp, _) = dataset();
        fs::write(tmp.path().join(MANIFEST_FILE), "{ not json").unwrap();
        let err = DatasetReader::open(tmp.path()).unwrap_err();
        assert!(err.to_string().contains("not a valid manifest"), "{err}");

        let (tmp, _) = dataset();
        edit_manifest(tmp.path(), |m| m["format_version"] = 9.into());
        let err = DatasetReader::open(tmp.path()).unwrap_err();
        assert!(err.to_string().contains("format_version is 9"), "{err}");
    }

    #[test]
    fn missing_steps_table_is_an_io_error_naming_it() {
        let (tmp, _) = dataset();
        fs::remove_file(tmp.path().join(STEPS_FILE)).unwrap();
        match DatasetReader::open(tmp.path()).unwrap_err() {
            DatasetError::Io { path, source } => {
                assert_eq!(path, tmp.path().join("steps.csv"));
                assert_eq!(source.kind(), ErrorKind::NotFound);
            }
            other => panic!("expected Io, got {other:?}"),
        }
    }
}
