use super::*;
use crate::kernels::bspline::Cubic;
use crate::studies::shock_tube;

fn sod(left: usize) -> GasSimulation<Cubic, 1> {
    let settings = GasSettings::default();
    let (domain, particles) = shock_tube::particles(Cubic, left, settings.gamma, settings.smoothing.hfact);
    GasSimulation::new(Cubic, domain, settings, particles).unwrap()
}

fn run(sim: &mut GasSimulation<Cubic, 1>, end: f64) {
    while sim.time < end {
        sim.step(end).unwrap();
    }
}

fn total_energy<K: Kernel, const D: usize>(sim: &GasSimulation<K, D>) -> f64 {
    let (k, t) = sim.energies();
    k + t
}

/// Sod's tube at a small size: the errors against the exact solution, the
/// plateau pressure, and the total energy.
#[test]
fn sod_shock_tube_against_the_exact_solution() {
    let mut sim = sod(160);
    let e0 = total_energy(&sim);
    run(&mut sim, 0.15);
    assert_eq!(sim.time, 0.15, "the run ends on the end time exactly");
    let exact = shock_tube::exact(1.4);
    let [rho, v, p, _u] = shock_tube::errors(&sim, &exact, 0.45);
    eprintln!("Sod, 160 | 20: L1 ρ {rho:.3e}, v {v:.3e}, p {p:.3e}; {} steps", sim.steps);
    // A quarter of the full resolution: 7.6e-3, 1.4e-2, 8.3e-3 when written.
    assert!(rho < 9e-3 && v < 1.7e-2 && p < 1e-2, "L1 errors ρ {rho}, v {v}, p {p}");
    let plateau = shock_tube::plateau_pressure(&sim, &exact, 0.02);
    assert!((plateau / exact.star.pressure - 1.0).abs() < 0.02, "plateau pressure {plateau}");
    let drift = (total_energy(&sim) - e0).abs() / e0;
    assert!(drift < 2e-3, "total energy changed by {drift:.2e}");
}

/// The errors fall at least linearly with resolution.
#[test]
fn sod_errors_fall_with_resolution() {
    let exact = shock_tube::exact(1.4);
    let errors: Vec<[f64; 4]> = [160, 320, 640]
        .iter()
        .map(|&n| {
            let mut sim = sod(n);
            run(&mut sim, 0.15);
            shock_tube::errors(&sim, &exact, 0.45)
        })
        .collect();
    for (k, (coarse, fine)) in errors[0].iter().zip(&errors[2]).take(3).enumerate() {
        let order = (coarse / fine).log2() / 2.0;
        eprintln!(
            "quantity {k}: errors {:.3e} {:.3e} {:.3e}, order {order:.2}",
            errors[0][k], errors[1][k], errors[2][k]
        );
        assert!(order > 0.85, "quantity {k}: order {order}");
    }
}

/// In a periodic box every pair term cancels: momentum is conserved to
/// round-off and the total energy to the integrator's accuracy.
#[test]
fn momentum_to_round_off_and_energy_in_a_periodic_box() {
    let domain = Domain::<2>::periodic_cube(1.0).unwrap();
    let n = 20;
    let mut p = GasParticles::<2>::default();
    for a in 0..n {
        for b in 0..n {
            let (s, t) = ((a * n + b) as f64 * 0.618_034, (a * n + b) as f64 * 0.754_877);
            let x = Vector::new([(a as f64 + 0.5 + 0.2 * (s.fract() - 0.5)) / n as f64, (b as f64 + 0.5) / n as f64]);
            p.position.push(domain.wrap(x));
            p.velocity.push(Vector::new([0.3 * (t.fract() - 0.5), 0.2 * (2.0 * std::f64::consts::PI * x[0]).sin()]));
            p.mass.push(1.0 / (n * n) as f64);
            p.internal_energy.push(1.0 + 0.5 * (s * 3.0).fract());
            p.fixed.push(false);
            p.smoothing_length.push(1.2 / n as f64);
        }
    }
    let settings = GasSettings { gamma: 5.0 / 3.0, balsara: true, ..Default::default() };
    let mut sim = GasSimulation::new(Cubic, domain, settings, p).unwrap();
    let (m0, e0) = (sim.momentum(), total_energy(&sim));
    run_to(&mut sim, 0.05);
    let m = sim.momentum();
    let scale: f64 = sim.particles.mass.iter().zip(&sim.particles.velocity).map(|(m, v)| m * v.norm()).sum();
    assert!((m - m0).norm() < 1e-13 * scale, "momentum changed by {:?}", m - m0);
    let drift = (total_energy(&sim) - e0).abs() / e0;
    eprintln!("periodic box: energy drift {drift:.2e} in {} steps", sim.steps);
    assert!(drift < 1e-4, "total energy changed by {drift:.2e} in {} steps", sim.steps);
}

