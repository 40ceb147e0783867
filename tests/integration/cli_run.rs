//! `sph run`, `sph scenes` and `sph bench step` from the outside: outputs,
//! bad scene files, checkpoints, Ctrl-C and restarts.

use crate::common::sph;
use std::path::Path;
use std::process::Command;

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A small dam break: 2D, coarse, short.
const SMALL: &str = r#"
name = "small"
dimension = 2
end_time = 0.02
gravity = [0.0, -9.81]
[particles]
spacing = 0.01
support_ratio = 2.0
[domain]
min = [-0.1, -0.1]
max = [0.7, 0.6]
[[fluid]]
min = [0.0, 0.0]
max = [0.1, 0.2]
hydrostatic = true
[[container]]
inner_min = [0.0, 0.0]
inner_max = [0.4, 0.3]
[equation_of_state]
type = "tait"
max_speed = 2.0
[density]
diffusion = 0.1
[output]
interval = 0.005
checkpoint_every = 25
csv = true
[analysis]
dam_break_column_width = 0.1
"#;

/// The keys every run's `summary.json` holds, liquid or gas.
pub(crate) const SHARED_SUMMARY_KEYS: [&str; 14] = [
    "scene",
    "solver",
    "dim",
    "particles",
    "moving_particles",
    "boundary_particles",
    "ranks",
    "threads",
    "steps",
    "sim_time",
    "wall_s",
    "setup_s",
    "mean_dt",
    "us_per_particle_step",
];

/// The keys of a liquid run's `summary.json` and `sph bench run --json`
/// besides the shared ones.
const SUMMARY_KEYS: [&str; 5] = [
    "fluid_particles",
    "mean_pressure_iterations",
    "mean_divergence_iterations",
    "max_density_error",
    "mean_density_error",
];

