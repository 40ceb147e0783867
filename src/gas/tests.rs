use super::*;
use crate::gas::problems::{gresho_chan1990, kelvin_helmholtz, noh, sedov_taylor, shock_tube};
use crate::kernels::bspline::Cubic;

fn sod(left: usize) -> GasSimulation<Cubic, 1> {
    sod_with(left, GasSettings::default())
}

fn sod_with(left: usize, settings: GasSettings) -> GasSimulation<Cubic, 1> {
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
    let [rho, v, p, _u] = shock_tube::errors(&sim, &exact, 0.0, 0.45);
    eprintln!("Sod, 160 | 20: L1 ρ {rho:.3e}, v {v:.3e}, p {p:.3e}; {} steps", sim.steps);
    // A quarter of the full resolution: 7.6e-3, 1.4e-2, 8.3e-3 when written.
    assert!(rho < 9e-3 && v < 1.7e-2 && p < 1e-2, "L1 errors ρ {rho}, v {v}, p {p}");
    let plateau = shock_tube::plateau_pressure(&sim, &exact, 0.0, 0.02);
    assert!((plateau / exact.star.pressure - 1.0).abs() < 0.02, "plateau pressure {plateau}");
    let drift = (total_energy(&sim) - e0).abs() / e0;
    assert!(drift < 2e-3, "total energy changed by {drift:.2e}");
}

/// Sod's tube with Cullen & Dehnen's switch and no viscosity floor: the
/// shock still raises α (ahead of it, as the flow starts to converge), so
/// the errors stay within the bounds of Morris & Monaghan's switch, and away
/// from the shock α falls back to nothing.
#[test]
fn sod_with_the_cullen_dehnen_switch_and_no_floor() {
    let settings = GasSettings { switch: ViscositySwitch::CullenDehnen2010, alpha_min: 0.0, ..Default::default() };
    let mut sim = sod_with(160, settings);
    let e0 = total_energy(&sim);
    run(&mut sim, 0.15);
    let exact = shock_tube::exact(1.4);
    let [rho, v, p, _u] = shock_tube::errors(&sim, &exact, 0.0, 0.45);
    // The shock's speed from the star pressure (Toro 2009, eq. 4.59).
    let (g, right) = (exact.gamma, exact.right);
    let c = (g * right.pressure / right.density).sqrt();
    let ratio = exact.star.pressure / right.pressure;
    let shock = 0.15 * (right.velocity + c * ((g + 1.0) / (2.0 * g) * ratio + (g - 1.0) / (2.0 * g)).sqrt());
    let near = |x: f64| (x - shock).abs() < 0.02;
    let at_shock = (0..sim.particles.len()).filter(|&i| near(sim.particles.position[i][0]));
    let peak = at_shock.map(|i| sim.alpha[i]).fold(0.0, f64::max);
    // The rarefaction's head and the undisturbed gas beyond the shock.
    let quiet: Vec<f64> = (0..sim.particles.len())
        .filter(|&i| sim.particles.position[i][0] < -0.3 || sim.particles.position[i][0] > shock + 0.05)
        .map(|i| sim.alpha[i])
        .collect();
    let quiet_mean = quiet.iter().sum::<f64>() / quiet.len() as f64;
    eprintln!(
        "Sod, Cullen & Dehnen: L1 ρ {rho:.3e}, v {v:.3e}, p {p:.3e}; α at the shock {peak:.3}, elsewhere {quiet_mean:.2e}"
    );
    assert!(rho < 9e-3 && v < 1.7e-2 && p < 1e-2, "L1 errors ρ {rho}, v {v}, p {p}");
    assert!(peak > 0.3, "α at the shock {peak}");
    // A fifth of Morris & Monaghan's floor, 0.1 (1.1e-2 when written).
    assert!(quiet_mean < 0.02, "α away from the shock {quiet_mean}");
    let drift = (total_energy(&sim) - e0).abs() / e0;
    assert!(drift < 2e-3, "total energy changed by {drift:.2e}");
}

