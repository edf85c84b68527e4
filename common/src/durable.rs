//! The one durable write of the project: a file replaced whole or not at all,
//! and still there after a crash or a power cut once the call returned.
//!
//! Every file that must survive (the actor's outbox, the replay service's
//! heads, weights, checkpoints' files, a dataset's manifest, a report's run
//! state) is written by [`write_file`]:
//!
//! 1. the bytes go to a temporary file beside the target (same folder, so the
//!    rename cannot cross file systems);
//! 2. that file is fsynced, so its content is on disk before its name is;
//! 3. it is renamed over the target: readers see the old file or the new one,
//!    never half of either;
//! 4. the folder is fsynced, so the rename itself survives a power cut (on
//!    Linux a rename lives in the folder's entry, which `fsync` of the file
//!    does not write).
//!
//! A crash between 1 and 3 leaves a stray temporary file ([`TMP_SUFFIX`]) and
//! the old target; [`remove_stale_temporaries`] clears them when a folder is
//! opened again.
//!
//! For the crash tests only, `HRI_DURABLE_CRASH_AT=POINT:N` makes the process
//! abort (no unwinding, no flushing: as a kill would) at POINT of its N-th
//! durable write, POINT being `torn` (half the bytes written, nothing synced),
//! `written` (the temporary file written and synced, not yet renamed) or
//! `renamed` (renamed, the folder not yet synced). Unset, it costs one atomic
//! load per write.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

/// What ends the name of a temporary file of [`write_file`].
pub const TMP_SUFFIX: &str = ".durable-tmp";

/// The environment variable of the crash points (tests only, see the module docs).
pub const CRASH_ENV: &str = "HRI_DURABLE_CRASH_AT";

/// A durable write that failed: what it was doing, on which path.
#[derive(Debug, thiserror::Error)]
#[error("{doing} {path}: {source}")]
pub struct DurableError {
    pub doing: &'static str,
    pub path: PathBuf,
    #[source]
    pub source: io::Error,
}

impl From<DurableError> for io::Error {
    fn from(e: DurableError) -> io::Error {
        io::Error::new(e.source.kind(), e.to_string())
    }
}

/// Writes `bytes` to `path` atomically and durably (see the module docs).
/// The folder must exist.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), DurableError> {
    let fail = |doing: &'static str, path: &Path| {
        let path = path.to_path_buf();
        move |source| DurableError { doing, path, source }
    };
    let name = path.file_name().ok_or_else(|| DurableError {
        doing: "writing",
        path: path.to_path_buf(),
        source: io::Error::new(io::ErrorKind::InvalidInput, "not a file name"),
    })?;
    let mut tmp_name = name.to_os_string();
    tmp_name.push(TMP_SUFFIX);
    let tmp = path.with_file_name(tmp_name);
    let n = WRITES.fetch_add(1, Ordering::Relaxed) + 1;

    let mut file = File::create(&tmp).map_err(fail("creating", &tmp))?;
    if crash_here(CrashPoint::Torn, n) {
        let _ = file.write_all(&bytes[..bytes.len() / 2]);
        std::process::abort();
    }
    file.write_all(bytes).map_err(fail("writing", &tmp))?;
    file.sync_all().map_err(fail("syncing", &tmp))?;
    drop(file);
    if crash_here(CrashPoint::Written, n) {
        std::process::abort();
    }
    std::fs::rename(&tmp, path).map_err(fail("renaming into", path))?;
    if crash_here(CrashPoint::Renamed, n) {
        std::process::abort();
    }
    sync_dir(path.parent().unwrap_or(Path::new(".")))
}

/// Makes the entries of `dir` (a rename, a new or removed file) durable.
pub fn sync_dir(dir: &Path) -> Result<(), DurableError> {
    #[cfg(test)]
    tests::DIR_SYNCS.with(|n| n.set(n.get() + 1));
    let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
    File::open(dir).and_then(|d| d.sync_all()).map_err(|source| DurableError {
        doing: "syncing the folder",
        path: dir.to_path_buf(),
        source,
    })
}

