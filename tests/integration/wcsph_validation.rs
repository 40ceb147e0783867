//! The weakly compressible solver against exact solutions and experiment, at
//! sizes that run in seconds (the README gives the full-size figures):
//! Poiseuille flow with every kernel, the Taylor–Green vortex at Re = 100 and
//! 1000, hydrostatic tanks in 2D and 3D at H = 2 dx and 3 dx, a closed tank
//! that stays at rest, and the dam break with each wall choice.

use sph::kernels::KernelKind;
use sph::math::Vector;
use sph::scene::Scene;
use sph::simulation::Simulation;
use sph::studies::{dam_break, hydrostatic, poiseuille, taylor_green};

use crate::common::{built_in, parse, run_to};

/// Plane Poiseuille flow between plates 1 mm apart, `n` particles across, ten
/// columns wide (periodic), with `kernel` at `H = ratio · dx`, to t = 0.8 s.
fn poiseuille_viscosity_error(kernel: KernelKind, ratio: f64, n: usize) -> f64 {
    let (width, dx) = (1e-3, 1e-3 / n as f64);
    let (length, wall) = (10.0 * dx, (ratio.ceil()) * dx);
    let text = format!(
        r#"
        dimension = 2
        end_time = 0.8
        gravity = [1e-4, 0.0]
        [particles]
        spacing = {dx}
        support_ratio = {ratio}
        kernel = "{kernel}"
        rest_density = 1000.0
        [domain]
        min = [0.0, {lo}]
        max = [{length}, {hi}]
        periodic = [true, false]
        [[fluid]]
        min = [0.0, 0.0]
        max = [{length}, {width}]
        [[wall]]
        min = [0.0, {wlo}]
        max = [{length}, 0.0]
        [[wall]]
        min = [0.0, {width}]
        max = [{length}, {whi}]
        [equation_of_state]
        type = "tait"
        sound_speed = 1.25e-4
        [density]
        method = "summation"
        [viscosity]
        type = "morris-1997"
        dynamic_viscosity = 1e-3
        "#,
        lo = -wall - dx,
        hi = width + wall + dx,
        wlo = -wall,
        whi = width + wall,
    );
    let scene = parse(&text);
    let mut sim = Simulation::<2>::from_scene(&scene).unwrap();
    run_to(&mut sim, scene.end_time);
    let p = &sim.particles;
    let samples = (0..p.len()).filter(|&i| !sim.wall[i]).map(|i| (p.position[i][1], p.velocity[i][0]));
    poiseuille::fitted_viscosity(samples, 1e-4, width).unwrap() / 1e-6 - 1.0
}

/// Every kernel's fitted viscosity is within 0.5% at 40 particles across, and
/// closer than at 20. Measured (20 → 40 across): cubic −0.89 → −0.22%,
/// quartic −0.74 → −0.18%, quintic −0.40 → −0.10%, Wendland C2 −0.79 → −0.19%,
/// C4 −0.63 → −0.15%, C6 −0.53 → −0.13%. The B-splines at their usual
/// `H = 3–4 dx`, the Wendland kernels at 4 dx (at 3 dx their viscous operator on a
/// sheared lattice is 0.3–1% weak). Müller's kernels are left out: poly6 is 1.8%
/// off, and spiky's cusp makes Morris's operator 19% weak.
#[test]
fn poiseuille_viscosity_with_each_kernel() {
    for (kernel, ratio) in [
        (KernelKind::Cubic, 4.0),
        (KernelKind::Quartic, 4.0),
        (KernelKind::Quintic, 3.0),
        (KernelKind::WendlandC2, 4.0),
        (KernelKind::WendlandC4, 4.0),
        (KernelKind::WendlandC6, 4.0),
    ] {
        let (coarse, fine) =
            (poiseuille_viscosity_error(kernel, ratio, 20), poiseuille_viscosity_error(kernel, ratio, 40));
        eprintln!(
            "{kernel} at H = {ratio} dx: viscosity error {:+.3}% (20 across), {:+.3}% (40 across)",
            100.0 * coarse,
            100.0 * fine
        );
        assert!(fine.abs() < 0.005, "{kernel}: {:+.3}% at 40 across", 100.0 * fine);
        assert!(fine.abs() < coarse.abs(), "{kernel}: the error does not fall: {coarse:+.2e} → {fine:+.2e}");
    }
}

