//! `sph bench`: timings of the expensive passes, as medians over repeated runs.

use super::{at_least_one, positive, signals, whole_in};
use anyhow::{Context, bail};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use sph::domain::Domain;
use sph::engine::progress;
use sph::kernels::{Kernel, KernelKind, KernelVisitor};
use sph::math::Vector;
use sph::neighbours::{Method, NeighbourLists, NeighbourSearch};
use sph::physics::density;
use sph::setup::{DEFAULT_SEED, random_positions};
use std::time::Instant;

/// The benchmarks.
#[derive(Debug, clap::Subcommand)]
pub enum Bench {
    /// Neighbour search: first build, then repeated searches after small moves.
    Neighbours(NeighbourArgs),
    /// Density summation over neighbour lists already found.
    Density(DensityArgs),
    /// Whole simulation steps of a scene, split into their parts.
    Step(StepArgs),
    /// A scene run to its end without writing anything: the time to the answer.
    Run(RunArgs),
    /// Self-gravity of a Plummer sphere: the tree's time and its force errors against direct summation.
    Gravity(GravityArgs),
}

/// The most repeats of `sph bench gravity`.
const MAX_REPEATS: u64 = 1_000;
/// The most timed steps of `sph bench step` and searches of the point benchmarks.
const MAX_STEPS: u64 = 100_000;

/// Flags of `sph bench gravity`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct GravityArgs {
    /// Particles of a Plummer sphere (scale radius 1, mass 1, G = 1, seeded)
    #[arg(long, default_value_t = 100_000, value_parser = at_least_one)]
    n: u64,
    /// The tree's opening angle: a node of side l at distance d is taken whole when l/d < θ
    #[arg(long, default_value_t = sph::gravity::DEFAULT_THETA)]
    theta: f64,
    /// The softening support H of every particle (cubic-spline kernel), in scale radii
    #[arg(long, default_value_t = 0.01, value_parser = positive)]
    support: f64,
    /// Tree builds and walks timed (the median is reported)
    #[arg(long, default_value_t = 3, value_parser = whole_in(1, MAX_REPEATS))]
    repeats: u64,
    /// One JSON object: n, theta, tree_ms, direct_ms, err_median, err_p99, err_max, interactions_per_s, …
    #[arg(long)]
    json: bool,
}

/// The most particles whose direct sum is timed whole; above it, the direct sum
/// runs for [`DIRECT_SAMPLE`] of them and its time is scaled by N².
const DIRECT_WHOLE: usize = 50_000;
/// Particles of the direct sum's sample above [`DIRECT_WHOLE`].
const DIRECT_SAMPLE: usize = 2_000;

/// `sph bench gravity`.
fn gravity(args: &GravityArgs) -> anyhow::Result<()> {
    use sph::gravity::{Softening, Tree, direct, relative_errors};
    if !(args.theta.is_finite() && (0.0..=2.0).contains(&args.theta)) {
        bail!("--theta {}: expected an opening angle in [0, 2]", sph::io::format_f64(args.theta));
    }
    sph::limits::check_memory("the gravity benchmark", 200 * args.n, format!("lower --n (now {})", args.n))?;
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
    let x = sph::setup::plummer_sphere(n, DEFAULT_SEED);
    let m = vec![1.0 / n as f64; n];
    let h = vec![args.support; n];
    let softening = Softening::new(sph::kernels::bspline::Cubic);
    let mut times = Vec::new();
    let mut field = None;
    for done in 0..args.repeats {
        signals::check(|| format!("after {done} of {} repeats", args.repeats))?;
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
    signals::check(|| "before the direct sum".into())?;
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
        println!(
            "{}",
            serde_json::json!({
                "n": n, "theta": args.theta, "tree_ms": tree_ms, "direct_ms": direct_ms,
                "direct_measured": if whole { "whole" } else { "sample" }, "direct_sample": targets.len(),
                "err_median": err_median, "err_p99": err_p99, "err_max": err_max,
                "support": args.support, "nodes": nodes, "threads": threads,
                "node_interactions": interactions.nodes, "particle_interactions": interactions.particles,
                "interactions_per_s": per_second,
            })
        );
    } else {
        println!(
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
        );
    }
    Ok(())
}