fn run_to<const D: usize>(sim: &mut GasSimulation<Cubic, D>, end: f64) {
    while sim.time < end {
        sim.step(end).unwrap();
    }
}

/// One and two threads give the same bits.
#[test]
fn same_bits_for_any_thread_count() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut sim = sod(80);
            run(&mut sim, 0.05);
            (sim.particles.position.clone(), sim.particles.internal_energy.clone(), sim.alpha.clone())
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn bad_settings_and_particles_are_refused() {
    let (domain, particles) = shock_tube::particles(Cubic, 16, 1.4, 1.2);
    for settings in [
        GasSettings { gamma: 1.0, ..Default::default() },
        GasSettings { cfl: 0.0, ..Default::default() },
        GasSettings { alpha_min: 2.0, ..Default::default() },
    ] {
        let e = GasSimulation::new(Cubic, domain, settings, particles.clone()).unwrap_err();
        assert!(matches!(e, GasError::Invalid(_)), "{e}");
    }
    let mut bad = particles.clone();
    bad.mass[3] = -1.0;
    let e = GasSimulation::new(Cubic, domain, GasSettings::default(), bad).unwrap_err();
    assert!(e.to_string().contains("particle 3"), "{e}");
}

/// Noh's (1987) implosion in 2D: cold gas falling on the centre at unit
/// speed, `γ = 5/3`; the shock leaves `ρ = 16` behind it, moving out at 1/3.
fn noh(n: usize) -> GasSimulation<Cubic, 2> {
    let settings = GasSettings { gamma: 5.0 / 3.0, ..Default::default() };
    let dx = 2.0 / n as f64;
    let mass = crate::physics::springel_hernquist2002::lattice_mass::<_, 2>(Cubic, 1.0, dx, settings.smoothing.hfact);
    let mut p = GasParticles::<2>::default();
    for a in 0..n {
        for b in 0..n {
            let x = Vector::new([-1.0 + (a as f64 + 0.5) * dx, -1.0 + (b as f64 + 0.5) * dx]);
            p.position.push(x);
            p.velocity.push(x * (-1.0 / x.norm()));
            p.mass.push(mass);
            // p = 1e-12 ρ.
            p.internal_energy.push(1e-12 / (settings.gamma - 1.0));
            p.fixed.push(false);
            p.smoothing_length.push(settings.smoothing.hfact * dx);
        }
    }
    let domain = Domain::new(Vector::new([-1.5, -1.5]), Vector::new([1.5, 1.5]), [false, false]).unwrap();
    GasSimulation::new(Cubic, domain, settings, p).unwrap()
}

/// The mean density and the number of the particles with `r0 ≤ |x| < r1`.
fn density_between<const D: usize>(sim: &GasSimulation<Cubic, D>, r0: f64, r1: f64) -> (f64, usize) {
    let inside: Vec<f64> = (0..sim.particles.len())
        .filter(|&i| (r0..r1).contains(&sim.particles.position[i].norm()))
        .map(|i| sim.density[i])
        .collect();
    (inside.iter().sum::<f64>() / inside.len().max(1) as f64, inside.len())
}

/// Noh at a small size (50², the full size is 100²): the run completes; behind
/// the shock (at r = 0.2) the density is 16, away from the centre, where
/// "wall heating" lowers it at this resolution (11.9 within r < 0.1; 14.4 at
/// 100²); ahead of it the infalling gas is compressed to `1 + t/r`.
#[test]
fn noh_implosion_completes_with_the_post_shock_density() {
    let mut sim = noh(50);
    run_to(&mut sim, 0.6);
    let (shocked, count) = density_between(&sim, 0.08, 0.17);
    eprintln!("Noh 2D, 50²: ρ(0.08 ≤ r < 0.17) = {shocked:.2} over {count} particles, {} steps", sim.steps);
    assert!(count > 100 && (shocked / 16.0 - 1.0).abs() < 0.15, "post-shock density {shocked}");
    for r in [0.3, 0.4, 0.5] {
        let (rho, _) = density_between(&sim, r - 0.02, r + 0.02);
        let exact = 1.0 + 0.6 / r;
        assert!((rho / exact - 1.0).abs() < 0.1, "pre-shock density {rho} at r = {r}, exact {exact}");
    }
}

