//! `sph density`: the report's kernel-accuracy study, on a lattice, a perturbed
//! lattice, random positions or positions read from a file.

use super::{at_least_one, non_negative, positive, signals};
use anyhow::{Context, bail};
use sph::domain::Domain;
use sph::engine::progress;
use sph::io::run_folder::{Claim, RunFolder, Status, clean_path};
use sph::io::{Snapshot, format_f64, push_f64};
use sph::kernels::{Kernel, KernelKind};
use sph::neighbours::Method;
use sph::particles::Particles;
use sph::plot::{self, ColourPlot, LineChart, Series, SeriesStyle};
use sph::setup::{Arrangement, BoxSetup, DEFAULT_SEED, uniform_mass};
use sph::studies::kernel_accuracy::{Row, Study, Sweep};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Flags of `sph density`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Dimension (1, 2 or 3) [default: 2, or that of --positions]
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=3))]
    dim: Option<u8>,
    /// Particles per side of the lattice (the set has n^dim particles)
    #[arg(long, default_value_t = 32, value_parser = at_least_one)]
    n: u64,
    /// Side L of the periodic box [0, L)^dim
    #[arg(long = "box", default_value_t = 1.0, value_parser = positive)]
    side: f64,
    /// Gaussian perturbation of the lattice, standard deviation in lattice spacings
    #[arg(long, default_value_t = 0.0, value_parser = non_negative)]
    sigma: f64,
    /// Uniform random positions instead of a lattice
    #[arg(long, conflicts_with = "sigma")]
    random: bool,
    /// Seed of the random set-ups (the same seed gives the same particles everywhere)
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Kernels, comma-separated, or `all`
    #[arg(long, default_value = "cubic,wendland-c2,wendland-c6")]
    kernels: String,
    /// Support radii linspace(START, STOP, COUNT); values ≤ 0 or ≥ L/2 are dropped
    #[arg(long = "h", default_value = "0:0.5:40", value_name = "START:STOP:COUNT")]
    sweep: String,
    /// Rest density ρ₀ (particle mass is ρ₀ L^dim / N)
    #[arg(long, default_value_t = 1.0, value_parser = positive)]
    rest_density: f64,
    /// Read positions from a CSV or text snapshot instead of a set-up
    #[arg(long, value_name = "FILE", conflicts_with_all = ["random", "sigma", "n"])]
    positions: Option<PathBuf>,
    /// Output directory
    #[arg(long, default_value = "out/density", value_name = "DIR")]
    out: PathBuf,
    /// Replace the files an earlier `sph density` wrote into --out (nothing else is touched)
    #[arg(long)]
    overwrite: bool,
    /// Do not write particles.csv
    #[arg(long)]
    no_particles: bool,
    /// Kernel of density_map.png [default: the first of --kernels]
    #[arg(long)]
    map_kernel: Option<String>,
    /// Support radius of density_map.png: the sweep radius nearest to it [default: nearest to 3 mean spacings]
    #[arg(long, value_parser = positive)]
    map_h: Option<f64>,
    /// Neighbour-search method
    #[arg(long, default_value_t = Method::FASTEST.name().to_string())]
    search: String,
}

/// Runs `sph density`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let snapshot = match &args.positions {
        Some(path) => Some(Snapshot::read(path)?),
        None => None,
    };
    let dim = match (args.dim, &snapshot) {
        (Some(d), Some(s)) if d as usize != s.dimension => {
            bail!("--dim {d} disagrees with {}, which holds {}D positions", s.source, s.dimension)
        }
        (Some(d), _) => d as usize,
        (None, Some(s)) => s.dimension,
        (None, None) => 2,
    };
    match dim {
        1 => run_in::<1>(&args, snapshot),
        2 => run_in::<2>(&args, snapshot),
        3 => run_in::<3>(&args, snapshot),
        _ => unreachable!("--dim is parsed as 1, 2 or 3"),
    }
}

