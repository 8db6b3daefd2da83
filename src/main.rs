//! `funnel`: the command-line tool of funnelgen.
//!
//! Exit codes: 0 success; 1 an error (bad input, I/O), with a message naming the problem;
//! 2 a usage error (from the argument parser); 3 `funnel synth` found no certificate at any p.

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
    /// Synthesise a certified funnel generator from a spec's [synthesis] table.
    Synth(commands::synth::SynthArgs),
    /// The main job: what the README's first command runs.
    Demo,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Model(a) => commands::model::run(&a),
        Command::Synth(a) => match commands::synth::run(&a) {
            Ok(code) => return code,
            Err(e) => Err(e),
        },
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
