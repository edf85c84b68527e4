//! The fleet's experience as a dataset: `hri-replay export` writes the
//! replay log, or a part of it, as a dataset folder in the format every other
//! tool reads (`hri_common::dataset`: PNG frames, `steps.csv`,
//! `manifest.json`), so that `hri-learner train-offline` and `hri-report
//! --train-data` train on what the robots saw, as the paper trained on its
//! robot's 14 days.
//!
//! One dataset episode per (robot, outbox, episode of that robot), numbered
//! in the order the log first holds them; each keeps its steps' own indices,
//! so a step the log does not hold (evicted, or never acknowledged) leaves a
//! gap, and the step before it has no successor: readers then do not sample
//! it, as the replay memory would not. `sources.csv` beside the manifest says
//! which robot each dataset episode came from.
//!
//! The log is read without being changed, so an export may run beside the
//! service: every segment is opened at the start ([`LogSnapshot`]), so one
//! the service drops meanwhile (FIFO compaction) is still read whole. The
//! dataset is written into a staging folder beside `out` and renamed to it
//! when complete, so a failed export leaves no half dataset under `out`.

use super::log::{LogSnapshot, RecordAt};
use crate::{LearnerError, Result};
use hri_common::dataset::DatasetWriter;
use hri_common::fleet::{RobotId, StepMessage};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::Path;

/// The file beside `manifest.json` naming each dataset episode's robot.
pub const SOURCES_FILE: &str = "sources.csv";

/// Which of the log's steps to export; empty lists take every site or robot.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExportFilter {
    pub sites: Vec<String>,
    /// Robots, as `site/robot` (one robot) or a robot id alone (that id at
    /// every site taken).
    pub robots: Vec<String>,
    /// The selected records from the `from`-th to before the `to`-th (None:
    /// to the end), counted from 0 in the order the log holds them now,
    /// oldest first. Not the robots' own step indices: the log's oldest
    /// record moves on as the service drops old segments.
    pub records: Option<(u64, Option<u64>)>,
}

impl ExportFilter {
    fn takes(&self, robot: &RobotId) -> bool {
        let named = |r: &String| match r.split_once('/') {
            Some((site, id)) => site == robot.site && id == robot.robot,
            None => *r == robot.robot,
        };
        (self.sites.is_empty() || self.sites.contains(&robot.site))
            && (self.robots.is_empty() || self.robots.iter().any(named))
    }

    fn in_range(&self, position: u64) -> bool {
        self.records.is_none_or(|(from, to)| position >= from && to.is_none_or(|to| position < to))
    }

    fn describe(&self) -> String {
        let list = |v: &[String]| if v.is_empty() { "all".to_string() } else { v.join(",") };
        let records = match self.records {
            None => "all".to_string(),
            Some((from, Some(to))) => format!("{from}..{to}"),
            Some((from, None)) => format!("{from}.."),
        };
        format!("sites {}, robots {}, records {records}", list(&self.sites), list(&self.robots))
    }
}

/// What an export wrote and what it left out.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExportSummary {
    /// Records in the log.
    pub scanned: u64,
    pub exported: u64,
    pub episodes: usize,
    /// Steps exported per robot (`site/robot`).
    pub by_robot: BTreeMap<String, u64>,
    /// Selected records of another frame size than the first one's (a log
    /// written under two `--frame-size`s): a dataset has one size.
    pub other_frame_size: u64,
    /// Records that are not a step message the wire accepts.
    pub unreadable: u64,
    /// A second record of a (robot, outbox, episode, step) already taken.
    pub duplicates: u64,
}

/// One selected record, without its frames.
struct Entry {
    at: RecordAt,
    group: usize,
    step: u32,
}