/// Parses `--kernels`.
fn parse_kernels(list: &str) -> anyhow::Result<Vec<KernelKind>> {
    if list.trim() == "all" {
        return Ok(KernelKind::ALL.into_iter().filter(|k| k.is_finite_at_origin()).collect());
    }
    let kernels = list
        .split(',')
        .map(|name| name.trim().parse::<KernelKind>().with_context(|| format!("--kernels {list}")))
        .collect::<anyhow::Result<Vec<_>>>()?;
    if kernels.is_empty() {
        bail!("--kernels is empty; expected a comma list of: {}", KernelKind::names());
    }
    Ok(kernels)
}

/// A table entry: ten decimals for moderate values, scientific notation otherwise.
fn table_number(x: f64) -> String {
    if x == 0.0 || (1e-3..1e4).contains(&x.abs()) { format!("{x:.10}") } else { format!("{x:.8e}") }
}

/// Bytes per particle of the study: position, mass, density, id, the
/// search's copy and the map's densities.
fn bytes_per_particle(dim: usize) -> u64 {
    8 * (2 * dim as u64 + 5) + 16
}

/// The particles: from the positions file, or the set-up of the flags.
fn particles<const D: usize>(
    args: &Args,
    snapshot: Option<Snapshot>,
    domain: &Domain<D>,
) -> anyhow::Result<Particles<D>> {
    let Some(snapshot) = snapshot else {
        let arrangement = if args.random {
            Arrangement::Random { seed: args.seed }
        } else if args.sigma > 0.0 {
            Arrangement::Perturbed { sigma: args.sigma, seed: args.seed }
        } else {
            Arrangement::Lattice
        };
        let count = args.n.checked_pow(D as u32);
        let bytes = count.map_or(u64::MAX, |c| c.saturating_mul(bytes_per_particle(D)));
        let what = count.map_or(format!("{}^{D} particles", args.n), |c| format!("{c} particles"));
        sph::limits::check_memory(what, bytes, format!("lower --n (now {})", args.n))?;
        let per_side = usize::try_from(args.n).context("--n is too large")?;
        let setup =
            BoxSetup::new(per_side, args.side).with_arrangement(arrangement).with_rest_density(args.rest_density);
        return Ok(setup.build::<D>().with_context(|| format!("--n {}", args.n))?.1);
    };
    let source = snapshot.source.clone();
    let n = snapshot.records.len();
    let mut particles = snapshot.into_particles::<D>(0.0)?;
    particles.mass.fill(uniform_mass(args.rest_density, domain.volume(), n));
    if let Some(i) = (0..n).find(|&i| !domain.contains(particles.position[i])) {
        bail!(
            "{source}: particle {} at {:?} lies outside the periodic box [0, {})^{D}; give its side with --box",
            i + 1,
            particles.position[i].0,
            args.side
        );
    }
    Ok(particles)
}

