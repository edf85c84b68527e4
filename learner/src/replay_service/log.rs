//! The replay service's durable log: every step it stores, appended to
//! segment files and synced to disk before it is acknowledged, so that what
//! was acknowledged survives a crash or a restart (docs/design.md §7, §10).
//!
//! A record is `[length u32 LE][crc32 u32 LE][the step message's bytes]`. On
//! open, the segments are read in order and returned for the memory to be
//! rebuilt. A torn record at the very end (a crash mid-write, before its sync,
//! so never acknowledged) is cut off; a bad record anywhere else is an error.
//! Segments whose steps have all been evicted from memory (FIFO) are deleted.

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

const RECORD_HEADER: usize = 8;

#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("replay log {path}: {source}")]
    Io { path: String, source: io::Error },
    #[error("replay log {path} is corrupt at byte {offset}: {reason}")]
    Corrupt { path: String, offset: u64, reason: String },
}

fn io_err(path: &Path) -> impl Fn(io::Error) -> LogError + '_ {
    move |source| LogError::Io { path: path.display().to_string(), source }
}

struct Segment {
    id: u64,
    records: u64,
}

pub struct StepLog {
    dir: PathBuf,
    records_per_segment: u64,
    /// Oldest first; the last one is being written.
    segments: Vec<Segment>,
    writer: BufWriter<File>,
    unsynced: bool,
}

fn segment_path(dir: &Path, id: u64) -> PathBuf {
    dir.join(format!("segment-{id:08}.log"))
}

impl StepLog {
    /// Opens (or creates) the log in `dir`, returning it and every record in order.
    pub fn open(dir: &Path, records_per_segment: u64) -> Result<(StepLog, Vec<Vec<u8>>), LogError> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let ids = segment_ids(dir)?;
        let mut records = Vec::new();
        let mut segments = Vec::new();
        for (k, &id) in ids.iter().enumerate() {
            let last = k + 1 == ids.len();
            let path = segment_path(dir, id);
            let n = read_segment(&path, last, &mut records)?;
            segments.push(Segment { id, records: n });
        }
        if segments.is_empty() {
            segments.push(Segment { id: 1, records: 0 });
        }
        let current = segment_path(dir, segments.last().expect("one segment").id);
        let file = OpenOptions::new().create(true).append(true).open(&current).map_err(io_err(&current))?;
        let log = StepLog {
            dir: dir.to_path_buf(),
            records_per_segment: records_per_segment.max(1),
            segments,
            writer: BufWriter::with_capacity(1 << 20, file),
            unsynced: false,
        };
        Ok((log, records))
    }

    /// Appends one record (not yet durable: see [`StepLog::sync`]).
    pub fn append(&mut self, bytes: &[u8]) -> Result<(), LogError> {
        if self.segments.last().expect("one segment").records >= self.records_per_segment {
            self.rotate()?;
        }
        let current = self.current_path();
        let len = u32::try_from(bytes.len()).map_err(|_| LogError::Corrupt {
            path: current.display().to_string(),
            offset: 0,
            reason: format!("a record of {} bytes does not fit the length field", bytes.len()),
        })?;
        let mut header = [0u8; RECORD_HEADER];
        header[..4].copy_from_slice(&len.to_le_bytes());
        header[4..].copy_from_slice(&crc32fast::hash(bytes).to_le_bytes());
        self.writer.write_all(&header).map_err(io_err(&current))?;
        self.writer.write_all(bytes).map_err(io_err(&current))?;
        self.segments.last_mut().expect("one segment").records += 1;
        self.unsynced = true;
        Ok(())
    }

    /// Makes every appended record durable (flush + fdatasync).
    pub fn sync(&mut self) -> Result<(), LogError> {
        if !self.unsynced {
            return Ok(());
        }
        let current = self.current_path();
        self.writer.flush().map_err(io_err(&current))?;
        self.writer.get_ref().sync_data().map_err(io_err(&current))?;
        self.unsynced = false;
        Ok(())
    }

    /// Deletes the oldest segments whose records are all older than the
    /// newest `keep` records (the ones the memory still holds).
    pub fn compact(&mut self, keep: u64) -> Result<(), LogError> {
        loop {
            let newer: u64 = self.segments.iter().skip(1).map(|s| s.records).sum();
            if self.segments.len() < 2 || newer < keep {
                return Ok(());
            }
            let old = self.segments.remove(0);
            let path = segment_path(&self.dir, old.id);
            std::fs::remove_file(&path).map_err(io_err(&path))?;
        }
    }

    /// Whether [`StepLog::compact`] with `keep` would delete a segment.
    pub fn would_compact(&self, keep: u64) -> bool {
        self.segments.len() >= 2 && self.segments.iter().skip(1).map(|s| s.records).sum::<u64>() >= keep
    }

    /// Records in the log now.
    pub fn records(&self) -> u64 {
        self.segments.iter().map(|s| s.records).sum()
    }

    fn current_path(&self) -> PathBuf {
        segment_path(&self.dir, self.segments.last().expect("one segment").id)
    }

    fn rotate(&mut self) -> Result<(), LogError> {
        self.sync()?;
        let id = self.segments.last().expect("one segment").id + 1;
        let path = segment_path(&self.dir, id);
        let file = OpenOptions::new().create(true).append(true).open(&path).map_err(io_err(&path))?;
        // The new file's directory entry must be durable too.
        File::open(&self.dir).and_then(|d| d.sync_all()).map_err(io_err(&self.dir))?;
        self.writer = BufWriter::with_capacity(1 << 20, file);
        self.segments.push(Segment { id, records: 0 });
        Ok(())
    }
}

