//! `sph run` of a gas scene: frames (VTU, CSV, PNG), diagnostics,
//! checkpoints and restarts, and the scene's check against its exact answer
//! in the summary.

use super::figures::SharedFigures;
use super::progress;
use super::ranks::together;
use super::run_output::{
    CHECKPOINT, DIAGNOSTICS, Job, REBALANCE_ABOVE, claim_run_folder, keep_written, stop_requested, stopped,
    write_vtu_frame,
};
use anyhow::{Context, bail};
use sph::comm::Communicator;
use sph::exact::{RiemannProblem, SedovTaylor};
use sph::gas::problems::{evrard1988, gresho_chan1990, kelvin_helmholtz, lane_emden, noh, sedov_taylor, shock_tube};
use sph::gas::{GasDistributed, GasSimulation};
use sph::io::checkpoint::RunState;
use sph::io::run_folder::{Claim, RunFolder, Status, resolved_path};
use sph::io::vtk::{self, Field};
use sph::io::{csv as particle_csv, push_f64};
use sph::kernels::{Kernel, KernelVisitor};
use sph::math::Vector;
use sph::particles::Particles;
use sph::plot::{ColourPlot, LineChart, Series, SeriesStyle, colour_plot, line_charts};
use sph::scene::gas::{GasColour, GasScene, InitialGas};
use std::path::Path;
use std::time::Instant;

/// Runs a gas scene.
pub fn run(scene: &GasScene, job: Job, state: Option<RunState>, comm: &dyn Communicator) -> anyhow::Result<()> {
    struct Visit<'a> {
        scene: &'a GasScene,
        job: Job<'a>,
        state: Option<RunState>,
        comm: &'a dyn Communicator,
    }
    impl KernelVisitor for Visit<'_> {
        type Output = anyhow::Result<()>;
        fn visit<K: Kernel>(self, kernel: K) -> Self::Output {
            match self.scene.dimension {
                1 => run_in::<K, 1>(self.scene, kernel, self.job, self.state, self.comm),
                2 => run_in::<K, 2>(self.scene, kernel, self.job, self.state, self.comm),
                3 => run_in::<K, 3>(self.scene, kernel, self.job, self.state, self.comm),
                d => bail!("dimension {d}: expected 1, 2 or 3"),
            }
        }
    }
    scene.particles.kernel.visit_sharing_muller(Visit { scene, job, state, comm })
}

/// The exact answer a scene's summary compares with, where there is one.
enum Reference {
    Tube {
        exact: RiemannProblem,
        interface: f64,
        half_width: f64,
    },
    Sedov {
        solution: SedovTaylor,
        centre: Vec<f64>,
        energy: f64,
        density: f64,
    },
    Noh {
        density: f64,
    },
    Gresho,
    KelvinHelmholtz,
    /// The exact potential energy at the start.
    Evrard {
        potential_energy: f64,
    },
    Polytrope {
        star: lane_emden::Polytrope,
    },
}

impl Reference {
    fn of(scene: &GasScene) -> anyhow::Result<Self> {
        let d = scene.dimension;
        Ok(match &scene.initial {
            InitialGas::ShockTube { left, right, interface } => {
                let state = |s: &sph::scene::gas::GasStateConfig| sph::exact::GasState {
                    density: s.density,
                    velocity: s.velocity,
                    pressure: s.pressure,
                };
                let (lo, hi) = (scene.domain.min[0], scene.domain.max[0]);
                let exact = RiemannProblem::solve(state(left), state(right), scene.gas.gamma)
                    .context("the shock tube's exact solution")?;
                let x0 = interface.unwrap_or(0.5 * (lo + hi));
                // PySPH's window for Sod: 0.45 of the half-length 0.5.
                Reference::Tube { exact, interface: x0, half_width: 0.9 * (x0 - lo).min(hi - x0) }
            }
            InitialGas::Sedov { energy, centre, density, .. } => Reference::Sedov {
                solution: SedovTaylor::new(d, scene.gas.gamma).map_err(anyhow::Error::msg)?,
                centre: centre.clone().unwrap_or(vec![0.0; d]),
                energy: *energy,
                density: *density,
            },
            InitialGas::Noh { density, .. } => {
                Reference::Noh { density: noh::post_shock_density(*density, scene.gas.gamma, d) }
            }
            InitialGas::Gresho {} => Reference::Gresho,
            InitialGas::KelvinHelmholtz { .. } => Reference::KelvinHelmholtz,
            InitialGas::Evrard { mass, radius, energy } => {
                let constant = scene.gravity.as_ref().map_or(1.0, |g| g.constant());
                let sphere = evrard1988::Sphere { mass: *mass, radius: *radius, energy: *energy, constant };
                Reference::Evrard { potential_energy: sphere.potential_energy() }
            }
            InitialGas::Polytrope { mass, radius, .. } => {
                let constant = scene.gravity.as_ref().map_or(1.0, |g| g.constant());
                Reference::Polytrope { star: lane_emden::Polytrope { mass: *mass, radius: *radius, constant } }
            }
        })
    }
}

