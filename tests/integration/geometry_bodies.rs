//! Scenes with mesh walls and fluid volumes, and walls that move: the
//! particles they place against the geometry, and moving walls against an
//! analytic flow.

use sph::geometry::Mesh;
use sph::math::Vector;
use sph::simulation::Simulation;

use crate::common::{built_in, parse, run_to};

fn fluid<const D: usize>(sim: &Simulation<D>) -> Vec<Vector<D>> {
    (0..sim.particles.len()).filter(|&i| !sim.wall[i]).map(|i| sim.particles.position[i]).collect()
}

fn walls<const D: usize>(sim: &Simulation<D>) -> Vec<usize> {
    (0..sim.particles.len()).filter(|&i| sim.wall[i]).collect()
}

/// A 2D tank: a box of fluid `[0, 1] × [0, 0.5]` and, as the walls, either a
/// container or the polygon of the same cavity with its solid outside.
fn tank_2d(walls: &str, fluid: &str) -> String {
    format!(
        r#"
        dimension = 2
        end_time = 0.1
        gravity = [0.0, -9.81]
        [particles]
        spacing = 0.02
        [domain]
        min = [-0.1, -0.1]
        max = [1.1, 0.8]
        {fluid}
        {walls}
        [equation_of_state]
        type = "tait"
        max_speed = 2.0
        "#
    )
}

/// A polygon fluid fills the lattice points of its inside: a square polygon
/// places the particles of the same box, at the same places.
#[test]
fn a_polygon_fluid_places_the_particles_of_its_box() {
    let container = "[[container]]\ninner_min = [0.0, 0.0]\ninner_max = [1.0, 0.7]\nopen_top = true";
    let boxed =
        Simulation::<2>::from_scene(&parse(&tank_2d(container, "[[fluid]]\nmin = [0.0, 0.0]\nmax = [1.0, 0.5]")))
            .unwrap();
    let polygon = Simulation::<2>::from_scene(&parse(&tank_2d(
        container,
        "[[fluid]]\nmesh = { points = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.5], [0.0, 0.5]] }",
    )))
    .unwrap();
    let key = |x: &Vector<2>| ((x[0] * 1e6).round() as i64, (x[1] * 1e6).round() as i64);
    let mut a: Vec<_> = fluid(&boxed).iter().map(key).collect();
    let mut b: Vec<_> = fluid(&polygon).iter().map(key).collect();
    a.sort_unstable();
    b.sort_unstable();
    assert_eq!(a.len(), 50 * 25);
    assert_eq!(a, b, "the same lattice points");
    assert_eq!(polygon.cleared, 0);
}

/// Box walls keep the fluid off as mesh walls do: at dx = 0.04 m the water
/// 0.5 m deep of `floating-box-2d` fills 13 rows to y = 0.50 m and the box
/// above it starts its particles at y = 0.52 m; the five fluid points on the
/// box's bottom face (half a spacing below its particles) are left out and
/// counted, and no fluid particle is closer than a spacing to a wall
/// particle (the fluid beside the box's lower corners is √5/2 spacings from
/// them).
#[test]
fn box_walls_leave_out_the_fluid_on_their_faces() {
    let scene = built_in("floating-box-2d", &[("spacing = 0.01 ", "spacing = 0.04 ")]);
    let sim = Simulation::<2>::from_scene(&scene).unwrap();
    let dx = 0.04;
    assert_eq!(sim.cleared, 5);
    let walls: Vec<Vector<2>> = walls(&sim).into_iter().map(|i| sim.particles.position[i]).collect();
    for x in fluid(&sim) {
        let nearest = walls.iter().map(|w| (*w - x).norm()).fold(f64::INFINITY, f64::min);
        assert!(nearest > dx * (1.0 - 1e-9), "fluid at {x:?} is {nearest} m from a wall particle");
    }
}