/// The Taylor–Green vortex at 40², Re = 100 to t = 0.5 s and Re = 1000 to
/// t = 1 s, quintic (the built-in's) and Wendland C2: the kinetic energy within
/// 5% of `exp(−16π²νt/L²)` at every tenth of a second (measured: within 1.5%).
#[test]
fn taylor_green_decays_at_the_viscous_rate() {
    for kernel in ["quintic", "wendland-c2"] {
        for (mu, end) in [("0.01", 0.5), ("0.001", 1.0)] {
            let s = built_in(
                "taylor-green-2d",
                &[
                    ("spacing = 0.02", "spacing = 0.025"),
                    ("kernel = \"quintic\"", &format!("kernel = \"{kernel}\"")),
                    ("dynamic_viscosity = 0.01", &format!("dynamic_viscosity = {mu}")),
                ],
            );
            let nu: f64 = mu.parse().unwrap();
            let mut sim = Simulation::<2>::from_scene(&s).unwrap();
            let e0 = sim.diagnostics().kinetic_energy;
            let mut t = 0.0;
            while t < end - 1e-9 {
                t += 0.1;
                run_to(&mut sim, t);
                let expect = e0 * taylor_green::energy_ratio(nu, 1.0, sim.time);
                let e = sim.diagnostics().kinetic_energy;
                assert!((e / expect - 1.0).abs() < 0.05, "{kernel}, ν = {nu}, t = {}: E_k {e} vs {expect}", sim.time);
            }
            // A remeshing step leaves the fields of the remeshed state, not ρ₀ and p₀.
            let p = &sim.particles.pressure;
            let spread =
                p.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b)) - p.iter().fold(f64::INFINITY, |a, &b| a.min(b));
            assert!(spread > 0.01, "{kernel}: after remeshing the pressure is uniform ({spread} Pa spread)");
        }
    }
}

/// The set-up pressure is the exact `p₀ + ¼ρU²(cos 4πx/L + cos 4πy/L)`, and it
/// survives the first summation density: to 5% of its amplitude ¼ρU² (measured
/// 3%, the kernel's smoothing of a field of wavelength L/2 = 25 dx).
#[test]
fn taylor_green_starts_with_the_exact_pressure() {
    let s = built_in("taylor-green-2d", &[]);
    let mut sim = Simulation::<2>::from_scene(&s).unwrap();
    let exact = |x: Vector<2>| {
        let k = 4.0 * std::f64::consts::PI;
        0.25 * ((k * x[0]).cos() + (k * x[1]).cos())
    };
    let amplitude = 0.25;
    let p = &sim.particles;
    for i in 0..p.len() {
        assert!((p.pressure[i] - exact(p.position[i])).abs() < 1e-9 * amplitude, "set-up at {:?}", p.position[i].0);
    }
    sim.step(f64::INFINITY).unwrap();
    let p = &sim.particles;
    let worst = (0..p.len()).map(|i| (p.pressure[i] - exact(p.position[i])).abs()).fold(0.0, f64::max);
    assert!(worst < 0.05 * amplitude, "after one step: {worst} Pa off the exact pressure");
}

/// Depth-binned pressure of water at rest after 1 s against `ρ₀ g d`, one
/// support radius from walls and surface (the tanks are small).
fn hydrostatic_bins<const D: usize>(scene: &Scene) -> Vec<hydrostatic::DepthBin> {
    let mut sim = Simulation::<D>::from_scene(scene).unwrap();
    let fluid = sim.fluid_count();
    run_to(&mut sim, scene.end_time);
    assert!(sim.removed.is_empty() && sim.fluid_count() == fluid, "particles left the tank");
    let p = &sim.particles;
    let positions: Vec<_> = (0..p.len()).filter(|&i| !sim.wall[i]).map(|i| p.position[i]).collect();
    let pressures: Vec<_> = (0..p.len()).filter(|&i| !sim.wall[i]).map(|i| p.pressure[i]).collect();
    let m = &sim.model;
    hydrostatic::pressure_bins(
        &positions,
        &pressures,
        m.eos.pressure(m.rest_density),
        m.gravity,
        m.rest_density,
        m.spacing,
        m.support_radius,
        4,
    )
}

/// `p = ρ₀ g d` within 2% in 2D and 3D at H = 2 dx and 3 dx (measured within
/// 0.5%; before the consistent set-up and the lattice-normalised kernel the
/// slope was 1.022 in 2D at 3 dx and 1.033–1.036 in 3D at 2 dx).
#[test]
fn hydrostatic_pressure_in_2d_and_3d() {
    for ratio in ["2.0", "3.0"] {
        let s2 = built_in(
            "hydrostatic-2d",
            &[("spacing = 0.01", "spacing = 0.02"), ("support_ratio = 2.0", &format!("support_ratio = {ratio}"))],
        );
        let s3 = built_in(
            "hydrostatic-3d",
            &[
                ("spacing = 0.02 ", "spacing = 0.04 "),
                ("support_ratio = 2.0", &format!("support_ratio = {ratio}")),
                ("min = [-0.1, -0.1, -0.1]", "min = [-0.2, -0.2, -0.2]"),
                ("max = [0.5, 0.5, 0.6]", "max = [0.6, 0.6, 0.7]"),
            ],
        );
        for (d, bins) in [(2, hydrostatic_bins::<2>(&s2)), (3, hydrostatic_bins::<3>(&s3))] {
            assert!(bins.len() >= 2, "{d}D, H = {ratio} dx: {bins:?}");
            for b in &bins {
                assert!((b.ratio - 1.0).abs() < 0.02, "{d}D, H = {ratio} dx: {b:?}");
            }
        }
    }
}

