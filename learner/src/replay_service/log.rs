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
use std::io::{self, BufWriter, Read, Seek, SeekFrom, Write};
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

/// Reads every record of the log in `dir` in order, changing nothing, so it
/// may run beside the service that writes it (an export): the record being
/// written at the end of the last segment is left unread rather than cut.
/// Returns how many records `each` saw.
pub fn scan_records(dir: &Path, mut each: impl FnMut(RecordAt, &[u8])) -> Result<u64, LogError> {
    if !dir.is_dir() {
        return Err(LogError::Io {
            path: dir.display().to_string(),
            source: io::Error::new(io::ErrorKind::NotFound, "no replay log here (hri-replay --dir)"),
        });
    }
    let ids = segment_ids(dir)?;
    let mut n = 0;
    for (k, &segment) in ids.iter().enumerate() {
        let path = segment_path(dir, segment);
        let mut records = Vec::new();
        let mut offsets = Vec::new();
        read_segment_into(&path, k + 1 == ids.len(), false, &mut records, &mut offsets)?;
        for (bytes, offset) in records.iter().zip(offsets) {
            each(RecordAt { segment, offset }, bytes);
            n += 1;
        }
    }
    Ok(n)
}

/// The one record at `at` (found by [`scan_records`]), checked against its checksum.
pub fn read_record_at(dir: &Path, at: RecordAt) -> Result<Vec<u8>, LogError> {
    let path = segment_path(dir, at.segment);
    let mut file = File::open(&path).map_err(|source| match source.kind() {
        io::ErrorKind::NotFound => LogError::Io {
            path: path.display().to_string(),
            source: io::Error::new(
                io::ErrorKind::NotFound,
                "the segment was dropped after it was scanned: the running replay service compacted its log (run again, or export from a stopped service)",
            ),
        },
        _ => LogError::Io { path: path.display().to_string(), source },
    })?;
    file.seek(SeekFrom::Start(at.offset)).map_err(io_err(&path))?;
    let mut header = [0u8; RECORD_HEADER];
    file.read_exact(&mut header).map_err(io_err(&path))?;
    let size = u32::from_le_bytes(header[..4].try_into().expect("4 bytes")) as usize;
    let crc = u32::from_le_bytes(header[4..].try_into().expect("4 bytes"));
    let mut bytes = vec![0u8; size];
    file.read_exact(&mut bytes).map_err(io_err(&path))?;
    if crc32fast::hash(&bytes) != crc {
        return Err(LogError::Corrupt {
            path: path.display().to_string(),
            offset: at.offset,
            reason: "checksum mismatch".into(),
        });
    }
    Ok(bytes)
}

/// Reads a segment's records into `out`; returns how many. In the last
/// segment a torn tail is cut off; elsewhere it is corruption.
fn read_segment(path: &Path, last: bool, out: &mut Vec<Vec<u8>>) -> Result<u64, LogError> {
    read_segment_into(path, last, true, out, &mut Vec::new())
}

/// [`read_segment`], also giving each record's offset; a torn tail of the
/// last segment is cut off only when `cut` (the writer opening its log).
fn read_segment_into(
    path: &Path,
    last: bool,
    cut: bool,
    out: &mut Vec<Vec<u8>>,
    offsets: &mut Vec<u64>,
) -> Result<u64, LogError> {
    let mut file = OpenOptions::new().read(true).write(cut).open(path).map_err(io_err(path))?;
    let len = file.metadata().map_err(io_err(path))?.len();
    let mut offset = 0u64;
    let mut n = 0;
    let corrupt = |offset: u64, reason: String| LogError::Corrupt { path: path.display().to_string(), offset, reason };
    while offset < len {
        let mut header = [0u8; RECORD_HEADER];
        let torn = |what: &str| format!("{what} ends at byte {len}");
        if len - offset < RECORD_HEADER as u64 {
            if last {
                break;
            }
            return Err(corrupt(offset, torn("a record header")));
        }
        file.read_exact(&mut header).map_err(io_err(path))?;
        let size = u32::from_le_bytes(header[..4].try_into().expect("4 bytes")) as u64;
        let crc = u32::from_le_bytes(header[4..].try_into().expect("4 bytes"));
        if len - offset - (RECORD_HEADER as u64) < size {
            if last {
                break;
            }
            return Err(corrupt(offset, torn("a record")));
        }
        let mut bytes = vec![0u8; size as usize];
        file.read_exact(&mut bytes).map_err(io_err(path))?;
        if crc32fast::hash(&bytes) != crc {
            if last && offset + RECORD_HEADER as u64 + size == len {
                break;
            }
            return Err(corrupt(offset, "checksum mismatch".into()));
        }
        out.push(bytes);
        offsets.push(offset);
        n += 1;
        offset += RECORD_HEADER as u64 + size;
    }
    if offset < len && cut {
        tracing::warn!(path = %path.display(), cut = len - offset, "cutting a torn record off the end of the replay log");
        file.set_len(offset).map_err(io_err(path))?;
        file.seek(SeekFrom::Start(offset)).map_err(io_err(path))?;
        file.sync_all().map_err(io_err(path))?;
    }
    Ok(n)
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
    /// every whole record, each again by its position, and leaves a record
    /// being written (a torn tail) in place for the writer.
    #[test]
    fn a_scan_reads_every_record_and_changes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let (mut log, _) = StepLog::open(dir.path(), 2).unwrap();
        for i in 0..5u8 {
            log.append(&[i; 7]).unwrap();
        }
        log.sync().unwrap();
        drop(log);
        let last = segment_path(dir.path(), 3);
        let mut torn = std::fs::read(&last).unwrap();
        torn.extend_from_slice(&[9, 0, 0, 0, 1, 2]);
        std::fs::write(&last, &torn).unwrap();
        let mut seen = Vec::new();
        let n = scan_records(dir.path(), |at, bytes| seen.push((at, bytes.to_vec()))).unwrap();
        assert_eq!(n, 5);
        assert_eq!(seen.iter().map(|(_, b)| b[0]).collect::<Vec<_>>(), vec![0, 1, 2, 3, 4]);
        assert_eq!(seen.iter().map(|(at, _)| at.segment).collect::<Vec<_>>(), vec![1, 1, 2, 2, 3]);
        for (at, bytes) in &seen {
            assert_eq!(&read_record_at(dir.path(), *at).unwrap(), bytes);
        }
        assert_eq!(std::fs::read(&last).unwrap(), torn, "the torn tail is the writer's to cut");
        std::fs::remove_file(segment_path(dir.path(), 1)).unwrap();
        let e = read_record_at(dir.path(), seen[0].0).unwrap_err().to_string();
        assert!(e.contains("compacted"), "{e}");
        assert!(scan_records(&dir.path().join("none"), |_, _| ()).unwrap_err().to_string().contains("no replay log"));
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
