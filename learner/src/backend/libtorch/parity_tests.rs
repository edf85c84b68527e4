//! Parity of the two backends: the same weights give the same
//! outputs, one learning phase from the same weights and minibatch gives the
//! same updated weights, and each backend's state loads into the other.
//!
//! Tolerances: the tests allow 1e-4 (the bar) for outputs and
//! weights, absolute, and 1e-4 of each RMSprop accumulator's largest value.
//! Measured here at 100x100 in both layouts (they print it with
//! `--nocapture`): outputs within 6e-8; on the phase test's stream, weights
//! after two learning phases within 1.5e-8 and accumulators within 5.3e-6 of
//! their scale. Both are f32 with differently ordered sums (im2col + gemm
//! against oneDNN), so bits are not expected to match.
//!
//! Rounding can also decide a discrete choice: which of two near-equal values
//! in a max-pool window wins, or on which side of zero a ReLU input falls.
//! The gradient then takes the other path, and an accumulator moves by up to
//! a tenth of its scale (measured worst 9.7e-2). That depends on the data, so
//! the phase test uses a replay stream without such a flip in either layout,
//! and `rounding_flips_are_rare_and_bounded` sweeps several streams with the
//! bounds a flip stayed within. libtorch runs 2 threads in every test, as on
//! the 2-core machine they were measured on: the thread count orders its sums.

use super::{TchBackend, TchLayout};
use crate::backend::candle::CandleBackend;
use crate::backend::{BackendState, LearnerBackend};
use crate::replay_memory::{InMemoryReplay, ReplayMemory, Transition};
use crate::trainer::Trainer;
use crate::TrainConfig;
use hri_common::model::{Stream, TensorMap};
use hri_common::{Action, Events, State, Step};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tch::{Device, Tensor};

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

