//! Timings of a scene's solver without output: the median step (`sph bench
//! step`, liquid or gas), a whole run to its end time (`sph bench run`,
//! liquid) and the gravity tree (`sph bench gravity`), written to `out` as
//! text or as one JSON object. Generic over `out`, so that the solvers are
//! compiled where a program calls them, not in the library itself.

use super::figures::{RunFigures, percentages, seconds_by_part, time_split};
use crate::engine::progress;
use crate::gas::GasSimulation;
use crate::kernels::{Kernel, KernelVisitor};
use crate::math::Vector;
use crate::scene::{GasScene, Scene, is_gas_scene, load_text};
use crate::simulation::Simulation;
use anyhow::{Context, bail};
use std::io::Write;
use std::time::Instant;

/// What `sph bench step` times.
#[derive(Clone, Debug)]
pub struct StepArgs {
    /// A built-in scene or a scene file.
    pub scene: String,
    /// The particle spacing instead of the scene's.
    pub spacing: Option<f64>,
    /// The steps timed (the median is reported).
    pub steps: u64,
    /// One JSON object instead of text.
    pub json: bool,
}

/// What `sph bench run` runs.
#[derive(Clone, Debug)]
pub struct RunArgs {
    /// A built-in scene or a scene file.
    pub scene: String,
    /// Scene keys overridden by their TOML paths (`KEY=VALUE`).
    pub set: Vec<String>,
    /// The simulated time to reach instead of the scene's end time.
    pub end_time: Option<f64>,
    /// One JSON object (the keys of summary.json) instead of text.
    pub json: bool,
}

/// What `sph bench gravity` measures.
#[derive(Clone, Debug)]
pub struct GravityArgs {
    /// Particles of a Plummer sphere (scale radius 1, mass 1, G = 1, seeded).
    pub n: u64,
    /// The tree's opening angle.
    pub theta: f64,
    /// The softening support H of every particle (cubic-spline kernel), in scale radii.
    pub support: f64,
    /// Tree builds and walks timed (the median is reported).
    pub repeats: u64,
    /// One JSON object instead of text.
    pub json: bool,
}

/// The median of `v` (NaN if empty).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Fails with "interrupted" (and `what` was done) once a stop was requested.
fn check(what: impl FnOnce() -> String) -> anyhow::Result<()> {
    if crate::interrupt::stop_requested() {
        bail!("interrupted: {}", what());
    }
    Ok(())
}

/// A bar over `len` units, hidden for JSON output.
fn bar(json: bool, len: u64, unit: &str) -> indicatif::ProgressBar {
    if json { indicatif::ProgressBar::hidden() } else { progress::bar(len, unit) }
}

/// `sph bench step`: the median wall time of a step of a liquid or gas scene.
pub fn step(args: &StepArgs, out: &mut impl Write) -> anyhow::Result<()> {
    let (text, _) = load_text(&args.scene)?;
    if is_gas_scene(&text) {
        let set: Vec<String> = args.spacing.map(|dx| format!("particles.spacing={dx}")).into_iter().collect();
        let (scene, _) = GasScene::load_with(&args.scene, &set).context("--spacing")?;
        return gas_step(args, &scene, out);
    }
    let (scene, _) = Scene::load(&args.scene)?;
    let scene = match args.spacing {
        Some(dx) => scene.with_spacing(dx, &args.scene).context("--spacing")?,
        None => scene,
    };
    match scene.dimension {
        1 => step_in::<1>(args, &scene, out),
        2 => step_in::<2>(args, &scene, out),
        3 => step_in::<3>(args, &scene, out),
        d => bail!("dimension {d}"),
    }
}