/// The Sedov–Taylor blast in 2D on a square lattice of spacing `dx` filling
/// `[−0.51, 0.52]²` (the box), `E = 1` deposited with the cubic kernel
/// of support `3 dx` around the centre, `γ = 5/3`, `ρ₀ = 1`, a cold gas around.
fn sedov_2d(dx: f64) -> GasSimulation<Cubic, 2> {
    let settings = GasSettings { gamma: 5.0 / 3.0, ..Default::default() };
    let mass = crate::physics::springel_hernquist2002::lattice_mass::<_, 2>(Cubic, 1.0, dx, settings.smoothing.hfact);
    let side = ((0.52 + 0.51) / dx).floor() as usize;
    let mut p = GasParticles::<2>::default();
    let deposit = ScaledKernel::<_, 2>::new(Cubic, 3.0 * dx);
    let mut weights = Vec::new();
    for a in 0..side {
        for b in 0..side {
            let x = Vector::new([-0.51 + (a as f64 + 0.5) * dx, -0.51 + (b as f64 + 0.5) * dx]);
            weights.push(deposit.w(x.norm()));
            p.position.push(x);
            p.velocity.push(Vector::zeros());
            p.mass.push(mass);
            p.fixed.push(false);
            p.smoothing_length.push(settings.smoothing.hfact * dx);
        }
    }
    let total: f64 = weights.iter().sum::<f64>() * mass;
    // A cold background: p₀ = 1e-6 ρ₀ (negligible against the blast).
    p.internal_energy = weights.iter().map(|w| 1e-6 / (settings.gamma - 1.0) + w / total).collect();
    // Free boundaries: the blast does not reach them.
    let domain = Domain::new(Vector::new([-0.7, -0.7]), Vector::new([0.7, 0.7]), [false, false]).unwrap();
    GasSimulation::new(Cubic, domain, settings, p).unwrap()
}

/// The shock's radius: the densest ring (bins of width `dr`). The smoothed
/// front reaches about `2h` beyond it; the exact density peaks at the shock.
fn shock_radius<const D: usize>(sim: &GasSimulation<Cubic, D>, dr: f64) -> f64 {
    let bins = (0.5 / dr) as usize;
    let mut sums = vec![(0.0, 0usize); bins];
    for i in 0..sim.particles.len() {
        let k = (sim.particles.position[i].norm() / dr) as usize;
        if k < bins {
            sums[k].0 += sim.density[i];
            sums[k].1 += 1;
        }
    }
    let mean = |k: usize| sums[k].0 / sums[k].1.max(1) as f64;
    let peak = (0..bins).max_by(|&a, &b| mean(a).total_cmp(&mean(b))).unwrap();
    (peak as f64 + 0.5) * dr
}

/// Sedov–Taylor in 2D at a small size (spacing 0.02; the is 0.01):
/// the shock at the exact radius (2.7% inside it when written, 0.7% at the
/// full size) and the total energy conserved.
#[test]
fn sedov_blast_2d_against_the_similarity_solution() {
    let dx = 0.02;
    let mut sim = sedov_2d(dx);
    let e0 = total_energy(&sim);
    run_to(&mut sim, 0.1);
    let exact = crate::exact::SedovTaylor::new(2, 5.0 / 3.0).unwrap().shock_radius(e0, 1.0, 0.1);
    let radius = shock_radius(&sim, 0.5 * dx);
    let drift = (total_energy(&sim) - e0).abs() / e0;
    eprintln!("Sedov 2D, dx = {dx}: shock {radius:.4} against {exact:.4}; energy {drift:.2e}; {} steps", sim.steps);
    assert!((radius / exact - 1.0).abs() < 0.04, "shock at {radius}, exact {exact}");
    assert!(drift < 2e-3, "energy changed by {drift:.2e}");
}