/// What a gas run writes, frame by frame, into its folder.
struct Output<'a> {
    folder: RunFolder,
    scene: &'a GasScene,
    frames: Vec<(f64, String)>,
    diagnostics: String,
    /// `(t, mode amplitude)` at each frame of a Kelvin–Helmholtz run.
    mode: Vec<(f64, f64)>,
}

const MODE: &str = "mode.csv";

impl<'a> Output<'a> {
    fn new<const D: usize>(folder: RunFolder, scene: &'a GasScene, keep_until: Option<f64>) -> Self {
        let axes = sph::io::AXES[..D].iter().map(|a| format!("momentum_{a}")).collect::<Vec<_>>().join(",");
        let central = if Self::tracks_centre(scene) { ",central_density" } else { "" };
        let mut diagnostics =
            format!("t,dt,kinetic_energy,thermal_energy,potential_energy,total_energy,{axes},particles{central}\n");
        let mut frames = Vec::new();
        let mut mode = Vec::new();
        if let Some(t0) = keep_until {
            keep_written(folder.path(), t0, &mut diagnostics, &mut frames);
            if let Ok(old) = std::fs::read_to_string(folder.path().join(MODE)) {
                mode = old
                    .lines()
                    .skip(1)
                    .filter_map(|l| l.split_once(','))
                    .filter_map(|(t, m)| Some((t.parse::<f64>().ok()?, m.parse::<f64>().ok()?)))
                    .filter(|(t, _)| *t <= t0 * (1.0 + 1e-12))
                    .collect();
            }
        }
        Self { folder, scene, frames, diagnostics, mode }
    }

    /// Writes frame `k` of the current state.
    fn frame<K: Kernel, const D: usize>(
        &mut self,
        sim: &GasSimulation<K, D>,
        k: u64,
        dt: f64,
        reference: &Reference,
    ) -> anyhow::Result<()> {
        let out = &self.scene.output;
        let stem = format!("frames/frame_{k:05}");
        let p = &sim.particles;
        if out.vtk {
            let flat = |v: &[Vector<D>]| v.iter().flat_map(|x| x.0).collect::<Vec<f64>>();
            let fixed: Vec<i64> = p.fixed.iter().map(|&f| f as i64).collect();
            let ids: Vec<i64> = p.id.iter().map(|&id| id as i64).collect();
            let (position, velocity) = (flat(&p.position), flat(&p.velocity));
            let bytes = vtk::unstructured_grid(
                &position,
                D,
                &[
                    Field::Vector("velocity", &velocity, D),
                    Field::Scalar("density", &sim.density),
                    Field::Scalar("pressure", &sim.pressure),
                    Field::Scalar("internal_energy", &p.internal_energy),
                    Field::Scalar("smoothing_length", &p.smoothing_length),
                    Field::Scalar("alpha", &sim.alpha),
                    Field::Scalar("mass", &p.mass),
                    Field::Integer("id", &ids),
                    Field::Integer("fixed", &fixed),
                ],
            )?;
            write_vtu_frame(&mut self.folder, &mut self.frames, &stem, sim.time, bytes)?;
        }
        if out.csv || out.ply || out.hdf5 {
            let table = Particles {
                position: p.position.clone(),
                velocity: p.velocity.clone(),
                mass: p.mass.clone(),
                density: sim.density.clone(),
                pressure: sim.pressure.clone(),
                id: p.id.clone(),
            };
            let extra: [(&str, &[f64]); 2] =
                [("internal_energy", &p.internal_energy), ("smoothing_length", &p.smoothing_length)];
            if out.csv {
                self.folder.write(&format!("{stem}.csv"), particle_csv::to_string_with(&table, &extra)?)?;
            }
            if out.ply {
                self.folder.write(&format!("{stem}.ply"), sph::io::ply::to_bytes_with(&table, &extra)?)?;
            }
            #[cfg(feature = "hdf5")]
            if out.hdf5 {
                use sph::io::hdf5::{Frame, Quantity, Units};
                let (fluid, walls): (Vec<usize>, Vec<usize>) = (0..p.len()).partition(|&i| !p.fixed[i]);
                let extra = [
                    (Quantity::INTERNAL_ENERGIES, &p.internal_energy[..]),
                    (Quantity::SMOOTHING_LENGTHS, &p.smoothing_length[..]),
                ];
                let frame = Frame {
                    time: sim.time,
                    box_size: sim.domain().length().0,
                    units: Units::CODE,
                    run_name: self.scene.name_or("sph run"),
                    particles: &table,
                    extra: &extra,
                    fluid: &fluid,
                    walls: &walls,
                };
                super::run_output::write_hdf5_frame(&mut self.folder, &stem, &frame)?;
            }
        }
        if out.png != GasColour::None {
            let path = self.folder.record(&[&format!("{stem}.png")])?;
            if D == 1 {
                profile(sim, reference, &path, self.scene.name_or("sph run"))?;
            } else {
                self.picture(sim, &path)?;
            }
        }
        if matches!(reference, Reference::KelvinHelmholtz) && D == 2 {
            self.mode.push((sim.time, kelvin_helmholtz::mode_amplitude(sim)));
            let mut csv = String::from("t,mode_amplitude\n");
            for (t, m) in &self.mode {
                push_f64(&mut csv, *t);
                csv.push(',');
                push_f64(&mut csv, *m);
                csv.push('\n');
            }
            self.folder.write(MODE, csv)?;
        }
        self.diagnostics_row(sim, dt)?;
        self.folder.write(DIAGNOSTICS, &self.diagnostics)?;
        Ok(())
    }