/// Flags of `sph bench run`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct RunArgs {
    /// A built-in scene or a scene file
    #[arg(long)]
    scene: String,
    /// Override a scene key by its TOML path, e.g. `--set solver.method=dfsph` (repeatable)
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Stop at this simulated time instead of the scene's end_time (s)
    #[arg(long, value_parser = positive, value_name = "T")]
    end_time: Option<f64>,
    /// One JSON object (the keys of summary.json) instead of text
    #[arg(long)]
    json: bool,
}

/// Flags of `sph bench step`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct StepArgs {
    /// A built-in scene or a scene file
    #[arg(long)]
    scene: String,
    /// Particle spacing instead of the scene's (m)
    #[arg(long, value_parser = positive, value_name = "DX")]
    spacing: Option<f64>,
    /// Steps timed (the median is reported)
    #[arg(long, default_value_t = 100, value_parser = whole_in(1, MAX_STEPS))]
    steps: u64,
    /// One JSON object instead of a table
    #[arg(long)]
    json: bool,
}

/// Flags shared by the benchmarks on random points.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct PointArgs {
    /// Dimension (1, 2 or 3)
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(1..=3))]
    dim: u8,
    /// Number of points
    #[arg(long, default_value_t = 1_000_000, value_parser = at_least_one)]
    n: u64,
    /// Expected neighbours per point: sets H from the point density
    #[arg(long, default_value_t = 50.0, value_parser = positive)]
    neighbours: f64,
    /// Repetitions timed after the first (the median is reported)
    #[arg(long, default_value_t = 10, value_parser = whole_in(1, MAX_STEPS))]
    steps: u64,
    /// Periodic box instead of an open one
    #[arg(long)]
    periodic: bool,
    /// One JSON object per line instead of a table
    #[arg(long)]
    json: bool,
}

/// Flags of `sph bench neighbours`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct NeighbourArgs {
    #[command(flatten)]
    points: PointArgs,
    /// Method, or `all`
    #[arg(long, default_value = "all")]
    method: String,
}

/// Flags of `sph bench density`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct DensityArgs {
    #[command(flatten)]
    points: PointArgs,
    /// Kernel
    #[arg(long, default_value = "wendland-c2")]
    kernel: String,
}

/// Runs a benchmark.
pub fn run(bench: Bench) -> anyhow::Result<()> {
    let dim = match &bench {
        Bench::Neighbours(a) => a.points.dim,
        Bench::Density(a) => a.points.dim,
        Bench::Step(a) => return step(a),
        Bench::Run(a) => return bench_run(a),
        Bench::Gravity(a) => return gravity(a),
    };
    match dim {
        1 => run_in::<1>(bench),
        2 => run_in::<2>(bench),
        3 => run_in::<3>(bench),
        _ => unreachable!("--dim is parsed as 1, 2 or 3"),
    }
}

fn run_in<const D: usize>(bench: Bench) -> anyhow::Result<()> {
    match bench {
        Bench::Neighbours(args) => neighbours::<D>(&args),
        Bench::Density(args) => density_pass::<D>(&args),
        Bench::Step(_) | Bench::Run(_) | Bench::Gravity(_) => unreachable!("dispatched before"),
    }
}

/// Milliseconds taken by `f`.
fn time_ms(f: impl FnOnce()) -> f64 {
    let start = Instant::now();
    f();
    start.elapsed().as_secs_f64() * 1e3
}

