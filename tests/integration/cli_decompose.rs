//! `sph decompose` from the outside: the JSON keys the issue names, the
//! invariants of the report, refusals.

use crate::common::sph;
use std::process::{Command, Stdio};

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn json_reports_every_rank_and_conserves_particles() {
    for (scene, ranks) in [("dam-break-2d", "7"), ("taylor-green-2d", "3"), ("sod-1d", "4"), ("dam-break-3d", "1024")] {
        let out = sph(&["decompose", "--scene", scene, "--ranks", ranks, "--json"]);
        assert!(out.status.success(), "{scene}: {}", text(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        for key in [
            "scene",
            "ranks",
            "particles",
            "imbalance",
            "ghost_fraction",
            "bytes_per_step",
            "max_neighbour_ranks",
            "per_rank",
        ] {
            assert!(v.get(key).is_some(), "{scene}: no `{key}` in {v}");
        }
        let per_rank = v["per_rank"].as_array().unwrap();
        let p: usize = ranks.parse().unwrap();
        assert_eq!(per_rank.len(), p);
        let owned: u64 = per_rank.iter().map(|r| r["owned"].as_u64().unwrap()).sum();
        assert_eq!(owned, v["particles"].as_u64().unwrap(), "{scene}");
        let ghosts: u64 = per_rank.iter().map(|r| r["ghosts"].as_u64().unwrap()).sum();
        let fraction = ghosts as f64 / owned as f64;
        assert!((v["ghost_fraction"].as_f64().unwrap() - fraction).abs() < 1e-12);
        let bytes: u64 = per_rank.iter().map(|r| r["bytes_per_step"].as_u64().unwrap()).sum();
        assert_eq!(bytes, v["bytes_per_step"].as_u64().unwrap());
        for (k, r) in per_rank.iter().enumerate() {
            assert_eq!(r["rank"].as_u64().unwrap(), k as u64);
            for key in ["rank", "owned", "ghosts", "cost", "neighbour_ranks", "bytes_per_step"] {
                assert!(r.get(key).is_some(), "{scene}: rank {k} has no `{key}`");
            }
        }
        assert_eq!(v["scene"], scene);
        if p == 1 {
            assert_eq!(ghosts, 0);
        }
    }
}

#[test]
fn text_output_has_the_table_and_refusals_exit_2() {
    let out = sph(&["decompose", "--scene", "hydrostatic-2d", "--ranks", "2"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(stdout.contains("imbalance") && stdout.contains("neighbours"), "{stdout}");
    for bad in [["--ranks", "0"], ["--ranks", "1025"], ["--ranks", "two"]] {
        let out = sph(&["decompose", "--scene", "hydrostatic-2d", bad[0], bad[1]]);
        assert_eq!(out.status.code(), Some(2));
        assert!(text(&out.stderr).contains("1 to 1024"), "{}", text(&out.stderr));
    }
    let out = sph(&["decompose", "--scene", "no-such-scene", "--ranks", "2"]);
    assert_eq!(out.status.code(), Some(2));
    let out = sph(&["decompose", "--scene", "hydrostatic-2d", "--ranks", "2", "--set", "particles.spacing=-1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("spacing"), "{}", text(&out.stderr));
}

/// A reader that stops early ends the program quietly, without a panic report.
#[test]
fn a_closed_pipe_ends_quietly() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_sph"))
        .args(["decompose", "--scene", "dam-break-2d", "--ranks", "64"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // closed before anything is read
    let out = child.wait_with_output().unwrap();
    assert!(!text(&out.stderr).contains("panicked"), "{}", text(&out.stderr));
}
