// pooled over 4 seeds: each place's oracle targets
use hri_sim::oracle::targets::{check, neutral_oracle_f1};
use hri_sim::oracle::{analyse, fork_scene, objectives_to_print, OracleSettings};
use hri_sim::place::drawn::{drawn_places, DRAWN_PLACES_SEED};
use hri_sim::place::SceneConfig;
fn main() {
    let n: usize = std::env::args().nth(1).map_or(8, |s| s.parse().unwrap());
    let mut places = drawn_places(n, DRAWN_PLACES_SEED);
    for extra in std::env::args().skip(2) { places.push(SceneConfig::load(&extra).unwrap()); }
    if std::env::var("PRESETS").is_ok() { for (p, _) in hri_sim::place::PRESETS { places.push(SceneConfig::preset(p).unwrap()); } }
    for c in &places {
        let mut states = Vec::new();
        for seed in [1u64, 2, 3, 4] { states.extend(fork_scene(c, &OracleSettings { seed: 1000 + seed, ..OracleSettings::default() })); }
        let o = analyse(&c.name, &states, 64, &objectives_to_print());
        let missed: Vec<String> = check(&o).into_iter().filter(|t| !t.met).map(|t| format!("{} {:.3}", t.figure, t.value)).collect();
        println!("{:12} best {:.3} (ec {:.3} sm {:.3}) F1 {:.3} hsratio {:.3} {}", c.name, o.predictability.best.all, o.predictability.best.events[1], o.predictability.best.events[2],
            neutral_oracle_f1(&o).unwrap_or(0.0), o.random_handshake_ratio, if missed.is_empty() {"ok".to_string()} else {format!("MISSED {missed:?}")});
    }
}
