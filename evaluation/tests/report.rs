//! The report command end to end, as a user runs it: the `quick` profile
//! (checked for sanity, not for a target number), resuming a report folder,
//! and clear errors for bad input.

use hri_common::dataset::DatasetWriter;
use hri_common::model::weights::load_weights;
use hri_common::reward::RewardMode;
use hri_common::{Action, Events, State, Step};
use hri_evaluation::protocol::{models, Profile};
use hri_evaluation::report::results::{DecisionResult, ModelResult, ReportResults, SeedResult};
use std::path::Path;
use std::process::{Command, Output};

fn report(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hri-report")).args(args).output().expect("hri-report runs")
}

fn ok(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "hri-report failed:\n{}", &stderr[stderr.len().saturating_sub(4000)..]);
    stderr.into_owned()
}

fn read_results(dir: &Path) -> ReportResults {
    serde_json::from_slice(&std::fs::read(dir.join("results.json")).unwrap()).unwrap()
}

fn unit(what: &str, v: f64) {
    assert!((0.0..=1.0).contains(&v), "{what} = {v} is outside [0, 1]");
}

fn check_decisions(what: &str, d: &DecisionResult, test_steps: u64) {
    assert_eq!(d.confusion.total(), test_steps, "{what}: one decision per test state");
    for (i, a) in d.per_action.iter().chain([&d.overall]).enumerate() {
        for v in a.values().into_iter().flatten() {
            unit(&format!("{what} metric of row {i}"), v);
        }
    }
    for v in [d.weighted_f1, d.exact_accuracy].into_iter().flatten() {
        unit(what, v);
    }
    d.chosen_shares.iter().for_each(|&v| unit(what, v));
    assert!((d.chosen_shares.iter().sum::<f64>() - 1.0).abs() < 1e-9, "{what}: shares sum to 1");
    // F1 is defined wherever the action is a label or chosen; the test set has every label.
    assert!(d.overall.f1.is_some(), "{what}: overall F1 undefined");
}