fn median(mut v: Vec<f64>) -> f64 {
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

/// Random points in a box sized so that a ball of radius H = 1 holds
/// `neighbours` points on average.
struct Points<const D: usize> {
    domain: Domain<D>,
    radius: f64,
    positions: Vec<Vector<D>>,
}

impl<const D: usize> Points<D> {
    fn new(args: &PointArgs) -> anyhow::Result<Self> {
        // Positions, the search's sorted copy and ~`neighbours` list entries per point.
        let each = 16 * D as u64 + 24 + (4.0 * args.neighbours).min(1e12) as u64;
        sph::limits::check_memory(
            format!("{} points", args.n),
            args.n.saturating_mul(each),
            format!("lower --n (now {}) or --neighbours", args.n),
        )?;
        // At ~0.1–1 µs a point and search, 10¹⁰ point-searches is about an hour.
        const MAX_POINT_SEARCHES: u64 = 10_000_000_000;
        if args.n.saturating_mul(args.steps) > MAX_POINT_SEARCHES {
            bail!(
                "--n {} with --steps {} is {:.1e} point-searches, more than the {MAX_POINT_SEARCHES:.0e} (about an hour) a benchmark runs: lower --steps or --n",
                args.n,
                args.steps,
                args.n as f64 * args.steps as f64
            );
        }
        let n = usize::try_from(args.n).context("--n is too large")?;
        let ball = match D {
            1 => 2.0,
            2 => std::f64::consts::PI,
            _ => 4.0 / 3.0 * std::f64::consts::PI,
        };
        let radius: f64 = 1.0;
        let side = (n as f64 * ball * radius.powi(D as i32) / args.neighbours).powf(1.0 / D as f64);
        if args.periodic && radius >= 0.5 * side {
            bail!(
                "--neighbours {} is too many for {n} points in a periodic box: H would reach half the box",
                args.neighbours
            );
        }
        let domain = Domain::new(Vector::zeros(), Vector::splat(side), [args.periodic; D])?;
        Ok(Self { domain, radius, positions: random_positions(n, &domain, DEFAULT_SEED) })
    }

    /// Moves every point 1% of H in a random direction.
    fn jiggle(&mut self, rng: &mut Xoshiro256PlusPlus) {
        let step = 0.01 * self.radius;
        for x in &mut self.positions {
            let dir = loop {
                let v = Vector::<D>::from_fn(|_| StandardNormal.sample(&mut *rng));
                let norm = v.norm();
                if norm > 1e-12 {
                    break v / norm;
                }
            };
            *x = self.domain.wrap(*x + dir * step);
        }
    }

    fn reorder(&mut self, order: &[usize]) {
        self.positions = order.iter().map(|&k| self.positions[k]).collect();
    }
}

fn methods(name: &str, n: u64) -> anyhow::Result<(Vec<Method>, Option<String>)> {
    if name == "all" {
        const BRUTE_LIMIT: u64 = 30_000;
        let note = (n > BRUTE_LIMIT).then(|| {
            format!("brute is left out of `all` above {BRUTE_LIMIT} points: O(N²) = {:.1e} pair tests; name it with --method brute", (n as f64).powi(2))
        });
        let all = Method::ALL.into_iter().filter(|&m| m != Method::Brute || n <= BRUTE_LIMIT).collect();
        return Ok((all, note));
    }
    Ok((vec![name.parse::<Method>().context("--method")?], None))
}

fn neighbours<const D: usize>(args: &NeighbourArgs) -> anyhow::Result<()> {
    let (methods, note) = methods(&args.method, args.points.n)?;
    let threads = rayon::current_num_threads();
    let p = &args.points;
    if !p.json {
        println!(
            "sph bench neighbours: {} points in {D}D ({} box), ~{} neighbours, {threads} threads, {} repeated searches",
            p.n,
            if p.periodic { "periodic" } else { "open" },
            p.neighbours,
            p.steps
        );
        if let Some(note) = &note {
            println!("{note}");
        }
        println!(
            "{:<14} {:>10} {:>11} {:>10} {:>12} {:>10} {:>12} {:>8}",
            "method", "build ms", "reorder ms", "update ms", "(structure", "lists)", "pairs", "ns/pair"
        );
    }
    for method in methods {
        let mut points = Points::<D>::new(p)?;
        let mut search = NeighbourSearch::new(method, points.domain, points.radius)?;
        let mut lists = NeighbourLists::new();
        // First build: structure and lists from unsorted points.
        let build = time_ms(|| {
            search.update(&points.positions).expect("the points are valid");
            search.fill_lists(&mut lists);
        });
        // Store the points along the search's curve, as a simulation would.
        let reorder = time_ms(|| {
            let order = search.spatial_order();
            points.reorder(&order);
        });
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(DEFAULT_SEED ^ 0x5eed);
        let bar = if p.json { indicatif::ProgressBar::hidden() } else { progress::bar(p.steps, "searches") };
        bar.set_message(method.name());
        let (mut times, mut structure, mut filling) = (Vec::new(), Vec::new(), Vec::new());
        for done in 0..p.steps {
            if let Err(e) = signals::check(|| format!("{}: after {done} of {} searches", method.name(), p.steps)) {
                bar.finish_and_clear();
                return Err(e);
            }
            points.jiggle(&mut rng);
            let start = Instant::now();
            search.update(&points.positions).expect("the points are valid");
            let built = Instant::now();
            search.fill_lists(&mut lists);
            let done = Instant::now();
            structure.push((built - start).as_secs_f64() * 1e3);
            filling.push((done - built).as_secs_f64() * 1e3);
            times.push((done - start).as_secs_f64() * 1e3);
            bar.inc(1);
        }
        bar.finish_and_clear();
        let update = median(times);
        let (structure, filling) = (median(structure), median(filling));
        let pairs = lists.pair_count();
        if p.json {
            let json = serde_json::json!({
                "method": method.name(), "dim": D, "n": p.n, "threads": threads,
                "build_ms": build, "update_ms": update, "pairs": pairs,
            });
            println!("{json}");
        } else {
            println!(
                "{:<14} {:>10.1} {:>11.1} {:>10.1} {:>12.1} {:>10.1} {:>12} {:>8.3}",
                method.name(),
                build,
                reorder,
                update,
                structure,
                filling,
                pairs,
                update * 1e6 / pairs.max(1) as f64
            );
        }
    }
    Ok(())
}

struct Summation<'a, const D: usize> {
    h: f64,
    domain: &'a Domain<D>,
    lists: &'a NeighbourLists,
    positions: &'a [Vector<D>],
    mass: &'a [f64],
    density: &'a mut [f64],
}

