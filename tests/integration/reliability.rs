//! `sph` in the hands of schedulers, `timeout`, `mpirun` and scripts: one
//! test per class of the second reliability round (signals that arrive in
//! pairs, restarts that must not destroy the run they continue, bounded
//! commands, special files as input, non-finite values, numbers and messages,
//! strict readers, run folders, checkpoint bookkeeping, runaways).
//!
//! Every command runs under a deadline (`sph_in`), so a hang fails its test.

use super::safety::{SMALL, binary, refused, scene_file, snapshot, sph_in, text};
use sph::io::checkpoint::RunState;
use sph::io::run_folder::{Status, read_manifest};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// SMALL run for a long time, with few frames.
fn long_scene(dir: &Path) -> String {
    let long = SMALL.replace("end_time = 0.02", "end_time = 1000.0").replace("interval = 0.005", "interval = 0.05");
    scene_file(dir, "long.toml", &long)
}

/// Asserts that the run in `dir` was interrupted with a checkpoint.
fn interrupted_with_checkpoint(dir: &Path, how: &str, stderr: &str) {
    let state = RunState::read(&dir.join("checkpoint.bin"))
        .unwrap_or_else(|e| panic!("{how}: no readable checkpoint ({e}); stderr {stderr}"));
    assert!(state.time > 0.0 && state.end_time == 1000.0, "{how}: t = {}", state.time);
    let manifest = read_manifest(dir).unwrap().unwrap();
    assert_eq!(manifest.status, Status::Interrupted, "{how}: the manifest says {:?}; {stderr}", manifest.status);
    assert!(stderr.contains("interrupted") && stderr.contains("--restart"), "{how}: {stderr}");
}

