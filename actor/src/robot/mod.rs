//! A real robot as an [`Environment`], over the robot protocol
//! (docs/robot-protocol.md): each step is one Zenoh query to the driver's
//! queryable `hri/v1/site/{site}/robot/{robot}/io/act`, whose reply is the
//! step's 8 gray and 8 depth frames at the camera's size.
//!
//! A step is taken only when a whole reply passes every check
//! ([`protocol::FrameBundle::parse`], and camera sizes that stay the same
//! for a driver's run). A reply that does not, an error reply, or none in
//! time (a robot down or restarting) is counted and the same command is
//! sent again, with the same step id, the next attempt number and why,
//! backing off from 0.1 s to `max_backoff`, until it is answered or the
//! actor is stopped: nothing is recorded of a step the robot did not
//! answer in full, and no step is skipped. Only a driver whose replies are
//! refused [`MAX_REFUSALS`] times in a row stops the actor, with the reason:
//! that is a driver built or set up wrong, not a passing fault. The frames
//! are resized to the model's side here, so a driver sends what its camera
//! gives.

pub mod detector;
pub mod protocol;
pub mod resize;

use detector::{DetectError, EventDetector};
use hri_common::fleet::{RobotId, RobotIoCounts};
use hri_common::{Action, Events, State};
use hri_sim::env::{EnvError, Environment, Observation, Outcome};
use hri_sim::policy::Choice;
use protocol::{
    BundleError, Command, CommandKind, DriverError, DriverEvents, FrameBundle, Retry, FRAMES_PER_STEP, PROTOCOL_VERSION,
};
use resize::resize_plane;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tracing::{info, warn};
use zenoh::query::ConsolidationMode;
use zenoh::Wait;

/// Refused replies in a row to one command before the actor gives up on a
/// driver that cannot be right (a wrong setting, not a passing fault).
pub const MAX_REFUSALS: u32 = 10;

/// How the actor talks to its robot.
#[derive(Debug, Clone)]
pub struct RobotSettings {
    pub robot: RobotId,
    /// The model's frame side: every camera frame is resized to it.
    pub frame_size: usize,
    /// Steps per episode; the last one of each is terminal.
    pub episode_steps: usize,
    /// How long a command may take, the action and the capture included
    /// (the paper's handshake alone waits up to 3 s for a touch, the
    /// author's sensor up to 4 s).
    pub timeout: Duration,
    /// Longest wait between two sendings of an unanswered command.
    pub max_backoff: Duration,
}

/// Why one sending of a command got no step.
enum Failure {
    Refused(BundleError),
    DriverError(String),
    Unanswered,
    /// The actor's own detector failed: not the robot's fault, and fatal.
    Detector(String),
}

pub struct RobotEnvironment {
    session: zenoh::Session,
    key: String,
    settings: RobotSettings,
    detector: Box<dyn EventDetector>,
    /// Set when the actor is asked to stop: a command being retried gives up.
    stop: Arc<AtomicBool>,
    next_step_id: u64,
    episode: u32,
    index: u32,
    /// Whether a state was observed and awaits its action.
    observed: bool,
    /// The driver's boot id and camera sizes (gray, depth), from its first reply.
    camera: Option<(String, [(usize, usize); 2])>,
    /// New sizes of the last refused reply, if that was why it was refused.
    odd_sizes: Option<[(usize, usize); 2]>,
    /// A random id of this actor's run, in every command: step ids are unique within it.
    run_id: u64,
    counts: RobotIoCounts,
    /// The choice behind the coming `step` (its version goes to the robot).
    choice: Option<Choice>,
}

impl RobotEnvironment {
    pub fn new(
        session: zenoh::Session,
        settings: RobotSettings,
        detector: Box<dyn EventDetector>,
        stop: Arc<AtomicBool>,
    ) -> RobotEnvironment {
        RobotEnvironment {
            key: settings.robot.io_act_key(),
            session,
            settings,
            detector,
            stop,
            next_step_id: 1,
            episode: 0,
            index: 0,
            observed: false,
            camera: None,
            odd_sizes: None,
            // Below 2^53, so a driver whose JSON numbers are doubles reads it exactly.
            run_id: rand::random::<u64>() >> 11,
            counts: RobotIoCounts::default(),
            choice: None,
        }
    }

