//! Command-line parsing and the subcommands.

mod bench;
mod decompose;
mod density;
mod ranks;
mod run;
mod signals;
mod surface;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Smoothed Particle Hydrodynamics: kernels, neighbour search, densities.
#[derive(Debug, Parser)]
#[command(name = "sph", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// Worker threads (default: all cores; at most 8 per core).
    #[arg(long, global = true, allow_negative_numbers = true, value_parser = thread_count)]
    threads: Option<usize>,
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
    /// The decomposition of a scene for P ranks, without MPI: owned and ghost particles, bytes and neighbours per rank.
    Decompose(decompose::Args),
    /// Surface meshes of a 3D run's fluid frames (splashsurf): OBJ, VTK or PLY, and a .pvd series.
    Surface(surface::Args),
    /// Benchmarks: `sph bench neighbours`, `sph bench density`, `sph bench step`, `sph bench run`.
    #[command(subcommand)]
    Bench(bench::Bench),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    let mut pool = rayon::ThreadPoolBuilder::new().stack_size(8 << 20);
    if let Some(threads) = cli.threads {
        pool = pool.num_threads(threads);
    }
    pool.build_global()?;
    install_signals();
    match cli.command {
        // A run stays on this thread, which MPI calls must come from; its
        // steps go to a worker of the pool (on one rank).
        Command::Run(args) => run::run(args),
        // Other commands run on a worker of the pool: their parallel loops then
        // start from a worker, and the caller is not put to sleep and woken for each.
        command => rayon::scope(|_| dispatch(command)),
    }
}

/// Installs the handler of SIGINT, SIGTERM and SIGHUP (once; see `signals`)
/// and the progress bars of the library's long set-up work.
pub fn install_signals() {
    signals::install();
    sph::engine::progress::show_long_work();
}

/// Whether an error is one another rank reports (the process ends with exit
/// code 2 without repeating it).
pub fn reported_elsewhere(e: &anyhow::Error) -> bool {
    e.is::<ranks::Reported>()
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
        Command::Decompose(args) => decompose::run(args),
        Command::Surface(args) => surface::run(args),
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
    eprintln!("{} (see `sph --help`)", usage_line(&e.render().to_string()));
    ExitCode::from(2)
}

/// The first line of clap's message, with the names it lists on the lines
/// below (missing arguments) joined to it; usage and tips left out.
fn usage_line(rendered: &str) -> String {
    let mut lines = rendered.lines().map(str::trim_end).filter(|l| !l.trim().is_empty());
    let mut line = lines.next().unwrap_or("error: invalid command line").to_string();
    if line.ends_with(':') {
        let listed: Vec<&str> = lines.take_while(|l| l.starts_with(' ')).map(str::trim).collect();
        line = format!("{} {}", line, listed.join(", "));
    }
    line
}

/// An error and its causes on one line.
pub fn one_line(e: &anyhow::Error) -> String {
    sph::engine::link::one_line(e)
}

/// Parses a number that `accept` allows (`what` says which), naming one
/// written out too large for a double as that, not as a malformed number.
fn number_in(s: &str, what: &str, accept: impl Fn(f64) -> bool) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && accept(v) => Ok(v),
        Ok(v) if v.is_infinite() && !s.trim().trim_start_matches(['+', '-']).starts_with(['i', 'I']) => {
            Err(format!("`{s}` is too large: numbers are at most ±1.8e308; expected a finite number {what}"))
        }
        _ => Err(format!("`{s}` is not a finite number {what}")),
    }
}

/// Parses a finite number > 0.
fn positive(s: &str) -> Result<f64, String> {
    number_in(s, "> 0", |v| v > 0.0)
}

/// Parses a finite number ≥ 0.
fn non_negative(s: &str) -> Result<f64, String> {
    number_in(s, "≥ 0", |v| v >= 0.0)
}

/// Parses a thread count: a whole number from 1 to 8 per core.
fn thread_count(s: &str) -> Result<usize, String> {
    let max = sph::limits::max_threads();
    match s.parse::<usize>() {
        Ok(v) if (1..=max).contains(&v) => Ok(v),
        _ => Err(format!(
            "`{s}` is not a whole number from 1 to {max} (8 × the {} cores of this machine)",
            sph::limits::cores()
        )),
    }
}

/// A parser of whole numbers from `lo` to `hi` (a range message for anything
/// else, negative numbers included).
fn whole_in(lo: u64, hi: u64) -> impl Fn(&str) -> Result<u64, String> + Clone + Send + Sync + 'static {
    move |s: &str| match s.trim().parse::<i128>() {
        Ok(v) if (i128::from(lo)..=i128::from(hi)).contains(&v) => Ok(v as u64),
        _ => Err(format!("`{s}` is not a whole number from {lo} to {hi}")),
    }
}

/// Parses a whole number ≥ 1.
fn at_least_one(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(v) if v >= 1 => Ok(v),
        _ => Err(format!("`{s}` is not a whole number ≥ 1")),
    }
}
