//! `sph run`: a simulation from a scene, with frames, diagnostics, checkpoints
//! and restarts; `sph scenes`: the built-in scenes.

use super::body_log::BodyLog;
use super::figures::{RunFigures, time_split};
use super::probe_log::ProbeLog;
use super::ranks::{self, together};
use super::run_output::{
    CHECKPOINT, DIAGNOSTICS, Job, REBALANCE_ABOVE, append_finite_row, claim_run_folder, keep_written, significant,
    stop_requested, stopped, write_vtu_frame,
};
use super::{positive, progress};
use anyhow::bail;
use sph::comm::Communicator;
use sph::io::checkpoint::RunState;
use sph::io::run_folder::{Claim, RunFolder, Status, clean_path, resolved_path, safe_folder_name};
use sph::io::vtk::{self, Field};
use sph::io::{csv as particle_csv, format_f64 as num, push_f64, text as particle_text};
use sph::plot::{ColourPlot, colour_plot};
use sph::scene::{BUILT_IN, FrameColour, GasScene, Scene, SceneError, is_gas_scene, load_text, load_text_with};
use sph::simulation::{Diagnostics, Distributed, Simulation};
use sph::studies::dam_break::{FloorLayer, FrontTracker, clinging};
use sph::studies::{channel, hydrostatic, poiseuille, taylor_green};
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    ranks::with_ranks(args.ranks, |comm| run_on(&args, comm))
}

/// A run resolved from its flags: the scene, its text and label, where it goes.
enum Resolved {
    Gas(Box<GasScene>, String, String, Plan),
    Liquid(Box<Scene>, String, String, Plan),
}

/// The scene, checkpoint and run directory of the flags.
fn prepare(args: &Args, state: &Option<RunState>) -> anyhow::Result<Resolved> {
    let gas = match (state, &args.scene) {
        (Some(s), _) => is_gas_scene(&s.scene),
        (None, Some(name)) => load_text(name).is_ok_and(|(text, _)| is_gas_scene(&text)),
        (None, None) => false,
    };
    if gas {
        let (scene, text, label) = resolve(args, state, GasScene::parse, |s, f| s.name_or(f).to_string())?;
        let plan = plan(args, state, scene.end_time, scene.output.interval, &label)?;
        return Ok(Resolved::Gas(Box::new(scene), text, label, plan));
    }
    let (scene, text, label) = resolve(args, state, Scene::parse, |s, f| s.name_or(f).to_string())?;
    let plan = plan(args, state, scene.end_time, scene.output.interval, &label)?;
    Ok(Resolved::Liquid(Box::new(scene), text, label, plan))
}

/// `sph run` on one rank of `comm`.
fn run_on(args: &Args, comm: &dyn Communicator) -> anyhow::Result<()> {
    let read = match &args.restart {
        Some(path) => RunState::read(path).map(Some).map_err(anyhow::Error::from),
        None => Ok(None),
    };
    let state = together(comm, read)?;
    let resolved = together(comm, prepare(args, &state))?;
    fn job<'a>(text: &'a str, label: &'a str, plan: &'a Plan, restart: Option<&'a Path>) -> Job<'a> {
        Job { text, label, dir: &plan.out, end_time: plan.end_time, claim: plan.claim, restart }
    }
    let restart = args.restart.as_deref();
    match &resolved {
        Resolved::Gas(scene, text, label, plan) => {
            super::gas_run::run(scene, job(text, label, plan, restart), state, comm)
        }
        Resolved::Liquid(scene, text, label, plan) => {
            if comm.rank() == 0 {
                for w in &scene.warnings {
                    eprintln!("warning: {w}");
                }
            }
            let job = job(text, label, plan, restart);
            match scene.dimension {
                1 => run_in::<1>(scene, job, state, comm),
                2 => run_in::<2>(scene, job, state, comm),
                3 => run_in::<3>(scene, job, state, comm),
                d => bail!("dimension {d}: expected 1, 2 or 3"),
            }
        }
    }
}

/// The scene of a run, its text and its label: the checkpoint's (checked
/// against SCENE if one is given) or SCENE with the `--set` overrides.
fn resolve<S: PartialEq>(
    args: &Args,
    state: &Option<RunState>,
    parse: impl Fn(&str, &str) -> Result<S, SceneError>,
    name_or: impl Fn(&S, &str) -> String,
) -> anyhow::Result<(S, String, String)> {
    match (state, &args.scene) {
        (Some(_), _) if !args.set.is_empty() => {
            bail!("--set changes a scene, and a restart continues the checkpoint's own: leave --set out with --restart")
        }
        (Some(s), given) => {
            let name = args.restart.as_ref().map(|p| p.display().to_string()).unwrap_or_default();
            let scene = parse(&s.scene, &format!("the scene of {name}"))?;
            let label = name_or(&scene, "restart");
            if let Some(given) = given {
                let (text, source) = load_text(given)?;
                if parse(&text, &source).ok().is_none_or(|other| other != scene) {
                    bail!(
                        "{given} is not the scene of the checkpoint {name} (`{label}`); leave SCENE out to continue the checkpoint, or run {given} afresh without --restart"
                    );
                }
            }
            Ok((scene, s.scene.clone(), label))
        }
        (None, Some(name)) => {
            let (text, source) = load_text_with(name, &args.set)?;
            let scene = parse(&text, &source)?;
            let fallback = Path::new(name).file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or(name.clone());
            let label = name_or(&scene, &fallback);
            Ok((scene, text, label))
        }
        (None, None) => bail!("give a scene, or --restart FILE"),
    }
}

