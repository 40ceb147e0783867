//! Bodies and their loads: the fluid's force on a body against the fluid's
//! own momentum change (Newton's third law, to round-off), Archimedes' force
//! on a body at rest, and a floating box (2D) and cube (3D) against
//! Archimedes' draft; the same
//! bits on any number of ranks and across a restart.

use sph::bodies::BodyKind;
use sph::math::Vector;
use sph::simulation::Simulation;

use crate::common::{built_in, parse};

/// A unit cube `[0, 1]³` as an OBJ text.
const CUBE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n\
f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";

/// A free block of fluid `[0, 1]^D` at rest density, with random
/// velocities, around a square body (a polygon in 2D, a cube mesh in 3D)
/// of side 0.3 and density 700 kg/m³, floating, no gravity, no other
/// walls, artificial viscosity (central pair forces, so the torques balance
/// too).
fn stirred_box<const D: usize>(method: &str, cube: &std::path::Path) -> Simulation<D> {
    let body = if D == 2 {
        "points = [[0.35, 0.35], [0.65, 0.35], [0.65, 0.65], [0.35, 0.65]]".to_string()
    } else {
        format!("file = {:?}, scale = 0.3, translate = [0.35, 0.35, 0.35]", cube.display().to_string())
    };
    let axes = |v: f64| vec![v; D].iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(", ");
    let text = format!(
        r#"
        dimension = {D}
        end_time = 1.0
        [particles]
        spacing = {dx}
        [domain]
        min = [{below}]
        max = [{above}]
        [[fluid]]
        min = [{zero}]
        max = [{one}]
        [[wall]]
        name = "body"
        mesh = {{ {body} }}
        floating = {{ density = 700.0 }}
        [equation_of_state]
        type = "tait"
        sound_speed = 10.0
        [viscosity]
        type = "artificial"
        alpha = 0.5
        [solver]
        method = "{method}"
        "#,
        dx = if D == 2 { 0.04 } else { 0.05 },
        zero = axes(0.0),
        one = axes(1.0),
        below = axes(-0.5),
        above = axes(1.5),
    );
    let mut sim = Simulation::<D>::from_scene(&parse(&text)).unwrap();
    // Reproducible pseudo-random velocities of 0.1 m/s.
    let mut state = 12345u64;
    let mut random = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for i in 0..sim.particles.len() {
        if !sim.wall[i] {
            sim.particles.velocity[i] = Vector::from_fn(|_| 0.2 * random());
        }
    }
    sim
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn to3<const D: usize>(v: Vector<D>) -> [f64; 3] {
    std::array::from_fn(|k| if k < D { v[k] } else { 0.0 })
}

/// Newton's third law between the fluid and a body: over a step, the
/// fluid's momentum change is the body's load times the step, opposite, and
/// the same for the angular momentum about the body's centre (with no
/// gravity and fluid-fluid forces that cancel in pairs). With the
/// incompressible solvers the body's own momentum change over the step is
/// its load times the step too: it moved with the pressure that made the
/// load (the coupling inside the solve). Returns the largest imbalance
/// relative to the load's size.
fn imbalance<const D: usize>(method: &str, cube: &std::path::Path) -> f64 {
    let mut sim = stirred_box::<D>(method, cube);
    // A first step for the rates (WCSPH kicks with those of the state); steps
    // of 5 ms (an incompressible step's limit would be a tenth of a second).
    sim.step(0.005).unwrap();
    let before = sim.particles.velocity.clone();
    let body_before = sim.bodies[0].frame();
    sim.step(0.01).unwrap();
    let dt = sim.dt;
    let body = &sim.bodies[0];
    let BodyKind::Floating(rigid) = &body.kind else { panic!("{method}: the body does not float") };
    let p = &sim.particles;
    let fluid: Vec<usize> = (0..p.len()).filter(|&i| !sim.wall[i]).collect();
    // WCSPH: the rates the second half-kick used are those the load came from;
    // for the incompressible solvers the step's velocity change is the impulse.
    let incompressible = method != "wcsph";
    let change = |i: usize| -> Vector<D> {
        if incompressible { (p.velocity[i] - before[i]) * (p.mass[i] / dt) } else { sim.acceleration[i] * p.mass[i] }
    };
    // The incompressible step's load is of the positions before the drift.
    let centre = if incompressible { body.centre() - body.frame().velocity * dt } else { body.centre() };
    let force: Vector<D> = fluid.iter().map(|&i| change(i)).sum();
    let size = body.load.force.norm();
    assert!(size > 0.0, "{method}: no load on the body");
    let force_error = (force + body.load.force).norm() / size;
    let positions: Vec<Vector<D>> = if incompressible {
        fluid.iter().map(|&i| p.position[i] - p.velocity[i] * dt).collect()
    } else {
        fluid.iter().map(|&i| p.position[i]).collect()
    };
    let mut torque = [0.0; 3];
    for (&i, x) in fluid.iter().zip(&positions) {
        let t = cross(to3(*x - centre), to3(change(i)));
        (0..3).for_each(|k| torque[k] += t[k]);
    }
    let torque_size = body.load.torque.iter().map(|t| t * t).sum::<f64>().sqrt().max(size * 0.3);
    let torque_error = (0..3).map(|k| (torque[k] + body.load.torque[k]).powi(2)).sum::<f64>().sqrt() / torque_size;
    // The body's kick: M ΔV = F dt (no gravity).
    let kick_error = if incompressible {
        let change = (body.frame().velocity - body_before.velocity) * (rigid.mass / dt);
        (change - body.load.force).norm() / size
    } else {
        0.0
    };
    println!(
        "{method} {D}D: force {:?}, imbalance {force_error:.2e}, torque imbalance {torque_error:.2e}, body kick {kick_error:.2e}",
        body.load.force.0
    );
    force_error.max(torque_error).max(kick_error)
}

/// The body's load is the reaction to what its particles do to the fluid:
/// to round-off with WCSPH (the reference pair terms against the fast
/// loops), to the pair table's single precision with DFSPH.
#[test]
fn a_body_takes_what_the_fluid_gives_to_round_off() {
    let dir = tempfile::tempdir().unwrap();
    let cube = dir.path().join("cube.obj");
    std::fs::write(&cube, CUBE_OBJ).unwrap();
    assert!(imbalance::<2>("wcsph", &cube) < 1e-9);
    assert!(imbalance::<3>("wcsph", &cube) < 1e-9);
    for method in ["dfsph", "iisph", "pcisph"] {
        assert!(imbalance::<2>(method, &cube) < 1e-5, "{method}");
    }
    assert!(imbalance::<3>("dfsph", &cube) < 1e-5);
}

/// Archimedes on a body at rest in 3D: a box (the shipped SPHERIC obstacle
/// mesh, 0.161 × 0.403 × 0.161 m, 8 × 20 × 8 lattice points at dx = 0.02 m,
/// placed half a spacing's play from the lattice on each side) held under
/// water at rest takes the weight of the water it displaces, upwards: within
/// 5% with WCSPH (the Adami wall pressure). With DFSPH the wall pressure
/// mirrors each fluid particle's and the force is 10.6% short at this
/// spacing: the bound checks it stays there.
#[test]
fn a_body_at_rest_under_water_takes_the_weight_of_the_water_it_displaces() {
    for method in ["wcsph", "dfsph"] {
        let text = format!(
            r#"
            dimension = 3
            end_time = 0.3
            gravity = [0.0, 0.0, -9.81]
            [particles]
            spacing = 0.02
            [domain]
            min = [-0.06, -0.06, -0.06]
            max = [0.38, 0.58, 0.5]
            [[fluid]]
            min = [0.0, 0.0, 0.0]
            max = [0.32, 0.52, 0.36]
            hydrostatic = true
            [[container]]
            inner_min = [0.0, 0.0, 0.0]
            inner_max = [0.32, 0.52, 0.44]
            open_top = true
            [[wall]]
            name = "block"
            mesh = {{ file = "meshes/spheric-obstacle.obj", translate = [0.0795, 0.0585, 0.0995] }}
            [equation_of_state]
            type = "tait"
            sound_speed = 20.0
            [density]
            method = "continuity"
            diffusion = 0.1
            [viscosity]
            type = "artificial"
            alpha = 0.05
            [solver]
            method = "{method}"
            "#
        );
        let scene = parse(&text);
        let mut sim = Simulation::<3>::from_scene(&scene).unwrap();
        let (mut sum, mut samples) = (Vector::<3>::zeros(), 0);
        while sim.time < 0.3 * (1.0 - 1e-12) {
            sim.step(0.3).unwrap();
            if sim.time > 0.15 {
                sum += sim.bodies[0].load.force;
                samples += 1;
            }
        }
        let force = sum * (1.0 / samples as f64);
        let archimedes = 1000.0 * 9.81 * 0.161 * 0.403 * 0.161;
        println!("{method}: mean force {:?} N over 0.15 < t ≤ 0.3 s, Archimedes {archimedes:.2} N", force.0);
        let bound = if method == "wcsph" { 0.05 } else { 0.12 };
        assert!((force[2] / archimedes - 1.0).abs() < bound, "{method}: {} N against {archimedes} N", force[2]);
        assert!(force[0].abs().max(force[1].abs()) < 0.02 * archimedes, "{method}: sideways {:?}", force.0);
    }
}

/// The floating box of `floating-box-2d` at a small size (dx = 0.02 m, the
/// box 10 × 5 particles) with `solver` and `edits` to the scene, to t = 4 s:
/// how it floats.
fn floating_box(solver: &str, edits: &[(&str, &str)]) -> Floating {
    let table = format!("[solver]\nmethod = \"{solver}\"\n\n[output]");
    let mut all = vec![("spacing = 0.01 ", "spacing = 0.02 "), ("[output]", table.as_str())];
    all.extend_from_slice(edits);
    let scene = built_in("floating-box-2d", &all);
    let mut sim = Simulation::<2>::from_scene(&scene).unwrap();
    let mut record = Vec::new();
    while sim.time < 4.0 * (1.0 - 1e-12) {
        sim.step(4.0).unwrap();
        let frame = sim.bodies[0].frame();
        record.push((sim.time, frame.centre[1], frame.orientation.angle_about_z(), frame.velocity[1]));
    }
    let window = |from: f64, to: f64| record.iter().filter(move |r| r.0 >= from && r.0 <= to);
    let heave = |from: f64, to: f64| {
        let (lo, hi) = window(from, to).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| (l.min(r.1), h.max(r.1)));
        0.5 * (hi - lo)
    };
    let n = window(3.0, 4.0).count() as f64;
    let mean_y = window(3.0, 4.0).map(|r| r.1).sum::<f64>() / n;
    // The box is 0.1 m tall: the draft T with the water risen by 0.2 T / 1 m
    // puts the centre at y = 0.5 + 0.2 T − T + 0.05.
    let draft = (0.55 - mean_y) / 0.8;
    let angle = window(3.0, 4.0).map(|r| r.2.abs()).fold(0.0, f64::max).to_degrees();
    let (early, late) = (heave(0.5, 1.5), heave(3.0, 4.0));
    let late_speed = window(3.0, 4.0).map(|r| r.3.abs()).fold(0.0, f64::max);
    println!(
        "{solver} {edits:?}: draft {draft:.4} m, |angle| ≤ {angle:.2e}°, heave ±{early:.4} m → ±{late:.4} m, |vy| ≤ {late_speed:.4} m/s over 3–4 s"
    );
    Floating { draft, angle, early, late, late_speed }
}

