//! Nothing a user does loses their files, crashes or hangs `sph`: one test per
//! defect class (data loss in output folders, crashes, hangs, signals and
//! leftovers, restart semantics, messages), several cases each.
//!
//! Every run here has a deadline: a command that hangs fails its test instead
//! of hanging the suite. `SPH_TEST_BINARY` may name another `sph` binary to
//! run these checks against (e.g. an older build, to see them fail there).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

pub(crate) fn binary() -> PathBuf {
    std::env::var_os("SPH_TEST_BINARY").map(PathBuf::from).unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_sph")))
}

/// Runs `sph args` in `dir`, killing it after `seconds`.
pub(crate) fn sph_in(dir: &Path, args: &[&str], seconds: u64) -> Output {
    let mut child = Command::new(binary())
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the sph binary runs");
    let deadline = Instant::now() + Duration::from_secs(seconds);
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!("sph {args:?} hung: killed after {seconds} s; stderr {}", text(&out.stderr));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

pub(crate) fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Asserts exit code 2 with one line on stderr (besides warnings) mentioning
/// every `expect`, and no panic; returns the line.
pub(crate) fn refused(out: &Output, expect: &[&str]) -> String {
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "exit code {:?}, stderr {stderr}", out.status.code());
    assert!(!stderr.contains("panicked"), "a panic: {stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty() && !l.starts_with("warning: ")).collect();
    assert_eq!(lines.len(), 1, "expected one line, got {stderr:?}");
    for e in expect {
        assert!(lines[0].contains(e), "`{}` does not mention `{e}`", lines[0]);
    }
    lines[0].to_string()
}

/// Every file under `dir` (relative path, contents).
pub(crate) fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.strip_prefix(dir).unwrap().display().to_string(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// A small 2D dam break that runs in a fraction of a second.
pub(crate) const SMALL: &str = r#"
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
png = "none"
"#;

pub(crate) fn scene_file(dir: &Path, name: &str, content: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, content).unwrap();
    path.to_str().unwrap().to_string()
}

/// A folder of the user's with a file and a subfolder.
pub(crate) fn users_folder(dir: &Path) -> PathBuf {
    let d = dir.join("mine");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    std::fs::write(d.join("thesis.tex"), "years of work").unwrap();
    std::fs::write(d.join("sub/data.csv"), "x,y\n0.5,0.5\n0.25,0.75\n").unwrap();
    d
}

#[test]
fn output_folders_never_lose_data() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    let mine = users_folder(base);
    let before = snapshot(&mine);
    // sph density into a folder of the user's, by every spelling of it.
    for out in ["mine", "mine/", "mine/.", "./mine", &mine.display().to_string()] {
        for extra in [&[][..], &["--overwrite"][..]] {
            let mut args = vec!["density", "--n", "8", "--h", "0.2:0.3:2", "--out", out];
            args.extend(extra);
            let line = refused(&sph_in(base, &args, 60), &["did not write", "--out"]);
            assert!(line.contains("mine"), "{line}");
        }
    }
    // The current folder, and positions read from inside the folder.
    refused(&sph_in(&mine, &["density", "--n", "8", "--out", "."], 60), &["did not write"]);
    let inside = mine.join("sub/data.csv");
    let args = ["density", "--positions", inside.to_str().unwrap(), "--out", "mine/sub"];
    refused(&sph_in(base, &args, 60), &["did not write"]);
    assert_eq!(snapshot(&mine), before, "the user's folder changed");

    // sph run into the user's folder.
    let scene = scene_file(base, "small.toml", SMALL);
    refused(&sph_in(base, &["run", &scene, "--out", "mine"], 60), &["did not write"]);
    refused(&sph_in(base, &["run", &scene, "--out", "mine", "--overwrite"], 60), &["did not write"]);
    assert_eq!(snapshot(&mine), before, "the user's folder changed");

    // A scene named `density` and `sph density` both default to out/density: the second is refused.
    let named = scene_file(base, "density.toml", &SMALL.replace("name = \"small\"", "name = \"density\""));
    assert!(sph_in(base, &["run", &named], 60).status.success());
    let run_files = snapshot(&base.join("out/density"));
    refused(&sph_in(base, &["density", "--n", "8"], 60), &["output of `sph run`", "--out"]);
    refused(&sph_in(base, &["density", "--n", "8", "--overwrite"], 60), &["output of `sph run`"]);
    assert_eq!(snapshot(&base.join("out/density")), run_files, "the run's files changed");
}

