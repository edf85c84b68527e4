//! What a fleet's processes are given to trust each other: the learner's
//! weights-signing key pair, and a secure fleet's certificates and passwords.

use crate::processes::ProcessError;
use hri_messages::fleet::RobotId;
use std::path::{Path, PathBuf};

/// The learner's weights-signing key pair (`hri-learner keygen`).
#[derive(Debug, Clone)]
pub struct SigningKeys {
    /// Given to the learner (`--signing-key`).
    pub private: PathBuf,
    /// Given to every actor (`--weights-key`).
    pub public: PathBuf,
}

impl SigningKeys {
    /// A fresh pair in `dir` (as `weights-signing.key` / `.pub`).
    pub fn generate(dir: &Path) -> Result<SigningKeys, ProcessError> {
        let (private, public) = hri_messages::fleet::signing::write_key_pair(dir, "weights-signing")
            .map_err(|e| ProcessError::failed("keygen", e.to_string()))?;
        Ok(SigningKeys { private, public })
    }
}

/// Makes a secure fleet's secrets in `dir` with `make-certs.sh` from the
/// `configs` folder (broker-config/secure): a test CA, certificates, a
/// password per user of `robots` and the roles.
pub fn make_secrets(configs: &Path, dir: &Path, robots: &[RobotId]) -> Result<(), ProcessError> {
    let script = configs.join("make-certs.sh");
    let mut cmd = std::process::Command::new("bash");
    cmd.arg(&script).arg(dir).args(robots.iter().map(|r| format!("{}/{}", r.site, r.robot)));
    let out = cmd.output().map_err(|source| ProcessError::Spawn { name: "make-certs".into(), source })?;
    if !out.status.success() {
        return Err(ProcessError::failed(
            "make-certs",
            format!("{} failed: {}", script.display(), String::from_utf8_lossy(&out.stderr).trim()),
        ));
    }
    Ok(())
}