impl<const D: usize> KernelVisitor for Summation<'_, D> {
    type Output = ();
    fn visit<K: Kernel>(self, kernel: K) {
        density::summation_from_lists(kernel, self.h, self.domain, self.lists, self.positions, self.mass, self.density);
    }
}

fn density_pass<const D: usize>(args: &DensityArgs) -> anyhow::Result<()> {
    let kernel: KernelKind = args.kernel.parse().context("--kernel")?;
    if !kernel.is_finite_at_origin() {
        bail!("--kernel {kernel}: it has no finite value at r = 0 and cannot estimate densities");
    }
    let p = &args.points;
    let mut points = Points::<D>::new(p)?;
    let mut search = NeighbourSearch::new(Method::FASTEST, points.domain, points.radius)?;
    search.update(&points.positions)?;
    let order = search.spatial_order();
    points.reorder(&order);
    search.update(&points.positions)?;
    let mut lists = NeighbourLists::new();
    search.fill_lists(&mut lists);
    let n = points.positions.len();
    let mass = vec![1.0; n];
    let mut rho = vec![0.0; n];
    let mut times = Vec::new();
    for done in 0..=p.steps {
        signals::check(|| format!("after {done} of {} passes", p.steps + 1))?;
        times.push(time_ms(|| {
            kernel.visit(Summation {
                h: points.radius,
                domain: &points.domain,
                lists: &lists,
                positions: &points.positions,
                mass: &mass,
                density: &mut rho,
            })
        }));
    }
    times.remove(0); // warm-up
    let ms = median(times);
    let pairs = lists.pair_count() + n;
    let threads = rayon::current_num_threads();
    if p.json {
        let json = serde_json::json!({
            "kernel": kernel.name(), "dim": D, "n": n, "threads": threads, "density_ms": ms, "pairs": pairs,
        });
        println!("{json}");
    } else {
        println!(
            "sph bench density: {kernel}, {n} points in {D}D, {:.1} neighbours, {threads} threads: {ms:.1} ms (median of {}), {:.0} million pair evaluations/s",
            lists.pair_count() as f64 / n as f64,
            p.steps,
            pairs as f64 / ms / 1e3
        );
    }
    Ok(())
}