#[test]
fn earlier_runs_are_kept_unless_overwritten() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    let scene = scene_file(base, "small.toml", SMALL);
    assert!(sph_in(base, &["run", &scene, "--out", "r"], 60).status.success());
    let first = snapshot(&base.join("r"));
    // Again into the same folder: refused, with the ways out named; nothing changed.
    let line = refused(&sph_in(base, &["run", &scene, "--out", "r"], 60), &["earlier `sph run`", "--overwrite"]);
    assert!(line.contains("--restart") && line.contains("checkpoint.bin"), "{line}");
    assert_eq!(snapshot(&base.join("r")), first);
    // A user's note in the run folder survives --overwrite; sph's own files are replaced.
    std::fs::write(base.join("r/notes.txt"), "keep me").unwrap();
    let shorter = scene_file(base, "shorter.toml", &SMALL.replace("end_time = 0.02", "end_time = 0.01"));
    let out = sph_in(base, &["run", &shorter, "--out", "r", "--overwrite"], 60);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(std::fs::read_to_string(base.join("r/notes.txt")).unwrap(), "keep me");
    assert!(!base.join("r/frames/frame_00004.vtu").exists(), "a frame of the earlier, longer run is left");
    let checkpoint = sph::io::checkpoint::RunState::read(&base.join("r/checkpoint.bin")).unwrap();
    assert!((checkpoint.time - 0.01).abs() < 1e-12, "the checkpoint is the new run's: t = {}", checkpoint.time);
    // sph density over its own earlier result: refused, then replaced with --overwrite.
    assert!(sph_in(base, &["density", "--n", "8", "--h", "0.2:0.3:2", "--out", "d"], 60).status.success());
    refused(&sph_in(base, &["density", "--n", "8", "--out", "d"], 60), &["earlier `sph density`", "--overwrite"]);
    let out =
        sph_in(base, &["density", "--n", "8", "--h", "0.2:0.3:3", "--no-particles", "--out", "d", "--overwrite"], 60);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(!base.join("d/particles.csv").exists(), "the earlier particles.csv was not replaced");
    assert_eq!(std::fs::read_to_string(base.join("d/summary.csv")).unwrap().lines().count(), 1 + 3 * 3);
}

/// Names that would leave `out/` stay inside it.
#[test]
fn scene_names_stay_inside_out() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path().join("work");
    std::fs::create_dir(&base).unwrap();
    for (name, folder) in [("../../x", "x"), ("/abs/path", "abs-path"), ("..", "run"), ("a/../../b", "a-b")] {
        let scene = scene_file(&base, "named.toml", &SMALL.replace("name = \"small\"", &format!("name = {name:?}")));
        let out = sph_in(&base, &["run", &scene, "--end-time", "0.005"], 60);
        assert!(out.status.success(), "{name}: {}", text(&out.stderr));
        assert!(base.join("out").join(folder).join("checkpoint.bin").is_file(), "{name}: not in out/{folder}");
    }
    let entries: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(entries, vec![std::ffi::OsString::from("work")], "something was written outside the work folder");
    assert!(!Path::new("/abs").exists());
}

/// Two runs into one folder at the same time: the second is refused at once;
/// SIGTERM stops the first with a checkpoint, as Ctrl-C does.
#[cfg(unix)]
#[test]
fn a_second_run_is_locked_out_and_sigterm_checkpoints() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    let long = SMALL.replace("end_time = 0.02", "end_time = 1000.0").replace("interval = 0.005", "interval = 0.02");
    let scene = scene_file(base, "long.toml", &long);
    let child = Command::new(binary())
        .args(["run", &scene, "--out", "r"])
        .current_dir(base)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while !base.join("r/frames/frame_00001.vtu").exists() {
        assert!(started.elapsed().as_secs() < 120, "the run did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
    for extra in [&[][..], &["--overwrite"][..]] {
        let mut args = vec!["run", &scene, "--out", "r"];
        args.extend(extra);
        refused(&sph_in(base, &args, 60), &["another sph process", &child.id().to_string()]);
    }
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let result = child.wait_with_output().unwrap();
    let stderr = text(&result.stderr);
    assert_eq!(result.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("interrupted") && stderr.contains("--restart"), "{stderr}");
    let state = sph::io::checkpoint::RunState::read(&base.join("r/checkpoint.bin")).unwrap();
    assert!(state.time > 0.0 && state.end_time == 1000.0, "t = {}, end {}", state.time, state.end_time);
    let manifest = sph::io::run_folder::read_manifest(&base.join("r")).unwrap().unwrap();
    assert_eq!(manifest.status, sph::io::run_folder::Status::Interrupted);
    assert!(snapshot(&base.join("r")).iter().all(|(name, _)| !name.contains(".tmp-")), "a temporary is left");
}

/// A signal during `sph density` leaves nothing behind: no partial folder,
/// no half-written result, and a folder it created is removed again.
#[cfg(unix)]
#[test]
fn an_interrupted_density_study_leaves_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    for signal in ["-TERM", "-INT"] {
        let mut child = Command::new(binary())
            .args(["density", "--dim", "3", "--n", "40", "--h", "0.05:0.2:400", "--kernels", "all", "--out", "d"])
            .current_dir(base)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Wait until it computes (its staging folder exists).
        let started = Instant::now();
        let staging = || {
            std::fs::read_dir(base.join("d"))
                .map(|r| r.flatten().any(|e| e.file_name().to_string_lossy().contains("partial")))
                .unwrap_or(false)
        };
        while !staging() {
            assert!(started.elapsed().as_secs() < 60, "the study did not start");
            assert!(child.try_wait().unwrap().is_none(), "the study ended before the signal");
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(300));
        assert!(Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap().success());
        let out = child.wait_with_output().unwrap();
        refused(&out, &["interrupted"]);
        assert!(!base.join("d").exists(), "{signal}: the folder sph created is left: {:?}", snapshot(&base.join("d")));
        let left: Vec<_> = std::fs::read_dir(base).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert!(left.is_empty(), "{signal}: left behind: {left:?}");
    }
}