/// Where a run goes and how far.
struct Plan {
    end_time: f64,
    out: PathBuf,
    claim: Claim,
}

/// The end time, the run directory and how to claim it, from the flags, the
/// checkpoint and the scene's `end_time` and frame `interval`.
fn plan(args: &Args, state: &Option<RunState>, scene_end: f64, interval: f64, label: &str) -> anyhow::Result<Plan> {
    let end_time = match (args.end_time, state) {
        (Some(t), Some(s)) if t <= s.time => {
            bail!(
                "--end-time {} is not after the checkpoint's time t = {} s; give a later end time",
                num(t),
                significant(s.time)
            )
        }
        (Some(t), _) => t,
        (None, Some(s)) if s.end_time <= s.time * (1.0 + 1e-12) => bail!(
            "the checkpoint is at t = {} s, the end time {} s it was run to: the run is complete; give a later --end-time to continue it",
            significant(s.time),
            significant(s.end_time)
        ),
        (None, Some(s)) => s.end_time,
        (None, None) => scene_end,
    };
    if end_time / interval > sph::scene::MAX_FRAMES {
        bail!(
            "--end-time {} with output.interval = {} s would write more than 10⁶ frames; give an earlier end time",
            num(end_time),
            num(interval)
        );
    }
    let checkpoint_dir = args.restart.as_deref().map(|c| clean_path(c.parent().unwrap_or(Path::new("."))));
    let out = clean_path(&match (&args.out, &checkpoint_dir) {
        (Some(dir), _) => dir.clone(),
        (None, Some(dir)) => dir.clone(),
        (None, None) => PathBuf::from("out").join(safe_folder_name(label, "run")),
    });
    // Continue only the checkpoint's own folder, however it is spelled (folders
    // compare as resolved paths); anything else is a new (or overwritten) one.
    let here = resolved_path(&out);
    let claim = if checkpoint_dir.as_deref().map(resolved_path).as_ref() == Some(&here) {
        Claim::Continue
    } else if args.overwrite {
        if let Some(restart) = &args.restart
            && resolved_path(restart).starts_with(&here)
        {
            bail!(
                "the checkpoint {} lies inside --out {}, which --overwrite would replace; continue it in its own folder (leave --out out) or copy it elsewhere first",
                restart.display(),
                out.display()
            );
        }
        Claim::Overwrite
    } else {
        Claim::New
    };
    Ok(Plan { end_time, out, claim })
}

/// What a run writes, frame by frame, into its folder.
struct Output<'a, const D: usize> {
    folder: RunFolder,
    scene: &'a Scene,
    frames: Vec<(f64, String)>,
    diagnostics: String,
    front: Option<FrontTracker>,
    /// The slowed floor layer of a dam break at the frame nearest T = 2.
    layer: Option<(f64, FloorLayer)>,
    /// `(t, kinetic energy)` at each frame.
    energies: Vec<(f64, f64)>,
    /// The frames' view: the walls and the fluid at the start, with a margin.
    view: ((f64, f64), (f64, f64)),
}

const FRONT: &str = "front.csv";

impl<'a, const D: usize> Output<'a, D> {
    fn new(folder: RunFolder, scene: &'a Scene, sim: &Simulation<D>, keep_until: Option<f64>) -> Self {
        let axes = sph::io::AXES[..D].iter().map(|a| format!("momentum_{a}")).collect::<Vec<_>>().join(",");
        let mut diagnostics = format!(
            "t,dt,kinetic_energy,potential_energy,{axes},max_density_error,particles,pressure_iterations,divergence_iterations,mean_density_error,fluid_mass,inflow,removed\n"
        );
        let mut frames = Vec::new();
        let mut front = scene
            .analysis
            .dam_break_column_width
            .map(|a| FrontTracker::new(a, sim.model.gravity.norm(), sim.model.spacing, fluid_xz(sim)));
        if let Some(t0) = keep_until {
            // Keep what the interrupted run wrote up to the checkpoint.
            let dir = folder.path();
            let keep = |t: f64| t <= t0 * (1.0 + 1e-12);
            keep_written(dir, t0, &mut diagnostics, &mut frames);
            if let (Some(tracker), Ok(old)) = (front.as_mut(), std::fs::read_to_string(dir.join(FRONT))) {
                let scale = (2.0 * tracker.gravity / tracker.column_width).sqrt();
                for line in old.lines().skip(1) {
                    if let Some((t, z)) = line.split_once(',')
                        && let (Ok(t), Ok(z)) = (t.parse::<f64>(), z.parse::<f64>())
                        && keep(t / scale)
                    {
                        tracker.front.push((t, z));
                    }
                }
            }
        }
        let energies = diagnostics
            .lines()
            .skip(1)
            .filter_map(|l| {
                let mut c = l.split(',');
                Some((c.next()?.parse().ok()?, c.nth(1)?.parse().ok()?))
            })
            .collect();
        let view = frame_view(sim);
        Self { folder, scene, frames, diagnostics, front, layer: None, energies, view }
    }

