//! The incompressible solvers (DFSPH, IISPH, PCISPH) at CI size: a tank at
//! rest, convergence of each solve on a compressed block, walls that hold,
//! the dam-break front, and the same bits for any thread count and across a
//! restart. Full-size figures are in the README.

use sph::io::checkpoint::RunState;
use sph::scene::{BUILT_IN, Scene};
use sph::simulation::Simulation;
use sph::studies::{dam_break, hydrostatic};

const SOLVERS: [&str; 3] = ["dfsph", "iisph", "pcisph"];

/// A built-in scene with some lines replaced and a `[solver]` table added.
fn built_in(name: &str, edits: &[(&str, &str)], solver: &str) -> Scene {
    let (_, _, text) = BUILT_IN.iter().find(|b| b.0 == name).unwrap();
    let mut text = text.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "{name} has no `{from}`");
        text = text.replacen(from, to, 1);
    }
    text.push_str(&format!("\n[solver]\n{solver}\n"));
    Scene::parse(&text, name).unwrap()
}

fn run_to<const D: usize>(sim: &mut Simulation<D>, t: f64) {
    while sim.time < t * (1.0 - 1e-12) {
        sim.step(t).unwrap();
    }
}

/// How deep the fluid reaches into the walls: the largest distance of a
/// fluid particle beyond the floor's or a side wall's face (0 if none is; a
/// particle's centre sits half a spacing inside the fluid at rest).
fn penetration<const D: usize>(sim: &Simulation<D>, inner_min: &[f64], inner_max: &[f64]) -> f64 {
    let p = &sim.particles;
    (0..p.len())
        .filter(|&i| !sim.wall[i])
        .flat_map(|i| {
            let x = p.position[i];
            (0..D).map(move |k| (inner_min[k] - x[k]).max(if k < D - 1 { x[k] - inner_max[k] } else { 0.0 }))
        })
        .fold(0.0, f64::max)
}

/// `hydrostatic-2d` at twice its spacing with each solver, for 1 s: the
/// pressure against `ρ₀ g d` in the depth bins of the WCSPH test, the mean
/// compression within the tolerance, no particle in a wall, and the fluid
/// nearly at rest.
#[test]
fn a_tank_at_rest_with_each_solver() {
    for solver in SOLVERS {
        let s = built_in("hydrostatic-2d", &[("spacing = 0.01", "spacing = 0.02")], &format!("method = \"{solver}\""));
        let mut sim = Simulation::<2>::from_scene(&s).unwrap();
        run_to(&mut sim, 1.0);
        let p = &sim.particles;
        let fluid: Vec<usize> = (0..p.len()).filter(|&i| !sim.wall[i]).collect();
        let positions: Vec<_> = fluid.iter().map(|&i| p.position[i]).collect();
        let pressures: Vec<_> = fluid.iter().map(|&i| p.pressure[i]).collect();
        let m = &sim.model;
        let bins = hydrostatic::pressure_bins(
            &positions,
            &pressures,
            0.0,
            m.gravity,
            m.rest_density,
            m.spacing,
            m.support_radius,
            4,
        );
        assert!(bins.len() >= 2, "{solver}: {bins:?}");
        for b in &bins {
            // Measured at this size: DFSPH 9.3%, IISPH 4.0%, PCISPH 2.8% at worst; at full
            // size (README) 1.0%, 2.1%, 2.7%.
            assert!((b.ratio - 1.0).abs() < 0.12, "{solver}: {b:?}");
        }
        let d = sim.diagnostics();
        assert!(
            d.mean_density_error < 2.0 * m.solve.density_tolerance,
            "{solver}: mean compression {}",
            d.mean_density_error
        );
        let depth = penetration(&sim, &[0.0, 0.0], &[0.5, 0.6]);
        assert!(depth < 0.5 * m.spacing, "{solver}: fluid {depth} m inside a wall");
        // Kinetic energy per unit mass against g·d, d = 0.5 m.
        let mass: f64 = fluid.iter().map(|&i| p.mass[i]).sum();
        let specific = d.kinetic_energy / mass / (9.81 * 0.5);
        // Measured at this size 0.5–1.3e-4; at full size 1.4–3.9e-6.
        assert!(specific < 3e-4, "{solver}: kinetic energy per unit mass {specific:e} g d");
    }
}