/// Where one record of the log is: its segment and the byte its header starts at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct RecordAt {
    pub segment: u64,
    pub offset: u64,
}

/// The segment ids in `dir`, oldest first.
fn segment_ids(dir: &Path) -> Result<Vec<u64>, LogError> {
    let mut ids: Vec<u64> = std::fs::read_dir(dir)
        .map_err(io_err(dir))?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            name.strip_prefix("segment-")?.strip_suffix(".log")?.parse().ok()
        })
        .collect();
    ids.sort_unstable();
    Ok(ids)
}

/// What [`read_record`] found at an offset.
enum RecordRead {
    Whole(Vec<u8>),
    /// The file ends inside the record (`what`: its header or its body).
    Torn(&'static str),
    /// The bytes do not match the checksum; the record would end at `end`.
    BadChecksum {
        end: u64,
    },
}

/// Reads the record at `offset` of `file` (`len` bytes long), by position:
/// the one reading of the record format, for the writer's open and for a
/// snapshot alike.
fn read_record(file: &File, path: &Path, offset: u64, len: u64) -> Result<RecordRead, LogError> {
    use std::os::unix::fs::FileExt;
    if len - offset < RECORD_HEADER as u64 {
        return Ok(RecordRead::Torn("a record header"));
    }
    let mut header = [0u8; RECORD_HEADER];
    file.read_exact_at(&mut header, offset).map_err(io_err(path))?;
    let size = u32::from_le_bytes(header[..4].try_into().expect("4 bytes")) as u64;
    let crc = u32::from_le_bytes(header[4..].try_into().expect("4 bytes"));
    if len - offset - (RECORD_HEADER as u64) < size {
        return Ok(RecordRead::Torn("a record"));
    }
    let mut bytes = vec![0u8; size as usize];
    file.read_exact_at(&mut bytes, offset + RECORD_HEADER as u64).map_err(io_err(path))?;
    if crc32fast::hash(&bytes) != crc {
        return Ok(RecordRead::BadChecksum { end: offset + RECORD_HEADER as u64 + size });
    }
    Ok(RecordRead::Whole(bytes))
}

/// Walks the records of one segment in order, calling `each` with every
/// whole one; returns where the whole records end. The end of the last
/// segment may be torn (a record being written, or cut by a crash before
/// its sync): there the walk stops; anywhere else it is corruption.
fn walk_segment(file: &File, path: &Path, last: bool, mut each: impl FnMut(u64, Vec<u8>)) -> Result<u64, LogError> {
    let len = file.metadata().map_err(io_err(path))?.len();
    let corrupt = |offset: u64, reason: String| LogError::Corrupt { path: path.display().to_string(), offset, reason };
    let mut offset = 0u64;
    while offset < len {
        match read_record(file, path, offset, len)? {
            RecordRead::Whole(bytes) => {
                let size = bytes.len() as u64;
                each(offset, bytes);
                offset += RECORD_HEADER as u64 + size;
            }
            RecordRead::Torn(_) if last => break,
            RecordRead::Torn(what) => return Err(corrupt(offset, format!("{what} ends at byte {len}"))),
            RecordRead::BadChecksum { end } if last && end == len => break,
            RecordRead::BadChecksum { .. } => return Err(corrupt(offset, "checksum mismatch".into())),
        }
    }
    Ok(offset)
}

/// Reads a segment's records into `out`; returns how many. In the last
/// segment a torn tail is cut off; elsewhere it is corruption.
fn read_segment(path: &Path, last: bool, out: &mut Vec<Vec<u8>>) -> Result<u64, LogError> {
    let file = OpenOptions::new().read(true).write(true).open(path).map_err(io_err(path))?;
    let mut n = 0;
    let end = walk_segment(&file, path, last, |_, bytes| {
        out.push(bytes);
        n += 1;
    })?;
    let len = file.metadata().map_err(io_err(path))?.len();
    if end < len {
        tracing::warn!(path = %path.display(), cut = len - end, "cutting a torn record off the end of the replay log");
        file.set_len(end).map_err(io_err(path))?;
        file.sync_all().map_err(io_err(path))?;
    }
    Ok(n)
}

/// The log as it is at one moment, for reading beside the service that
/// writes it (an export): every segment is opened read-only at once, so a
/// segment the service drops afterwards (FIFO compaction) stays readable
/// through its handle, and nothing is ever cut or changed: a record being
/// written at the end of the last segment is left unread.
pub struct LogSnapshot {
    dir: PathBuf,
    /// (segment id, its file), oldest first.
    segments: Vec<(u64, File)>,
}

impl LogSnapshot {
    pub fn open(dir: &Path) -> Result<LogSnapshot, LogError> {
        let ids = if dir.is_dir() { segment_ids(dir)? } else { Vec::new() };
        let mut segments = Vec::with_capacity(ids.len());
        for id in ids {
            match File::open(segment_path(dir, id)) {
                Ok(file) => segments.push((id, file)),
                // Dropped between the listing and the open: its steps had left the memory.
                Err(e) if e.kind() == io::ErrorKind::NotFound => {}
                Err(e) => return Err(io_err(&segment_path(dir, id))(e)),
            }
        }
        if segments.is_empty() {
            return Err(LogError::Io {
                path: dir.display().to_string(),
                source: io::Error::new(
                    io::ErrorKind::NotFound,
                    "no replay log here: no segment-*.log files (give the replay service's --dir)",
                ),
            });
        }
        Ok(LogSnapshot { dir: dir.to_path_buf(), segments })
    }

