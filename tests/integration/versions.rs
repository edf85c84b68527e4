//! One Zenoh version everywhere. The Python side (the robot package and the
//! secure profile's foreign client) must speak the Rust side's protocol, and
//! the vendored TLS link is only used while its version is the one Zenoh
//! asks for (zenoh-link pins it with `=`; cargo ignores a `[patch.crates-io]`
//! entry that does not match, with only a warning). So these must all name
//! the same version:
//!
//! - `Cargo.toml`, `[workspace.dependencies]`: `zenoh = { version = ... }`
//! - `Cargo.lock`: the `zenoh` package (what is actually built)
//! - `robot/python/pyproject.toml`: the `eclipse-zenoh==...` pin
//! - `scripts/setup-python-zenoh.sh`: `VERSION="..."` (the venv routine's package version)
//! - `vendor/zenoh-link-tls/Cargo.toml`: the patched crate's own version
//!
//! The files are read as text with plain string handling (no TOML parser).

use std::path::Path;

const CARGO_TOML: &str = "Cargo.toml";
const CARGO_LOCK: &str = "Cargo.lock";
const PYPROJECT: &str = "robot/python/pyproject.toml";
const SETUP_SCRIPT: &str = "scripts/setup-python-zenoh.sh";
const VENDORED_TLS: &str = "vendor/zenoh-link-tls/Cargo.toml";

/// A file of the repository, as text (path relative to the workspace root).
fn read(relative: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(relative);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// The first string literal in `text` (`"1.10.2"` gives `1.10.2`).
fn first_quoted(text: &str) -> Option<&str> {
    let start = text.find('"')? + 1;
    let len = text[start..].find('"')?;
    Some(&text[start..start + len])
}

/// The value of `key = "..."` on a TOML line (whitespace around `=` allowed).
fn key_value<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    let rest = line.trim().strip_prefix(key)?.trim_start().strip_prefix('=')?.trim_start();
    if rest.starts_with('"') {
        first_quoted(rest)
    } else {
        None
    }
}

/// The lines of one `[section]` of a TOML file (up to the next `[` header).
fn section<'a>(text: &'a str, header: &str) -> Vec<&'a str> {
    text.lines().skip_while(|l| l.trim() != header).skip(1).take_while(|l| !l.trim_start().starts_with('[')).collect()
}

/// A version requirement as the version it names: `=1.10.2` is `1.10.2`.
fn bare(requirement: &str) -> String {
    requirement.trim().trim_start_matches('=').trim().to_string()
}

/// `zenoh`'s version in `[workspace.dependencies]`: `zenoh = "1.10.2"` or
/// `zenoh = { version = "1.10.2", ... }`.
fn workspace_dependency_version(cargo_toml: &str, name: &str) -> Option<String> {
    for line in section(cargo_toml, "[workspace.dependencies]") {
        let Some(rest) = line.trim().strip_prefix(name) else { continue };
        let Some(rest) = rest.trim_start().strip_prefix('=') else { continue };
        let rest = rest.trim_start();
        if rest.starts_with('"') {
            return first_quoted(rest).map(bare);
        }
        let after = &rest[rest.find("version")? + "version".len()..];
        let after = after.trim_start().strip_prefix('=')?.trim_start();
        return first_quoted(after).map(bare);
    }
    None
}

/// Every version Cargo.lock holds for package `name` (one `[[package]]` each).
fn lock_versions(cargo_lock: &str, name: &str) -> Vec<String> {
    cargo_lock
        .split("[[package]]")
        .skip(1)
        .filter(|block| block.lines().any(|l| key_value(l, "name") == Some(name)))
        .filter_map(|block| block.lines().find_map(|l| key_value(l, "version")).map(str::to_string))
        .collect()
}

