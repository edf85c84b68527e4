//! Opening a Zenoh session from one of the json5 files in this folder, with
//! command-line overrides of its endpoints (tests and the main job run several
//! fleets side by side on other ports), and the secrets that never go in a
//! config file:
//!
//! - `HRI_ZENOH_CREDENTIALS=FILE`: the process's user and password for the
//!   router (`transport.auth.usrpwd`), one line `user:password`, the file
//!   readable by its owner only;
//! - `HRI_ZENOH_SECRETS=DIR`: where the relative paths of a config's TLS
//!   files and password dictionary point (certificates made by
//!   `broker-config/secure/make-certs.sh`). Without it they are relative to
//!   the config file's folder. Zenoh itself would read them relative to the
//!   working directory.

use crate::profiles::ConfigSource;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    #[error("cannot read Zenoh config {path}: {reason}")]
    Config { path: String, reason: String },
    #[error("bad endpoint override {value:?} for {key}: {reason}")]
    Override { key: &'static str, value: String, reason: String },
    #[error("multicast scouting is on in {0}: the fleet's configs keep it off (it sends UDP to 224.0.0.224)")]
    Multicast(String),
    #[error("cannot open a Zenoh session: {0}")]
    Open(String),
    #[error("credentials {path}: {reason}")]
    Credentials { path: String, reason: String },
}

/// The environment variable naming a process's credentials file.
pub const CREDENTIALS_ENV: &str = "HRI_ZENOH_CREDENTIALS";
/// The environment variable naming the folder of TLS files and dictionaries.
pub const SECRETS_ENV: &str = "HRI_ZENOH_SECRETS";

/// Config keys that hold file paths (resolved against the secrets folder).
const PATH_KEYS: [&str; 6] = [
    "transport/link/tls/root_ca_certificate",
    "transport/link/tls/listen_private_key",
    "transport/link/tls/listen_certificate",
    "transport/link/tls/connect_private_key",
    "transport/link/tls/connect_certificate",
    "transport/auth/usrpwd/dictionary_file",
];

/// Reads a `user:password` file, refusing one that others can read.
pub fn read_credentials(path: &Path) -> Result<(String, String), SessionError> {
    let bad = |reason: String| SessionError::Credentials { path: path.display().to_string(), reason };
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(path).map_err(|e| bad(e.to_string()))?.permissions().mode() & 0o777;
        if mode & 0o077 != 0 {
            return Err(bad(format!("can be read by group or others (mode {mode:o}): chmod 600 it")));
        }
    }
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let line = text.lines().map(str::trim).find(|l| !l.is_empty()).unwrap_or("");
    match line.split_once(':') {
        Some((user, password)) if !user.trim().is_empty() && !password.trim().is_empty() => {
            Ok((user.trim().to_string(), password.trim().to_string()))
        }
        _ => Err(bad("expected one line `user:password`".into())),
    }
}

/// Applies secrets to `config`, read from `source`: relative file paths
/// resolved against `secrets` (else the config file's folder, or the working
/// directory for an embedded config), the user and password from the
/// `credentials` file.
fn apply_secrets(
    config: &mut zenoh::Config,
    source: &ConfigSource,
    secrets: Option<&Path>,
    credentials: Option<&Path>,
) -> Result<(), SessionError> {
    let shown = source.shown();
    let base = match (secrets, source) {
        (Some(dir), _) => dir.to_path_buf(),
        (None, ConfigSource::File(path)) => path.parent().map(Path::to_path_buf).unwrap_or_default(),
        (None, ConfigSource::Embedded(_)) => std::path::PathBuf::new(),
    };
    for key in PATH_KEYS {
        let Ok(json) = config.get_json(key) else { continue };
        let Ok(Some(file)) = serde_json::from_str::<Option<String>>(&json) else { continue };
        if Path::new(&file).is_relative() {
            let full = base.join(&file);
            let quoted = serde_json::to_string(&full.display().to_string()).expect("a string");
            config
                .insert_json5(key, &quoted)
                .map_err(|e| SessionError::Config { path: shown.clone(), reason: format!("{key}: {e}") })?;
        }
    }
    if let Some(file) = credentials {
        let (user, password) = read_credentials(file)?;
        for (key, value) in [("transport/auth/usrpwd/user", user), ("transport/auth/usrpwd/password", password)] {
            let quoted = serde_json::to_string(&value).expect("a string");
            config
                .insert_json5(key, &quoted)
                .map_err(|e| SessionError::Config { path: shown.clone(), reason: format!("{key}: {e}") })?;
        }
    }
    Ok(())
}