    /// Writes frame `k` of the current state.
    fn frame(&mut self, sim: &Simulation<D>, k: u64) -> anyhow::Result<()> {
        let out = &self.scene.output;
        let stem = format!("frames/frame_{k:05}");
        let p = &sim.particles;
        if out.vtk {
            let flat = |v: &[sph::math::Vector<D>]| v.iter().flat_map(|x| x.0).collect::<Vec<f64>>();
            let ids: Vec<i64> = p.id.iter().map(|&i| i as i64).collect();
            let walls: Vec<i64> = sim.wall.iter().map(|&w| w as i64).collect();
            let (position, velocity, acceleration) = (flat(&p.position), flat(&p.velocity), flat(&sim.acceleration));
            let bytes = vtk::unstructured_grid(
                &position,
                D,
                &[
                    Field::Vector("velocity", &velocity, D),
                    Field::Vector("acceleration", &acceleration, D),
                    Field::Scalar("density", &p.density),
                    Field::Scalar("pressure", &p.pressure),
                    Field::Scalar("mass", &p.mass),
                    Field::Integer("id", &ids),
                    Field::Integer("wall", &walls),
                ],
            )?;
            write_vtu_frame(&mut self.folder, &mut self.frames, &stem, sim.time, bytes)?;
        }
        if out.csv {
            self.folder.write(&format!("{stem}.csv"), particle_csv::to_string(p)?)?;
        }
        if out.text {
            self.folder.write(&format!("{stem}.txt"), particle_text::to_string(p)?)?;
        }
        if out.ply {
            let walls: Vec<f64> = sim.wall.iter().map(|&w| if w { 1.0 } else { 0.0 }).collect();
            self.folder.write(&format!("{stem}.ply"), sph::io::ply::to_bytes_with(p, &[("wall", &walls)])?)?;
        }
        #[cfg(feature = "hdf5")]
        if out.hdf5 {
            let (fluid, walls): (Vec<usize>, Vec<usize>) = (0..p.len()).partition(|&i| !sim.wall[i]);
            let frame = sph::io::hdf5::Frame {
                time: sim.time,
                box_size: sim.domain.length().0,
                units: sph::io::hdf5::Units::SI,
                run_name: self.scene.name_or("sph run"),
                particles: p,
                extra: &[],
                fluid: &fluid,
                walls: &walls,
            };
            super::run_output::write_hdf5_frame(&mut self.folder, &stem, &frame)?;
        }
        if out.png != FrameColour::None {
            let path = self.folder.record(&[&format!("{stem}.png")])?;
            self.picture(sim, &path)?;
        }
        let d = sim.diagnostics();
        self.energies.push((d.time, d.kinetic_energy));
        self.diagnostics_row(&d)?;
        self.folder.write(DIAGNOSTICS, &self.diagnostics)?;
        if let Some(tracker) = self.front.as_mut() {
            let (t, _) = tracker.record(sim.time, fluid_xz(sim));
            self.folder.write(FRONT, tracker.csv())?;
            // The slowed layer at the floor, at the frame nearest T = 2.
            let p = &sim.particles;
            let surge = (0..p.len())
                .filter(|&i| !sim.wall[i])
                .map(|i| (p.position[i][0], p.position[i][D - 1], p.velocity[i][0]));
            if let Some(layer) = tracker.floor_layer(surge)
                && self.layer.is_none_or(|(t0, _)| (t - 2.0).abs() < (t0 - 2.0).abs())
            {
                self.layer = Some((t, layer));
            }
        }
        Ok(())
    }

    fn diagnostics_row(&mut self, d: &Diagnostics<D>) -> anyhow::Result<()> {
        let mut row = String::new();
        let s = &mut row;
        for v in [d.time, d.dt, d.kinetic_energy, d.potential_energy]
            .into_iter()
            .chain(d.momentum.0)
            .chain([d.max_density_error])
        {
            push_f64(s, v);
            s.push(',');
        }
        s.push_str(&format!("{},{},{},", d.fluid_particles, d.pressure_iterations, d.divergence_iterations));
        push_f64(s, d.mean_density_error);
        s.push(',');
        push_f64(s, d.fluid_mass);
        s.push_str(&format!(",{},{}\n", d.inflow, d.removed));
        append_finite_row(&mut self.diagnostics, &row)
    }