    fn diagnostics_row<K: Kernel, const D: usize>(&mut self, sim: &GasSimulation<K, D>, dt: f64) -> anyhow::Result<()> {
        let (kinetic, thermal) = sim.energies();
        let potential = sim.potential_energy();
        let mut row = String::new();
        let s = &mut row;
        for v in [sim.time, dt, kinetic, thermal, potential, kinetic + thermal + potential]
            .into_iter()
            .chain(sim.momentum().0)
        {
            push_f64(s, v);
            s.push(',');
        }
        s.push_str(&format!("{}", sim.particles.len()));
        if Self::tracks_centre(self.scene) {
            s.push(',');
            push_f64(s, lane_emden::central_density(sim));
        }
        s.push('\n');
        super::run_output::append_finite_row(&mut self.diagnostics, &row)
    }

    /// Whether the diagnostics follow the central density (a polytrope).
    fn tracks_centre(scene: &GasScene) -> bool {
        matches!(scene.initial, InitialGas::Polytrope { .. })
    }

    /// The diagnostics' columns `names`, row by row.
    fn diagnostics_columns(&self, names: &[&str]) -> Vec<Vec<f64>> {
        let mut lines = self.diagnostics.lines();
        let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
        let at: Vec<Option<usize>> = names.iter().map(|n| header.iter().position(|h| h == n)).collect();
        lines
            .map(|line| {
                let values: Vec<f64> = line.split(',').map(|v| v.parse().unwrap_or(f64::NAN)).collect();
                at.iter().map(|k| k.and_then(|k| values.get(k).copied()).unwrap_or(f64::NAN)).collect()
            })
            .collect()
    }

    /// The particles coloured by the scene's field: the plane in 2D, the
    /// slice one spacing thick through the box's centre (x, y) in 3D.
    fn picture<K: Kernel, const D: usize>(&self, sim: &GasSimulation<K, D>, path: &Path) -> anyhow::Result<()> {
        let p = &sim.particles;
        let dom = &self.scene.domain;
        let spacing = self.scene.particles.spacing;
        let centre = 0.5 * (dom.min[D - 1] + dom.max[D - 1]);
        let shown = |i: usize| D != 3 || (p.position[i][D - 1] - centre).abs() < spacing;
        let (label, value): (&str, Box<dyn Fn(usize) -> f64>) = match self.scene.output.png {
            GasColour::Pressure => ("pressure", Box::new(|i| sim.pressure[i])),
            GasColour::Speed => ("speed", Box::new(|i| p.velocity[i].norm())),
            _ => ("density", Box::new(|i| sim.density[i])),
        };
        let points =
            (0..p.len()).filter(|&i| shown(i)).map(|i| (p.position[i][0], p.position[i][1], value(i))).collect();
        let view = |k: usize| {
            let margin = if dom.is_periodic(k) { 0.0 } else { 0.1 * (dom.max[k] - dom.min[k]) };
            (dom.min[k] - margin, dom.max[k] + margin)
        };
        let plot = ColourPlot {
            title: format!("{}, t = {:.4}", self.scene.name_or("sph run"), sim.time),
            x_label: "x".into(),
            y_label: "y".into(),
            colour_label: label.into(),
            points,
            x_range: view(0),
            y_range: view(1),
            value_range: None,
            background: Vec::new(),
        };
        Ok(colour_plot(path, &plot)?)
    }
}

