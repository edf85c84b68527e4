//! `steps.csv` and the frame file names: the parts of the layout that the writer
//! and the reader must agree on byte for byte, kept in one place.

use std::path::PathBuf;

use crate::interaction::{Action, Events, Modality, Step};

/// File name of the steps table inside a dataset folder.
pub const STEPS_FILE: &str = "steps.csv";
/// Folder of the frame PNGs inside a dataset folder.
pub const FRAMES_DIR: &str = "frames";
/// The exact first line of `steps.csv`.
pub const CSV_HEADER: &str = "episode,step,action,handshake,eye_contact,smile,terminal,label";
/// Number of columns of `steps.csv`.
const COLUMNS: usize = 8;

/// One row of `steps.csv`: a step's metadata without its frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct StepRow {
    pub episode: u32,
    /// Index of the step within its episode ([`Step::index`]).
    pub step: u32,
    pub action: Action,
    pub events: Events,
    pub terminal: bool,
    /// The human evaluator's label, for test sets.
    pub label: Option<Action>,
}

impl StepRow {
    /// The metadata of `step`.
    pub fn of(step: &Step) -> StepRow {
        StepRow {
            episode: step.episode,
            step: step.index,
            action: step.action,
            events: step.events,
            terminal: step.terminal,
            label: step.label,
        }
    }

    /// The row as a `steps.csv` line, without the line break.
    pub fn to_csv(&self) -> String {
        let bit = |b: bool| if b { '1' } else { '0' };
        format!(
            "{},{},{},{},{},{},{},{}",
            self.episode,
            self.step,
            self.action.short_name(),
            bit(self.events.handshake),
            bit(self.events.eye_contact),
            bit(self.events.smile),
            bit(self.terminal),
            self.label.map_or("", Action::short_name),
        )
    }

    /// Parses a `steps.csv` line (without its line break). The error names the
    /// column and quotes the bad value.
    ///
    /// Deliberately strict: only the short action names, only `0`/`1`, no
    /// spaces, no quoting. The writer never produces anything else, so
    /// anything else means the file was edited by hand and is worth a look.
    pub fn parse_csv(line: &str) -> Result<StepRow, String> {
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != COLUMNS {
            return Err(format!(
                "expected {COLUMNS} comma-separated fields ({CSV_HEADER}), found {} in {line:?}",
                fields.len()
            ));
        }
        let index = |name: &str, s: &str| -> Result<u32, String> {
            // `u32::from_str` accepts a leading '+'; the format does not.
            if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
                return Err(format!("column {name}: {s:?} is not a non-negative integer"));
            }
            s.parse().map_err(|_| format!("column {name}: {s:?} does not fit in 32 bits"))
        };
        let bit = |name: &str, s: &str| match s {
            "0" => Ok(false),
            "1" => Ok(true),
            _ => Err(format!("column {name}: {s:?} is not 0 or 1")),
        };
        let action = |name: &str, s: &str| {
            parse_action(s).ok_or_else(|| format!("column {name}: {s:?} is not one of W, LTH, H, HS"))
        };
        Ok(StepRow {
            episode: index("episode", fields[0])?,
            step: index("step", fields[1])?,
            action: action("action", fields[2])?,
            events: Events {
                handshake: bit("handshake", fields[3])?,
                eye_contact: bit("eye_contact", fields[4])?,
                smile: bit("smile", fields[5])?,
            },
            terminal: bit("terminal", fields[6])?,
            label: match fields[7] {
                "" => None,
                s => Some(action("label", s)?),
            },
        })
    }
}

/// Exactly a short name; unlike `Action::from_str`, no digits and no trimming.
fn parse_action(s: &str) -> Option<Action> {
    Action::ALL.into_iter().find(|a| a.short_name() == s)
}

/// The folder of an episode's frames, relative to the dataset folder:
/// `frames/ep{episode:04}`.
pub fn episode_dir(episode: u32) -> PathBuf {
    PathBuf::from(FRAMES_DIR).join(format!("ep{episode:04}"))
}