    /// Sends a command until a reply passes every check, the detector's
    /// included (with `act`: its events come back with the frames).
    fn exchange(
        &mut self,
        kind: CommandKind,
        action: Option<Action>,
    ) -> Result<(FrameBundle, Option<DriverEvents>), EnvError> {
        let step_id = self.next_step_id;
        self.next_step_id += 1;
        let (policy_version, greedy) = self.choice.map_or((0, false), |c| (c.version, c.greedy));
        let mut command = Command {
            v: PROTOCOL_VERSION,
            run_id: self.run_id,
            step_id,
            attempt: 0,
            command: kind,
            action: action.map(|a| a.short_name().to_string()),
            frames: FRAMES_PER_STEP,
            episode: self.episode,
            index: self.index,
            policy_version,
            greedy,
            retry: None,
        };
        let mut backoff = Duration::from_millis(100);
        let mut refusals = 0;
        loop {
            if self.stop.load(Ordering::SeqCst) {
                return Err(EnvError::Stopped);
            }
            command.attempt += 1;
            self.counts.commands += 1;
            let checked =
                self.send(&command)?.and_then(|bundle| self.check_camera(bundle)).and_then(|bundle| match kind {
                    CommandKind::Observe => Ok((bundle, None)),
                    CommandKind::Act => match self.detector.detect(&bundle) {
                        Ok(events) => Ok((bundle, Some(events))),
                        Err(DetectError::Refused(e)) => Err(Failure::Refused(e)),
                        Err(DetectError::Failed(e)) => Err(Failure::Detector(e)),
                    },
                });
            let failure = match checked {
                Err(Failure::Detector(e)) => {
                    return Err(EnvError::Protocol(format!("the actor's event detector failed: {e}")))
                }
                Ok(bundle) => {
                    self.counts.taken += 1;
                    if command.attempt > 1 {
                        info!(step_id, attempts = command.attempt, "the robot answered");
                    }
                    return Ok(bundle);
                }
                Err(f) => f,
            };
            command.retry = Some(match &failure {
                Failure::Refused(e) => {
                    self.counts.refused += 1;
                    refusals += 1;
                    warn!(step_id, attempt = command.attempt, error = %e, "refused the robot's reply; sending the command again");
                    // A driver that keeps sending what the actor cannot take
                    // (a camera with 7 frames, no detections where the actor
                    // wants the driver's) is misconfigured: say so and stop
                    // rather than make the robot act forever for nothing.
                    if refusals >= MAX_REFUSALS {
                        return Err(EnvError::Protocol(format!(
                            "the robot's replies to step {step_id} were refused {refusals} times in a row, the last \
                             because {e}: check the driver against docs/robot-protocol.md"
                        )));
                    }
                    Retry::Refused
                }
                Failure::DriverError(e) => {
                    self.counts.errors += 1;
                    refusals = 0;
                    warn!(step_id, attempt = command.attempt, error = %e, "the robot could not do the step; sending the command again");
                    Retry::Error
                }
                Failure::Detector(_) => unreachable!("returned above"),
                Failure::Unanswered => {
                    self.counts.unanswered += 1;
                    refusals = 0;
                    warn!(
                        step_id,
                        attempt = command.attempt,
                        key = %self.key,
                        "no answer from the robot (down, restarting or too slow); sending the command again"
                    );
                    Retry::Unanswered
                }
            });
            std::thread::sleep(backoff);
            backoff = (backoff * 2).min(self.settings.max_backoff);
        }
    }

    /// The camera's sizes are fixed for a driver's run (its `boot_id`): a
    /// reply whose planes change size, or swap width and height, is refused.
    /// Two refused replies in a row with the same new sizes are taken as the
    /// camera's (a first reply that was itself the odd one out must not
    /// lock the actor out). A driver without a `boot_id` is not held to
    /// its sizes: nothing tells its restarts apart.
    fn check_camera(&mut self, bundle: FrameBundle) -> Result<FrameBundle, Failure> {
        let h = &bundle.header;
        let sizes = [(h.gray.width, h.gray.height), (h.depth.width, h.depth.height)];
        let Some(boot) = h.boot_id.clone() else { return Ok(bundle) };
        match &self.camera {
            Some((known, fixed)) if *known == boot && *fixed != sizes => {
                if self.odd_sizes == Some(sizes) {
                    warn!(was = ?fixed, now = ?sizes, "the robot's camera sizes changed (twice in a row): taking the new ones");
                    self.camera = Some((boot, sizes));
                    self.odd_sizes = None;
                } else {
                    let was = *fixed;
                    self.odd_sizes = Some(sizes);
                    return Err(Failure::Refused(BundleError::SizeChanged { was, now: sizes }));
                }
            }
            Some((known, _)) if *known == boot => {}
            known => {
                if let Some((_, was)) = known {
                    info!(boot_id = %boot, ?was, now = ?sizes, "the robot restarted");
                }
                info!(gray = ?sizes[0], depth = ?sizes[1], "the robot's camera sizes");
                self.camera = Some((boot, sizes));
            }
        }
        self.odd_sizes = None;
        Ok(bundle)
    }

