//! Open boundaries: the channel from a velocity inlet to an outflow zone
//! (WCSPH) or a deletion zone (the incompressible solvers) reaches plane
//! Poiseuille flow with a constant mass and the lattice's inflow; outflow zones hold their fluid's velocity and pressure, deletion
//! zones empty at once; the same bits on any number of ranks and across a
//! restart; bad inlets and outlets are refused with the key.

use sph::scene::Scene;
use sph::simulation::Simulation;
use sph::studies::channel;

use crate::common::{built_in, run_to};

/// `channel-2d` at twice its spacing (10 particles across), its buffer,
/// walls and outflow zone three spacings deep (the support), with `edits`.
fn coarse_channel(edits: &[(&str, &str)]) -> Scene {
    let mut all = vec![
        ("spacing = 5e-4 ", "spacing = 1e-3 "),
        ("min = [-0.0025, -0.0025]", "min = [-0.0035, -0.0035]"),
        ("max = [0.0825, 0.0125]", "max = [0.0825, 0.0135]"),
        ("min = [-0.002, 0.0]", "min = [-0.003, 0.0]"),
        ("min = [0.08, 0.0]", "min = [0.079, 0.0]"),
        ("min = [-0.002, -0.002]", "min = [-0.003, -0.003]"),
        ("min = [-0.002, 0.01]", "min = [-0.003, 0.01]"),
        ("max = [0.082, 0.012]", "max = [0.082, 0.013]"),
    ];
    all.extend(edits);
    built_in("channel-2d", &all)
}

/// The fluid between the plates in the slab `|x − section| ≤ H`, as `(y/D, u)`.
fn profile(sim: &Simulation<2>, section: f64) -> Vec<(f64, f64)> {
    let (p, h) = (&sim.particles, sim.model.support_radius);
    (0..p.len())
        .filter(|&i| !sim.wall[i] && (p.position[i][0] - section).abs() <= h)
        .map(|i| (p.position[i][1] / 0.01, p.velocity[i][0]))
        .collect()
}

/// The CI-sized channel: uniform inflow ramped up to U = 1 mm/s over 20 s, Re = 10, develops into
/// the parabola of the same flux; the fluid's mass holds within 1% beyond one
/// lattice column (the grain by which the inlet feeds it) over the last
/// second; every inlet slot has fed a particle per spacing travelled; the
/// outflow zone holds its pressure. The profile is the mean over the last 5 s
/// (the lattice feeds and removes a column at a time, which the incompressible
/// solvers feel at once throughout the channel).
#[test]
fn a_channel_from_an_inlet_to_an_outflow_zone_reaches_poiseuille_flow_with_a_constant_mass() {
    channel_reaches_poiseuille_flow(coarse_channel(&[]), true, "wcsph");
}

/// The channel's edits for the incompressible solver `method`, and `more`.
fn incompressible_channel(method: &str, more: &[(&str, &str)]) -> Scene {
    let solver = format!("[solver]\nmethod = \"{method}\"");
    let mut edits = vec![
        ("[density]\nmethod = \"summation\"", solver.as_str()),
        ("[equation_of_state]\ntype = \"tait\"\nsound_speed = 0.03", ""),
    ];
    edits.extend(more);
    coarse_channel(&edits)
}

/// The same channel with each incompressible solver: the outflow zone's
/// fluid starts each step from the velocity at the zone's entry and the
/// zone's pressure.
#[test]
fn the_incompressible_solvers_take_the_channel_from_an_inlet_to_an_outflow_zone() {
    for method in ["dfsph", "iisph", "pcisph"] {
        channel_reaches_poiseuille_flow(incompressible_channel(method, &[]), true, method);
    }
}

/// The incompressible channel into a deletion zone (whose face is a free
/// surface, p = 0, to the pressure solve).
#[test]
fn an_incompressible_channel_runs_into_a_deletion_zone() {
    let scene = incompressible_channel("dfsph", &[("type = \"outflow\"\npressure = 0.0", "type = \"deletion\"")]);
    channel_reaches_poiseuille_flow(scene, false, "dfsph");
}

