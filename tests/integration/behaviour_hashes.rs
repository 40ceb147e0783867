//! Behaviour held to the bit: the SHA-256 of `checkpoint.bin` for every
//! built-in scene, at a small size for a few steps, with every solver the
//! scene allows, on 1 and 2 threads and on 1 and 3 ranks (the latter without
//! vector instructions), against the table
//! in `checkpoint_hashes.txt`. A restructuring of the code must leave every
//! hash as it is; a change of the physics changes some, and the table is
//! then rewritten on purpose (`SPH_RECORD_HASHES=1`) and the change explained.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use sha2::{Digest, Sha256};

/// Each built-in scene at a coarse spacing, to an end time a few steps in.
const CASES: &[(&str, &str, &str)] = &[
    ("dam-break-2d", "0.01", "0.004"),
    ("dam-break-3d", "0.015", "0.004"),
    ("hydrostatic-2d", "0.05", "0.004"),
    ("hydrostatic-3d", "0.03", "0.004"),
    ("taylor-green-2d", "0.1", "0.01"),
    ("poiseuille-2d", "5e-5", "0.004"),
    ("wave-tank-2d", "0.05", "0.004"),
    ("channel-2d", "5e-4", "0.04"),
    ("floating-box-2d", "0.05", "0.004"),
    ("mesh-tank-3d", "0.015", "0.004"),
    ("obstacle-3d", "0.033", "0.004"),
    ("sod-1d", "0.01", "0.004"),
    ("sedov-2d", "0.05", "0.004"),
    ("sedov-3d", "0.1", "0.01"),
    ("noh-2d", "0.05", "0.01"),
    ("gresho-2d", "0.05", "0.01"),
    ("kh-2d", "0.05", "0.01"),
    ("evrard-3d", "0.2", "0.2"),
    ("polytrope-3d", "0.2", "0.2"),
];

/// The solvers of the liquid scenes.
const LIQUID_SOLVERS: [&str; 4] = ["wcsph", "dfsph", "iisph", "pcisph"];

/// Where the table lives.
fn table_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/integration/checkpoint_hashes.txt")
}

/// `scene solver → hash` from the table (`#` starts a comment).
fn read_table() -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(table_path()).unwrap_or_default();
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (key, hash) = l.rsplit_once(' ').expect("a line of the table is `scene solver hash`");
            (key.to_string(), hash.to_string())
        })
        .collect()
}

/// Runs `scene` on `threads` threads and `ranks` ranks into `dir` and
/// returns the checkpoint's SHA-256, or `refused` when the scene does not
/// allow the solver.
fn run_hash(
    dir: &Path,
    (scene, spacing, end): (&str, &str, &str),
    solver: Option<&str>,
    threads: &str,
    ranks: &str,
) -> String {
    let mut command = Command::new(env!("CARGO_BIN_EXE_sph"));
    // On several ranks, also without vector instructions: the table holds on
    // every x86-64 machine, whatever its AVX level.
    if ranks != "1" {
        command.env("SPH_SCALAR", "1");
    }
    command.args(["--threads", threads, "run", scene, "--ranks", ranks, "--end-time", end]);
    command.args(["--set", &format!("particles.spacing={spacing}")]);
    if let Some(s) = solver {
        command.args(["--set", &format!("solver.method={s}")]);
    }
    let out = command.arg("--out").arg(dir).output().unwrap();
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{scene} {solver:?}: {stderr}");
        assert_eq!(out.status.code(), Some(2), "{scene} {solver:?}: {stderr}");
        return "refused".into();
    }
    let bytes = std::fs::read(dir.join("checkpoint.bin")).unwrap();
    format!("{:x}", Sha256::digest(&bytes))
}

#[test]
fn every_scene_and_solver_keeps_its_checkpoint_hash() {
    let tmp = tempfile::tempdir().unwrap();
    let record = std::env::var_os("SPH_RECORD_HASHES").is_some();
    let table = read_table();
    let mut found = BTreeMap::new();
    let mut wrong = Vec::new();
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    for entry in std::fs::read_dir(scenes).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().to_string();
        if let Some(scene) = name.strip_suffix(".toml") {
            assert!(CASES.iter().any(|c| c.0 == scene), "the built-in scene {scene} has no case here");
        }
    }
    for &(scene, spacing, end) in CASES {
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(format!("{scene}.toml"));
        let gas = std::fs::read_to_string(&file).unwrap().lines().any(|l| l.trim() == "[gas]");
        let solvers: Vec<Option<&str>> =
            if gas { vec![None] } else { LIQUID_SOLVERS.iter().map(|s| Some(*s)).collect() };
        for solver in solvers {
            let key = format!("{scene} {}", solver.unwrap_or("gas"));
            let mut hashes = Vec::new();
            for (threads, ranks) in [("1", "1"), ("2", "1"), ("1", "3")] {
                let dir = tmp.path().join(format!("{scene}-{}-{threads}-{ranks}", solver.unwrap_or("gas")));
                let scalar = if ranks == "1" { "" } else { ", without vector instructions" };
                let mode = format!("{threads} thread(s), {ranks} rank(s){scalar}");
                hashes.push((mode, run_hash(&dir, (scene, spacing, end), solver, threads, ranks)));
            }
            let first = hashes[0].1.clone();
            for (mode, h) in &hashes[1..] {
                if *h != first {
                    wrong.push(format!("{key}: {mode} gives {h}, one thread and rank {first}"));
                }
            }
            if !record {
                match table.get(&key) {
                    Some(expected) if *expected == first => {}
                    Some(expected) => wrong.push(format!("{key}: {first}, the table holds {expected}")),
                    None => wrong.push(format!("{key}: {first}, not in the table")),
                }
            }
            found.insert(key, first);
        }
    }
    if record {
        let mut text = String::from(
            "# SHA-256 of checkpoint.bin per built-in scene and solver (tests/integration/behaviour_hashes.rs);\n\
             # `refused`: a solver the scene does not allow.\n\
             # Rewritten only with SPH_RECORD_HASHES=1, when a change of the physics is meant.\n",
        );
        for (k, h) in &found {
            text.push_str(&format!("{k} {h}\n"));
        }
        std::fs::write(table_path(), text).unwrap();
    }
    assert!(wrong.is_empty(), "{} of {} hashes differ:\n{}", wrong.len(), found.len(), wrong.join("\n"));
}