fn run_in<const D: usize>(args: &Args, snapshot: Option<Snapshot>) -> anyhow::Result<()> {
    let domain = Domain::<D>::periodic_cube(args.side).context("--box")?;
    let kernels = parse_kernels(&args.kernels)?;
    let sweep: Sweep = args.sweep.parse().context("--h")?;
    let radii = sweep.radii(&domain).context("--h")?;
    let method: Method = args.search.parse().context("--search")?;
    let map_kernel = match &args.map_kernel {
        Some(name) => {
            let k: KernelKind = name.parse().context("--map-kernel")?;
            if !kernels.contains(&k) {
                bail!("--map-kernel {k} is not among --kernels {}", args.kernels);
            }
            k
        }
        None => kernels[0],
    };
    let study = Study::new(kernels, radii, args.rest_density)?.with_method(method);
    let particles = particles::<D>(args, snapshot, &domain)?;
    let n = particles.len();
    let spacing = args.side / (n as f64).powf(1.0 / D as f64);
    let map_target = args.map_h.unwrap_or(3.0 * spacing);
    let map_h = *study
        .radii()
        .iter()
        .min_by(|a, b| (*a - map_target).abs().total_cmp(&(*b - map_target).abs()))
        .unwrap_or(&map_target);

    // The folder is claimed before the work, so a bad --out fails at once.
    let claim = if args.overwrite { Claim::Overwrite } else { Claim::New };
    let source = args.positions.as_ref().map(|p| p.display().to_string());
    let mut folder = RunFolder::claim(&clean_path(&args.out), "density", source.as_deref(), claim, None)
        .with_context(|| format!("--out {}", args.out.display()))?;
    let staging = folder.staging()?;
    let mut particles_csv = if args.no_particles {
        None
    } else {
        let path = staging.path().join("particles.csv");
        let mut w = BufWriter::new(File::create(&path).with_context(|| format!("cannot write {}", path.display()))?);
        let axes = sph::io::AXES[..D].join(",");
        writeln!(w, "kernel,H,id,{axes},density").with_context(|| format!("writing {}", path.display()))?;
        Some(w)
    };

    println!(
        "sph density: {n} particles in {D}D, periodic box of side {}, ρ₀ = {}, {} kernels × {} radii",
        format_f64(args.side),
        format_f64(args.rest_density),
        study.kernels().len(),
        study.radii().len()
    );
    println!(
        "{:<12} {:>10} {:>7} {:>11} {:>14} {:>12} {:>14} {:>14}",
        "kernel", "H", "H/dx", "neighbours", "mean density", "rms error", "min density", "max density"
    );
    let bar = progress::bar(study.len() as u64, "cases");
    let mut map_density = Vec::new();
    let mut line = String::new();
    let rows = study
        .run(&domain, &particles, |row, density| -> anyhow::Result<()> {
            if signals::stop_requested() {
                bail!("interrupted: nothing was written to {}", args.out.display());
            }
            if let Some(i) = density.iter().position(|rho| !rho.is_finite()) {
                bail!(
                    "the {} kernel at H = {} gives particle {} the density {}: --rest-density {} is too large for floating point",
                    row.kernel,
                    row.h,
                    particles.id[i],
                    density[i],
                    format_f64(args.rest_density)
                );
            }
            if let Some(w) = particles_csv.as_mut() {
                for ((id, x), rho) in particles.id.iter().zip(&particles.position).zip(density) {
                    line.clear();
                    line.push_str(row.kernel.name());
                    line.push(',');
                    push_f64(&mut line, row.h);
                    line.push(',');
                    line.push_str(&id.to_string());
                    for c in x.0 {
                        line.push(',');
                        push_f64(&mut line, c);
                    }
                    line.push(',');
                    push_f64(&mut line, *rho);
                    line.push('\n');
                    w.write_all(line.as_bytes()).context("writing particles.csv")?;
                }
            }
            if row.kernel == map_kernel && row.h == map_h {
                map_density = density.to_vec();
            }
            bar.suspend(|| {
                println!(
                    "{:<12} {:>10.6} {:>7.3} {:>11.2} {:>14} {:>12.4e} {:>14} {:>14}",
                    row.kernel.name(),
                    row.h,
                    row.h / spacing,
                    row.mean_neighbours,
                    table_number(row.mean_density),
                    row.rms_error,
                    table_number(row.min_density),
                    table_number(row.max_density)
                )
            });
            bar.set_message(format!("{} H = {:.4}", row.kernel, row.h));
            bar.inc(1);
            Ok(())
        })
        .map_err(|e| match e {
            sph::studies::kernel_accuracy::StudyRunError::Study(e) => anyhow::Error::from(e),
            sph::studies::kernel_accuracy::StudyRunError::Callback(e) => e,
        })?;
    bar.finish_and_clear();
    if let Some(mut w) = particles_csv {
        w.flush().context("writing particles.csv")?;
    }

    let mut summary = String::from(Row::CSV_HEADER);
    summary.push('\n');
    for row in &rows {
        summary.push_str(&row.csv());
        summary.push('\n');
    }
    let summary_path = staging.path().join("summary.csv");
    std::fs::write(&summary_path, summary).with_context(|| format!("writing {}", summary_path.display()))?;
    error_plot(&staging.path().join("density_error.png"), &rows, study.kernels(), D, n)?;
    map_plot(&staging.path().join("density_map.png"), &particles, &map_density, map_kernel, map_h, args)?;
    if signals::stop_requested() {
        bail!("interrupted: nothing was written to {}", args.out.display());
    }
    staging.commit(&mut folder)?;
    folder.discard_previous()?;
    let target = folder.path().to_path_buf();
    folder.finish(Status::Finished)?;
    println!(
        "wrote {}/{{summary.csv,{}density_error.png,density_map.png}}",
        target.display(),
        if args.no_particles { "" } else { "particles.csv," }
    );
    Ok(())
}

