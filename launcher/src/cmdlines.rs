//! The command lines of the fleet's processes, each built from its binary's
//! own argument type ([`crate::argv`]): the launcher fills in values, never
//! flag names, so a flag renamed in a binary follows here and a field
//! renamed fails to compile.

use crate::argv::{argv, defaults};
use crate::processes::{start_with_env, Binaries, Proc, ProcessError};
use crate::secrets::SigningKeys;
use hri_actor::cli::RunArgs;
use hri_broker::session::{CREDENTIALS_ENV, SECRETS_ENV};
use hri_broker::ClientArgs;
use hri_learner::cli::TrainLiveArgs;
use hri_sim::cli::{EnvArgs, EnvKind};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

/// What an actor acts in.
#[derive(Debug, Clone)]
pub enum ActorEnv {
    /// A simulated place (a scene preset or file).
    Sim { scene: String },
    /// A recorded dataset played back, again and again.
    Playback { from: PathBuf },
    /// A robot's driver over the robot protocol (docs/robot-protocol.md),
    /// with episodes of `episode_steps` and commands sent again after `timeout_s`.
    Robot { episode_steps: usize, timeout_s: f64 },
}

/// One actor process's settings: the ones the launcher and its tests vary
/// (the rest keep `hri-actor run`'s defaults).
#[derive(Debug, Clone)]
pub struct ActorSpec {
    pub site: String,
    pub robot: String,
    pub env: ActorEnv,
    pub frame_size: usize,
    /// 0: until stopped.
    pub steps: usize,
    pub steps_per_second: f64,
    pub outbox: PathBuf,
    pub seed: u64,
}

/// The command lines of the fleet's processes, for one router endpoint and config folder.
#[derive(Debug, Clone)]
pub struct Cmdlines {
    pub configs: PathBuf,
    pub endpoint: String,
    /// Weights signed by the learner and checked by the actors; None: unsigned.
    pub signing: Option<SigningKeys>,
    /// A secure fleet's secrets folder (`make-certs.sh`); None: the local profile.
    pub secrets: Option<PathBuf>,
    /// One client config for every process, in place of the folder's file
    /// per role (a multi-site fleet's `central-client.json5`, say).
    pub client_config: Option<PathBuf>,
}

/// A command line the launcher built from a value it filled in: writing it
/// can only fail on a type no command line can carry, a bug of this crate.
fn line<T: clap::CommandFactory + serde::Serialize>(cli: &T) -> Vec<String> {
    argv(cli).unwrap_or_else(|e| panic!("a command line the launcher builds: {e}"))
}

impl Cmdlines {
    pub fn new(configs: PathBuf, endpoint: String) -> Cmdlines {
        Cmdlines { configs, endpoint, signing: None, secrets: None, client_config: None }
    }

    /// The environment of a process that logs in as `user` (None: the router).
    pub fn env(&self, user: Option<&str>) -> Vec<(String, String)> {
        let Some(dir) = &self.secrets else { return vec![] };
        let mut env = vec![(SECRETS_ENV.to_string(), dir.display().to_string())];
        if let Some(user) = user {
            env.push((CREDENTIALS_ENV.to_string(), dir.join("credentials").join(user).display().to_string()));
        }
        env
    }

    /// Starts a process of the fleet, logged in as `user`.
    pub fn start(
        &self,
        bins: &Binaries,
        bin: &str,
        name: &str,
        args: &[String],
        user: Option<&str>,
        logs: &Path,
    ) -> Result<Proc, ProcessError> {
        start_with_env(bins, bin, name, args, &self.env(user), logs)
    }

    /// A client's Zenoh flags: the config `file` of the folder (or the one
    /// client config), connecting to the router.
    fn client(&self, file: &str) -> ClientArgs {
        let zenoh = self.client_config.clone().unwrap_or_else(|| self.configs.join(file));
        ClientArgs { zenoh: Some(zenoh), connect: vec![self.endpoint.clone()] }
    }

    pub fn router(&self) -> Vec<String> {
        line(&hri_broker::cli::Cli {
            command: None,
            config: Some(self.configs.join("router.json5")),
            listen: vec![self.endpoint.clone()],
            connect: vec![],
        })
    }

