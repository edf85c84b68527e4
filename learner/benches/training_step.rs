//! Training throughput and actor inference latency at the paper's settings.
//!
//! ```text
//! cargo bench -p hri-learner --bench training_step -- [--frame-size 198] [--minibatches 40] [--inference-runs 200] [--backend candle|tch] [--device cpu|cuda]
//! cargo bench -p hri-learner --features tch --bench training_step -- --backend tch   # libtorch (README: "The libtorch backend")
//! ```
//!
//! Prints: transitions per second through the full learning-phase step
//! (Pnet SGD step + Pnet rewards + target max-Q and RMSprop step for both Qnet
//! streams, minibatch 25), the fused-Qnet greedy action's latency at batch 1
//! (median and p99), and the process's peak resident memory. The PyTorch script
//! `learner/benches/pytorch_step.py` does the same step for the ratio.

use hri_common::model::greedy::{greedy_action, GreedyMode};
use hri_common::model::input::frames_tensor;
use hri_common::model::{Modality, Stream};
use hri_common::{Action, Events, State, Step};
use hri_learner::backend::{AnyBackend, BackendChoice, LearnerBackend};
use hri_learner::replay_memory::InMemoryReplay;
use hri_learner::trainer::Trainer;
use hri_learner::TrainConfig;
use rand::{Rng, SeedableRng};
use std::time::Instant;

fn arg(name: &str, default: usize) -> usize {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(|v| v.parse().unwrap_or_else(|_| panic!("{name} takes a number, got {v:?}")))
        .unwrap_or(default)
}

/// Both streams' q-values of one state, gray then depth.
type QOf<'a> = dyn FnMut(&State) -> ([f32; 4], [f32; 4]) + 'a;

fn arg_str(name: &str, default: &str) -> String {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned().unwrap_or_else(|| default.into())
}

fn peak_rss_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|kb| kb.parse::<f64>().ok())
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

fn random_state(size: usize, rng: &mut impl Rng) -> State {
    let mut s = State::blank(size);
    rng.fill(s.gray.as_mut_slice());
    rng.fill(s.depth.as_mut_slice());
    s
}

fn main() {
    let frame_size = arg("--frame-size", 198);
    let minibatches = arg("--minibatches", 40);
    let runs = arg("--inference-runs", 200);
    let batch = 25;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);

    // Enough distinct steps that every minibatch has fresh states and successors.
    let n_steps = batch * minibatches + 1;
    let steps: Vec<Step> = (0..n_steps)
        .map(|i| Step {
            episode: 0,
            index: i as u32,
            state: random_state(frame_size, &mut rng),
            action: Action::from_index(rng.random_range(0..4)).unwrap(),
            events: Events { handshake: rng.random(), eye_contact: rng.random(), smile: rng.random() },
            terminal: i + 1 == n_steps,
            label: None,
        })
        .collect();
    let memory = InMemoryReplay::from_steps(steps).unwrap();
    let config = TrainConfig {
        frame_size,
        replays_per_episode: 1,
        minibuffer_size: batch * minibatches,
        minibatch_size: batch,
        ..TrainConfig::default()
    };
    let choice = BackendChoice {
        kind: arg_str("--backend", "candle").parse().unwrap_or_else(|e| panic!("{e}")),
        device: arg_str("--device", "cpu"),
    };
    let backend = AnyBackend::new(&choice, frame_size, 0).unwrap_or_else(|e| panic!("{e}"));
    let mut trainer = Trainer::new(backend, config.clone()).unwrap();
    // Warm-up: one short episode (allocations, thread pool, page faults).
    let warm = TrainConfig { minibuffer_size: batch * 2, ..config.clone() };
    let mut warm_trainer = Trainer::new(AnyBackend::new(&choice, frame_size, 0).unwrap(), warm).unwrap();
    warm_trainer.learning_phase(&memory).unwrap();
    drop(warm_trainer);

    let started = Instant::now();
    let stats = trainer.learning_phase(&memory).unwrap();
    let secs = started.elapsed().as_secs_f64();
    let tps = stats.transitions as f64 / secs;

    // The actor's step: both streams on one state, fused greedy action.
    let mut q_of: Box<QOf> = match trainer.backend() {
        AnyBackend::Candle(c) => {
            let qnet = c.qnet().clone();
            Box::new(move |state| {
                let g = frames_tensor(&[state], Modality::Gray).unwrap();
                let d = frames_tensor(&[state], Modality::Depth).unwrap();
                let qg = qnet.q_values(Stream::Gray, &g).unwrap().to_vec2::<f32>().unwrap();
                let qd = qnet.q_values(Stream::Depth, &d).unwrap().to_vec2::<f32>().unwrap();
                let q = |v: &Vec<f32>| [v[0], v[1], v[2], v[3]];
                (q(&qg[0]), q(&qd[0]))
            })
        }
        #[cfg(feature = "tch")]
        AnyBackend::Tch(t) => Box::new(move |state| t.q_values_of(state).unwrap()),
    };
    let state = random_state(frame_size, &mut rng);
    let mut lat = Vec::with_capacity(runs);
    for i in 0..runs + 10 {
        let t = Instant::now();
        let (qg, qd) = q_of(&state);
        let _a = greedy_action(GreedyMode::Fused, qg, qd, &mut rng);
        if i >= 10 {
            lat.push(t.elapsed().as_secs_f64() * 1000.0);
        }
    }
    lat.sort_by(f64::total_cmp);
    let pct = |p: f64| lat[((lat.len() as f64 - 1.0) * p).round() as usize];

    let name = trainer.backend().name();
    let detail = if name == "candle-cpu" { " (im2col + gemm)" } else { "" };
    println!("backend            {name}{detail}, threads {}", rayon::current_num_threads());
    println!("frame size         {frame_size}");
    println!("minibatch          {batch}, {} minibatches", stats.minibatches);
    println!("training           {:.1} transitions/s ({} transitions in {:.2} s)", tps, stats.transitions, secs);
    println!("inference (fused)  p50 {:.2} ms, p99 {:.2} ms over {runs} runs", pct(0.5), pct(0.99));
    println!("peak RSS           {:.0} MiB", peak_rss_mib());
}