/// Waits for `child` to end, killing it after `seconds`.
fn wait_for(child: std::process::Child, seconds: u64, what: &str) -> std::process::Output {
    let deadline = Instant::now() + Duration::from_secs(seconds);
    let mut child = child;
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("{what} hung: killed after {seconds} s");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

/// Class 1: `timeout`, a process group's signal and two signals in a row are
/// one request: the run always ends in a checkpoint and `interrupted`.
#[cfg(unix)]
#[test]
fn one_user_action_is_one_signal() {
    use std::os::unix::process::CommandExt;
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    let scene = long_scene(base);
    // GNU timeout signals the run and then its own process group: two SIGTERMs.
    for (k, delay) in ["0.3", "0.8", "1.3", "2.0", "2.5"].iter().enumerate() {
        let out = format!("t{k}");
        let child = Command::new("timeout")
            .args(["--preserve-status", *delay, binary().to_str().unwrap(), "run", &scene, "--out", &out])
            .current_dir(base)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let result = wait_for(child, 120, "sph under timeout");
        let stderr = text(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "timeout {delay}: {stderr}");
        interrupted_with_checkpoint(&base.join(&out), &format!("timeout {delay}"), &stderr);
    }
    // A scheduler's `kill -TERM -PGID`, and two signals a few milliseconds apart.
    for (k, (signal, twice)) in [("-TERM", false), ("-INT", true), ("-TERM", true), ("-HUP", true)].iter().enumerate() {
        let out = format!("g{k}");
        let child = Command::new(binary())
            .args(["run", &scene, "--out", &out])
            .current_dir(base)
            .process_group(0)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let started = Instant::now();
        while !base.join(&out).join("frames/frame_00001.vtu").exists() {
            assert!(started.elapsed().as_secs() < 120, "the run did not start");
            std::thread::sleep(Duration::from_millis(5));
        }
        let group = format!("-{}", child.id());
        for _ in 0..(1 + usize::from(*twice)) {
            assert!(Command::new("kill").args([*signal, "--", &group]).status().unwrap().success());
            std::thread::sleep(Duration::from_millis(3));
        }
        let result = wait_for(child, 120, "sph after a group signal");
        let stderr = text(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "{signal} twice={twice}: {stderr}");
        interrupted_with_checkpoint(&base.join(&out), &format!("kill {signal} (twice: {twice})"), &stderr);
    }
    // `sph density` under timeout: the staging folder goes, the folder it made goes.
    for delay in ["0.5", "1.0"] {
        let result = Command::new("timeout")
            .args(["--preserve-status", delay, binary().to_str().unwrap(), "density", "--dim", "3", "--n", "40"])
            .args(["--h", "0.05:0.2:400", "--kernels", "all", "--out", "d"])
            .current_dir(base)
            .output()
            .unwrap();
        assert_eq!(result.status.code(), Some(2), "density under timeout {delay}: {}", text(&result.stderr));
        assert!(!base.join("d").exists(), "density under timeout {delay} left {:?}", snapshot(&base.join("d")));
    }
}

/// Class 2: a restart continues its own folder however it is spelled, never
/// deletes it with --overwrite, and refuses a checkpoint of another run.
#[cfg(unix)]
#[test]
fn restarts_cannot_destroy_the_run_they_continue() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    let scene = scene_file(base, "small.toml", SMALL);
    assert!(sph_in(base, &["run", &scene, "--out", "r", "--end-time", "0.01"], 60).status.success());
    let first_frame = std::fs::read(base.join("r/frames/frame_00001.vtu")).unwrap();
    let absolute = base.join("r/checkpoint.bin").display().to_string();
    std::os::unix::fs::symlink(base.join("r"), base.join("link")).unwrap();
    for (k, (restart, out, overwrite)) in [
        (absolute.as_str(), "r", false),
        ("r/checkpoint.bin", "./r/", true),
        ("link/checkpoint.bin", "r", true),
        (absolute.as_str(), &*base.join("r/.").display().to_string(), true),
    ]
    .iter()
    .enumerate()
    {
        let end = format!("{}", 0.01 * (k + 2) as f64);
        let mut args = vec!["run", "--restart", restart, "--out", out, "--end-time", &end];
        if *overwrite {
            args.push("--overwrite");
        }
        let result = sph_in(base, &args, 60);
        assert!(result.status.success(), "{args:?}: {}", text(&result.stderr));
        assert_eq!(
            std::fs::read(base.join("r/frames/frame_00001.vtu")).unwrap(),
            first_frame,
            "{args:?}: the continued run's frames were replaced"
        );
        let state = RunState::read(&base.join("r/checkpoint.bin")).unwrap();
        assert!((state.time - 0.01 * (k + 2) as f64).abs() < 1e-9, "{args:?}: t = {}", state.time);
    }
    // A checkpoint of another kind (a gas) or another scene, copied into the run folder.
    let gas =
        sph_in(base, &["run", "sod-1d", "--set", "particles.spacing=0.01", "--end-time", "0.01", "--out", "g"], 60);
    assert!(gas.status.success(), "{}", text(&gas.stderr));
    let other = scene_file(base, "other.toml", &SMALL.replace("name = \"small\"", "name = \"other\""));
    assert!(sph_in(base, &["run", &other, "--out", "o", "--end-time", "0.01"], 60).status.success());
    for (copied, expect) in [("g/checkpoint.bin", "sod-1d"), ("o/checkpoint.bin", "other")] {
        let kept = base.join("kept.bin");
        std::fs::copy(base.join("r/checkpoint.bin"), &kept).unwrap();
        std::fs::copy(base.join(copied), base.join("r/checkpoint.bin")).unwrap();
        let before = snapshot(&base.join("r"));
        let line = refused(&sph_in(base, &["run", "--restart", "r/checkpoint.bin", "--end-time", "5"], 60), &[expect]);
        assert!(line.contains("its own run's folder") && !line.contains("--overwrite"), "{line}");
        assert_eq!(snapshot(&base.join("r")), before, "{copied}: the run folder changed");
        std::fs::copy(&kept, base.join("r/checkpoint.bin")).unwrap();
    }
}