/// How the box of [`floating_box`] floats.
struct Floating {
    /// The mean draft over 3 ≤ t ≤ 4 s (m).
    draft: f64,
    /// The largest |angle| over 3 ≤ t ≤ 4 s (degrees).
    angle: f64,
    /// Half the heave's range over 0.5–1.5 s (m).
    early: f64,
    /// Half the heave's range over 3–4 s (m).
    late: f64,
    /// The largest vertical speed over 3–4 s (m/s).
    late_speed: f64,
}

/// The floating box with WCSPH: over 3 ≤ t ≤ 4 s it floats level
/// (|angle| < 1°), its mean draft within 5% of Archimedes' 0.05 m, its heave
/// decaying.
#[test]
fn a_floating_box_floats_level_at_its_archimedes_draft() {
    let Floating { draft, angle, early, late, .. } = floating_box("wcsph", &[]);
    assert!((draft / 0.05 - 1.0).abs() < 0.05, "draft {draft} m");
    assert!(angle < 1.0, "angle {angle}°");
    assert!(late < 0.8 * early, "the heave does not decay: ±{early} m then ±{late} m");
}

/// The floating box with the incompressible solvers, the body moving inside
/// their pressure solves, at the artificial viscosity α = 0.1 that keeps
/// them still in a tank at rest (at the scene's α = 0.02 their tank at rest
/// is not still). At this size they miss the scene's bounds a little: the
/// draft is 2.6–5.3% short and the box rolls to 1.3° (the full size is in
/// the README); the test holds them to 6% and 2°, its heave decaying.
/// (One test per solver, so that they run side by side.)
fn floats_at_its_draft_with(solver: &str) {
    let Floating { draft, angle, early, late, .. } = floating_box(solver, &[("alpha = 0.02", "alpha = 0.1")]);
    assert!((draft / 0.05 - 1.0).abs() < 0.06, "{solver}: draft {draft} m");
    assert!(angle < 2.0, "{solver}: angle {angle}°");
    assert!(late < 0.5 * early, "{solver}: the heave does not decay: ±{early} m then ±{late} m");
}