/// ρ, v, p and u against x (a 1D gas), with the exact solution of a shock tube.
fn profile<K: Kernel, const D: usize>(
    sim: &GasSimulation<K, D>,
    reference: &Reference,
    path: &Path,
    name: &str,
) -> anyhow::Result<()> {
    let p = &sim.particles;
    let moving: Vec<usize> = (0..p.len()).filter(|&i| !p.fixed[i]).collect();
    let values = |k: usize, i: usize| match k {
        0 => sim.density[i],
        1 => p.velocity[i][0],
        2 => sim.pressure[i],
        _ => p.internal_energy[i],
    };
    let names = ["density", "velocity", "pressure", "internal energy"];
    let gamma = sim.settings().gamma;
    let charts: Vec<LineChart> = (0..4)
        .map(|k| {
            let mut series = vec![Series {
                label: "sph".into(),
                points: moving.iter().map(|&i| (p.position[i][0], values(k, i))).collect(),
                style: SeriesStyle::Markers,
            }];
            if let Reference::Tube { exact, interface, .. } = reference {
                let (lo, hi) = (
                    moving.iter().map(|&i| p.position[i][0]).fold(f64::INFINITY, f64::min),
                    moving.iter().map(|&i| p.position[i][0]).fold(f64::NEG_INFINITY, f64::max),
                );
                let points = (0..=800)
                    .map(|s| {
                        let x = lo + (hi - lo) * s as f64 / 800.0;
                        let e = exact.at(x, sim.time, *interface);
                        (x, [e.density, e.velocity, e.pressure, e.internal_energy(gamma)][k])
                    })
                    .collect();
                series.push(Series { label: "exact".into(), points, style: SeriesStyle::Line });
            }
            LineChart {
                title: format!("{name}: {}, t = {:.4}", names[k], sim.time),
                x_label: "x".into(),
                y_label: names[k].into(),
                log_x: false,
                log_y: false,
                series,
            }
        })
        .collect();
    Ok(line_charts(path, &charts, 2)?)
}

/// `build`, with a bar (on the lead rank) over the relaxation it reports,
/// once it reports any; a signal stops the relaxation (before anything is
/// written).
fn with_relaxation_bar<T>(lead: bool, message: &str, build: impl FnOnce(&mut dyn FnMut(f64) -> bool) -> T) -> T {
    const PARTS: u64 = 1000;
    let mut bar: Option<indicatif::ProgressBar> = None;
    let built = build(&mut |fraction| {
        if lead {
            let bar = bar.get_or_insert_with(|| progress::bar(PARTS, "‰").with_message(message.to_string()));
            bar.set_position((fraction * PARTS as f64).round() as u64);
        }
        !super::signals::stop_requested()
    });
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    built
}

/// The conserved totals a run is measured against: the scene's initial
/// state's, before any restart.
struct Conserved<const D: usize> {
    energy: f64,
    momentum: Vector<D>,
}

/// Claims the run directory and opens the output of a gas run; the conserved
/// totals come from the scene's initial state (`whole` if the run starts there).
fn open_output<'a, K: Kernel, const D: usize>(
    scene: &'a GasScene,
    kernel: K,
    job: &Job,
    whole: &GasSimulation<K, D>,
    restart_time: Option<f64>,
) -> anyhow::Result<(Output<'a>, Conserved<D>)> {
    let start = match restart_time {
        Some(_) => Some(with_relaxation_bar(true, "relaxing the start again for its totals", |progress| {
            GasSimulation::<K, D>::from_scene_reporting(scene, kernel, progress)
        })?),
        None => None,
    };
    let start = start.as_ref().unwrap_or(whole);
    let conserved = Conserved { energy: start.total_energy(), momentum: start.momentum() };
    let folder = claim_run_folder(job.dir, job.label, job.claim, job.text)?;
    let continuing = job.claim == Claim::Continue;
    let mut output = Output::new::<D>(folder, scene, restart_time.filter(|_| continuing));
    output.folder.write("scene.toml", job.text)?;
    Ok((output, conserved))
}

