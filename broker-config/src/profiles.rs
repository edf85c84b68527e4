//! The shipped Zenoh configs, embedded in every binary, so that a binary
//! copied out of the checkout (`cargo install --path ...`, a release) starts
//! with the local profile and no files beside it. A config file given on the
//! command line still wins.
//!
//! The files themselves stay in `local/`, `multi-site/` and `secure/` beside
//! this crate, where operators read and copy them; a test checks that every
//! one of them is embedded, byte for byte.

use std::path::{Path, PathBuf};

/// One shipped file: its profile folder, its name, its text.
#[derive(Debug, PartialEq, Eq)]
pub struct EmbeddedFile {
    pub profile: &'static str,
    pub name: &'static str,
    pub text: &'static str,
}

macro_rules! shipped {
    ($profile:literal: $($name:literal),* $(,)?) => {
        &[$(EmbeddedFile { profile: $profile, name: $name, text: include_str!(concat!("../", $profile, "/", $name)) }),*]
    };
}

/// Everything on 127.0.0.1, plain TCP, no access control: the main job's default.
pub const LOCAL: &[EmbeddedFile] =
    shipped!("local": "actor.json5", "learner.json5", "monitor.json5", "replay.json5", "router.json5");

/// TLS with client certificates, a password per role and robot, access
/// control (`secure/README.md`); `make-certs.sh` makes a test fleet's secrets.
pub const SECURE: &[EmbeddedFile] = shipped!("secure":
    "actor.json5", "learner.json5", "monitor.json5", "replay.json5", "router.json5", "site-router.json5", "make-certs.sh",
);

/// A central router and a router per site.
pub const MULTI_SITE: &[EmbeddedFile] =
    shipped!("multi-site": "central-client.json5", "central-router.json5", "site-actor.json5", "site-router.json5");

/// The local profile's `name` (e.g. `actor.json5`).
pub fn local(name: &str) -> Option<&'static EmbeddedFile> {
    LOCAL.iter().find(|f| f.name == name)
}

/// Writes `files` into `dir` (made if needed), scripts executable; returns `dir`.
pub fn write_profile(files: &[EmbeddedFile], dir: &Path) -> std::io::Result<PathBuf> {
    std::fs::create_dir_all(dir)?;
    for f in files {
        let path = dir.join(f.name);
        std::fs::write(&path, f.text)?;
        #[cfg(unix)]
        if f.name.ends_with(".sh") {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755))?;
        }
    }
    Ok(dir.to_path_buf())
}

/// Where a process's Zenoh config comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ConfigSource {
    File(PathBuf),
    Embedded(&'static EmbeddedFile),
}

impl ConfigSource {
    /// The file given on the command line, else the embedded local profile's `name`.
    pub fn given_or_local(given: Option<PathBuf>, name: &str) -> ConfigSource {
        match given {
            Some(path) => ConfigSource::File(path),
            None => ConfigSource::Embedded(local(name).unwrap_or_else(|| panic!("no {name} in the local profile"))),
        }
    }

    /// How logs and errors name it.
    pub fn shown(&self) -> String {
        match self {
            ConfigSource::File(path) => path.display().to_string(),
            ConfigSource::Embedded(f) => format!("{}/{} (embedded)", f.profile, f.name),
        }
    }
}

impl From<&Path> for ConfigSource {
    fn from(path: &Path) -> ConfigSource {
        ConfigSource::File(path.to_path_buf())
    }
}

impl From<&PathBuf> for ConfigSource {
    fn from(path: &PathBuf) -> ConfigSource {
        ConfigSource::File(path.clone())
    }
}

impl From<PathBuf> for ConfigSource {
    fn from(path: PathBuf) -> ConfigSource {
        ConfigSource::File(path)
    }
}

impl From<&ConfigSource> for ConfigSource {
    fn from(source: &ConfigSource) -> ConfigSource {
        source.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_file_is_embedded_as_it_is() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        for (profile, embedded) in [("local", LOCAL), ("secure", SECURE), ("multi-site", MULTI_SITE)] {
            let mut on_disk: Vec<String> = std::fs::read_dir(root.join(profile))
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".json5") || n.ends_with(".sh"))
                .collect();
            on_disk.sort();
            let mut names: Vec<String> = embedded.iter().map(|f| f.name.to_string()).collect();
            names.sort();
            assert_eq!(names, on_disk, "{profile}/: embed every shipped file (profiles.rs)");
            for f in embedded {
                assert_eq!(f.text, std::fs::read_to_string(root.join(profile).join(f.name)).unwrap());
            }
        }
    }

    #[test]
    fn a_given_file_wins_over_the_embedded_default() {
        assert_eq!(ConfigSource::given_or_local(Some("x.json5".into()), "actor.json5").shown(), "x.json5");
        let embedded = ConfigSource::given_or_local(None, "actor.json5");
        assert_eq!(embedded.shown(), "local/actor.json5 (embedded)");
        let dir = tempfile::tempdir().unwrap();
        let written = write_profile(SECURE, &dir.path().join("secure")).unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(written.join("make-certs.sh")).unwrap().permissions().mode();
            assert_eq!(mode & 0o111, 0o111);
        }
        assert_eq!(std::fs::read_dir(&written).unwrap().count(), SECURE.len());
    }
}
