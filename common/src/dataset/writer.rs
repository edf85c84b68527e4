//! Writing a dataset folder, one step at a time.

use std::collections::HashSet;
use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::interaction::{Modality, State, Step, FRAMES_PER_STATE};

use super::error::DatasetError;
use super::manifest::{Manifest, MANIFEST_FILE};
use super::steps::{episode_dir, frame_path, StepRow, CSV_HEADER, STEPS_FILE};

/// Writes a dataset folder: frame PNGs and `steps.csv` as steps arrive, and
/// `manifest.json` in [`finish`](DatasetWriter::finish).
///
/// The manifest is written last, so a folder without one is recognisably
/// incomplete (the recording crashed or the writer was dropped unfinished) and
/// [`DatasetReader::open`](super::DatasetReader::open) refuses it.
///
/// Steps must come in the documented order: the steps of an episode
/// contiguous, with strictly increasing indices. The reader relies on it (the
/// next state of a step is the next row of the same episode), so the writer
/// refuses to produce a folder the reader would reject.
#[derive(Debug)]
pub struct DatasetWriter {
    dir: PathBuf,
    frame_size: usize,
    description: String,
    csv: BufWriter<File>,
    /// Rows written so far.
    steps: usize,
    /// Distinct episodes written so far.
    episodes: usize,
    /// The (episode, step) of the last row, to check the order.
    last: Option<(u32, u32)>,
    /// Episodes already closed (a step of another episode came after them),
    /// to tell a reopened episode from a new one.
    closed: HashSet<u32>,
    all_labelled: bool,
    /// One encoded PNG, reused between frames to avoid an allocation each.
    png: Vec<u8>,
}

impl DatasetWriter {
    /// Starts a dataset in `dir`, creating the folder (and its parents) when
    /// needed. Refuses a folder that already holds `manifest.json` or
    /// `steps.csv`, so an old dataset is never overwritten or mixed into.
    pub fn create(dir: impl AsRef<Path>, frame_size: usize, description: &str) -> Result<DatasetWriter, DatasetError> {
        let dir = dir.as_ref().to_path_buf();
        if frame_size == 0 || u32::try_from(frame_size).is_err() {
            return Err(DatasetError::InvalidStep {
                reason: format!("frame_size {frame_size} is not a usable png size; give a positive size"),
            });
        }
        fs::create_dir_all(&dir).map_err(|source| DatasetError::Io { path: dir.clone(), source })?;
        let manifest = dir.join(MANIFEST_FILE);
        if manifest.exists() {
            return Err(DatasetError::AlreadyExists { path: manifest });
        }
        // `create_new` rather than an `exists` check: two writers racing for
        // the same folder cannot both win.
        let csv_path = dir.join(STEPS_FILE);
        let file =
            OpenOptions::new().write(true).create_new(true).open(&csv_path).map_err(|source| match source.kind() {
                std::io::ErrorKind::AlreadyExists => DatasetError::AlreadyExists { path: csv_path.clone() },
                _ => DatasetError::Io { path: csv_path.clone(), source },
            })?;
        let mut csv = BufWriter::new(file);
        writeln!(csv, "{CSV_HEADER}").map_err(|source| DatasetError::Io { path: csv_path, source })?;
        Ok(DatasetWriter {
            dir,
            frame_size,
            description: description.to_owned(),
            csv,
            steps: 0,
            episodes: 0,
            last: None,
            closed: HashSet::new(),
            all_labelled: true,
            png: Vec::new(),
        })
    }

    /// The dataset folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Steps written so far.
    pub fn len(&self) -> usize {
        self.steps
    }

    /// True before the first step.
    pub fn is_empty(&self) -> bool {
        self.steps == 0
    }

    /// Writes the 16 frame PNGs of `step`, then appends its row to `steps.csv`.
    ///
    /// The step is checked first (frame size, plane lengths, order), so a
    /// rejected step leaves nothing behind. The row goes in only after all its
    /// frames are on disk, so `steps.csv` never names a frame that was not
    /// written unless a write itself failed.
    pub fn write_step(&mut self, step: &Step) -> Result<(), DatasetError> {
        self.check(step)?;
        let new_episode = self.last.is_none_or(|(episode, _)| episode != step.episode);
        if new_episode {
            let ep_dir = self.dir.join(episode_dir(step.episode));
            fs::create_dir_all(&ep_dir).map_err(|source| DatasetError::Io { path: ep_dir, source })?;
        }
        let line = self.steps + 2; // header is line 1
        let n = self.frame_size * self.frame_size;
        for modality in Modality::ALL {
            let plane = step.state.frames(modality);
            for (i, frame) in plane.chunks_exact(n).enumerate() {
                let path = self.dir.join(frame_path(step.episode, step.index, modality, i));
                self.write_png(&path, frame, line)?;
            }
        }
        let csv_path = || self.dir.join(STEPS_FILE);
        writeln!(self.csv, "{}", StepRow::of(step).to_csv())
            .map_err(|source| DatasetError::Io { path: csv_path(), source })?;

        if new_episode {
            if let Some((previous, _)) = self.last {
                self.closed.insert(previous);
            }
            self.episodes += 1;
        }
        self.last = Some((step.episode, step.index));
        self.steps += 1;
        self.all_labelled &= step.label.is_some();
        Ok(())
    }

