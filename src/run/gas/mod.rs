//! The gas family in a run: its frames (VTU, CSV, PLY, HDF5, PNG) and
//! diagnostics rows, the Kelvin–Helmholtz mode between frames, and the
//! summary against the scene's exact answer (in `summary`).

mod summary;

use crate::comm::Communicator;
use crate::engine::folder::{DIAGNOSTICS, Job, claim_run_folder, keep_written, write_vtu_frame};
use crate::engine::link::together;
use crate::engine::{self, Finished, NoSamples, Plan, Record, progress};
use crate::gas::problems::{kelvin_helmholtz, lane_emden};
use crate::gas::{GasDistributed, GasSimulation, GatheredGas};
use crate::io::checkpoint::RunState;
use crate::io::run_folder::{Claim, RunFolder, resolved_path};
use crate::io::{csv as particle_csv, push_f64};
use crate::kernels::{Kernel, KernelVisitor};
use crate::particles::Particles;
use crate::plot::{ColourPlot, LineChart, Series, SeriesStyle, colour_plot, line_charts};
use crate::run::frame_fields;
use crate::scene::gas::{GasColour, GasScene, InitialGas};
use anyhow::bail;
use std::path::Path;
use std::time::Instant;
use summary::{Conserved, Reference};

/// Runs a gas scene.
pub fn run<C: Communicator + ?Sized>(
    scene: &GasScene,
    job: Job,
    state: Option<RunState>,
    comm: &C,
) -> anyhow::Result<()> {
    let comm = &comm as &dyn Communicator;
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

/// What a gas run writes, frame by frame, into its folder.
struct Output<'a, const D: usize> {
    folder: RunFolder,
    scene: &'a GasScene,
    /// The scene's text (for the checkpoints).
    text: &'a str,
    /// The run's name.
    label: &'a str,
    /// The exact answer the summary compares with.
    reference: Reference,
    /// The totals of the scene's initial state.
    conserved: Conserved<D>,
    frames: Vec<(f64, String)>,
    diagnostics: String,
    /// `(t, mode amplitude)` at each frame of a Kelvin–Helmholtz run.
    mode: Vec<(f64, f64)>,
}

const MODE: &str = "mode.csv";

impl<'a, const D: usize> Output<'a, D> {
    fn new(
        job: &Job<'a>,
        folder: RunFolder,
        scene: &'a GasScene,
        (reference, conserved): (Reference, Conserved<D>),
        keep_until: Option<f64>,
    ) -> Self {
        let axes = crate::io::AXES[..D].iter().map(|a| format!("momentum_{a}")).collect::<Vec<_>>().join(",");
        let central = if Self::tracks_centre(scene) { ",central_density" } else { "" };
        // The last span's substeps, particle updates per unit time, and each bin's particles at its start.
        let bins: String = (0..scene.gas.time_bins).map(|k| format!(",bin_{k}")).collect();
        let mut diagnostics = format!(
            "t,dt,kinetic_energy,thermal_energy,potential_energy,total_energy,{axes},particles{central},substeps,updates_per_time{bins}\n"
        );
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
        let (text, label) = (job.text, job.label);
        Self { folder, scene, text, label, reference, conserved, frames, diagnostics, mode }
    }

    /// Writes frame `k` of the current state.
    fn frame<K: Kernel>(&mut self, sim: &GasSimulation<K, D>, k: u64, dt: f64) -> anyhow::Result<()> {
        let out = &self.scene.output;
        let stem = format!("frames/frame_{k:05}");
        let p = &sim.particles;
        if out.vtk {
            let bytes = frame_fields::vtu(sim)?;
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
            let columns = frame_fields::extra_columns(sim);
            let extra = frame_fields::borrowed(&columns);
            if out.csv {
                self.folder.write(&format!("{stem}.csv"), particle_csv::to_string_with(&table, &extra)?)?;
            }
            if out.ply {
                self.folder.write(&format!("{stem}.ply"), crate::io::ply::to_bytes_with(&table, &extra)?)?;
            }
            #[cfg(feature = "hdf5")]
            if out.hdf5 {
                use crate::io::hdf5::{Frame, Quantity, Units};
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
                crate::engine::folder::write_hdf5_frame(&mut self.folder, &stem, &frame)?;
            }
        }
        if out.png != GasColour::None {
            let path = self.folder.record(&[&format!("{stem}.png")])?;
            if D == 1 {
                profile(sim, &self.reference, &path, self.scene.name_or("sph run"))?;
            } else {
                self.picture(sim, &path)?;
            }
        }
        if matches!(self.reference, Reference::KelvinHelmholtz) && D == 2 {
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

    fn diagnostics_row<K: Kernel>(&mut self, sim: &GasSimulation<K, D>, dt: f64) -> anyhow::Result<()> {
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
        let span = &sim.last_span;
        s.push_str(&format!(",{}", span.substeps));
        s.push(',');
        push_f64(s, if dt > 0.0 { span.updates as f64 / dt } else { 0.0 });
        for k in 0..sim.settings().time_bins as usize {
            s.push_str(&format!(",{}", span.occupancy.get(k).copied().unwrap_or(0)));
        }
        s.push('\n');
        crate::engine::folder::append_finite_row(&mut self.diagnostics, &row)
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
    fn picture<K: Kernel>(&self, sim: &GasSimulation<K, D>, path: &Path) -> anyhow::Result<()> {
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
        !crate::interrupt::stop_requested()
    });
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    built
}

/// Claims the run directory and opens the output of a gas run; the conserved
/// totals come from the scene's initial state (`whole` if the run starts there).
fn open_output<'a, K: Kernel, const D: usize>(
    scene: &'a GasScene,
    kernel: K,
    job: &Job<'a>,
    whole: &GasSimulation<K, D>,
    restart_time: Option<f64>,
) -> anyhow::Result<Output<'a, D>> {
    let reference = Reference::of(scene)?;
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
    let mut output = Output::new(job, folder, scene, (reference, conserved), restart_time.filter(|_| continuing));
    output.folder.write("scene.toml", job.text)?;
    Ok(output)
}

