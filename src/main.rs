//! `funnel`: the command-line tool of funnelgen.
//!
//! Exit codes: 0 success; 1 an error (bad input, I/O), with a message naming the problem;
//! 2 a usage error (from the argument parser); 3 `funnel synth` found no certificate at any p,
//! `funnel dwell` none at some level, or `funnel prove` no proof;
//! 4 `funnel verify` saw an escape, `funnel check` a proof that fails, or `funnel check-plan` a
//! failure; 5 `funnel plan` found no
//! plan within its limits; 130 interrupted.

/// `println!` that never panics. Standard output closed early (`funnel plan … | head`) is no
/// error of the command: the rest of its printed output is dropped, and the files it writes
/// are still written, where `println!` would panic at the first line that meets the closed
/// pipe and lose every file not yet written.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// `print!` that never panics (see [`outln`]).
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}

mod args;
mod commands;
mod funnel_picture;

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
    /// Synthesise a certified funnel generator from the synthesis table of a spec.
    Synth(commands::synth::SynthArgs),
    /// Monte Carlo check of a generator on the true system; writes the result into the file.
    Verify(commands::verify::VerifyArgs),
    /// Run every synthesis of the paper with its Monte Carlo check and print the table of
    /// docs/REPRODUCTION.md.
    Reproduce(commands::reproduce::ReproduceArgs),
    /// Plan a path through a scene with the funnel-tree RRT and one or more generators.
    Plan(commands::plan::PlanArgs),
    /// Show a generator file: region, bounds, V̂, β, K̂, the certificate; --svg draws its
    /// cross-sections over the region.
    Show(commands::show::ShowArgs),
    /// Certify that V̂ decreases on a shell of a generator's funnel (the dwell time for
    /// switching back between generators) and add it to the generator file.
    Dwell(commands::dwell::DwellArgs),
    /// Re-verify generator files' proofs without a solver: every condition re-derived from the
    /// file's own spec, V̂/β, K̂ and region, and checked rigorously.
    Check(commands::check::CheckArgs),
    /// Attach a proof to a generator file as it is (V̂, β, K̂ and shells fixed) and seal it.
    Prove(commands::prove::ProveArgs),
    /// Re-check a plan file on its own and simulate the true system along it.
    CheckPlan(commands::check_plan::CheckPlanArgs),
    /// The main job: what the README's first command runs.
    Demo(commands::demo::DemoArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Model(a) => commands::model::run(&a).map(|()| ExitCode::SUCCESS),
        Command::Synth(a) => commands::synth::run(&a),
        Command::Verify(a) => commands::verify::run(&a).map(|passed| {
            if passed {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(commands::verify::EXIT_ESCAPES)
            }
        }),
        Command::Reproduce(a) => commands::reproduce::run(&a).map(|passed| {
            if passed {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(commands::verify::EXIT_ESCAPES)
            }
        }),
        Command::Plan(a) => commands::plan::run(&a),
        Command::Show(a) => commands::show::run(&a).map(|()| ExitCode::SUCCESS),
        Command::Dwell(a) => {
            commands::dwell::run(&a).map(|all| if all { ExitCode::SUCCESS } else { ExitCode::from(3) })
        }
        Command::Check(a) => commands::check::run(&a).map(|passed| {
            if passed {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(commands::verify::EXIT_ESCAPES)
            }
        }),
        Command::Prove(a) => {
            commands::prove::run(&a).map(|found| if found { ExitCode::SUCCESS } else { ExitCode::from(3) })
        }
        Command::CheckPlan(a) => commands::check_plan::run(&a).map(|passed| {
            if passed {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(commands::verify::EXIT_ESCAPES)
            }
        }),
        Command::Demo(a) => commands::demo::run(&a).map(|()| ExitCode::SUCCESS),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