    /// The fluid coloured by speed or pressure over the walls in grey: the
    /// plane in 2D, the side view (x, z) in 3D, x against y = 0 in 1D.
    fn picture(&self, sim: &Simulation<D>, path: &Path) -> anyhow::Result<()> {
        let p = &sim.particles;
        let by_pressure = self.scene.output.png == FrameColour::Pressure;
        let up = D - 1;
        let coords = |i: usize| (p.position[i][0], if D == 1 { 0.0 } else { p.position[i][up] });
        // In 3D, draw the far side (large y) first.
        let mut order: Vec<usize> = (0..p.len()).collect();
        if D == 3 {
            order.sort_by(|&a, &b| p.position[b][1].total_cmp(&p.position[a][1]));
        }
        let points = order
            .iter()
            .filter(|&&i| !sim.wall[i])
            .map(|&i| {
                let (x, y) = coords(i);
                (x, y, if by_pressure { p.pressure[i] } else { p.velocity[i].norm() })
            })
            .collect();
        // In 3D, the walls across the fluid's depth only (floor and end walls):
        // the front and back walls would cover the whole view.
        let (near, far) = fluid_depth_span(sim);
        let across = |i: usize| D != 3 || (near..=far).contains(&p.position[i][1]);
        let background = order.iter().filter(|&&i| sim.wall[i] && across(i)).map(|&i| coords(i)).collect();
        let plot = ColourPlot {
            title: format!("{}, t = {:.4} s", self.scene.name_or("sph run"), sim.time),
            x_label: "x (m)".into(),
            y_label: if D == 3 { "z (m)".into() } else { "y (m)".into() },
            colour_label: if by_pressure { "pressure (Pa)".into() } else { "speed (m/s)".into() },
            points,
            x_range: self.view.0,
            y_range: if D == 1 { (-0.5, 0.5) } else { self.view.1 },
            value_range: None,
            background,
        };
        Ok(colour_plot(path, &plot)?)
    }
}

/// The view of the frames, `(x range, height range)`: the extent of the walls
/// and of the fluid at the start, with a margin of 5% of the larger side (at
/// least a support radius), within the domain. Fixed for the run, so that the
/// frames play as a film.
fn frame_view<const D: usize>(sim: &Simulation<D>) -> ((f64, f64), (f64, f64)) {
    let p = &sim.particles;
    let up = D - 1;
    let (lo, hi) = (sim.domain.min(), sim.domain.max());
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for q in &p.position {
        x = (x.0.min(q[0]), x.1.max(q[0]));
        y = (y.0.min(q[up]), y.1.max(q[up]));
    }
    if x.0 >= x.1 || D == 1 {
        return ((lo[0], hi[0]), (lo[up], hi[up]));
    }
    if y.0 >= y.1 {
        y = (lo[up], hi[up]);
    }
    let margin = (0.05 * (x.1 - x.0).max(y.1 - y.0)).max(sim.model.support_radius);
    (((x.0 - margin).max(lo[0]), (x.1 + margin).min(hi[0])), ((y.0 - margin).max(lo[up]), (y.1 + margin).min(hi[up])))
}

/// The smallest and largest second coordinate (the depth of a 3D side view)
/// of the fluid.
fn fluid_depth_span<const D: usize>(sim: &Simulation<D>) -> (f64, f64) {
    let p = &sim.particles;
    let depth = (0..p.len()).filter(|&i| !sim.wall[i] && D > 1).map(|i| p.position[i][1]);
    depth.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| (lo.min(y), hi.max(y)))
}

/// The fluid's (x, height) positions, height along the last axis.
fn fluid_xz<const D: usize>(sim: &Simulation<D>) -> impl Iterator<Item = (f64, f64)> + '_ {
    let p = &sim.particles;
    (0..p.len()).filter(|&i| !sim.wall[i]).map(|i| (p.position[i][0], p.position[i][D - 1]))
}