fn check_png(path: &Path) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap_or_else(|e| panic!("{} is not a PNG: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap_or_else(|e| panic!("{} does not decode: {e}", path.display()));
    assert!(info.width > 100 && info.height > 100, "{}: {}x{}", path.display(), info.width, info.height);
}

fn final_pnet(out: &Path, model: &str, seed: u64, episodes: u64) -> std::path::PathBuf {
    out.join("models")
        .join(model)
        .join(format!("seed-{seed}"))
        .join("checkpoints")
        .join(format!("episode-{episodes:04}"))
        .join("pnet.safetensors")
}

#[test]
fn the_quick_report_evaluates_every_model_and_its_numbers_are_sane() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let stderr = ok(&report(&["--profile", "quick", "--out", out.to_str().unwrap()]));
    assert!(stderr.contains("stage=\"1/37\"") && stderr.contains("stage=\"37/37\""), "progress is shown");

    let r = read_results(&out);
    let p = Profile::quick();
    assert_eq!(r.profile, p);
    let test_steps = (p.test_steps_per_scene * 3) as u64;
    assert_eq!(r.test_data.iter().map(|s| s.steps as u64).sum::<u64>(), test_steps);
    assert_eq!(r.seeds.iter().map(|s| s.seed).collect::<Vec<_>>(), p.seeds);
    for s in &r.seeds {
        assert_eq!(s.models.len(), models().len());
        for spec in models() {
            let m = s.model(&spec.name).unwrap_or_else(|| panic!("{} not evaluated at seed {}", spec.name, s.seed));
            let what = format!("{} seed {}", spec.name, s.seed);
            assert_eq!(m.history.len() as u64, p.episodes, "{what}");
            assert_eq!(m.decisions.iter().map(|d| d.mode.as_str()).collect::<Vec<_>>(), ["G-D", "G", "D"]);
            m.decisions.iter().for_each(|d| check_decisions(&what, d, test_steps));
            assert_eq!(m.live.len(), 3, "{what}: one live run per scene");
            for t in &m.live {
                assert_eq!(t.steps as usize, p.live_steps_per_scene, "{what} live in {}", t.scene);
                assert!(t.total_reward.is_finite());
                if let Some(h) = t.handshake_ratio() {
                    unit(&what, h);
                }
            }
            match spec.reward {
                RewardMode::Intrinsic { .. } => {
                    let a = m.pnet_test.as_ref().unwrap_or_else(|| panic!("{what}: no Table 1"));
                    for v in [a.all, a.majority_all].iter().chain(&a.per_event).chain(&a.majority_per_event) {
                        unit(&what, *v);
                    }
                    let spread = &a.spread;
                    let shares = [spread.top_rounded_share].into_iter().chain(spread.mean).chain(spread.rate);
                    shares.chain(spread.sd.iter().map(|sd| 2.0 * sd)).for_each(|v| unit(&what, v));
                    assert!(
                        spread.top_rounded_share > 0.0,
                        "{what}: the most frequent prediction is made at least once"
                    );
                }
                RewardMode::Direct => assert!(m.pnet_test.is_none(), "Qnet_d trains no Pnet"),
            }
        }
        let im = s.model("qnet_im").unwrap();
        // One Pnet per seed: the other intrinsic models replay Qnet_im's tape in
        // every episode and end with its Pnet, the same bits as training it again.
        assert!(im.history.iter().all(|h| h.pnet_tape.is_none()), "Qnet_im trains its own Pnet");
        // Compared as tensors: the files' metadata order varies (safetensors takes a HashMap).
        let im_pnet = load_weights(&final_pnet(&out, "qnet_im", s.seed, p.episodes)).unwrap();
        for spec in models().iter().filter(|m| m.name != "qnet_im" && matches!(m.reward, RewardMode::Intrinsic { .. }))
        {
            let m = s.model(&spec.name).unwrap();
            for (h, own) in m.history.iter().zip(&im.history) {
                assert_eq!(h.pnet_tape.as_deref(), Some("qnet_im"), "{} episode {}", spec.name, h.episode);
                assert_eq!((h.pnet_loss, h.pnet_accuracy_all), (own.pnet_loss, own.pnet_accuracy_all), "{}", spec.name);
            }
            let pnet = load_weights(&final_pnet(&out, &spec.name, s.seed, p.episodes)).unwrap();
            assert!(pnet == im_pnet, "{}: its final Pnet is Qnet_im's", spec.name);
            assert_eq!(m.pnet_test, im.pnet_test, "{}", spec.name);
        }
        assert_eq!(im.pnet_test_per_episode.len() as u64, p.episodes);
        assert_eq!(im.live_reward_per_episode.len() as u64, p.episodes);
        // Every model is compared with the oracle policy of its own objective.
        for m in &s.models {
            unit(&format!("{}'s agreement with its oracle policy", m.model), m.oracle_agreement.unwrap());
        }
        check_decisions("random", &s.random.decisions, test_steps);
        assert_eq!(s.random.live.iter().map(|t| t.steps).sum::<u64>() as usize, 3 * p.live_steps_per_scene);
    }

    // The oracle forked the test set itself (its labels are the recorded ones),
    // with one objective per model: each model's reward under the profile's rounding.
    let o = r.oracle.as_ref().expect("a simulated test set has an oracle section");
    assert_eq!(o.pooled.states as u64, test_steps);
    assert_eq!(o.scenes.len(), 3);
    for spec in models() {
        let policy = o.policy_of(&spec).unwrap_or_else(|| panic!("no oracle policy for {}", spec.name));
        assert_eq!(policy.reward, spec.reward.with_rounding(p.rounding));
        assert_eq!(policy.actions.len() as u64, test_steps);
        unit("oracle F1", policy.f1_micro().unwrap());
    }
    let best = &o.pooled.predictability.best;
    for v in [best.all].iter().chain(&best.events) {
        unit("best possible accuracy", *v);
    }
    // What the label and the action alone tell is measured, and is no more than the best possible.
    let told = &o.pooled.predictability.label_and_action;
    assert!(told.all > 0.0 && told.all <= best.all + 0.02, "{told:?} against {best:?}");

    // REPORT.md holds every table and links every figure, and each figure is a valid PNG.
    let md = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    for heading in [
        "## Ceilings: the oracle on the test set",
        "## Table 1",
        "## Table 2",
        "## Table 3",
        "## Figure 5",
        "## Figure 11a",
        "## Figure 11b",
        "## Settings",
    ] {
        assert!(md.contains(heading), "REPORT.md lacks {heading}");
    }
    // Table 1 says what Pnet predicts, not only how often it is right.
    for line in [
        "| event | mean prediction |",
        "its most frequent rounded prediction",
        "best possible (the oracle)",
        "the label and the action only",
        "model's agreement with it",
        "reward rounding (every intrinsic model and the live reward) | one-decimal",
    ] {
        assert!(md.contains(line), "REPORT.md lacks {line}");
    }
    let links: Vec<&str> =
        md.match_indices("](figures/").map(|(i, _)| &md[i + 2..i + 2 + md[i + 2..].find(')').unwrap()]).collect();
    for plot in ["reward-per-episode", "f1-per-action", "reward-tables", "penalty-sweep", "pnet-per-episode"] {
        assert!(links.iter().any(|l| l.contains(plot)), "REPORT.md does not show {plot}");
    }
    assert!(links.iter().any(|l| l.contains("decisions/")), "no decision sheets");
    for link in links {
        check_png(&out.join(link));
    }
}

