//! Checkpoints: training resumed from one continues exactly as if it had never stopped.

use hri_learner::checkpoint::load_latest;
use hri_learner::offline::{train_offline, OfflineRun};
use hri_tests::{small_config, write_toy_dataset, TEST_FRAME_SIZE};

#[test]
fn resumed_training_gives_the_same_weights_as_an_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = dir.path().join("toy");
    write_toy_dataset(&dataset, 60, 20, 5);
    let config = small_config(9);
    let run = |out: &str, episodes, resume| OfflineRun {
        dataset: dataset.clone(),
        out: dir.path().join(out),
        episodes,
        config: config.clone(),
        resume,
        backend: Default::default(),
    };

    let straight = train_offline(&run("straight", 3, false)).unwrap();
    assert_eq!(straight.history.len(), 3);

    let first = train_offline(&run("interrupted", 2, false)).unwrap();
    assert_eq!(first.resumed_from, None);
    let second = train_offline(&run("interrupted", 3, true)).unwrap();
    assert_eq!(second.resumed_from, Some(2));

    let a = load_latest(&dir.path().join("straight")).unwrap().unwrap();
    let b = load_latest(&dir.path().join("interrupted")).unwrap().unwrap();
    assert_eq!(a.progress, b.progress);
    assert_eq!(a.state.pnet, b.state.pnet, "pnet differs after resume");
    assert_eq!(a.state.qnet, b.state.qnet, "qnet differs after resume");
    assert_eq!(a.state.qnet_target, b.state.qnet_target);
    assert_eq!(a.state.optimiser, b.state.optimiser);
    // Statistics match too, except for wall-clock durations.
    let strip = |h: &[hri_learner::stats::EpisodeStats]| {
        h.iter().map(|s| hri_learner::stats::EpisodeStats { seconds: 0.0, ..s.clone() }).collect::<Vec<_>>()
    };
    assert_eq!(strip(&a.history), strip(&b.history));
    // And training changed the weights at all.
    let fresh = hri_learner::backend::candle::CandleBackend::new(TEST_FRAME_SIZE, 9).unwrap();
    use hri_learner::backend::LearnerBackend;
    assert_ne!(fresh.export_state().unwrap().qnet, a.state.qnet);
}

#[test]
fn resuming_with_another_configuration_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = dir.path().join("toy");
    write_toy_dataset(&dataset, 30, 10, 6);
    let out = dir.path().join("out");
    let run = |seed, episodes, resume| OfflineRun {
        dataset: dataset.clone(),
        out: out.clone(),
        episodes,
        config: small_config(seed),
        resume,
        backend: Default::default(),
    };
    train_offline(&run(1, 1, false)).unwrap();
    let err = train_offline(&run(2, 2, true)).unwrap_err();
    assert!(err.to_string().contains("another configuration"), "{err}");
}
