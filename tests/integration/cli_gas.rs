//! `sph run` and `sph bench step` of the gas scenes from the outside: the
//! outputs, the check in the summary, restarts with the same bits.

use crate::common::sph;
use std::path::Path;

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Sod's tube at a quarter of its resolution: the frames carry the gas's
/// fields, the last frame is at the end time, the summary gives the errors
/// against the exact solution and a profile plot.
#[test]
fn sod_run_writes_gas_frames_and_its_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sod");
    let result = sph(&[
        "run",
        "sod-1d",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "particles.spacing=0.003125",
        "--set",
        "output.csv=true",
        "--set",
        "output.ply=true",
        "--set",
        "output.interval=0.04",
    ]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let stdout = text(&result.stdout);
    assert!(stdout.contains("L1 errors") && stdout.contains("plateau pressure"), "{stdout}");
    for file in ["profile.png", "frames.pvd", "diagnostics.csv", "checkpoint.bin", "summary.json", "summary.txt"] {
        assert!(out.join(file).is_file(), "{file} is missing");
    }
    // Frames at 0, 0.04, 0.08, 0.12 and the end time 0.15.
    let pvd = std::fs::read_to_string(out.join("frames.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 5, "{pvd}");
    assert!(pvd.contains("timestep=\"0.15\""), "the last frame is at the end time: {pvd}");
    let csv = std::fs::read_to_string(out.join("frames/frame_00004.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "id,mass,x,vx,density,pressure,internal_energy,smoothing_length,alpha,fixed"
    );
    let snapshot = |ext: &str| sph::io::Snapshot::read(&out.join(format!("frames/frame_00004.{ext}"))).unwrap();
    let (ply, csv) = (snapshot("ply"), snapshot("csv"));
    assert_eq!(ply.dimension, 1);
    assert!(ply.records == csv.records, "the PLY frame differs from the CSV frame");
    let (_, arrays) = sph::io::vtk::read_arrays(&out.join("frames/frame_00004.vtu")).unwrap();
    for name in ["velocity", "density", "pressure", "internal_energy", "smoothing_length", "alpha", "fixed"] {
        assert!(arrays.iter().any(|a| a.0 == name), "no {name} in the VTU frame");
    }
    let diagnostics = std::fs::read_to_string(out.join("diagnostics.csv")).unwrap();
    assert_eq!(
        diagnostics.lines().next().unwrap(),
        "t,dt,kinetic_energy,thermal_energy,potential_energy,total_energy,momentum_x,particles,substeps,\
         updates_per_time,bin_0,bin_1,bin_2,bin_3,bin_4,bin_5,bin_6,bin_7,bin_8,bin_9,bin_10,bin_11"
    );
    let summary = json(&out.join("summary.json"));
    for key in super::cli_run::SHARED_SUMMARY_KEYS {
        assert!(summary.get(key).is_some(), "the gas summary has no `{key}`: {summary}");
    }
    assert_eq!((summary["solver"].as_str(), summary["ranks"].as_u64()), (Some("gas"), Some(1)));
    // 7.6e-3, 1.4e-2, 8.3e-3 at this resolution when written.
    let l1 = |k: &str| summary[k].as_f64().unwrap();
    assert!(l1("l1_density") < 9e-3 && l1("l1_velocity") < 1.7e-2 && l1("l1_pressure") < 1e-2, "{summary}");
    assert!((l1("plateau_pressure") / 0.30313 - 1.0).abs() < 0.02, "{summary}");
    assert!(l1("total_energy_change").abs() < 1e-4, "{summary}");
}

/// A run stopped at a frame and continued from its checkpoint ends with the
/// same bits as one that ran through, in both formulations of the pressure force.
#[test]
fn a_gas_restart_continues_with_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    for formulation in ["density-energy", "pressure-energy"] {
        let chosen = format!("gas.formulation=\"{formulation}\"");
        let set = [
            "--set",
            "particles.spacing=0.00625",
            "--set",
            "output.csv=true",
            "--set",
            "output.png=\"none\"",
            "--set",
            &chosen,
        ];
        let whole = dir.path().join(format!("whole-{formulation}"));
        let mut args = vec!["run", "sod-1d", "--out", whole.to_str().unwrap()];
        args.extend(set);
        assert!(sph(&args).status.success());
        let part = dir.path().join(format!("part-{formulation}"));
        let mut args = vec!["run", "sod-1d", "--out", part.to_str().unwrap(), "--end-time", "0.07"];
        args.extend(set);
        let first = sph(&args);
        assert!(first.status.success(), "{}", text(&first.stderr));
        let checkpoint = part.join("checkpoint.bin");
        let resumed = sph(&["run", "--restart", checkpoint.to_str().unwrap(), "--end-time", "0.15"]);
        assert!(resumed.status.success(), "{}", text(&resumed.stderr));
        assert!(text(&resumed.stdout).contains("continuing from t = 0.07"), "{}", text(&resumed.stdout));
        let last = |dir: &Path| std::fs::read_to_string(dir.join("frames/frame_00015.csv")).unwrap();
        assert_eq!(last(&whole), last(&part), "{formulation}: the restarted run's last frame differs");
        let rows = |dir: &Path| std::fs::read_to_string(dir.join("diagnostics.csv")).unwrap();
        assert_eq!(rows(&whole), rows(&part), "{formulation}: the diagnostics differ");
    }
}

/// Every gas scene runs from the command line at a small size, and its check
/// is in the summary.
#[test]
fn every_gas_scene_runs_small() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &str, &str, &str); 5] = [
        ("sedov-2d", "0.04", "0.05", "shock_radius"),
        ("sedov-3d", "0.1", "0.02", "shock_radius"),
        ("noh-2d", "0.1", "0.2", "central_density"),
        ("gresho-2d", "0.0625", "0.1", "l1_azimuthal_velocity"),
        ("kh-2d", "0.0625", "0.1", "mode_amplitude"),
    ];
    for (name, spacing, end, key) in cases {
        let out = dir.path().join(name);
        let spacing = format!("particles.spacing={spacing}");
        let result = sph(&["run", name, "--out", out.to_str().unwrap(), "--set", &spacing, "--end-time", end]);
        assert!(result.status.success(), "{name}: {}", text(&result.stderr));
        let summary = json(&out.join("summary.json"));
        assert!(summary[key].as_f64().is_some_and(f64::is_finite), "{name}: {summary}");
        // Individual time steps apply a pair's terms to its two particles at
        // different times: momentum holds to the integrator's accuracy (one
        // global step holds it to round-off: `gas::tests`).
        assert!(summary["momentum_change"].as_f64().unwrap() < 1e-4, "{name}: {summary}");
        assert!(summary["particle_updates"].as_u64().unwrap() > 0, "{name}: {summary}");
        // The time split: every part timed, none negative, together within the run's wall time.
        let parts = summary["time_s"].as_object().unwrap_or_else(|| panic!("{name}: no time_s in {summary}"));
        let names: Vec<&str> = parts.keys().map(String::as_str).collect();
        for part in ["smoothing lengths and densities", "force lists", "forces", "integration"] {
            assert!(names.contains(&part), "{name}: {part} missing from {names:?}");
        }
        let seconds: Vec<f64> = parts.values().map(|v| v.as_f64().unwrap()).collect();
        assert!(seconds.iter().all(|&s| s >= 0.0), "{name}: {parts:?}");
        let (total, wall) = (seconds.iter().sum::<f64>(), summary["wall_s"].as_f64().unwrap());
        assert!(total > 0.0 && total <= wall, "{name}: the parts sum to {total} s of a {wall} s run");
        let printed = std::fs::read_to_string(out.join("summary.txt")).unwrap();
        assert!(printed.contains("\ntime: smoothing lengths and densities "), "{name}: {printed}");
        assert!(out.join("frames/frame_00000.png").is_file(), "{name}: no PNG frame");
        if name == "kh-2d" {
            assert!(out.join("mode.png").is_file(), "kh-2d: no mode.png");
        }
    }
}

