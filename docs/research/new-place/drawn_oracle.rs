use hri_sim::oracle::targets::{check, neutral_oracle_f1};
use hri_sim::oracle::{objectives_to_print, scene_oracle, OracleSettings};
use hri_sim::place::drawn::{drawn_place_seed, drawn_places, DRAWN_PLACES_SEED};
use hri_sim::place::SceneConfig;
fn main() {
    let n: usize = std::env::args().nth(1).map_or(8, |s| s.parse().unwrap());
    let mut places = drawn_places(n, DRAWN_PLACES_SEED);
    for extra in std::env::args().skip(2) {
        places.push(SceneConfig::load(&extra).unwrap());
    }
    let mut ratios = Vec::new();
    for (k, c) in places.iter().enumerate() {
        let o = scene_oracle(
            c,
            &OracleSettings { seed: drawn_place_seed(k), ..OracleSettings::default() },
            &objectives_to_print(),
        );
        let missed: Vec<String> =
            check(&o).into_iter().filter(|t| !t.met).map(|t| format!("{} {:.3}", t.figure, t.value)).collect();
        ratios.push(o.random_handshake_ratio);
        println!("{:8} ppm {:4.1} max {:2} pass/appr/ling {:.2}/{:.2}/{:.2} phone {:.2} eng {:.2}: best {:.3} (hs {:.3} ec {:.3} sm {:.3}) F1 {:.3} hsratio {:.3} {}",
            c.name, c.arrivals.parties_per_minute, c.arrivals.max_people, c.people.pass_weight, c.people.approach_weight, c.people.linger_weight, c.people.phone_share, c.people.engagement_mean,
            o.predictability.best.all, o.predictability.best.events[0], o.predictability.best.events[1], o.predictability.best.events[2],
            neutral_oracle_f1(&o).unwrap_or(0.0), o.random_handshake_ratio, if missed.is_empty() {"ok".to_string()} else {format!("MISSED {missed:?}")});
        if std::env::var("CONF").is_ok() {
            let q = o.policies.iter().find(|q| q.name == "neutral, one-decimal").unwrap();
            println!(
                "   conf {:?}  labels W/LTH/H/HS {:?}",
                q.confusion.counts,
                [0, 1, 2, 3].map(|i| o.labels.iter().filter(|l| l.index() == i).count())
            );
        }
    }
    println!("mean handshake ratio {:.3}", ratios.iter().sum::<f64>() / ratios.len() as f64);
}