/// Endpoint overrides: where to listen, where to connect (each a list of
/// Zenoh locators such as `tcp/127.0.0.1:7447`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Endpoints {
    pub listen: Vec<String>,
    pub connect: Vec<String>,
}

/// The Zenoh flags of every client binary (actor, learner, replay service,
/// monitor), declared once: `--zenoh FILE` and `--connect LOCATOR`.
#[derive(Debug, Clone, Default, PartialEq, clap::Args, serde::Serialize)]
pub struct ClientArgs {
    /// Zenoh client config [default: this binary's config of the local
    /// profile, embedded; broker-config/README.md lists the profiles].
    #[arg(long)]
    pub zenoh: Option<std::path::PathBuf>,
    /// Connect to this router instead of the config's (repeatable).
    #[arg(long)]
    pub connect: Vec<String>,
}

impl ClientArgs {
    /// The config given with `--zenoh`, else the local profile's `local_name`.
    pub fn source(&self, local_name: &str) -> ConfigSource {
        ConfigSource::given_or_local(self.zenoh.clone(), local_name)
    }

    /// The `--connect` overrides (a client listens nowhere).
    pub fn endpoints(&self) -> Endpoints {
        Endpoints { listen: vec![], connect: self.connect.clone() }
    }
}

/// Reads `source` (a file, or an embedded default) and applies the
/// overrides and the secrets the environment names. Refuses a config that
/// would multicast, whatever the file says.
pub fn load_config(source: impl Into<ConfigSource>, endpoints: &Endpoints) -> Result<zenoh::Config, SessionError> {
    let secrets = std::env::var_os(SECRETS_ENV).map(std::path::PathBuf::from);
    let credentials = std::env::var_os(CREDENTIALS_ENV).map(std::path::PathBuf::from);
    load_config_with(source, endpoints, secrets.as_deref(), credentials.as_deref())
}

/// [`load_config`] with the secrets folder and credentials file given, not
/// read from the environment.
pub fn load_config_with(
    source: impl Into<ConfigSource>,
    endpoints: &Endpoints,
    secrets: Option<&Path>,
    credentials: Option<&Path>,
) -> Result<zenoh::Config, SessionError> {
    let source = source.into();
    let shown = source.shown();
    let read = match &source {
        ConfigSource::File(path) => zenoh::Config::from_file(path),
        ConfigSource::Embedded(file) => zenoh::Config::from_json5(file.text),
    };
    let mut config = read.map_err(|e| SessionError::Config { path: shown.clone(), reason: e.to_string() })?;
    for (key, list) in [("listen/endpoints", &endpoints.listen), ("connect/endpoints", &endpoints.connect)] {
        if list.is_empty() {
            continue;
        }
        let value = serde_json_list(list);
        config.insert_json5(key, &value).map_err(|e| SessionError::Override {
            key: if key.starts_with("listen") { "listen" } else { "connect" },
            value: value.clone(),
            reason: e.to_string(),
        })?;
    }
    let multicast = config.get_json("scouting/multicast/enabled").unwrap_or_default();
    if multicast.trim() != "false" {
        return Err(SessionError::Multicast(shown));
    }
    apply_secrets(&mut config, &source, secrets, credentials)?;
    Ok(config)
}

/// A JSON list of strings (locators hold no quotes or backslashes; escape anyway).
fn serde_json_list(items: &[String]) -> String {
    let quoted: Vec<String> =
        items.iter().map(|s| format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))).collect();
    format!("[{}]", quoted.join(","))
}

