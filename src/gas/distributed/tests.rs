use super::*;
use crate::comm::{Serial, Threads};
use crate::kernels::bspline::Cubic;

fn gas_scene(name: &str, overrides: &[&str]) -> GasScene {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    GasScene::load_with(name, &overrides).unwrap().0
}

/// The checkpoint bytes of a whole gas.
fn bytes<const D: usize>(gas: &GasSimulation<Cubic, D>) -> Vec<u8> {
    gas.to_state("scene", 0, 1.0, 0.0).to_bytes()
}

/// `steps` steps of `start` in one process, and split over each rank count
/// (rebalanced every `rebalance` steps, if any): the same checkpoint, byte for
/// byte, gathered on the first rank.
fn check_identity<const D: usize>(name: &str, start: &GasSimulation<Cubic, D>, steps: usize, rebalance: Option<usize>) {
    let mut serial = start.clone();
    for _ in 0..steps {
        serial.step(f64::INFINITY).unwrap();
    }
    let expected = bytes(&serial);
    let one = {
        let mut run = GasDistributed::split(&Serial, start.clone()).unwrap();
        for _ in 0..steps {
            run.step(f64::INFINITY).unwrap();
        }
        bytes(&run.gather().unwrap())
    };
    assert!(one == expected, "{name}: the serial communicator differs from one process");
    for ranks in [1, 2, 3, 4, 7] {
        let parts = Threads::run(ranks, |comm| {
            let mut run = GasDistributed::split(comm, start.clone()).unwrap();
            for step in 0..steps {
                run.step(f64::INFINITY).unwrap();
                if rebalance.is_some_and(|every| (step + 1) % every == 0) {
                    run.rebalance();
                }
            }
            (run.gather().map(|whole| bytes(&whole)), run.gas.particles.len())
        });
        assert!(
            parts[0].0.as_ref() == Some(&expected),
            "{name} on {ranks} ranks: the state differs from one process's"
        );
        assert!(parts[1..].iter().all(|p| p.0.is_none()), "the gas is gathered on the first rank only");
        if ranks > 1 && D > 1 {
            assert!(parts.iter().all(|(_, n)| *n > 0), "{name}: a rank without particles");
        }
    }
}

/// A scene's gas with 4 time bins: spans of up to 8 substeps, with wake-ups,
/// kept short.
fn start<const D: usize>(name: &str, overrides: &[&str]) -> GasSimulation<Cubic, D> {
    let mut overrides = overrides.to_vec();
    overrides.push("gas.time_bins=4");
    GasSimulation::from_scene(&gas_scene(name, &overrides), Cubic).unwrap()
}

#[test]
fn a_shock_tube_has_the_same_bits_on_any_number_of_ranks() {
    check_identity::<1>("sod-1d", &start("sod-1d", &["particles.spacing=0.005"]), 30, Some(10));
}

#[test]
fn a_blast_wave_has_the_same_bits_on_any_number_of_ranks() {
    check_identity::<2>("sedov-2d", &start("sedov-2d", &["particles.spacing=0.04"]), 20, Some(7));
}

#[test]
fn a_periodic_vortex_with_the_limiter_has_the_same_bits_on_any_number_of_ranks() {
    check_identity::<2>("gresho-2d", &start("gresho-2d", &["particles.spacing=0.03125"]), 15, None);
}

#[test]
fn the_entropy_variant_has_the_same_bits_on_any_number_of_ranks() {
    let overrides = ["particles.spacing=0.03125", "gas.entropy=true", "gas.formulation=\"density-energy\""];
    check_identity::<2>("kh-2d (entropy)", &start("kh-2d", &overrides), 10, None);
}

/// The pressure–energy scheme's smoothed energies of the ghosts come from
/// their owners, and inactive particles' from their last update.
#[test]
fn the_pressure_energy_formulation_has_the_same_bits_on_any_number_of_ranks() {
    let gas = start("kh-2d", &["particles.spacing=0.03125"]);
    assert_eq!(gas.settings().formulation, crate::gas::GasFormulation::PressureEnergy);
    check_identity::<2>("kh-2d (pressure-energy)", &gas, 10, Some(4));
}

#[test]
fn a_periodic_blast_in_3d_has_the_same_bits_on_any_number_of_ranks() {
    check_identity::<3>("sedov-3d", &start("sedov-3d", &["particles.spacing=0.1"]), 6, Some(3));
}

/// Guesses a quarter of the smoothing lengths: the first searches reach too
/// short, every rank widens its halo round after round, and still gets the bits
/// of one process.
#[test]
fn searches_beyond_the_halo_widen_it_with_the_same_bits() {
    let mut gas = start::<2>("sedov-2d", &["particles.spacing=0.04"]);
    for h in &mut gas.particles.smoothing_length {
        *h *= 0.25;
    }
    check_identity::<2>("sedov-2d from short guesses", &gas, 3, None);
}

/// A checkpoint gathered from 3 ranks continues on 2 and on 1 with the bits
/// of the run that was not stopped.
#[test]
fn a_gas_checkpoint_of_three_ranks_continues_on_two_and_one() {
    let scene = gas_scene("sedov-2d", &["particles.spacing=0.04", "gas.time_bins=4"]);
    let mut serial = GasSimulation::<Cubic, 2>::from_scene(&scene, Cubic).unwrap();
    for _ in 0..12 {
        serial.step(f64::INFINITY).unwrap();
    }
    let expected = bytes(&serial);
    let state = Threads::run(3, |comm| {
        let mut run = GasDistributed::<_, _, 2>::from_scene(comm, &scene, Cubic).unwrap();
        for _ in 0..5 {
            run.step(f64::INFINITY).unwrap();
        }
        run.gather().map(|whole| whole.to_state("scene", 0, 1.0, 0.0))
    })
    .remove(0)
    .unwrap();
    for ranks in [2, 1] {
        let parts = Threads::run(ranks, |comm| {
            let mut run = GasDistributed::<_, _, 2>::from_state(comm, &state, &scene, Cubic).unwrap();
            for _ in 5..12 {
                run.step(f64::INFINITY).unwrap();
            }
            run.gather().map(|whole| bytes(&whole))
        });
        assert!(parts[0].as_ref() == Some(&expected), "3 → {ranks} ranks: the state differs from the unbroken run");
    }
}

/// A failure on one rank (a non-physical energy there) stops every rank with
/// that rank's message, without a hang.
#[test]
fn a_failure_on_one_rank_stops_all() {
    let mut gas = start::<1>("sod-1d", &["particles.spacing=0.01"]);
    // The moving particle furthest right (on the last rank) loses all its energy at once.
    let p = &gas.particles;
    let moving = (0..p.len()).filter(|&i| !p.fixed[i]);
    let last = moving.max_by(|&a, &b| p.position[a][0].total_cmp(&p.position[b][0])).unwrap();
    gas.particles.internal_energy[last] = -1.0;
    let errors = Threads::run(3, |comm| {
        let mut run = GasDistributed::split(comm, gas.clone()).unwrap();
        run.step(f64::INFINITY).unwrap_err().to_string()
    });
    assert!(errors[2].contains("internal energy"), "{}", errors[2]);
    for e in &errors[..2] {
        assert!(e.starts_with("rank 2: ") && e.contains("internal energy"), "{e}");
    }
}

/// Self-gravity over ranks: each rank walks the whole set's tree for its own
/// particles, with the ζ term's ghosts from their owners.
#[test]
fn a_self_gravitating_collapse_has_the_same_bits_on_any_number_of_ranks() {
    check_identity::<3>("evrard-3d", &start("evrard-3d", &["particles.spacing=0.15"]), 4, Some(2));
}
