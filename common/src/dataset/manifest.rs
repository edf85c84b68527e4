//! `manifest.json`: what a dataset folder holds, written last by the writer.

use serde::{Deserialize, Serialize};

use crate::interaction::FRAMES_PER_STATE;

/// File name of the manifest inside a dataset folder.
pub const MANIFEST_FILE: &str = "manifest.json";
/// Value of [`Manifest::format`]: tells a dataset folder from any other JSON.
pub const FORMAT_NAME: &str = "hri-dataset";
/// The only [`Manifest::format_version`] this code reads and writes.
pub const FORMAT_VERSION: u32 = 1;
/// Value of [`Manifest::depth_encoding`]: how depth frames map to bytes.
pub const DEPTH_ENCODING: &str = "u8, 0 = nearest, 255 = farthest or no reading";

/// The contents of `manifest.json`.
///
/// Unknown fields are ignored when reading, so that a tool may add its own
/// notes; anything that changes the meaning of the files bumps `format_version`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    /// Always [`FORMAT_NAME`].
    pub format: String,
    /// Always [`FORMAT_VERSION`].
    pub format_version: u32,
    /// Width and height in pixels of every frame PNG.
    pub frame_size: usize,
    /// Frames per state and per modality: always [`FRAMES_PER_STATE`].
    pub frames_per_state: usize,
    /// Human-readable description of the depth byte scale ([`DEPTH_ENCODING`]).
    /// Informative: the reader does not interpret it.
    pub depth_encoding: String,
    /// Number of data rows in `steps.csv`.
    pub steps: usize,
    /// Number of distinct episodes in `steps.csv`.
    pub episodes: usize,
    /// True when every step carries a human-evaluator label (a test set).
    /// An empty dataset has no labels.
    pub has_labels: bool,
    /// Free text: where and how the data was recorded.
    pub description: String,
}

impl Manifest {
    /// A version-1 manifest with the constant fields filled in.
    pub fn new(
        frame_size: usize,
        steps: usize,
        episodes: usize,
        has_labels: bool,
        description: impl Into<String>,
    ) -> Manifest {
        Manifest {
            format: FORMAT_NAME.to_owned(),
            format_version: FORMAT_VERSION,
            frame_size,
            frames_per_state: FRAMES_PER_STATE,
            depth_encoding: DEPTH_ENCODING.to_owned(),
            steps,
            episodes,
            has_labels,
            description: description.into(),
        }
    }

    /// Checks the fields that do not depend on `steps.csv`; the reason names
    /// the field and quotes the bad value.
    pub fn validate(&self) -> Result<(), String> {
        if self.format != FORMAT_NAME {
            return Err(format!(
                "format is {:?}, expected {FORMAT_NAME:?}: this is not an hri dataset manifest",
                self.format
            ));
        }
        if self.format_version != FORMAT_VERSION {
            return Err(format!(
                "format_version is {}, this build reads only version {FORMAT_VERSION}; \
                 use a matching build or convert the dataset",
                self.format_version
            ));
        }
        if self.frames_per_state != FRAMES_PER_STATE {
            return Err(format!("frames_per_state is {}, expected {FRAMES_PER_STATE}", self.frames_per_state));
        }
        if self.frame_size == 0 || u32::try_from(self.frame_size).is_err() {
            return Err(format!("frame_size is {}, expected a positive pixel count that fits a png", self.frame_size));
        }
        if self.episodes > self.steps {
            return Err(format!(
                "episodes ({}) exceeds steps ({}): every episode has at least one step",
                self.episodes, self.steps
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_has_the_documented_keys() {
        let m = Manifest::new(84, 10, 2, true, "lab, day 1");
        let v: serde_json::Value = serde_json::to_value(&m).unwrap();
        let obj = v.as_object().unwrap();
        let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
        keys.sort_unstable();
        assert_eq!(
            keys,
            [
                "depth_encoding",
                "description",
                "episodes",
                "format",
                "format_version",
                "frame_size",
                "frames_per_state",
                "has_labels",
                "steps"
            ]
        );
        assert_eq!(obj["format"], "hri-dataset");
        assert_eq!(obj["format_version"], 1);
        assert_eq!(obj["frames_per_state"], 8);
        let back: Manifest = serde_json::from_value(v).unwrap();
        assert_eq!(back, m);
        assert!(m.validate().is_ok());
    }

    #[test]
    fn unknown_fields_are_ignored() {
        let mut v = serde_json::to_value(Manifest::new(4, 1, 1, false, "")).unwrap();
        v["recorded_by"] = "someone".into();
        let m: Manifest = serde_json::from_value(v).unwrap();
        assert!(m.validate().is_ok());
    }

    #[test]
    fn validate_names_the_bad_field() {
        let ok = Manifest::new(4, 3, 1, false, "");
        type Break = fn(&mut Manifest);
        let cases: [(Break, &str); 5] = [
            (|m| m.format = "other".into(), "format is \"other\""),
            (|m| m.format_version = 2, "format_version is 2"),
            (|m| m.frames_per_state = 4, "frames_per_state is 4"),
            (|m| m.frame_size = 0, "frame_size is 0"),
            (|m| m.episodes = 4, "episodes (4) exceeds steps (3)"),
        ];
        for (break_it, expected) in cases {
            let mut m = ok.clone();
            break_it(&mut m);
            let reason = m.validate().unwrap_err();
            assert!(reason.contains(expected), "{reason:?} should contain {expected:?}");
        }
    }
}
