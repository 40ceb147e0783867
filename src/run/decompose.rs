//! `sph decompose` in the library: the decomposition of a scene's initial
//! state for P ranks, in one process, without MPI: what each rank would own,
//! receive and send, written to `out` as a table or one JSON object
//! (generic over `out`, so that the builders are compiled where a program
//! calls it, not in the library itself).

use crate::decomposition::{KeyGrid, Report, particle_costs};
use crate::domain::Domain;
use crate::fields::bytes_per_particle;
use crate::kernels::{Kernel, KernelVisitor};
use crate::math::Vector;
use crate::scene::{GasScene, Scene, is_gas_scene, load_text_with};
use crate::simulation::Simulation;
use anyhow::bail;
use serde::Serialize;
use std::io::Write;

/// What `sph decompose` is asked.
#[derive(Clone, Debug)]
pub struct Args {
    /// A built-in scene or a scene file.
    pub scene: String,
    /// The ranks to decompose for.
    pub ranks: usize,
    /// Scene keys overridden by their TOML paths (`KEY=VALUE`).
    pub set: Vec<String>,
    /// One JSON object instead of text.
    pub json: bool,
}

/// The initial state a decomposition needs.
struct State<const D: usize> {
    domain: Domain<D>,
    positions: Vec<Vector<D>>,
    /// The interaction reach of each particle (m), for its cost.
    reach: Vec<f64>,
    /// How far the halo reaches (m), as a run sizes it: the key grid's cells
    /// are this wide.
    halo: f64,
    /// Particles whose neighbours cost work (fluid, moving gas).
    active: Vec<bool>,
    /// Bytes of one ghost's state per step.
    ghost_bytes: u64,
}

/// The output, `Report` with the scene's name and the dimension.
#[derive(Serialize)]
struct Output<'a> {
    scene: &'a str,
    dimension: usize,
    ghost_bytes: u64,
    #[serde(flatten)]
    report: &'a Report,
}

/// Runs `sph decompose`.
pub fn run(args: &Args, out: &mut impl Write) -> anyhow::Result<()> {
    let (text, source) = load_text_with(&args.scene, &args.set)?;
    let label =
        std::path::Path::new(&args.scene).file_stem().map_or(args.scene.clone(), |s| s.to_string_lossy().into());
    if is_gas_scene(&text) {
        let scene = GasScene::parse(&text, &source)?;
        let label = scene.name_or(&label).to_string();
        struct Visit<'a, W>(&'a GasScene, &'a Args, &'a str, &'a mut W);
        impl<W: Write> KernelVisitor for Visit<'_, W> {
            type Output = anyhow::Result<()>;
            fn visit<K: Kernel>(self, kernel: K) -> Self::Output {
                match self.0.dimension {
                    1 => report(self.1, self.2, gas_state::<K, 1>(self.0, kernel)?, self.3),
                    2 => report(self.1, self.2, gas_state::<K, 2>(self.0, kernel)?, self.3),
                    3 => report(self.1, self.2, gas_state::<K, 3>(self.0, kernel)?, self.3),
                    d => bail!("dimension {d}: expected 1, 2 or 3"),
                }
            }
        }
        return scene.particles.kernel.visit_sharing_muller(Visit(&scene, args, &label, out));
    }
    let scene = Scene::parse(&text, &source)?;
    let label = scene.name_or(&label).to_string();
    match scene.dimension {
        1 => report(args, &label, liquid_state::<1>(&scene)?, out),
        2 => report(args, &label, liquid_state::<2>(&scene)?, out),
        3 => report(args, &label, liquid_state::<3>(&scene)?, out),
        d => bail!("dimension {d}: expected 1, 2 or 3"),
    }
}

/// The liquid solvers' initial state. A ghost carries every per-particle
/// array of the state (the registry of `sph::fields`).
fn liquid_state<const D: usize>(scene: &Scene) -> anyhow::Result<State<D>> {
    let sim = Simulation::<D>::from_scene(scene)?;
    let n = sim.particles.len();
    Ok(State {
        domain: sim.domain,
        positions: sim.particles.position.clone(),
        reach: vec![sim.model.support_radius; n],
        halo: sim.halo_reach(),
        active: sim.wall.iter().map(|w| !w).collect(),
        ghost_bytes: bytes_per_particle(&sim),
    })
}

/// The gas solver's initial state, with its smoothing lengths. A ghost carries
/// every per-particle array of the gas.
fn gas_state<K: Kernel, const D: usize>(scene: &GasScene, kernel: K) -> anyhow::Result<State<D>> {
    let sim = crate::gas::GasSimulation::<K, D>::from_scene(scene, kernel)?;
    let p = &sim.particles;
    Ok(State {
        domain: *sim.domain(),
        positions: p.position.clone(),
        reach: p.smoothing_length.iter().map(|h| 2.0 * h).collect(),
        halo: sim.halo_reach(),
        active: p.fixed.iter().map(|f| !f).collect(),
        ghost_bytes: bytes_per_particle(&sim),
    })
}

/// Decomposes a state and prints the report.
fn report<const D: usize>(args: &Args, label: &str, state: State<D>, out: &mut impl Write) -> anyhow::Result<()> {
    let reach = state.halo;
    let costs = particle_costs(&state.domain, &state.positions, &state.reach, &state.active)?;
    let grid = KeyGrid::new(&state.domain, reach)?;
    let report = Report::new(&grid, &state.positions, &costs, reach, args.ranks, state.ghost_bytes);
    if args.json {
        let output = Output { scene: label, dimension: D, ghost_bytes: state.ghost_bytes, report: &report };
        writeln!(out, "{}", serde_json::to_string(&output)?)?;
        return Ok(());
    }
    let cells: Vec<String> = report.cells.iter().map(u64::to_string).collect();
    writeln!(out, "sph decompose {label}: {D}D, {} particles, {} ranks", report.particles, report.ranks)?;
    writeln!(
        out,
        "  key grid {} cells of ≥ {reach:.4e} m (z-order), halo {} cell layer{}",
        cells.join(" × "),
        report.layers,
        if report.layers == 1 { "" } else { "s" }
    )?;
    writeln!(out, "  imbalance (max/mean cost): {:.4}", report.imbalance)?;
    writeln!(
        out,
        "  ghosts: {:.2}% of the particles; {} bytes sent per step in all ({} per ghost); at most {} neighbour ranks",
        100.0 * report.ghost_fraction,
        report.bytes_per_step,
        state.ghost_bytes,
        report.max_neighbour_ranks
    )?;
    if report.ranks <= 64 {
        writeln!(
            out,
            "  {:>5} {:>10} {:>10} {:>12} {:>10} {:>12}",
            "rank", "owned", "ghosts", "cost", "neighbours", "bytes/step"
        )?;
        for r in &report.per_rank {
            writeln!(
                out,
                "  {:>5} {:>10} {:>10} {:>12} {:>10} {:>12}",
                r.rank, r.owned, r.ghosts, r.cost, r.neighbour_ranks, r.bytes_per_step
            )?;
        }
    } else {
        writeln!(out, "  (per-rank figures with --json)")?;
    }
    Ok(())
}
