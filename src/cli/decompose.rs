//! `sph decompose`: the decomposition of a scene's initial state for P ranks,
//! in one process, without MPI: what each rank would own, receive and send.

use sph::decomposition::MAX_DRY_RUN_RANKS;

/// Flags of `sph decompose`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// A built-in scene (see `sph scenes`) or a scene file (TOML)
    #[arg(long)]
    scene: String,
    /// Ranks to decompose for (1 to 1024)
    #[arg(long, value_parser = ranks)]
    ranks: usize,
    /// Override a scene key by its TOML path, as with `sph run` (repeatable)
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// One JSON object instead of text
    #[arg(long)]
    json: bool,
}

fn ranks(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(p) if (1..=MAX_DRY_RUN_RANKS).contains(&p) => Ok(p),
        _ => Err(format!("`{s}` is not a rank count: expected a whole number from 1 to {MAX_DRY_RUN_RANKS}")),
    }
}

/// Runs `sph decompose`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let Args { scene, ranks, set, json } = args;
    let args = sph::run::decompose::Args { scene, ranks, set, json };
    sph::run::decompose::run(&args, &mut std::io::stdout().lock())
}