fn step_in<const D: usize>(args: &StepArgs, scene: &Scene, out: &mut impl Write) -> anyhow::Result<()> {
    let mut sim = Simulation::<D>::from_scene(scene)?;
    let (fluid, walls) = (sim.fluid_count(), sim.wall_count());
    // One step first: it builds the rates of the initial state.
    sim.step(f64::INFINITY)?;
    let bar = bar(args.json, args.steps, "steps");
    let mut samples: Vec<[f64; 5]> = Vec::new();
    for done in 0..args.steps {
        if let Err(e) = check(|| format!("after {done} of {} steps", args.steps)) {
            bar.finish_and_clear();
            return Err(e);
        }
        let before = sim.timings;
        let start = Instant::now();
        sim.step(f64::INFINITY)?;
        let total = start.elapsed().as_secs_f64();
        let t = sim.timings;
        samples.push([
            total,
            t.search - before.search,
            t.density - before.density,
            t.forces - before.forces,
            t.integrate - before.integrate,
        ]);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let column = |k: usize| median(samples.iter().map(|s| s[k] * 1e3).collect());
    let (step_ms, search, density, forces, integrate) = (column(0), column(1), column(2), column(3), column(4));
    let per_particle = step_ms * 1e3 / fluid.max(1) as f64;
    let threads = rayon::current_num_threads();
    let name = scene.name_or(&args.scene);
    let error = sim.diagnostics().max_density_error;
    if args.json {
        let json = serde_json::json!({
            "scene": name, "dim": D, "fluid_particles": fluid, "boundary_particles": walls, "threads": threads,
            "steps": args.steps, "step_ms": step_ms, "us_per_particle_step": per_particle, "search_ms": search,
            "density_ms": density, "forces_ms": forces, "integrate_ms": integrate,
        });
        writeln!(out, "{json}")?;
    } else {
        writeln!(
            out,
            "sph bench step {name}: {D}D, {fluid} fluid + {walls} wall particles, dx = {} m, H/dx = {}, {threads} threads, {} steps",
            sim.model.spacing, scene.particles.support_ratio, args.steps
        )?;
        writeln!(out, "step {step_ms:.3} ms (median), {per_particle:.4} µs per fluid particle-step")?;
        writeln!(
            out,
            "  search {search:.3} ms, density {density:.3} ms, forces {forces:.3} ms, integration {integrate:.3} ms (medians)"
        )?;
        writeln!(out, "  max |ρ/ρ₀ − 1| after the steps: {error:.4}")?;
    }
    Ok(())
}

/// `sph bench step` of a gas scene: the median wall time of a step.
fn gas_step(args: &StepArgs, scene: &GasScene, out: &mut impl Write) -> anyhow::Result<()> {
    struct Visit<'a, W>(&'a StepArgs, &'a GasScene, &'a mut W);
    impl<W: Write> KernelVisitor for Visit<'_, W> {
        type Output = anyhow::Result<()>;
        fn visit<K: Kernel>(self, kernel: K) -> Self::Output {
            match self.1.dimension {
                1 => gas_step_in::<K, 1>(self.0, self.1, kernel, self.2),
                2 => gas_step_in::<K, 2>(self.0, self.1, kernel, self.2),
                3 => gas_step_in::<K, 3>(self.0, self.1, kernel, self.2),
                d => bail!("dimension {d}"),
            }
        }
    }
    scene.particles.kernel.visit_sharing_muller(Visit(args, scene, out))
}