/// A polygon wall with its solid outside holds the fluid like a container:
/// its wall particles lie outside the cavity within the layers' depth, with
/// unit normals pointing back to the surface and the distance to it as
/// depth; the fluid keeps half a spacing clear of the surface, and the
/// points left out are counted.
#[test]
fn a_polygon_tank_places_walls_outside_and_fluid_clear_of_its_surface() {
    let cavity = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.7], [0.0, 0.7]];
    let text = tank_2d(
        &format!("[[wall]]\nmesh = {{ points = {cavity:?} }}\nsolid = \"outside\""),
        // The fluid box overhangs the cavity by one spacing on the left: that column is left out.
        "[[fluid]]\nmin = [-0.02, 0.0]\nmax = [1.0, 0.5]",
    );
    let sim = Simulation::<2>::from_scene(&parse(&text)).unwrap();
    let mesh = Mesh::<2>::polygon("cavity", cavity.iter().map(|&p| Vector::new(p)).collect()).unwrap();
    let dx = 0.02;
    let distance = |x: Vector<2>| {
        let (inside, to_left, to_right, to_floor, to_top) =
            (mesh.winding_number(x) > 0.5, x[0], 1.0 - x[0], x[1], 0.7 - x[1]);
        let d = if inside {
            to_left.min(to_right).min(to_floor).min(to_top)
        } else {
            let cx = x[0].clamp(0.0, 1.0) - x[0];
            let cy = x[1].clamp(0.0, 0.7) - x[1];
            (cx * cx + cy * cy).sqrt()
        };
        (inside, d)
    };
    for x in fluid(&sim) {
        let (inside, d) = distance(x);
        assert!(inside && d >= 0.5 * dx - 1e-12, "fluid at {x:?} is {d} m from the wall");
    }
    assert_eq!(fluid(&sim).len(), 50 * 25, "the overhanging column is left out");
    assert_eq!(sim.cleared, 25);
    let depth = (2.0f64 - 1e-9).ceil() * dx;
    for i in walls(&sim) {
        let x = sim.particles.position[i];
        let (inside, d) = distance(x);
        assert!(!inside || d == 0.0, "wall particle {x:?} in the cavity");
        assert!(d <= depth + 1e-12, "wall particle {x:?} {d} m deep");
        assert!((sim.wall_depth[i] - d).abs() < 1e-12, "depth {} at {x:?}, expected {d}", sim.wall_depth[i]);
        let n = sim.wall_normal[i];
        assert!((n.norm() - 1.0).abs() < 1e-12);
        if d > 0.0 {
            // The normal leads back to the surface, a depth away.
            let (_, back) = distance(x + n * d);
            assert!(back < 1e-9, "normal {n:?} at {x:?} misses the surface by {back}");
        }
    }
    // Every lattice point within the depth outside the cavity is a wall particle.
    let expected = (0..60)
        .flat_map(|i| (0..45).map(move |j| Vector::new([-0.09 + i as f64 * dx, -0.09 + j as f64 * dx])))
        .filter(|&x| {
            let (inside, d) = distance(x);
            (!inside || d == 0.0) && d <= depth
        })
        .count();
    assert_eq!(walls(&sim).len(), expected);
}