    /// One sending: the first reply decides; more replies are counted.
    fn send(&mut self, command: &Command) -> Result<Result<FrameBundle, Failure>, EnvError> {
        let replies = self
            .session
            .get(&self.key)
            .payload(command.to_json())
            .consolidation(ConsolidationMode::None)
            .timeout(self.settings.timeout)
            .wait()
            .map_err(|e| EnvError::Protocol(format!("could not send a command on {}: {e}", self.key)))?;
        let mut outcome = None;
        while let Ok(reply) = replies.recv() {
            let this = match reply.result() {
                Ok(sample) => FrameBundle::parse(&sample.payload().to_bytes(), command).map_err(Failure::Refused),
                Err(err) => {
                    let bytes = err.payload().to_bytes();
                    // Zenoh ends a query that timed out with its own error
                    // reply, "Timeout": the session does, and so may a router
                    // on the way (so there can be two of them); a driver's
                    // error replies are JSON.
                    if &bytes[..] == b"Timeout" {
                        Err(Failure::Unanswered)
                    } else {
                        let text = match serde_json::from_slice::<DriverError>(&bytes) {
                            Ok(e) => e.error,
                            Err(_) => String::from_utf8_lossy(&bytes).into_owned(),
                        };
                        Err(Failure::DriverError(text))
                    }
                }
            };
            // The first reply decides; the query ends when every driver on
            // the key is done (at once for one) or at the timeout. A second
            // answer from a driver is counted; Zenoh's own time-outs are not.
            match (&outcome, &this) {
                (None, _) => outcome = Some(this),
                (Some(_), Err(Failure::Unanswered)) => {}
                (Some(_), _) => self.counts.extra += 1,
            }
        }
        Ok(outcome.unwrap_or(Err(Failure::Unanswered)))
    }

    /// The bundle's frames at the model's size.
    fn state(&self, bundle: &FrameBundle) -> State {
        let side = self.settings.frame_size;
        let (g, d) = (&bundle.header.gray, &bundle.header.depth);
        State {
            frame_size: side,
            gray: resize_plane(&bundle.gray, g.width, g.height, side),
            depth: resize_plane(&bundle.depth, d.width, d.height, side),
        }
    }
}

impl Environment for RobotEnvironment {
    fn frame_size(&self) -> usize {
        self.settings.frame_size
    }

    fn reset(&mut self) -> Result<Observation, EnvError> {
        if self.observed || self.index > 0 {
            self.episode += 1;
        }
        self.index = 0;
        self.choice = None;
        let (bundle, _) = self.exchange(CommandKind::Observe, None)?;
        self.observed = true;
        Ok(Observation { state: self.state(&bundle), label: None })
    }

    fn choose(&mut self, choice: &Choice) {
        self.choice = Some(*choice);
    }

    fn step(&mut self, action: Action) -> Result<Outcome, EnvError> {
        if !self.observed {
            return Err(EnvError::Protocol("step before reset".into()));
        }
        let (bundle, detected) = self.exchange(CommandKind::Act, Some(action))?;
        self.choice = None;
        let detected = detected.expect("an act reply carries detections");
        let events = Events {
            handshake: action == Action::Handshake && bundle.header.handshake == Some(true),
            eye_contact: detected.eye_contact,
            smile: detected.smile,
        };
        self.index += 1;
        // The episode ends after its steps, or where the robot says its interaction ended.
        let terminal = self.index as usize >= self.settings.episode_steps || bundle.header.episode_over;
        let next = (!terminal).then(|| Observation { state: self.state(&bundle), label: None });
        if terminal {
            self.observed = false;
        }
        Ok(Outcome { executed: action, events, terminal, next })
    }

    fn robot_io(&self) -> Option<RobotIoCounts> {
        Some(self.counts)
    }
}