#[test]
fn a_floating_box_floats_at_its_archimedes_draft_with_dfsph() {
    floats_at_its_draft_with("dfsph");
}

/// As [`a_floating_box_floats_at_its_archimedes_draft_with_dfsph`].
#[test]
fn a_floating_box_floats_at_its_archimedes_draft_with_iisph() {
    floats_at_its_draft_with("iisph");
}

/// As [`a_floating_box_floats_at_its_archimedes_draft_with_dfsph`].
#[test]
fn a_floating_box_floats_at_its_archimedes_draft_with_pcisph() {
    floats_at_its_draft_with("pcisph");
}

/// A box ten times lighter than the water (density 100 kg/m³) floats with
/// DFSPH: the fluid's added mass in heave is many times the body's, and the
/// body moving with the solve's pressure settles at Archimedes' draft of
/// 0.01 m, its heave over 3–4 s below half that over 0.5–1.5 s and its speed
/// below 1.5 cm/s (taking the velocity of the step's start into the solve
/// instead, 0.68 of it and 2.6 cm/s).
#[test]
fn a_light_box_settles_at_its_draft_with_dfsph() {
    let Floating { draft, angle, early, late, late_speed } = floating_box(
        "dfsph",
        &[("alpha = 0.02", "alpha = 0.1"), ("floating = { density = 500.0 }", "floating = { density = 100.0 }")],
    );
    // The draft formula of `floating_box` holds for any density.
    assert!((draft / 0.01 - 1.0).abs() < 0.1, "draft {draft} m");
    assert!(angle < 1.0, "angle {angle}°");
    assert!(late < 0.5 * early, "the heave does not settle: ±{early} m then ±{late} m");
    assert!(late_speed < 0.015, "the box still moves at {late_speed} m/s");
}

