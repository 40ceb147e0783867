//! `sph run --ranks P`: a run split over P ranks of one process writes the
//! files of the serial run, byte for byte, restarts across rank counts, and
//! stops every rank with one message when one fails.

use crate::common::{DAM_BREAK, assert_same_files, run_into, sph};

#[test]
fn a_run_on_any_number_of_ranks_writes_the_serial_files() {
    let dir = tempfile::tempdir().unwrap();
    let expected = run_into(&dir.path().join("serial"), &DAM_BREAK);
    assert!(expected.iter().any(|f| f.0 == "checkpoint.bin") && expected.iter().any(|f| f.0.ends_with(".vtu")));
    for ranks in ["1", "2", "3", "4", "7"] {
        for threads in ["1", "2"] {
            let mut args = vec!["--threads", threads];
            args.extend(DAM_BREAK);
            args.extend(["--ranks", ranks]);
            let found = run_into(&dir.path().join(format!("ranks-{ranks}-threads-{threads}")), &args);
            assert_same_files(&found, &expected, &format!("{ranks} ranks × {threads} threads"));
        }
    }
}

#[test]
fn the_incompressible_solvers_on_several_ranks_write_the_serial_files() {
    let dir = tempfile::tempdir().unwrap();
    for method in ["dfsph", "iisph", "pcisph"] {
        let solver = format!("solver.method={method}");
        let scene = ["dam-break-2d", "--set", "particles.spacing=0.008", "--set", &solver, "--end-time", "0.01"];
        let expected = run_into(&dir.path().join(format!("{method}-serial")), &scene);
        let mut args = scene.to_vec();
        args.extend(["--ranks", "3"]);
        let found = run_into(&dir.path().join(format!("{method}-three")), &args);
        assert_same_files(&found, &expected, &format!("{method} on 3 ranks"));
    }
}

#[test]
fn a_periodic_run_remeshed_every_step_on_several_ranks_writes_the_serial_files() {
    let dir = tempfile::tempdir().unwrap();
    let scene = ["taylor-green-2d", "--set", "particles.spacing=0.025", "--end-time", "0.05"];
    let expected = run_into(&dir.path().join("serial"), &scene);
    let mut args = scene.to_vec();
    args.extend(["--ranks", "4"]);
    assert_same_files(&run_into(&dir.path().join("four"), &args), &expected, "taylor-green-2d on 4 ranks");
}

#[test]
fn a_checkpoint_of_three_ranks_continues_on_two_as_in_one_process() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name);
    let (first, end) = (&DAM_BREAK[..5], "0.008");
    let mut half = first.to_vec();
    half.extend(["--end-time", "0.004"]);
    run_into(&d("serial-first"), &half);
    half.extend(["--ranks", "3"]);
    run_into(&d("three-first"), &half);
    let restart = |from: &str, to: &str, ranks: &str| {
        let checkpoint = d(from).join("checkpoint.bin");
        run_into(&d(to), &["--restart", checkpoint.to_str().unwrap(), "--end-time", end, "--ranks", ranks])
    };
    let expected = restart("serial-first", "serial-then", "1");
    for (ranks, to) in [("2", "two-then"), ("1", "one-then")] {
        let found = restart("three-first", to, ranks);
        assert_same_files(&found, &expected, &format!("3 ranks, then {ranks}"));
    }
}

#[test]
fn a_gas_run_on_several_ranks_writes_the_serial_files() {
    let dir = tempfile::tempdir().unwrap();
    for (name, scene) in [
        (
            "sod-1d",
            ["sod-1d", "--set", "particles.spacing=0.005", "--set", "output.interval=0.01", "--end-time", "0.03"],
        ),
        (
            "gresho-2d",
            ["gresho-2d", "--set", "particles.spacing=0.03125", "--set", "output.interval=0.01", "--end-time", "0.02"],
        ),
    ] {
        let expected = run_into(&dir.path().join(format!("{name}-serial")), &scene);
        assert!(expected.iter().any(|f| f.0 == "checkpoint.bin") && expected.iter().any(|f| f.0.ends_with(".png")));
        for ranks in ["2", "3"] {
            let mut args = scene.to_vec();
            args.extend(["--ranks", ranks]);
            let found = run_into(&dir.path().join(format!("{name}-{ranks}")), &args);
            assert_same_files(&found, &expected, &format!("{name} on {ranks} ranks"));
        }
    }
}

#[test]
fn a_gas_checkpoint_of_three_ranks_continues_on_two_as_in_one_process() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name);
    let first =
        ["sedov-2d", "--set", "particles.spacing=0.04", "--set", "output.interval=0.002", "--end-time", "0.004"];
    run_into(&d("serial-first"), &first);
    let mut three = first.to_vec();
    three.extend(["--ranks", "3"]);
    run_into(&d("three-first"), &three);
    let restart = |from: &str, to: &str, ranks: &str| {
        let checkpoint = d(from).join("checkpoint.bin");
        run_into(&d(to), &["--restart", checkpoint.to_str().unwrap(), "--end-time", "0.008", "--ranks", ranks])
    };
    let expected = restart("serial-first", "serial-then", "1");
    assert_same_files(&restart("three-first", "two-then", "2"), &expected, "sedov-2d on 3 ranks, then 2");
}

#[test]
fn a_failure_on_one_rank_stops_every_rank_with_one_message() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("unstable");
    let mut args = vec!["run"];
    args.extend(DAM_BREAK);
    args.extend(["--set", "output.max_density_error=0.001", "--ranks", "3", "--out", out_dir.to_str().unwrap()]);
    let out = sph(&args);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.matches("error:").count(), 1, "one message: {stderr}");
    assert!(stderr.contains("beyond the bound 0.001"), "{stderr}");
    // A run directory that cannot be claimed: refused before any step.
    let file = dir.path().join("a-file");
    std::fs::write(&file, "mine").unwrap();
    let out = sph(&["run", "dam-break-2d", "--ranks", "2", "--out", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is not a directory"));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine", "the file is left as it was");
}

#[test]
fn what_cannot_run_on_several_ranks_is_refused() {
    for (args, says) in [
        (vec!["run", "dam-break-2d", "--ranks", "0"], "from 1 to 64"),
        (vec!["run", "sod-1d", "--ranks", "65"], "from 1 to 64"),
    ] {
        let out = sph(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
}

#[cfg(not(feature = "mpi"))]
#[test]
fn copies_started_by_mpirun_without_mpi_are_refused() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sph"))
        .args(["run", "dam-break-2d", "--out", "never-written"])
        .env("OMPI_COMM_WORLD_SIZE", "4")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--features mpi"));
    assert!(!std::path::Path::new("never-written").exists());
}
