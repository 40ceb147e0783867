//! Distributed runs through MPI (cargo feature `mpi`): `mpirun -n P` ranks of
//! this test give the serial run's bits. The test launches itself under
//! `mpirun`; each launched copy runs one rank (`rank_main`). And `mpirun -n P
//! sph run` writes the files of the serial run, and restarts across rank counts.

use crate::common;
use sph::comm::{Communicator, Mpi};
use sph::scene::Scene;
use sph::simulation::{Distributed, Simulation};
use std::process::Command;

const SCENE: &str = "dam-break-2d";
const OVERRIDES: [&str; 1] = ["particles.spacing=0.008"];
const STEPS: usize = 50;
/// Set in the copies `mpirun` starts: where rank 0 writes the state.
const CHILD: &str = "SPH_MPI_TEST_OUTPUT";

fn scene() -> Scene {
    let overrides: Vec<String> = OVERRIDES.iter().map(|s| s.to_string()).collect();
    Scene::load_with(SCENE, &overrides).unwrap().0
}

/// Every particle's bits, one line each, in id order.
fn lines(sim: &Simulation<2>) -> Vec<(u64, String)> {
    let p = &sim.particles;
    (0..p.len())
        .map(|i| {
            let values = [
                p.position[i][0],
                p.position[i][1],
                p.velocity[i][0],
                p.velocity[i][1],
                p.density[i],
                p.pressure[i],
                p.mass[i],
                sim.time,
            ];
            let bits: Vec<String> = values.iter().map(|x| format!("{:016x}", x.to_bits())).collect();
            (p.id[i], format!("{} {}", p.id[i], bits.join(" ")))
        })
        .collect()
}

fn sorted_text(mut lines: Vec<(u64, String)>) -> String {
    lines.sort_unstable_by_key(|(id, _)| *id);
    lines.into_iter().map(|(_, l)| l + "\n").collect()
}

/// One rank of a launched run: the steps, then rank 0 writes every rank's
/// particles in id order.
fn rank_main(output: &str) {
    let comm = Mpi::init().expect("MPI initialises with funnelled threading");
    let scene = scene();
    let mut run = Distributed::<_, 2>::from_scene(&comm, &scene).unwrap();
    for _ in 0..STEPS {
        run.step(f64::INFINITY).unwrap();
    }
    let mine: String = lines(&run.sim).into_iter().map(|(_, l)| l + "\n").collect();
    let all = comm.all_gather(mine.into_bytes());
    if comm.rank() == 0 {
        let lines: Vec<(u64, String)> = all
            .iter()
            .flat_map(|m| String::from_utf8_lossy(m).lines().map(str::to_string).collect::<Vec<_>>())
            .map(|l| (l.split(' ').next().unwrap().parse().unwrap(), l))
            .collect();
        std::fs::write(output, sorted_text(lines)).unwrap();
    }
}

#[test]
fn mpi_ranks_give_the_serial_bits() {
    if let Ok(output) = std::env::var(CHILD) {
        rank_main(&output);
        return;
    }
    let mut serial = Simulation::<2>::from_scene(&scene()).unwrap();
    for _ in 0..STEPS {
        serial.step(f64::INFINITY).unwrap();
    }
    let expected = sorted_text(lines(&serial));
    let exe = std::env::current_exe().unwrap();
    let dir = tempfile::tempdir().unwrap();
    for ranks in [1, 2, 3, 4] {
        let output = dir.path().join(format!("state-{ranks}.txt"));
        let status = Command::new("timeout")
            .args(["300", "mpirun", "--allow-run-as-root", "--oversubscribe", "-n", &ranks.to_string()])
            .args(["-x", &format!("{CHILD}={}", output.display())])
            .arg(&exe)
            .args(["--exact", "mpi::mpi_ranks_give_the_serial_bits", "--test-threads", "1", "--nocapture"])
            .status()
            .expect("mpirun runs");
        assert!(status.success(), "mpirun -n {ranks} failed: {status}");
        let found = std::fs::read_to_string(&output).unwrap();
        assert!(found == expected, "mpirun -n {ranks}: the end state differs from the serial run's");
    }
}

/// `mpirun -n P sph run ARGS` into `dir`, under a timeout; its result files.
fn mpirun_sph(ranks: usize, dir: &std::path::Path, args: &[&str]) -> Vec<(String, Vec<u8>)> {
    let status = Command::new("timeout")
        .args(["300", "mpirun", "--allow-run-as-root", "--oversubscribe", "-n", &ranks.to_string()])
        .arg(env!("CARGO_BIN_EXE_sph"))
        .arg("run")
        .args(args)
        .args(["--out", dir.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .status()
        .expect("mpirun runs");
    assert!(status.success(), "mpirun -n {ranks} sph run {}: {status}", args.join(" "));
    common::results(dir)
}

#[test]
fn mpirun_sph_run_writes_the_serial_files_and_restarts_on_other_counts() {
    if std::env::var(CHILD).is_ok() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name);
    let expected = common::run_into(&d("serial"), &common::DAM_BREAK);
    for ranks in [1, 2, 3, 4] {
        let found = mpirun_sph(ranks, &d(&format!("mpi-{ranks}")), &common::DAM_BREAK);
        common::assert_same_files(&found, &expected, &format!("mpirun -n {ranks} sph run"));
    }
    // 3 ranks' checkpoint continues on 2 as the serial one does in one process.
    let restart = |from: &str| {
        let checkpoint = d(from).join("checkpoint.bin");
        [checkpoint.to_str().unwrap().to_string(), "0.008".to_string()]
    };
    let [serial_checkpoint, end] = restart("serial");
    let expected = common::run_into(&d("serial-then"), &["--restart", &serial_checkpoint, "--end-time", &end]);
    let [checkpoint, end] = restart("mpi-3");
    let found = mpirun_sph(2, &d("mpi-3-then-2"), &["--restart", &checkpoint, "--end-time", &end]);
    common::assert_same_files(&found, &expected, "3 MPI ranks, then 2");
}

#[test]
fn mpirun_sph_run_of_a_gas_writes_the_serial_files() {
    if std::env::var(CHILD).is_ok() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name);
    let scene =
        ["sedov-2d", "--set", "particles.spacing=0.04", "--set", "output.interval=0.002", "--end-time", "0.004"];
    let expected = common::run_into(&d("serial"), &scene);
    for ranks in [2, 3] {
        let found = mpirun_sph(ranks, &d(&format!("mpi-{ranks}")), &scene);
        common::assert_same_files(&found, &expected, &format!("mpirun -n {ranks} sph run sedov-2d"));
    }
}