#[test]
fn input_never_crashes() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    std::fs::write(base.join("empty.txt"), "").unwrap();
    std::fs::write(base.join("comments.txt"), "# only a comment\n\n# and another\n").unwrap();
    std::fs::write(base.join("header.csv"), "x,y\n").unwrap();
    refused(&sph_in(base, &["density", "--positions", "empty.txt"], 60), &["empty.txt", "no particles"]);
    refused(&sph_in(base, &["density", "--positions", "comments.txt"], 60), &["comments.txt", "no particles"]);
    refused(&sph_in(base, &["density", "--positions", "header.csv"], 60), &["header.csv", "no particles"]);
    refused(&sph_in(base, &["density", "--dim", "2", "--n", "60000"], 60), &["3600000000 particles", "--n"]);
    refused(&sph_in(base, &["density", "--dim", "3", "--n", "5000000"], 60), &["--n"]);
    refused(&sph_in(base, &["density", "--h", "0:0.5:1000000000"], 60), &["1000000000", "COUNT"]);
    refused(
        &sph_in(base, &["bench", "step", "--scene", "dam-break-2d", "--spacing", "1e-7"], 60),
        &["particles.spacing", "memory"],
    );
    refused(&sph_in(base, &["bench", "neighbours", "--n", "100000000000"], 60), &["--n", "memory"]);
    for (from, to, expect) in [
        ("spacing = 0.01", "spacing = 1e-6", &["particles", "memory", "particles.spacing"][..]),
        ("spacing = 0.01", "spacing = 1e-12", &["particles", "particles.spacing"][..]),
        ("support_ratio = 2.0", "support_ratio = 1e6", &["particles.support_ratio", "at most"][..]),
        ("max = [0.1, 0.2]", "max = [0.1, 1e300]", &["fluid[0].max", "domain"][..]),
    ] {
        let scene = scene_file(base, "big.toml", &SMALL.replace(from, to));
        let out = sph_in(base, &["run", &scene, "--out", "big"], 60);
        refused(&out, expect);
        assert!(!base.join("big").exists(), "{to}: a run folder was created");
    }
}

#[test]
fn nothing_hangs() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    // A fluid block at 1e150 m/s: the step collapses, the run stops at once.
    let fast = SMALL.replace("hydrostatic = true", "[fluid.velocity]\ntype = \"uniform\"\nvalue = [1e150, 0.0]");
    let scene = scene_file(base, "fast.toml", &fast);
    refused(&sph_in(base, &["run", &scene, "--out", "fast"], 30), &["time step collapsed", "particle"]);
    let faster = SMALL.replace("hydrostatic = true", "[fluid.velocity]\ntype = \"uniform\"\nvalue = [1e300, 0.0]");
    let scene = scene_file(base, "faster.toml", &faster);
    refused(&sph_in(base, &["run", &scene, "--out", "faster"], 30), &["fluid[0].velocity.value"]);
    let tiny = SMALL.replace("[output]", "[integrator]\nmax_dt = 1e-300\n[output]");
    let scene = scene_file(base, "tiny.toml", &tiny);
    refused(&sph_in(base, &["run", &scene], 30), &["integrator.max_dt", "1e-300", "≥"]);
    let slow = SMALL.replace("[output]", "[integrator]\ncfl = 1e-9\n[output]");
    let scene = scene_file(base, "slow.toml", &slow);
    refused(&sph_in(base, &["run", &scene], 30), &["integrator.cfl", "0.001"]);
    let frames = SMALL.replace("interval = 0.005", "interval = 1e-300");
    let scene = scene_file(base, "frames.toml", &frames);
    refused(&sph_in(base, &["run", &scene], 30), &["output.interval"]);
    refused(
        &sph_in(base, &["density", "--n", "8", "--rest-density", "1e308", "--out", "d"], 30),
        &["1e308", "too large"],
    );
    assert!(!base.join("d").exists());
    refused(&sph_in(base, &["--threads", "65535", "density", "--n", "4"], 30), &["65535", "from 1 to"]);
}

