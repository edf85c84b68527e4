//! Training throughput and actor inference latency at the paper's settings.
//!
//! ```text
//! cargo bench -p hri-learner --bench training_step -- [--frame-size 198] [--minibatches 40] [--inference-runs 200] [--backend candle|tch] [--device cpu|cuda]
//! cargo bench -p hri-learner --features tch --bench training_step -- --backend tch   # libtorch (docs/guide.md: "The libtorch backend")
//! cargo bench -p hri-learner --bench training_step -- --episode [--replays 10] [--memory N] [--plain-targets]
//! ```
//!
//! Prints: transitions per second through the full learning-phase step
//! (Pnet SGD step + Pnet rewards + target max-Q and RMSprop step for both Qnet
//! streams, minibatch 25), where the phase's time went part by part, the
//! fused-Qnet greedy action's latency at batch 1 (median and p99), and the
//! process's peak resident memory. The PyTorch script
//! `learner/benches/pytorch_step.py` does the same step for the ratio.
//!
//! `--episode` runs a learning phase as the paper schedules it: `--replays`
//! minibuffers (10) of 2,000 drawn from a memory of `--memory` transitions, by
//! default as many as the paper report's 13,938 steps are for 10 minibuffers
//! (20,000 draws: each transition drawn 1.43 times), scaled with the replays.
//! The memory's states share `--distinct-states` (1,000) random frames, so it
//! fits in memory; what a forward pass costs does not depend on the pixels.
//! `--plain-targets` evaluates the target nets on every minibatch's next
//! states, as the plain loop (and the PyTorch twin) does.

use hri_common::model::greedy::{greedy_action, GreedyMode};
use hri_common::{Action, Events, State, Step};
use hri_learner::backend::{AnyBackend, BackendChoice, LearnerBackend};
use hri_learner::replay_memory::{InMemoryReplay, ReplayMemory, StepKey, Transition};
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

/// A replay memory of `len` transitions (one episode, the last terminal) whose
/// states cycle through a few distinct ones: the paper's memory size without
/// its 8.7 GB of frames.
struct SharedFramesMemory {
    states: Vec<std::sync::Arc<State>>,
    actions: Vec<Action>,
    len: usize,
}

impl ReplayMemory for SharedFramesMemory {
    fn sampleable(&self) -> usize {
        self.len
    }

    fn sample_minibuffer(&self, n: usize, rng: &mut dyn rand::RngCore) -> hri_learner::Result<Vec<Transition>> {
        let mut picked = rand::seq::index::sample(rng, self.len, n.min(self.len)).into_vec();
        picked.sort_unstable();
        let k = self.states.len();
        Ok(picked
            .into_iter()
            .map(|i| Transition {
                key: StepKey { stream: 0, episode: 0, index: i as u32 },
                state: self.states[i % k].clone(),
                action: self.actions[i % self.actions.len()],
                events: Events { handshake: i % 7 == 0, eye_contact: i % 2 == 0, smile: i % 3 == 0 },
                terminal: i + 1 == self.len,
                next_state: (i + 1 < self.len).then(|| self.states[(i + 1) % k].clone()),
            })
            .collect())
    }
}

fn random_state(size: usize, rng: &mut impl Rng) -> State {
    let mut s = State::blank(size);
    rng.fill(s.gray.as_mut_slice());
    rng.fill(s.depth.as_mut_slice());
    s
}

fn main() {
    // As every binary of the fleet does (hri_common::telemetry::run_binary).
    hri_common::model::threads::one_elementwise_thread();
    let frame_size = arg("--frame-size", 198);
    let minibatches = arg("--minibatches", 40);
    let runs = arg("--inference-runs", 200);
    let batch = 25;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);

    let episode_mode = std::env::args().any(|a| a == "--episode");
    let plain_targets = std::env::args().any(|a| a == "--plain-targets");
    let (memory, config) = bench_memory(frame_size, batch, minibatches, episode_mode, &mut rng);
    let memory = memory.as_ref();
    let choice = BackendChoice {
        kind: arg_str("--backend", "candle").parse().unwrap_or_else(|e| panic!("{e}")),
        device: arg_str("--device", "cpu"),
    };
    let backend = AnyBackend::new(&choice, frame_size, 0).unwrap_or_else(|e| panic!("{e}"));
    let mut trainer = Trainer::new(backend, config.clone()).unwrap();
    trainer.use_plain_targets(plain_targets);
    // Warm-up: one short episode (allocations, thread pool, page faults).
    let warm = TrainConfig { replays_per_episode: 1, minibuffer_size: batch * 2, ..config.clone() };
    let mut warm_trainer = Trainer::new(AnyBackend::new(&choice, frame_size, 0).unwrap(), warm).unwrap();
    warm_trainer.learning_phase(memory).unwrap();
    drop(warm_trainer);

    let started = Instant::now();
    let stats = trainer.learning_phase(memory).unwrap();
    let secs = started.elapsed().as_secs_f64();
    let tps = stats.transitions as f64 / secs;

    let lat = inference_latencies(&trainer, frame_size, runs, &mut rng);
    let pct = |p: f64| lat[((lat.len() as f64 - 1.0) * p).round() as usize];

    let name = trainer.backend().name();
    let detail = if name == "candle-cpu" { " (im2col + gemm)" } else { "" };
    println!("backend            {name}{detail}, threads {}", rayon::current_num_threads());
    println!(
        "gemm kernels       {} (what gemm's runtime dispatch picks for candle)",
        hri_common::model::conv::gemm_kernels()
    );
    println!("own kernels        {} (im2col, C1's split, pooling)", hri_common::model::simd::kernel_width());
    println!(
        "targets            {}",
        if plain_targets { "plain: every minibatch's next states" } else { "once per transition and phase" }
    );
    println!("frame size         {frame_size}");
    println!("minibatch          {batch}, {} minibatches", stats.minibatches);
    println!("training           {:.1} transitions/s ({} transitions in {:.2} s)", tps, stats.transitions, secs);
    print!("{}", trainer.last_profile().table());
    println!("inference (fused)  p50 {:.2} ms, p99 {:.2} ms over {runs} runs", pct(0.5), pct(0.99));
    println!("peak RSS           {:.0} MiB", peak_rss_mib());
}