/// rms error against mean neighbour number, log–log, one line per kernel.
fn error_plot(path: &Path, rows: &[Row], kernels: &[KernelKind], dim: usize, n: usize) -> anyhow::Result<()> {
    let series = kernels
        .iter()
        .map(|&k| Series {
            label: k.name().to_string(),
            points: rows.iter().filter(|r| r.kernel == k).map(|r| (r.mean_neighbours, r.rms_error)).collect(),
            style: SeriesStyle::Line,
        })
        .collect();
    let chart = LineChart {
        title: format!("Summation-density error, {n} particles in {dim}D"),
        x_label: "mean number of neighbours within H (dimensionless)".into(),
        y_label: "rms error of ρ/ρ₀ (dimensionless)".into(),
        log_x: true,
        log_y: true,
        series,
    };
    Ok(plot::line_chart(path, &chart)?)
}

/// The particles coloured by density for one case: the plane in 2D, the
/// middle slice in 3D, density against x in 1D.
fn map_plot<const D: usize>(
    path: &Path,
    p: &Particles<D>,
    density: &[f64],
    kernel: KernelKind,
    h: f64,
    args: &Args,
) -> anyhow::Result<()> {
    let side = args.side;
    let title = format!("Density, {kernel} kernel, H = {h:.4}");
    if D == 1 {
        let mut points: Vec<(f64, f64)> = (0..p.len()).map(|i| (p.position[i][0], density[i])).collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let chart = LineChart {
            title,
            x_label: "x (length units of --box)".into(),
            y_label: "density ρ (mass per length)".into(),
            log_x: false,
            log_y: false,
            series: vec![Series { label: kernel.name().into(), points, style: SeriesStyle::Line }],
        };
        return Ok(plot::line_chart(path, &chart)?);
    }
    let spacing = side / (p.len() as f64).powf(1.0 / D as f64);
    let (z_lo, z_hi) = (0.5 * side - 0.5 * spacing, 0.5 * side + 0.5 * spacing);
    let selected: Vec<usize> =
        (0..p.len()).filter(|&i| D < 3 || (p.position[i][2] >= z_lo && p.position[i][2] < z_hi)).collect();
    // Draw at most ~250k dots: a regular subsample keeps the picture and the time reasonable.
    let stride = selected.len().div_ceil(250_000).max(1);
    let points = selected.iter().step_by(stride).map(|&i| (p.position[i][0], p.position[i][1], density[i])).collect();
    let slice = if D == 3 { format!(", slice {z_lo:.4} ≤ z < {z_hi:.4}") } else { String::new() };
    let plot = ColourPlot {
        title: format!("{title}{slice}"),
        x_label: "x (length units of --box)".into(),
        y_label: "y (length units of --box)".into(),
        colour_label: format!("density ρ (mass per {})", if D == 2 { "area" } else { "volume" }),
        points,
        x_range: (0.0, side),
        y_range: (0.0, side),
        value_range: None,
        background: Vec::new(),
    };
    Ok(plot::colour_plot(path, &plot)?)
}