/// Class 3: benches stop on a signal like runs, and counts are bounded up front.
#[cfg(unix)]
#[test]
fn every_command_stops_and_every_count_is_bounded() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    let started = Instant::now();
    refused(
        &sph_in(base, &["bench", "gravity", "--n", "100", "--repeats", "1000000000"], 10),
        &["--repeats", "1000000000"],
    );
    refused(&sph_in(base, &["bench", "gravity", "--n", "1000000", "--repeats", "1000"], 10), &["--repeats", "an hour"]);
    refused(&sph_in(base, &["bench", "neighbours", "--n", "1000000", "--steps", "50000"], 10), &["--steps", "an hour"]);
    refused(&sph_in(base, &["bench", "step", "--scene", "dam-break-2d", "--steps", "1000000000"], 10), &["--steps"]);
    refused(&sph_in(base, &["bench", "density", "--steps", "-5"], 10), &["-5", "from 1 to"]);
    assert!(started.elapsed().as_secs() < 20, "the bounds were not checked up front");
    for args in [
        &["bench", "gravity", "--n", "20000", "--repeats", "1000"][..],
        &["bench", "step", "--scene", "dam-break-2d", "--steps", "100000"][..],
        &["bench", "neighbours", "--n", "200000", "--steps", "10000", "--method", "compact-hash"][..],
        &["bench", "density", "--n", "200000", "--steps", "10000"][..],
    ] {
        for signal in ["-TERM", "-INT"] {
            let child = Command::new(binary())
                .args(args)
                .current_dir(base)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            std::thread::sleep(Duration::from_millis(1500));
            assert!(Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap().success());
            let result = wait_for(child, 60, "a bench after a signal");
            refused(&result, &["interrupted"]);
        }
    }
}

/// A closed UV sphere of radius `r` about the origin, as OBJ text: `2 lat (lon − 1)` triangles.
fn sphere_obj(r: f64, lat: usize, lon: usize) -> String {
    let mut obj = String::new();
    obj.push_str(&format!("v 0 0 {r}\n"));
    for i in 1..lat {
        let theta = std::f64::consts::PI * i as f64 / lat as f64;
        for j in 0..lon {
            let phi = 2.0 * std::f64::consts::PI * j as f64 / lon as f64;
            let (x, y, z) = (r * theta.sin() * phi.cos(), r * theta.sin() * phi.sin(), r * theta.cos());
            obj.push_str(&format!("v {x} {y} {z}\n"));
        }
    }
    obj.push_str(&format!("v 0 0 {}\n", -r));
    let ring = |i: usize, j: usize| 2 + (i - 1) * lon + j % lon;
    let south = 2 + (lat - 1) * lon;
    for j in 0..lon {
        obj.push_str(&format!("f 1 {} {}\n", ring(1, j), ring(1, j + 1)));
        obj.push_str(&format!("f {south} {} {}\n", ring(lat - 1, j + 1), ring(lat - 1, j)));
    }
    for i in 1..lat - 1 {
        for j in 0..lon {
            let (a, b, c, d) = (ring(i, j), ring(i, j + 1), ring(i + 1, j), ring(i + 1, j + 1));
            obj.push_str(&format!("f {a} {c} {d}\nf {a} {d} {b}\n"));
        }
    }
    obj
}

/// Class 3: the set-up of a mesh of 10⁵ faces is long; a signal stops it
/// with nothing written.
#[cfg(unix)]
#[test]
fn a_long_mesh_set_up_stops_on_a_signal() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    std::fs::write(base.join("ball.obj"), sphere_obj(0.15, 220, 240)).unwrap();
    let child = Command::new(binary())
        .args(["run", "obstacle-3d", "--set", "wall[0].mesh.file=ball.obj"])
        .args(["--set", "wall[0].mesh.translate=[0.66, 0.5, 0.3]", "--out", "o"])
        .current_dir(base)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(2500));
    assert!(child_alive(&child), "the set-up ended before the signal");
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let signalled = Instant::now();
    let result = wait_for(child, 60, "a mesh set-up after a signal");
    assert!(signalled.elapsed().as_secs() < 15, "the set-up went on for {:?} after the signal", signalled.elapsed());
    refused(&result, &["interrupted while", "mesh"]);
    assert!(!base.join("o").exists(), "a run folder was made");
}