    /// Flushes `steps.csv` and writes `manifest.json`, which marks the folder
    /// complete. `has_labels` is true when every step had a label (and there was
    /// at least one step).
    pub fn finish(mut self) -> Result<Manifest, DatasetError> {
        let csv_path = self.dir.join(STEPS_FILE);
        self.csv.flush().map_err(|source| DatasetError::Io { path: csv_path.clone(), source })?;
        // The manifest says the folder is complete: the table it describes is on disk first.
        self.csv.get_ref().sync_all().map_err(|source| DatasetError::Io { path: csv_path, source })?;

        let manifest = Manifest::new(
            self.frame_size,
            self.steps,
            self.episodes,
            self.steps > 0 && self.all_labelled,
            self.description.clone(),
        );
        let mut json = serde_json::to_string_pretty(&manifest).expect("a manifest always serialises");
        json.push('\n');
        // The manifest marks the folder complete, so it is written last and
        // durably: a crash leaves no manifest rather than a truncated one.
        crate::durable::write_file(&self.dir.join(MANIFEST_FILE), json.as_bytes())
            .map_err(|e| DatasetError::Io { path: e.path.clone(), source: e.into() })?;
        tracing::debug!(dir = %self.dir.display(), steps = self.steps, episodes = self.episodes, "dataset written");
        Ok(manifest)
    }

    fn check(&self, step: &Step) -> Result<(), DatasetError> {
        let invalid = |reason: String| Err(DatasetError::InvalidStep { reason });
        let at = format!("episode {} step {}", step.episode, step.index);
        let state = &step.state;
        if state.frame_size != self.frame_size {
            return invalid(format!(
                "{at}: frame_size is {}, the dataset's is {}; resize the frames or start another dataset",
                state.frame_size, self.frame_size
            ));
        }
        let expected = State::plane_len(self.frame_size);
        for (name, plane) in [("gray", &state.gray), ("depth", &state.depth)] {
            if plane.len() != expected {
                return invalid(format!(
                    "{at}: {name} plane has {} bytes, expected {expected} \
                     ({FRAMES_PER_STATE} frames of {size}x{size})",
                    plane.len(),
                    size = self.frame_size
                ));
            }
        }
        match self.last {
            Some((episode, index)) if episode == step.episode && step.index <= index => {
                invalid(format!("{at}: steps of an episode must have increasing indices, the previous one was {index}"))
            }
            Some((episode, _)) if episode != step.episode && self.closed.contains(&step.episode) => invalid(format!(
                "{at}: episode {} was already closed by episode {episode}; \
                     write the steps of an episode contiguously",
                step.episode
            )),
            _ => Ok(()),
        }
    }

    fn write_png(&mut self, path: &Path, frame: &[u8], line: usize) -> Result<(), DatasetError> {
        let side = self.frame_size as u32; // checked in `create`
        self.png.clear();
        let encoded = (|| {
            let mut encoder = png::Encoder::new(&mut self.png, side, side);
            encoder.set_color(png::ColorType::Grayscale);
            encoder.set_depth(png::BitDepth::Eight);
            // Frames are small and many; the fast setting keeps recording cheap
            // and still shrinks them well below raw size.
            encoder.set_compression(png::Compression::Fast);
            let mut writer = encoder.write_header()?;
            writer.write_image_data(frame)?;
            writer.finish()
        })();
        encoded.map_err(|e| DatasetError::BadFrame {
            path: path.to_path_buf(),
            row: line,
            reason: format!("png encoding failed: {e}"),
        })?;
        // One write of the whole encoded file: buffered, and any error surfaces
        // here rather than in a silent flush on drop.
        fs::write(path, &self.png).map_err(|source| DatasetError::Io { path: path.to_path_buf(), source })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interaction::{Action, Events};

    fn step(episode: u32, index: u32, frame_size: usize, label: Option<Action>) -> Step {
        let mut state = State::blank(frame_size);
        // Distinct, recognisable bytes per frame and modality.
        for (k, b) in state.gray.iter_mut().enumerate() {
            *b = (k as u32 + episode * 31 + index * 7) as u8;
        }
        for (k, b) in state.depth.iter_mut().enumerate() {
            *b = 255 - (k as u32 + index) as u8;
        }
        Step {
            episode,
            index,
            state,
            action: Action::LookTowardsHuman,
            events: Events { handshake: false, eye_contact: true, smile: index % 2 == 1 },
            terminal: false,
            label,
        }
    }

    #[test]
    fn writes_the_documented_files() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("nested").join("set");
        let mut w = DatasetWriter::create(&dir, 4, "unit test").unwrap();
        w.write_step(&step(3, 0, 4, Some(Action::Wait))).unwrap();
        w.write_step(&step(3, 2, 4, Some(Action::Handshake))).unwrap();
        w.write_step(&step(5, 0, 4, None)).unwrap();
        assert_eq!(w.len(), 3);
        // No manifest until finish: an unfinished folder is recognisable.
        assert!(!dir.join("manifest.json").exists());
        let m = w.finish().unwrap();
        assert_eq!((m.steps, m.episodes, m.has_labels, m.frame_size), (3, 2, false, 4));
        assert_eq!(m.description, "unit test");

        let csv = fs::read_to_string(dir.join("steps.csv")).unwrap();
        assert_eq!(
            csv,
            "episode,step,action,handshake,eye_contact,smile,terminal,label\n\
             3,0,LTH,0,1,0,0,W\n\
             3,2,LTH,0,1,0,0,HS\n\
             5,0,LTH,0,1,0,0,\n"
        );
        for (ep, st) in [(3, 0), (3, 2), (5, 0)] {
            for i in 0..FRAMES_PER_STATE {
                for prefix in ["gray", "depth"] {
                    let p = dir.join(format!("frames/ep{ep:04}/{prefix}_{st:06}_{i}.png"));
                    assert!(p.is_file(), "{} missing", p.display());
                }
            }
        }
        let json: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
        assert_eq!(json["steps"], 3);
        assert!(!dir.join(format!("manifest.json{}", crate::durable::TMP_SUFFIX)).exists());
    }