/// The records an export takes, gathered as the log is scanned.
#[derive(Default)]
struct Selection {
    /// (robot, outbox, episode) of each group, in the order the log first holds them.
    groups: Vec<(RobotId, u64, u32)>,
    group_of: HashMap<(RobotId, u64, u32), usize>,
    /// (group, step) of every entry taken.
    seen: HashSet<(usize, u32)>,
    entries: Vec<Entry>,
    /// The first selected record's frame size (None: none selected).
    frame_size: Option<u32>,
    /// Records of the sites and robots asked for, in the record range or not.
    selected: u64,
    /// Records in the log per robot (`site/robot`).
    robots_in_log: BTreeMap<String, u64>,
}

impl Selection {
    /// Takes the record `bytes` at `at` if `filter` selects it, counting in
    /// `summary` what is left out.
    fn take(&mut self, at: RecordAt, bytes: &[u8], filter: &ExportFilter, summary: &mut ExportSummary) {
        let Ok(m) = StepMessage::from_bytes(bytes) else {
            summary.unreadable += 1;
            return;
        };
        *self.robots_in_log.entry(m.robot.to_string()).or_default() += 1;
        if !filter.takes(&m.robot) {
            return;
        }
        let position = self.selected;
        self.selected += 1;
        if !filter.in_range(position) {
            return;
        }
        let size = *self.frame_size.get_or_insert(m.state.frame_size);
        if m.state.frame_size != size {
            summary.other_frame_size += 1;
            return;
        }
        let key = (m.robot.clone(), m.outbox, m.episode);
        let groups = &mut self.groups;
        let group = *self.group_of.entry(key.clone()).or_insert_with(|| {
            groups.push(key);
            groups.len() - 1
        });
        if !self.seen.insert((group, m.step)) {
            summary.duplicates += 1;
            return;
        }
        self.entries.push(Entry { at, group, step: m.step });
    }
}

/// Exports the log in `log_dir` into the new dataset folder `out`;
/// `progress(done, total)` sees every written step.
pub fn export(
    log_dir: &Path,
    out: &Path,
    filter: &ExportFilter,
    progress: impl FnMut(u64, u64),
) -> Result<ExportSummary> {
    check_request(out, filter)?;
    let snapshot = LogSnapshot::open(log_dir)?;
    let mut summary = ExportSummary::default();
    let mut selection = Selection::default();
    summary.scanned = snapshot.scan(|at, bytes| selection.take(at, bytes, filter, &mut summary))?;
    let Some(frame_size) = selection.frame_size else {
        return Err(nothing_to_export(log_dir, filter, &selection, summary.scanned));
    };
    // The dataset's order: episode by episode, each by step index.
    selection.entries.sort_by_key(|e| (e.group, e.step));
    let description = format!(
        "exported by hri-replay export from the replay log {} ({} of its {} steps; {}); {SOURCES_FILE} names each episode's robot",
        log_dir.display(),
        selection.entries.len(),
        summary.scanned,
        filter.describe(),
    );
    let staging = staging_dir(out);
    if staging.exists() {
        // A failed export's leftovers, named by us.
        std::fs::remove_dir_all(&staging).map_err(|source| LearnerError::Io { path: staging.clone(), source })?;
    }
    let mut writer = DatasetWriter::create(&staging, frame_size as usize, &description)?;
    let per_group = write_steps(&snapshot, &selection, &mut writer, &mut summary, progress)?;
    hri_common::durable::write_file(&staging.join(SOURCES_FILE), sources_csv(&selection.groups, &per_group).as_bytes())
        .map_err(|e| LearnerError::Io { path: e.path.clone(), source: e.into() })?;
    let manifest = writer.finish()?;
    if out.exists() {
        std::fs::remove_dir(out).map_err(|source| LearnerError::Io { path: out.to_path_buf(), source })?;
    }
    std::fs::rename(&staging, out).map_err(|source| LearnerError::Io { path: out.to_path_buf(), source })?;
    summary.exported = manifest.steps as u64;
    summary.episodes = manifest.episodes;
    Ok(summary)
}

