//! A child's command line from its binary's own argument type.
//!
//! Each binary the launcher starts declares its flags once, as a clap type
//! in its library (`hri_actor::cli::Cli`, `hri_learner::cli::Cli`, ...). The
//! launcher fills in such a value and [`argv`] writes it out, asking clap for
//! each field's flag: a field renamed fails to compile here, a flag renamed
//! follows by itself, and [`defaults`] gives clap's defaults so that the
//! launcher sets only what it means to change. The tests parse every command
//! line the launcher builds back into the value it came from.

use clap::{ArgAction, CommandFactory, FromArgMatches};
use serde::Serialize;
use serde_json::Value;

#[derive(Debug, thiserror::Error)]
pub enum ArgvError {
    #[error("{command}: the field {field:?} is no flag of the command")]
    UnknownField { command: String, field: String },
    #[error("{command} --{flag}: cannot write {value} on a command line")]
    Unwritable { command: String, flag: String, value: String },
    #[error("the arguments do not serialize: {0}")]
    Serialize(#[from] serde_json::Error),
}

/// What [`defaults`] gives a required flag (clap refuses an empty path).
pub const UNSET: &str = "-";

/// The command line (without the program) that parses back into `cli`.
pub fn argv<T: CommandFactory + Serialize>(cli: &T) -> Result<Vec<String>, ArgvError> {
    let mut out = Vec::new();
    write(&T::command(), &serde_json::to_value(cli)?, &mut out)?;
    Ok(out)
}

/// `T` with every flag at clap's default; a required flag, which has none,
/// is [`UNSET`] (a string or path) for the caller to set, as in
/// `RunArgs { site, robot, outbox, ..defaults() }`.
pub fn defaults<T: clap::Args + FromArgMatches>() -> T {
    let command = T::augment_args(clap::Command::new("defaults").no_binary_name(true)).mut_args(|a| {
        if a.is_required_set() {
            a.required(false).default_value(UNSET)
        } else {
            a
        }
    });
    let matches = command.try_get_matches_from(Vec::<String>::new()).expect("every flag optional");
    T::from_arg_matches(&matches).expect("clap's defaults parse")
}

/// Writes the fields of `value` (an object: a struct, its flattened parts,
/// and at most one subcommand) as `command`'s flags.
fn write(command: &clap::Command, value: &Value, out: &mut Vec<String>) -> Result<(), ArgvError> {
    let Value::Object(fields) = value else {
        return Err(unwritable(command, "", value));
    };
    // A command's own flags come before its subcommand's name.
    let mut subcommand = None;
    for (field, value) in fields {
        let arg = command.get_arguments().find(|a| a.get_id() == field.as_str());
        // No flag's value is an object: an object is a subcommand or a
        // flattened group (`#[command(flatten)]`), whatever its field is called.
        if value.is_object() {
            match as_subcommand(command, value) {
                Some(sub) => subcommand = Some(sub),
                None => write(command, value, out)?,
            }
        } else if let Some(arg) = arg {
            write_arg(command, arg, value, out)?;
        } else if value.is_null() {
            // An absent optional subcommand.
        } else if let Some(sub) = as_subcommand(command, value) {
            // A subcommand without fields.
            subcommand = Some(sub);
        } else {
            return Err(ArgvError::UnknownField { command: command.get_name().into(), field: field.clone() });
        }
    }
    if let Some((sub, value)) = subcommand {
        out.push(sub.get_name().to_string());
        if let Some(value) = value {
            write(sub, value, out)?;
        }
    }
    Ok(())
}

/// A subcommand as serde writes an enum: its name (no fields) or `{name: fields}`.
fn as_subcommand<'a>(command: &'a clap::Command, value: &'a Value) -> Option<(&'a clap::Command, Option<&'a Value>)> {
    match value {
        Value::String(name) => command.find_subcommand(name).map(|s| (s, None)),
        Value::Object(one) if one.len() == 1 => {
            let (name, fields) = one.iter().next()?;
            command.find_subcommand(name).map(|s| (s, Some(fields)))
        }
        _ => None,
    }
}

fn write_arg(command: &clap::Command, arg: &clap::Arg, value: &Value, out: &mut Vec<String>) -> Result<(), ArgvError> {
    let flag = |out: &mut Vec<String>| match arg.get_long() {
        Some(long) => out.push(format!("--{long}")),
        None => {} // a positional argument: its value alone
    };
    match (arg.get_action(), value) {
        (_, Value::Null) => {}
        (ArgAction::SetTrue, Value::Bool(on)) => {
            if *on {
                flag(out);
            }
        }
        (ArgAction::Append, Value::Array(items)) => {
            for item in items {
                flag(out);
                out.push(scalar(command, arg, item)?);
            }
        }
        (ArgAction::Set, v) => {
            flag(out);
            out.push(scalar(command, arg, v)?);
        }
        (_, v) => return Err(unwritable(command, arg.get_id().as_str(), v)),
    }
    Ok(())
}