/// Runs `scene` (the CI-sized channel) and checks its inflow, mass and
/// profile; `outflow` when its outlet is an outflow zone that holds p = 0.
fn channel_reaches_poiseuille_flow(scene: Scene, outflow: bool, what: &str) {
    let mut sim = Simulation::<2>::from_scene(&scene).unwrap();
    let (u, ramp, end, slots) = (1e-3, 20.0, 35.0, 10usize);
    let mut masses = vec![(0.0, sim.diagnostics().fluid_mass)];
    let mut next: f64 = 0.25;
    // The profile's samples every 0.25 s over the last 5 s: its row means are time means.
    let mut samples = Vec::new();
    let in_outlet = |x: f64| (0.079..0.082).contains(&x);
    while sim.time < end * (1.0 - 1e-12) {
        sim.step(next.min(end)).unwrap_or_else(|e| panic!("{what}: {e}"));
        let p = &sim.particles;
        for i in (0..p.len()).filter(|&i| !sim.wall[i] && in_outlet(p.position[i][0])) {
            assert!(outflow, "{what}: particle {} in the deletion zone", p.id[i]);
            // The incompressible solves start the zone from p = 0 and raise it where it is compressed.
            if what == "wcsph" {
                assert_eq!(p.pressure[i], 0.0, "particle {} in the outflow zone: the zone holds p = 0", p.id[i]);
            }
        }
        if sim.time >= next * (1.0 - 1e-12) {
            masses.push((sim.time, sim.diagnostics().fluid_mass));
            if sim.time >= end - 5.0 - 1e-9 {
                samples.extend(profile(&sim, 0.02));
            }
            next += 0.25;
        }
    }
    let d = sim.diagnostics();
    // Each slot's front particle starts half a spacing behind the face; the
    // ramp takes the buffer half its time's travel at full speed.
    let travel = u * (end - 0.5 * ramp);
    assert_eq!(d.inflow, slots * (travel / 1e-3 + 0.5).floor() as usize, "{what}: the inlet feeds the lattice's flux");
    assert!(sim.particles.position.iter().all(|x| x[0] < 0.082), "{what}: fluid beyond the outlet stays");

    let mean = d.fluid_mass;
    let column = slots as f64 * 1000.0 * 1e-6 / mean;
    let last = channel::spread(masses.iter().filter(|m| m.0 >= end - 1.0 - 1e-9).map(|m| m.1)).unwrap();
    let earlier = channel::spread(masses.iter().filter(|m| m.0 >= 25.0).map(|m| m.1)).unwrap();
    eprintln!(
        "{what}: mass spread over the last second {:.3}%, since t = 25 s {:.3}%, one column {:.3}%",
        100.0 * last,
        100.0 * earlier,
        100.0 * column
    );
    assert!(last <= 0.01 + column, "{what}: the fluid's mass spreads by {:.3}% over the last second", 100.0 * last);
    assert!(earlier <= 0.01 + column, "{what}: the fluid's mass spreads by {:.3}% after t = 25 s", 100.0 * earlier);

    let c = channel::compare_with_poiseuille(samples.into_iter(), 10, u).unwrap();
    eprintln!("{what}: profile at x = 0.02 m over the last 5 s: {c:?}");
    assert!((c.mean_speed / u - 1.0).abs() < 0.03, "{what}: {c:?}");
    assert!(c.rms_deviation < 0.04 && c.largest_deviation < 0.08, "{what}: {c:?}");
}

/// A deletion zone removes at once the fluid that enters it, and lists it.
#[test]
fn a_deletion_zone_removes_what_enters_it() {
    let scene = coarse_channel(&[
        ("type = \"outflow\"\npressure = 0.0", "type = \"deletion\""),
        ("method = \"summation\"", "method = \"continuity\""),
        ("ramp = 20.0", "ramp = 0.0"),
    ]);
    let mut sim = Simulation::<2>::from_scene(&scene).unwrap();
    let inside = |sim: &Simulation<2>| {
        (0..sim.particles.len()).filter(|&i| !sim.wall[i] && sim.particles.position[i][0] >= 0.079).count()
    };
    assert!(inside(&sim) > 0, "the zone starts filled");
    sim.step(f64::INFINITY).unwrap();
    assert_eq!(inside(&sim), 0, "the first step empties the zone");
    let first = sim.removed.len();
    assert_eq!(first, 30, "the zone's three columns of ten");
    run_to(&mut sim, 3.0);
    assert_eq!(inside(&sim), 0);
    assert!(sim.removed.len() > first, "fluid goes on entering and leaving");
    let mut ids = sim.removed.clone();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), sim.removed.len(), "each removal once");
    assert!(ids.iter().all(|id| !sim.particles.id.contains(id)), "the removed are gone");
    let d = sim.diagnostics();
    assert_eq!(d.removed, sim.removed.len());
    assert_eq!(d.fluid_particles + d.removed, 820 + d.inflow, "particles are counted: those set up, in and out");
}

