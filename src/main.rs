//! `funnel`: the command-line tool of funnelgen.
//!
//! Exit codes: 0 success; 1 an error (bad input, I/O), with a message naming the problem;
//! 2 a usage error (from the argument parser).

mod args;
mod commands;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "funnel", version, about = "Certified tracking-error funnels for motion planning")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a system's polynomial error dynamics and the bound of every Taylor remainder.
    Model(commands::model::ModelArgs),
    /// The main job: what the README's first command runs.
    Demo,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Model(a) => commands::model::run(&a),
        Command::Demo => commands::demo::run(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