/// Sod's tube with the pressure–energy formulation, against the standard
/// scheme on the same tube: each L1 error within 30% of the standard one
/// (13–17% above it when written: the smoothed pressure spreads the
/// contact's jump of `u` into the force), the plateau and the energy held.
#[test]
fn sod_with_the_pressure_energy_formulation() {
    let exact = shock_tube::exact(1.4);
    let standard = {
        let mut sim = sod_with(160, GasSettings::default());
        run(&mut sim, 0.15);
        shock_tube::errors(&sim, &exact, 0.0, 0.45)
    };
    let settings = GasSettings { formulation: GasFormulation::PressureEnergy, ..Default::default() };
    let mut sim = sod_with(160, settings);
    let e0 = total_energy(&sim);
    run(&mut sim, 0.15);
    let errors = shock_tube::errors(&sim, &exact, 0.0, 0.45);
    eprintln!("Sod, 160 | 20, L1 ρ, v, p: pressure-energy {:?}, standard {:?}", &errors[..3], &standard[..3]);
    for (k, (e, reference)) in errors.iter().zip(&standard).take(3).enumerate() {
        assert!(*e < 1.3 * reference, "L1 error {k}: {e} against the standard scheme's {reference}");
    }
    let plateau = shock_tube::plateau_pressure(&sim, &exact, 0.0, 0.02);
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
            shock_tube::errors(&sim, &exact, 0.0, 0.45)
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
/// round-off and the total energy to the integrator's accuracy, in both
/// formulations of the pressure force.
#[test]
fn momentum_to_round_off_and_energy_in_a_periodic_box() {
    for formulation in [GasFormulation::DensityEnergy, GasFormulation::PressureEnergy] {
        periodic_box_conserves(formulation);
    }
}

fn periodic_box_conserves(formulation: GasFormulation) {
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
    // One global step: every pair's terms act on both particles at once.
    let settings = GasSettings { gamma: 5.0 / 3.0, balsara: true, time_bins: 1, formulation, ..Default::default() };
    let mut sim = GasSimulation::new(Cubic, domain, settings, p).unwrap();
    let (m0, e0) = (sim.momentum(), total_energy(&sim));
    run_to(&mut sim, 0.05);
    let m = sim.momentum();
    let scale: f64 = sim.particles.mass.iter().zip(&sim.particles.velocity).map(|(m, v)| m * v.norm()).sum();
    assert!((m - m0).norm() < 1e-13 * scale, "momentum changed by {:?}", m - m0);
    let drift = (total_energy(&sim) - e0).abs() / e0;
    eprintln!("periodic box, {formulation:?}: energy drift {drift:.2e} in {} steps", sim.steps);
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

/// A built-in gas scene at another spacing, built with the cubic spline.
fn scene<const D: usize>(name: &str, spacing: f64) -> GasSimulation<Cubic, D> {
    let set = [format!("particles.spacing={spacing}")];
    let (scene, _) = crate::scene::GasScene::load_with(name, &set).unwrap();
    assert_eq!(scene.particles.kernel, crate::kernels::KernelKind::Cubic);
    GasSimulation::from_scene(&scene, Cubic).unwrap()
}

/// Noh at a small size (50², the full size is 100²): the run completes; behind
/// the shock (at r = 0.2) the density is 16, away from the centre, where
/// "wall heating" lowers it at this resolution (11.9 within r < 0.1; 14.4 at
/// 100²); ahead of it the infalling gas is compressed to `1 + t/r`.
#[test]
fn noh_implosion_completes_with_the_post_shock_density() {
    let mut sim = scene::<2>("noh-2d", 0.04);
    run_to(&mut sim, 0.6);
    let (shocked, count) = noh::density_between(&sim, 0.08, 0.17);
    eprintln!("Noh 2D, 50²: ρ(0.08 ≤ r < 0.17) = {shocked:.2} over {count} particles, {} steps", sim.steps);
    assert!(count > 100 && (shocked / 16.0 - 1.0).abs() < 0.15, "post-shock density {shocked}");
    for r in [0.3, 0.4, 0.5] {
        let (rho, _) = noh::density_between(&sim, r - 0.02, r + 0.02);
        let exact = 1.0 + 0.6 / r;
        assert!((rho / exact - 1.0).abs() < 0.1, "pre-shock density {rho} at r = {r}, exact {exact}");
    }
}

/// Sedov–Taylor in 2D at a small size (spacing 0.02; the scene's is 0.01):
/// the shock at the exact radius (2.7% inside it when written, 0.7% at the
/// full size) and the total energy conserved.
#[test]
fn sedov_blast_2d_against_the_similarity_solution() {
    let dx = 0.02;
    let mut sim = scene::<2>("sedov-2d", dx);
    let e0 = total_energy(&sim);
    run_to(&mut sim, 0.1);
    let exact = crate::exact::SedovTaylor::new(2, 5.0 / 3.0).unwrap().shock_radius(1.0, 1.0, 0.1);
    let radius = sedov_taylor::shock_radius(&sim, Vector::zeros(), 0.5 * dx, 0.5);
    let drift = (total_energy(&sim) - e0).abs() / e0;
    eprintln!("Sedov 2D, dx = {dx}: shock {radius:.4} against {exact:.4}; energy {drift:.2e}; {} steps", sim.steps);
    assert!((radius / exact - 1.0).abs() < 0.04, "shock at {radius}, exact {exact}");
    assert!(drift < 2e-3, "energy changed by {drift:.2e}");
}

/// The conductivity stood down in the blast's shell (Price's signal speed is
/// largest there): the densest ring at 0.74 of the exact jump with the
/// limiter, 0.61 without it (spacing 0.02, when written).
#[test]
fn the_conductivity_stands_down_in_the_blast_shell() {
    let dx = 0.02;
    let peak = |limited: bool| {
        let mut sim = scene::<2>("sedov-2d", dx);
        sim.settings.conductivity_limiter = limited;
        run_to(&mut sim, 0.1);
        sedov_taylor::densest_shell(&sim, Vector::zeros(), 0.5 * dx, 0.5).1 / 4.0
    };
    let (limited, full) = (peak(true), peak(false));
    eprintln!("Sedov 2D, dx = {dx}: densest ring {limited:.3} of the jump limited, {full:.3} with full conductivity");
    assert!(limited > 0.7, "densest ring {limited} of the jump");
    assert!(limited > 1.1 * full, "limited {limited} against full {full}");
}

/// Individual time steps against one global step on the 2D blast: the same
/// shock radius (within 1%), the energy within the same bound, in less than
/// half the particle updates (a blast's cold outskirts step long).
#[test]
fn individual_steps_give_the_global_steps_answer_in_fewer_updates() {
    let dx = 0.02;
    let mut runs = Vec::new();
    for bins in [1, DEFAULT_TIME_BINS] {
        let mut sim = scene::<2>("sedov-2d", dx);
        sim.settings.time_bins = bins;
        let e0 = total_energy(&sim);
        run_to(&mut sim, 0.1);
        let radius = sedov_taylor::shock_radius(&sim, Vector::zeros(), 0.5 * dx, 0.5);
        let drift = (total_energy(&sim) - e0).abs() / e0;
        eprintln!(
            "{bins} bins: shock {radius:.4}, energy {drift:.2e}, {} updates, {} substeps",
            sim.updates, sim.substeps
        );
        assert!(drift < 2e-3, "{bins} bins: energy changed by {drift:.2e}");
        runs.push((radius, sim.updates));
    }
    let ((global, global_updates), (individual, individual_updates)) = (runs[0], runs[1]);
    assert!((individual / global - 1.0).abs() < 0.01, "shock at {individual} against {global}");
    assert!(
        individual_updates * 2 < global_updates,
        "{individual_updates} updates against {global_updates} of a global step"
    );
}

/// Sedov–Taylor in 3D in the periodic box at 24³ (the scene's is 64³).
#[test]
fn sedov_blast_3d_against_the_similarity_solution() {
    let dx = 1.0 / 24.0;
    let mut sim = scene::<3>("sedov-3d", dx);
    let e0 = total_energy(&sim);
    run_to(&mut sim, 0.05);
    let exact = crate::exact::SedovTaylor::new(3, 5.0 / 3.0).unwrap().shock_radius(1.0, 1.0, 0.05);
    let radius = sedov_taylor::shock_radius(&sim, Vector::zeros(), 0.5 * dx, 0.5);
    let drift = (total_energy(&sim) - e0).abs() / e0;
    eprintln!("Sedov 3D, 24³: shock {radius:.4} against {exact:.4}; energy {drift:.2e}; {} steps", sim.steps);
    assert!((radius / exact - 1.0).abs() < 0.05, "shock at {radius}, exact {exact}");
    assert!(drift < 2e-3, "energy changed by {drift:.2e}");
    assert!(sim.momentum().norm() < 1e-12, "momentum {:?}", sim.momentum());
}

/// The Gresho–Chan vortex: the error of v_φ falls with resolution (32², 64²
/// to t = 0.5; the README has 64² to 256² to t = 1), and the set-up starts in
/// pressure equilibrium at the SPH density.
#[test]
fn gresho_vortex_error_falls_with_resolution() {
    let errors: Vec<f64> = [1.0 / 32.0, 1.0 / 64.0]
        .iter()
        .map(|&dx| {
            let mut sim = scene::<2>("gresho-2d", dx);
            for i in 0..sim.particles.len() {
                let want = gresho_chan1990::pressure_at(sim.domain(), sim.particles.position[i]);
                assert!(
                    (sim.pressure[i] / want - 1.0).abs() < 1e-12,
                    "particle {i}: {} against {want}",
                    sim.pressure[i]
                );
            }
            run_to(&mut sim, 0.5);
            gresho_chan1990::velocity_error(&sim)
        })
        .collect();
    // 0.105 and 0.088 when written: the viscosity floor α_min = 0.1 holds the
    // convergence back (0.106, 0.081 and 0.066 at 64², 128², 256² to t = 1).
    eprintln!("Gresho, t = 0.5: L1 v_φ {:.4e} (32²), {:.4e} (64²)", errors[0], errors[1]);
    assert!(errors[1] < 0.9 * errors[0], "errors {errors:?}");
}

/// The Gresho–Chan vortex with the Wendland C4 kernel (Dehnen & Aly 2012):
/// more neighbours, a smaller error (32² to t = 0.5: 0.111 at η = 1.5, 0.058
/// at η = 2.0 when written; the cubic spline at η = 1.2 gives 0.105).
#[test]
fn gresho_vortex_error_falls_with_the_neighbour_number() {
    use crate::kernels::wendland::WendlandC4;
    let error = |hfact: f64| {
        let set = ["particles.spacing=0.03125".to_string(), format!("particles.hfact={hfact}")];
        let (mut scene, _) = crate::scene::GasScene::load_with("gresho-2d", &set).unwrap();
        scene.particles.kernel = crate::kernels::KernelKind::WendlandC4;
        let mut sim = GasSimulation::<_, 2>::from_scene(&scene, WendlandC4).unwrap();
        while sim.time < 0.5 {
            sim.step(0.5).unwrap();
        }
        gresho_chan1990::velocity_error(&sim)
    };
    let (few, many) = (error(1.5), error(2.0));
    eprintln!("Gresho, Wendland C4, 32², t = 0.5: L1 v_φ {few:.4e} (η = 1.5), {many:.4e} (η = 2.0)");
    assert!(many < 0.7 * few, "η = 1.5: {few}, η = 2.0: {many}");
}

/// The Kelvin–Helmholtz layer: the set-up has McNally et al.'s profile in
/// its equal-mass particles, and with the scene's scheme (pressure–energy,
/// Wendland C6 at η = 2.5, Cullen & Dehnen's switch) the seeded mode grows at
/// McNally et al.'s rate already at 64 particles across the dense layer.
#[test]
fn kelvin_helmholtz_mode_grows_at_the_reference_rate() {
    use crate::kernels::wendland::WendlandC6;
    let set = ["particles.spacing=0.015625".to_string()];
    let (scene, _) = crate::scene::GasScene::load_with("kh-2d", &set).unwrap();
    assert_eq!(scene.particles.kernel, crate::kernels::KernelKind::WendlandC6);
    let mut sim = GasSimulation::<WendlandC6, 2>::from_scene(&scene, WendlandC6).unwrap();
    let masses = &sim.particles.mass;
    assert!(masses.iter().all(|&m| m == masses[0]), "equal masses");
    let layer = kelvin_helmholtz::MCNALLY;
    for y in [0.1, 0.25, 0.4, 0.5] {
        let near: Vec<f64> = (0..sim.particles.len())
            .filter(|&i| (sim.particles.position[i][1] - y).abs() < 0.02)
            .map(|i| sim.density[i])
            .collect();
        let mean = near.iter().sum::<f64>() / near.len() as f64;
        assert!((mean / layer.density(y) - 1.0).abs() < 0.03, "ρ({y}) = {mean}, profile {}", layer.density(y));
    }
    let m0 = kelvin_helmholtz::mode_amplitude(&sim);
    assert!((m0 / 0.01 - 1.0).abs() < 0.01, "the seed's amplitude {m0}");
    let mut samples = Vec::new();
    for (t, _) in &kelvin_helmholtz::REFERENCE[..2] {
        while sim.time < *t {
            sim.step(*t).unwrap();
        }
        samples.push(kelvin_helmholtz::mode_amplitude(&sim));
    }
    eprintln!("KH, 64 across the dense layer: M(0.5) = {:.4}, M(1.0) = {:.4}", samples[0], samples[1]);
    let reference = kelvin_helmholtz::REFERENCE[1].1;
    assert!((samples[1] / reference - 1.0).abs() < 0.15, "M(1.0) = {} against {reference}", samples[1]);
}

/// The entropy variant: without dissipation `A` does not change at all (the
/// adiabatic work is in `A`'s definition, not in a rate), while `u` follows
/// the density; with it, Sod's tube comes out as with the energy equation.
#[test]
fn the_entropy_variant_keeps_entropy_where_the_flow_is_adiabatic() {
    let domain = Domain::<2>::periodic_cube(1.0).unwrap();
    let n = 16;
    let mut p = GasParticles::<2>::default();
    for a in 0..n {
        for b in 0..n {
            let x = Vector::new([(a as f64 + 0.5) / n as f64, (b as f64 + 0.5) / n as f64]);
            let v = Vector::new([0.2 * (2.0 * std::f64::consts::PI * x[1]).sin(), 0.1]);
            p.push(x, v, 1.0 / (n * n) as f64, 1.0 + 0.3 * (2.0 * std::f64::consts::PI * x[0]).cos(), 1.2 / n as f64);
        }
    }
    let settings = GasSettings {
        gamma: 5.0 / 3.0,
        entropy: true,
        switch: ViscositySwitch::None,
        alpha_min: 0.0,
        alpha_max: 0.0,
        conductivity: 0.0,
        ..Default::default()
    };
    let mut sim = GasSimulation::new(Cubic, domain, settings, p).unwrap();
    let (a0, u0) = (sim.entropy.clone(), sim.particles.internal_energy.clone());
    run_to(&mut sim, 0.2);
    assert!(sim.substeps > 5, "{} substeps", sim.substeps);
    assert_eq!(sim.entropy, a0, "A changed in an adiabatic flow");
    assert_ne!(sim.particles.internal_energy, u0, "u follows the density");
    let g = settings.gamma;
    for i in 0..sim.particles.len() {
        let a = (g - 1.0) * sim.particles.internal_energy[i] / sim.density[i].powf(g - 1.0);
        assert!((a / sim.entropy[i] - 1.0).abs() < 1e-12, "particle {i}: u and A disagree");
    }

    let settings = GasSettings { entropy: true, ..Default::default() };
    let (domain, particles) = shock_tube::particles(Cubic, 160, settings.gamma, settings.smoothing.hfact);
    let mut sim = GasSimulation::new(Cubic, domain, settings, particles).unwrap();
    let e0 = total_energy(&sim);
    run(&mut sim, 0.15);
    let exact = shock_tube::exact(1.4);
    let [rho, v, p, _] = shock_tube::errors(&sim, &exact, 0.0, 0.45);
    let drift = (total_energy(&sim) - e0).abs() / e0;
    eprintln!("Sod, entropy, 160 | 20: L1 ρ {rho:.3e}, v {v:.3e}, p {p:.3e}; energy {drift:.2e}");
    assert!(rho < 9e-3 && v < 1.7e-2 && p < 1e-2, "L1 errors ρ {rho}, v {v}, p {p}");
    assert!(drift < 1e-2, "total energy changed by {drift:.2e}");
}

/// A small Evrard sphere with the scene's settings and `overrides`.
fn evrard(overrides: &[&str]) -> GasSimulation<Cubic, 3> {
    let mut all = vec!["particles.spacing=0.15".to_string()];
    all.extend(overrides.iter().map(|s| s.to_string()));
    let scene = crate::scene::gas::GasScene::load_with("evrard-3d", &all).unwrap().0;
    GasSimulation::from_scene(&scene, Cubic).unwrap()
}

/// A checkpoint whose particles have left the box along its open axes (the
/// envelope of a collapse expands after the bounce) restores them as they were;
/// one outside the box along a periodic axis is refused.
#[test]
fn a_checkpoint_beyond_the_open_box_restores() {
    let keys = vec!["particles.spacing=0.2".to_string()];
    let scene = crate::scene::gas::GasScene::load_with("evrard-3d", &keys).unwrap().0;
    let mut sim = GasSimulation::<Cubic, 3>::from_scene(&scene, Cubic).unwrap();
    sim.particles.position[0] = Vector::new([1.5, 0.0, -2.0]);
    let state = sim.to_state("evrard-3d", 1, 3.0, 1e-3);
    let restored = GasSimulation::<Cubic, 3>::from_state(&state, &scene, Cubic).unwrap();
    assert_eq!(restored.particles.position, sim.particles.position);
    // Along a periodic axis a position outside the box is refused, naming it.
    let keys = vec!["particles.spacing=0.0625".to_string()];
    let scene = crate::scene::gas::GasScene::load_with("kh-2d", &keys).unwrap().0;
    let mut sim = GasSimulation::<Cubic, 2>::from_scene(&scene, Cubic).unwrap();
    sim.particles.position[3] = Vector::new([0.5, 1.25]);
    let state = sim.to_state("kh-2d", 1, 3.0, 1e-3);
    let Err(error) = GasSimulation::<Cubic, 2>::from_state(&state, &scene, Cubic) else {
        panic!("a position outside the periodic box was restored");
    };
    let error = error.to_string();
    assert!(error.contains("particle 3 is outside the periodic box along axis 1: 1.25 not in [0, 1)"), "{error}");
}

/// The Evrard sphere's potential energy at the start against −2GM²/(3R),
/// and `G` scales it; the n = 1 polytrope's against −3GM²/(4R). What is
/// left is the softening's and the lattice's.
#[test]
fn self_gravitating_spheres_start_with_the_potential_energy_of_theory() {
    let sim = evrard(&["particles.spacing=0.1"]);
    let w = sim.potential_energy();
    assert!((w / (-2.0 / 3.0) - 1.0).abs() < 0.01, "Evrard W = {w}");
    let doubled = evrard(&["particles.spacing=0.1", "gravity.constant=2.0"]).potential_energy();
    assert!((doubled / w - 2.0).abs() < 1e-12, "G = 2: W = {doubled} against {w}");
    let keys = ["particles.spacing=0.1".into(), "initial.relaxation=0".into()];
    let scene = crate::scene::gas::GasScene::load_with("polytrope-3d", &keys).unwrap().0;
    let star = GasSimulation::<Cubic, 3>::from_scene(&scene, Cubic).unwrap();
    let w = star.potential_energy();
    assert!((w / -0.75 - 1.0).abs() < 0.01, "polytrope W = {w}");
}

/// The collapse conserves the total energy, gravity's included, through
/// the first infall, where the smoothing lengths shrink fastest and the
/// adaptive softening's term matters; with θ = 0 (direct summation) every
/// pair term is antisymmetric and the momentum is conserved to round-off.
#[test]
fn a_self_gravitating_collapse_conserves_energy_and_momentum() {
    // One global step: every pair's terms act on both particles at once.
    let mut sim = evrard(&["gravity.theta=0", "gas.time_bins=1"]);
    let e0 = sim.total_energy();
    while sim.time < 0.8 {
        sim.step(0.8).unwrap();
    }
    let drift = (sim.total_energy() - e0).abs() / e0.abs();
    let (kinetic, _) = sim.energies();
    assert!(kinetic > 0.1, "the sphere has fallen in: K = {kinetic}");
    assert!(drift < 2e-3, "total energy changed by {drift:.2e} in {} steps", sim.steps);
    let scale: f64 = (0..sim.particles.len()).map(|i| sim.particles.mass[i] * sim.particles.velocity[i].norm()).sum();
    let momentum = sim.momentum().norm();
    assert!(momentum < 1e-12 * scale, "momentum {momentum:.2e} against Σ m|v| = {scale:.2e}");
}

/// A star in equilibrium stays so: the n = 1 polytrope, relaxed onto SPH's
/// equilibrium (the scene's three dynamical times), keeps its central
/// density within 2% for two dynamical times at a small size; laid out on
/// the exact profile without relaxing, it rings more than twice as much.
/// (The pressure-driven conductivity signal, which does not vanish in a
/// star, drained its core's heat: the core contracted, its mean density over
/// the second dynamical time 17% above the start at 2 400 particles.)
#[test]
fn a_polytrope_stays_in_equilibrium() {
    let largest_change = |relaxation: &str| {
        let keys = ["particles.spacing=0.15".to_string(), format!("initial.relaxation={relaxation}")];
        let scene = crate::scene::gas::GasScene::load_with("polytrope-3d", &keys).unwrap().0;
        let mut sim = GasSimulation::<Cubic, 3>::from_scene(&scene, Cubic).unwrap();
        let rho0 = crate::gas::problems::lane_emden::central_density(&sim);
        let mut worst: f64 = 0.0;
        while sim.time < 2.0 {
            let next = (sim.time + 0.1).min(2.0);
            while sim.time < next {
                sim.step(next).unwrap();
            }
            worst = worst.max((crate::gas::problems::lane_emden::central_density(&sim) / rho0 - 1.0).abs());
        }
        worst
    };
    let (relaxed, raw) = (largest_change("3"), largest_change("0"));
    assert!(relaxed < 0.02, "the relaxed star's central density changed by up to {relaxed:.4}");
    assert!(relaxed < 0.5 * raw, "the central density changed by up to {relaxed:.4} relaxed, {raw:.4} not");
}

/// `∇·v` and `|∇×v|` as the smoothing-length solve sums them: over a lattice
/// moving with a linear field `v = A x`, the divergence `tr A` and the curl's
/// length to the lattice sums' error, and each particle's values those of a
/// brute-force sum over every particle at its solved `h`, `ρ` and `Ω`.
#[test]
fn velocity_gradients_of_a_linear_field_at_the_solved_smoothing_lengths() {
    use crate::physics::springel_hernquist2002::{SmoothingLengthSettings, solve_among};
    let (domain, p) = crate::setup::BoxSetup::new(14, 1.0).build::<3>().unwrap();
    let n = p.len();
    let a = [[0.3, 0.5, -0.2], [0.1, -0.7, 0.4], [0.6, 0.2, 0.9]];
    let v: Vec<Vector<3>> = p
        .position
        .iter()
        .map(|x| Vector::new([0, 1, 2].map(|r| (0..3).map(|c| a[r][c] * x[c]).sum::<f64>())))
        .collect();
    let ids: Vec<u64> = (0..n as u64).collect();
    let among = Among { owned: n, rows: None, ids: &ids, whole: None, reach: f64::INFINITY, largest: &|x| x };
    let mut levels = crate::neighbours::LevelSearches::default();
    // The pressure–energy sums of a varying energy, against the same brute force.
    let u: Vec<f64> = p.position.iter().map(|x| 1.0 + x[0] + 0.5 * x[1] * x[2]).collect();
    let gradients = VelocityGradients { kernel: Cubic, v: &v, m: &p.mass, u: Some(&u) };
    let settings = SmoothingLengthSettings::default();
    let (found, values) =
        solve_among(Cubic, settings, &domain, &p.position, &p.mass, &vec![0.1; n], &among, &gradients, &mut levels)
            .unwrap();
    let curl = [a[2][1] - a[1][2], a[0][2] - a[2][0], a[1][0] - a[0][1]];
    let curl_length = (curl[0] * curl[0] + curl[1] * curl[1] + curl[2] * curl[2]).sqrt();
    let mut interior = 0;
    for i in 0..n {
        // Away from the box's faces, where the field does not wrap.
        if p.position[i].0.iter().any(|&c| !(0.3..0.7).contains(&c)) {
            continue;
        }
        interior += 1;
        let (div, rot) = (values[i].divergence, values[i].curl);
        assert!((div - 0.5).abs() < 0.01 * 0.5, "particle {i}: ∇·v {div}, tr A 0.5");
        assert!((rot - curl_length).abs() < 0.01 * curl_length, "particle {i}: |∇×v| {rot} against {curl_length}");
        let w = ScaledKernel::<Cubic, 3>::new(Cubic, SUPPORT_PER_H * found.h[i]);
        let (mut div_sum, mut curl_sum) = (0.0, [0.0; 3]);
        let (mut smoothed, mut slope) = (p.mass[i] * u[i] * w.w(0.0), 3.0 * p.mass[i] * u[i] * w.w(0.0));
        for j in (0..n).filter(|&j| j != i) {
            let r_ij = domain.separation(p.position[i], p.position[j]);
            let r = r_ij.norm();
            smoothed += p.mass[j] * u[j] * w.w(r);
            slope += p.mass[j] * u[j] * (3.0 * w.w(r) + r * w.dw_dr(r));
            let grad = r_ij * (w.dw_dr(r) / r);
            let v_ij = v[i] - v[j];
            div_sum -= p.mass[j] * v_ij.dot(grad);
            let c = [
                v_ij[1] * grad[2] - v_ij[2] * grad[1],
                v_ij[2] * grad[0] - v_ij[0] * grad[2],
                v_ij[0] * grad[1] - v_ij[1] * grad[0],
            ];
            for k in 0..3 {
                curl_sum[k] -= p.mass[j] * c[k];
            }
        }
        let scale = 1.0 / (found.omega[i] * found.density[i]);
        let brute = (div_sum * scale, scale * curl_sum.iter().map(|c| c * c).sum::<f64>().sqrt());
        let energies = (smoothed / found.density[i], -slope * scale / 3.0);
        let (got, tol) = (values[i].energies, 1e-12 * u[i]);
        assert!(
            (got.0 - energies.0).abs() < tol && (got.1 - energies.1).abs() < tol,
            "particle {i}: (ū, ǔ) {got:?} against {energies:?}"
        );
        assert!(
            (div - brute.0).abs() < 1e-12 && (rot - brute.1).abs() < 1e-12,
            "particle {i}: {:?} vs {brute:?}",
            (div, rot)
        );
    }
    assert!(interior > 100, "{interior} interior particles");
}

/// A contact in pressure balance, at rest: stripes of density 1 and 2
/// (equal masses, lattices of spacings in the ratio √2) with one pressure.
/// The standard scheme's pressure `(γ − 1)ρu` has a blip at each contact, where
/// `ρ` is smoothed over both sides and `u` is not, and pushes the particles
/// there; the pressure–energy scheme's `P̄` has almost none. Both schemes
/// hold the flow away from the contacts at rest alike.
#[test]
fn a_contact_in_pressure_balance_is_pushed_far_less_by_the_pressure_energy_scheme() {
    let peak = |formulation: GasFormulation| {
        let (domain, p) = pressure_balanced_stripes(48, 5.0 / 3.0);
        let settings = GasSettings { gamma: 5.0 / 3.0, formulation, conductivity: 0.0, ..Default::default() };
        let sim = GasSimulation::new(Cubic, domain, settings, p).unwrap();
        let pressure_spread = {
            let (lo, hi) = sim.pressure.iter().fold((f64::MAX, 0.0f64), |(lo, hi), &p| (lo.min(p), hi.max(p)));
            hi / lo - 1.0
        };
        let accel = sim.rates.acceleration.iter().map(|a| a.norm()).fold(0.0, f64::max);
        (accel, pressure_spread)
    };
    let (standard, standard_spread) = peak(GasFormulation::DensityEnergy);
    let (smoothed, smoothed_spread) = peak(GasFormulation::PressureEnergy);
    eprintln!(
        "contact at rest: largest |a| {standard:.3e} standard, {smoothed:.3e} pressure-energy; \
         pressure spread {standard_spread:.3e} and {smoothed_spread:.3e}"
    );
    assert!(standard_spread > 0.1, "the standard scheme's blip: {standard_spread}");
    assert!(smoothed_spread < 0.25 * standard_spread, "the smoothed pressure's spread {smoothed_spread}");
    assert!(smoothed < 0.25 * standard, "largest |a|: {smoothed} against {standard}");
}

/// The periodic unit square with `ρ = 2` for `¼ ≤ y < ¾` and 1 elsewhere, at
/// rest, `P = 1`: `n` particles across the dense stripe's rows, equal masses.
fn pressure_balanced_stripes(n: usize, gamma: f64) -> (Domain<2>, GasParticles<2>) {
    let domain = Domain::<2>::periodic_cube(1.0).unwrap();
    let mut p = GasParticles::<2>::default();
    let total = 0.5 * 2.0 + 0.5 * 1.0;
    let (dense, light) = (n, (n as f64 / 2f64.sqrt()).round() as usize);
    let count = dense * dense / 2 + light * light / 2;
    let mass = total / count as f64;
    for (rows, across, lo, rho) in [(dense / 2, dense, 0.25, 2.0), (light / 2, light, 0.75, 1.0)] {
        for r in 0..rows {
            for c in 0..across {
                let y = (lo + (r as f64 + 0.5) * 0.5 / rows as f64).rem_euclid(1.0);
                let x = (c as f64 + 0.5) / across as f64;
                p.push(Vector::new([x, y]), Vector::zeros(), mass, 1.0 / ((gamma - 1.0) * rho), 1.2 / across as f64);
            }
        }
    }
    (domain, p)
}