fn write_scene(dir: &Path, name: &str, content: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, content).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn a_run_writes_frames_series_diagnostics_and_the_front() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), "small.toml", SMALL);
    let out = dir.path().join("run");
    let result = sph(&["run", &scene, "--out", out.to_str().unwrap(), "--set", "output.ply=true"]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let stdout = text(&result.stdout);
    assert!(stdout.contains("finished small") && stdout.contains("µs per fluid particle-step"), "{stdout}");
    for file in
        ["frames.pvd", "diagnostics.csv", "checkpoint.bin", "front.csv", "front.png", "scene.toml", "summary.txt"]
    {
        assert!(out.join(file).is_file(), "{file} is missing");
    }
    // Frames at t = 0, 0.005, …, 0.02.
    for k in 0..5 {
        for ext in ["vtu", "png", "csv", "ply"] {
            let f = out.join(format!("frames/frame_{k:05}.{ext}"));
            assert!(f.is_file(), "{} is missing", f.display());
        }
    }
    let (n, arrays) = sph::io::vtk::read_arrays(&out.join("frames/frame_00004.vtu")).unwrap();
    assert!(n > 200);
    for name in ["velocity", "acceleration", "density", "pressure", "mass", "id", "wall", "Points"] {
        assert!(arrays.iter().any(|a| a.0 == name), "no {name} in the VTK file");
    }
    // The PLY frame holds the CSV frame's particles to the bit, and which are walls.
    let snapshot = |ext: &str| sph::io::Snapshot::read(&out.join(format!("frames/frame_00004.{ext}"))).unwrap();
    let (ply, csv) = (snapshot("ply"), snapshot("csv"));
    assert_eq!((ply.dimension, ply.records.len()), (2, n));
    assert!(ply.records == csv.records, "the PLY frame differs from the CSV frame");
    let bytes = std::fs::read(out.join("frames/frame_00004.ply")).unwrap();
    assert!(String::from_utf8_lossy(&bytes[..400]).contains("property double wall\nend_header"));
    let pvd = std::fs::read_to_string(out.join("frames.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 5);
    // The HDF5 frame holds the fluid rows of the CSV frame, to the bit.
    #[cfg(feature = "hdf5")]
    {
        let again = dir.path().join("hdf5");
        let args =
            ["run", &scene, "--out", again.to_str().unwrap(), "--set", "output.hdf5=true", "--set", "output.csv=true"];
        let result = sph(&args);
        assert!(result.status.success(), "{}", text(&result.stderr));
        let read = |ext: &str| sph::io::Snapshot::read(&again.join(format!("frames/frame_00004.{ext}"))).unwrap();
        let (hdf5, csv) = (read("hdf5"), read("csv"));
        let wall = &arrays.iter().find(|a| a.0 == "wall").unwrap().1;
        let walls = wall.chunks_exact(8).filter(|w| i64::from_le_bytes((*w).try_into().unwrap()) == 1).count();
        assert!(walls > 0 && hdf5.records.len() + walls == csv.records.len(), "the walls are not in /PartType0");
        assert!(hdf5.records.iter().all(|r| csv.records.contains(r)), "the HDF5 frame differs from the CSV frame");
    }
    let diagnostics = std::fs::read_to_string(out.join("diagnostics.csv")).unwrap();
    let mut lines = diagnostics.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,dt,kinetic_energy,potential_energy,momentum_x,momentum_y,max_density_error,particles,pressure_iterations,divergence_iterations,mean_density_error,fluid_mass,inflow,removed"
    );
    assert_eq!(lines.count(), 5);
    // summary.json: exactly the keys of `sph bench run --json`.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let mut keys: Vec<&str> = summary.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort_unstable();
    let mut expected = [&SHARED_SUMMARY_KEYS[..], &SUMMARY_KEYS].concat();
    expected.sort_unstable();
    assert_eq!(keys, expected);
    assert_eq!(summary["solver"], "wcsph");
    assert_eq!(summary["mean_pressure_iterations"], 0.0);
    let front = std::fs::read_to_string(out.join("front.csv")).unwrap();
    assert!(front.starts_with("T,Z\n0,"), "{front}");
    assert_eq!(front.lines().count(), 6);
}

#[test]
fn bad_scene_files_are_refused_with_the_key_path() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, &str, &[&str])] = &[
        ("spacing = 0.01", "spacing = 0.01\ncolour = \"blue\"", &["particles", "colour"]),
        ("spacing = 0.01", "spacing = -0.01", &["particles.spacing", "-0.01"]),
        ("spacing = 0.01", "spacing = 0.0", &["particles.spacing", "> 0"]),
        ("support_ratio = 2.0", "support_ratio = 1.2", &["particles.support_ratio", "1.2", "too small"]),
        ("max = [0.1, 0.2]", "max = [0.5, 0.2]", &["fluid[0]", "overlaps container[0]"]),
        ("max_speed = 2.0", "max_speed = 2.0\ngamma = 0.5", &["equation_of_state.gamma", "> 1"]),
        ("interval = 0.005", "interval = 0.005\nmax_density_error = 50", &["output.max_density_error"]),
        ("dimension = 2", "dimension = 4", &["dimension", "1, 2 or 3"]),
        ("min = [0.0, 0.0]\nmax = [0.1, 0.2]", "min = [0.0]\nmax = [0.1, 0.2]", &["fluid[0].min", "2 components"]),
        ("[density]", "[density]\nmethod = \"magic\"", &["density.method", "magic"]),
    ];
    for (k, (from, to, expect)) in cases.iter().enumerate() {
        assert!(SMALL.contains(from), "{from}");
        let scene = write_scene(dir.path(), &format!("bad{k}.toml"), &SMALL.replacen(from, to, 1));
        let out = dir.path().join(format!("out{k}"));
        let result = sph(&["run", &scene, "--out", out.to_str().unwrap()]);
        let stderr = text(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "{to}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{to}: {stderr}");
        for e in *expect {
            assert!(stderr.contains(e), "{to}: `{stderr}` does not mention `{e}`");
        }
        assert!(!out.exists(), "{to}: a run directory was created");
    }
    let result = sph(&["run", "no-such-scene"]);
    assert_eq!(result.status.code(), Some(2));
    assert!(text(&result.stderr).contains("dam-break-2d"), "the message lists the built-in scenes");
    let garbage = write_scene(dir.path(), "garbage.toml", "this is = = not toml");
    let result = sph(&["run", &garbage]);
    assert_eq!(result.status.code(), Some(2));
    assert!(text(&result.stderr).contains("garbage.toml"));
}

