//! The exploration schedule (paper 4.6): epsilon decays linearly from 1 to
//! 0.1 over 28,000 interaction steps, counted per robot or over the fleet.

/// Whose steps the schedule counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EpsilonScope {
    /// This robot's own steps.
    Robot,
    /// The fleet's: the steps the replay service held at the newest weights,
    /// plus this robot's steps since.
    Fleet,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpsilonSchedule {
    pub start: f64,
    pub end: f64,
    pub steps: u64,
}

impl EpsilonSchedule {
    /// The paper's: 1 to 0.1 over 28,000 steps.
    pub const PAPER: EpsilonSchedule = EpsilonSchedule { start: 1.0, end: 0.1, steps: 28_000 };

    /// Epsilon after `step` steps.
    pub fn at(&self, step: u64) -> f64 {
        if self.steps == 0 || step >= self.steps {
            return self.end;
        }
        self.start + (self.end - self.start) * step as f64 / self.steps as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decays_linearly_and_then_stays() {
        let s = EpsilonSchedule::PAPER;
        assert_eq!(s.at(0), 1.0);
        assert!((s.at(14_000) - 0.55).abs() < 1e-12);
        assert_eq!(s.at(28_000), 0.1);
        assert_eq!(s.at(1_000_000), 0.1);
        assert_eq!(EpsilonSchedule { steps: 0, ..s }.at(0), 0.1);
    }
}