    /// The replay service, storing steps of `frame_size` frames in `dir`.
    pub fn replay(&self, dir: &Path, frame_size: usize) -> Vec<String> {
        use hri_learner::replay_service::cli::{Cli, ServeArgs};
        line(&Cli {
            command: None,
            serve: ServeArgs {
                client: self.client("replay.json5"),
                capacity: 100_000,
                dir: dir.to_path_buf(),
                frame_size,
                ..defaults()
            },
        })
    }

    /// The learner training as the fleet's (`hri-learner train`), signing
    /// its weights when the fleet's are signed.
    pub fn learner(&self, args: &TrainLiveArgs) -> Vec<String> {
        use hri_learner::cli::{Cli, Command};
        let args = TrainLiveArgs {
            client: self.client("learner.json5"),
            signing_key: self.signing.as_ref().map(|k| k.private.clone()),
            ..args.clone()
        };
        line(&Cli { command: Command::Train(args) })
    }

    /// The monitor, serving its page on `listen`, with the robots' frames only if `frames`.
    pub fn monitor(&self, listen: SocketAddr, frames: bool) -> Vec<String> {
        line(&hri_monitor::cli::Cli { client: self.client("monitor.json5"), listen, frames, ..defaults() })
    }

    /// `hri-sim record`: `steps` random-policy steps of `scene` into a new dataset at `out`.
    pub fn record(&self, out: &Path, scene: &str, steps: usize, frame_size: usize, seed: u64) -> Vec<String> {
        use hri_sim::cli::{Cli, Command};
        let env = EnvArgs { scene: scene.into(), frame_size, seed, ..defaults() };
        line(&Cli { command: Command::Record { out: out.to_path_buf(), steps, env, qnet: None, epsilon: 0.0 } })
    }

    pub fn actor(&self, spec: &ActorSpec) -> Vec<String> {
        self.actor_with(spec, |_| {})
    }

    /// [`Cmdlines::actor`] with more of `hri-actor run`'s flags set by `change`.
    pub fn actor_with(&self, spec: &ActorSpec, change: impl FnOnce(&mut RunArgs)) -> Vec<String> {
        use hri_actor::cli::{Cli, Command, RobotArgs};
        let mut env = EnvArgs { frame_size: spec.frame_size, seed: spec.seed, ..defaults() };
        let mut robot_io: RobotArgs = defaults();
        match &spec.env {
            ActorEnv::Sim { scene } => env.scene = scene.clone(),
            ActorEnv::Playback { from } => {
                env.env = EnvKind::Playback;
                env.from = Some(from.clone());
                env.looping = true;
            }
            ActorEnv::Robot { episode_steps, timeout_s } => {
                env.env = EnvKind::Robot;
                env.episode_steps = Some(*episode_steps);
                robot_io.robot_timeout_s = *timeout_s;
            }
        }
        let mut run = RunArgs {
            site: spec.site.clone(),
            robot: spec.robot.clone(),
            env,
            robot_io,
            steps: spec.steps,
            outbox: spec.outbox.clone(),
            client: self.client("actor.json5"),
            steps_per_second: spec.steps_per_second,
            weights_key: self.signing.as_ref().map(|k| k.public.clone()),
            ..defaults()
        };
        change(&mut run);
        line(&Cli { command: Command::Run(run) })
    }
}