#[test]
fn the_scene_list_and_a_step_benchmark() {
    let result = sph(&["scenes"]);
    let stdout = text(&result.stdout);
    for name in ["dam-break-2d", "dam-break-3d", "hydrostatic-2d", "taylor-green-2d", "poiseuille-2d"] {
        assert!(stdout.contains(name), "{stdout}");
    }
    let result = sph(&[
        "bench",
        "step",
        "--scene",
        "dam-break-2d",
        "--spacing",
        "0.01",
        "--steps",
        "3",
        "--json",
        "--threads",
        "1",
    ]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    let json = text(&result.stdout);
    for key in [
        "\"scene\":\"dam-break-2d\"",
        "\"dim\":2",
        "\"fluid_particles\":",
        "\"boundary_particles\":",
        "\"threads\":1",
        "\"steps\":3",
        "\"step_ms\":",
        "\"us_per_particle_step\":",
        "\"search_ms\":",
        "\"density_ms\":",
        "\"forces_ms\":",
        "\"integrate_ms\":",
    ] {
        assert!(json.contains(key), "{key} missing from {json}");
    }
}

/// Ctrl-C writes a checkpoint at a step boundary; the run continued from it
/// ends bit for bit where the run that never stopped ends.
#[cfg(unix)]
#[test]
fn ctrl_c_checkpoints_and_the_restarted_run_is_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    // A run far too long to finish before the signal arrives.
    let long = SMALL.replace("end_time = 0.02", "end_time = 1000.0").replace("interval = 0.005", "interval = 0.02");
    let scene = write_scene(dir.path(), "long.toml", &long);
    let out = dir.path().join("run");
    let child = Command::new(env!("CARGO_BIN_EXE_sph"))
        .args(["run", &scene, "--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run is stepping (its second frame is written), then interrupt it.
    let started = std::time::Instant::now();
    while !out.join("frames/frame_00001.vtu").exists() {
        assert!(started.elapsed().as_secs() < 120, "the run did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
    let result = child.wait_with_output().unwrap();
    let stderr = text(&result.stderr);
    assert_eq!(result.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("interrupted") && stderr.contains("--restart"), "{stderr}");
    let state = sph::io::checkpoint::RunState::read(&out.join("checkpoint.bin")).unwrap();
    assert!(state.time >= 0.02 && state.time < 1000.0, "checkpoint at t = {}", state.time);
    // Both runs stop at the same time, past frame 10, after the interruption.
    let end = format!("{}", (state.time / 0.02).ceil() * 0.02 + 0.21);
    let checkpoint = out.join("checkpoint.bin");
    let result = sph(&["run", "--restart", checkpoint.to_str().unwrap(), "--end-time", &end]);
    assert!(result.status.success(), "{}", text(&result.stderr));
    assert!(text(&result.stdout).contains("continuing from t = "));
    let straight = dir.path().join("straight");
    assert!(sph(&["run", &scene, "--out", straight.to_str().unwrap(), "--end-time", &end]).status.success());
    let a = std::fs::read(straight.join("checkpoint.bin")).unwrap();
    let b = std::fs::read(out.join("checkpoint.bin")).unwrap();
    assert!(a == b, "the final states differ");
    for file in ["diagnostics.csv", "front.csv", "frames.pvd"] {
        assert_eq!(
            std::fs::read_to_string(straight.join(file)).unwrap(),
            std::fs::read_to_string(out.join(file)).unwrap(),
            "{file}"
        );
    }
    let last = std::fs::read_dir(straight.join("frames")).unwrap().count();
    assert!(last > 10);
    assert_eq!(
        std::fs::read(straight.join("frames/frame_00010.vtu")).unwrap(),
        std::fs::read(out.join("frames/frame_00010.vtu")).unwrap()
    );
}

/// A run that goes wrong stops with what and where, and keeps its last good checkpoint.
#[test]
fn a_blow_up_stops_the_run_and_keeps_the_last_good_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    // Steps at the CFL limit of 1 without any dissipation: the run goes unstable.
    let soft = SMALL
        .replace("checkpoint_every = 25", "checkpoint_every = 5")
        .replace("end_time = 0.02", "end_time = 0.3")
        .replace("[output]", "[integrator]\ncfl = 1.0\nforce = 1.0\n[output]")
        .replace("[density]\ndiffusion = 0.1", "[density]\ndiffusion = 0.0\n[viscosity]\ntype = \"none\"");
    let scene = write_scene(dir.path(), "soft.toml", &soft);
    let out = dir.path().join("run");
    let result = sph(&["run", &scene, "--out", out.to_str().unwrap()]);
    let stderr = text(&result.stderr);
    assert_eq!(result.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("the run stopped") && stderr.contains("max_density_error") && stderr.contains("particle"),
        "{stderr}"
    );
    assert!(stderr.contains("last good checkpoint"), "{stderr}");
    let state = sph::io::checkpoint::RunState::read(&out.join("checkpoint.bin")).unwrap();
    let rho0 = 1000.0;
    let worst = state
        .field("density")
        .unwrap()
        .iter()
        .zip(&state.wall)
        .filter(|(_, w)| !**w)
        .map(|(r, _)| (r / rho0 - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 0.2, "the kept checkpoint is within the bound: {worst}");
}

/// `sph bench run --set ... --json` prints one object with exactly the keys of
/// summary.json, the solver it was asked for and its iterations; a bad
/// `--set` is refused with the key and exit 2.
#[test]
fn bench_run_and_set() {
    let out = sph(&[
        "bench",
        "run",
        "--scene",
        "dam-break-2d",
        "--set",
        "solver.method=dfsph",
        "--set",
        "particles.spacing=0.006",
        "--end-time",
        "0.02",
        "--json",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_str(text(&out.stdout).trim()).unwrap();
    let mut keys: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort_unstable();
    let mut expected = [&SHARED_SUMMARY_KEYS[..], &SUMMARY_KEYS].concat();
    expected.sort_unstable();
    assert_eq!(keys, expected);
    assert_eq!(json["solver"], "dfsph");
    assert!(json["mean_pressure_iterations"].as_f64().unwrap() >= 2.0, "{json}");
    assert!(json["mean_divergence_iterations"].as_f64().unwrap() >= 1.0, "{json}");
    assert!((json["sim_time"].as_f64().unwrap() - 0.02).abs() < 1e-12, "{json}");
    for (set, says) in [
        ("solver.metod=dfsph", "unknown field `metod`"),
        ("solver.method=sph", "unknown variant `sph`"),
        ("particles.spacing=-1", "particles.spacing"),
        ("solver", "expected KEY=VALUE"),
        ("name.x=1", "`name` is a value, not a table"),
    ] {
        let out = sph(&["bench", "run", "--scene", "dam-break-2d", "--set", set, "--json"]);
        assert_eq!(out.status.code(), Some(2), "--set {set}");
        let err = text(&out.stderr);
        assert!(err.contains(says) && err.lines().count() == 1, "--set {set}: {err}");
    }
    // With an incompressible solver, the scene's [density] table gets one warning.
    let out = sph(&["bench", "run", "--scene", "dam-break-2d", "--set", "solver.method=iisph", "--end-time", "0.001"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert_eq!(err.matches("warning:").count(), 1, "{err}");
    assert!(err.contains("[density]"), "{err}");
}