/// `sph run` of a gas scene on one rank of `comm`: every rank steps its part,
/// the first gathers the whole gas for every frame and checkpoint (in id
/// order: the same files for any number of ranks), writes them and prints.
fn run_in<K: Kernel, const D: usize>(
    scene: &GasScene,
    kernel: K,
    job: Job,
    state: Option<RunState>,
    comm: &dyn Communicator,
) -> anyhow::Result<()> {
    let lead = comm.rank() == 0;
    // An end time on a frame's time is that frame's time to the bit, so that
    // a run stopped there and continued takes the steps of one that was not.
    let interval = scene.output.interval;
    let frames = (job.end_time / interval).round();
    let end_time =
        if (frames * interval - job.end_time).abs() <= 1e-9 * job.end_time { frames * interval } else { job.end_time };
    let restart_time = state.as_ref().map(|s| s.time);
    let setup = Instant::now();
    let built = match &state {
        Some(s) => GasDistributed::<_, K, D>::from_state(&comm, s, scene, kernel).map(|run| (run, s.next_frame, s.dt)),
        None => with_relaxation_bar(lead, "relaxing the initial condition", |progress| {
            GasDistributed::<_, K, D>::from_scene_reporting(&comm, scene, kernel, progress)
        })
        .map(|run| (run, 0, 0.0)),
    };
    let built = built.map_err(|e| match e {
        sph::gas::GasError::Interrupted => {
            anyhow::anyhow!("interrupted while relaxing the initial condition, before anything was written")
        }
        e => anyhow::Error::from(e),
    });
    let (mut run, mut next_frame, mut dt) = together(comm, built)?;
    let reference = together(comm, Reference::of(scene))?;
    let start = run.gather();
    let opened = match &start {
        Some(whole) => open_output(scene, kernel, &job, whole, restart_time).map(Some),
        None => Ok(None),
    };
    let (mut output, conserved) = together(comm, opened)?.unzip();
    let Job { text, label, dir, restart, .. } = job;
    let checkpoint = dir.join(CHECKPOINT);
    let mut last_checkpoint = restart.filter(|&r| resolved_path(r) == resolved_path(&checkpoint)).and(restart_time);
    if let Some(whole) = &start {
        let fixed = whole.particles.fixed.iter().filter(|&&f| f).count();
        let ranks = if run.ranks() > 1 { format!(" on {} ranks", run.ranks()) } else { String::new() };
        println!(
            "sph run {label}: {D}D gas, {} particles ({fixed} fixed), {} initial condition, dx = {}, {} kernel, η = {}, γ = {}, to t = {end_time:.6}{ranks}, into {}",
            whole.particles.len(),
            scene.initial.name(),
            scene.particles.spacing,
            kernel.name(),
            scene.particles.hfact,
            scene.gas.gamma,
            dir.display()
        );
        if let Some(t) = restart_time {
            println!("continuing from t = {t}, step {}", whole.steps);
        }
    }
    drop(start);
    let checkpoint_every = scene.output.checkpoint_every;
    // Gathers the gas and writes the checkpoint (collective).
    let write_checkpoint = |output: &mut Option<Output>, run: &GasDistributed<_, K, D>, next_frame: u64, dt: f64| {
        let written = match (output.as_mut(), run.gather()) {
            (Some(output), Some(whole)) => {
                output.folder.record(&[CHECKPOINT]).map_err(anyhow::Error::from).and_then(|path| {
                    whole.to_state(text, next_frame, end_time, dt).write(&path).map_err(anyhow::Error::from)
                })
            }
            _ => Ok(()),
        };
        together(comm, written)
    };
    // Gathers the gas and writes frame `k` (collective).
    let write_frame = |output: &mut Option<Output>, run: &GasDistributed<_, K, D>, k: u64, dt: f64| {
        let written = match (output.as_mut(), run.gather()) {
            (Some(output), Some(whole)) => output.frame(&whole, k, dt, &reference),
            _ => Ok(()),
        };
        together(comm, written)
    };
    let setup_s = setup.elapsed().as_secs_f64();
    let bar = if lead {
        progress::bar((end_time * 1e6).round() as u64, "µ simulated time")
    } else {
        indicatif::ProgressBar::hidden()
    };
    let started = Instant::now();
    let (start_time, start_step) = (run.gas.time, run.gas.steps);
    if run.gas.time <= 0.0 && next_frame == 0 {
        write_frame(&mut output, &run, 0, 0.0)?;
        next_frame = 1;
    }
    while run.gas.time < end_time {
        // Steps land on the frame times and on the end time exactly.
        let target = (next_frame as f64 * interval).min(end_time);
        let target = if target > run.gas.time { target } else { end_time };
        dt = match run.step(target) {
            Ok(dt) => dt,
            Err(e) => {
                bar.finish_and_clear();
                let kept = match last_checkpoint {
                    Some(t) => format!(
                        "; the last good checkpoint is {} (t = {})",
                        checkpoint.display(),
                        super::run_output::significant(t)
                    ),
                    None => String::new(),
                };
                return Err(stopped(comm, format!("the run stopped: {e}{kept}")));
            }
        };
        if run.gas.time >= target {
            write_frame(&mut output, &run, next_frame, dt)?;
            next_frame += 1;
        }
        let steps = run.gas.steps - start_step;
        if checkpoint_every > 0 && steps.is_multiple_of(checkpoint_every) {
            write_checkpoint(&mut output, &run, next_frame, dt)?;
            last_checkpoint = Some(run.gas.time);
        }
        if stop_requested(comm) {
            bar.finish_and_clear();
            write_checkpoint(&mut output, &run, next_frame, dt)?;
            let finished = output.map_or(Ok(()), |o| o.folder.finish(Status::Interrupted));
            together(comm, finished.map_err(anyhow::Error::from))?;
            return Err(stopped(
                comm,
                format!(
                    "interrupted at t = {}, step {}: checkpoint written to {}; continue with `sph run --restart {}`",
                    super::run_output::significant(run.gas.time),
                    run.gas.steps,
                    checkpoint.display(),
                    checkpoint.display()
                ),
            ));
        }
        run.keep_balanced(REBALANCE_ABOVE);
        bar.set_position((run.gas.time * 1e6).round() as u64);
        if steps.is_multiple_of(20) {
            let rate = steps as f64 / started.elapsed().as_secs_f64().max(1e-9);
            bar.set_message(format!("t = {:.5}, {rate:.0} steps/s", run.gas.time));
        }
    }
    bar.finish_and_clear();
    write_checkpoint(&mut output, &run, next_frame, dt)?;
    let wall_s = started.elapsed().as_secs_f64();
    let steps = run.gas.steps - start_step;
    let ranks = run.ranks();
    let finished = match (output, conserved, run.gather()) {
        (Some(output), Some(conserved), Some(sim)) => {
            let how = Finished { label, dir, steps, start_time, wall_s, setup_s, ranks };
            finish(&sim, &reference, output, &conserved, how)
        }
        _ => Ok(()),
    };
    together(comm, finished)
}