/// `sph run` of a liquid scene on one rank: every rank steps its part, the
/// first gathers the whole state for every frame and checkpoint (in id order,
/// the same files for any number of ranks), writes them and prints.
fn run_in<const D: usize>(
    scene: &Scene,
    job: Job,
    state: Option<RunState>,
    comm: &dyn Communicator,
) -> anyhow::Result<()> {
    let Job { text, label, dir, end_time, claim, restart } = job;
    let lead = comm.rank() == 0;
    let restart_time = state.as_ref().map(|s| s.time);
    let setup = Instant::now();
    let built = match &state {
        Some(s) => Distributed::<_, D>::from_state(&comm, s, scene).map(|run| (run, s.next_frame)),
        None => Distributed::<_, D>::from_scene(&comm, scene).map(|run| (run, 0)),
    };
    let (mut run, mut next_frame) = together(comm, built.map_err(anyhow::Error::from))?;
    let checkpoint = dir.join(CHECKPOINT);
    let start = run.gather();
    // The first rank claims the run directory; the front is measured from
    // where the fluid started, before any restart.
    let opened = match &start {
        Some(whole) => open_output(scene, dir, label, claim, text, whole, restart_time).map(Some),
        None => Ok(None),
    };
    let mut output = together(comm, opened)?;
    // The last checkpoint this run can vouch for: the one it continues, then its own.
    let mut last_checkpoint = restart.filter(|&r| resolved_path(r) == resolved_path(&checkpoint)).and(restart_time);
    if let Some(whole) = &start {
        let ranks = if run.ranks() > 1 { format!(" on {} ranks", run.ranks()) } else { String::new() };
        println!(
            "sph run {label}: {D}D, {} fluid and {} wall particles, dx = {} m, H = {} m, {} kernel, c0 = {} m/s, to t = {end_time} s{ranks}, into {}",
            whole.fluid_count(),
            whole.wall_count(),
            whole.model.spacing,
            whole.model.support_radius,
            whole.model.kernel,
            significant(whole.model.eos.reference_sound_speed()),
            dir.display()
        );
        if whole.cleared > 0 {
            println!(
                "{} fluid points left out: in a mesh wall or within half a spacing of its surface and a spacing of its particles, or within 3/4 of a spacing of a box wall's particles",
                whole.cleared
            );
        }
        if !whole.bodies.is_empty() {
            use sph::bodies::BodyKind;
            let names: Vec<String> = (whole.bodies.iter())
                .map(|b| match &b.kind {
                    BodyKind::Still => format!("{} (still)", b.name),
                    BodyKind::Moving { .. } => format!("{} (moving)", b.name),
                    BodyKind::Floating(r) => format!("{} (floating, {} kg)", b.name, significant(r.mass)),
                })
                .collect();
            println!("bodies, in bodies.csv: {}", names.join(", "));
        }
        if let Some(t) = restart_time {
            println!("continuing from t = {} s, step {}", significant(t), whole.step);
        }
    }
    drop(start);
    let interval = scene.output.interval;
    let checkpoint_every = scene.output.checkpoint_every;
    // Gathers the state and writes the checkpoint (collective).
    let write_checkpoint = |output: &mut Option<Output<D>>, run: &Distributed<_, D>, next_frame: u64| {
        let whole = run.gather();
        let written = match (output.as_mut(), whole) {
            (Some(output), Some(whole)) => {
                output.folder.record(&[CHECKPOINT]).map_err(anyhow::Error::from).and_then(|path| {
                    whole.to_state(text, next_frame, end_time).write(&path).map_err(anyhow::Error::from)
                })
            }
            _ => Ok(()),
        };
        together(comm, written)
    };
    // Gathers the state and writes frame `k` (collective).
    let write_frame = |output: &mut Option<Output<D>>, run: &Distributed<_, D>, k: u64| {
        let whole = run.gather();
        let written = match (output.as_mut(), whole) {
            (Some(output), Some(whole)) => output.frame(&whole, k),
            _ => Ok(()),
        };
        together(comm, written)
    };
    let setup_s = setup.elapsed().as_secs_f64();
    let bar = if lead {
        progress::bar((end_time * 1e6).round() as u64, "µs simulated")
    } else {
        indicatif::ProgressBar::hidden()
    };
    let started = Instant::now();
    let start_time = run.sim.time;
    let start_step = run.sim.step;
    if run.sim.time <= 0.0 && next_frame == 0 {
        write_frame(&mut output, &run, 0)?;
        next_frame = 1;
    }
    let kept = (claim == Claim::Continue).then_some(dir);
    let mut probes = ProbeLog::<D>::new(scene, restart_time, kept);
    let mut bodies = BodyLog::new(&run.sim, scene, restart_time, kept);
    // Samples the probes and the bodies if due (collective).
    let mut sample = |output: &mut Option<Output<D>>, run: &Distributed<_, D>| {
        let t = run.sim.time;
        let (bodies_due, probes_due) = (bodies.due(t), probes.due(t));
        if !(bodies_due || probes_due) {
            return Ok(());
        }
        let mut written = Ok(());
        if bodies_due {
            // Every rank holds the same bodies.
            if let Some(output) = output.as_mut() {
                written = bodies.record(&run.sim, &mut output.folder);
            }
            bodies.advance(t);
        }
        if probes_due {
            let whole = run.gather();
            if let (Some(output), Some(whole), true) = (output.as_mut(), whole, written.is_ok()) {
                written = probes.record(&whole, &mut output.folder);
            }
            probes.advance(t);
        }
        together(comm, written)
    };
    sample(&mut output, &run)?;
    let mut removed = 0usize;
    while run.sim.time < end_time * (1.0 - 1e-12) {
        let report = match run.step(end_time) {
            Ok(r) => r,
            Err(e) => {
                bar.finish_and_clear();
                let kept = match last_checkpoint {
                    Some(t) => {
                        format!("; the last good checkpoint is {} (t = {} s)", checkpoint.display(), significant(t))
                    }
                    None => String::new(),
                };
                return Err(stopped(comm, format!("the run stopped: {e}{kept}")));
            }
        };
        let sim = &run.sim;
        if !report.removed.is_empty() {
            removed += report.removed.len();
            let shown: Vec<String> = report.removed.iter().take(8).map(u64::to_string).collect();
            if lead {
                bar.suspend(|| {
                    eprintln!(
                        "warning: t = {:.6} s: {} fluid particle(s) left the domain and were removed (ids {}{})",
                        sim.time,
                        report.removed.len(),
                        shown.join(", "),
                        if report.removed.len() > 8 { ", …" } else { "" }
                    )
                });
            }
        }
        let steps = sim.step - start_step;
        sample(&mut output, &run)?;
        if sim.time >= next_frame as f64 * interval * (1.0 - 1e-9) || sim.time >= end_time * (1.0 - 1e-12) {
            write_frame(&mut output, &run, next_frame)?;
            next_frame += 1;
        }
        if checkpoint_every > 0 && steps.is_multiple_of(checkpoint_every) {
            write_checkpoint(&mut output, &run, next_frame)?;
            last_checkpoint = Some(run.sim.time);
        }
        if stop_requested(comm) {
            bar.finish_and_clear();
            write_checkpoint(&mut output, &run, next_frame)?;
            let finished = output.map_or(Ok(()), |o| o.folder.finish(Status::Interrupted));
            together(comm, finished.map_err(anyhow::Error::from))?;
            return Err(stopped(
                comm,
                format!(
                    "interrupted at t = {} s, step {}: checkpoint written to {}; continue with `sph run --restart {}`",
                    significant(run.sim.time),
                    run.sim.step,
                    checkpoint.display(),
                    checkpoint.display()
                ),
            ));
        }
        run.keep_balanced(REBALANCE_ABOVE);
        bar.set_position((run.sim.time * 1e6).round() as u64);
        if steps.is_multiple_of(20) {
            let rate = steps as f64 / started.elapsed().as_secs_f64().max(1e-9);
            bar.set_message(format!("t = {:.5} s, {rate:.0} steps/s", run.sim.time));
        }
    }
    bar.finish_and_clear();
    write_checkpoint(&mut output, &run, next_frame)?;
    if let Some(output) = output.as_mut() {
        probes.plot(&mut output.folder, label)?;
        bodies.plot(&mut output.folder, label)?;
    }
    let wall_time = started.elapsed().as_secs_f64();
    let steps = run.sim.step - start_step;
    let whole = run.gather();
    let finished = match (output, whole) {
        (Some(output), Some(whole)) => {
            let notes = probes.wave_maker(scene, end_time).unwrap_or_default();
            let run = Finished { label, steps, start_time, wall_time, setup_s, removed, ranks: run.ranks(), notes };
            finish(scene, output, &whole, run)
        }
        _ => Ok(()),
    };
    together(comm, finished)
}