/// The checkpoint keeps the end time; restarts continue to it, refuse a time
/// already reached, another scene, and a checkpoint whose contents are wrong.
#[test]
fn restarts_keep_their_end_time_and_check_their_checkpoint() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    let scene = scene_file(base, "small.toml", SMALL);
    assert!(sph_in(base, &["run", &scene, "--out", "r", "--end-time", "0.01"], 60).status.success());
    let checkpoint = base.join("r/checkpoint.bin");
    let c = checkpoint.to_str().unwrap();
    let state = sph::io::checkpoint::RunState::read(&checkpoint).unwrap();
    assert_eq!(state.end_time, 0.01);
    // The run is complete: a restart without a later end time does not "finish" at once.
    refused(&sph_in(base, &["run", "--restart", c], 60), &["complete", "--end-time"]);
    refused(&sph_in(base, &["run", "--restart", c, "--end-time", "0.005"], 60), &["--end-time 0.005", "not after"]);
    refused(&sph_in(base, &["run", "--restart", c, "--end-time", "0.01"], 60), &["not after"]);
    refused(
        &sph_in(base, &["run", "dam-break-2d", "--restart", c, "--end-time", "0.02"], 60),
        &["dam-break-2d", "not the scene"],
    );
    // The same scene is accepted, and continues to the end time asked for.
    let out = sph_in(base, &["run", &scene, "--restart", c, "--end-time", "0.02"], 60);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let state = sph::io::checkpoint::RunState::read(&checkpoint).unwrap();
    assert!((state.time - 0.02).abs() < 1e-12 && state.end_time == 0.02);
    // Valid checksums, bad contents: each refused with what is wrong.
    type Edit = fn(&mut sph::io::checkpoint::RunState);
    let cases: [(Edit, &str); 6] = [
        (|s| s.time = f64::NAN, "time is NaN"),
        (|s| s.fields.iter_mut().find(|f| f.0 == "mass").unwrap().1[3] = 0.0, "mass 0 ≤ 0"),
        (|s| s.fields.iter_mut().find(|f| f.0 == "position").unwrap().1[0] = 50.0, "outside the scene's domain"),
        (|s| s.fields.iter_mut().find(|f| f.0 == "velocity").unwrap().1[1] = f64::INFINITY, "non-finite velocity"),
        (|s| s.fields.retain(|f| f.0 != "density"), "no `density` field"),
        (
            |s| {
                let k = s.wall.iter().position(|&w| w).unwrap();
                s.wall[k] = false;
            },
            "wall particles",
        ),
    ];
    for (edit, expect) in cases {
        let mut bad = sph::io::checkpoint::RunState::read(&checkpoint).unwrap();
        edit(&mut bad);
        let path = base.join("bad.bin");
        // Written as bytes: `write` itself refuses non-finite values.
        std::fs::write(&path, bad.to_bytes()).unwrap();
        refused(
            &sph_in(base, &["run", "--restart", path.to_str().unwrap(), "--end-time", "1", "--out", "b"], 60),
            &[expect],
        );
        assert!(!base.join("b").exists());
    }
}