/// A cube mesh 0.15 m wide of density 500 kg/m³ released with its bottom at
/// the surface of water 0.3 m deep in a tank 0.6 m square (dx = 0.0375 m,
/// the cube 4 particles wide): over 1 ≤ t ≤ 2 s its mean draft is within 5%
/// of Archimedes' 0.075 m (the water risen by the displaced volume over the
/// tank's area), it stays level and centred, and its heave decays.
#[test]
fn a_floating_cube_floats_level_at_its_archimedes_draft_in_3d() {
    let dir = tempfile::tempdir().unwrap();
    let cube = dir.path().join("cube.obj");
    std::fs::write(&cube, CUBE_OBJ).unwrap();
    let text = format!(
        r#"
        dimension = 3
        end_time = 2.0
        gravity = [0.0, 0.0, -9.81]
        [particles]
        spacing = 0.0375
        kernel = "wendland-c2"
        [domain]
        min = [-0.1, -0.1, -0.1]
        max = [0.7, 0.7, 0.8]
        [[fluid]]
        min = [0.0, 0.0, 0.0]
        max = [0.6, 0.6, 0.3]
        hydrostatic = true
        [[container]]
        inner_min = [0.0, 0.0, 0.0]
        inner_max = [0.6, 0.6, 0.6]
        open_top = true
        [[wall]]
        name = "cube"
        mesh = {{ file = {:?}, scale = 0.15, translate = [0.225, 0.225, 0.3] }}
        floating = {{ density = 500.0 }}
        [equation_of_state]
        type = "tait"
        sound_speed = 20.0
        [density]
        method = "continuity"
        diffusion = 0.1
        [viscosity]
        type = "artificial"
        alpha = 0.02
        "#,
        cube.display().to_string()
    );
    let mut sim = Simulation::<3>::from_scene(&parse(&text)).unwrap();
    let mut record = Vec::new();
    while sim.time < 2.0 * (1.0 - 1e-12) {
        sim.step(2.0).unwrap_or_else(|e| panic!("{e}"));
        let frame = sim.bodies[0].frame();
        let q = frame.orientation.0;
        let tilt = 2.0 * (q[1] * q[1] + q[2] * q[2]).sqrt().min(1.0).asin().to_degrees();
        record.push((sim.time, frame.centre, tilt));
    }
    let window = |from: f64, to: f64| record.iter().filter(move |r| r.0 >= from && r.0 <= to);
    let heave = |from: f64, to: f64| {
        let (lo, hi) =
            window(from, to).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| (l.min(r.1[2]), h.max(r.1[2])));
        0.5 * (hi - lo)
    };
    let n = window(1.0, 2.0).count() as f64;
    let mean_z = window(1.0, 2.0).map(|r| r.1[2]).sum::<f64>() / n;
    // The water rises by 0.15² T / 0.6²; the centre is 0.075 m above the bottom.
    let draft = (0.3 - (mean_z - 0.075)) / (1.0 - 0.15 * 0.15 / 0.36);
    let tilt = record.iter().map(|r| r.2).fold(0.0, f64::max);
    let off_centre = record.iter().map(|r| (r.1[0] - 0.3).abs().max((r.1[1] - 0.3).abs())).fold(0.0, f64::max);
    let (early, late) = (heave(0.2, 1.0), heave(1.0, 2.0));
    println!(
        "draft {draft:.4} m (Archimedes 0.075 m), tilt ≤ {tilt:.2e}°, off centre {off_centre:.1e} m, heave ±{early:.4} m → ±{late:.4} m"
    );
    assert!((draft / 0.075 - 1.0).abs() < 0.05, "draft {draft} m");
    assert!(tilt < 1.0, "tilt {tilt}°");
    assert!(off_centre < 1e-3, "the cube drifts {off_centre} m off the centre");
    assert!(late < 0.8 * early, "the heave does not decay: ±{early} m then ±{late} m");
}