/// A profile of a few dozen steps, for tests of what a report folder does across runs.
fn tiny_profile(episodes: u64, seed: u64, live_every_episode: bool) -> Profile {
    Profile {
        name: "tiny".into(),
        train_steps_per_scene: 30,
        test_steps_per_scene: 20,
        live_steps_per_scene: 10,
        episodes,
        minibuffer_size: 25,
        seeds: vec![seed],
        live_every_episode,
        ..Profile::quick()
    }
}

/// The arguments of a run of the main study and strict, keeping its state.
fn with_state<'a>(profile: &'a Path, out: &'a Path, state: &'a Path) -> [&'a str; 8] {
    let path = |p: &'a Path| p.to_str().unwrap();
    ["--profile", path(profile), "--out", path(out), "--state", path(state), "--models", "qnet_im,qnet_d,strict"]
}

#[test]
fn a_run_state_folder_resumes_a_report_whose_folder_was_lost() {
    let dir = tempfile::tempdir().unwrap();
    let (out, state) = (dir.path().join("report"), dir.path().join("state"));
    let profile_path = dir.path().join("tiny.toml");
    let mut p = tiny_profile(3, 3, true);
    std::fs::write(&profile_path, p.to_toml()).unwrap();
    let args = with_state(&profile_path, &out, &state);
    // A first session trains and evaluates Qnet_im only.
    let first_session: Vec<&str> = args[..6].iter().copied().chain(["--models", "qnet_im"]).collect();
    ok(&report(&first_session));
    let first = read_results(&out);
    let size = |d: &Path| walkdir(d).iter().map(|f| f.metadata().unwrap().len()).sum::<u64>();
    assert!(size(&state) < size(&out.join("models")), "the state keeps less than the checkpoints");
    // The state holds Qnet_im's newest checkpoint only: of earlier episodes,
    // the tapes with their Pnets (later models replay them; measured, but
    // kept whole for that) and the Qnets' digests (their live runs measured).
    let ckpt = |e: u64| state.join(format!("models/qnet_im/seed-3/checkpoints/episode-{e:04}"));
    for e in 1..=2 {
        let mut names: Vec<String> = std::fs::read_dir(ckpt(e))
            .unwrap()
            .map(|f| f.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["pnet-tape.bin", "pnet.safetensors", "qnet.safetensors.sha256"], "episode {e}");
    }
    assert!(ckpt(3).join("optimiser.safetensors").exists() && ckpt(3).join("qnet.safetensors").exists());

    // The machine is gone: only the state folder is left. The next session
    // trains the other models; Qnet_im is not trained again, and its
    // per-episode figures come from their records, with its earlier Qnets gone.
    std::fs::remove_dir_all(&out).unwrap();
    let stderr = ok(&report(&args));
    assert!(stderr.contains("run state restored") && stderr.contains("episodes_done=3"), "{stderr}");
    assert!(stderr.contains("evaluation result taken from its record"), "{stderr}");
    assert!(!out.join("models/qnet_im/seed-3/checkpoints/episode-0001/qnet.safetensors").exists());
    let second = read_results(&out);
    let (im1, im2) = (first.seeds[0].model("qnet_im").unwrap(), second.seeds[0].model("qnet_im").unwrap());
    assert_eq!(im2.history, im1.history, "Qnet_im is not retrained");
    assert_eq!((im2.pnet_test_per_episode.len(), im2.live_reward_per_episode.len()), (3, 3));
    assert_eq!(im2.pnet_test_per_episode, im1.pnet_test_per_episode);
    assert_eq!(im2.live_reward_per_episode, im1.live_reward_per_episode);
    let qnet_d = second.seeds[0].model("qnet_d").unwrap();
    assert_eq!((qnet_d.history.len(), qnet_d.live_reward_per_episode.len()), (3, 3));
    // strict replays Qnet_im's tapes, restored from the state.
    let strict = second.seeds[0].model("strict").unwrap();
    assert!(strict.history.iter().all(|h| h.pnet_tape.as_deref() == Some("qnet_im")), "{:?}", strict.history);
    assert!(stderr.contains("the run is complete"), "the report says the state can go: {stderr}");

    // A state and a report folder of different runs are refused, not mixed.
    let pnet = final_pnet(&out, "qnet_im", 3, 1);
    std::fs::write(&pnet, b"another run").unwrap();
    let refused = report(&args);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("hold different runs"));

    // Episodes added to a trimmed run: the earlier live runs would need the
    // Qnets the state no longer holds, and the error says which.
    std::fs::remove_dir_all(&out).unwrap();
    p.episodes = 4;
    std::fs::write(&profile_path, p.to_toml()).unwrap();
    let longer = report(&args);
    assert!(!longer.status.success());
    let stderr = String::from_utf8_lossy(&longer.stderr);
    assert!(stderr.contains("episode-0001/qnet.safetensors") && stderr.contains("only its digest"), "{stderr}");
}

