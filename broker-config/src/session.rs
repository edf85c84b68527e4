//! Opening a Zenoh session from one of the json5 files in this folder, with
//! command-line overrides of its endpoints (tests and the main job run several
//! fleets side by side on other ports).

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
}

/// Endpoint overrides: where to listen, where to connect (each a list of
/// Zenoh locators such as `tcp/127.0.0.1:7447`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Endpoints {
    pub listen: Vec<String>,
    pub connect: Vec<String>,
}

/// Reads `path` and applies the overrides. Refuses a config that would
/// multicast, whatever the file says.
pub fn load_config(path: &Path, endpoints: &Endpoints) -> Result<zenoh::Config, SessionError> {
    let shown = path.display().to_string();
    let mut config = zenoh::Config::from_file(path)
        .map_err(|e| SessionError::Config { path: shown.clone(), reason: e.to_string() })?;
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
    Ok(config)
}

/// A JSON list of strings (locators hold no quotes or backslashes; escape anyway).
fn serde_json_list(items: &[String]) -> String {
    let quoted: Vec<String> =
        items.iter().map(|s| format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))).collect();
    format!("[{}]", quoted.join(","))
}

/// Opens a session with the config at `path` and the overrides.
pub async fn open(path: &Path, endpoints: &Endpoints) -> Result<zenoh::Session, SessionError> {
    let config = load_config(path, endpoints)?;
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
        for dir in ["local", "multi-site"] {
            for entry in std::fs::read_dir(config_dir().join(dir)).unwrap() {
                let path = entry.unwrap().path();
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