/// The floating box on several ranks writes the serial checkpoint and body
/// record, with WCSPH and with DFSPH (whose solve moves the body), and a
/// state saved mid-run continues bit for bit.
#[test]
fn a_floating_body_has_the_same_bits_on_any_number_of_ranks_and_across_a_restart() {
    let dir = tempfile::tempdir().unwrap();
    for method in ["wcsph", "dfsph"] {
        let solver = format!("solver.method={method}");
        let args = ["floating-box-2d", "--set", "particles.spacing=0.04", "--set", &solver, "--end-time", "0.2"];
        let expected = crate::common::run_into(&dir.path().join(format!("{method}-serial")), &args);
        let mut with_ranks = args.to_vec();
        with_ranks.extend(["--ranks", "3"]);
        let found = crate::common::run_into(&dir.path().join(format!("{method}-ranks")), &with_ranks);
        let pick = |files: &[(String, Vec<u8>)], name: &str| files.iter().find(|f| f.0 == name).unwrap().1.clone();
        for name in ["checkpoint.bin", "bodies.csv"] {
            assert!(pick(&found, name) == pick(&expected, name), "{method}: {name} differs on 3 ranks");
        }
        let bodies = String::from_utf8(pick(&expected, "bodies.csv")).unwrap();
        assert!(bodies.starts_with("t,body,x,y,angle,vx,vy,omega,fx,fy,torque\n"), "{bodies}");
    }

    for method in ["wcsph", "dfsph"] {
        let (straight, continued) = crate::common::straight_and_continued("floating-box-2d", method, 30);
        assert!(continued.particles == straight.particles, "{method}: the continued run differs");
        assert!(continued.bodies == straight.bodies, "{method}: the continued body differs");
    }
}