/// The shipped cylinder tank, small: the fluid is inside the cavity and below
/// the tilted plane, a spacing or more from every wall particle (the
/// lattice's own spacing); the wall particles are outside it.
#[test]
fn the_mesh_tank_places_fluid_in_the_cavity_and_walls_outside() {
    let scene = built_in("mesh-tank-3d", &[("spacing = 0.01 ", "spacing = 0.025 ")]);
    let sim = Simulation::<3>::from_scene(&scene).unwrap();
    let (r, height) = (0.25, 0.4);
    let dx = 0.025;
    let fluid = fluid(&sim);
    assert!(fluid.len() > 500, "{} fluid particles", fluid.len());
    let normal = Vector::new([0.258819, 0.0, 0.965926]);
    for &x in &fluid {
        let radial = (x[0] * x[0] + x[1] * x[1]).sqrt();
        // The polygonal cylinder's flats are inside the circle by r(1 − cos(π/48)).
        let flat = r * (std::f64::consts::PI / 48.0).cos();
        assert!(radial <= flat && x[2] >= 0.0, "fluid at {x:?}");
        assert!((x - Vector::new([0.0, 0.0, 0.15])).dot(normal) <= 1e-12, "fluid above the plane at {x:?}");
    }
    let wall_positions: Vec<Vector<3>> = walls(&sim).into_iter().map(|i| sim.particles.position[i]).collect();
    let close = sph::geometry::fill::near_any(&fluid, &wall_positions, dx * (1.0 - 1e-9));
    assert!(close.iter().all(|c| !c), "fluid closer than a spacing to a wall particle");
    for i in walls(&sim) {
        let x = sim.particles.position[i];
        let radial = (x[0] * x[0] + x[1] * x[1]).sqrt();
        let outside = radial >= r * (std::f64::consts::PI / 48.0).cos() - 1e-9 || x[2] <= 1e-9 || x[2] >= height - 1e-9;
        assert!(outside, "wall particle inside the cavity at {x:?}");
    }
}

/// A mesh that is not closed is refused with the file and the reason.
#[test]
fn an_open_mesh_is_refused_with_its_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("open.obj");
    // A tetrahedron with one face missing.
    std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\n").unwrap();
    let text = format!(
        r#"
        dimension = 3
        end_time = 0.1
        [particles]
        spacing = 0.1
        [domain]
        min = [-1.0, -1.0, -1.0]
        max = [2.0, 2.0, 2.0]
        [[fluid]]
        min = [1.2, 1.2, 1.2]
        max = [1.8, 1.8, 1.8]
        [[wall]]
        mesh = {{ file = "{}" }}
        [equation_of_state]
        type = "tait"
        max_speed = 1.0
        "#,
        path.display()
    );
    let e = Simulation::<3>::from_scene(&parse(&text)).unwrap_err().to_string();
    assert!(e.contains("wall[0].mesh") && e.contains("open.obj") && e.contains("not closed"), "{e}");
}

/// Couette flow: fluid between a still floor and a lid sliding at `U` along
/// the periodic axis reaches the linear profile `u = U y / L`. The lid's
/// velocity reaches the fluid only through the moving-wall terms (a planted
/// error that drops them leaves the fluid at rest).
fn couette_error(method: &str) -> f64 {
    let (width, n) = (1e-3, 20usize);
    let dx = width / n as f64;
    let (length, wall) = (10.0 * dx, 3.0 * dx);
    let speed = 1.25e-5;
    let text = format!(
        r#"
        dimension = 2
        end_time = 1.0
        [particles]
        spacing = {dx}
        support_ratio = 3.0
        kernel = "quintic"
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
        name = "lid"
        min = [0.0, {width}]
        max = [{length}, {whi}]
        motion = {{ type = "translation", velocity = [{speed}, 0.0] }}
        [equation_of_state]
        type = "tait"
        sound_speed = 1.25e-4
        [density]
        method = "summation"
        [viscosity]
        type = "morris-1997"
        dynamic_viscosity = 1e-3
        [solver]
        method = "{method}"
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
    (0..p.len())
        .filter(|&i| !sim.wall[i])
        .map(|i| (p.velocity[i][0] - speed * p.position[i][1] / width).abs() / speed)
        .fold(0.0, f64::max)
}

#[test]
fn a_sliding_lid_drives_the_linear_couette_profile() {
    for method in ["wcsph", "dfsph"] {
        let error = couette_error(method);
        println!("{method}: largest deviation from u = U y/L: {:.3}% of U", 100.0 * error);
        assert!(error < 0.02, "{method}: the profile is {:.2}% of U off the line", 100.0 * error);
    }
}

/// A wall whose motion stands still (a piston of zero stroke) gives the same
/// bits as a still wall.
#[test]
fn a_motionless_body_changes_no_bit() {
    let mut scene = built_in("dam-break-2d", &[("spacing = 0.0024333", "spacing = 0.01")]);
    scene.wall.push(sph::scene::WallBox {
        name: Some("paddle".into()),
        min: vec![0.45, 0.0],
        max: vec![0.47, 0.1],
        mesh: None,
        solid: Default::default(),
        motion: None,
        floating: None,
    });
    let mut moving = scene.clone();
    moving.wall.last_mut().unwrap().motion =
        Some(sph::scene::MotionConfig::Piston { direction: vec![1.0, 0.0], stroke: 0.0, period: 1.0 });
    let mut a = Simulation::<2>::from_scene(&scene).unwrap();
    let mut b = Simulation::<2>::from_scene(&moving).unwrap();
    assert_eq!(b.bodies.len(), 1);
    run_to(&mut a, 0.02);
    run_to(&mut b, 0.02);
    assert_eq!(a.particles, b.particles);
}

fn sph_run(dir: &std::path::Path, args: &[&str]) -> String {
    let mut all = vec!["run"];
    all.extend(args);
    all.extend(["--out", dir.to_str().unwrap()]);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sph")).args(&all).output().unwrap();
    assert!(out.status.success(), "sph {}: {}", all.join(" "), String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).to_string()
}

fn read(dir: &std::path::Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(name).display()))
}