/// How a gas run went, for its summary.
struct Finished<'a> {
    label: &'a str,
    dir: &'a Path,
    steps: u64,
    start_time: f64,
    wall_s: f64,
    setup_s: f64,
    ranks: usize,
}

/// Prints and writes the summary of the finished run, with its gas `sim`
/// gathered, and closes the run directory.
fn finish<K: Kernel, const D: usize>(
    sim: &GasSimulation<K, D>,
    reference: &Reference,
    mut output: Output,
    conserved: &Conserved<D>,
    how: Finished,
) -> anyhow::Result<()> {
    let Finished { label, dir, steps, start_time, wall_s, setup_s, ranks } = how;
    let moving = sim.particles.fixed.iter().filter(|&&f| !f).count();
    let us = wall_s * 1e6 / (steps.max(1) as f64 * moving.max(1) as f64);
    let (kinetic, thermal) = sim.energies();
    let potential = sim.potential_energy();
    // Relative to |E|: a bound system's total is negative.
    let energy_change = (sim.total_energy() - conserved.energy) / conserved.energy.abs();
    let momentum_change = (sim.momentum() - conserved.momentum).norm();
    let on_ranks = if ranks > 1 { format!(" on {ranks} ranks") } else { String::new() };
    let mut summary = format!(
        "finished {label}: t = {:.6} in {steps} steps, {wall_s:.1} s wall time{on_ranks} ({setup_s:.1} s set-up), {us:.3} µs per particle-step\n\
         energy: kinetic {kinetic:.6e}, thermal {thermal:.6e}{}, total changed by {energy_change:+.2e} (relative); momentum changed by {momentum_change:.2e}; frames in {}\n",
        sim.time,
        if sim.settings().gravity.is_some() { format!(", potential {potential:.6e}") } else { String::new() },
        dir.join("frames").display(),
    );
    let counts = (moving, sim.particles.len() - moving);
    let shared = SharedFigures::new(label, "gas", D, counts, ranks, steps, sim.time - start_time, (wall_s, setup_s));
    let mut figures = serde_json::to_value(shared)?;
    figures["total_energy_change"] = serde_json::json!(energy_change);
    figures["momentum_change"] = serde_json::json!(momentum_change);
    check(sim, reference, &mut output, &mut summary, &mut figures)?;
    print!("{summary}");
    output.folder.write("summary.txt", &summary)?;
    output.folder.write("summary.json", format!("{figures}\n"))?;
    output.folder.finish(Status::Finished)?;
    Ok(())
}

