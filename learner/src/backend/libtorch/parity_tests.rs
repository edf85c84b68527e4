//! Parity of the two backends (issue 6): the same weights give the same
//! outputs, one learning phase from the same weights and minibatch gives the
//! same updated weights, and each backend's state loads into the other.
//!
//! Tolerances: the tests allow 1e-4 (the bar) for outputs and
//! weights, absolute, and 1e-4 of each RMSprop accumulator's largest value.
//! Measured here at 100x100 (they print it with `--nocapture`): outputs
//! within 6e-8, weights after two learning phases within 1.5e-8,
//! accumulators within 5.6e-6 of their scale. Both are f32 with differently
//! ordered sums (im2col + gemm against oneDNN), so bits are not expected to match.

use super::TchBackend;
use crate::backend::candle::CandleBackend;
use crate::backend::{BackendState, LearnerBackend};
use crate::replay_memory::{InMemoryReplay, ReplayMemory, Transition};
use crate::trainer::Trainer;
use crate::TrainConfig;
use hri_common::model::{Stream, TensorMap};
use hri_common::{Action, Events, State, Step};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tch::Device;

const SIZE: usize = 100;

fn steps(n: usize, seed: u64) -> Vec<Step> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|i| {
            let mut state = State::blank(SIZE);
            rng.fill(state.gray.as_mut_slice());
            rng.fill(state.depth.as_mut_slice());
            Step {
                episode: 0,
                index: i as u32,
                state,
                action: Action::from_index(rng.random_range(0..4)).unwrap(),
                events: Events {
                    handshake: rng.random_bool(0.2),
                    eye_contact: rng.random_bool(0.5),
                    smile: rng.random_bool(0.5),
                },
                terminal: i + 1 == n,
                label: None,
            }
        })
        .collect()
}

fn max_abs_diff(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

fn flat<const N: usize>(rows: &[[f32; N]]) -> Vec<f32> {
    rows.iter().flatten().copied().collect()
}

/// Largest difference between two maps with the same names, absolute or relative to each tensor's scale.
fn compare(a: &TensorMap, b: &TensorMap, relative: bool) -> (f32, String) {
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>(), "the same tensor names");
    let mut worst = (0.0f32, String::new());
    for (name, t) in a {
        let u = &b[name];
        assert_eq!(t.shape, u.shape, "{name}");
        let scale = if relative { t.data.iter().map(|x| x.abs()).fold(1e-12, f32::max) } else { 1.0 };
        let d = max_abs_diff(&t.data, &u.data) / scale;
        if d > worst.0 {
            worst = (d, name.clone());
        }
    }
    worst
}

fn check_states(candle: &BackendState, tch: &BackendState, what: &str) {
    for (part, a, b) in [
        ("pnet", &candle.pnet, &tch.pnet),
        ("qnet", &candle.qnet, &tch.qnet),
        ("target", &candle.qnet_target, &tch.qnet_target),
    ] {
        let (d, name) = compare(a, b, false);
        eprintln!("{what}: {part} largest difference {d:.2e} ({name})");
        assert!(d <= 1e-4, "{what}: {part} {name} differs by {d}");
    }
    let (d, name) = compare(&candle.optimiser, &tch.optimiser, true);
    eprintln!("{what}: optimiser largest relative difference {d:.2e} ({name})");
    assert!(d <= 1e-4, "{what}: optimiser {name} differs by {d} of its scale");
}

#[test]
fn one_seed_gives_the_same_initial_weights_and_outputs() {
    let candle = CandleBackend::new(SIZE, 7).unwrap();
    let mut tch = TchBackend::new(SIZE, 7, Device::Cpu).unwrap();
    assert_eq!(candle.export_state().unwrap(), tch.export_state().unwrap());

    let memory = InMemoryReplay::from_steps(steps(12, 1)).unwrap();
    let batch: Vec<Transition> = memory.sample_minibuffer(10, &mut ChaCha8Rng::seed_from_u64(2)).unwrap();
    let refs: Vec<&Transition> = batch.iter().collect();
    let (cb, tb) = (candle.upload(&refs).unwrap(), tch.upload(&refs).unwrap());
    let d = max_abs_diff(&flat(&candle.pnet_predict(&cb).unwrap()), &flat(&tch.pnet_predict(&tb).unwrap()));
    eprintln!("Pnet probabilities: largest difference {d:.2e}");
    assert!(d <= 1e-4, "Pnet probabilities differ by {d}");
    for stream in Stream::BOTH {
        let d = max_abs_diff(&candle.target_max_q(stream, &cb).unwrap(), &tch.target_max_q(stream, &tb).unwrap());
        eprintln!("{stream:?} target max-Q: largest difference {d:.2e}");
        assert!(d <= 1e-4, "{stream:?} target max-Q differs by {d}");
    }
    // Q(s, ·) as each backend's step sees it before updating.
    let mut candle = candle;
    let targets = vec![0.5f32; refs.len()];
    let cfg = crate::RmsPropConfig::default();
    for stream in Stream::BOTH {
        let qc = candle.qnet_step(stream, &cb, &targets, 1.0, &cfg).unwrap();
        let qt = tch.qnet_step(stream, &tb, &targets, 1.0, &cfg).unwrap();
        let d = max_abs_diff(&flat(&qc), &flat(&qt));
        eprintln!("{stream:?} q-values: largest difference {d:.2e}");
        assert!(d <= 1e-4, "{stream:?} q-values differ by {d}");
    }
}

#[test]
fn a_learning_phase_from_the_same_weights_gives_the_same_weights() {
    // Both start from a candle backend's state: the tch one imports it (cross-loading).
    let mut candle = CandleBackend::new(SIZE, 3).unwrap();
    let mut tch = TchBackend::new(SIZE, 99, Device::Cpu).unwrap();
    tch.import_state(&candle.export_state().unwrap(), "candle state").unwrap();
    // Some optimiser history first, so the phase starts from non-zero accumulators.
    let memory = InMemoryReplay::from_steps(steps(60, 5)).unwrap();
    let config = TrainConfig {
        frame_size: SIZE,
        replays_per_episode: 1,
        minibuffer_size: 50,
        minibatch_size: 25,
        pnet_lr: 0.05,
        seed: 11,
        ..TrainConfig::default()
    };
    let mut tc = Trainer::new(candle, config.clone()).unwrap();
    let mut tt = Trainer::new(tch, config).unwrap();
    for episode in 1..=2 {
        let (sc, st) = (tc.learning_phase(&memory).unwrap(), tt.learning_phase(&memory).unwrap());
        // The same transitions were replayed in the same order, with the same rewards.
        assert_eq!(sc.action_counts, st.action_counts);
        assert_eq!(sc.reward_histogram, st.reward_histogram, "episode {episode}");
        assert!((sc.pnet_loss.unwrap() - st.pnet_loss.unwrap()).abs() <= 1e-5, "episode {episode} Pnet loss");
        check_states(
            &tc.backend().export_state().unwrap(),
            &tt.backend().export_state().unwrap(),
            &format!("after episode {episode}"),
        );
    }
    // And back: the tch state loads into a candle backend unchanged.
    candle = CandleBackend::new(SIZE, 0).unwrap();
    let from_tch = tt.backend().export_state().unwrap();
    candle.import_state(&from_tch, "tch state").unwrap();
    assert_eq!(candle.export_state().unwrap(), from_tch);
}