fn same_file(a: &std::path::Path, b: &std::path::Path, name: &str) -> bool {
    read(a, name) == read(b, name)
}

/// The wave tank (a moving piston, a damping zone, a gauge) gives the same
/// checkpoint, probe record and body record (the loads on its named walls)
/// on several ranks as in one, with each solver.
#[test]
fn the_wave_tank_on_several_ranks_gives_the_serial_bits() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name);
    for method in ["wcsph", "dfsph"] {
        let solver = format!("solver.method={method}");
        let scene = ["wave-tank-2d", "--set", "particles.spacing=0.04", "--set", &solver, "--end-time", "0.3"];
        let (serial, ranks) = (d(&format!("{method}-serial")), d(&format!("{method}-ranks")));
        sph_run(&serial, &scene);
        let mut args = scene.to_vec();
        args.extend(["--ranks", "3"]);
        sph_run(&ranks, &args);
        for name in ["checkpoint.bin", "probes.csv", "bodies.csv"] {
            assert!(same_file(&serial, &ranks, name), "{method}: {name} differs on 3 ranks");
        }
        let probes = String::from_utf8(read(&serial, "probes.csv")).unwrap();
        assert!(probes.starts_with("t,gauge_elevation\n"), "{probes}");
        assert_eq!(probes.lines().count(), 1 + 31, "a sample every 0.01 s from 0 to 0.3 s");
    }
}

/// A state with a moving wall saved at a step and read back continues bit
/// for bit as the run that never stopped, with each solver.
#[test]
fn a_moving_wall_continues_bit_for_bit_from_its_checkpoint() {
    for method in ["wcsph", "dfsph"] {
        let (straight, continued) = crate::common::straight_and_continued("wave-tank-2d", method, 40);
        assert_eq!(continued.step, straight.step, "{method}");
        assert!(continued.particles == straight.particles, "{method}: the continued run differs");
    }
}

/// The wave tank at a small size: the gauge's waves over 4 ≤ t ≤ 8 s have
/// the piston's period within 2% and a height within 10% of first-order
/// theory.
#[test]
fn the_wave_maker_makes_waves_of_its_period_at_a_small_size() {
    let dir = tempfile::tempdir().unwrap();
    let out = sph_run(
        dir.path(),
        &[
            "wave-tank-2d",
            "--set",
            "particles.spacing=0.02",
            "--set",
            "output.vtk=false",
            "--set",
            "output.png=\"none\"",
        ],
    );
    let summary = String::from_utf8(read(dir.path(), "summary.txt")).unwrap();
    let line = summary.lines().find(|l| l.starts_with("wave maker")).unwrap_or_else(|| panic!("{out}\n{summary}"));
    // The last `(±x%)` after the last occurrence of `after`.
    let percent = |after: &str| -> f64 {
        let rest = &line[line.rfind(after).unwrap() + after.len()..];
        let open = rest.find('(').unwrap();
        rest[open + 1..rest.find("%)").unwrap()].parse().unwrap()
    };
    let (height, period) = (percent("against"), percent("period"));
    assert!(period.abs() < 2.0, "{line}");
    assert!(height.abs() < 10.0, "{line}");
    assert!(read(dir.path(), "probes.png").len() > 1000);
}