/// Claims the run directory and opens the output of `whole`, the gathered
/// initial (or restarted) state; the front of a restarted dam break is
/// measured from the scene's initial state.
fn open_output<'a, const D: usize>(
    scene: &'a Scene,
    dir: &Path,
    label: &str,
    claim: Claim,
    text: &str,
    whole: &Simulation<D>,
    restart_time: Option<f64>,
) -> anyhow::Result<Output<'a, D>> {
    let start_state = if restart_time.is_some() { Some(Simulation::<D>::from_scene(scene)?) } else { None };
    let folder = claim_run_folder(dir, label, claim, text)?;
    let continuing = claim == Claim::Continue;
    let mut output =
        Output::new(folder, scene, start_state.as_ref().unwrap_or(whole), restart_time.filter(|_| continuing));
    output.folder.write("scene.toml", text)?;
    Ok(output)
}

/// How a run went, for its summary.
struct Finished<'a> {
    label: &'a str,
    steps: u64,
    start_time: f64,
    wall_time: f64,
    setup_s: f64,
    removed: usize,
    ranks: usize,
    /// Lines for the summary from the probes' analyses.
    notes: String,
}

/// Prints and writes the summary of the finished run, with its state `sim`
/// gathered, and closes the run directory.
fn finish<const D: usize>(
    scene: &Scene,
    mut output: Output<D>,
    sim: &Simulation<D>,
    run: Finished,
) -> anyhow::Result<()> {
    let Finished { label, steps, start_time, wall_time, setup_s, removed, ranks, notes } = run;
    let dir = output.folder.path().to_path_buf();
    let d = sim.diagnostics();
    let incompressible = sim.model.solver.is_incompressible();
    let figures = RunFigures::of(label, sim, steps, sim.time - start_time, (wall_time, setup_s), ranks);
    let on_ranks =
        if ranks > 1 { format!(" on {ranks} ranks (the time split is the first rank's)") } else { String::new() };
    let open = if sim.model.open.is_empty() {
        String::new()
    } else {
        format!("; since t = 0, {} came in through the inlets and {} were removed in all", d.inflow, d.removed)
    };
    let mut summary = format!(
        "finished {label}: t = {:.6} s in {steps} steps, {wall_time:.1} s wall time{on_ranks}, {:.3} µs per fluid particle-step\n\
         time: {}\n\
         kinetic energy {:.6e} J, {} = {:.4}, {} fluid particles ({removed} left the domain{open}), frames in {}\n",
        sim.time,
        figures.shared.us_per_particle_step,
        time_split(&sim.timings, incompressible),
        d.kinetic_energy,
        if incompressible { "max compression max(ρ/ρ₀ − 1, 0)" } else { "max |ρ/ρ₀ − 1|" },
        d.max_density_error,
        d.fluid_particles,
        dir.join("frames").display(),
    );
    if incompressible {
        summary.push_str(&format!(
            "{} solver: {:.2} density-solve and {:.2} divergence-solve iterations per step, {} solves stopped at max_iterations, mean compression {:.2e}\n",
            sim.model.solver,
            figures.mean_pressure_iterations,
            figures.mean_divergence_iterations,
            sim.solve_stats.unconverged,
            d.mean_density_error
        ));
    }
    if let Some(tracker) = &output.front {
        let png = output.folder.record(&["front.png"])?;
        tracker.plot(&png, label)?;
        if tracker.has_experiment() {
            let rows = tracker.comparison(2.5);
            summary.push_str(
                "surge front against Koshizuka & Oka (1996), T = t√(2g/a) ≤ 2.5:\n      T   Z exp   Z sph   deviation\n",
            );
            for (t, ze, zs, dev) in &rows {
                summary.push_str(&format!("  {t:5.3}  {ze:6.3}  {zs:6.3}  {:+8.1}%\n", 100.0 * dev));
            }
            let worst = rows.iter().map(|r| r.3.abs()).fold(0.0, f64::max);
            summary.push_str(&format!("largest deviation {:.1}% (front.csv, front.png)\n", 100.0 * worst));
        } else {
            summary.push_str(&format!(
                "surge front in front.csv, front.png: no experimental data for a column of aspect {:.3} (Koshizuka & Oka measured aspect 2)\n",
                tracker.aspect
            ));
        }
        if let Some((t, layer)) = output.layer {
            summary.push_str(&format!(
                "slowed layer at the floor at T = {t:.2}: {} rows below 90% of the stream's {:.3} m/s, the bottom row at {:.0}% (walls: {})\n",
                layer.rows,
                layer.speed,
                100.0 * layer.bottom_fraction,
                if sim.model.no_slip { "no-slip" } else { "free slip" }
            ));
        }
        let glued = clinging(&sim.domain, &sim.particles.position, &sim.wall, sim.model.support_radius);
        summary.push_str(&format!("fluid particles clinging to a wall away from the fluid: {}\n", glued.len()));
    }
    summary.push_str(&analyses(scene, sim, &output.energies));
    if let Some((text, charts)) = channel_report(scene, sim, &output.diagnostics) {
        summary.push_str(&text);
        let png = output.folder.record(&["channel.png"])?;
        sph::plot::line_charts(&png, &charts, 2)?;
    }
    summary.push_str(&notes);
    print!("{summary}");
    output.folder.write("summary.txt", &summary)?;
    output.folder.write("summary.json", format!("{}\n", figures.json()))?;
    output.folder.finish(Status::Finished)?;
    Ok(())
}

