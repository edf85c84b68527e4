//! What the report's evaluation has measured so far: one JSON record per
//! result under `OUT/evaluation/seed-<s>/`, so that a run stopped during its
//! evaluation goes on where it stopped instead of starting it again.
//!
//! Why: at the `paper` profile the evaluation takes most of an hour (35 live
//! runs of 1,800 steps, and Table 1 at every Qnet_im episode), and it comes
//! after nine hours of training, often at the end of a session.
//!
//! A record names the SHA-256 of everything its result depends on: the
//! record format, the profile (less its number of episodes, which changes no
//! measurement: the weights measured are hashed), the test data's folders,
//! the seed, and the SHA-256 of every weight file the measurement reads. A record whose inputs
//! differ (a model retrained, another profile) is not used: the result is
//! measured again and the record replaced. Every draw of an evaluation is
//! seeded, so a result taken from a record is the one measuring it again
//! would give (the report's tests check this). What the hash does not
//! cover: the contents of `--test-data` folders, only their names.
//!
//! With `--state`, each record is also written into the state folder as it
//! is made, so the evaluation resumes on another machine too. Once a weight
//! file is measured, [`keep_digest`] writes its SHA-256 beside it
//! (`FILE.sha256`): the run state then keeps that instead of the file, and a
//! record is still matched to its inputs where the file itself is gone.

use super::run_state::write_whole;
use crate::error::{io, EvalError, Result};
use crate::protocol::Profile;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tracing::info;

/// The report folder's folder of records (also kept by `--state`).
pub const EVALUATION_DIR: &str = "evaluation";

/// Bump when what an evaluation measures changes (the live protocol, a
/// metric, a result's fields): the older code's records then no longer match.
/// 2: weight files enter the hash by their SHA-256, and the profile without
/// its number of episodes.
const RECORD_FORMAT: u32 = 2;

/// What ends the name of a weight file's digest (see the module docs).
pub const DIGEST_SUFFIX: &str = ".sha256";

/// One result and what it was measured from.
#[derive(Serialize, Deserialize)]
struct Record<T> {
    /// Hex SHA-256 of the inputs (see the module's doc).
    inputs: String,
    /// How long measuring it took.
    seconds: f64,
    value: T,
}

/// The records of one seed's evaluation.
pub struct EvaluationRecords {
    /// The report folder's `evaluation/seed-<s>`, then the state's, if any.
    dirs: Vec<PathBuf>,
    /// The inputs every record of this seed shares.
    settings: Sha256,
    /// Seconds the results handed out took to measure, here or in earlier runs.
    measured_seconds: Cell<f64>,
}

impl EvaluationRecords {
    pub fn new(
        out: &Path,
        state: Option<&Path>,
        profile: &Profile,
        test_data: &[PathBuf],
        seed: u64,
    ) -> EvaluationRecords {
        let seed_dir = |root: &Path| root.join(EVALUATION_DIR).join(format!("seed-{seed}"));
        let mut settings = Sha256::new();
        settings.update(RECORD_FORMAT.to_le_bytes());
        // Training longer changes the weights, which are hashed; what a
        // measurement of given weights gives does not depend on it.
        settings.update(Profile { episodes: 0, ..profile.clone() }.to_toml().as_bytes());
        for folder in test_data {
            settings.update(folder.to_string_lossy().as_bytes());
            settings.update([0]);
        }
        settings.update(seed.to_le_bytes());
        EvaluationRecords {
            dirs: std::iter::once(out).chain(state).map(seed_dir).collect(),
            settings,
            measured_seconds: Cell::new(0.0),
        }
    }