#[test]
fn the_gas_step_benchmark_reports_its_figure() {
    // A 2D blast: a step of a 3D blast this coarse spans thousands of substeps.
    let result = sph(&["bench", "step", "--scene", "sedov-2d", "--spacing", "0.04", "--steps", "2", "--json"]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let figures: serde_json::Value = serde_json::from_str(text(&result.stdout).trim()).unwrap();
    assert_eq!(figures["dim"], 2);
    assert!(figures["us_per_particle_step"].as_f64().unwrap() > 0.0, "{figures}");
    // The split of the steps' time, part by part.
    let forces = figures["time_s"]["forces"].as_f64().unwrap_or(-1.0);
    assert!(forces > 0.0, "{figures}");
    let plain = sph(&["bench", "step", "--scene", "sedov-2d", "--spacing", "0.04", "--steps", "2"]);
    assert!(text(&plain.stdout).contains("\ntime: smoothing lengths and densities "), "{}", text(&plain.stdout));
}

/// A gas scene with a bad value is refused before anything is written, with
/// the key, exit status 2.
#[test]
fn a_bad_gas_scene_is_refused_with_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bad");
    let result = sph(&["run", "sedov-2d", "--out", out.to_str().unwrap(), "--set", "gas.cfl=3"]);
    assert_eq!(result.status.code(), Some(2));
    let stderr = text(&result.stderr);
    assert!(stderr.contains("gas.cfl") && stderr.contains("[0.001, 1]"), "{stderr}");
    assert!(!out.exists(), "a run directory was created");
}