/// A block of fluid compressed by 1% in each direction, without gravity: each
/// solve brings the mean predicted compression below the tolerance within
/// `max_iterations`, and the diagnostics count the iterations.
#[test]
fn each_solve_converges_on_a_compressed_block() {
    for solver in SOLVERS {
        let text = format!(
            r#"
dimension = 2
end_time = 1.0
[particles]
spacing = 0.01
support_ratio = 2.0
[domain]
min = [-0.2, -0.2]
max = [0.4, 0.4]
[[fluid]]
min = [0.0, 0.0]
max = [0.2, 0.2]
[viscosity]
type = "none"
[solver]
method = "{solver}"
max_iterations = 500
"#
        );
        let s = Scene::parse(&text, "block").unwrap();
        let mut sim = Simulation::<2>::from_scene(&s).unwrap();
        for x in sim.particles.position.iter_mut() {
            *x = sph::math::Vector::from_fn(|k| 0.1 + 0.99 * (x[k] - 0.1));
        }
        let before = {
            let mut probe = sim.clone();
            probe.step(1e-3).unwrap();
            probe
        };
        assert!(before.solve_stats.pressure_iterations >= 1, "{solver}: no iteration on a compressed block");
        sim.step(1e-3).unwrap();
        let stats = sim.solve_stats;
        assert!(stats.unconverged == 0, "{solver}: did not converge in 500 iterations");
        assert!(stats.density_error <= sim.model.solve.density_tolerance, "{solver}: {stats:?}");
        let d = sim.diagnostics();
        assert_eq!(d.pressure_iterations, stats.pressure_iterations);
        assert_eq!(d.divergence_iterations > 0, solver == "dfsph", "{solver}: {d:?}");
        // The block expands: its density after the step is below the start's 1.02.
        assert!(d.max_density_error < 0.01, "{solver}: compression {} after the step", d.max_density_error);
    }
}

/// The 2D dam break at a coarse spacing with each solver: no fluid reaches a
/// wall particle's centre (a crossing would pass two), none clings to a wall away from the fluid, and the front stays within
/// 20% of Koshizuka & Oka (1996) for T ≤ 2.5 (the full-size figures are in the
/// README).
#[test]
fn dam_break_with_each_solver() {
    for solver in SOLVERS {
        let s = built_in(
            "dam-break-2d",
            &[("spacing = 0.0024333 ", "spacing = 0.0029 "), ("end_time = 0.26", "end_time = 0.22")],
            &format!("method = \"{solver}\""),
        );
        let mut sim = Simulation::<2>::from_scene(&s).unwrap();
        let xz = |sim: &Simulation<2>| {
            let p = &sim.particles;
            (0..p.len()).filter(|&i| !sim.wall[i]).map(|i| (p.position[i][0], p.position[i][1])).collect::<Vec<_>>()
        };
        let mut tracker = dam_break::FrontTracker::new(0.146, 9.81, sim.model.spacing, xz(&sim).into_iter());
        tracker.record(0.0, xz(&sim).into_iter());
        let (mut t, mut deepest) = (0.0, 0.0f64);
        while t < 0.22 {
            t += 0.01;
            run_to(&mut sim, t);
            tracker.record(sim.time, xz(&sim).into_iter());
            deepest = deepest.max(penetration(&sim, &[0.0, 0.0], &[0.584, 10.0]));
        }
        // No particle crosses a wall (two layers, 2 dx thick); none reaches a wall particle's centre.
        let dx = sim.model.spacing;
        eprintln!("{solver}: deepest into a wall {:.2} dx", deepest / dx);
        assert!(deepest < dx, "{solver}: fluid {:.2} dx inside a wall", deepest / dx);
        let worst = tracker.comparison(2.5).iter().map(|r| r.3.abs()).fold(0.0, f64::max);
        eprintln!("{solver}: front within {:.1}%", 100.0 * worst);
        assert!(worst < 0.20, "{solver}: the front deviates {:.1}%", 100.0 * worst);
        let glued = dam_break::clinging(&sim.domain, &sim.particles.position, &sim.wall, sim.model.support_radius);
        assert!(glued.is_empty(), "{solver}: {} particles cling to a wall", glued.len());
    }
}

/// One and two threads, and a run restarted from a checkpoint, give the same
/// particles bit for bit, with each solver.
#[test]
fn same_bits_for_any_thread_count_and_across_a_restart() {
    for solver in SOLVERS {
        let s = built_in(
            "dam-break-2d",
            &[("spacing = 0.0024333 ", "spacing = 0.006 ")],
            &format!("method = \"{solver}\""),
        );
        let run = |threads: usize, steps: usize| {
            rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
                let mut sim = Simulation::<2>::from_scene(&s).unwrap();
                for _ in 0..steps {
                    sim.step(f64::INFINITY).unwrap();
                }
                sim
            })
        };
        let (one, two) = (run(1, 70), run(2, 70));
        assert!(one.to_state("", 0, 1.0) == two.to_state("", 0, 1.0), "{solver}: 1 and 2 threads differ");
        // Stop between reorderings (every 20 steps) and continue from the bytes.
        let first = run(2, 33);
        let bytes = first.to_state("scene", 0, 1.0).to_bytes();
        let state = RunState::from_bytes(&bytes, "checkpoint").unwrap();
        let mut resumed = Simulation::<2>::from_state(&state, &s).unwrap();
        for _ in 33..70 {
            resumed.step(f64::INFINITY).unwrap();
        }
        assert!(resumed.to_state("", 0, 1.0) == two.to_state("", 0, 1.0), "{solver}: the restarted run differs");
    }
}
