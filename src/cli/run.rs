//! `sph run`: a simulation from a scene, with frames, diagnostics, checkpoints
//! and restarts (run by `sph::run`); `sph scenes`: the built-in scenes.

use super::positive;
use super::ranks;
use sph::run::{Request, run_scene};
use sph::scene::BUILT_IN;
use std::path::PathBuf;

/// Flags of `sph run`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// A built-in scene (see `sph scenes`) or a scene file (TOML); with --restart, only to check it is the checkpoint's
    #[arg(required_unless_present = "restart")]
    scene: Option<String>,
    /// Run directory [default: out/NAME; with --restart, the checkpoint's directory]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Stop at this simulated time instead of the scene's end_time (s) [with --restart: the checkpoint's end time]
    #[arg(long, value_parser = positive, value_name = "T")]
    end_time: Option<f64>,
    /// Continue from a checkpoint (its scene is used)
    #[arg(long, value_name = "FILE")]
    restart: Option<PathBuf>,
    /// Replace the files an earlier `sph run` wrote into the run directory (nothing else is touched)
    #[arg(long)]
    overwrite: bool,
    /// Override a scene key by its TOML path, e.g. `--set solver.method=dfsph` (repeatable; not with --restart)
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Split the run over P ranks inside this process (threads), as MPI splits it over processes: the same files, for checking a decomposition without MPI
    #[arg(long, value_parser = rank_count, value_name = "P")]
    ranks: Option<usize>,
}

/// The most ranks `--ranks` runs in one process.
const MAX_IN_PROCESS_RANKS: usize = 64;

/// Parses `--ranks`: a whole number from 1 to [`MAX_IN_PROCESS_RANKS`].
fn rank_count(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(p) if (1..=MAX_IN_PROCESS_RANKS).contains(&p) => Ok(p),
        _ => Err(format!("`{s}` is not a whole number from 1 to {MAX_IN_PROCESS_RANKS}")),
    }
}

/// Runs `sph scenes`.
pub fn scenes() {
    println!("built-in scenes (also as files in scenes/):");
    for (name, about, _) in BUILT_IN {
        println!("  {name:<16} {about}");
    }
    println!("run one with `sph run NAME`, or `sph run FILE.toml` for your own");
}

/// Runs `sph run`, on every rank of the run.
pub fn run(args: Args) -> anyhow::Result<()> {
    let request = Request {
        scene: args.scene,
        out: args.out,
        end_time: args.end_time,
        restart: args.restart,
        overwrite: args.overwrite,
        set: args.set,
    };
    ranks::with_ranks(args.ranks, |comm| run_scene(&request, comm))
}