#[test]
fn an_evaluation_stopped_part_way_resumes_from_its_records() {
    let dir = tempfile::tempdir().unwrap();
    let (out, state) = (dir.path().join("report"), dir.path().join("state"));
    let profile_path = dir.path().join("tiny.toml");
    std::fs::write(&profile_path, tiny_profile(2, 5, true).to_toml()).unwrap();
    let args = with_state(&profile_path, &out, &state);
    ok(&report(&args));
    let first = read_results(&out);
    let records = out.join("evaluation/seed-5");
    for name in [
        "qnet_im",
        "qnet_d",
        "strict",
        "random",
        "qnet_im-episode-0001-pnet",
        "qnet_im-episode-0001-live",
        "qnet_d-episode-0001-live",
    ] {
        let file = format!("{name}.json");
        let record = std::fs::read(records.join(&file)).unwrap_or_else(|e| panic!("no record {file}: {e}"));
        assert_eq!(record, std::fs::read(state.join("evaluation/seed-5").join(&file)).unwrap(), "{file} in the state");
    }

    // Stopped after strict's and Qnet_im's records were written: the rest is
    // measured again, and gives what the first run measured.
    for name in ["qnet_d", "qnet_d-episode-0001-live", "random"] {
        std::fs::remove_file(records.join(format!("{name}.json"))).unwrap();
    }
    std::fs::remove_file(out.join("results.json")).unwrap();
    // strict's record, marked so that the test sees it is the one used.
    let strict_record = records.join("strict.json");
    let mut record: serde_json::Value = serde_json::from_slice(&std::fs::read(&strict_record).unwrap()).unwrap();
    record["value"]["live"][0]["total_reward"] = serde_json::json!(12345.0);
    std::fs::write(&strict_record, serde_json::to_vec(&record).unwrap()).unwrap();

    let stderr = ok(&report(&args));
    assert!(stderr.contains("evaluation result taken from its record"), "{stderr}");
    let second = read_results(&out);
    let (a, b) = (&first.seeds[0], &second.seeds[0]);
    assert_eq!(b.model("strict").unwrap().live[0].total_reward, 12345.0, "strict's record was used");
    // (Training time is this run's: none.)
    let evaluated = |s: &SeedResult, m: &str| ModelResult { train_seconds: 0.0, ..s.model(m).unwrap().clone() };
    assert_eq!(evaluated(a, "qnet_im"), evaluated(b, "qnet_im"), "Qnet_im's records give what measuring gave");
    assert_eq!(evaluated(a, "qnet_d"), evaluated(b, "qnet_d"), "Qnet_d measured again gives the same");
    assert_eq!(a.random, b.random, "the random policy measured again gives the same");
    // The evaluation's time counts every result's, those taken from records too.
    let recorded: f64 = walkdir(&records)
        .iter()
        .map(|f| {
            serde_json::from_slice::<serde_json::Value>(&std::fs::read(f).unwrap()).unwrap()["seconds"]
                .as_f64()
                .unwrap()
        })
        .sum();
    assert!(recorded > 0.0);
    assert!((second.durations.evaluation_measured - recorded).abs() < 1e-9, "{:?} {recorded}", second.durations);
}