fn scalar(command: &clap::Command, arg: &clap::Arg, value: &Value) -> Result<String, ArgvError> {
    match value {
        Value::String(s) => Ok(s.clone()),
        Value::Number(n) => Ok(n.to_string()),
        Value::Bool(b) => Ok(b.to_string()),
        v => Err(unwritable(command, arg.get_id().as_str(), v)),
    }
}

fn unwritable(command: &clap::Command, flag: &str, value: &Value) -> ArgvError {
    ArgvError::Unwritable { command: command.get_name().into(), flag: flag.into(), value: value.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{Args, Parser, Subcommand, ValueEnum};

    #[derive(Debug, Clone, PartialEq, Parser, Serialize)]
    struct Cli {
        #[arg(long)]
        verbose: bool,
        #[command(subcommand)]
        command: Command,
    }

    #[derive(Debug, Clone, PartialEq, Subcommand, Serialize)]
    #[serde(rename_all = "kebab-case")]
    enum Command {
        RunFast(RunArgs),
        Keygen,
    }

    #[derive(Debug, Clone, Copy, PartialEq, ValueEnum, Serialize)]
    #[serde(rename_all = "kebab-case")]
    enum Scope {
        ThisRobot,
        Fleet,
    }

    #[derive(Debug, Clone, PartialEq, Args, Serialize)]
    struct RunArgs {
        #[arg(long)]
        site: String,
        #[arg(long, default_value_t = 10.0)]
        steps_per_second: f64,
        #[arg(long, default_value_t = 0.1)]
        epsilon: f32,
        #[arg(long = "connect")]
        connects: Vec<String>,
        #[arg(long)]
        key: Option<std::path::PathBuf>,
        #[arg(long, value_enum, default_value = "this-robot")]
        scope: Scope,
        #[arg(long)]
        looping: bool,
        #[command(flatten)]
        more: More,
    }

    #[derive(Debug, Clone, PartialEq, Args, Serialize)]
    struct More {
        #[arg(long, default_value_t = 3)]
        replays: usize,
    }

    fn round_trip(cli: &Cli) -> Vec<String> {
        let line = argv(cli).unwrap();
        let parsed = Cli::try_parse_from(std::iter::once("x".to_string()).chain(line.clone())).unwrap();
        assert_eq!(&parsed, cli, "{line:?}");
        line
    }

    #[test]
    fn a_command_line_parses_back_into_the_value_it_was_written_from() {
        let run = RunArgs {
            site: "cafeteria".into(),
            connects: vec!["tcp/127.0.0.1:1".into(), "tcp/127.0.0.1:2".into()],
            key: Some("/k.pub".into()),
            scope: Scope::Fleet,
            looping: true,
            epsilon: 0.3,
            ..defaults()
        };
        let line = round_trip(&Cli { verbose: true, command: Command::RunFast(run) });
        assert_eq!(line[..2], ["--verbose", "run-fast"], "the parent's flags, then the subcommand");
        assert_eq!(line.iter().filter(|a| *a == "--connect").count(), 2, "{line:?}");
        assert!(line.contains(&"--replays".to_string()), "a flattened group's flags: {line:?}");
        let bare = round_trip(&Cli { verbose: false, command: Command::Keygen });
        assert_eq!(bare, ["keygen"]);
    }

    #[test]
    fn defaults_are_clap_s_and_mark_required_flags_unset() {
        let d: RunArgs = defaults();
        assert_eq!((d.site.as_str(), d.steps_per_second, d.scope, d.more.replays), (UNSET, 10.0, Scope::ThisRobot, 3));
        assert!(d.connects.is_empty() && d.key.is_none() && !d.looping);
    }

    #[test]
    fn a_field_that_is_no_flag_is_refused() {
        #[derive(Debug, Clone, PartialEq, Parser, Serialize)]
        struct Wrong {
            #[arg(long)]
            site: String,
            #[arg(skip)]
            hidden: u32,
        }
        let e = argv(&Wrong { site: "a".into(), hidden: 3 }).unwrap_err();
        assert!(e.to_string().contains("\"hidden\""), "{e}");
    }
}
