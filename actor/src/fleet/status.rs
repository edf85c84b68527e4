//! The robot's status for monitors: the acting loop notes each step on a
//! [`StatusBoard`], and [`run_status`] puts what it holds on the robot's
//! status key about once a second (`hri_common::fleet::status`). Frames never
//! go into a status; a put that is dropped under congestion costs nothing,
//! the next one says the same and more.

use super::outbox::Outbox;
use hri_common::fleet::{RecentSteps, RobotId, RobotStatus, STATUS_EVERY_MS};
use hri_common::{Action, Events};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tokio::sync::watch;
use tracing::debug;

/// What the acting loop has done, as the status reports it.
#[derive(Debug, Default)]
pub struct StatusBoard {
    steps: u64,
    version: u64,
    epsilon: f32,
    recent: RecentSteps,
}

impl StatusBoard {
    /// Notes one step taken.
    pub fn step(&mut self, action: Action, events: Events, version: u64, epsilon: f64) {
        self.steps += 1;
        self.version = version;
        self.epsilon = epsilon.clamp(0.0, 1.0) as f32;
        self.recent.push(action, events);
    }
}

/// The status as of now; `rate` is steps per second since the previous one.
fn status(robot: &RobotId, board: &StatusBoard, outbox_depth: u64, rate: f32) -> RobotStatus {
    let (window, actions, events) = board.recent.counts();
    RobotStatus {
        robot: robot.clone(),
        steps: board.steps,
        steps_per_second: rate,
        outbox_depth,
        version: board.version,
        epsilon: board.epsilon,
        window,
        actions,
        events,
        sent_ms: SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_millis() as u64),
    }
}

/// Puts the robot's status every [`STATUS_EVERY_MS`] until `stop` turns true
/// (or is dropped), and once more then, so a monitor sees the last count.
pub async fn run_status(
    session: zenoh::Session,
    robot: RobotId,
    board: Arc<Mutex<StatusBoard>>,
    outbox: Arc<Mutex<Outbox>>,
    mut stop: watch::Receiver<bool>,
) {
    let publisher = match session.declare_publisher(robot.status_key()).await {
        Ok(p) => p,
        Err(e) => {
            tracing::warn!(error = %e, "cannot declare the status publisher: no status is put");
            return;
        }
    };
    let mut tick = tokio::time::interval(Duration::from_millis(STATUS_EVERY_MS));
    let (mut last_at, mut last_steps) = (Instant::now(), 0u64);
    loop {
        let stopping = tokio::select! {
            _ = tick.tick() => false,
            r = stop.changed() => r.is_err() || *stop.borrow(),
        };
        let depth = outbox.lock().expect("outbox lock").depth() as u64;
        let current = {
            let board = board.lock().expect("status lock");
            let seconds = last_at.elapsed().as_secs_f32().max(1e-3);
            let rate = (board.steps - last_steps) as f32 / seconds;
            (last_at, last_steps) = (Instant::now(), board.steps);
            status(&robot, &board, depth, rate)
        };
        if let Err(e) = publisher.put(current.to_bytes()).await {
            debug!(error = %e, "status not put");
        }
        if stopping {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_status_reports_what_the_loop_noted() {
        let robot = RobotId::new("lab", "replay-1").unwrap();
        let mut board = StatusBoard::default();
        let smile = Events { smile: true, ..Events::default() };
        board.step(Action::WaveHand, smile, 3, 0.25);
        board.step(Action::Wait, Events::default(), 4, 0.2);
        let s = status(&robot, &board, 7, 2.0);
        assert_eq!((s.steps, s.version, s.epsilon, s.outbox_depth), (2, 4, 0.2, 7));
        assert_eq!((s.window, s.actions, s.events), (2, [1, 0, 1, 0], [0, 0, 1]));
        // What a monitor reads is what was put.
        assert_eq!(RobotStatus::from_bytes(&s.to_bytes()).unwrap(), s);
    }
}
