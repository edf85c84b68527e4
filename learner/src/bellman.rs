//! Bellman targets of Algorithm 1, line 21.

/// `B_k = r_k` if step k+1 is terminal, else `r_k + γ max_a Q_target(s_{k+1}, a)`.
pub fn bellman_targets(rewards: &[f32], terminal: &[bool], next_max_q: &[f32], gamma: f32) -> Vec<f32> {
    assert!(rewards.len() == terminal.len() && rewards.len() == next_max_q.len(), "batch lengths differ");
    rewards.iter().zip(terminal).zip(next_max_q).map(|((&r, &t), &q)| if t { r } else { r + gamma * q }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_terminals_adds_discounted_next_value() {
        let b = bellman_targets(&[1.0, -0.1, 0.0], &[false; 3], &[2.0, 0.5, -1.0], 0.9);
        assert_eq!(b, vec![1.0 + 0.9 * 2.0, -0.1 + 0.9 * 0.5, 0.0 - 0.9]);
    }

    #[test]
    fn terminal_steps_take_the_reward_alone() {
        let b = bellman_targets(&[1.0, -0.1, 0.0], &[true, false, true], &[2.0, 0.5, 7.0], 0.9);
        assert_eq!(b, vec![1.0, -0.1 + 0.45, 0.0]);
    }
}