/// Refuses, before the log is read, an empty record range and an `out` that
/// is not a new or empty folder: a dataset is never overwritten or mixed into.
fn check_request(out: &Path, filter: &ExportFilter) -> Result<()> {
    if let Some((from, Some(to))) = filter.records {
        if from >= to {
            return Err(LearnerError::Config(format!(
                "the record range {from}..{to} is empty: give FROM..TO with FROM < TO, or FROM.."
            )));
        }
    }
    let taken = out.exists() && (!out.is_dir() || std::fs::read_dir(out).map_or(true, |mut d| d.next().is_some()));
    if taken {
        return Err(LearnerError::Config(format!(
            "{} exists and is not an empty folder: give a new --out (an export never writes over a dataset)",
            out.display()
        )));
    }
    Ok(())
}

/// The error of an export that selected nothing: what the log holds and what was asked for.
fn nothing_to_export(log_dir: &Path, filter: &ExportFilter, selection: &Selection, scanned: u64) -> LearnerError {
    let held = if selection.robots_in_log.is_empty() {
        "none".to_string()
    } else {
        selection.robots_in_log.iter().map(|(r, n)| format!("{r} ({n})")).collect::<Vec<_>>().join(", ")
    };
    LearnerError::Config(format!(
        "nothing to export from {}: the log holds {} steps, of robots {held}; the sites and robots asked for ({}) take {} of them, none in the record range",
        log_dir.display(),
        scanned,
        filter.describe(),
        selection.selected,
    ))
}

/// Writes the selected steps, in order, each as its group's dataset episode,
/// counting them per robot in `summary`; returns each group's (steps, first
/// step, last step).
fn write_steps(
    snapshot: &LogSnapshot,
    selection: &Selection,
    writer: &mut DatasetWriter,
    summary: &mut ExportSummary,
    mut progress: impl FnMut(u64, u64),
) -> Result<Vec<(u64, u32, u32)>> {
    let mut per_group: Vec<(u64, u32, u32)> = vec![(0, u32::MAX, 0); selection.groups.len()];
    let total = selection.entries.len() as u64;
    for (i, e) in selection.entries.iter().enumerate() {
        let m = StepMessage::from_bytes(&snapshot.read_at(e.at)?)?;
        *summary.by_robot.entry(m.robot.to_string()).or_default() += 1;
        let mut step = m.into_step();
        step.episode = e.group as u32;
        writer.write_step(&step)?;
        let g = &mut per_group[e.group];
        *g = (g.0 + 1, g.1.min(e.step), g.2.max(e.step));
        progress(i as u64 + 1, total);
    }
    Ok(per_group)
}

/// The `sources.csv` text: each dataset episode's robot, outbox, episode of
/// that robot and steps.
fn sources_csv(groups: &[(RobotId, u64, u32)], per_group: &[(u64, u32, u32)]) -> String {
    let mut sources = String::from("episode,site,robot,outbox,robot_episode,steps,first_step,last_step\n");
    for (k, ((robot, outbox, episode), (steps, first, last))) in groups.iter().zip(per_group).enumerate() {
        sources
            .push_str(&format!("{k},{},{},{outbox:016x},{episode},{steps},{first},{last}\n", robot.site, robot.robot));
    }
    sources
}