/// The PNG of frame `frame` (0 = oldest) of one modality of a step, relative to
/// the dataset folder: `frames/ep{episode:04}/{gray|depth}_{step:06}_{frame}.png`.
///
/// The zero padding makes a file browser list the frames in time order; larger
/// numbers simply get wider.
pub fn frame_path(episode: u32, step: u32, modality: Modality, frame: usize) -> PathBuf {
    episode_dir(episode).join(format!("{}_{step:06}_{frame}.png", modality.name()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn row() -> StepRow {
        StepRow {
            episode: 3,
            step: 12,
            action: Action::WaveHand,
            events: Events { handshake: false, eye_contact: true, smile: false },
            terminal: true,
            label: None,
        }
    }

    #[test]
    fn csv_line_is_as_documented() {
        assert_eq!(row().to_csv(), "3,12,H,0,1,0,1,");
        let labelled = StepRow { label: Some(Action::Handshake), ..row() };
        assert_eq!(labelled.to_csv(), "3,12,H,0,1,0,1,HS");
        assert_eq!(StepRow::parse_csv("3,12,H,0,1,0,1,HS").unwrap(), labelled);
        assert_eq!(CSV_HEADER.split(',').count(), COLUMNS);
    }

    #[test]
    fn parse_rejects_what_the_writer_never_writes() {
        for (line, expected) in [
            ("3,12,XX,0,1,0,1,", "column action: \"XX\""),
            ("3,12,2,0,1,0,1,", "column action: \"2\""),
            ("3,12, H,0,1,0,1,", "column action: \" H\""),
            ("3,12,H,0,2,0,1,", "column eye_contact: \"2\" is not 0 or 1"),
            ("3,12,H,0,1,0,true,", "column terminal: \"true\""),
            ("3,12,H,0,1,0,1,x", "column label: \"x\""),
            ("-1,12,H,0,1,0,1,", "column episode: \"-1\""),
            ("+1,12,H,0,1,0,1,", "column episode: \"+1\""),
            ("1,99999999999,H,0,1,0,1,", "column step: \"99999999999\" does not fit"),
            ("3,12,H,0,1,0,1", "expected 8 comma-separated fields"),
            ("3,12,H,0,1,0,1,,", "found 9"),
            ("", "found 1"),
        ] {
            let err = StepRow::parse_csv(line).unwrap_err();
            assert!(err.contains(expected), "{line:?}: {err:?} should contain {expected:?}");
        }
    }

    #[test]
    fn frame_paths_are_as_documented() {
        assert_eq!(
            frame_path(3, 7, Modality::Gray, 0),
            PathBuf::from("frames").join("ep0003").join("gray_000007_0.png")
        );
        assert_eq!(
            frame_path(12345, 1234567, Modality::Depth, 7),
            PathBuf::from("frames").join("ep12345").join("depth_1234567_7.png")
        );
    }

    fn any_action() -> impl Strategy<Value = Action> {
        (0usize..4).prop_map(|i| Action::from_index(i).unwrap())
    }

    fn any_row() -> impl Strategy<Value = StepRow> {
        (
            any::<u32>(),
            any::<u32>(),
            any_action(),
            any::<[bool; 3]>(),
            any::<bool>(),
            proptest::option::of(any_action()),
        )
            .prop_map(|(episode, step, action, ev, terminal, label)| StepRow {
                episode,
                step,
                action,
                events: Events::from_array(ev),
                terminal,
                label,
            })
    }

    proptest! {
        #[test]
        fn csv_row_round_trips(r in any_row()) {
            let line = r.to_csv();
            prop_assert!(!line.contains('\n') && !line.contains('"'));
            prop_assert_eq!(StepRow::parse_csv(&line).unwrap(), r);
        }

        #[test]
        fn parse_never_panics(line in "\\PC{0,40}") {
            let _ = StepRow::parse_csv(&line);
        }
    }
}