/// Every `eclipse-zenoh==X` pin in pyproject.toml (comments skipped).
fn python_pins(pyproject: &str) -> Vec<String> {
    const PIN: &str = "eclipse-zenoh==";
    pyproject
        .lines()
        .filter(|l| !l.trim_start().starts_with('#'))
        .flat_map(|l| l.match_indices(PIN).map(move |(i, _)| &l[i + PIN.len()..]))
        .map(|rest| rest.split(|c: char| c == '"' || c == '\'' || c == ',' || c == ';' || c.is_whitespace()).next())
        .map(|v| v.unwrap_or("").to_string())
        .collect()
}

/// `VERSION="X"` in the setup script.
fn script_version(script: &str) -> Option<String> {
    script.lines().find_map(|l| first_quoted(l.trim().strip_prefix("VERSION=")?).map(str::to_string))
}

/// `[package]`'s `version = "X"` in a crate's Cargo.toml.
fn package_version(cargo_toml: &str) -> Option<String> {
    section(cargo_toml, "[package]").into_iter().find_map(|l| key_value(l, "version")).map(str::to_string)
}

/// What each file says, as (the file and where in it, the versions found there).
type Found = Vec<(String, Vec<String>)>;

/// All five sources, from the texts of the files.
fn found(cargo_toml: &str, cargo_lock: &str, pyproject: &str, script: &str, vendored_tls: &str) -> Found {
    vec![
        (
            format!("{CARGO_TOML} ([workspace.dependencies] zenoh)"),
            workspace_dependency_version(cargo_toml, "zenoh").into_iter().collect(),
        ),
        (format!("{CARGO_LOCK} (package zenoh)"), lock_versions(cargo_lock, "zenoh")),
        (format!("{PYPROJECT} (eclipse-zenoh==)"), python_pins(pyproject)),
        (format!("{SETUP_SCRIPT} (VERSION)"), script_version(script).into_iter().collect()),
        (format!("{VENDORED_TLS} ([package] version)"), package_version(vendored_tls).into_iter().collect()),
    ]
}