    #[test]
    fn has_labels_needs_every_step_labelled() {
        let tmp = tempfile::tempdir().unwrap();
        let mut w = DatasetWriter::create(tmp.path().join("a"), 2, "").unwrap();
        w.write_step(&step(0, 0, 2, Some(Action::WaveHand))).unwrap();
        w.write_step(&step(0, 1, 2, Some(Action::Wait))).unwrap();
        assert!(w.finish().unwrap().has_labels);

        let empty = DatasetWriter::create(tmp.path().join("b"), 2, "").unwrap();
        let m = empty.finish().unwrap();
        assert_eq!((m.steps, m.episodes, m.has_labels), (0, 0, false));
    }

    #[test]
    fn refuses_a_folder_that_holds_a_dataset() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        DatasetWriter::create(dir, 2, "").unwrap().finish().unwrap();
        let err = DatasetWriter::create(dir, 2, "").unwrap_err();
        assert!(matches!(&err, DatasetError::AlreadyExists { path } if path.ends_with("manifest.json")), "{err}");
        assert!(err.to_string().contains("already holds a dataset"), "{err}");

        // An unfinished dataset (steps.csv, no manifest) is refused too.
        let dir = tmp.path().join("unfinished");
        drop(DatasetWriter::create(&dir, 2, "").unwrap());
        let err = DatasetWriter::create(&dir, 2, "").unwrap_err();
        assert!(matches!(&err, DatasetError::AlreadyExists { path } if path.ends_with("steps.csv")), "{err}");
    }

    #[test]
    fn rejects_bad_frame_size_argument() {
        let tmp = tempfile::tempdir().unwrap();
        let err = DatasetWriter::create(tmp.path(), 0, "").unwrap_err();
        assert!(matches!(err, DatasetError::InvalidStep { .. }), "{err}");
        assert!(!tmp.path().join("steps.csv").exists());
    }

    #[test]
    fn rejects_invalid_steps_and_leaves_nothing_behind() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let mut w = DatasetWriter::create(dir, 4, "").unwrap();

        let reason = |w: &mut DatasetWriter, s: &Step| match w.write_step(s) {
            Err(DatasetError::InvalidStep { reason }) => reason,
            other => panic!("expected InvalidStep, got {other:?}"),
        };
        let r = reason(&mut w, &step(0, 0, 3, None));
        assert!(r.contains("frame_size is 3, the dataset's is 4"), "{r}");
        let mut short = step(0, 0, 4, None);
        short.state.depth.pop();
        let r = reason(&mut w, &short);
        assert!(r.contains("depth plane has 127 bytes, expected 128"), "{r}");
        assert!(!dir.join("frames").join("ep0000").exists());

        w.write_step(&step(0, 5, 4, None)).unwrap();
        let r = reason(&mut w, &step(0, 5, 4, None));
        assert!(r.contains("increasing indices"), "{r}");
        let r = reason(&mut w, &step(0, 4, 4, None));
        assert!(r.contains("increasing indices"), "{r}");
        w.write_step(&step(1, 0, 4, None)).unwrap();
        let r = reason(&mut w, &step(0, 6, 4, None));
        assert!(r.contains("episode 0 was already closed"), "{r}");
        // Going back to episode 0 failed, so episode 1 still continues fine.
        w.write_step(&step(1, 1, 4, None)).unwrap();
        let m = w.finish().unwrap();
        assert_eq!((m.steps, m.episodes), (3, 2));
        assert_eq!(fs::read_to_string(dir.join("steps.csv")).unwrap().lines().count(), 4);
    }
}