    /// The result named `name`: from its record when that was measured from
    /// the same inputs and these `weights` files, otherwise `measure`d now
    /// and recorded.
    pub fn measured<T: Serialize + DeserializeOwned>(
        &self,
        name: &str,
        weights: &[&Path],
        measure: impl FnOnce() -> Result<T>,
    ) -> Result<T> {
        let inputs = self.inputs(weights)?;
        let file = format!("{name}.json");
        let here = self.dirs[0].join(&file);
        if let Some(record) = read_record::<T>(&here).filter(|r| r.inputs == inputs) {
            info!(result = name, seconds = format!("{:.0}", record.seconds), "evaluation result taken from its record");
            self.measured_seconds.set(self.measured_seconds.get() + record.seconds);
            return Ok(record.value);
        }
        let started = Instant::now();
        let value = measure()?;
        let record = Record { inputs, seconds: started.elapsed().as_secs_f64(), value: &value };
        let bytes =
            serde_json::to_vec_pretty(&record).map_err(|e| EvalError::Config(format!("{}: {e}", here.display())))?;
        for dir in &self.dirs {
            write_whole(&dir.join(&file), &bytes)?;
        }
        self.measured_seconds.set(self.measured_seconds.get() + record.seconds);
        Ok(value)
    }

    /// Seconds the results handed out so far took to measure, records included.
    pub fn measured_seconds(&self) -> f64 {
        self.measured_seconds.get()
    }

    fn inputs(&self, weights: &[&Path]) -> Result<String> {
        let mut hash = self.settings.clone();
        for file in weights {
            hash.update(file_digest(file)?.as_bytes());
        }
        Ok(hex(&hash.finalize()))
    }
}

fn hex(bytes: &[u8]) -> String {
    hri_common::fleet::digest::to_hex(bytes)
}

/// Where the digest of `file` is kept.
pub fn digest_path(file: &Path) -> PathBuf {
    let mut name = file.file_name().unwrap_or_default().to_os_string();
    name.push(DIGEST_SUFFIX);
    file.with_file_name(name)
}

/// The hex SHA-256 of `file`'s bytes: of the file where it is, else the
/// digest kept beside it; an error naming it when neither is there.
pub fn file_digest(file: &Path) -> Result<String> {
    match std::fs::read(file) {
        Ok(bytes) => Ok(hex(&Sha256::digest(&bytes))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let kept = digest_path(file);
            match std::fs::read_to_string(&kept) {
                Ok(text) => Ok(text.trim().to_string()),
                Err(_) => Err(EvalError::Config(format!(
                    "{} is missing and no digest of it was kept ({}): it was never measured here, \
                     or its run state dropped it after measuring it under other settings; retrain that model",
                    file.display(),
                    kept.display()
                ))),
            }
        }
        Err(e) => Err(io(file)(e)),
    }
}

/// Writes `file`'s digest beside it: it has been measured, and the run state
/// may keep the digest instead of the file.
pub fn keep_digest(file: &Path) -> Result<()> {
    let digest = file_digest(file)?;
    let kept = digest_path(file);
    if std::fs::read_to_string(&kept).ok().as_deref().map(str::trim) != Some(digest.as_str()) {
        write_whole(&kept, format!("{digest}\n").as_bytes())?;
    }
    Ok(())
}

/// Whether the digest kept beside `file` is that of `file` as it is now (or
/// stands for it, where `file` is gone).
pub fn digest_kept(file: &Path) -> Result<bool> {
    let Ok(kept) = std::fs::read_to_string(digest_path(file)) else { return Ok(false) };
    Ok(!file.exists() || file_digest(file)? == kept.trim())
}