/// The one version they all name, or a message naming every file and what it
/// holds. A file with no version, or with two, is an error too.
fn one_version(found: &Found) -> Result<String, String> {
    let report = || {
        found
            .iter()
            .map(|(file, versions)| match versions.as_slice() {
                [] => format!("  {file}: no version found"),
                vs => format!("  {file}: {}", vs.join(", ")),
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    let mut versions = found.iter().flat_map(|(_, versions)| versions);
    let first = versions.next().ok_or_else(|| format!("no Zenoh version found anywhere:\n{}", report()))?;
    let agree = found.iter().all(|(_, versions)| versions.len() == 1) && versions.all(|v| v == first);
    if agree {
        Ok(first.clone())
    } else {
        Err(format!("the Zenoh versions disagree (each file should hold one, the same):\n{}", report()))
    }
}

#[test]
fn zenoh_has_one_version_in_rust_python_the_lock_file_and_the_vendored_tls_link() {
    let sources =
        found(&read(CARGO_TOML), &read(CARGO_LOCK), &read(PYPROJECT), &read(SETUP_SCRIPT), &read(VENDORED_TLS));
    match one_version(&sources) {
        Ok(version) => println!("Zenoh {version} everywhere"),
        Err(message) => panic!("{message}"),
    }
}

// Texts shaped like the real files, so that the check is seen to fail when
// any one of them moves.
const TOML_TEXT: &str = r#"[workspace]
members = ["common"]

[workspace.dependencies]
zenohx = "9.9.9"
# zenoh = "0.0.1" in a comment is not a declaration
zenoh = { version = "1.10.2", default-features = false, features = ["transport_tcp"] }
tokio = { version = "1", features = ["rt"] }

[patch.crates-io]
zenoh-link-tls = { path = "vendor/zenoh-link-tls" }
"#;

const LOCK_TEXT: &str = r#"version = 4

[[package]]
name = "zenoh-buffers"
version = "9.9.9"
source = "registry+https://github.com/rust-lang/crates.io-index"

[[package]]
name = "zenoh"
version = "1.10.2"
source = "registry+https://github.com/rust-lang/crates.io-index"
dependencies = [
 "zenoh-buffers",
]

[[package]]
name = "zenoh-link-tls"
version = "1.10.2"
"#;

const PYPROJECT_TEXT: &str = r#"[project]
name = "hri-robot"
# eclipse-zenoh: the same Zenoh version as the Rust side (Cargo.toml).
dependencies = ["numpy>=1.24", "opencv-python-headless==4.14.0.94", "eclipse-zenoh==1.10.2"]
"#;

const SCRIPT_TEXT: &str = r#"set -euo pipefail
VENV="${HRI_ZENOH_VENV:-$HOME/.cache/hri-fleet/zenoh-venv}"
PACKAGE="eclipse-zenoh"
VERSION="1.10.2"
"#;

const VENDORED_TEXT: &str = r#"[package]
edition = "2021"
rust-version = "1.75.0"
name = "zenoh-link-tls"
version = "1.10.2"

[dependencies.zenoh-core]
version = "=9.9.9"
"#;

fn texts() -> [String; 5] {
    [TOML_TEXT, LOCK_TEXT, PYPROJECT_TEXT, SCRIPT_TEXT, VENDORED_TEXT].map(str::to_string)
}

fn found_in(t: &[String; 5]) -> Found {
    found(&t[0], &t[1], &t[2], &t[3], &t[4])
}

#[test]
fn the_parsers_read_each_file_shape() {
    assert_eq!(workspace_dependency_version(TOML_TEXT, "zenoh").as_deref(), Some("1.10.2"));
    assert_eq!(
        workspace_dependency_version("[workspace.dependencies]\nzenoh = \"=1.9.0\"\n", "zenoh").as_deref(),
        Some("1.9.0")
    );
    assert_eq!(workspace_dependency_version("[dependencies]\nzenoh = \"1.9.0\"\n", "zenoh"), None);
    assert_eq!(lock_versions(LOCK_TEXT, "zenoh"), ["1.10.2"]);
    assert_eq!(lock_versions(LOCK_TEXT, "zenoh-link-tls"), ["1.10.2"]);
    assert_eq!(python_pins(PYPROJECT_TEXT), ["1.10.2"]);
    assert_eq!(script_version(SCRIPT_TEXT).as_deref(), Some("1.10.2"));
    assert_eq!(package_version(VENDORED_TEXT).as_deref(), Some("1.10.2"));
    assert_eq!(one_version(&found_in(&texts())), Ok("1.10.2".to_string()));
}

#[test]
fn a_different_version_in_any_one_file_fails_naming_that_file_and_version() {
    let files = [CARGO_TOML, CARGO_LOCK, PYPROJECT, SETUP_SCRIPT, VENDORED_TLS];
    for (i, file) in files.iter().enumerate() {
        let mut t = texts();
        // Only the Zenoh version of that one file moves.
        t[i] = t[i].replacen("1.10.2", "1.10.3", 1);
        assert_ne!(t[i], texts()[i], "{file}: the fixture holds no 1.10.2 to change");
        let Err(message) = one_version(&found_in(&t)) else { panic!("a changed {file} was not noticed") };
        let named = format!("{file} (");
        let line = message
            .lines()
            .find(|l| l.trim_start().starts_with(&named))
            .unwrap_or_else(|| panic!("{file} not named:\n{message}"));
        assert!(line.contains("1.10.3"), "{file}'s version not shown:\n{message}");
        assert!(message.contains("1.10.2"), "the others' version not shown:\n{message}");
    }
}

#[test]
fn a_missing_or_second_version_fails_too() {
    let mut t = texts();
    t[3] = t[3].replace("VERSION=", "RELEASE=");
    let message = one_version(&found_in(&t)).unwrap_err();
    assert!(message.contains(&format!("{SETUP_SCRIPT} (VERSION): no version found")), "{message}");

    let mut t = texts();
    t[1].push_str("\n[[package]]\nname = \"zenoh\"\nversion = \"1.11.0\"\n");
    let message = one_version(&found_in(&t)).unwrap_err();
    assert!(message.contains("1.10.2, 1.11.0"), "{message}");
}
