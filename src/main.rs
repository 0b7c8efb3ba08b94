//! `mlnc`: the command line of the MLN compiler and runtime.

#[cfg(test)]
mod cli_fuzz;
mod cmd;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::process::ExitCode;

/// Markov Logic Networks for robot perception.
///
/// With no subcommand: the main job. A recorded table scene bundled with mlnc goes through
/// perception and the object model learned from the recorded scenes; each segment is printed
/// with its most probable classes, and the picture is written to out/scene.png.
#[derive(Parser)]
#[command(name = "mlnc", version, about, disable_help_subcommand = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Parse and check a model and evidence; print a summary or the errors.
    Check(cmd::check::CheckArgs),
    /// Learn formula weights from training databases (Alchemy's `learnwts` flags are accepted).
    Learnwts(cmd::learnwts::LearnwtsArgs),
    /// Learn clauses and their weights from training databases, focused on the `-ne` query.
    Learnstruct(Box<cmd::learnstruct::LearnstructArgs>),
    /// Cross-validate a classifier MLN over scenes, against a Naive Bayes baseline; or, with
    /// --captures, score perception and a model end to end against labelled real captures.
    #[command(after_help = cmd::eval_real::AFTER_HELP)]
    Eval(Box<cmd::eval::EvalArgs>),
    /// Perceive a capture and write a labels file to fill in, one line per numbered segment.
    #[command(after_help = cmd::label::AFTER_HELP)]
    Label(Box<cmd::label::LabelArgs>),
    /// Turn labelled real captures into training scenes (OUTDIR/NAME.db) and a summary.
    #[command(after_help = cmd::record::AFTER_HELP)]
    Record(Box<cmd::record::RecordArgs>),
    /// Segment an RGB-D capture and write shape, size and spatial-relation evidence.
    #[command(after_help = cmd::perceive::AFTER_HELP)]
    Perceive(Box<cmd::perceive::PerceiveArgs>),
    /// Infer query probabilities or the MAP state (Alchemy's `infer` flags are accepted).
    Infer(Box<cmd::infer::InferArgs>),
    /// Print this message or the help of the given subcommand.
    Help {
        /// The subcommand whose help to print.
        command: Option<String>,
    },
}

/// The Alchemy spellings of each subcommand that accepts them.
const ALCHEMY_SPELLINGS: &[(&str, cmd::alchemy_args::Spellings)] = &[
    ("infer", cmd::infer::ALCHEMY_FLAGS),
    ("learnwts", cmd::learnwts::ALCHEMY_FLAGS),
    ("learnstruct", cmd::learnstruct::ALCHEMY_FLAGS),
];

/// The command line as parsed (`command` is [`Cli::command`], built): Alchemy spellings
/// rewritten, then clap, its errors naming the flags as typed.
fn parse(
    command: &mut clap::Command,
    args: impl IntoIterator<Item = std::ffi::OsString>,
) -> Result<Cli, clap::Error> {
    let rewritten = cmd::alchemy_args::rewrite(args, command, ALCHEMY_SPELLINGS)?;
    command
        .try_get_matches_from_mut(&rewritten.args)
        .and_then(|m| Cli::from_arg_matches(&m))
        .map_err(|e| rewritten.as_typed(e))
}

fn main() -> ExitCode {
    let mut command = Cli::command();
    command.build();
    let cli =
        parse(&mut command, std::env::args_os()).unwrap_or_else(|e| cmd::report::exit_with_clap(e));
    let Some(command_given) = cli.command else {
        return cmd::classify::main_job();
    };
    match command_given {
        Command::Check(args) => cmd::check::run(&args),
        Command::Learnwts(args) => cmd::learnwts::run(&args),
        Command::Learnstruct(args) => cmd::learnstruct::run(&args),
        Command::Eval(args) => cmd::eval::run(&args),
        Command::Perceive(args) => cmd::perceive::run(&args),
        Command::Label(args) => cmd::label::run(&args),
        Command::Record(args) => cmd::record::run(&args),
        Command::Infer(args) => cmd::infer::run(&args),
        Command::Help { command: name } => help(&mut command, name.as_deref()),
    }
}

/// `mlnc help [COMMAND]`: the long help of `mlnc` or of one subcommand.
fn help(command: &mut clap::Command, name: Option<&str>) -> ExitCode {
    let names: Vec<String> = command
        .get_subcommands()
        .map(|c| c.get_name().to_string())
        .collect();
    let target = match name {
        None => command,
        Some(n) => match command.find_subcommand_mut(n) {
            Some(sub) => sub,
            None => {
                let hint = cmd::report::did_you_mean(n, names.iter().map(String::as_str));
                return cmd::report::error(
                    &format!(
                        "no subcommand `{n}`{hint} (subcommands: {})",
                        names.join(", ")
                    )
                    .into(),
                );
            }
        },
    };
    cmd::report::finish(cmd::report::help(target.render_long_help()))
}