/// A record, `None` when it is missing or unreadable (then it is measured again).
fn read_record<T: DeserializeOwned>(path: &Path) -> Option<Record<T>> {
    serde_json::from_slice(&std::fs::read(path).ok()?).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn weights(dir: &Path) -> (PathBuf, PathBuf) {
        let (q, p) = (dir.join("qnet.safetensors"), dir.join("pnet.safetensors"));
        std::fs::write(&q, b"qnet weights").unwrap();
        std::fs::write(&p, b"pnet weights").unwrap();
        (q, p)
    }

    #[test]
    fn a_result_is_measured_once_and_taken_from_its_record_after() {
        let dir = tempfile::tempdir().unwrap();
        let (out, state) = (dir.path().join("out"), dir.path().join("state"));
        let (q, p) = weights(dir.path());
        let records = EvaluationRecords::new(&out, Some(&state), &Profile::quick(), &[], 1);
        let first = records.measured("qnet_im", &[&q, &p], || Ok(vec![1.5, 2.5])).unwrap();
        assert_eq!(first, vec![1.5, 2.5]);
        assert!(out.join("evaluation/seed-1/qnet_im.json").exists());
        assert_eq!(
            std::fs::read(out.join("evaluation/seed-1/qnet_im.json")).unwrap(),
            std::fs::read(state.join("evaluation/seed-1/qnet_im.json")).unwrap(),
            "the state gets the same record"
        );

        // A later run (new records, same folder) does not measure it again.
        let again = EvaluationRecords::new(&out, None, &Profile::quick(), &[], 1);
        let taken: Vec<f64> = again.measured("qnet_im", &[&q, &p], || panic!("measured again")).unwrap();
        assert_eq!(taken, first);
    }

    #[test]
    fn a_record_of_other_inputs_is_measured_again_and_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let (q, p) = weights(dir.path());
        let profile = Profile::quick();
        EvaluationRecords::new(&out, None, &profile, &[], 1).measured("m", &[&q, &p], || Ok(1)).unwrap();

        let remeasured = |records: EvaluationRecords, weights: &[&Path]| {
            let measured = std::cell::Cell::new(false);
            let v = records
                .measured("m", weights, || {
                    measured.set(true);
                    Ok(2)
                })
                .unwrap();
            (measured.get(), v)
        };
        let other_seed = EvaluationRecords::new(&out, None, &profile, &[], 2);
        assert_eq!(remeasured(other_seed, &[&q, &p]), (true, 2), "another seed has its own folder");
        let other_profile = Profile { live_steps_per_scene: 7, ..profile.clone() };
        assert_eq!(remeasured(EvaluationRecords::new(&out, None, &other_profile, &[], 1), &[&q, &p]), (true, 2));
        // That replaced the record; back to the first profile, with the Qnet retrained.
        std::fs::write(&q, b"retrained qnet").unwrap();
        assert_eq!(remeasured(EvaluationRecords::new(&out, None, &profile, &[], 1), &[&q, &p]), (true, 2));
        assert_eq!(remeasured(EvaluationRecords::new(&out, None, &profile, &[], 1), &[&q, &p]), (false, 2));
        // Fewer weight files is another input too.
        assert_eq!(remeasured(EvaluationRecords::new(&out, None, &profile, &[], 1), &[&q]), (true, 2));

        // A record cut short (or written by hand) is measured again, not an error.
        std::fs::write(out.join("evaluation/seed-1/m.json"), b"{\"inputs\": ").unwrap();
        assert_eq!(remeasured(EvaluationRecords::new(&out, None, &profile, &[], 1), &[&q]), (true, 2));
        // A weight file that is missing is an error naming it.
        let err = EvaluationRecords::new(&out, None, &profile, &[], 1)
            .measured("m", &[&dir.path().join("gone.safetensors")], || Ok(3))
            .unwrap_err();
        assert!(err.to_string().contains("gone.safetensors"), "{err}");
        // More episodes is not another input: the weights are.
        let longer = Profile { episodes: profile.episodes + 5, ..profile.clone() };
        assert_eq!(remeasured(EvaluationRecords::new(&out, None, &longer, &[], 1), &[&q]), (false, 2));
    }

    #[test]
    fn a_measured_file_whose_digest_is_kept_still_matches_its_record_when_gone() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let (q, p) = weights(dir.path());
        let records = || EvaluationRecords::new(&out, None, &Profile::quick(), &[], 1);
        records().measured("m", &[&q, &p], || Ok(7)).unwrap();
        assert!(!digest_kept(&q).unwrap());
        keep_digest(&q).unwrap();
        assert!(digest_kept(&q).unwrap());
        std::fs::remove_file(&q).unwrap();
        assert!(digest_kept(&q).unwrap(), "the digest stands for the file that is gone");
        let taken: i32 = records().measured("m", &[&q, &p], || panic!("measured again")).unwrap();
        assert_eq!(taken, 7);
        // A file written again after its digest was kept no longer matches it.
        std::fs::write(&q, b"retrained").unwrap();
        assert!(!digest_kept(&q).unwrap());
        // Gone with no digest: the error says what to do.
        let err = records().measured("n", &[&p.with_file_name("never.safetensors")], || Ok(1)).unwrap_err();
        assert!(err.to_string().contains("no digest of it was kept"), "{err}");
    }
}