fn step(args: &StepArgs) -> anyhow::Result<()> {
    let (text, _) = sph::scene::load_text(&args.scene)?;
    if sph::scene::is_gas_scene(&text) {
        let set: Vec<String> = args.spacing.map(|dx| format!("particles.spacing={dx}")).into_iter().collect();
        let (scene, _) = sph::scene::GasScene::load_with(&args.scene, &set).context("--spacing")?;
        return gas_step(args, &scene);
    }
    let (scene, _) = sph::scene::Scene::load(&args.scene)?;
    let scene = match args.spacing {
        Some(dx) => scene.with_spacing(dx, &args.scene).context("--spacing")?,
        None => scene,
    };
    match scene.dimension {
        1 => step_in::<1>(args, &scene),
        2 => step_in::<2>(args, &scene),
        3 => step_in::<3>(args, &scene),
        d => bail!("dimension {d}"),
    }
}

fn step_in<const D: usize>(args: &StepArgs, scene: &sph::scene::Scene) -> anyhow::Result<()> {
    use sph::simulation::Simulation;
    let mut sim = Simulation::<D>::from_scene(scene)?;
    let (fluid, walls) = (sim.fluid_count(), sim.wall_count());
    // One step first: it builds the rates of the initial state.
    sim.step(f64::INFINITY)?;
    let bar = if args.json { indicatif::ProgressBar::hidden() } else { progress::bar(args.steps, "steps") };
    let mut samples: Vec<[f64; 5]> = Vec::new();
    for done in 0..args.steps {
        if let Err(e) = signals::check(|| format!("after {done} of {} steps", args.steps)) {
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
        println!("{json}");
    } else {
        println!(
            "sph bench step {name}: {D}D, {fluid} fluid + {walls} wall particles, dx = {} m, H/dx = {}, {threads} threads, {} steps",
            sim.model.spacing, scene.particles.support_ratio, args.steps
        );
        println!("step {step_ms:.3} ms (median), {per_particle:.4} µs per fluid particle-step");
        println!(
            "  search {search:.3} ms, density {density:.3} ms, forces {forces:.3} ms, integration {integrate:.3} ms (medians)"
        );
        println!("  max |ρ/ρ₀ − 1| after the steps: {error:.4}");
    }
    Ok(())
}

/// `sph bench step` of a gas scene: the median wall time of a step.
fn gas_step(args: &StepArgs, scene: &sph::scene::GasScene) -> anyhow::Result<()> {
    struct Visit<'a>(&'a StepArgs, &'a sph::scene::GasScene);
    impl KernelVisitor for Visit<'_> {
        type Output = anyhow::Result<()>;
        fn visit<K: Kernel>(self, kernel: K) -> Self::Output {
            match self.1.dimension {
                1 => gas_step_in::<K, 1>(self.0, self.1, kernel),
                2 => gas_step_in::<K, 2>(self.0, self.1, kernel),
                3 => gas_step_in::<K, 3>(self.0, self.1, kernel),
                d => bail!("dimension {d}"),
            }
        }
    }
    scene.particles.kernel.visit_sharing_muller(Visit(args, scene))
}