/// `hri-learner train`'s flags at their defaults but for these (the rest
/// of a learner the launcher starts comes from [`Cmdlines::learner`]).
pub fn learner_args(out: PathBuf, episodes: u64, episode_steps: u64, frame_size: usize) -> TrainLiveArgs {
    TrainLiveArgs { out, episodes, episode_steps, frame_size, ..defaults() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    fn signed() -> Cmdlines {
        Cmdlines {
            signing: Some(SigningKeys { private: "/k/w.key".into(), public: "/k/w.pub".into() }),
            ..Cmdlines::new("/configs".into(), "tcp/127.0.0.1:7447".into())
        }
    }

    fn parse<T: Parser>(bin: &str, line: &[String]) -> T {
        T::try_parse_from(std::iter::once(bin.to_string()).chain(line.iter().cloned()))
            .unwrap_or_else(|e| panic!("{bin} {line:?}: {e}"))
    }

    #[test]
    fn every_binary_parses_the_command_line_built_for_it() {
        let cmd = signed();
        let router: hri_broker::cli::Cli = parse("hri-router", &cmd.router());
        assert_eq!(router.listen, ["tcp/127.0.0.1:7447"]);

        let replay: hri_learner::replay_service::cli::Cli = parse("hri-replay", &cmd.replay(Path::new("/r"), 100));
        assert_eq!((replay.serve.frame_size, replay.serve.capacity, replay.command), (100, 100_000, None));
        assert_eq!(replay.serve.client.zenoh.as_deref(), Some(Path::new("/configs/replay.json5")));

        let mut args = learner_args("/out".into(), 3, 200, 100);
        args.settings.minibuffer = Some(200);
        args.settings.resume = true;
        let learner: hri_learner::cli::Cli = parse("hri-learner", &cmd.learner(&args));
        let hri_learner::cli::Command::Train(train) = learner.command else { panic!("not train") };
        assert_eq!(train.signing_key.as_deref(), Some(Path::new("/k/w.key")));
        assert_eq!((train.episodes, train.episode_steps, train.settings.minibuffer), (3, 200, Some(200)));
        assert!(train.settings.resume);
        assert_eq!(train.client.connect, ["tcp/127.0.0.1:7447"]);

        let monitor: hri_monitor::cli::Cli = parse("hri-monitor", &cmd.monitor("127.0.0.1:0".parse().unwrap(), true));
        assert!(monitor.frames);

        let record: hri_sim::cli::Cli = parse("hri-sim", &cmd.record(Path::new("/d"), "reception", 300, 100, 99));
        let hri_sim::cli::Command::Record { out, steps, env, qnet, .. } = record.command else { panic!("not record") };
        assert_eq!(
            (out.as_path(), steps, env.scene.as_str(), env.seed, qnet),
            (Path::new("/d"), 300, "reception", 99, None)
        );

        for env in [
            ActorEnv::Sim { scene: "reception".into() },
            ActorEnv::Playback { from: "/data".into() },
            ActorEnv::Robot { episode_steps: 7, timeout_s: 2.5 },
        ] {
            let spec = ActorSpec {
                site: "lab".into(),
                robot: "replay-1".into(),
                env: env.clone(),
                frame_size: 100,
                steps: 5,
                steps_per_second: 20.0,
                outbox: "/ob".into(),
                seed: 7,
            };
            let actor: hri_actor::cli::Cli = parse("hri-actor", &cmd.actor(&spec));
            let hri_actor::cli::Command::Run(run) = actor.command;
            assert_eq!((run.site.as_str(), run.steps, run.env.seed, run.env.frame_size), ("lab", 5, 7, 100));
            assert_eq!(run.weights_key.as_deref(), Some(Path::new("/k/w.pub")));
            match env {
                ActorEnv::Sim { .. } => assert_eq!((run.env.env, run.env.scene.as_str()), (EnvKind::Sim, "reception")),
                ActorEnv::Playback { .. } => assert!(run.env.looping && run.env.from.is_some()),
                ActorEnv::Robot { .. } => {
                    assert_eq!((run.env.episode_steps, run.robot_io.robot_timeout_s), (Some(7), 2.5))
                }
            }
        }
    }

    #[test]
    fn an_unsigned_local_fleet_passes_no_keys_and_no_secrets() {
        let cmd = Cmdlines::new("/configs".into(), "tcp/127.0.0.1:7447".into());
        assert!(cmd.env(Some("actor")).is_empty());
        let args = learner_args("/out".into(), 1, 60, 100);
        assert!(!cmd.learner(&args).iter().any(|a| a.contains("signing")));
        let secure = Cmdlines { secrets: Some("/s".into()), ..cmd };
        let env = secure.env(Some("learner"));
        assert_eq!(env[1], (CREDENTIALS_ENV.to_string(), "/s/credentials/learner".to_string()));
    }
}