/// Whether `child` is still running (by its /proc entry).
fn child_alive(child: &std::process::Child) -> bool {
    Path::new(&format!("/proc/{}", child.id())).exists()
        && !std::fs::read_to_string(format!("/proc/{}/stat", child.id())).unwrap_or_default().contains(") Z ")
}

/// Class 4: FIFOs, devices, directories and links to them are refused as
/// input at once, with their path; input files have a size limit.
#[cfg(unix)]
#[test]
fn only_regular_files_are_read_as_input() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    assert!(Command::new("mkfifo").arg(base.join("fifo")).status().unwrap().success());
    std::os::unix::fs::symlink("/dev/zero", base.join("zero")).unwrap();
    std::fs::create_dir(base.join("folder")).unwrap();
    for (special, kind) in [("fifo", "FIFO"), ("zero", "device"), ("folder", "directory")] {
        let path = base.join(special).display().to_string();
        refused(&sph_in(base, &["run", &path], 10), &[special, kind]);
        refused(&sph_in(base, &["run", "--restart", &path], 10), &[special, kind]);
        refused(&sph_in(base, &["density", "--positions", &path], 10), &[special, kind]);
        let mesh = format!("wall[0].mesh.file={path}");
        refused(&sph_in(base, &["run", "mesh-tank-3d", "--set", &mesh, "--out", "m"], 10), &[special, kind]);
        let motion = SMALL.replace(
            "[output]",
            &format!(
                "[[wall]]\nmin = [0.3, 0.0]\nmax = [0.32, 0.1]\n[wall.motion]\ntype = \"series\"\nfile = \"{path}\"\n[output]"
            ),
        );
        let scene = scene_file(base, "motion.toml", &motion);
        refused(&sph_in(base, &["run", &scene, "--out", "m"], 10), &[special, kind]);
        assert!(!base.join("m").exists());
    }
    // A scene file of 65 MiB (sparse): refused by its size, before it is read.
    let big = std::fs::File::create(base.join("big.toml")).unwrap();
    big.set_len(65 << 20).unwrap();
    refused(&sph_in(base, &["run", "big.toml"], 10), &["big.toml", "bytes"]);
}

/// Class 5: a floating body of no volume and a wall that fills no lattice
/// point stop with exit 2 naming the key; no file holds a NaN.
#[test]
fn no_nan_is_ever_written() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    let floating = SMALL.replace(
        "[output]",
        "[[wall]]\nmin = [0.3, 0.25]\nmax = [0.3, 0.28]\nfloating = { density = 500.0 }\n[output]",
    );
    let scene = scene_file(base, "floating.toml", &floating);
    refused(&sph_in(base, &["run", &scene, "--out", "f"], 30), &["wall[0]"]);
    // A mesh wall scaled so small that it holds no lattice point, still and floating.
    let tiny = ["--set", "particles.spacing=0.05", "--set", "wall[0].mesh.scale=1e-4"];
    let args = [&["run", "obstacle-3d"][..], &tiny, &["--out", "t"]].concat();
    refused(&sph_in(base, &args, 30), &["wall[0]", "no particles"]);
    let args = [&["run", "obstacle-3d"][..], &tiny, &["--set", "wall[0].floating.density=500", "--out", "t"]].concat();
    refused(&sph_in(base, &args, 30), &["wall[0]", "no particles"]);
    assert!(!base.join("f").exists() && !base.join("t").exists());
}