fn gas_step_in<K: Kernel, const D: usize>(
    args: &StepArgs,
    scene: &sph::scene::GasScene,
    kernel: K,
) -> anyhow::Result<()> {
    let setup = Instant::now();
    let mut sim = sph::gas::GasSimulation::<K, D>::from_scene(scene, kernel)?;
    let setup_s = setup.elapsed().as_secs_f64();
    let moving = sim.particles.fixed.iter().filter(|&&f| !f).count();
    let bar = if args.json { indicatif::ProgressBar::hidden() } else { progress::bar(args.steps, "steps") };
    let mut samples = Vec::new();
    for done in 0..args.steps {
        if let Err(e) = signals::check(|| format!("after {done} of {} steps", args.steps)) {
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
        });
        println!("{json}");
    } else {
        println!(
            "sph bench step {name}: {D}D gas, {moving} moving of {} particles, dx = {}, {} kernel, η = {}, {threads} threads, {} steps ({setup_s:.1} s set-up)",
            sim.particles.len(),
            scene.particles.spacing,
            kernel.name(),
            scene.particles.hfact,
            args.steps
        );
        println!("step {step_ms:.3} ms (median), {per_particle:.4} µs per particle-step");
    }
    Ok(())
}

fn bench_run(args: &RunArgs) -> anyhow::Result<()> {
    let (text, _) = sph::scene::load_text(&args.scene)?;
    if sph::scene::is_gas_scene(&text) {
        bail!(
            "{} is a gas scene: `sph bench run` runs liquid scenes; time a gas with `sph bench step --scene {}`, or run it with `sph run {}` (summary.json has its timings)",
            args.scene,
            args.scene,
            args.scene
        );
    }
    let (scene, _) = sph::scene::Scene::load_with(&args.scene, &args.set)?;
    if !args.json {
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
    }
    match scene.dimension {
        1 => bench_run_in::<1>(args, &scene),
        2 => bench_run_in::<2>(args, &scene),
        3 => bench_run_in::<3>(args, &scene),
        d => bail!("dimension {d}"),
    }
}

fn bench_run_in<const D: usize>(args: &RunArgs, scene: &sph::scene::Scene) -> anyhow::Result<()> {
    use sph::run::figures::{RunFigures, time_split};
    use sph::simulation::Simulation;
    let end_time = args.end_time.unwrap_or(scene.end_time);
    let setup = Instant::now();
    let mut sim = Simulation::<D>::from_scene(scene)?;
    let setup_s = setup.elapsed().as_secs_f64();
    let name = scene.name_or(&args.scene).to_string();
    if !args.json {
        println!(
            "sph bench run {name}: {D}D, {} solver, {} fluid + {} wall particles, dx = {} m, to t = {end_time} s, {} threads",
            sim.model.solver,
            sim.fluid_count(),
            sim.wall_count(),
            sim.model.spacing,
            rayon::current_num_threads()
        );
    }
    let bar = if args.json {
        indicatif::ProgressBar::hidden()
    } else {
        progress::bar((end_time * 1e6).round() as u64, "µs simulated")
    };
    let start = Instant::now();
    while sim.time < end_time * (1.0 - 1e-12) {
        if let Err(e) = sim.step(end_time) {
            bar.finish_and_clear();
            bail!("the run stopped: {e}");
        }
        bar.set_position((sim.time * 1e6).round() as u64);
        if super::signals::stop_requested() {
            bar.finish_and_clear();
            bail!("interrupted at t = {} s, step {}", sim.time, sim.step);
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let figures = RunFigures::of(&name, &sim, sim.step, sim.time, (wall_s, setup_s), 1);
    if args.json {
        println!("{}", figures.json());
        return Ok(());
    }
    let (f, s) = (&figures.shared, &figures);
    println!(
        "{} steps to t = {:.6} s in {:.2} s ({:.2} s set-up), mean dt {:.3e} s, {:.3} µs per fluid particle-step",
        f.steps, f.sim_time, f.wall_s, f.setup_s, f.mean_dt, f.us_per_particle_step
    );
    println!("time: {}", time_split(&sim.timings, sim.model.solver.is_incompressible()));
    if sim.model.solver.is_incompressible() {
        println!(
            "iterations per step: {:.2} density solve, {:.2} divergence solve; {} solves stopped at max_iterations",
            s.mean_pressure_iterations, s.mean_divergence_iterations, sim.solve_stats.unconverged
        );
    }
    println!("density error at the end: max {:.3e}, mean {:.3e}", s.max_density_error, s.mean_density_error);
    Ok(())
}
