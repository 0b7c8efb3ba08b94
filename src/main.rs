//! `mlnc`: the command line of the MLN compiler and runtime.

mod cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Markov Logic Networks for robot perception.
#[derive(Parser)]
#[command(name = "mlnc", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Parse and check a model and evidence; print a summary or the errors.
    Check(cmd::check::CheckArgs),
    /// Learn formula weights from training databases (Alchemy's `learnwts` flags are accepted).
    Learnwts(cmd::learnwts::LearnwtsArgs),
    /// Segment an RGB-D capture and write shape and spatial-relation evidence.
    Perceive(cmd::perceive::PerceiveArgs),
    /// Infer query probabilities or the MAP state (Alchemy's `infer` flags are accepted).
    Infer(Box<cmd::infer::InferArgs>),
}

fn main() -> ExitCode {
    let cli = Cli::parse_from(cmd::learnwts::rewrite_alchemy_flags(
        cmd::infer::rewrite_alchemy_flags(std::env::args_os()),
    ));
    match cli.command {
        Command::Check(args) => cmd::check::run(&args),
        Command::Learnwts(args) => cmd::learnwts::run(&args),
        Command::Perceive(args) => cmd::perceive::run(&args),
        Command::Infer(args) => cmd::infer::run(&args),
    }
}
