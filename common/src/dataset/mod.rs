//! The on-disk dataset folder: recorded interaction steps in a layout a person
//! can open with a file browser, an image viewer and a spreadsheet.
//!
//! ```text
//! my-dataset/
//! ├── manifest.json            what the folder holds; written last
//! ├── steps.csv                one row per step: action, events, terminal, label
//! └── frames/
//!     ├── ep0000/
//!     │   ├── gray_000000_0.png    step 0, gray frame 0 (oldest) .. 7 (newest)
//!     │   ├── ...
//!     │   ├── depth_000000_0.png   step 0, depth frame 0 .. 7
//!     │   └── ...
//!     └── ep0001/ ...
//! ```
//!
//! - `manifest.json` ([`Manifest`]): format name and version, `frame_size`,
//!   `frames_per_state` (8), the depth encoding, the step and episode counts,
//!   `has_labels` and a free-text description.
//! - `steps.csv`: header `episode,step,action,handshake,eye_contact,smile,terminal,label`;
//!   actions and labels as the short names W, LTH, H, HS (label empty when
//!   absent), events and terminal as `0`/`1`. Rows in write order: the steps of
//!   an episode contiguous, indices strictly increasing.
//! - `frames/ep{EPISODE:04}/{gray,depth}_{STEP:06}_{I}.png`: the 8 gray and 8
//!   depth frames of each step's state, 8-bit grayscale PNGs of
//!   `frame_size` x `frame_size`; depth is 0 = nearest, 255 = farthest or no
//!   reading.
//!
//! Why this shape: PNGs and a CSV need no tool of ours to inspect, so a person
//! can look at what the robot saw and check or correct the evaluator's labels
//! by hand; one file per frame keeps a damaged file to one frame. The
//! manifest is written last ([`DatasetWriter::finish`]), so a folder without
//! one is an unfinished recording and [`DatasetReader::open`] refuses it.
//! The reader checks everything it can up front (manifest, every csv row,
//! counts) and the frames of a step when it loads them; every error
//! ([`DatasetError`]) names the file and, for a step, its line in `steps.csv`
//! (the header being line 1).
//!
//! A person-oriented description of the same layout is in
//! `docs/dataset-format.md`.

mod error;
mod manifest;
mod reader;
mod steps;
mod writer;

pub use error::DatasetError;
pub use manifest::{Manifest, DEPTH_ENCODING, FORMAT_NAME, FORMAT_VERSION, MANIFEST_FILE};
pub use reader::DatasetReader;
pub use steps::{episode_dir, frame_path, StepRow, CSV_HEADER, FRAMES_DIR, STEPS_FILE};
pub use writer::DatasetWriter;
