//! Command-line parsing and the subcommands.

mod bench;
mod density;
mod progress;
mod run;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Smoothed Particle Hydrodynamics: kernels, neighbour search, densities.
#[derive(Debug, Parser)]
#[command(name = "sph", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// Worker threads (default: all cores).
    #[arg(long, global = true, value_parser = clap::value_parser!(u16).range(1..))]
    threads: Option<u16>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a simulation: a built-in scene or a scene file.
    Run(run::Args),
    /// List the built-in scenes.
    Scenes,
    /// Kernel-summation densities over a sweep of support radii (the report's study).
    Density(density::Args),
    /// Benchmarks: `sph bench neighbours`, `sph bench density`, `sph bench step`.
    #[command(subcommand)]
    Bench(bench::Bench),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    let mut pool = rayon::ThreadPoolBuilder::new().stack_size(8 << 20);
    if let Some(threads) = cli.threads {
        pool = pool.num_threads(threads as usize);
    }
    pool.build_global()?;
    // The command runs on a worker of the pool: its parallel loops then start
    // from a worker, and the caller is not put to sleep and woken for each.
    rayon::scope(|_| dispatch(cli.command))
}

/// Runs one command.
fn dispatch(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Run(args) => run::run(args),
        Command::Scenes => {
            run::scenes();
            Ok(())
        }
        Command::Density(args) => density::run(args),
        Command::Bench(b) => bench::run(b),
    }
}

/// Reports a command-line error in one line (help and version print in full)
/// and gives the exit code: 2 for errors, 0 for help.
pub fn usage_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = e.print();
        return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
            ExitCode::from(2)
        } else {
            ExitCode::SUCCESS
        };
    }
    let rendered = e.render().to_string();
    let first = rendered.lines().find(|l| !l.trim().is_empty()).unwrap_or("invalid command line");
    eprintln!("{first} (see `sph --help`)");
    ExitCode::from(2)
}

/// An error and its causes on one line.
pub fn one_line(e: &anyhow::Error) -> String {
    e.chain().map(|c| c.to_string()).collect::<Vec<_>>().join(": ")
}

/// Parses a finite number > 0.
fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a finite number > 0")),
    }
}

/// Parses a finite number ≥ 0.
fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a finite number ≥ 0")),
    }
}

/// Parses a whole number ≥ 1.
fn at_least_one(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(v) if v >= 1 => Ok(v),
        _ => Err(format!("`{s}` is not a whole number ≥ 1")),
    }
}