/// A minibatch of 10 drawn (with `draw_seed`) from 12 random steps (`steps_seed`).
fn drawn(steps_seed: u64, draw_seed: u64) -> Vec<Transition> {
    let memory = InMemoryReplay::from_steps(steps(12, steps_seed)).unwrap();
    memory.sample_minibuffer(10, &mut ChaCha8Rng::seed_from_u64(draw_seed)).unwrap()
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

const LAYOUTS: [TchLayout; 2] = [TchLayout::Nchw, TchLayout::ChannelsLast];

/// A `[N, C, H, W]` tensor stored NHWC (channels vary fastest).
fn is_channels_last(t: &Tensor) -> bool {
    let (stride, size) = (t.stride(), t.size());
    stride[1] == 1 && stride[3] == size[1]
}

/// Checks that `layout` is the one the tensors are stored in.
fn assert_layout(layout: TchLayout, tensors: &[(&str, &Tensor)]) {
    for (name, t) in tensors {
        assert_eq!(
            is_channels_last(t),
            layout == TchLayout::ChannelsLast,
            "{layout:?}: {name} has strides {:?}",
            t.stride()
        );
    }
}

#[test]
fn one_seed_gives_the_same_initial_weights_and_outputs() {
    for layout in LAYOUTS {
        eprintln!("{layout:?}:");
        same_initial_weights_and_outputs(layout);
    }
}

fn same_initial_weights_and_outputs(layout: TchLayout) {
    tch::set_num_threads(2);
    let candle = CandleBackend::new(SIZE, 7).unwrap();
    let mut tch = TchBackend::with_layout(SIZE, 7, Device::Cpu, layout).unwrap();
    assert_eq!(candle.export_state().unwrap(), tch.export_state().unwrap());

    let batch = drawn(1, 2);
    let refs: Vec<&Transition> = batch.iter().collect();
    let (cb, tb) = (candle.upload(&refs).unwrap(), tch.upload(&refs).unwrap());
    assert_layout(
        layout,
        &[
            ("the gray frames", &tb.gray),
            ("the depth frames", &tb.depth),
            ("Pnet's C1 weight", tch.pnet.get("c1.weight")),
            ("the target's depth C3 weight", tch.target.get("depth.c3.weight")),
        ],
    );
    let d = max_abs_diff(&flat(&candle.pnet_predict(&cb).unwrap()), &flat(&tch.pnet_predict(&tb).unwrap()));
    eprintln!("Pnet probabilities: largest difference {d:.2e}");
    assert!(d <= 1e-4, "Pnet probabilities differ by {d}");
    let next: Vec<&State> = refs.iter().map(|t| t.target_input().unwrap()).collect();
    for stream in Stream::BOTH {
        let d = max_abs_diff(&candle.target_max_q(stream, &next).unwrap(), &tch.target_max_q(stream, &next).unwrap());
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

/// Two trainers, candle and tch in `layout`, from the same candle-made state,
/// over the replay stream `memory_seed` with minibatch order `config_seed`.
fn twin_trainers(
    layout: TchLayout,
    memory_seed: u64,
    config_seed: u64,
) -> (Trainer<CandleBackend>, Trainer<TchBackend>, InMemoryReplay) {
    tch::set_num_threads(2);
    // Both start from a candle backend's state: the tch one imports it (cross-loading).
    let candle = CandleBackend::new(SIZE, 3).unwrap();
    let mut tch = TchBackend::with_layout(SIZE, 99, Device::Cpu, layout).unwrap();
    tch.import_state(&candle.export_state().unwrap(), "candle state").unwrap();
    let c1 = tch.qnet.names.iter().position(|n| n == "gray.c1.weight").unwrap();
    assert_layout(
        layout,
        &[("imported gray C1 weight", tch.qnet.get("gray.c1.weight")), ("its imported accumulator", &tch.g2[c1])],
    );
    let memory = InMemoryReplay::from_steps(steps(60, memory_seed)).unwrap();
    let config = TrainConfig {
        frame_size: SIZE,
        replays_per_episode: 1,
        minibuffer_size: 50,
        minibatch_size: 25,
        pnet_lr: 0.05,
        // The tolerances above were measured with the mean; the summed loss
        // is the same gradient scaled (checked on both backends below).
        pnet_loss: crate::PnetLoss::Mean,
        seed: config_seed,
        ..TrainConfig::default()
    };
    (Trainer::new(candle, config.clone()).unwrap(), Trainer::new(tch, config).unwrap(), memory)
}

/// One learning phase of both; asserts what no rounding may change (the same
/// transitions in the same order, the same rewards, the same Pnet loss).
fn phase_of_both(tc: &mut Trainer<CandleBackend>, tt: &mut Trainer<TchBackend>, memory: &InMemoryReplay, what: &str) {
    let (sc, st) = (tc.learning_phase(memory).unwrap(), tt.learning_phase(memory).unwrap());
    assert_eq!(sc.action_counts, st.action_counts, "{what}");
    assert_eq!(sc.reward_histogram, st.reward_histogram, "{what}");
    assert!((sc.pnet_loss.unwrap() - st.pnet_loss.unwrap()).abs() <= 1e-5, "{what}: Pnet loss");
}

#[test]
fn a_learning_phase_from_the_same_weights_gives_the_same_weights() {
    for layout in LAYOUTS {
        // Replay stream 8 with minibatch order 11: no rounding flip in either layout
        // (`rounding_flips_are_rare_and_bounded` shows streams with one).
        let (mut tc, mut tt, memory) = twin_trainers(layout, 8, 11);
        // Two phases: the second starts from non-zero accumulators.
        for episode in 1..=2 {
            let what = format!("{layout:?}, after episode {episode}");
            phase_of_both(&mut tc, &mut tt, &memory, &what);
            check_states(&tc.backend().export_state().unwrap(), &tt.backend().export_state().unwrap(), &what);
        }
        // And back: the tch state loads into a candle backend unchanged.
        let mut candle = CandleBackend::new(SIZE, 0).unwrap();
        let from_tch = tt.backend().export_state().unwrap();
        candle.import_state(&from_tch, "tch state").unwrap();
        assert_eq!(candle.export_state().unwrap(), from_tch);
    }
}

/// Over several replay streams and minibatch orders, in both layouts: every
/// phase replays the same transitions with the same rewards and Pnet loss;
/// every weight stays within 1e-3 of candle's and every accumulator within
/// 0.2 of its scale (a flip changes one sample's share of a step, where a
/// wrong gradient changes every step); and not every stream is past the 1e-4
/// bars, as a systematic error would put them all. Prints the largest differences.
/// Measured here (12 streams x 2 phases, `HRI_PARITY_SWEEP=full`): NCHW had 2 of
/// 12 streams past 1e-4 on an accumulator (worst 1.1e-3 of its scale), channels-last 5
/// (worst 9.7e-2, weights 3.6e-4); one of them was checked to be a max-pool
/// argmax that differs between the two tch layouts.
#[test]
fn rounding_flips_are_rare_and_bounded() {
    let full = std::env::var("HRI_PARITY_SWEEP").is_ok_and(|v| v == "full");
    let last_memory_seed = if full { 10 } else { 6 };
    let streams: Vec<(u64, u64)> = (5..=last_memory_seed).flat_map(|m| [(m, 11), (m, 12)]).collect();
    for layout in LAYOUTS {
        let mut beyond = 0;
        for &(memory_seed, config_seed) in &streams {
            let (mut tc, mut tt, memory) = twin_trainers(layout, memory_seed, config_seed);
            let mut worst_optimiser = 0.0f32;
            for episode in 1..=2 {
                let what = format!("{layout:?}, stream {memory_seed}/{config_seed}, episode {episode}");
                phase_of_both(&mut tc, &mut tt, &memory, &what);
                let (a, b) = (tc.backend().export_state().unwrap(), tt.backend().export_state().unwrap());
                let (dw, wname) = compare(&a.qnet, &b.qnet, false);
                let (dp, pname) = compare(&a.pnet, &b.pnet, false);
                let (dg, gname) = compare(&a.optimiser, &b.optimiser, true);
                eprintln!(
                    "{what}: qnet {dw:.2e} ({wname}), pnet {dp:.2e} ({pname}), optimiser {dg:.2e} of scale ({gname})"
                );
                assert!(dw <= 1e-3 && dp <= 1e-3, "{what}: weights differ by {dw} ({wname}) / {dp} ({pname})");
                assert!(dg <= 0.2, "{what}: accumulator {gname} differs by {dg} of its scale");
                worst_optimiser = worst_optimiser.max(dg);
            }
            beyond += usize::from(worst_optimiser > 1e-4);
        }
        eprintln!("{layout:?}: {beyond} of {} streams past 1e-4 on an accumulator", streams.len());
        assert!(beyond < streams.len(), "{layout:?}: all {beyond} streams past the bars");
    }
}

/// A Pnet tape replayed on libtorch ends bit for bit where training Pnet
/// again would (the candle test is beside the trainer): libtorch's CPU steps
/// are deterministic at a fixed thread count, which the report relies on when
/// models share one Pnet.
#[test]
fn replaying_a_pnet_tape_is_exact_on_libtorch_too() {
    tch::set_num_threads(2);
    for layout in LAYOUTS {
        crate::trainer::check_replaying_equals_own_training(|| {
            TchBackend::with_layout(SIZE, 5, Device::Cpu, layout).unwrap()
        });
    }
}

/// The episode's target values, computed once per transition in batches
/// composed otherwise than the minibatches, are the plain loop's
/// per-minibatch values on libtorch too.
#[test]
fn cached_target_values_equal_the_plain_loops_on_libtorch_too() {
    tch::set_num_threads(2);
    for layout in LAYOUTS {
        let backend = TchBackend::with_layout(SIZE, 3, Device::Cpu, layout).unwrap();
        crate::target_cache::check_cached_targets_equal_the_plain_loop(&backend, SIZE);
    }
}

#[test]
fn the_summed_pnet_loss_steps_25_times_the_mean_on_libtorch_too() {
    tch::set_num_threads(2);
    for layout in LAYOUTS {
        crate::backend::check_summed_pnet_loss_is_25_times_the_mean(
            || TchBackend::with_layout(SIZE, 4, Device::Cpu, layout).unwrap(),
            SIZE,
        );
    }
}

/// The frame ceiling's optimiser: three Adam steps of Pnet from the same
/// weights and minibatch give the same weights in both backends, within the
/// 1e-4 bar (measured: within 1.7e-6 in either layout), and the same losses.
#[test]
fn adam_steps_of_pnet_agree() {
    tch::set_num_threads(2);
    let adam = crate::config::AdamConfig::default();
    for layout in LAYOUTS {
        let mut candle = CandleBackend::new(SIZE, 7).unwrap();
        let mut tch = TchBackend::with_layout(SIZE, 7, Device::Cpu, layout).unwrap();
        let memory = InMemoryReplay::from_steps(steps(12, 1)).unwrap();
        let batch: Vec<Transition> = memory.sample_minibuffer(10, &mut ChaCha8Rng::seed_from_u64(2)).unwrap();
        let refs: Vec<&Transition> = batch.iter().collect();
        let (cb, tb) = (candle.upload(&refs).unwrap(), tch.upload(&refs).unwrap());
        for step in 0..3 {
            let (lc, lt) = (candle.pnet_adam_step(&cb, &adam).unwrap(), tch.pnet_adam_step(&tb, &adam).unwrap());
            assert!((lc - lt).abs() < 1e-4, "{layout:?} step {step}: loss {lc} vs {lt}");
        }
        let (a, b) = (candle.export_state().unwrap().pnet, tch.export_state().unwrap().pnet);
        let (worst, name) = compare(&a, &b, false);
        eprintln!("{layout:?}: weights within {worst:e} (worst {name})");
        assert!(worst < 1e-4, "{layout:?}: {name} differs by {worst}");
        // And the steps moved the weights at all.
        let fresh = CandleBackend::new(SIZE, 7).unwrap().export_state().unwrap().pnet;
        assert!(compare(&fresh, &a, false).0 > 1e-4, "Adam moved no weight");
    }
}

/// The upload writes each frame byte once, as f32 in the layout's order;
/// libtorch's own conversion (u8 tensor, cast, scale by 1/255) must give the
/// same values bit for bit, in the layout the nets are stored in.
#[test]
fn frames_written_in_one_pass_equal_libtorchs_own_conversion_bit_for_bit() {
    tch::set_num_threads(2);
    let batch = drawn(5, 6);
    let refs: Vec<&Transition> = batch.iter().collect();
    for layout in LAYOUTS {
        let tch = TchBackend::with_layout(SIZE, 7, Device::Cpu, layout).unwrap();
        let tb = tch.upload(&refs).unwrap();
        for (name, got, depth) in [("gray", &tb.gray, false), ("depth", &tb.depth, true)] {
            let bytes: Vec<u8> = refs
                .iter()
                .flat_map(|t| if depth { t.state.depth.iter() } else { t.state.gray.iter() }.copied())
                .collect();
            let want = Tensor::from_slice(&bytes)
                .reshape([refs.len() as i64, hri_common::FRAMES_PER_STATE as i64, SIZE as i64, SIZE as i64])
                .to_kind(tch::Kind::Float)
                * (1.0f32 / 255.0) as f64;
            assert_eq!(got.size(), want.size(), "{layout:?} {name}");
            assert!(got.equal(&want), "{layout:?}: the {name} frames differ from libtorch's conversion");
            assert_layout(layout, &[(name, got)]);
        }
    }
}

/// `HRI_TCH_BF16=1`'s backend: the same nets computed in bfloat16. Its outputs
/// must stay near f32's (bfloat16 keeps 8 mantissa bits) without being equal
/// to them, and a step must leave the weights and optimiser state in f32.
#[test]
fn bf16_computes_in_bfloat16_near_f32_and_keeps_f32_weights() {
    use super::TchPrecision;
    tch::set_num_threads(2);
    let batch = drawn(8, 9);
    let refs: Vec<&Transition> = batch.iter().collect();
    let cfg = crate::RmsPropConfig::default();
    let targets = vec![0.5f32; refs.len()];
    for layout in LAYOUTS {
        let mut f32s = TchBackend::with_options(SIZE, 7, Device::Cpu, layout, TchPrecision::F32).unwrap();
        let mut bf16 = TchBackend::with_options(SIZE, 7, Device::Cpu, layout, TchPrecision::Bf16).unwrap();
        assert!(bf16.name().ends_with("-bf16") && !f32s.name().ends_with("-bf16"), "{}", bf16.name());
        let (fb, bb) = (f32s.upload(&refs).unwrap(), bf16.upload(&refs).unwrap());
        let p = max_abs_diff(&flat(&f32s.pnet_predict(&fb).unwrap()), &flat(&bf16.pnet_predict(&bb).unwrap()));
        let qf = f32s.qnet_step(Stream::Gray, &fb, &targets, 1.0, &cfg).unwrap();
        let qb = bf16.qnet_step(Stream::Gray, &bb, &targets, 1.0, &cfg).unwrap();
        let scale = flat(&qf).iter().fold(0f32, |m, v| m.max(v.abs()));
        let q = max_abs_diff(&flat(&qf), &flat(&qb));
        eprintln!("{layout:?}: Pnet probabilities differ by {p:.2e}, q-values by {q:.2e} of {scale:.2e}");
        assert!(p > 0.0 && q > 0.0, "{layout:?}: bf16 gave f32's exact outputs; is it computing in bf16?");
        assert!(p <= 2e-3, "{layout:?}: bf16 Pnet probabilities differ from f32's by {p}");
        assert!(q <= 2e-2 * scale, "{layout:?}: bf16 q-values differ from f32's by {q} of {scale}");
        for (name, t) in bf16.qnet.names.iter().zip(&bf16.qnet.tensors) {
            assert_eq!(t.kind(), tch::Kind::Float, "{name}");
            if name.starts_with("gray.") {
                assert_eq!(t.grad().kind(), tch::Kind::Float, "{name}'s gradient");
            }
        }
        assert!(bf16.g2.iter().all(|g| g.kind() == tch::Kind::Float));
        let (sf, sb) = (f32s.export_state().unwrap(), bf16.export_state().unwrap());
        let (d, at) = compare(&sf.qnet, &sb.qnet, false);
        eprintln!("{layout:?}: Qnet after one step differs by {d:.2e} ({at})");
        // Measured at 100x100 in both layouts: 6.3e-5 (Pnet 1.1e-4, q-values
        // 0.4% of their largest); RMSprop's first step moves a weight 1.2e-3.
        assert!(d > 0.0 && d <= 5e-4, "{layout:?}: Qnet after a bf16 step differs from f32's by {d} ({at})");
    }
}
