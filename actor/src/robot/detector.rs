//! Where a robot step's eye contact and smile come from: the driver's own
//! detections (the `events` of its reply), or the actor's own detector run
//! on the frames it received. Handshake is never detected here: it is the
//! touch sensor's reading, which only the robot has.
//!
//! The actor's own detector is the paper's OpenCV one (robot/python,
//! `hri_robot/detector.py`), run in a child process: OpenCV's Haar cascades
//! have no pure-Rust port, and the `opencv` crate would need the C++
//! library and clang on every machine that builds the fleet. One detector
//! then serves both ends, so a driver's detections and the actor's agree.

use super::protocol::{BundleError, DriverEvents, FrameBundle};
use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

#[derive(Debug, thiserror::Error)]
pub enum DetectError {
    /// The reply cannot be labelled: it is refused, its command sent again.
    #[error(transparent)]
    Refused(#[from] BundleError),
    /// The actor's own detector is broken: the actor stops, saying why.
    #[error("the actor's event detector failed: {0}")]
    Failed(String),
}

/// Eye contact and smile in a step's 8 gray frames.
pub trait EventDetector: Send {
    fn detect(&mut self, bundle: &FrameBundle) -> Result<DriverEvents, DetectError>;
}

/// The driver's detections, taken as they come; a reply without them is refused.
#[derive(Debug, Default, Clone, Copy)]
pub struct DriverDetections;

impl EventDetector for DriverDetections {
    fn detect(&mut self, bundle: &FrameBundle) -> Result<DriverEvents, DetectError> {
        Ok(bundle.header.events.ok_or(BundleError::MissingEvents)?)
    }
}

/// The paper's OpenCV detector in a child process (`python -m hri_robot.cli
/// detect`): per step a JSON line with the frames' shape and their bytes
/// in, a JSON line of events out.
pub struct OpenCvDetector {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

#[derive(serde::Deserialize)]
struct DetectorReply {
    #[serde(default)]
    eye_contact: bool,
    #[serde(default)]
    smile: bool,
    #[serde(default)]
    error: Option<String>,
}

impl OpenCvDetector {
    /// Starts the detector with `python` (a venv with `hri-robot` installed)
    /// and checks that it answers.
    pub fn start(python: &Path) -> Result<OpenCvDetector, DetectError> {
        let mut child = Command::new(python)
            .args(["-m", "hri_robot.cli", "detect"])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| {
                DetectError::Failed(format!("could not start {} -m hri_robot.cli detect: {e}", python.display()))
            })?;
        let stdin = child.stdin.take().expect("piped");
        let stdout = BufReader::new(child.stdout.take().expect("piped"));
        let mut d = OpenCvDetector { child, stdin, stdout };
        // A blank step: the detector is up, its cascades loaded, and it finds nothing there.
        let blank = vec![0u8; 8 * 32 * 32];
        let found = d.ask(&blank, 32, 32).map_err(|e| {
            DetectError::Failed(format!(
                "{e} (is hri-robot installed for {}? pip install ./robot/python)",
                python.display()
            ))
        })?;
        if found.eye_contact || found.smile {
            return Err(DetectError::Failed("the detector found events in a black frame".into()));
        }
        Ok(d)
    }

    fn ask(&mut self, gray: &[u8], width: usize, height: usize) -> Result<DriverEvents, DetectError> {
        let frames = gray.len() / (width * height);
        let header = format!("{}\n", serde_json::json!({"frames": frames, "width": width, "height": height}));
        let io = |e: std::io::Error| DetectError::Failed(format!("the detector process: {e}"));
        self.stdin.write_all(header.as_bytes()).map_err(io)?;
        self.stdin.write_all(gray).map_err(io)?;
        self.stdin.flush().map_err(io)?;
        let mut line = String::new();
        if self.stdout.read_line(&mut line).map_err(io)? == 0 {
            let status = self.child.try_wait().ok().flatten().map_or("running".into(), |s| s.to_string());
            return Err(DetectError::Failed(format!("the detector process ended ({status})")));
        }
        let reply: DetectorReply =
            serde_json::from_str(&line).map_err(|e| DetectError::Failed(format!("the detector said {line:?}: {e}")))?;
        match reply.error {
            Some(e) => Err(DetectError::Failed(e)),
            None => Ok(DriverEvents { eye_contact: reply.eye_contact, smile: reply.smile }),
        }
    }
}

impl EventDetector for OpenCvDetector {
    fn detect(&mut self, bundle: &FrameBundle) -> Result<DriverEvents, DetectError> {
        let g = &bundle.header.gray;
        self.ask(&bundle.gray, g.width, g.height)
    }
}

impl Drop for OpenCvDetector {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