/// A small Evrard collapse from the command line: the diagnostics carry the
/// potential energy and a total that includes it, the summary the potential
/// energy at the start against −2/3, and the energy figure is drawn.
#[test]
fn a_self_gravitating_run_reports_its_potential_energy() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("evrard");
    let result = sph(&[
        "run",
        "evrard-3d",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "particles.spacing=0.15",
        "--set",
        "end_time=0.2",
        "--set",
        "output.interval=0.1",
        "--set",
        "output.png=\"none\"",
    ]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let stdout = text(&result.stdout);
    assert!(stdout.contains("potential energy at t = 0") && stdout.contains("energies.png"), "{stdout}");
    assert!(out.join("energies.png").is_file());
    let diagnostics = std::fs::read_to_string(out.join("diagnostics.csv")).unwrap();
    let rows: Vec<Vec<f64>> =
        diagnostics.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    for row in &rows {
        let (k, u, w, e) = (row[2], row[3], row[4], row[5]);
        assert!(w < -0.6, "the potential energy {w} is in the diagnostics");
        assert!((k + u + w - e).abs() < 1e-12, "the total {e} includes it");
    }
    let summary = json(&out.join("summary.json"));
    let w0 = summary["initial_potential_energy"].as_f64().unwrap();
    assert!((w0 / (-2.0 / 3.0) - 1.0).abs() < 0.01, "{summary}");
    assert!(summary["total_energy_change"].as_f64().unwrap().abs() < 1e-3, "{summary}");
}

/// Self-gravity's keys are checked: 3D, open boxes, one way to give `G`, θ in
/// range, γ = 2 and a relaxation in range for the polytrope, and a [gravity]
/// table for the spheres.
#[test]
fn bad_gravity_settings_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["run", "evrard-3d", "--set", "gravity.theta=1.5"], "gravity.theta"),
        (&["run", "evrard-3d", "--set", "gravity.constant=-1"], "gravity.constant"),
        (&["run", "evrard-3d", "--set", "gravity.units=\"si\""], "gravity.constant"),
        (&["run", "evrard-3d", "--set", "domain.periodic=[true,true,true]"], "domain.periodic"),
        (&["run", "polytrope-3d", "--set", "gas.gamma=1.6"], "gas.gamma"),
        (&["run", "polytrope-3d", "--set", "initial.relaxation=-1"], "initial.relaxation"),
        (&["run", "polytrope-3d", "--set", "initial.relaxation=1e9"], "initial.relaxation"),
        (&["run", "evrard-3d", "--set", "domain.max=[0.5,1,1]"], "domain"),
        (&["run", "sedov-2d", "--set", "gravity.theta=0.5"], "gravity"),
    ];
    for (k, (args, key)) in cases.iter().enumerate() {
        let out = dir.path().join(format!("out{k}"));
        let mut all = args.to_vec();
        all.extend(["--out", out.to_str().unwrap()]);
        let result = sph(&all);
        let stderr = text(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(key), "{args:?}: `{stderr}` does not name {key}");
        assert!(!out.exists(), "{args:?}: wrote output");
    }
}

/// `sph bench gravity` gives the tree's time and its errors against the
/// direct sum, with the keys the issue names.
#[test]
fn the_gravity_benchmark_reports_its_figures() {
    let result = sph(&["bench", "gravity", "--n", "3000", "--repeats", "1", "--json"]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let stdout = text(&result.stdout);
    let figures: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    for key in ["n", "theta", "tree_ms", "direct_ms", "err_median", "err_p99", "err_max", "interactions_per_s"] {
        assert!(figures[key].is_number(), "{key} missing: {figures}");
    }
    assert_eq!(figures["n"], 3000);
    // Each particle meets at least itself (in its leaf), and fewer than all.
    let interactions =
        figures["node_interactions"].as_u64().unwrap() + figures["particle_interactions"].as_u64().unwrap();
    assert!((3000..3000 * 3000).contains(&interactions), "{figures}");
    assert!(figures["err_p99"].as_f64().unwrap() < 1e-3, "{figures}");
    let refused = sph(&["bench", "gravity", "--n", "3000", "--theta", "3"]);
    assert_eq!(refused.status.code(), Some(2), "{}", text(&refused.stderr));
}