/// The scene's check against its exact answer, into the summary and its figures.
fn check<K: Kernel, const D: usize>(
    sim: &GasSimulation<K, D>,
    reference: &Reference,
    output: &mut Output,
    summary: &mut String,
    figures: &mut serde_json::Value,
) -> anyhow::Result<()> {
    let t = sim.time;
    let mut set = |key: &str, value: f64| figures[key] = serde_json::json!(value);
    match reference {
        Reference::Tube { exact, interface, half_width } => {
            let [rho, v, p, u] = shock_tube::errors(sim, exact, *interface, *half_width);
            let plateau = shock_tube::plateau_pressure(sim, exact, *interface, 0.02 * half_width / 0.45);
            summary.push_str(&format!(
                "L1 errors against the exact solution over |x − {interface}| ≤ {half_width}: density {rho:.3e}, velocity {v:.3e}, pressure {p:.3e}, internal energy {u:.3e}\n\
                 plateau pressure {plateau:.5} against p* = {:.5} ({:+.2}%); profile.png\n",
                exact.star.pressure,
                100.0 * (plateau / exact.star.pressure - 1.0)
            ));
            for (key, value) in [("l1_density", rho), ("l1_velocity", v), ("l1_pressure", p), ("l1_internal_energy", u)]
            {
                set(key, value);
            }
            set("plateau_pressure", plateau);
            let path = output.folder.record(&["profile.png"])?;
            profile(sim, reference, &path, output.scene.name_or("sph run"))?;
        }
        Reference::Sedov { solution, centre, energy, density } => {
            let c = Vector::<D>::from_fn(|k| centre[k]);
            let dx = output.scene.particles.spacing;
            let exact = solution.shock_radius(*energy, *density, t);
            let reach = 1.5 * exact.max(dx);
            let radius = sedov_taylor::shock_radius(sim, c, 0.5 * dx, reach);
            summary.push_str(&format!(
                "shock radius (the densest shell) {radius:.4} against the Sedov–Taylor R(t) = {exact:.4} ({:+.2}%; ξ₀ = {:.4})\n",
                100.0 * (radius / exact - 1.0),
                solution.xi0
            ));
            set("shock_radius", radius);
            set("exact_shock_radius", exact);
        }
        Reference::Noh { density } => {
            let (inside, count) = noh::density_between(sim, 0.0, 0.1);
            summary.push_str(&format!(
                "density within r < 0.1: {inside:.3} over {count} particles, against {density} behind the shock ({:+.1}%)\n",
                100.0 * (inside / density - 1.0)
            ));
            set("central_density", inside);
        }
        Reference::Gresho => {
            let error = gresho_chan1990::velocity_error(sim);
            summary.push_str(&format!(
                "L1 error of v_φ within r < {}: {error:.4e} (v_φ peaks at 1)\n",
                gresho_chan1990::ERROR_RADIUS
            ));
            set("l1_azimuthal_velocity", error);
        }
        Reference::KelvinHelmholtz => {
            let rows: Vec<String> = kelvin_helmholtz::REFERENCE
                .iter()
                .filter_map(|&(tr, mr)| {
                    let &(tm, m) = output.mode.iter().min_by(|a, b| (a.0 - tr).abs().total_cmp(&(b.0 - tr).abs()))?;
                    ((tm - tr).abs() < 1e-6).then(|| format!("t = {tr}: {m:.4} (reference {mr:.4})"))
                })
                .collect();
            summary.push_str(&format!(
                "mode amplitude (McNally et al. 2012) against their converged reference: {}; mode.csv\n",
                if rows.is_empty() { "no frames at the reference times".to_string() } else { rows.join(", ") }
            ));
            if let Some(rate) = kelvin_helmholtz::growth_rate(&output.mode) {
                summary.push_str(&format!(
                    "growth rate of ln M over t ∈ [{}, {}]: {rate:.3} against the reference's {} ({:+.1}%)\n",
                    kelvin_helmholtz::GROWTH_WINDOW.0,
                    kelvin_helmholtz::GROWTH_WINDOW.1,
                    kelvin_helmholtz::REFERENCE_GROWTH_RATE,
                    100.0 * (rate / kelvin_helmholtz::REFERENCE_GROWTH_RATE - 1.0)
                ));
                set("growth_rate", rate);
            }
            if let Some(&(_, m)) = output.mode.last() {
                set("mode_amplitude", m);
            }
        }
        Reference::Evrard { potential_energy } => {
            let rows = output.diagnostics_columns(&[
                "t",
                "kinetic_energy",
                "thermal_energy",
                "potential_energy",
                "total_energy",
            ]);
            if let Some(first) = rows.first().filter(|r| r[0] == 0.0) {
                let w0 = first[3];
                summary.push_str(&format!(
                    "potential energy at t = 0: {w0:.5} against −2GM²/(3R) = {potential_energy:.5} ({:+.2}%, the softening's and the lattice's share); energies.png\n",
                    100.0 * (w0 / potential_energy - 1.0)
                ));
                set("initial_potential_energy", w0);
                set("exact_potential_energy", *potential_energy);
            }
            let path = output.folder.record(&["energies.png"])?;
            let (mass, radius) = match output.scene.initial {
                InitialGas::Evrard { mass, radius, .. } => (mass, radius),
                _ => (1.0, 1.0),
            };
            // The reference is for M = R = G = 1: scaled by G M²/R and the dynamical time.
            let unit = -1.5 * potential_energy;
            let time = (radius.powi(3) / (unit * radius / mass)).sqrt();
            energy_chart(&rows, &path, output.scene.name_or("sph run"), unit, time)?;
        }
        Reference::Polytrope { star } => {
            let rows = output.diagnostics_columns(&["t", "central_density"]);
            let first = rows.iter().find(|r| r[0] == 0.0).map(|r| r[1]);
            if let Some(rho0) = first {
                let worst = rows.iter().map(|r| (r[1] / rho0 - 1.0).abs()).fold(0.0, f64::max);
                let t_dyn = star.dynamical_time();
                summary.push_str(&format!(
                    "central density: {rho0:.5} at t = 0 (exact ρ_c = {:.5}), {:.5} now; the largest change over the frames {:.2}% in {:.2} dynamical times; central_density.png\n",
                    star.central_density(),
                    lane_emden::central_density(sim),
                    100.0 * worst,
                    (t - rows[0][0]) / t_dyn,
                ));
                set("initial_central_density", rho0);
                set("central_density", lane_emden::central_density(sim));
                set("central_density_change_max", worst);
            }
            let path = output.folder.record(&["central_density.png"])?;
            let chart = LineChart {
                title: format!("{}: central density", output.scene.name_or("sph run")),
                x_label: "t / t_dyn".into(),
                y_label: "ρ(centre) / ρ(centre, t = 0)".into(),
                log_x: false,
                log_y: false,
                series: vec![Series {
                    label: "sph".into(),
                    points: rows.iter().map(|r| (r[0] / star.dynamical_time(), r[1] / first.unwrap_or(1.0))).collect(),
                    style: SeriesStyle::Line,
                }],
            };
            sph::plot::line_chart(&path, &chart)?;
        }
    }
    Ok(())
}