/// Water sloshing in the shipped cylinder tank (a mesh wall), small, for
/// 2 s: no fluid particle crosses the wall (none is outside the cavity by
/// more than a quarter spacing, the play between wall particles) and the
/// fluid's volume `Σ m/ρ` stays within 1%.
#[test]
fn the_mesh_tank_holds_its_water_and_its_volume() {
    let dx = 0.025;
    let scene = built_in("mesh-tank-3d", &[("spacing = 0.01 ", "spacing = 0.025 ")]);
    let mut sim = Simulation::<3>::from_scene(&scene).unwrap();
    let volume = |sim: &Simulation<3>| -> f64 {
        (0..sim.particles.len())
            .filter(|&i| !sim.wall[i])
            .map(|i| sim.particles.mass[i] / sim.particles.density[i])
            .sum()
    };
    let initial = volume(&sim);
    let tank = sph::scene::mesh::SHIPPED.iter().find(|m| m.0 == "meshes/cylinder-tank.obj").unwrap();
    let mesh = sph::geometry::parse_mesh(tank.0, tank.1).unwrap();
    let bins = sph::geometry::FaceBins::new(&mesh, dx);
    let (mut worst, mut deepest) = (0.0f64, 0.0f64);
    while sim.time < scene.end_time * (1.0 - 1e-12) {
        for _ in 0..100 {
            sim.step(scene.end_time).unwrap();
        }
        for x in fluid(&sim).into_iter().filter(|&x| mesh.winding_number(x) < 0.5) {
            let beyond = bins.closest_within(x, dx).map_or(f64::INFINITY, |c| c.distance);
            deepest = deepest.max(beyond);
            assert!(beyond < 0.25 * dx, "t = {}: fluid at {:?}, {beyond} m beyond the wall", sim.time, x.0);
        }
        worst = worst.max((volume(&sim) / initial - 1.0).abs());
    }
    println!("largest volume change {:.3}%, deepest {:.4} dx beyond the surface", 100.0 * worst, deepest / dx);
    assert!(worst < 0.01, "the volume changed by {:.2}%", 100.0 * worst);
}

/// The SPHERIC obstacle, a mesh placed by a translation, is a block of wall
/// particles in its box, clear of the fluid column.
#[test]
fn the_spheric_obstacle_is_placed_as_published() {
    let scene = built_in("obstacle-3d", &[("spacing = 0.02 ", "spacing = 0.04 ")]);
    let sim = Simulation::<3>::from_scene(&scene).unwrap();
    let (lo, hi) = ([0.6635, 0.2985, 0.0], [0.8245, 0.7015, 0.161]);
    let obstacle: Vec<_> = walls(&sim)
        .into_iter()
        .map(|i| sim.particles.position[i])
        .filter(|x| x[0] > 0.3 && x[0] < 1.5 && x[1] > 0.1 && x[1] < 0.9 && x[2] > 0.0)
        .collect();
    assert!(!obstacle.is_empty());
    for x in &obstacle {
        assert!((0..3).all(|k| lo[k] <= x[k] && x[k] <= hi[k]), "obstacle particle at {:?}", x.0);
    }
    assert!(fluid(&sim).iter().all(|x| x[0] >= 1.992), "the column stands at x ≥ 1.992 m");
    // The column is 1.228 m long, no whole number of these spacings: its last
    // slice of 25 × 14 points, 0.028 m from the end wall's particles, is left out.
    assert_eq!(sim.cleared, 350);
    assert!(fluid(&sim).iter().all(|x| x[0] < 3.2), "the slice against the tank's end is left out");
}