/// Class 6: numbers out of range are numbers, negative values get a range,
/// a byte-order mark is read past, gas values are checked up front.
#[test]
fn numbers_and_messages_point_the_right_way() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    let line = refused(&sph_in(base, &["run", "dam-break-2d", "--set", "end_time=1e400"], 10), &["1e400", "too large"]);
    assert!(!line.contains("invalid type") && !line.contains("column"), "{line}");
    let line = refused(&sph_in(base, &["run", "dam-break-2d", "--end-time", "1e400"], 10), &["1e400", "too large"]);
    assert!(line.len() < 300, "{line}");
    refused(&sph_in(base, &["bench", "gravity", "--theta", "-1"], 10), &["-1", "[0, 2]"]);
    refused(&sph_in(base, &["decompose", "--scene", "dam-break-2d", "--ranks", "-3"], 10), &["-3", "from 1 to"]);
    let line = refused(&sph_in(base, &["run", "dam-break-2d", "--end-time", "1e300"], 10), &["frames"]);
    assert!(line.len() < 300, "a number of 300 digits: {line}");
    std::fs::write(base.join("bom.csv"), "\u{feff}x,y\n0.5,0.5\n0.25,0.75\n0.75,0.25\n").unwrap();
    let out = sph_in(base, &["density", "--positions", "bom.csv", "--out", "d"], 30);
    assert!(out.status.success(), "a byte-order mark: {}", text(&out.stderr));
    for (key, value) in [("initial.left.velocity", "1e200"), ("initial.right.pressure", "1e200")] {
        let set = format!("{key}={value}");
        refused(&sph_in(base, &["run", "sod-1d", "--set", &set], 10), &[key, "too large"]);
    }
    refused(&sph_in(base, &["run", "evrard-3d", "--set", "gravity.constant=1e200"], 10), &["gravity.constant"]);
    let line = refused(
        &sph_in(base, &["run", "mesh-tank-3d", "--set", "wall[0].mesh.file=missing.obj", "--out", "mt"], 10),
        &["missing.obj"],
    );
    assert!(line.contains(&base.join("missing.obj").display().to_string()), "where it looked: {line}");
    let line =
        refused(&sph_in(base, &["run", "dam-break-2d", "--set", "particles.spacing=abc"], 10), &["particles.spacing"]);
    assert!(!line.contains("line") && !line.contains("column"), "a place in a text the user did not write: {line}");
    let line = refused(
        &sph_in(base, &["run", "dam-break-2d", "--set", "viscosity.alpha=1e9", "--out", "v"], 30),
        &["viscosity.alpha"],
    );
    assert!(line.contains("collapsed"), "{line}");
    let line = refused(&sph_in(base, &["bench", "run", "--scene", "sod-1d"], 10), &["sod-1d", "gas"]);
    assert!(line.contains("bench step"), "{line}");
}

/// Class 7: readers refuse what they cannot read faithfully, with the reason.
#[test]
fn readers_are_strict() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    for (name, content, expect) in [
        ("dup.csv", "x,y,x\n0.5,0.5,0.5\n", &["dup.csv", "line 1", "twice"][..]),
        ("unknown.csv", "x,y,colour\n0.5,0.5,1\n", &["unknown.csv", "colour"][..]),
        (
            "block.txt",
            "Particle #: 1\nid: 0\nmass: 1\nposition:\n    x: 0.5\n    y: 0.5\nParticle #: 2\nid: 1\nposition:\n    x: 0.25\n    y: 0.5\n",
            &["block.txt", "line 7", "mass"][..],
        ),
        (
            "extra.ply",
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty double x\nproperty double y\nproperty double z\nend_header\n0.5 0.5 0\n0.25 0.25 0\n",
            &["extra.ply", "line 9", "follows"][..],
        ),
    ] {
        std::fs::write(base.join(name), content).unwrap();
        refused(&sph_in(base, &["density", "--positions", name, "--out", "d"], 10), expect);
    }
    assert!(!base.join("d").exists());
}

