//! The monitor's Zenoh side: it subscribes to the robots' status, the
//! learner's episode reports and the liveliness tokens, asks the replay
//! service for its stats every second, and with `--frames` only, reads the
//! steps for their frames. It never puts anything: on the secure profile its
//! role (`monitor`) may not, and the tests check the receiving side.

use crate::frames::LatestFrame;
use crate::view::{lock, SharedView};
use hri_messages::fleet::keys::{stats_key, ALL_ALIVE, ALL_STATUS, ALL_STEPS, LEARNER_EPISODE};
use hri_messages::fleet::{EpisodeReport, ReplayStats, RobotStatus, StepMessage};
use std::time::{Duration, Instant};
use tracing::{debug, warn};
use zenoh::sample::SampleKind;

/// How often the replay service is asked for its stats.
pub const STATS_EVERY: Duration = Duration::from_secs(1);

/// The monitor's subscriptions; dropping it ends them.
pub struct Watch {
    _status: zenoh::pubsub::Subscriber<()>,
    _episodes: zenoh::pubsub::Subscriber<()>,
    _alive: zenoh::pubsub::Subscriber<()>,
    _steps: Option<zenoh::pubsub::Subscriber<()>>,
    stats: tokio::task::JoinHandle<()>,
}

impl Drop for Watch {
    fn drop(&mut self) {
        self.stats.abort();
    }
}

#[derive(Debug, thiserror::Error)]
#[error("cannot subscribe to {key}: {reason}")]
pub struct WatchError {
    key: &'static str,
    reason: String,
}

fn failed(key: &'static str) -> impl FnOnce(zenoh::Error) -> WatchError {
    move |e| WatchError { key, reason: e.to_string() }
}

/// Starts watching the fleet through `session` into `view`, asking the
/// replay shard `shard` for its stats.
pub async fn watch(session: &zenoh::Session, view: SharedView, shard: &str) -> Result<Watch, WatchError> {
    let v = view.clone();
    let status = session
        .declare_subscriber(ALL_STATUS)
        .callback(move |sample| {
            // Parsed before the view is locked: nothing a peer sends runs under the lock.
            let status = RobotStatus::from_bytes(&sample.payload().to_bytes());
            let mut view = lock(&v);
            match status {
                // Only a robot's own key may carry its status.
                Ok(s) if sample.key_expr().as_str() == s.robot.status_key() => view.status(s, Instant::now()),
                Ok(s) => {
                    warn!(key = %sample.key_expr(), robot = %s.robot, "refused a status put on another robot's key");
                    view.refused();
                }
                Err(e) => {
                    warn!(key = %sample.key_expr(), error = %e, "refused a status message");
                    view.refused();
                }
            }
        })
        .await
        .map_err(failed(ALL_STATUS))?;
    let v = view.clone();
    let episodes = session
        .declare_subscriber(LEARNER_EPISODE)
        .callback(move |sample| {
            let report = EpisodeReport::from_bytes(&sample.payload().to_bytes());
            let mut view = lock(&v);
            match report {
                Ok(r) => view.episode(r),
                Err(e) => {
                    warn!(error = %e, "refused a message on the learner's episode key");
                    view.refused();
                }
            }
        })
        .await
        .map_err(failed(LEARNER_EPISODE))?;
    let v = view.clone();
    let alive = session
        .liveliness()
        .declare_subscriber(ALL_ALIVE)
        .history(true)
        .callback(move |sample| {
            let declared = sample.kind() == SampleKind::Put;
            debug!(key = %sample.key_expr(), declared, "liveliness");
            lock(&v).alive(sample.key_expr().as_str(), declared);
        })
        .await
        .map_err(failed(ALL_ALIVE))?;
    let frames_on = lock(&view).frames_enabled();
    let steps = if frames_on {
        let v = view.clone();
        Some(
            session
                .declare_subscriber(ALL_STEPS)
                .callback(move |sample| {
                    if let Ok(step) = StepMessage::from_bytes(&sample.payload().to_bytes()) {
                        if sample.key_expr().as_str() == step.robot.step_key() {
                            let frame = LatestFrame::from_step(&step);
                            lock(&v).frame(step.robot, frame);
                        }
                    }
                })
                .await
                .map_err(failed(ALL_STEPS))?,
        )
    } else {
        None
    };
    let stats = tokio::spawn(poll_stats(session.clone(), view, stats_key(shard)));
    Ok(Watch { _status: status, _episodes: episodes, _alive: alive, _steps: steps, stats })
}

async fn poll_stats(session: zenoh::Session, view: SharedView, key: String) {
    let mut tick = tokio::time::interval(STATS_EVERY);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    loop {
        tick.tick().await;
        let replies = match session.get(&key).timeout(STATS_EVERY * 2).await {
            Ok(r) => r,
            Err(e) => {
                debug!(error = %e, "stats query not sent");
                continue;
            }
        };
        while let Ok(reply) = replies.recv_async().await {
            if let Ok(sample) = reply.result() {
                match ReplayStats::from_bytes(&sample.payload().to_bytes()) {
                    Ok(stats) => lock(&view).replay(stats),
                    Err(e) => {
                        warn!(error = %e, "refused a stats reply");
                        lock(&view).refused();
                    }
                }
            }
        }
    }
}