/// The channel on three ranks writes the serial run's files, and a state
/// saved mid-run continues bit for bit, with WCSPH and with DFSPH.
#[test]
fn open_boundaries_have_the_same_bits_on_any_number_of_ranks_and_across_a_restart() {
    let dir = tempfile::tempdir().unwrap();
    let edits = [("interval = 0.25", "interval = 0.5"), ("ramp = 20.0", "ramp = 0.0")];
    for method in ["wcsph", "dfsph"] {
        let scene = if method == "wcsph" { coarse_channel(&edits) } else { incompressible_channel(method, &edits) };
        let text = toml::to_string(&scene).unwrap();
        let path = dir.path().join(format!("{method}.toml"));
        std::fs::write(&path, &text).unwrap();
        let args = [path.to_str().unwrap(), "--end-time", "2.25", "--set", "output.png=none"];
        let expected = crate::common::run_into(&dir.path().join(format!("{method}-serial")), &args);
        let mut with_ranks = args.to_vec();
        with_ranks.extend(["--ranks", "3"]);
        let found = crate::common::run_into(&dir.path().join(format!("{method}-ranks")), &with_ranks);
        crate::common::assert_same_files(&found, &expected, &format!("{method}, 3 ranks"));
        let diagnostics = &expected.iter().find(|f| f.0 == "diagnostics.csv").unwrap().1;
        let last = String::from_utf8_lossy(diagnostics).lines().last().unwrap().to_string();
        let inflow = last.split(',').rev().nth(1).unwrap();
        assert_eq!(inflow, "20", "{method}: in 2.25 s two columns of ten came in: {last}");

        let end = 2.25;
        let mut straight = Simulation::<2>::from_scene(&scene).unwrap();
        run_to(&mut straight, end);
        let mut first = Simulation::<2>::from_scene(&scene).unwrap();
        while first.time < 1.2 {
            first.step(end).unwrap();
        }
        let mut continued = Simulation::<2>::from_state(&first.to_state(&text, 0, end), &scene).unwrap();
        run_to(&mut continued, end);
        assert!(continued.particles == straight.particles, "{method}: the continued run differs");
        assert_eq!(continued.removed, straight.removed);
        assert_eq!(continued.wall, straight.wall);
    }
}

/// Inlets and outlets the solver cannot use are refused, naming the key.
#[test]
fn bad_inlets_and_outlets_are_refused_with_the_key() {
    let (_, _, text) = sph::scene::BUILT_IN.iter().find(|b| b.0 == "channel-2d").unwrap();
    let refused = |from: &str, to: &str, key: &str, why: &str| {
        assert!(text.contains(from), "channel-2d has no `{from}`");
        let edited = text.replacen(from, to, 1);
        let error = Scene::parse(&edited, "test").map(|_| ()).unwrap_err().to_string();
        assert!(error.contains(key) && error.contains(why), "{from} → {to}: {error}");
    };
    let inlet = "min = [-0.002, 0.0]\nmax = [0.0, 0.01]\nvelocity = [1e-3, 0.0]";
    refused(inlet, "min = [-0.002, 0.0]\nmax = [0.0, 0.01]\nvelocity = [1e-3, 1e-4]", "inlet[0].velocity", "one axis");
    refused(inlet, "min = [-0.001, 0.0]\nmax = [0.0, 0.01]\nvelocity = [1e-3, 0.0]", "inlet[0].max", "support radius");
    refused(inlet, "min = [-0.00175, 0.0]\nmax = [0.0, 0.01]\nvelocity = [1e-3, 0.0]", "inlet[0].max", "whole number");
    refused(inlet, "min = [-0.002, 0.0]\nmax = [0.001, 0.01]\nvelocity = [1e-3, 0.0]", "inlet[0].max", "fluid[0]");
    refused("pressure = 0.0\n", "pressure = nan\n", "outlet[0].pressure", "finite");
    refused("type = \"outflow\"", "type = \"deletion\"", "outlet[0].pressure", "no pressure");

    refused("channel_section = 0.06", "channel_section = 0.5", "analysis.channel_section", "outside the domain");
}

/// A block of water falls into a deletion zone and is removed as it enters,
/// with WCSPH and with each incompressible solver.
#[test]
fn falling_water_is_removed_by_a_deletion_zone_with_every_solver() {
    for method in ["wcsph", "dfsph", "iisph"] {
        let text = format!(
            r#"
            dimension = 2
            end_time = 0.22
            gravity = [0.0, -9.81]
            [particles]
            spacing = 0.02
            [domain]
            min = [-0.1, -0.1]
            max = [0.5, 0.6]
            [[fluid]]
            min = [0.0, 0.2]
            max = [0.2, 0.4]
            [[outlet]]
            min = [-0.1, -0.1]
            max = [0.5, 0.1]
            type = "deletion"
            [equation_of_state]
            type = "tait"
            sound_speed = 20.0
            [viscosity]
            type = "artificial"
            alpha = 0.1
            [solver]
            method = "{method}"
            "#
        );
        let mut sim = Simulation::<2>::from_scene(&crate::common::parse(&text)).unwrap();
        let start = sim.fluid_count();
        while sim.time < 0.22 * (1.0 - 1e-12) {
            sim.step(0.22).unwrap_or_else(|e| panic!("{method}: {e}"));
            let p = &sim.particles;
            let inside = (0..p.len()).filter(|&i| !sim.wall[i] && p.position[i][1] < 0.1).count();
            assert_eq!(inside, 0, "{method}: t = {}: fluid in the deletion zone", sim.time);
        }
        // Free fall brings the lowest row (at 0.21 m) to the zone at t = 0.15 s.
        let d = sim.diagnostics();
        assert!(d.removed > start / 4, "{method}: only {} of {start} removed", d.removed);
        assert_eq!(d.fluid_particles + d.removed, start, "{method}");
        assert!(sim.removed.iter().all(|id| !sim.particles.id.contains(id)), "{method}: the removed are gone");
    }
}
