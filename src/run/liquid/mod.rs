//! The liquid family in a run (WCSPH and the incompressible solvers): its
//! frames (VTU, CSV, text, PLY, HDF5, PNG) and diagnostics rows, the probes
//! and bodies sampled between frames, the dam break's surge front, and the
//! summary (in `summary`).

mod summary;

use crate::comm::Communicator;
use crate::engine::folder::{
    DIAGNOSTICS, Job, append_finite_row, claim_run_folder, keep_written, significant, write_vtu_frame,
};
use crate::engine::link::together;
use crate::engine::{self, Finished, Plan, Record, Sampler};
use crate::io::checkpoint::RunState;
use crate::io::run_folder::{Claim, RunFolder, resolved_path};
use crate::io::{csv as particle_csv, push_f64, text as particle_text};
use crate::plot::{ColourPlot, colour_plot};
use crate::run::body_log::BodyLog;
use crate::run::frame_fields;
use crate::run::probe_log::ProbeLog;
use crate::scene::{FrameColour, Scene};
use crate::simulation::{Diagnostics, Distributed, Simulation};
use crate::studies::dam_break::{FloorLayer, FrontTracker};
use anyhow::bail;
use std::path::Path;
use std::time::Instant;

/// What a run writes, frame by frame, into its folder.
struct Output<'a, const D: usize> {
    folder: RunFolder,
    scene: &'a Scene,
    /// The scene's text (for the checkpoints).
    text: &'a str,
    /// The run's name.
    label: &'a str,
    frames: Vec<(f64, String)>,
    diagnostics: String,
    front: Option<FrontTracker>,
    /// The slowed floor layer of a dam break at the frame nearest T = 2.
    layer: Option<(f64, FloorLayer)>,
    /// `(t, kinetic energy)` at each frame.
    energies: Vec<(f64, f64)>,
    /// Lines for the summary from the probes' analyses.
    notes: String,
    /// The frames' view: the walls and the fluid at the start, with a margin.
    view: ((f64, f64), (f64, f64)),
}

const FRONT: &str = "front.csv";

impl<'a, const D: usize> Output<'a, D> {
    fn new(job: &Job<'a>, folder: RunFolder, scene: &'a Scene, sim: &Simulation<D>, keep_until: Option<f64>) -> Self {
        let axes = crate::io::AXES[..D].iter().map(|a| format!("momentum_{a}")).collect::<Vec<_>>().join(",");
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
        let (text, label) = (job.text, job.label);
        Self {
            folder,
            scene,
            text,
            label,
            frames,
            diagnostics,
            front,
            layer: None,
            energies,
            view,
            notes: String::new(),
        }
    }

    /// Writes frame `k` of the current state.
    fn frame(&mut self, sim: &Simulation<D>, k: u64) -> anyhow::Result<()> {
        let out = &self.scene.output;
        let stem = format!("frames/frame_{k:05}");
        let p = &sim.particles;
        if out.vtk {
            let bytes = frame_fields::vtu(sim)?;
            write_vtu_frame(&mut self.folder, &mut self.frames, &stem, sim.time, bytes)?;
        }
        let extra = frame_fields::extra_columns(sim);
        if out.csv {
            let csv = particle_csv::to_string_with(p, &frame_fields::borrowed(&extra))?;
            self.folder.write(&format!("{stem}.csv"), csv)?;
        }
        if out.text {
            self.folder.write(&format!("{stem}.txt"), particle_text::to_string(p)?)?;
        }
        if out.ply {
            let ply = crate::io::ply::to_bytes_with(p, &frame_fields::borrowed(&extra))?;
            self.folder.write(&format!("{stem}.ply"), ply)?;
        }
        #[cfg(feature = "hdf5")]
        if out.hdf5 {
            let (fluid, walls): (Vec<usize>, Vec<usize>) = (0..p.len()).partition(|&i| !sim.wall[i]);
            let frame = crate::io::hdf5::Frame {
                time: sim.time,
                box_size: sim.domain.length().0,
                units: crate::io::hdf5::Units::SI,
                run_name: self.scene.name_or("sph run"),
                particles: p,
                extra: &[],
                fluid: &fluid,
                walls: &walls,
            };
            crate::engine::folder::write_hdf5_frame(&mut self.folder, &stem, &frame)?;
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

/// Claims the run directory and opens the output of `whole`, the gathered
/// initial (or restarted) state; the front of a restarted dam break is
/// measured from the scene's initial state.
fn open_output<'a, const D: usize>(
    scene: &'a Scene,
    job: &Job<'a>,
    whole: &Simulation<D>,
    restart_time: Option<f64>,
) -> anyhow::Result<Output<'a, D>> {
    let start_state = if restart_time.is_some() { Some(Simulation::<D>::from_scene(scene)?) } else { None };
    let folder = claim_run_folder(job.dir, job.label, job.claim, job.text)?;
    let continuing = job.claim == Claim::Continue;
    let start = start_state.as_ref().unwrap_or(whole);
    let mut output = Output::new(job, folder, scene, start, restart_time.filter(|_| continuing));
    output.folder.write("scene.toml", job.text)?;
    Ok(output)
}

impl<const D: usize> Record<Simulation<D>> for Output<'_, D> {
    fn folder(&mut self) -> &mut RunFolder {
        &mut self.folder
    }

    fn into_folder(self) -> RunFolder {
        self.folder
    }

    fn frame(&mut self, whole: &Simulation<D>, k: u64) -> anyhow::Result<()> {
        Output::frame(self, whole, k)
    }