fn walkdir(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files.extend(walkdir(&path));
        } else {
            files.push(path);
        }
    }
    files
}

#[test]
fn a_report_folder_resumes_training_where_it_stopped() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let profile_path = dir.path().join("tiny.toml");
    let mut p = tiny_profile(1, 4, false);
    std::fs::write(&profile_path, p.to_toml()).unwrap();
    let args = ["--profile", profile_path.to_str().unwrap(), "--out", out.to_str().unwrap()];
    ok(&report(&args));
    let first = read_results(&out);
    assert!(first.seeds[0].models.iter().all(|m| m.history.len() == 1 && m.train_seconds > 0.0));

    // One more episode: each model resumes from its checkpoint and trains only that one.
    p.episodes = 2;
    std::fs::write(&profile_path, p.to_toml()).unwrap();
    let stderr = ok(&report(&args));
    assert!(stderr.contains("checkpoints found") && stderr.contains("episodes_done=1"), "{stderr}");
    let second = read_results(&out);
    for (a, b) in first.seeds[0].models.iter().zip(&second.seeds[0].models) {
        assert_eq!(b.history.len(), 2, "{}", b.model);
        assert_eq!(a.history[0], b.history[0], "{}: the first episode is kept, not retrained", b.model);
    }
    // Each episode names the backend that trained it; resumed models go on
    // replaying Qnet_im's Pnet tape of the new episode.
    for m in &second.seeds[0].models {
        assert!(m.history.iter().all(|h| h.backend.as_deref() == Some("candle-cpu")), "{}", m.model);
    }
    let strict = second.seeds[0].model("strict").unwrap();
    assert!(strict.history.iter().all(|h| h.pnet_tape.as_deref() == Some("qnet_im")), "{:?}", strict.history);
    // Nothing left to train: the report is rebuilt from the checkpoints alone,
    // and the training data is only summarised, not held.
    let stderr = ok(&report(&args));
    assert!(stderr.contains("the training data is summarised, not kept"), "{stderr}");
    let third = read_results(&out);
    assert!(third.seeds[0].models.iter().all(|m| m.train_seconds == 0.0));
    assert_eq!(third.seeds[0].models[0].decisions, second.seeds[0].models[0].decisions);
    assert_eq!(third.train_data, second.train_data, "the same summary, scene by scene");
    let md = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    assert!(md.contains("no (checkpoints complete)"));

    // A subset of the protocol: only those models are evaluated, and REPORT.md says so.
    let mut partial = args.to_vec();
    partial.extend(["--models", "qnet_im,qnet_d"]);
    ok(&report(&partial));
    let fourth = read_results(&out);
    let names: Vec<&str> = fourth.seeds[0].models.iter().map(|m| m.model.as_str()).collect();
    assert_eq!(names, ["qnet_im", "qnet_d"]);
    assert_eq!(fourth.seeds[0].models[1].decisions, second.seeds[0].models[1].decisions);
    let md = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    assert!(md.contains("**A partial run**") && md.contains("Left out: strict, kind"), "{md}");
    let mut partial = args.to_vec();
    partial.extend(["--models", "qnet_im"]);
    ok(&report(&partial));
    let md = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    assert!(!md.contains("| qnet_d |") && !md.contains("| Qnet_d |"), "no Figure 5 row for a model left out:\n{md}");

    // Other training data must not reuse these models.
    p.data_seed += 1;
    std::fs::write(&profile_path, p.to_toml()).unwrap();
    let other = report(&args);
    assert!(!other.status.success());
    assert!(String::from_utf8_lossy(&other.stderr).contains("holds models trained on other data"));
}

