//! Bad input to the command line: a one-line message naming the value and what
//! is allowed, exit code 2, and nothing written.

use std::path::Path;

/// Runs `sph` and returns (exit code, stderr).
fn sph(args: &[&str]) -> (i32, String) {
    let out = crate::common::sph(args);
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn assert_refused(args: &[&str], out: &Path, expect: &[&str]) {
    let mut all: Vec<&str> = args.to_vec();
    let out_str = out.to_str().unwrap();
    all.extend(["--out", out_str]);
    let (code, stderr) = sph(&all);
    assert_eq!(code, 2, "{args:?}: exit code {code}, stderr {stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{args:?}: expected one line, got {stderr:?}");
    for e in expect {
        assert!(lines[0].contains(e), "{args:?}: `{}` does not mention `{e}`", lines[0]);
    }
    assert!(!out.exists(), "{args:?}: the output directory was created");
    let parent = out.parent().unwrap();
    if parent.exists() {
        let left: Vec<_> = std::fs::read_dir(parent).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert!(left.iter().all(|n| !n.to_string_lossy().contains("partial")), "{args:?}: temporary left: {left:?}");
    }
}

#[test]
fn bad_flags_are_refused_with_one_line_and_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let cases: &[(&[&str], &[&str])] = &[
        (&["density", "--n", "0"], &["--n", "0"]),
        (&["density", "--dim", "4"], &["--dim", "4", "1..=3"]),
        (&["density", "--kernels", "gaussian"], &["gaussian", "wendland-c2"]),
        (&["density", "--kernels", "cubic,viscosity"], &["viscosity", "no finite value"]),
        (&["density", "--h", "0.5:0.9:3"], &["0.5:0.9:3", "L/2 = 0.5"]),
        (&["density", "--h", "0:1"], &["0:1", "START:STOP:COUNT"]),
        (&["density", "--box", "-1"], &["--box", "-1", "> 0"]),
        (&["density", "--sigma", "-0.5"], &["--sigma", "-0.5"]),
        (&["density", "--search", "octree"], &["octree", "grid"]),
        (&["density", "--map-kernel", "quintic"], &["quintic", "not among"]),
        (&["density", "--frobnicate"], &["--frobnicate"]),
        (&["densty"], &["densty"]),
    ];
    for (args, expect) in cases {
        assert_refused(args, &out, expect);
    }
}

#[test]
fn missing_and_malformed_position_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let missing = dir.path().join("missing.csv");
    assert_refused(&["density", "--positions", missing.to_str().unwrap()], &out, &["missing.csv"]);
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "x,y\n0.1,0.2\n0.3,zzz\n").unwrap();
    assert_refused(&["density", "--positions", bad.to_str().unwrap()], &out, &["bad.csv", "line 3", "zzz"]);
    let outside = dir.path().join("outside.csv");
    std::fs::write(&outside, "x,y\n0.1,0.2\n1.5,0.5\n").unwrap();
    assert_refused(&["density", "--positions", outside.to_str().unwrap()], &out, &["outside", "--box"]);
    let text = dir.path().join("bad.txt");
    std::fs::write(&text, "Particle #: 1\nposition:\n  x: 0.5\n  y: 0.5\nParticle #: 3\n").unwrap();
    assert_refused(&["density", "--positions", text.to_str().unwrap()], &out, &["bad.txt", "line 5", "#2"]);
    let three_d = dir.path().join("three.csv");
    std::fs::write(&three_d, "x,y,z\n0.1,0.2,0.3\n").unwrap();
    assert_refused(&["density", "--positions", three_d.to_str().unwrap(), "--dim", "2"], &out, &["--dim 2", "3D"]);
}

#[test]
fn an_unwritable_output_path_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("plain-file");
    std::fs::write(&file, "not a directory").unwrap();
    let (code, stderr) = sph(&["density", "--n", "4", "--out", file.join("below").to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("--out") && stderr.lines().count() == 1, "{stderr}");
    let (code, stderr) = sph(&["density", "--n", "4", "--out", file.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("not a directory"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a directory");
}

#[test]
fn a_failed_run_leaves_an_earlier_result_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (code, _) = sph(&["density", "--n", "8", "--h", "0.2:0.3:2", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0);
    let before = std::fs::read(out.join("summary.csv")).unwrap();
    let (code, _) = sph(&["density", "--n", "8", "--h", "0.7:0.9:2", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert_eq!(std::fs::read(out.join("summary.csv")).unwrap(), before);
}

#[test]
fn help_exits_zero() {
    let (code, _) = sph(&["density", "--help"]);
    assert_eq!(code, 0);
}
