//! The one error type of the dataset folder: every variant names the file it is
//! about and, where there is one, the line of `steps.csv` it concerns, so that a
//! person can open the folder and find the problem without a debugger.

use std::path::PathBuf;

/// What went wrong while writing or reading a dataset folder.
///
/// Line numbers (`line` in [`DatasetError::BadRow`], `row` in the frame
/// variants) are line numbers of `steps.csv` as a text editor shows them: the
/// header is line 1, so the first step is line 2 and step row `i` (0-based, as
/// [`DatasetReader::row`](super::DatasetReader::row) counts) is line `i + 2`.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A file or folder could not be created, read or written.
    #[error("i/o error on \"{}\": {source}; check that the path exists and is readable/writable", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// `manifest.json` is missing, is not valid JSON, describes another format
    /// or version, or disagrees with `steps.csv`.
    #[error("bad manifest \"{}\": {reason}", path.display())]
    Manifest { path: PathBuf, reason: String },

    /// A line of `steps.csv` (the header included) could not be parsed or breaks
    /// the ordering rules. `line` is the 1-based line of the file.
    #[error("bad row in \"{}\" line {line}: {reason}", path.display())]
    BadRow { path: PathBuf, line: usize, reason: String },

    /// A frame PNG that a step needs does not exist. `row` is the `steps.csv`
    /// line of that step.
    #[error("missing frame \"{}\" of the step on steps.csv line {row}: the dataset is incomplete; restore the file or re-record the dataset", path.display())]
    MissingFrame { path: PathBuf, row: usize },

    /// A frame PNG has other dimensions than the manifest's `frame_size`.
    /// `row` is the `steps.csv` line of the step.
    #[error("frame \"{}\" of the step on steps.csv line {row} is {found_width}x{found_height} pixels, expected {expected}x{expected} (manifest.json's frame_size); re-export it at that size", path.display())]
    FrameSize { path: PathBuf, row: usize, expected: usize, found_width: u32, found_height: u32 },

    /// A frame PNG is not a decodable 8-bit grayscale PNG (corrupt, truncated,
    /// RGB, 16-bit, palette...). `row` is the `steps.csv` line of the step.
    #[error("bad frame \"{}\" of the step on steps.csv line {row}: {reason}", path.display())]
    BadFrame { path: PathBuf, row: usize, reason: String },

    /// The writer was handed something it cannot store as described (wrong frame
    /// size, wrong plane length, steps out of order, an unusable frame size).
    #[error("cannot write step: {reason}")]
    InvalidStep { reason: String },

    /// [`DatasetWriter::create`](super::DatasetWriter::create) found a dataset
    /// (or the remains of one) in the target folder. `path` is the file found.
    #[error("\"{}\" already exists: the folder already holds a dataset; choose a new folder or delete the old dataset first", path.display())]
    AlreadyExists { path: PathBuf },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_lowercase_and_name_file_and_line() {
        let e = DatasetError::BadRow {
            path: PathBuf::from("/data/set/steps.csv"),
            line: 7,
            reason: "column action: \"XX\" is not one of W, LTH, H, HS".into(),
        };
        let msg = e.to_string();
        assert!(msg.starts_with("bad row in \"/data/set/steps.csv\" line 7:"), "{msg}");
        assert!(msg.contains("\"XX\""), "{msg}");

        let e = DatasetError::FrameSize {
            path: PathBuf::from("frames/ep0001/gray_000002_3.png"),
            row: 4,
            expected: 84,
            found_width: 83,
            found_height: 84,
        };
        let msg = e.to_string();
        assert!(msg.contains("gray_000002_3.png") && msg.contains("line 4"), "{msg}");
        assert!(msg.contains("83x84") && msg.contains("84x84"), "{msg}");
    }

    #[test]
    fn io_error_keeps_its_source() {
        use std::error::Error as _;
        let e = DatasetError::Io {
            path: PathBuf::from("x"),
            source: std::io::Error::new(std::io::ErrorKind::PermissionDenied, "denied"),
        };
        assert!(e.source().is_some());
        assert!(e.to_string().starts_with("i/o error on \"x\": denied"));
    }
}