/// A SIGTERM'd run restarted without `--end-time` ends where the run that
/// never stopped ends, bit for bit.
#[cfg(unix)]
#[test]
fn a_restart_continues_to_the_checkpoints_end_time() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    let scene = scene_file(base, "small.toml", &SMALL.replace("interval = 0.005", "interval = 0.02"));
    let child = Command::new(binary())
        .args(["run", &scene, "--out", "r", "--end-time", "0.5"])
        .current_dir(base)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while !base.join("r/frames/frame_00001.vtu").exists() {
        assert!(started.elapsed().as_secs() < 120, "the run did not start");
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let result = child.wait_with_output().unwrap();
    assert_eq!(result.status.code(), Some(2));
    let out = sph_in(base, &["run", "--restart", "r/checkpoint.bin"], 120);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(sph_in(base, &["run", &scene, "--out", "straight", "--end-time", "0.5"], 120).status.success());
    let a = std::fs::read(base.join("r/checkpoint.bin")).unwrap();
    let b = std::fs::read(base.join("straight/checkpoint.bin")).unwrap();
    assert!(a == b, "the restarted run did not end where the straight run ends");
}

#[test]
fn messages_name_the_value_and_what_is_allowed() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tmp.path();
    refused(&sph_in(base, &["bench", "step"], 30), &["--scene"]);
    refused(&sph_in(base, &["--threads", "-1", "scenes"], 30), &["-1", "from 1 to"]);
    refused(&sph_in(base, &["bench", "step", "--scene", "dam-break-2d", "--spacing", "-1"], 30), &["-1", "> 0"]);
    refused(&sph_in(base, &["run", "dam-break-2d", "--end-time", "-1"], 30), &["-1", "> 0"]);
    let wall = SMALL.replace("[output]", "[[wall]]\nmin = [0.0, 0.5]\nmax = [0.2, 0.9]\n[output]");
    let scene = scene_file(base, "wall.toml", &wall);
    refused(&sph_in(base, &["run", &scene], 30), &["wall[0].max", "leaves the domain"]);
    let container = SMALL.replace("inner_max = [0.4, 0.3]", "inner_max = [0.69, 0.3]");
    let scene = scene_file(base, "container.toml", &container);
    refused(&sph_in(base, &["run", &scene], 30), &["container[0]", "beyond the domain"]);
    let inf = SMALL.replace("support_ratio = 2.0", "support_ratio = inf");
    let scene = scene_file(base, "inf.toml", &inf);
    let line = refused(&sph_in(base, &["run", &scene], 30), &["particles.support_ratio", "finite"]);
    assert!(!line.contains("too small"), "{line}");
    std::fs::write(base.join("nan.csv"), "x,y\n0.5,0.5\nNaN,0.25\n").unwrap();
    let line = refused(&sph_in(base, &["density", "--positions", "nan.csv"], 30), &["nan.csv", "line 3", "finite"]);
    assert!(!line.contains("--box"), "{line}");
    // A bad --out fails before the computation.
    std::fs::write(base.join("plain"), "x").unwrap();
    let started = Instant::now();
    let out = sph_in(base, &["density", "--dim", "3", "--n", "100", "--out", "plain/.", "--no-particles"], 60);
    refused(&out, &["plain", "not a directory"]);
    assert!(text(&out.stdout).is_empty(), "the study ran first: {}", text(&out.stdout));
    assert!(started.elapsed().as_secs() < 20);
    // A directory where a frame goes: the message names the path.
    let scene = scene_file(base, "small.toml", SMALL);
    assert!(sph_in(base, &["run", &scene, "--out", "r"], 60).status.success());
    std::fs::remove_file(base.join("r/frames/frame_00002.vtu")).unwrap();
    std::fs::create_dir(base.join("r/frames/frame_00002.vtu")).unwrap();
    refused(&sph_in(base, &["run", &scene, "--out", "r", "--overwrite"], 60), &["frame_00002.vtu", "directory"]);
    // JSON with a quote in the scene name stays JSON.
    let quoted = SMALL.replace("name = \"small\"", "name = 'say \"hi\"'");
    let scene = scene_file(base, "quoted.toml", &quoted);
    let out = sph_in(base, &["bench", "step", "--scene", &scene, "--steps", "2", "--json"], 60);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    assert_eq!(json["scene"], "say \"hi\"");
    // A file that is not a scene: the message shows a short excerpt, not the whole line.
    let secret = format!("HOME=/root\0PATH=/usr/bin\0TOKEN={}\0", "s".repeat(5000));
    std::fs::write(base.join("environ"), &secret).unwrap();
    let line = refused(&sph_in(base, &["run", "environ"], 30), &["environ", "line 1"]);
    assert!(
        line.len() < 400 && !line.contains("sssssssssssssssssssssssssssssssssssssssssssssss"),
        "{} bytes: {line}",
        line.len()
    );
    let line = refused(&sph_in(base, &["density", "--positions", "environ"], 30), &["environ", "line 1"]);
    assert!(line.len() < 400, "{} bytes: {line}", line.len());
}
