use hri_common::Action;
use hri_sim::oracle::forks::StateForks;
use hri_sim::oracle::objectives::best_action;
use hri_sim::oracle::{objectives_to_print, RandomRun};
use hri_sim::place::drawn::{drawn_place_seed, drawn_places, DRAWN_PLACES_SEED};
use hri_sim::place::evaluator::{busy_with, counts_for_label, looking, person_label};
use hri_sim::place::person::Placed;
fn main() {
    let k: usize = std::env::args().nth(1).unwrap().parse().unwrap();
    let want: Action = match std::env::args().nth(2).as_deref() {
        Some("HS") => Action::Handshake,
        _ => Action::WaveHand,
    };
    let c = drawn_places(k + 1, DRAWN_PLACES_SEED).pop().unwrap();
    let (_, neutral) = objectives_to_print().into_iter().find(|(n, _)| n == "neutral, one-decimal").unwrap();
    let seed = drawn_place_seed(k);
    let mut run = RandomRun::new(&c, seed, 560);
    let mut i = 0u64;
    let mut tally = std::collections::BTreeMap::<String, usize>::new();
    while let Some(a) = run.next_action() {
        let sim = run.sim();
        let label = sim.label();
        if label == want {
            let f = StateForks::measure(sim.world(), Some(label), a, Default::default(), 64, seed ^ i);
            let (best, rewards) = best_action(&neutral, &f);
            let frames = sim.frames();
            let last = frames.last().unwrap();
            let people: Vec<String> = last
                .people
                .iter()
                .filter(|p| counts_for_label(last, p))
                .map(|p| {
                    let lk = looking(frames, p.id);
                    format!(
                        "{}{:.1}m{}",
                        person_label(last, p, lk).short_name(),
                        p.distance(),
                        if busy_with(p, lk).is_some() { "b" } else { "" }
                    )
                })
                .collect();
            let key = format!("best {}", best.short_name());
            *tally.entry(key.clone()).or_default() += 1;
            if best != label {
                let pw = f.of(Action::Wait).event_probabilities();
                let pl = f.of(label).event_probabilities();
                println!(
                    "{key} rewards {:?} after W {:?} after label {:?} people {:?}",
                    rewards.map(|r| (r * 1000.0).round() / 1000.0),
                    pw,
                    pl,
                    people
                );
            }
        }
        run.step(a);
        i += 1;
    }
    println!("{tally:?}");
}
