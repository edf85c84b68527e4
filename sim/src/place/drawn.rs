//! Places drawn at random, with crowds inside the presets' ranges: the
//! response model is one for every place, so a new place must meet the same
//! calibration targets as the presets (`oracle::targets`), and a label
//! probe must read it as it reads them.

use super::scene_config::{SceneConfig, PRESETS};
use rand::{Rng, SeedableRng};

/// The seed of the places the calibration test and the probe draw.
pub const DRAWN_PLACES_SEED: u64 = 18;

/// The seed of drawn place `k`'s random-policy run (its world and its
/// policy): the calibration test's oracle and the label probe read the same states.
pub fn drawn_place_seed(k: usize) -> u64 {
    7 + k as u64
}

/// `n` places, each a preset (in turn) whose crowd is drawn anew, every
/// figure uniformly between the smallest and the largest the presets use;
/// named `drawn-0`, `drawn-1`, ...
pub fn drawn_places(n: usize, seed: u64) -> Vec<SceneConfig> {
    let presets: Vec<SceneConfig> =
        PRESETS.iter().map(|(name, _)| SceneConfig::preset(name).expect("a preset parses")).collect();
    let range = |f: &dyn Fn(&SceneConfig) -> f32| {
        let v: Vec<f32> = presets.iter().map(f).collect();
        (v.iter().cloned().fold(f32::MAX, f32::min), v.iter().cloned().fold(f32::MIN, f32::max))
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|k| {
            let mut c = presets[k % presets.len()].clone();
            c.name = format!("drawn-{k}");
            let mut draw = |f: &dyn Fn(&SceneConfig) -> f32| {
                let (lo, hi) = range(f);
                if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                }
            };
            c.arrivals.parties_per_minute = draw(&|s| s.arrivals.parties_per_minute);
            c.arrivals.max_people = draw(&|s| s.arrivals.max_people as f32).round() as usize;
            for i in 0..4 {
                c.arrivals.party_size_weights[i] = draw(&move |s| s.arrivals.party_size_weights[i]);
            }
            c.people.pass_weight = draw(&|s| s.people.pass_weight);
            c.people.approach_weight = draw(&|s| s.people.approach_weight);
            c.people.linger_weight = draw(&|s| s.people.linger_weight);
            c.people.phone_share = draw(&|s| s.people.phone_share);
            c.people.camera_share = draw(&|s| s.people.camera_share);
            c.people.engagement_mean = draw(&|s| s.people.engagement_mean);
            c.people.engagement_spread = draw(&|s| s.people.engagement_spread);
            c.validate("a drawn place").expect("a place drawn inside the presets' ranges is valid");
            c
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drawn_places_stay_inside_the_presets_ranges_and_repeat_with_their_seed() {
        let places = drawn_places(4, DRAWN_PLACES_SEED);
        assert_eq!(places, drawn_places(4, DRAWN_PLACES_SEED));
        assert_ne!(places, drawn_places(4, DRAWN_PLACES_SEED + 1));
        let presets: Vec<SceneConfig> = PRESETS.iter().map(|(n, _)| SceneConfig::preset(n).unwrap()).collect();
        let rates: Vec<f32> = presets.iter().map(|p| p.arrivals.parties_per_minute).collect();
        let (lo, hi) = (rates.iter().cloned().fold(f32::MAX, f32::min), rates.iter().cloned().fold(f32::MIN, f32::max));
        for (k, p) in places.iter().enumerate() {
            assert_eq!(p.name, format!("drawn-{k}"));
            assert!((lo..=hi).contains(&p.arrivals.parties_per_minute), "{}", p.arrivals.parties_per_minute);
        }
    }
}
