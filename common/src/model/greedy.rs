//! The greedy action: of the fused streams (the policy), or of one stream alone
//! (the paper evaluates each stream too, Table 2).
//!
//! Fusion (paper 3.1): each stream's q-vector is normalised, the two are
//! averaged, and the argmax is taken. MDQN divides each vector by its sum, which
//! flips the ranking when the sum is negative and explodes near zero; we divide
//! by the sum of absolute values instead, which keeps each stream's ranking and
//! scale-free weight. A zero vector stays zero. Ties are broken at random so that
//! an untrained net with equal q-values does not always pick Wait.

use crate::{Action, NUM_ACTIONS};
use rand::Rng;

/// Which q-values decide the greedy action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GreedyMode {
    /// Both streams, normalised and averaged (G-D in the paper's tables).
    Fused,
    GrayOnly,
    DepthOnly,
}

impl GreedyMode {
    pub const ALL: [GreedyMode; 3] = [GreedyMode::Fused, GreedyMode::GrayOnly, GreedyMode::DepthOnly];

    pub fn label(self) -> &'static str {
        match self {
            GreedyMode::Fused => "G-D",
            GreedyMode::GrayOnly => "G",
            GreedyMode::DepthOnly => "D",
        }
    }
}

/// `q / sum(|q|)`, or zeros when all of `q` is zero.
pub fn normalise(q: [f32; NUM_ACTIONS]) -> [f32; NUM_ACTIONS] {
    let s: f32 = q.iter().map(|v| v.abs()).sum();
    if s == 0.0 {
        return [0.0; NUM_ACTIONS];
    }
    q.map(|v| v / s)
}

/// The average of the two normalised q-vectors.
pub fn fuse(gray: [f32; NUM_ACTIONS], depth: [f32; NUM_ACTIONS]) -> [f32; NUM_ACTIONS] {
    let (g, d) = (normalise(gray), normalise(depth));
    std::array::from_fn(|i| 0.5 * (g[i] + d[i]))
}

/// The index of the largest value; ties broken uniformly at random. NaN counts
/// as lower than anything; when no value is a number, every action ties.
pub fn argmax_random_ties<R: Rng + ?Sized>(q: &[f32; NUM_ACTIONS], rng: &mut R) -> Action {
    let best = q.iter().copied().filter(|v| !v.is_nan()).fold(f32::NEG_INFINITY, f32::max);
    let mut ties: Vec<usize> = (0..NUM_ACTIONS).filter(|&i| q[i] == best).collect();
    if ties.is_empty() {
        ties = (0..NUM_ACTIONS).collect();
    }
    let i = if ties.len() == 1 { ties[0] } else { ties[rng.random_range(0..ties.len())] };
    Action::from_index(i).expect("index below NUM_ACTIONS")
}

/// The greedy action for one state from its two streams' q-values.
pub fn greedy_action<R: Rng + ?Sized>(
    mode: GreedyMode,
    gray: [f32; NUM_ACTIONS],
    depth: [f32; NUM_ACTIONS],
    rng: &mut R,
) -> Action {
    let q = match mode {
        GreedyMode::Fused => fuse(gray, depth),
        GreedyMode::GrayOnly => gray,
        GreedyMode::DepthOnly => depth,
    };
    argmax_random_ties(&q, rng)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn fusion_normalises_by_absolute_sum_then_averages() {
        // gray prefers HS strongly in raw scale; depth prefers W on a tiny scale.
        let gray = [1.0, 2.0, 3.0, 14.0];
        let depth = [0.04, 0.03, 0.02, 0.01];
        let f = fuse(gray, depth);
        assert!((f[3] - 0.5 * (14.0 / 20.0 + 0.1)).abs() < 1e-6);
        assert!((f[0] - 0.5 * (0.05 + 0.4)).abs() < 1e-6);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        assert_eq!(greedy_action(GreedyMode::Fused, gray, depth, &mut rng), Action::Handshake);
        assert_eq!(greedy_action(GreedyMode::DepthOnly, gray, depth, &mut rng), Action::Wait);
        assert_eq!(greedy_action(GreedyMode::GrayOnly, gray, depth, &mut rng), Action::Handshake);
    }

    #[test]
    fn negative_sums_keep_the_ranking() {
        // MDQN's q/sum(q) would flip this ranking (sum -10).
        let q = [-1.0, -2.0, -3.0, -4.0];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        assert_eq!(argmax_random_ties(&normalise(q), &mut rng), Action::Wait);
        assert_eq!(normalise([0.0; 4]), [0.0; 4]);
    }

    #[test]
    fn nan_never_wins_and_never_panics() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        assert_eq!(argmax_random_ties(&[f32::NAN, 0.1, 0.3, f32::NAN], &mut rng), Action::WaveHand);
        let all_nan = [f32::NAN; 4];
        let _ = greedy_action(GreedyMode::Fused, all_nan, [1.0, 0.0, 0.0, 0.0], &mut rng);
        let _ = argmax_random_ties(&all_nan, &mut rng);
    }

    #[test]
    fn ties_are_broken_at_random_among_the_tied_only() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let q = [1.0, 0.0, 1.0, 1.0];
        let mut seen = [0usize; 4];
        for _ in 0..300 {
            seen[argmax_random_ties(&q, &mut rng).index()] += 1;
        }
        assert_eq!(seen[1], 0);
        assert!(seen[0] > 50 && seen[2] > 50 && seen[3] > 50, "{seen:?}");
    }
}