fn gas_step_in<K: Kernel, const D: usize>(
    args: &StepArgs,
    scene: &GasScene,
    kernel: K,
    out: &mut impl Write,
) -> anyhow::Result<()> {
    let setup = Instant::now();
    let mut sim = GasSimulation::<K, D>::from_scene(scene, kernel)?;
    let setup_s = setup.elapsed().as_secs_f64();
    let moving = sim.particles.fixed.iter().filter(|&&f| !f).count();
    let bar = bar(args.json, args.steps, "steps");
    let mut samples = Vec::new();
    for done in 0..args.steps {
        if let Err(e) = check(|| format!("after {done} of {} steps", args.steps)) {
            bar.finish_and_clear();
            return Err(e);
        }
        let start = Instant::now();
        sim.step(f64::INFINITY)?;
        samples.push(start.elapsed().as_secs_f64() * 1e3);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let step_ms = median(samples);
    let per_particle = step_ms * 1e3 / moving.max(1) as f64;
    let threads = rayon::current_num_threads();
    let name = scene.name_or(&args.scene);
    if args.json {
        let json = serde_json::json!({
            "scene": name, "dim": D, "particles": sim.particles.len(), "moving_particles": moving,
            "threads": threads, "steps": args.steps, "step_ms": step_ms, "us_per_particle_step": per_particle,
            "setup_s": setup_s,
            "time_s": seconds_by_part(&sim.timings.parts(sim.settings().gravity.is_some())),
        });
        writeln!(out, "{json}")?;
    } else {
        writeln!(
            out,
            "sph bench step {name}: {D}D gas, {moving} moving of {} particles, dx = {}, {} kernel, η = {}, {threads} threads, {} steps ({setup_s:.1} s set-up)",
            sim.particles.len(),
            scene.particles.spacing,
            kernel.name(),
            scene.particles.hfact,
            args.steps
        )?;
        writeln!(out, "step {step_ms:.3} ms (median), {per_particle:.4} µs per particle-step")?;
        writeln!(out, "time: {}", percentages(&sim.timings.parts(sim.settings().gravity.is_some())))?;
    }
    Ok(())
}

/// `sph bench run`: a liquid scene run to its end time without output, timed.
pub fn run(args: &RunArgs, out: &mut impl Write) -> anyhow::Result<()> {
    let (text, _) = load_text(&args.scene)?;
    if is_gas_scene(&text) {
        bail!(
            "{} is a gas scene: `sph bench run` runs liquid scenes; time a gas with `sph bench step --scene {}`, or run it with `sph run {}` (summary.json has its timings)",
            args.scene,
            args.scene,
            args.scene
        );
    }
    let (scene, _) = Scene::load_with(&args.scene, &args.set)?;
    if !args.json {
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
    }
    match scene.dimension {
        1 => bench_run_in::<1>(args, &scene, out),
        2 => bench_run_in::<2>(args, &scene, out),
        3 => bench_run_in::<3>(args, &scene, out),
        d => bail!("dimension {d}"),
    }
}

fn bench_run_in<const D: usize>(args: &RunArgs, scene: &Scene, out: &mut impl Write) -> anyhow::Result<()> {
    let end_time = args.end_time.unwrap_or(scene.end_time);
    let setup = Instant::now();
    let mut sim = Simulation::<D>::from_scene(scene)?;
    let setup_s = setup.elapsed().as_secs_f64();
    let name = scene.name_or(&args.scene).to_string();
    if !args.json {
        writeln!(
            out,
            "sph bench run {name}: {D}D, {} solver, {} fluid + {} wall particles, dx = {} m, to t = {end_time} s, {} threads",
            sim.model.solver,
            sim.fluid_count(),
            sim.wall_count(),
            sim.model.spacing,
            rayon::current_num_threads()
        )?;
    }
    let bar = bar(args.json, (end_time * 1e6).round() as u64, "µs simulated");
    let start = Instant::now();
    while sim.time < end_time * (1.0 - 1e-12) {
        if let Err(e) = sim.step(end_time) {
            bar.finish_and_clear();
            bail!("the run stopped: {e}");
        }
        bar.set_position((sim.time * 1e6).round() as u64);
        if crate::interrupt::stop_requested() {
            bar.finish_and_clear();
            bail!("interrupted at t = {} s, step {}", sim.time, sim.step);
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let figures = RunFigures::of(&name, &sim, sim.step, sim.time, (wall_s, setup_s), 1);
    if args.json {
        writeln!(out, "{}", figures.json())?;
        return Ok(());
    }
    let (f, s) = (&figures.shared, &figures);
    writeln!(
        out,
        "{} steps to t = {:.6} s in {:.2} s ({:.2} s set-up), mean dt {:.3e} s, {:.3} µs per fluid particle-step",
        f.steps, f.sim_time, f.wall_s, f.setup_s, f.mean_dt, f.us_per_particle_step
    )?;
    writeln!(out, "time: {}", time_split(&sim.timings, sim.model.solver.is_incompressible()))?;
    if sim.model.solver.is_incompressible() {
        writeln!(
            out,
            "iterations per step: {:.2} density solve, {:.2} divergence solve; {} solves stopped at max_iterations",
            s.mean_pressure_iterations, s.mean_divergence_iterations, sim.solve_stats.unconverged
        )?;
    }
    writeln!(out, "density error at the end: max {:.3e}, mean {:.3e}", s.max_density_error, s.mean_density_error)?;
    Ok(())
}

/// The most particles whose direct sum is timed whole; above it, the direct sum
/// runs for [`DIRECT_SAMPLE`] of them and its time is scaled by N².
const DIRECT_WHOLE: usize = 50_000;
/// Particles of the direct sum's sample above [`DIRECT_WHOLE`].
const DIRECT_SAMPLE: usize = 2_000;

/// `sph bench gravity`: the tree's time and its force errors against direct summation on a Plummer sphere.
pub fn gravity(args: &GravityArgs, out: &mut impl Write) -> anyhow::Result<()> {
    use crate::gravity::{Softening, Tree, direct, relative_errors};
    if !(args.theta.is_finite() && (0.0..=2.0).contains(&args.theta)) {
        bail!("--theta {}: expected an opening angle in [0, 2]", crate::io::format_f64(args.theta));
    }
    crate::limits::check_memory("the gravity benchmark", 200 * args.n, format!("lower --n (now {})", args.n))?;
    // About 20 µs a particle and a thread for a build and walk at 10⁶: an hour at this bound on 2 threads.
    const MAX_WALKS: u64 = 300_000_000;
    if args.n.saturating_mul(args.repeats) > MAX_WALKS {
        bail!(
            "--n {} with --repeats {} walks the tree {:.1e} times, more than the {MAX_WALKS:.0e} (about an hour) sph bench gravity runs: lower --repeats or --n",
            args.n,
            args.repeats,
            args.n as f64 * args.repeats as f64
        );
    }
    let n = usize::try_from(args.n).context("--n does not fit this machine's addresses")?;
    let x = crate::setup::plummer_sphere(n, crate::setup::DEFAULT_SEED);
    let m = vec![1.0 / n as f64; n];
    let h = vec![args.support; n];
    let softening = Softening::new(crate::kernels::bspline::Cubic);
    let mut times = Vec::new();
    let mut field = None;
    for done in 0..args.repeats {
        check(|| format!("after {done} of {} repeats", args.repeats))?;
        let start = Instant::now();
        let tree = Tree::new(&x, &m, &h);
        let result = tree.field(&softening, 1.0, args.theta);
        times.push(start.elapsed().as_secs_f64() * 1e3);
        field = Some((result, tree));
    }
    let ((a, _), tree) = field.context("at least one repeat")?;
    let nodes = tree.node_count();
    let tree_ms = median(times);
    // The sums' work, counted by a separate walk of the timed tree.
    let interactions = tree.interactions(args.theta);
    let per_second = interactions.total() as f64 / (tree_ms * 1e-3);
    let (targets, whole): (Vec<usize>, bool) = if n <= DIRECT_WHOLE {
        ((0..n).collect(), true)
    } else {
        let stride = n / DIRECT_SAMPLE;
        ((0..DIRECT_SAMPLE).map(|k| k * stride).collect(), false)
    };
    check(|| "before the direct sum".into())?;
    let start = Instant::now();
    let (reference, _) = direct::field_at(&targets, &x, &m, &h, &softening, 1.0);
    let sampled_ms = start.elapsed().as_secs_f64() * 1e3;
    let direct_ms = sampled_ms * n as f64 / targets.len() as f64;
    let picked: Vec<Vector<3>> = targets.iter().map(|&i| a[i]).collect();
    let mut errors = relative_errors(&picked, &reference);
    errors.sort_by(f64::total_cmp);
    let at = |p: f64| errors[((errors.len() - 1) as f64 * p).round() as usize];
    let (err_median, err_p99, err_max) = (at(0.5), at(0.99), at(1.0));
    let threads = rayon::current_num_threads();
    if args.json {
        writeln!(
            out,
            "{}",
            serde_json::json!({
                "n": n, "theta": args.theta, "tree_ms": tree_ms, "direct_ms": direct_ms,
                "direct_measured": if whole { "whole" } else { "sample" }, "direct_sample": targets.len(),
                "err_median": err_median, "err_p99": err_p99, "err_max": err_max,
                "support": args.support, "nodes": nodes, "threads": threads,
                "node_interactions": interactions.nodes, "particle_interactions": interactions.particles,
                "interactions_per_s": per_second,
            })
        )?;
    } else {
        writeln!(
            out,
            "sph bench gravity: Plummer sphere of {n} particles, θ = {}, H = {}, {threads} threads\n\
             tree (build and walk): {tree_ms:.1} ms (median of {}), {nodes} nodes\n\
             interactions: {} with nodes and {} with particles, {:.3e} a second ({:.3e} a thread)\n\
             direct sum: {direct_ms:.1} ms{}\n\
             relative force error against the direct sum: median {err_median:.2e}, 99th percentile {err_p99:.2e}, max {err_max:.2e}{}",
            args.theta,
            args.support,
            args.repeats,
            interactions.nodes,
            interactions.particles,
            per_second,
            per_second / threads as f64,
            if whole {
                String::new()
            } else {
                format!(" (N/{} times the {sampled_ms:.1} ms of {} particles)", targets.len(), targets.len())
            },
            if whole { String::new() } else { format!(" (over those {})", targets.len()) },
        )?;
    }
    Ok(())
}
