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
use sph::run::bench::{GravityArgs as GravityBench, RunArgs as RunBench, StepArgs as StepBench, median};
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
        Bench::Step(a) => {
            let b = &a;
            let args = StepBench { scene: b.scene.clone(), spacing: b.spacing, steps: b.steps, json: b.json };
            return sph::run::bench::step(&args, &mut std::io::stdout().lock());
        }
        Bench::Run(a) => {
            let args = RunBench { scene: a.scene.clone(), set: a.set.clone(), end_time: a.end_time, json: a.json };
            return sph::run::bench::run(&args, &mut std::io::stdout().lock());
        }
        Bench::Gravity(a) => {
            let args = GravityBench { n: a.n, theta: a.theta, support: a.support, repeats: a.repeats, json: a.json };
            return sph::run::bench::gravity(&args, &mut std::io::stdout().lock());
        }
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