/// Opens a session with the config of `source` and the overrides.
pub async fn open(source: impl Into<ConfigSource>, endpoints: &Endpoints) -> Result<zenoh::Session, SessionError> {
    let config = load_config(source, endpoints)?;
    zenoh::open(config).await.map_err(|e| SessionError::Open(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config_dir() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
    }

    #[test]
    fn every_shipped_config_loads_with_multicast_off() {
        for dir in ["local", "multi-site", "secure"] {
            for entry in std::fs::read_dir(config_dir().join(dir)).unwrap() {
                let path = entry.unwrap().path();
                if path.extension().and_then(|e| e.to_str()) != Some("json5") {
                    continue;
                }
                let config = load_config(&path, &Endpoints::default()).unwrap();
                assert_eq!(config.get_json("scouting/multicast/enabled").unwrap(), "false", "{}", path.display());
                let endpoints = format!(
                    "{}{}",
                    config.get_json("listen/endpoints").unwrap_or_default(),
                    config.get_json("connect/endpoints").unwrap_or_default()
                );
                assert!(endpoints.contains("127.0.0.1"), "{}: {endpoints}", path.display());
            }
        }
    }

    #[test]
    fn secrets_come_from_their_own_files_and_a_readable_password_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let config_path = config_dir().join("secure/actor.json5");
        let mut config = zenoh::Config::from_file(&config_path).unwrap();
        let creds = dir.path().join("actor.credentials");
        std::fs::write(&creds, "actor-lab-r1:s3cret:with-colon\n").unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&creds, std::fs::Permissions::from_mode(0o600)).unwrap();
        }
        apply_secrets(&mut config, &ConfigSource::File(config_path.clone()), Some(dir.path()), Some(&creds)).unwrap();
        assert_eq!(config.get_json("transport/auth/usrpwd/user").unwrap(), "\"actor-lab-r1\"");
        assert_eq!(config.get_json("transport/auth/usrpwd/password").unwrap(), "\"s3cret:with-colon\"");
        let ca = config.get_json("transport/link/tls/root_ca_certificate").unwrap();
        assert_eq!(ca, serde_json::to_string(&dir.path().join("ca.pem").display().to_string()).unwrap());

        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&creds, std::fs::Permissions::from_mode(0o644)).unwrap();
            let err = read_credentials(&creds).unwrap_err().to_string();
            assert!(err.contains("chmod 600"), "{err}");
            std::fs::set_permissions(&creds, std::fs::Permissions::from_mode(0o600)).unwrap();
        }
        std::fs::write(&creds, "no-colon\n").unwrap();
        assert!(read_credentials(&creds).unwrap_err().to_string().contains("user:password"));
    }

    #[test]
    fn every_embedded_default_loads_with_multicast_off() {
        for file in crate::profiles::LOCAL {
            let config = load_config(ConfigSource::Embedded(file), &Endpoints::default()).unwrap();
            assert_eq!(config.get_json("scouting/multicast/enabled").unwrap(), "false", "{}", file.name);
        }
    }

    #[test]
    fn endpoint_overrides_apply_and_a_multicasting_file_is_refused() {
        let path = config_dir().join("local/actor.json5");
        let over = Endpoints { listen: vec![], connect: vec!["tcp/127.0.0.1:17999".into()] };
        let config = load_config(&path, &over).unwrap();
        assert!(config.get_json("connect/endpoints").unwrap().contains("17999"));

        let dir = tempfile::tempdir().unwrap();
        let loud = dir.path().join("loud.json5");
        std::fs::write(&loud, r#"{ mode: "client", connect: { endpoints: ["tcp/127.0.0.1:7447"] } }"#).unwrap();
        assert!(matches!(load_config(&loud, &Endpoints::default()), Err(SessionError::Multicast(_))));
        assert!(matches!(
            load_config(&dir.path().join("none.json5"), &Endpoints::default()),
            Err(SessionError::Config { .. })
        ));
    }
}