/// The channel of `analysis.channel_section`: the final profile across the
/// first inlet's channel against plane Poiseuille flow, and the fluid's mass
/// over the run, as summary lines and two charts.
fn channel_report<const D: usize>(
    scene: &Scene,
    sim: &Simulation<D>,
    diagnostics: &str,
) -> Option<(String, [sph::plot::LineChart; 2])> {
    let (section, inlet) = (scene.analysis.channel_section?, sim.model.open.inlets.first()?);
    let (m, p) = (&sim.model, &sim.particles);
    // Across the plates: the inlet's narrowest transverse extent.
    let axis = inlet.axis;
    let across = (0..D)
        .filter(|&k| k != axis)
        .min_by(|&a, &b| (inlet.max[a] - inlet.min[a]).total_cmp(&(inlet.max[b] - inlet.min[b])))
        .unwrap_or(0);
    let (low, width) = (inlet.min[across], inlet.max[across] - inlet.min[across]);
    let speed = inlet.velocity[axis].abs();
    let rows = (width / m.spacing).round().max(1.0) as usize;
    let samples = (0..p.len())
        .filter(|&i| !sim.wall[i] && (p.position[i][axis] - section).abs() <= m.support_radius)
        .map(|i| ((p.position[i][across] - low) / width, p.velocity[i][axis] * inlet.velocity[axis].signum()));
    let c = channel::compare_with_poiseuille(samples, rows, speed)?;
    let (name, across_name) = (sph::io::AXES[axis], sph::io::AXES[across]);
    let mut out = format!(
        "profile at {name} = {} m against Poiseuille flow 6U s(1 − s), U = {} m/s: fitted mean speed {} m/s ({:+.2}%), rows off the parabola by {:.2}% of 1.5U at most, {:.2}% rms ({} rows)\n",
        significant(section),
        significant(speed),
        significant(c.mean_speed),
        100.0 * (c.mean_speed / speed - 1.0),
        100.0 * c.largest_deviation,
        100.0 * c.rms_deviation,
        c.rows
    );
    let mut lines = diagnostics.lines();
    let column = lines.next().and_then(|h| h.split(',').position(|c| c == "fluid_mass"));
    let series: Vec<(f64, f64)> = lines
        .filter_map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            Some((cells.first()?.parse().ok()?, cells.get(column?)?.parse().ok()?))
        })
        .collect();
    let end = series.last().map_or(0.0, |r| r.0);
    let last_second = series.iter().filter(|r| r.0 >= end - 1.0 - 1e-9).map(|r| r.1);
    if let Some(spread) = channel::spread(last_second) {
        out.push_str(&format!(
            "fluid mass over the last second (t ≥ {}): spread (max − min)/mean = {:.3}%\n",
            significant(end - 1.0),
            100.0 * spread
        ));
    }
    use sph::plot::{LineChart, Series, SeriesStyle};
    let theory = (0..=40).map(|k| k as f64 / 40.0).map(|s| (s, 6.0 * s * (1.0 - s))).collect();
    let profile = LineChart {
        title: format!("profile at {name} = {} m", significant(section)),
        x_label: format!("{across_name} / D"),
        y_label: "u / U".into(),
        log_x: false,
        log_y: false,
        series: vec![
            Series { label: "Poiseuille 6 s (1 − s)".into(), points: theory, style: SeriesStyle::Line },
            Series {
                label: "sph (row means)".into(),
                points: c.row_means.iter().map(|&(s, u)| (s, u / speed)).collect(),
                style: SeriesStyle::Markers,
            },
        ],
    };
    let mass = LineChart {
        title: "fluid between the open boundaries".into(),
        x_label: "t (s)".into(),
        y_label: if D == 2 { "mass (kg/m)".into() } else { "mass (kg)".into() },
        log_x: false,
        log_y: false,
        series: vec![Series { label: "mass".into(), points: series, style: SeriesStyle::Line }],
    };
    Some((out, [profile, mass]))
}

