//! Starting the fleet's processes on one machine: the binaries beside the
//! running one, each child's output in a log file, SIGTERM for a clean stop
//! (actors drain their outbox and print their summary), and no child left
//! behind when the parent stops early.

use rustix::process::{Pid, Signal};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

#[derive(Debug, thiserror::Error)]
pub enum ProcessError {
    #[error("{name} is not built at {path}: run `cargo build --workspace --bins` first")]
    Missing { name: String, path: String },
    #[error("cannot start {name}: {source}")]
    Spawn { name: String, source: std::io::Error },
    #[error("{name}: {reason}")]
    Failed { name: String, reason: String },
}

impl ProcessError {
    /// `name` failed, for `reason`.
    pub fn failed(name: &str, reason: impl Into<String>) -> ProcessError {
        ProcessError::Failed { name: name.into(), reason: reason.into() }
    }
}

/// Where the fleet's binaries are.
#[derive(Debug, Clone)]
pub struct Binaries {
    pub dir: PathBuf,
}

impl Binaries {
    /// Beside the running executable (`target/debug/` for `cargo run`).
    pub fn beside_current_exe() -> Binaries {
        let exe = std::env::current_exe().unwrap_or_default();
        Binaries { dir: exe.parent().map(Path::to_path_buf).unwrap_or_default() }
    }

    /// For an integration test: its executable is in `target/debug/deps/`.
    pub fn for_tests() -> Binaries {
        let exe = std::env::current_exe().unwrap_or_default();
        let deps = exe.parent().map(Path::to_path_buf).unwrap_or_default();
        Binaries { dir: deps.parent().map(Path::to_path_buf).unwrap_or(deps) }
    }

    pub fn path(&self, name: &str) -> Result<PathBuf, ProcessError> {
        let path = self.dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
        if path.is_file() {
            Ok(path)
        } else {
            Err(ProcessError::Missing { name: name.into(), path: path.display().to_string() })
        }
    }
}

/// A running child process; terminated (SIGTERM, then SIGKILL) when dropped.
pub struct Proc {
    pub name: String,
    child: Option<Child>,
    pub stdout: PathBuf,
    pub stderr: PathBuf,
}

/// Starts `bin` with `args`, stdout and stderr into `logs/{name}.out` and `.log`.
pub fn start(bins: &Binaries, bin: &str, name: &str, args: &[String], logs: &Path) -> Result<Proc, ProcessError> {
    start_with_env(bins, bin, name, args, &[], logs)
}

/// [`start`] with more environment variables (a secure fleet's secrets).
pub fn start_with_env(
    bins: &Binaries,
    bin: &str,
    name: &str,
    args: &[String],
    env: &[(String, String)],
    logs: &Path,
) -> Result<Proc, ProcessError> {
    start_wrapped(bins, &[], bin, name, args, env, logs)
}

/// [`start_with_env`] under a wrapper command, which runs the binary with
/// its arguments after its own (`ip netns exec NS`: a robot in a network
/// namespace; the wrapper must exec the binary, so the pid stays its).
pub fn start_wrapped(
    bins: &Binaries,
    wrapper: &[String],
    bin: &str,
    name: &str,
    args: &[String],
    env: &[(String, String)],
    logs: &Path,
) -> Result<Proc, ProcessError> {
    let path = bins.path(bin)?;
    std::fs::create_dir_all(logs).map_err(|source| ProcessError::Spawn { name: name.into(), source })?;
    let (stdout, stderr) = (logs.join(format!("{name}.out")), logs.join(format!("{name}.log")));
    let file = |p: &Path| File::create(p).map_err(|source| ProcessError::Spawn { name: name.into(), source });
    let mut command = match wrapper.split_first() {
        Some((program, wrapper_args)) => {
            let mut c = Command::new(program);
            c.args(wrapper_args).arg(&path);
            c
        }
        None => Command::new(&path),
    };
    let child = command
        .args(args)
        .envs(env.iter().map(|(k, v)| (k, v)))
        .stdin(Stdio::null())
        .stdout(file(&stdout)?)
        .stderr(file(&stderr)?)
        .spawn()
        .map_err(|source| ProcessError::Spawn { name: name.into(), source })?;
    Ok(Proc { name: name.into(), child: Some(child), stdout, stderr })
}

impl Proc {
    pub fn id(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    /// Waits for the process to exit by itself, at most `timeout`.
    pub fn wait_timeout(&mut self, timeout: Duration) -> Result<ExitStatus, ProcessError> {
        let started = Instant::now();
        let name = self.name.clone();
        let failed = |reason: &str| ProcessError::Failed { name: name.clone(), reason: reason.into() };
        let Some(child) = self.child.as_mut() else { return Err(failed("already stopped")) };
        loop {
            match child.try_wait() {
                Ok(Some(status)) => {
                    self.child = None;
                    return Ok(status);
                }
                Ok(None) if started.elapsed() < timeout => std::thread::sleep(Duration::from_millis(50)),
                Ok(None) => return Err(failed(&format!("still running after {} s", timeout.as_secs()))),
                Err(e) => return Err(failed(&e.to_string())),
            }
        }
    }

    /// Asks the process to stop (SIGTERM) and waits up to `grace`, then kills it.
    pub fn terminate(&mut self, grace: Duration) -> Option<ExitStatus> {
        let child = self.child.as_mut()?;
        let _ = signal(child, Signal::TERM);
        let started = Instant::now();
        while started.elapsed() < grace {
            if let Ok(Some(status)) = child.try_wait() {
                self.child = None;
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = child.kill();
        let status = child.wait().ok();
        self.child = None;
        status
    }

    /// Kills the process at once (SIGKILL): a crash.
    pub fn kill(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }

    /// Whether it is still running.
    pub fn running(&mut self) -> bool {
        self.child.as_mut().is_some_and(|c| matches!(c.try_wait(), Ok(None)))
    }

    /// The last lines of its log, for error messages.
    pub fn log_tail(&self, lines: usize) -> String {
        let text = std::fs::read_to_string(&self.stderr).unwrap_or_default();
        let all: Vec<&str> = text.lines().collect();
        all[all.len().saturating_sub(lines)..].join("\n")
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.terminate(Duration::from_secs(5));
    }
}

/// Sends `signal` to the child.
fn signal(child: &Child, signal: Signal) -> std::io::Result<()> {
    let pid = Pid::from_child(child);
    rustix::process::kill_process(pid, signal).map_err(std::io::Error::from)
}

/// Waits until something accepts TCP connections at `addr` (host:port).
pub fn wait_for_port(addr: &str, timeout: Duration) -> bool {
    let started = Instant::now();
    while started.elapsed() < timeout {
        if std::net::TcpStream::connect(addr).is_ok() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    false
}

/// A free TCP port on 127.0.0.1 (bound and released: good enough for tests).
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map_or(17447, |a| a.port())
}