/// Removes the temporary files a crashed [`write_file`] left in `dir`;
/// returns how many. Their targets are untouched: each still holds the last
/// whole write.
pub fn remove_stale_temporaries(dir: &Path) -> Result<usize, DurableError> {
    let fail = |doing: &'static str, path: &Path| {
        let path = path.to_path_buf();
        move |source| DurableError { doing, path, source }
    };
    let mut removed = 0;
    for entry in std::fs::read_dir(dir).map_err(fail("listing", dir))? {
        let path = entry.map_err(fail("listing", dir))?.path();
        if path.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.ends_with(TMP_SUFFIX)) {
            std::fs::remove_file(&path).map_err(fail("removing", &path))?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// Where a test may stop a durable write (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CrashPoint {
    Torn,
    Written,
    Renamed,
}

impl CrashPoint {
    pub const ALL: [CrashPoint; 3] = [CrashPoint::Torn, CrashPoint::Written, CrashPoint::Renamed];

    pub fn name(self) -> &'static str {
        match self {
            CrashPoint::Torn => "torn",
            CrashPoint::Written => "written",
            CrashPoint::Renamed => "renamed",
        }
    }

    /// The value of [`CRASH_ENV`] that stops the process here at its `nth` durable write.
    pub fn env_value(self, nth: u64) -> String {
        format!("{}:{nth}", self.name())
    }
}

/// Durable writes this process has begun.
static WRITES: AtomicU64 = AtomicU64::new(0);

/// How many durable writes this process has begun (the N of [`CRASH_ENV`]).
pub fn writes_begun() -> u64 {
    WRITES.load(Ordering::Relaxed)
}

fn crash_here(point: CrashPoint, nth: u64) -> bool {
    static SPEC: OnceLock<Option<(CrashPoint, u64)>> = OnceLock::new();
    let spec = SPEC.get_or_init(|| parse_crash_spec(&std::env::var(CRASH_ENV).ok()?));
    *spec == Some((point, nth))
}

fn parse_crash_spec(value: &str) -> Option<(CrashPoint, u64)> {
    let (point, nth) = value.split_once(':')?;
    let point = CrashPoint::ALL.into_iter().find(|p| p.name() == point)?;
    Some((point, nth.parse().ok()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    thread_local! {
        /// Folder syncs made by this test thread.
        pub(super) static DIR_SYNCS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
    }

    #[test]
    fn a_write_syncs_the_folder_after_the_rename() {
        // A crash test cannot see a missing folder fsync (only a power cut
        // loses an unsynced rename), so it is counted here.
        let dir = tempfile::tempdir().unwrap();
        let before = DIR_SYNCS.with(|n| n.get());
        write_file(&dir.path().join("outbox.json"), b"{}").unwrap();
        assert_eq!(DIR_SYNCS.with(|n| n.get()), before + 1);
    }

    #[test]
    fn a_write_replaces_the_file_whole_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("state.json");
        write_file(&path, b"first").unwrap();
        write_file(&path, b"second, longer").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second, longer");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("state.json")]);
    }

    #[test]
    fn stale_temporaries_are_removed_and_targets_kept() {
        let dir = tempfile::tempdir().unwrap();
        write_file(&dir.path().join("a.step"), b"whole").unwrap();
        std::fs::write(dir.path().join(format!("a.step{TMP_SUFFIX}")), b"ha").unwrap();
        std::fs::write(dir.path().join(format!("b.step{TMP_SUFFIX}")), b"").unwrap();
        assert_eq!(remove_stale_temporaries(dir.path()).unwrap(), 2);
        assert_eq!(std::fs::read(dir.path().join("a.step")).unwrap(), b"whole");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_missing_folder_is_an_error_naming_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("nowhere").join("x.json");
        let err = write_file(&path, b"x").unwrap_err().to_string();
        assert!(err.contains("creating") && err.contains("nowhere"), "{err}");
    }

    #[test]
    fn crash_specs_parse_and_bad_ones_are_none() {
        assert_eq!(parse_crash_spec("renamed:3"), Some((CrashPoint::Renamed, 3)));
        assert_eq!(parse_crash_spec(&CrashPoint::Torn.env_value(1)), Some((CrashPoint::Torn, 1)));
        assert_eq!(parse_crash_spec("renamed"), None);
        assert_eq!(parse_crash_spec("later:2"), None);
        assert_eq!(parse_crash_spec("written:x"), None);
    }
}