/// The built-in tank with a lid, for 3 s: after the first half second (where
/// the particles where the surface meets the walls settle, at up to
/// 2.4e-3 √(g D) at full size), the largest speed of any fluid particle stays
/// below 2e-3 √(g D) at every frame, and ends below 1e-4 √(g D) (measured at full
/// size: 2.2e-5 √(g D) at 3 s; at H = 3 dx the columns beside the side walls
/// slide by half a spacing, to 2.7e-3 √(g D)).
#[test]
fn a_closed_tank_stays_at_rest() {
    let s = built_in(
        "hydrostatic-2d",
        &[
            ("spacing = 0.01", "spacing = 0.02"),
            ("end_time = 1.0", "end_time = 3.0"),
            ("inner_max = [0.5, 0.6]", "inner_max = [0.5, 0.6]\nopen_top = false"),
        ],
    );
    let mut sim = Simulation::<2>::from_scene(&s).unwrap();
    let depth = 0.5;
    let bound = 2e-3 * (9.81f64 * depth).sqrt();
    let fastest = |sim: &Simulation<2>| {
        let p = &sim.particles;
        (0..p.len()).filter(|&i| !sim.wall[i]).map(|i| p.velocity[i].norm()).fold(0.0, f64::max)
    };
    run_to(&mut sim, 0.5);
    let mut t = 0.5;
    while t < 3.0 - 1e-9 {
        t += 0.05;
        run_to(&mut sim, t);
        let v = fastest(&sim);
        assert!(v < bound, "t = {:.2} s: a particle moves at {v:.3e} m/s, above {bound:.3e}", sim.time);
    }
    let v = fastest(&sim);
    assert!(v < 0.05 * bound, "at 3 s a particle still moves at {v:.3e} m/s");
}

/// The dam break with each wall choice: no fluid particle clings to a wall
/// away from the fluid's body (at a/50 to T = 3 with no-slip walls, 8 did
/// before walls stopped pulling on the fluid); free-slip walls (the default for
/// artificial viscosity) slow no layer at the floor, no-slip walls slow some.
/// The front with no-slip walls is within 10% of Koshizuka & Oka for T ≤ 2.5
/// (measured 9.5%); with free slip the inviscid front runs ahead of the
/// experiment, by 16.7% at T = 2.32 at a/40 (measured; the bound is 20%).
#[test]
fn dam_break_with_each_wall_choice() {
    let cases = [("", "0.00365", "0.22", 0.20, false), ("[boundary]\nno_slip = true\n", "0.0029", "0.26", 0.10, true)];
    for (walls, spacing, end, front_bound, slowed) in cases {
        let s = built_in(
            "dam-break-2d",
            &[
                ("spacing = 0.0024333 ", &format!("spacing = {spacing} ")),
                ("end_time = 0.26", &format!("end_time = {end}")),
                ("[viscosity]", &format!("{walls}[viscosity]")),
            ],
        );
        let mut sim = Simulation::<2>::from_scene(&s).unwrap();
        let fluid = |sim: &Simulation<2>| {
            let p = &sim.particles;
            (0..p.len())
                .filter(|&i| !sim.wall[i])
                .map(|i| (p.position[i][0], p.position[i][1], p.velocity[i][0]))
                .collect::<Vec<_>>()
        };
        let xz = |f: Vec<(f64, f64, f64)>| f.into_iter().map(|(x, z, _)| (x, z));
        let mut tracker = dam_break::FrontTracker::new(0.146, 9.81, sim.model.spacing, xz(fluid(&sim)));
        tracker.record(0.0, xz(fluid(&sim)));
        let (mut t, mut layer) = (0.0, None);
        while t < s.end_time - 1e-9 {
            t += 0.01;
            run_to(&mut sim, t.min(s.end_time));
            let (time, _) = tracker.record(sim.time, xz(fluid(&sim)));
            if (time - 2.0).abs() < 0.1 {
                layer = tracker.floor_layer(fluid(&sim).into_iter());
            }
        }
        let rows = tracker.comparison(2.5);
        assert!(rows.len() >= 6, "{rows:?}");
        let worst = rows.iter().map(|r| r.3.abs()).fold(0.0, f64::max);
        eprintln!("walls {walls:?}: largest front deviation {:.1}%, floor layer {layer:?}", 100.0 * worst);
        assert!(worst < front_bound, "walls {walls:?}: front {:.1}% off", 100.0 * worst);
        let layer = layer.expect("the surge passed 2a near T = 2");
        assert_eq!(layer.rows > 0, slowed, "walls {walls:?}: {layer:?}");
        let glued = dam_break::clinging(&sim.domain, &sim.particles.position, &sim.wall, sim.model.support_radius);
        assert!(glued.is_empty(), "walls {walls:?}: {} particles cling to a wall", glued.len());
    }
}
