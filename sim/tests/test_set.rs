//! `hri-sim test-set`: the paper's 560-step random-policy test set per
//! preset, checked from the recorded data (steps.csv), not from the
//! simulator's own tables: every evaluator label occurs, and the events
//! respond to the actions as docs/simulator.md says.

use hri_common::dataset::DatasetReader;
use hri_common::{Action, Step};
use std::process::Command;

const PRESETS: [&str; 3] = ["cafeteria", "reception", "common-room"];

fn rate(steps: &[&Step], event: impl Fn(&Step) -> bool) -> f64 {
    steps.iter().filter(|s| event(s)).count() as f64 / steps.len().max(1) as f64
}

#[test]
fn test_sets_hold_every_label_and_events_follow_the_actions() {
    let dir = tempfile::tempdir().unwrap();
    // Frame size 100 keeps the test quick; labels and events do not depend on it
    // (checked below against 198).
    let out = Command::new(env!("CARGO_BIN_EXE_hri-sim"))
        .args(["test-set", "--frame-size", "100", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}\n{}", String::from_utf8_lossy(&out.stderr));
    println!("{text}");

    let (mut hs_engaged, mut hs_other) = ((0, 0), (0, 0));
    for preset in PRESETS {
        let steps = DatasetReader::open(dir.path().join(preset)).unwrap().read_all().unwrap();
        assert_eq!(steps.len(), 560, "{preset}");
        let shares: Vec<(Action, f64)> = Action::ALL
            .iter()
            .map(|&a| (a, steps.iter().filter(|s| s.label == Some(a)).count() as f64 / 560.0))
            .collect();
        println!("{preset}: label shares {shares:?}");
        for (a, share) in &shares {
            assert!(*share > 0.0, "{preset}: no state labelled {a}");
        }
        let after = |a: Action| steps.iter().filter(|s| s.action == a).collect::<Vec<_>>();
        let (w, lth, h, hs) =
            (after(Action::Wait), after(Action::LookTowardsHuman), after(Action::WaveHand), after(Action::Handshake));
        // Handshakes happen only when the robot offers its hand.
        let handshakes = steps.iter().filter(|s| s.events.handshake).count();
        assert_eq!(handshakes, hs.iter().filter(|s| s.events.handshake).count(), "{preset}");
        // ... and mostly with a person in front of the robot who looks at it (label HS).
        for s in &hs {
            let bucket = if s.label == Some(Action::Handshake) { &mut hs_engaged } else { &mut hs_other };
            bucket.0 += 1;
            bucket.1 += s.events.handshake as usize;
        }
        // Turning to people, and more so waving, draws their eyes; waiting does not.
        let (eye_w, eye_lth, eye_h) = (
            rate(&w, |s| s.events.eye_contact),
            rate(&lth, |s| s.events.eye_contact),
            rate(&h, |s| s.events.eye_contact),
        );
        println!("{preset}: eye contact after W {eye_w:.2}, LTH {eye_lth:.2}, H {eye_h:.2}");
        assert!(eye_lth > eye_w && eye_h > eye_w + 0.05, "{preset}: {eye_w} {eye_lth} {eye_h}");
        let (smile_w, smile_h) = (rate(&w, |s| s.events.smile), rate(&h, |s| s.events.smile));
        assert!(smile_h > smile_w, "{preset}: smile after W {smile_w}, after H {smile_h}");
    }
    assert!(hs_engaged.0 > 0 && hs_other.0 > 0, "{hs_engaged:?} {hs_other:?}");
    let engaged = hs_engaged.1 as f64 / hs_engaged.0 as f64;
    let other = hs_other.1 as f64 / hs_other.0 as f64;
    println!(
        "handshake rate after HS: {engaged:.2} with label HS ({hs_engaged:?}), {other:.3} otherwise ({hs_other:?})"
    );
    assert!(engaged > 5.0 * other && engaged > 0.15, "{engaged} vs {other}");
}

/// Every file of a dataset folder, by name.
fn files(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                out.push((path.strip_prefix(dir).unwrap().display().to_string(), std::fs::read(&path).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn two_runs_with_one_seed_write_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    for run in ["a", "b"] {
        let out = Command::new(env!("CARGO_BIN_EXE_hri-sim"))
            .args(["test-set", "--scene", "cafeteria", "--steps", "12", "--frame-size", "100", "--seed", "3", "--out"])
            .arg(dir.path().join(run))
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let (a, b) = (files(&dir.path().join("a")), files(&dir.path().join("b")));
    assert!(a.len() > 12 * 16, "{}", a.len());
    assert!(a == b, "the two recordings differ");
}

#[test]
fn the_frame_size_changes_the_pixels_only() {
    let dir = tempfile::tempdir().unwrap();
    for n in ["100", "198"] {
        let out = Command::new(env!("CARGO_BIN_EXE_hri-sim"))
            .args(["test-set", "--scene", "reception", "--steps", "60", "--frame-size", n, "--out"])
            .arg(dir.path().join(n))
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let csv = |n: &str| std::fs::read_to_string(dir.path().join(n).join("reception/steps.csv")).unwrap();
    assert_eq!(csv("100"), csv("198"));
}