/// Where an export into `out` is written until it is complete: beside it.
fn staging_dir(out: &Path) -> std::path::PathBuf {
    let name = out.file_name().map_or("export".into(), |n| n.to_string_lossy().into_owned());
    out.with_file_name(format!(".{name}.export-partial"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::replay_service::log::StepLog;
    use hri_common::dataset::DatasetReader;
    use hri_common::fleet::Frames;

    fn message(site: &str, robot: &str, outbox: u64, seq: u64, episode: u32, step: u32) -> StepMessage {
        let size = 4usize;
        let n = hri_common::FRAMES_PER_STATE * size * size;
        let tag = (seq as u8).wrapping_mul(7).wrapping_add(robot.len() as u8);
        StepMessage {
            robot: RobotId::new(site, robot).unwrap(),
            outbox,
            seq,
            episode,
            step,
            state: Frames { frame_size: size as u32, gray: vec![tag; n], depth: vec![tag.wrapping_add(1); n] },
            action: (seq % 4) as u8,
            greedy: false,
            epsilon: 1.0,
            policy_version: 0,
            events: [seq % 3 == 0, seq.is_multiple_of(2), false],
            terminal: step == 4,
            timestamp_ms: 0,
        }
    }

    /// Two robots' steps interleaved in the log, one step missing: each
    /// robot's episode becomes one dataset episode, ordered by step, with
    /// its own frames, actions and events; the filter and the range take a part.
    #[test]
    fn an_exported_log_reads_back_step_for_step() {
        let dir = tempfile::tempdir().unwrap();
        let log_dir = dir.path().join("log");
        let (mut log, _) = StepLog::open(&log_dir, 3).unwrap();
        let mut sent = Vec::new();
        for seq in 0..5u64 {
            for (site, robot) in [("cafe", "r1"), ("hall", "r2")] {
                if (robot, seq) == ("r2", 2) {
                    continue; // never acknowledged
                }
                let m = message(site, robot, 7, seq, 0, seq as u32);
                log.append(&m.to_bytes()).unwrap();
                sent.push(m);
            }
        }
        // A second record of a step (a log written twice) is taken once.
        log.append(&sent[0].to_bytes()).unwrap();
        log.sync().unwrap();
        drop(log);

        let out = dir.path().join("all");
        let mut ticks = 0;
        let s = export(&log_dir, &out, &ExportFilter::default(), |_, _| ticks += 1).unwrap();
        assert_eq!((s.scanned, s.exported, s.episodes, s.duplicates, ticks), (10, 9, 2, 1, 9));
        assert_eq!(s.by_robot.get("hall/r2"), Some(&4));
        let reader = DatasetReader::open(&out).unwrap();
        let steps = reader.read_all().unwrap();
        let r1: Vec<_> = steps.iter().filter(|st| st.episode == 0).collect();
        assert_eq!(r1.iter().map(|st| st.index).collect::<Vec<_>>(), vec![0, 1, 2, 3, 4]);
        for (st, m) in r1.iter().zip(sent.iter().filter(|m| m.robot.robot == "r1")) {
            let want = m.clone().into_step();
            assert_eq!(
                (&st.state, st.action, st.events, st.terminal),
                (&want.state, want.action, want.events, want.terminal)
            );
        }
        let r2: Vec<u32> = steps.iter().filter(|st| st.episode == 1).map(|st| st.index).collect();
        assert_eq!(r2, vec![0, 1, 3, 4], "the missing step stays a gap");
        let sources = std::fs::read_to_string(out.join(SOURCES_FILE)).unwrap();
        assert!(sources.contains("\n1,hall,r2,0000000000000007,0,4,0,4\n"), "{sources}");

        let part = dir.path().join("part");
        let only = ExportFilter { sites: vec!["hall".into()], records: Some((1, Some(3))), ..Default::default() };
        let s = export(&log_dir, &part, &only, |_, _| ()).unwrap();
        assert_eq!((s.exported, s.episodes), (2, 1));
        let steps = DatasetReader::open(&part).unwrap().read_all().unwrap();
        assert_eq!(steps.iter().map(|st| st.index).collect::<Vec<_>>(), vec![1, 3]);

        let e = export(
            &log_dir,
            &dir.path().join("none"),
            &ExportFilter { robots: vec!["r9".into()], ..Default::default() },
            |_, _| (),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("nothing to export") && e.contains("cafe/r1 (6)"), "{e}");
        assert!(
            export(&log_dir, &out, &ExportFilter::default(), |_, _| ()).is_err(),
            "an existing dataset is not overwritten"
        );
    }
}