/// The replay memory and settings of one run: random steps for `minibatches`
/// fresh minibatches, or (`--episode`) a paper-sized episode over shared frames.
fn bench_memory(
    frame_size: usize,
    batch: usize,
    minibatches: usize,
    episode_mode: bool,
    rng: &mut rand_chacha::ChaCha8Rng,
) -> (Box<dyn ReplayMemory>, TrainConfig) {
    // Enough distinct steps that every minibatch has fresh states and successors.
    let n_steps = if episode_mode { 0 } else { batch * minibatches + 1 };
    let steps: Vec<Step> = (0..n_steps)
        .map(|i| Step {
            episode: 0,
            index: i as u32,
            state: random_state(frame_size, rng),
            action: Action::from_index(rng.random_range(0..4)).unwrap(),
            events: Events { handshake: rng.random(), eye_contact: rng.random(), smile: rng.random() },
            terminal: i + 1 == n_steps,
            label: None,
        })
        .collect();
    if episode_mode {
        let replays = arg("--replays", 10);
        let minibuffer = arg("--minibuffer", 2000);
        // The paper report's training data: 13,938 steps for 10 minibuffers of 2,000.
        let default_memory = (replays * minibuffer) as f64 * 13_938.0 / 20_000.0;
        let len = arg("--memory", default_memory.round() as usize);
        let distinct = arg("--distinct-states", 1000).min(len);
        let states = (0..distinct).map(|_| std::sync::Arc::new(random_state(frame_size, rng))).collect();
        let actions = (0..997).map(|_| Action::from_index(rng.random_range(0..4)).unwrap()).collect();
        let config = TrainConfig {
            frame_size,
            replays_per_episode: replays,
            minibuffer_size: minibuffer,
            minibatch_size: batch,
            ..TrainConfig::default()
        };
        println!("episode            {replays} minibuffers of {minibuffer} from {len} transitions ({distinct} distinct states)");
        (Box::new(SharedFramesMemory { states, actions, len }), config)
    } else {
        let config = TrainConfig {
            frame_size,
            replays_per_episode: 1,
            minibuffer_size: batch * minibatches,
            minibatch_size: batch,
            ..TrainConfig::default()
        };
        (Box::new(InMemoryReplay::from_steps(steps).unwrap()), config)
    }
}

/// The actor's step, timed: both streams on one state, fused greedy action;
/// `runs` latencies in ms after 10 warm-up runs, sorted.
fn inference_latencies(
    trainer: &Trainer<AnyBackend>,
    frame_size: usize,
    runs: usize,
    rng: &mut rand_chacha::ChaCha8Rng,
) -> Vec<f64> {
    let mut q_of: Box<QOf<'_>> = match trainer.backend() {
        AnyBackend::Candle(c) => {
            let qnet = c.qnet().clone();
            // The actor's own call (hri-actor's policy makes the same one).
            Box::new(move |state| qnet.q_values_of(state).unwrap())
        }
        #[cfg(feature = "tch")]
        AnyBackend::Tch(t) => Box::new(move |state| t.q_values_of(state).unwrap()),
    };
    let state = random_state(frame_size, rng);
    let mut lat = Vec::with_capacity(runs);
    for i in 0..runs + 10 {
        let t = Instant::now();
        let (qg, qd) = q_of(&state);
        let _a = greedy_action(GreedyMode::Fused, qg, qd, rng);
        if i >= 10 {
            lat.push(t.elapsed().as_secs_f64() * 1000.0);
        }
    }
    lat.sort_by(f64::total_cmp);
    lat
}
