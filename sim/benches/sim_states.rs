//! States per second of the simulated place, one thread: the whole step
//! (people, response model, events, evaluator label and the 16 frames of the
//! next state) and the rendering alone, per preset, at 198x198 and 100x100.
//!
//! `cargo bench -p hri-sim --bench sim_states [-- STEPS]`; the target is
//! at least 200 states per second at 198x198 (docs/design.md §8).

use hri_common::Action;
use hri_sim::env::Environment;
use hri_sim::place::render::Renderer;
use hri_sim::place::{SceneConfig, SimEnvironment, PRESETS};
use rand::{Rng, SeedableRng};
use std::time::Instant;

fn main() {
    let steps: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(2000);
    println!("{steps} random-policy steps per preset, one thread");
    println!("| preset | frame | states/s (whole step) | states/s (rendering only) | people in the area (mean) |");
    println!("| --- | --- | --- | --- | --- |");
    for n in [198, 100] {
        for (name, _) in PRESETS {
            let mut env = SimEnvironment::new(SceneConfig::preset(name).unwrap(), n, 1);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
            env.reset().unwrap();
            let (mut people, mut views, start) = (0usize, Vec::with_capacity(steps), Instant::now());
            for _ in 0..steps {
                people += env.world().people.len();
                let out = env.step(Action::from_index(rng.random_range(0..4)).unwrap()).unwrap();
                if out.next.is_none() {
                    env.reset().unwrap();
                }
                views.push(env.last_frames().to_vec());
            }
            let whole = steps as f64 / start.elapsed().as_secs_f64();
            // Rendering alone: the same states' frames drawn again.
            let mut renderer = Renderer::new(&SceneConfig::preset(name).unwrap(), n, 1);
            let (mut gray, mut depth) = (vec![0u8; n * n], vec![0u8; n * n]);
            let start = Instant::now();
            for state in &views {
                for frame in state {
                    renderer.render_frame(frame, &mut gray, &mut depth);
                }
            }
            let render = steps as f64 / start.elapsed().as_secs_f64();
            std::hint::black_box((&gray, &depth));
            println!("| {name} | {n}x{n} | {whole:.0} | {render:.0} | {:.1} |", people as f64 / steps as f64);
        }
    }
}
