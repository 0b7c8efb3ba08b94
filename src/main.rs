//! `mlnc`: the command line of the MLN compiler and runtime.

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
enum Command {}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {}
}
