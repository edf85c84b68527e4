//! The actor's outbox survives a crash at every point of every durable
//! write: `hri-outbox-writer` (a real process using the real outbox) is
//! stopped at each crash point of `hri_common::durable` (`torn`: half the
//! temporary file written; `written`: the temporary file synced, not
//! renamed; `renamed`: renamed, the folder not synced), once for each of its
//! writes, and the outbox is opened again after each crash. The guarantees a
//! robot relies on: every step a push returned for is there with its exact
//! bytes, an acknowledgement that returned is kept, nothing torn is read back,
//! and the outbox goes on from where it stopped.
//!
//! A process crash is what can be made here; a power cut adds only the
//! folder fsyncs the helper does after each rename, which this cannot observe.

use hri_actor::fleet::outbox::Outbox;
use hri_common::durable::{CrashPoint, CRASH_ENV, TMP_SUFFIX};
use hri_common::fleet::digest::step_digest;
use hri_common::fleet::StepChain;
use hri_launcher::processes::Binaries;
use hri_tests::outbox_test_step;
use std::path::Path;
use std::process::{Command, Output};

const STEPS: u64 = 6;

fn run_writer(dir: &Path, crash: Option<String>) -> Output {
    let bin = Binaries::for_tests().path("hri-outbox-writer").expect("cargo builds hri-outbox-writer with the tests");
    let mut cmd = Command::new(bin);
    cmd.args(["--dir", &dir.display().to_string(), "--steps", &STEPS.to_string(), "--ack-every", "3"]);
    match crash {
        Some(spec) => cmd.env(CRASH_ENV, spec),
        None => cmd.env_remove(CRASH_ENV),
    };
    cmd.output().expect("hri-outbox-writer runs")
}

/// What the writer said had returned before it stopped: steps pushed, the last acknowledgement.
fn promised(stdout: &str) -> (u64, u64) {
    let mut pushed = 0;
    let mut acked = 0;
    for line in stdout.lines() {
        if let Some(seq) = line.strip_prefix("pushed ") {
            pushed = seq.parse::<u64>().unwrap() + 1;
        }
        if let Some(n) = line.strip_prefix("acked ") {
            acked = n.parse().unwrap();
        }
    }
    (pushed, acked)
}

#[test]
fn the_outbox_keeps_every_promised_step_through_a_crash_at_each_point_of_each_write() {
    // A run without a crash counts the durable writes to stop at.
    let dir = tempfile::tempdir().unwrap();
    let clean = run_writer(dir.path(), None);
    assert!(clean.status.success(), "{}", String::from_utf8_lossy(&clean.stderr));
    let stdout = String::from_utf8_lossy(&clean.stdout);
    let writes: u64 = stdout.lines().find_map(|l| l.strip_prefix("writes ")).unwrap().parse().unwrap();
    // outbox.json at open and at the episode's start, each step, each acknowledgement.
    assert_eq!(writes, 2 + STEPS + STEPS / 3, "{stdout}");

    let mut crashes = 0;
    for point in CrashPoint::ALL {
        for nth in 1..=writes {
            let dir = tempfile::tempdir().unwrap();
            let out = run_writer(dir.path(), Some(point.env_value(nth)));
            let what = format!("crash at {} of write {nth}", point.name());
            assert!(!out.status.success(), "{what}: the writer was not stopped");
            crashes += 1;
            let (pushed, acked) = promised(&String::from_utf8_lossy(&out.stdout));

            let outbox = Outbox::open(dir.path()).unwrap_or_else(|e| panic!("{what}: the outbox does not open: {e}"));
            let left: Vec<String> = std::fs::read_dir(dir.path())
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(TMP_SUFFIX))
                .collect();
            assert!(left.is_empty(), "{what}: temporary files left after opening: {left:?}");
            assert!(
                outbox.acked() >= acked && outbox.acked() <= outbox.next_seq(),
                "{what}: acked {} (promised {acked}), next seq {}",
                outbox.acked(),
                outbox.next_seq()
            );
            // The step being written when the process died may be there or not; every earlier one must.
            assert!(
                outbox.next_seq() == pushed || outbox.next_seq() == pushed + 1,
                "{what}: next seq {} after {pushed} pushes returned",
                outbox.next_seq()
            );
            for seq in outbox.acked()..outbox.next_seq() {
                assert_eq!(outbox.read(seq).unwrap(), Some(outbox_test_step(seq)), "{what}: step {seq}");
            }
            let mut chain = StepChain::default();
            for seq in 0..outbox.next_seq() {
                chain.extend(&step_digest(&outbox_test_step(seq)));
            }
            assert_eq!(outbox.chain(), Some(chain), "{what}: the content chain");

            // And it goes on from there.
            let mut outbox = outbox;
            let next = outbox.next_seq();
            assert_eq!(outbox.push(outbox_test_step).unwrap(), next, "{what}");
            drop(outbox);
            let again = Outbox::open(dir.path()).unwrap();
            assert_eq!(again.read(next).unwrap(), Some(outbox_test_step(next)), "{what}");
        }
    }
    println!(
        "{crashes} crashes ({} points x {writes} writes): the outbox kept every promised step",
        CrashPoint::ALL.len()
    );
}