    fn checkpoint(&self, whole: &Simulation<D>, next_frame: u64, end_time: f64) -> RunState {
        whole.to_state(self.text, next_frame, end_time)
    }

    fn finish(self, whole: &Simulation<D>, run: &Finished) -> anyhow::Result<()> {
        summary::finish(self, whole, run)
    }
}

/// What a liquid run samples between frames: its probes and its bodies.
struct Samples<'a, const D: usize> {
    scene: &'a Scene,
    probes: ProbeLog<D>,
    bodies: BodyLog,
}

impl<C: Communicator, const D: usize> Sampler<Distributed<'_, C, D>, Output<'_, D>> for Samples<'_, D> {
    fn sample(
        &mut self,
        run: &Distributed<'_, C, D>,
        output: Option<&mut Output<'_, D>>,
        comm: &dyn Communicator,
    ) -> anyhow::Result<()> {
        let t = run.sim.time;
        let (bodies_due, probes_due) = (self.bodies.due(t), self.probes.due(t));
        if !(bodies_due || probes_due) {
            return Ok(());
        }
        let mut output = output;
        let mut written = Ok(());
        if bodies_due {
            // Every rank holds the same bodies.
            if let Some(output) = output.as_mut() {
                written = self.bodies.record(&run.sim, &mut output.folder);
            }
            self.bodies.advance(t);
        }
        if probes_due {
            let whole = run.gather();
            if let (Some(output), Some(whole), true) = (output.as_mut(), whole, written.is_ok()) {
                written = self.probes.record(&whole, &mut output.folder);
            }
            self.probes.advance(t);
        }
        together(comm, written)
    }

    fn close(&mut self, output: Option<&mut Output<'_, D>>, end_time: f64) -> anyhow::Result<()> {
        if let Some(output) = output {
            self.probes.plot(&mut output.folder, output.label)?;
            self.bodies.plot(&mut output.folder, output.label)?;
            output.notes = self.probes.wave_maker(self.scene, end_time).unwrap_or_default();
        }
        Ok(())
    }
}

/// Runs a liquid scene on one rank of `comm`.
pub fn run<C: Communicator + ?Sized>(scene: &Scene, job: Job, state: Option<RunState>, comm: &C) -> anyhow::Result<()> {
    let comm = &comm as &dyn Communicator;
    match scene.dimension {
        1 => run_in::<1>(scene, job, state, comm),
        2 => run_in::<2>(scene, job, state, comm),
        3 => run_in::<3>(scene, job, state, comm),
        d => bail!("dimension {d}: expected 1, 2 or 3"),
    }
}

/// A liquid scene on one rank: every rank steps its part, the first gathers
/// the whole state for every frame and checkpoint (in id order, the same
/// files for any number of ranks), writes them and prints.
fn run_in<const D: usize>(
    scene: &Scene,
    job: Job,
    state: Option<RunState>,
    comm: &dyn Communicator,
) -> anyhow::Result<()> {
    let restart_time = state.as_ref().map(|s| s.time);
    let setup = Instant::now();
    let built = match &state {
        Some(s) => Distributed::<_, D>::from_state(&comm, s, scene).map(|run| (run, s.next_frame)),
        None => Distributed::<_, D>::from_scene(&comm, scene).map(|run| (run, 0)),
    };
    let (mut run, next_frame) = together(comm, built.map_err(anyhow::Error::from))?;
    let start = run.gather();
    // The first rank claims the run directory; the front is measured from
    // where the fluid started, before any restart.
    let opened = match &start {
        Some(whole) => open_output(scene, &job, whole, restart_time).map(Some),
        None => Ok(None),
    };
    let output = together(comm, opened)?;
    let checkpoint = job.dir.join(crate::engine::folder::CHECKPOINT);
    // The last checkpoint this run can vouch for: the one it continues.
    let last_checkpoint = job.restart.filter(|&r| resolved_path(r) == resolved_path(&checkpoint)).and(restart_time);
    if let Some(whole) = &start {
        introduce(whole, &job, restart_time, run.ranks());
    }
    drop(start);
    let kept = (job.claim == Claim::Continue).then_some(job.dir);
    let probes = ProbeLog::<D>::new(scene, restart_time, kept);
    let bodies = BodyLog::new(&run.sim, scene, restart_time, kept);
    let plan = Plan {
        dir: job.dir,
        end_time: job.end_time,
        interval: scene.output.interval,
        checkpoint_every: scene.output.checkpoint_every,
        next_frame,
        last_checkpoint,
        setup,
    };
    engine::run(&mut run, output, &mut Samples { scene, probes, bodies }, plan, comm)
}

/// The first lines of a run: the scene's particles, model and destination.
fn introduce<const D: usize>(whole: &Simulation<D>, job: &Job, restart_time: Option<f64>, ranks: usize) {
    let on_ranks = if ranks > 1 { format!(" on {ranks} ranks") } else { String::new() };
    println!(
        "sph run {}: {D}D, {} fluid and {} wall particles, dx = {} m, H = {} m, {} kernel, c0 = {} m/s, to t = {} s{on_ranks}, into {}",
        job.label,
        whole.fluid_count(),
        whole.wall_count(),
        whole.model.spacing,
        whole.model.support_radius,
        whole.model.kernel,
        significant(whole.model.eos.reference_sound_speed()),
        job.end_time,
        job.dir.display()
    );
    if whole.cleared > 0 {
        println!(
            "{} fluid points left out: in a mesh wall or within half a spacing of its surface and a spacing of its particles, or within 3/4 of a spacing of a box wall's particles",
            whole.cleared
        );
    }
    if !whole.bodies.is_empty() {
        use crate::bodies::BodyKind;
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