/// Class 8: links in a run folder are not followed to write or delete, a
/// dangling link or a file as --out is named, an interrupted study leaves an
/// empty folder empty, and of two runs started together the loser says why.
#[cfg(unix)]
#[test]
fn run_folders_are_not_left_through_links() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    let scene = scene_file(base, "small.toml", SMALL);
    assert!(sph_in(base, &["run", &scene, "--out", "r"], 60).status.success());
    // The user moves frames/ elsewhere and links it back.
    std::fs::rename(base.join("r/frames"), base.join("elsewhere")).unwrap();
    std::os::unix::fs::symlink(base.join("elsewhere"), base.join("r/frames")).unwrap();
    let before = snapshot(&base.join("elsewhere"));
    refused(&sph_in(base, &["run", &scene, "--out", "r", "--overwrite"], 60), &["symbolic link", "frames"]);
    assert_eq!(snapshot(&base.join("elsewhere")), before, "files behind a link were touched");
    // A dangling link and a file as --out.
    std::os::unix::fs::symlink(base.join("nowhere"), base.join("dangling")).unwrap();
    refused(&sph_in(base, &["run", &scene, "--out", "dangling"], 10), &["dangling", "symbolic link", "does not exist"]);
    std::fs::write(base.join("plain"), "x").unwrap();
    refused(&sph_in(base, &["run", &scene, "--out", "plain/sub"], 10), &["plain", "not a directory"]);
    // An interrupted study into an existing empty folder leaves it empty.
    std::fs::create_dir(base.join("empty")).unwrap();
    let child = Command::new(binary())
        .args(["density", "--dim", "3", "--n", "40", "--h", "0.05:0.2:400", "--kernels", "all", "--out", "empty"])
        .current_dir(base)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(800));
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    refused(&wait_for(child, 60, "an interrupted study"), &["interrupted"]);
    let left: Vec<_> = std::fs::read_dir(base.join("empty")).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "the empty folder now holds {left:?}");
    // Two runs started together into one new folder: one runs, the other says why.
    for k in 0..4 {
        let out = format!("race{k}");
        let start = || {
            Command::new(binary())
                .args(["run", &scene, "--out", &out, "--end-time", "0.005"])
                .current_dir(base)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (a, b) = (start(), start());
        let results = [wait_for(a, 60, "a racing run"), wait_for(b, 60, "a racing run")];
        let won = results.iter().filter(|r| r.status.success()).count();
        assert!(won >= 1, "neither run went: {:?}", results.iter().map(|r| text(&r.stderr)).collect::<Vec<_>>());
        for r in results.iter().filter(|r| !r.status.success()) {
            let stderr = text(&r.stderr);
            assert!(
                stderr.contains("another sph process") || stderr.contains("earlier `sph run`"),
                "the loser says: {stderr}"
            );
        }
    }
}

/// Class 9: a checkpoint's counters, ids and times are bounded, and a field
/// no run of its scene writes is refused.
#[test]
fn checkpoint_bookkeeping_is_bounded() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    let scene = scene_file(base, "small.toml", SMALL);
    assert!(sph_in(base, &["run", &scene, "--out", "r", "--end-time", "0.01"], 60).status.success());
    type Edit = fn(&mut RunState);
    let cases: [(Edit, &str); 6] = [
        (|s| s.next_frame = 1 << 63, "next frame"),
        (|s| s.step = u64::MAX, "step count"),
        (|s| s.id[0] = 1 << 60, "particle id"),
        (|s| s.dt = f64::INFINITY, "time step"),
        (|s| s.removed = vec![s.id[1]], "twice"),
        (|s| s.fields.push(("entropy".into(), vec![1.0; s.id.len()])), "`entropy`"),
    ];
    for (edit, expect) in cases {
        let mut bad = RunState::read(&base.join("r/checkpoint.bin")).unwrap();
        edit(&mut bad);
        let path = base.join("bad.bin");
        // Written as bytes: the writer itself refuses non-finite values.
        sph::io::atomic::write_file(&path, bad.to_bytes()).unwrap();
        refused(&sph_in(base, &["run", "--restart", "bad.bin", "--end-time", "1", "--out", "b"], 30), &[expect]);
        assert!(!base.join("b").exists());
    }
}

/// Class 10: with every incompressible solver, a run whose time step
/// collapses or whose fluid leaves the domain stops with exit 2.
#[test]
fn incompressible_runaways_stop() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    for method in ["dfsph", "iisph", "pcisph"] {
        let set = format!("solver.method={method}");
        let started = Instant::now();
        let out =
            sph_in(base, &["run", "dam-break-2d", "--set", &set, "--set", "gravity=[0, -1e9]", "--out", method], 120);
        let line = refused(&out, &["the run stopped"]);
        assert!(started.elapsed().as_secs() < 90, "{method}: stopped only after {:?}: {line}", started.elapsed());
    }
}
