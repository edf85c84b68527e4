//! The replay service's durability, measured: its append-only log against
//! an embedded database (redb), for the work the service does. Steps of the
//! size the fleet sends are appended in groups and made durable per group
//! (group commit: the service syncs every 20 ms, then acknowledges). Then
//! the store is reopened and everything read back, as a restart does.
//!
//! `cargo bench -p hri-learner --bench replay_log [-- STEPS]`

use hri_learner::replay_service::log::StepLog;
use redb::ReadableTable;
use std::time::Instant;

const TABLE: redb::TableDefinition<u64, &[u8]> = redb::TableDefinition::new("steps");

fn main() {
    let steps: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(600);
    println!("{steps} steps per run; durable after every group; then reopened and read back");
    println!(
        "| store | frame | step bytes | group | appends/s (durable) | MB/s | reopen + read all, s | on disk, MB |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for frame in [100usize, 198] {
        // A step message: 16 planes of frame x frame bytes, plus a little header.
        let bytes = 16 * frame * frame + 64;
        let record: Vec<u8> = (0..bytes).map(|i| (i * 31 % 251) as u8).collect();
        for group in [1usize, 8] {
            let dir = tempfile::tempdir().unwrap();
            let started = Instant::now();
            let (mut log, _) = StepLog::open(dir.path(), 1000).unwrap();
            for i in 0..steps {
                log.append(&record).unwrap();
                if (i + 1) % group == 0 {
                    log.sync().unwrap();
                }
            }
            log.sync().unwrap();
            let write = started.elapsed().as_secs_f64();
            drop(log);
            let started = Instant::now();
            let (_, back) = StepLog::open(dir.path(), 1000).unwrap();
            assert_eq!(back.len(), steps);
            let reopen = started.elapsed().as_secs_f64();
            report("log", frame, bytes, group, steps, write, reopen, dir.path());

            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("steps.redb");
            let started = Instant::now();
            let db = redb::Database::create(&path).unwrap();
            let mut key = 0u64;
            for _ in 0..steps / group {
                let tx = db.begin_write().unwrap();
                {
                    let mut table = tx.open_table(TABLE).unwrap();
                    for _ in 0..group {
                        table.insert(key, record.as_slice()).unwrap();
                        key += 1;
                    }
                }
                tx.commit().unwrap(); // durable (fsync) by default
            }
            let write = started.elapsed().as_secs_f64();
            drop(db);
            let started = Instant::now();
            let db = redb::Database::open(&path).unwrap();
            let tx = db.begin_read().unwrap();
            let table = tx.open_table(TABLE).unwrap();
            let mut n = 0usize;
            for entry in table.iter().unwrap() {
                let (_, v) = entry.unwrap();
                n += v.value().len().min(1);
            }
            assert_eq!(n, key as usize);
            let reopen = started.elapsed().as_secs_f64();
            report("redb", frame, bytes, group, key as usize, write, reopen, dir.path());
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn report(
    store: &str,
    frame: usize,
    bytes: usize,
    group: usize,
    steps: usize,
    write: f64,
    reopen: f64,
    dir: &std::path::Path,
) {
    let disk: u64 = std::fs::read_dir(dir).unwrap().filter_map(|e| e.ok()?.metadata().ok()).map(|m| m.len()).sum();
    println!(
        "| {store} | {frame}x{frame} | {bytes} | {group} | {:.0} | {:.0} | {reopen:.2} | {:.0} |",
        steps as f64 / write,
        (steps * bytes) as f64 / write / 1e6,
        disk as f64 / 1e6
    );
}