#[test]
fn bad_input_gets_a_clear_error() {
    let out = report(&["--profile", "nope", "--out", "/nonexistent/x"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("neither `quick` nor `paper`"));
    for (models, error) in [("qnet_im,nope", "no model \"nope\" in the protocol"), ("qnet_d", "must include qnet_im")] {
        let out = report(&["--profile", "quick", "--out", "/nonexistent/x", "--models", models]);
        assert!(!out.status.success());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(error), "--models {models}: {stderr}");
    }

    // A frame ceiling and a side run are read before any work, and each is refused as the other.
    let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/paper-report");
    for (flag, file, error) in [
        ("--frame-ceiling", "pnet-adam/side-run.json", "a side run, not a frame ceiling"),
        ("--pnet-side-run", "frame-ceiling.json", "a frame ceiling (fresh steps), not a side run"),
    ] {
        let path = docs.join(file);
        let out = report(&["--profile", "paper", "--out", "/nonexistent/x", flag, path.to_str().unwrap()]);
        assert!(!out.status.success());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(error), "{flag} {file}: {stderr}");
    }
    // Both were scored on the simulated test set: neither stands beside dataset folders.
    let ceiling = docs.join("frame-ceiling.json");
    let out = report(&[
        "--profile",
        "paper",
        "--out",
        "/nonexistent/x",
        "--test-data",
        "/nonexistent/folder",
        "--frame-ceiling",
        ceiling.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("cannot stand beside a Pnet tested on dataset folders"), "{stderr}");

    // A test set without evaluator labels cannot score decisions.
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("unlabelled");
    let mut w = DatasetWriter::create(&data, 100, "no labels").unwrap();
    for i in 0..3 {
        let step = Step {
            episode: 0,
            index: i,
            state: State::blank(100),
            action: Action::Wait,
            events: Events::default(),
            terminal: i == 2,
            label: None,
        };
        w.write_step(&step).unwrap();
    }
    w.finish().unwrap();
    let out_dir = dir.path().join("r");
    let out =
        report(&["--profile", "quick", "--out", out_dir.to_str().unwrap(), "--test-data", data.to_str().unwrap()]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("has no evaluator label"), "{stderr}");
}