    /// Calls `each` with every whole record in order, one at a time; returns how many.
    pub fn scan(&self, mut each: impl FnMut(RecordAt, &[u8])) -> Result<u64, LogError> {
        let mut n = 0;
        for (k, (segment, file)) in self.segments.iter().enumerate() {
            let path = segment_path(&self.dir, *segment);
            walk_segment(file, &path, k + 1 == self.segments.len(), |offset, bytes| {
                each(RecordAt { segment: *segment, offset }, &bytes);
                n += 1;
            })?;
        }
        Ok(n)
    }

    /// The one record at `at` (found by [`LogSnapshot::scan`]), checked against its checksum.
    pub fn read_at(&self, at: RecordAt) -> Result<Vec<u8>, LogError> {
        let path = segment_path(&self.dir, at.segment);
        let corrupt = |reason: &str| LogError::Corrupt {
            path: path.display().to_string(),
            offset: at.offset,
            reason: reason.to_string(),
        };
        let (_, file) = self
            .segments
            .iter()
            .find(|(id, _)| *id == at.segment)
            .ok_or_else(|| corrupt("not a segment of this snapshot"))?;
        let len = file.metadata().map_err(io_err(&path))?.len();
        match read_record(file, &path, at.offset, len)? {
            RecordRead::Whole(bytes) => Ok(bytes),
            RecordRead::Torn(what) => Err(corrupt(&format!("{what} ends at byte {len}"))),
            RecordRead::BadChecksum { .. } => Err(corrupt("checksum mismatch")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_survive_reopening_and_segments_rotate_and_compact() {
        let dir = tempfile::tempdir().unwrap();
        let (mut log, old) = StepLog::open(dir.path(), 3).unwrap();
        assert!(old.is_empty());
        for i in 0..8u8 {
            log.append(&[i; 5]).unwrap();
        }
        log.sync().unwrap();
        drop(log);
        let (mut log, records) = StepLog::open(dir.path(), 3).unwrap();
        assert_eq!(records, (0..8u8).map(|i| vec![i; 5]).collect::<Vec<_>>());
        assert_eq!(log.segments.len(), 3);
        // Memory keeps the newest 4: segment 1 (records 0-2) can go, segment 2 (3-5) cannot.
        log.compact(4).unwrap();
        assert_eq!((log.segments.len(), log.records()), (2, 5));
        drop(log);
        let (_, records) = StepLog::open(dir.path(), 3).unwrap();
        assert_eq!(records.first().unwrap(), &vec![3u8; 5]);
    }

    /// An export reads the log beside the service that writes it: it sees
    /// every whole record, each again by its position, also after the
    /// service dropped the segment, and leaves a record being written (a
    /// torn tail: a short header, a short body, a body not yet matching its
    /// checksum) in place for the writer.
    #[test]
    fn a_snapshot_reads_every_record_and_changes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let (mut log, _) = StepLog::open(dir.path(), 2).unwrap();
        for i in 0..5u8 {
            log.append(&[i; 7]).unwrap();
        }
        log.sync().unwrap();
        drop(log);
        let last = segment_path(dir.path(), 3);
        let whole = std::fs::read(&last).unwrap();
        let mut bad_crc = whole[..RECORD_HEADER].to_vec();
        bad_crc.extend_from_slice(&[4; 6]);
        bad_crc[0] = 6;
        for tail in [vec![9u8, 0, 0, 0, 1, 2], vec![7, 0, 0, 0, 1, 2, 3, 4, 5], bad_crc] {
            let torn = [whole.clone(), tail].concat();
            std::fs::write(&last, &torn).unwrap();
            let snapshot = LogSnapshot::open(dir.path()).unwrap();
            let mut seen = Vec::new();
            let n = snapshot.scan(|at, bytes| seen.push((at, bytes.to_vec()))).unwrap();
            assert_eq!(n, 5);
            assert_eq!(seen.iter().map(|(_, b)| b[0]).collect::<Vec<_>>(), vec![0, 1, 2, 3, 4]);
            assert_eq!(seen.iter().map(|(at, _)| at.segment).collect::<Vec<_>>(), vec![1, 1, 2, 2, 3]);
            // The service compacts: the snapshot still reads the dropped segment.
            let first = std::fs::read(segment_path(dir.path(), 1)).unwrap();
            std::fs::remove_file(segment_path(dir.path(), 1)).unwrap();
            for (at, bytes) in &seen {
                assert_eq!(&snapshot.read_at(*at).unwrap(), bytes);
            }
            std::fs::write(segment_path(dir.path(), 1), first).unwrap();
            assert_eq!(std::fs::read(&last).unwrap(), torn, "the torn tail is the writer's to cut");
        }
        let e = LogSnapshot::open(&dir.path().join("none")).err().unwrap().to_string();
        assert!(e.contains("no replay log") && e.contains("--dir"), "{e}");
    }

    #[test]
    fn a_torn_tail_is_cut_and_corruption_elsewhere_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let (mut log, _) = StepLog::open(dir.path(), 100).unwrap();
        log.append(b"first").unwrap();
        log.append(b"second").unwrap();
        log.sync().unwrap();
        drop(log);
        let path = segment_path(dir.path(), 1);
        let full = std::fs::read(&path).unwrap();
        std::fs::write(&path, &full[..full.len() - 3]).unwrap();
        let (mut log, records) = StepLog::open(dir.path(), 100).unwrap();
        assert_eq!(records, vec![b"first".to_vec()]);
        log.append(b"third").unwrap();
        log.sync().unwrap();
        drop(log);
        let (_, records) = StepLog::open(dir.path(), 100).unwrap();
        assert_eq!(records, vec![b"first".to_vec(), b"third".to_vec()]);

        // A flipped byte in a segment that is not the last one is corruption.
        let (mut log, _) = StepLog::open(dir.path(), 2).unwrap();
        log.append(b"fourth").unwrap();
        log.sync().unwrap();
        drop(log);
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[RECORD_HEADER + 1] ^= 0xff;
        std::fs::write(&path, bytes).unwrap();
        assert!(matches!(StepLog::open(dir.path(), 2), Err(LogError::Corrupt { .. })));
    }
}