/// The kinetic, thermal, potential and total energies against time, with
/// the 1D reference's three (energies in `unit`, times in `time`).
fn energy_chart(rows: &[Vec<f64>], path: &Path, name: &str, unit: f64, time: f64) -> anyhow::Result<()> {
    let mut series: Vec<Series> = ["kinetic", "thermal", "potential", "total"]
        .iter()
        .enumerate()
        .map(|(k, label)| Series {
            label: (*label).into(),
            points: rows.iter().map(|r| (r[0], r[k + 1])).collect(),
            style: SeriesStyle::Line,
        })
        .collect();
    let reference = &evrard1988::REFERENCE_ENERGIES;
    for (k, label) in ["kinetic", "thermal", "potential"].iter().enumerate() {
        let value = |e: &(f64, f64, f64, f64)| [e.1, e.2, e.3][k];
        series.push(Series {
            label: format!("{label}, 1D reference (Shadowfax)"),
            points: reference.iter().map(|e| (e.0 * time, value(e) * unit)).collect(),
            style: SeriesStyle::Markers,
        });
    }
    let chart = LineChart {
        title: format!("{name}: energies"),
        x_label: "t".into(),
        y_label: "energy".into(),
        log_x: false,
        log_y: false,
        series,
    };
    Ok(sph::plot::line_chart(path, &chart)?)
}