impl<K: Kernel, const D: usize> Record<GatheredGas<K, D>> for Output<'_, D> {
    fn folder(&mut self) -> &mut RunFolder {
        &mut self.folder
    }

    fn into_folder(self) -> RunFolder {
        self.folder
    }

    fn frame(&mut self, whole: &GatheredGas<K, D>, k: u64) -> anyhow::Result<()> {
        Output::frame(self, &whole.gas, k, whole.dt)
    }

    fn checkpoint(&self, whole: &GatheredGas<K, D>, next_frame: u64, end_time: f64) -> RunState {
        whole.gas.to_state(self.text, next_frame, end_time, whole.dt)
    }

    fn finish(self, whole: &GatheredGas<K, D>, run: &Finished) -> anyhow::Result<()> {
        summary::finish(self, &whole.gas, run)
    }
}

/// A gas scene on one rank of `comm`: every rank steps its part, the first
/// gathers the whole gas for every frame and checkpoint (in id order: the
/// same files for any number of ranks), writes them and prints.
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
    let job = Job { end_time, ..job };
    let restart_time = state.as_ref().map(|s| s.time);
    let setup = Instant::now();
    let built = match &state {
        Some(s) => GasDistributed::<_, K, D>::from_state(&comm, s, scene, kernel).map(|run| (run, s.next_frame)),
        None => with_relaxation_bar(lead, "relaxing the initial condition", |progress| {
            GasDistributed::<_, K, D>::from_scene_reporting(&comm, scene, kernel, progress)
        })
        .map(|run| (run, 0)),
    };
    let built = built.map_err(|e| match e {
        crate::gas::GasError::Interrupted => {
            anyhow::anyhow!("interrupted while relaxing the initial condition, before anything was written")
        }
        e => anyhow::Error::from(e),
    });
    let (mut run, next_frame) = together(comm, built)?;
    let start = run.gather();
    let opened = match &start {
        Some(whole) => open_output(scene, kernel, &job, whole, restart_time).map(Some),
        None => Ok(None),
    };
    let output = together(comm, opened)?;
    let checkpoint = job.dir.join(crate::engine::folder::CHECKPOINT);
    let last_checkpoint = job.restart.filter(|&r| resolved_path(r) == resolved_path(&checkpoint)).and(restart_time);
    if let Some(whole) = &start {
        let fixed = whole.particles.fixed.iter().filter(|&&f| f).count();
        let ranks = if run.ranks() > 1 { format!(" on {} ranks", run.ranks()) } else { String::new() };
        println!(
            "sph run {}: {D}D gas, {} particles ({fixed} fixed), {} initial condition, dx = {}, {} kernel, η = {}, γ = {}, to t = {end_time:.6}{ranks}, into {}",
            job.label,
            whole.particles.len(),
            scene.initial.name(),
            scene.particles.spacing,
            kernel.name(),
            scene.particles.hfact,
            scene.gas.gamma,
            job.dir.display()
        );
        if let Some(t) = restart_time {
            println!("continuing from t = {t}, step {}", whole.steps);
        }
    }
    drop(start);
    let plan = Plan {
        dir: job.dir,
        end_time,
        interval,
        checkpoint_every: scene.output.checkpoint_every,
        next_frame,
        last_checkpoint,
        setup,
    };
    engine::run(&mut run, output, &mut NoSamples, plan, comm)
}
