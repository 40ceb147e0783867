//! What the run tests share: the result files of a run directory, compared.
#![allow(dead_code)]

use std::path::Path;
use std::process::Command;

/// Files that record the run itself (times, hosts, rank counts), not its result.
pub const ABOUT_THE_RUN: [&str; 4] = ["sph-manifest.json", "summary.json", "summary.txt", ".sph-lock"];

/// Every file of a run directory but those about the run, with its bytes, by path.
pub fn results(dir: &Path) -> Vec<(String, Vec<u8>)> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let name = path.strip_prefix(root).unwrap().display().to_string();
                if !ABOUT_THE_RUN.contains(&name.as_str()) {
                    out.push((name, std::fs::read(&path).unwrap()));
                }
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// Runs the `sph` binary with `args` and waits for it.
pub fn sph(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sph")).args(args).output().expect("the sph binary runs")
}

/// Runs `sph run` with `args` into `dir` and returns its result files.
pub fn run_into(dir: &Path, args: &[&str]) -> Vec<(String, Vec<u8>)> {
    let mut all: Vec<&str> = vec!["run"];
    all.extend(args);
    all.extend(["--out", dir.to_str().unwrap()]);
    let out = sph(&all);
    assert!(out.status.success(), "sph {}: {}", all.join(" "), String::from_utf8_lossy(&out.stderr));
    results(dir)
}

pub fn assert_same_files(found: &[(String, Vec<u8>)], expected: &[(String, Vec<u8>)], what: &str) {
    let names = |files: &[(String, Vec<u8>)]| files.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(found), names(expected), "{what}: other files than the serial run's");
    for ((name, a), (_, b)) in found.iter().zip(expected) {
        assert!(a == b, "{what}: {name} differs from the serial run's");
    }
}

/// The 2D dam break at a coarse spacing, 50 steps, a frame every 12.
pub const DAM_BREAK: [&str; 7] =
    ["dam-break-2d", "--set", "particles.spacing=0.008", "--set", "output.interval=0.001", "--end-time", "0.004"];

/// A scene from its text, or the test fails with the reason.
pub fn parse(text: &str) -> sph::scene::Scene {
    sph::scene::Scene::parse(text, "test").unwrap_or_else(|e| panic!("{e}"))
}

/// A built-in scene with some lines replaced.
pub fn built_in(name: &str, edits: &[(&str, &str)]) -> sph::scene::Scene {
    let (_, _, text) = sph::scene::BUILT_IN.iter().find(|b| b.0 == name).unwrap();
    let mut text = text.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "{name} has no `{from}`");
        text = text.replacen(from, to, 1);
    }
    parse(&text)
}

/// Steps `sim` to `end`, or the test fails with the reason.
pub fn run_to<const D: usize>(sim: &mut sph::simulation::Simulation<D>, end: f64) {
    while sim.time < end * (1.0 - 1e-12) {
        sim.step(end).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// The built-in 2D scene `name` at dx = 0.04 m with solver `method`, run to
/// t = 0.2 s straight and again from its state saved after `steps` steps:
/// the straight run and the continued one, to compare.
pub fn straight_and_continued(
    name: &str,
    method: &str,
    steps: usize,
) -> (sph::simulation::Simulation<2>, sph::simulation::Simulation<2>) {
    use sph::simulation::Simulation;
    let solver = format!("method = \"{method}\"");
    let scene = built_in(
        name,
        &[("spacing = 0.01 ", "spacing = 0.04 "), ("[output]", &format!("[solver]\n{solver}\n\n[output]"))],
    );
    let text = toml::to_string(&scene).unwrap();
    let end = 0.2;
    let mut straight = Simulation::<2>::from_scene(&scene).unwrap();
    run_to(&mut straight, end);
    let mut first = Simulation::<2>::from_scene(&scene).unwrap();
    for _ in 0..steps {
        first.step(end).unwrap();
    }
    let mut continued = Simulation::<2>::from_state(&first.to_state(&text, 0, end), &scene).unwrap();
    run_to(&mut continued, end);
    (straight, continued)
}