/// The summary lines of the scene's `[analysis]` checks other than the dam break's.
fn analyses<const D: usize>(scene: &Scene, sim: &Simulation<D>, energies: &[(f64, f64)]) -> String {
    let mut out = String::new();
    let a = &scene.analysis;
    let m = &sim.model;
    let p = &sim.particles;
    let fluid = || (0..p.len()).filter(|&i| !sim.wall[i]);
    if a.hydrostatic {
        let positions: Vec<_> = fluid().map(|i| p.position[i]).collect();
        let pressures: Vec<_> = fluid().map(|i| p.pressure[i]).collect();
        let margin = 2.0 * m.support_radius;
        let bins = hydrostatic::pressure_bins(
            &positions,
            &pressures,
            m.eos.pressure(m.rest_density),
            m.gravity,
            m.rest_density,
            m.spacing,
            margin,
            6,
        );
        let ratios: Vec<String> = bins.iter().map(|b| format!("{:.4}", b.ratio)).collect();
        let worst = bins.iter().map(|b| (b.ratio - 1.0).abs()).fold(0.0, f64::max);
        let d = sim.diagnostics();
        let depth = positions.iter().map(|x| x[D - 1]).fold(f64::NEG_INFINITY, f64::max)
            - positions.iter().map(|x| x[D - 1]).fold(f64::INFINITY, f64::min)
            + m.spacing;
        let speed = fluid().map(|i| p.velocity[i].norm()).fold(0.0, f64::max);
        out.push_str(&format!(
            "pressure against ρ₀ g d in depth bins {margin:.3} m from walls and surface: {} (largest deviation {:.2}%)\n\
             at rest: largest speed {speed:.3e} m/s = {:.2e} √(g D), kinetic energy {:.3e} J\n",
            ratios.join(", "),
            100.0 * worst,
            speed / (m.gravity.norm() * depth).sqrt(),
            d.kinetic_energy
        ));
    }
    if a.taylor_green {
        let nu = m.viscosity.kinematic(m.rest_density).unwrap_or(0.0);
        let side = sim.domain.length()[0];
        if let Some((dev, t)) = taylor_green::largest_deviation(energies, nu, side) {
            out.push_str(&format!(
                "kinetic energy against exp(−16π²νt/L²), ν = {} m²/s: largest deviation {:+.2}% (t = {t:.3} s)\n",
                significant(nu),
                100.0 * dev
            ));
        }
    }
    if a.poiseuille {
        let nu = m.viscosity.kinematic(m.rest_density).unwrap_or(0.0);
        let boxes = || scene.fluid.iter().filter(|f| f.has_box());
        let low = boxes().map(|f| f.min[1]).fold(f64::INFINITY, f64::min);
        let high = boxes().map(|f| f.max[1]).fold(f64::NEG_INFINITY, f64::max);
        let samples = fluid().map(|i| (p.position[i][1] - low, p.velocity[i][0]));
        if let Some(fit) = poiseuille::fitted_viscosity(samples, m.gravity[0], high - low) {
            out.push_str(&format!(
                "viscosity fitted to the profile: {} m²/s against ν = {} m²/s ({:+.2}%)\n",
                significant(fit),
                significant(nu),
                100.0 * (fit / nu - 1.0)
            ));
        }
    }
    out
}
