//! A simulation over several ranks: each owns the particles of its key range
//! and computes them with ghosts of its neighbours' particles, so that every
//! particle gets the result it would get in one process, to the last bit.
//!
//! A step asks the other ranks for what it lacks through [`Ranks`]: ghosts
//! before the search (after the particles have gone to their owners), the
//! owners' densities and wall states between the passes, the maxima of the
//! time step, and whether every rank succeeded. In one process
//! ([`OneRank`]) every answer is its own. With the search in id order and
//! exact reductions, nothing a particle computes depends on where the other
//! particles are stored, so the owned particles of every rank evolve exactly
//! as in the serial run.

use super::{Simulation, SimulationError, StepReport};
use crate::comm::wire::{decode, encode};
use crate::comm::{Communicator, ExactSum, par_exact_sum};
use crate::decomposition::link::{Ghosted, Link};
use crate::decomposition::{KeyGrid, Partition, particle_costs};
use crate::engine::{REBALANCE_ABOVE, Scheme};
use crate::fields::FieldMut;
use crate::io::checkpoint::RunState;
use crate::math::Vector;
use crate::neighbours::Whole;
use crate::scene::Scene;
use rayon::prelude::*;

/// What a step of one rank asks of the others.
pub(crate) trait Ranks<const D: usize> {
    /// Whether there are other ranks.
    fn distributed(&self) -> bool;
    /// Appends ghosts after the owned particles; first sends every particle
    /// to the owner of its cell if `migrate` (else the ghosts of the last
    /// attach come back, in the same order, with their owners' current state).
    fn attach_ghosts(&mut self, sim: &mut Simulation<D>, migrate: bool);
    /// Copies the owners' current state into the ghosts.
    fn share(&mut self, sim: &mut Simulation<D>);
    /// Copies the owners' values of one array into its ghost entries
    /// (after the owned ones, in the order of the last attach).
    fn share_field(&mut self, field: FieldMut<'_, D>);
    /// Drops the ghosts.
    fn detach_ghosts(&mut self, sim: &mut Simulation<D>);
    /// Merges every rank's exact sums and counts: each then holds the totals.
    fn sum(&self, sums: &mut [ExactSum], counts: &mut [u64]);
    /// Whether this rank owns the point `x` (its cell's key is in its range).
    fn owns(&self, x: Vector<D>) -> bool;
    /// Element-wise maxima over the ranks.
    fn max(&self, values: &mut [f64]);
    /// Every rank reports how its part went; all get the first failure, or `Ok`.
    fn agree_on(&self, local: Result<(), SimulationError>) -> Result<(), SimulationError>;
}

impl<const D: usize> dyn Ranks<D> + '_ {
    /// [`agree_on`](Ranks::agree_on) a result with a value.
    pub(crate) fn agree<T>(&self, local: Result<T, SimulationError>) -> Result<T, SimulationError> {
        match local {
            Ok(value) => self.agree_on(Ok(())).map(|()| value),
            Err(e) => {
                self.agree_on(Err(e.clone()))?;
                Err(e)
            }
        }
    }
}

pub(crate) use crate::comm::OneRank;

impl<const D: usize> Ranks<D> for OneRank {
    fn distributed(&self) -> bool {
        false
    }
    fn attach_ghosts(&mut self, _sim: &mut Simulation<D>, _migrate: bool) {}
    fn share(&mut self, _sim: &mut Simulation<D>) {}
    fn share_field(&mut self, _field: FieldMut<'_, D>) {}
    fn detach_ghosts(&mut self, _sim: &mut Simulation<D>) {}
    fn sum(&self, _sums: &mut [ExactSum], _counts: &mut [u64]) {}
    fn owns(&self, _x: Vector<D>) -> bool {
        true
    }
    fn max(&self, _values: &mut [f64]) {}
    fn agree_on(&self, local: Result<(), SimulationError>) -> Result<(), SimulationError> {
        local
    }
}

impl<const D: usize> Ghosted<D> for Simulation<D> {
    fn set_ghosts(&mut self, ghosts: usize) {
        self.ghosts = ghosts;
    }
    fn ghosts(&self) -> usize {
        self.ghosts
    }
    fn set_whole(&mut self, whole: Option<Whole<D>>) {
        self.whole = whole;
    }
}

impl<C: Communicator, const D: usize> Ranks<D> for Link<'_, C, D> {
    fn distributed(&self) -> bool {
        true
    }

    fn attach_ghosts(&mut self, sim: &mut Simulation<D>, migrate_first: bool) {
        self.attach(sim, migrate_first);
    }

    fn share(&mut self, sim: &mut Simulation<D>) {
        Link::share(self, sim);
    }

    fn share_field(&mut self, field: FieldMut<'_, D>) {
        Link::share_field(self, field);
    }

    fn sum(&self, sums: &mut [ExactSum], counts: &mut [u64]) {
        self.comm.all_reduce_exact(sums);
        self.comm.all_reduce_sum_u64(counts);
    }

    fn detach_ghosts(&mut self, sim: &mut Simulation<D>) {
        self.detach(sim);
    }

    fn owns(&self, x: Vector<D>) -> bool {
        Link::owns(self, x)
    }

    fn max(&self, values: &mut [f64]) {
        self.comm.all_reduce_max_f64(values);
    }

    fn agree_on(&self, local: Result<(), SimulationError>) -> Result<(), SimulationError> {
        match self.agreement(local.as_ref().err().map(ToString::to_string)) {
            Ok(()) => Ok(()),
            Err(failure) if failure.rank == self.comm.rank() => local,
            Err(failure) => Err(SimulationError::OnRank { rank: failure.rank, message: failure.message }),
        }
    }
}

impl<const D: usize> Simulation<D> {
    /// How far from a rank's cells its ghosts reach: the kernel's support, and
    /// the particles a node of the remeshing lattice sums where it remeshes.
    pub fn halo_reach(&self) -> f64 {
        let remeshing =
            if self.model.remesh_every > 0 { super::remesh::remesh_reach::<D>(self.model.spacing) } else { 0.0 };
        self.model.support_radius.max(remeshing)
    }
}

/// One rank of a simulation distributed over the ranks of `comm`.
pub struct Distributed<'c, C: Communicator, const D: usize> {
    /// This rank's particles (the owned ones between steps).
    pub sim: Simulation<D>,
    link: Link<'c, C, D>,
}

impl<'c, C: Communicator, const D: usize> Distributed<'c, C, D> {
    /// This rank's part of the scene's initial state: every rank builds the
    /// whole set, and keeps the particles of its key range, balanced by the
    /// particles' neighbour counts.
    pub fn from_scene(comm: &'c C, scene: &Scene) -> Result<Self, super::BuildError> {
        Self::split(comm, Simulation::<D>::from_scene(scene)?)
    }

    /// This rank's part of a checkpoint's state, written on any number of
    /// ranks: it continues exactly as the run that wrote it would have.
    pub fn from_state(comm: &'c C, state: &RunState, scene: &Scene) -> Result<Self, super::BuildError> {
        let mut run = Self::split(comm, Simulation::<D>::from_state(state, scene)?)?;
        if comm.rank() != 0 {
            // The removed particles are listed once, on the first rank.
            run.sim.removed.clear();
        }
        if comm.size() > 1 {
            // The lists (and solver factors) of the state over this rank's
            // particles and ghosts, as the run that wrote it had them.
            let listed = run.sim.rates_of_state(&mut run.link);
            listed.map_err(|e| super::BuildError::Checkpoint(e.to_string()))?;
        }
        Ok(run)
    }

    /// Keeps the particles of this rank's key range of the whole set `sim`.
    fn split(comm: &'c C, mut sim: Simulation<D>) -> Result<Self, super::BuildError> {
        let reach = sim.halo_reach();
        let grid = KeyGrid::new(&sim.domain, reach)?;
        let costs = if comm.size() == 1 {
            Vec::new()
        } else {
            let n = sim.particles.len();
            let active: Vec<bool> = sim.wall.iter().map(|w| !w).collect();
            particle_costs(&sim.domain, &sim.particles.position, &vec![reach; n], &active)?
        };
        let link = Link::split(comm, grid, reach, &mut sim, &costs);
        Ok(Self { sim, link })
    }

    /// The number of ranks.
    pub fn ranks(&self) -> usize {
        self.link.comm.size()
    }

    /// This rank.
    pub fn rank(&self) -> usize {
        self.link.comm.rank()
    }

    /// Advances every rank by one step (collective), up to `end_time` at most;
    /// the report lists the particles every rank removed, by id.
    ///
    /// Call it from the rank's own thread, never from a worker of the rayon
    /// pool: a collective waits for the other ranks, and a worker that waits
    /// could hold up the parallel loops those ranks are waiting in. On one
    /// rank the step runs on a worker of the pool, as [`Simulation::step`].
    pub fn step(&mut self, end_time: f64) -> Result<StepReport, SimulationError> {
        if self.ranks() == 1 {
            return self.sim.step(end_time);
        }
        let mut report = self.sim.step_in_pool(end_time, &mut self.link)?;
        let all = self.link.comm.all_gather(encode(&report.removed));
        report.removed = all.iter().flat_map(|m| decode::<u64>(m)).collect();
        report.removed.sort_unstable();
        Ok(report)
    }

    /// The whole state on the first rank, its particles in id order and the
    /// removed ids sorted (collective; `None` on the other ranks): the same
    /// for any number of ranks, what outputs and checkpoints are written from.
    /// Its neighbour lists are not of its particles: it is for reading.
    pub fn gather(&self) -> Option<Simulation<D>> {
        let (mut whole, removed) = self.link.gather(&self.sim, encode(&self.sim.removed))?;
        whole.removed = removed.iter().flat_map(|m| decode::<u64>(m)).collect();
        whole.removed.sort_unstable();
        Some(whole)
    }

    /// Rebalances when the cost imbalance exceeds `threshold` (collective),
    /// unless the last rebalance could do no better than the imbalance now;
    /// returns the imbalance it found, and whether it rebalanced.
    pub fn keep_balanced(&mut self, threshold: f64) -> (f64, bool) {
        let costs = self.costs();
        self.link.keep_balanced(&self.sim.particles.position, &costs, threshold)
    }

    /// The largest rank cost over the mean, with each particle's cost one
    /// plus its neighbours in the last lists (collective).
    pub fn imbalance(&self) -> f64 {
        self.link.imbalance(&self.costs())
    }

    /// Rebalances the key ranges by the particles' current costs (collective);
    /// particles move to their new owners at the next step.
    pub fn rebalance(&mut self) {
        let costs = self.costs();
        self.link.rebalance(&self.sim.particles.position, &costs);
    }

    /// The splitters: the first key of each rank.
    pub fn partition(&self) -> &Partition {
        &self.link.partition
    }

    /// Each owned particle's cost: one plus its neighbours in the last lists.
    fn costs(&self) -> Vec<u64> {
        (0..self.sim.particles.len())
            .map(|i| 1 + if i < self.sim.lists.len() { self.sim.lists.neighbours(i).len() as u64 } else { 0 })
            .collect()
    }

    /// The exact totals of every rank's fluid (collective): kinetic energy,
    /// potential energy, momentum per axis.
    pub fn totals(&self) -> (f64, f64, Vector<D>) {
        let p = &self.sim.particles;
        let (wall, g) = (&self.sim.wall, self.sim.model.gravity);
        let fluid = || (0..p.len()).into_par_iter().filter(|&i| !wall[i]);
        let mut sums: Vec<ExactSum> = vec![
            par_exact_sum(fluid().map(|i| 0.5 * p.mass[i] * p.velocity[i].norm_squared())),
            par_exact_sum(fluid().map(|i| -p.mass[i] * g.dot(p.position[i]))),
        ];
        sums.extend((0..D).map(|k| par_exact_sum(fluid().map(|i| p.mass[i] * p.velocity[i][k]))));
        self.link.comm.all_reduce_exact(&mut sums);
        (sums[0].value(), sums[1].value(), Vector::from_fn(|k| sums[2 + k].value()))
    }
}

impl<C: Communicator, const D: usize> Scheme for Distributed<'_, C, D> {
    type Whole = Simulation<D>;
    const TIME_UNIT: &'static str = " s";

    fn time(&self) -> f64 {
        self.sim.time
    }

    fn steps(&self) -> u64 {
        self.sim.step
    }

    fn ranks(&self) -> usize {
        Distributed::ranks(self)
    }

    /// Steps to `end_time`; the frames fall where the steps land.
    fn step(&mut self, _frame_time: f64, end_time: f64) -> anyhow::Result<Vec<u64>> {
        Ok(Distributed::step(self, end_time)?.removed)
    }

    fn gather(&self) -> Option<Simulation<D>> {
        Distributed::gather(self)
    }

    fn keep_balanced(&mut self) {
        Distributed::keep_balanced(self, REBALANCE_ABOVE);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::comm::{Serial, Threads};

    /// The checkpoint bytes of the gathered state (on the first rank).
    fn checkpoint<C: Communicator, const D: usize>(run: &Distributed<C, D>) -> Option<Vec<u8>> {
        run.gather().map(|whole| whole.to_state("scene", 0, 1.0).to_bytes())
    }

    fn load(name: &str, overrides: &[&str]) -> Scene {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        Scene::load_with(name, &overrides).unwrap().0
    }

    /// `steps` steps of the scene in one process, and on each rank count
    /// (with a repartition every `repartition` steps, if any): the same
    /// checkpoint, byte for byte, and the same exact totals on every rank.
    fn check_identity<const D: usize>(name: &str, overrides: &[&str], steps: usize, repartition: Option<usize>) {
        check_scene_identity::<D>(&load(name, overrides), name, steps, repartition);
    }

    /// [`check_identity`] of a scene.
    fn check_scene_identity<const D: usize>(scene: &Scene, name: &str, steps: usize, repartition: Option<usize>) {
        let mut serial = Distributed::<_, D>::from_scene(&Serial, scene).unwrap();
        for _ in 0..steps {
            serial.step(f64::INFINITY).unwrap();
        }
        let expected = checkpoint(&serial).unwrap();
        let d = serial.sim.diagnostics();
        for ranks in [1, 2, 3, 4, 7] {
            let parts = Threads::run(ranks, |comm| {
                let mut run = Distributed::<_, D>::from_scene(comm, scene).unwrap();
                for step in 0..steps {
                    run.step(f64::INFINITY).unwrap();
                    if repartition.is_some_and(|every| (step + 1) % every == 0) {
                        run.rebalance();
                    }
                }
                (checkpoint(&run), run.sim.particles.len(), run.totals())
            });
            assert!(
                parts[0].0.as_ref() == Some(&expected),
                "{name} on {ranks} ranks: the state differs from one process's"
            );
            assert!(parts[1..].iter().all(|p| p.0.is_none()), "the state is gathered on the first rank only");
            // Exact totals: the same on every rank, and the serial diagnostics'.
            for (_, _, (kinetic, potential, momentum)) in &parts {
                assert_eq!(kinetic.to_bits(), d.kinetic_energy.to_bits());
                assert_eq!(potential.to_bits(), d.potential_energy.to_bits());
                assert_eq!(*momentum, d.momentum);
            }
            if ranks > 1 {
                assert!(parts.iter().all(|(_, n, _)| *n > 0), "{name}: a rank without particles");
            }
        }
    }

    #[test]
    fn the_dam_break_has_the_same_bits_on_any_number_of_ranks() {
        check_identity::<2>("dam-break-2d", &["particles.spacing=0.008"], 50, None);
    }

    #[test]
    fn the_incompressible_solvers_have_the_same_bits_on_any_number_of_ranks() {
        for method in ["dfsph", "iisph", "pcisph"] {
            let solver = format!("solver.method={method}");
            check_identity::<2>("dam-break-2d", &["particles.spacing=0.008", &solver], 20, Some(7));
        }
    }

    /// Two layers sliding past each other in a periodic 3D box.
    const PERIODIC_3D: &str = r#"
        dimension = 3
        end_time = 1.0
        gravity = [0.0, 0.0, 0.0]
        [particles]
        spacing = 0.1
        support_ratio = 3.0
        kernel = "wendland-c2"
        rest_density = 1.0
        [domain]
        min = [0.0, 0.0, 0.0]
        max = [1.0, 1.0, 1.0]
        periodic = [true, true, true]
        [[fluid]]
        min = [0.0, 0.0, 0.0]
        max = [1.0, 1.0, 0.5]
        velocity = { type = "uniform", value = [1.0, 0.3, 0.0] }
        [[fluid]]
        min = [0.0, 0.0, 0.5]
        max = [1.0, 1.0, 1.0]
        velocity = { type = "uniform", value = [-1.0, 0.0, 0.2] }
        [equation_of_state]
        type = "tait"
        sound_speed = 10.0
        [density]
        method = "summation"
        [viscosity]
        type = "morris-1997"
        dynamic_viscosity = 0.01
    "#;

    #[test]
    fn a_periodic_3d_flow_has_the_same_bits_on_any_number_of_ranks_with_every_solver() {
        for method in ["wcsph", "dfsph", "iisph", "pcisph"] {
            let text = format!("{PERIODIC_3D}\n[solver]\nmethod = \"{method}\"\n");
            let scene = Scene::parse(&text, "periodic 3D box").unwrap();
            check_scene_identity::<3>(&scene, &format!("periodic 3D box, {method}"), 20, Some(9));
        }
    }

    #[test]
    fn a_periodic_flow_has_the_same_bits_on_any_number_of_ranks() {
        check_identity::<2>("taylor-green-2d", &["particles.spacing=0.025", "remeshing.every=0"], 50, None);
    }

    #[test]
    fn remeshing_gives_the_same_bits_on_any_number_of_ranks() {
        for every in ["remeshing.every=1", "remeshing.every=3"] {
            check_identity::<2>("taylor-green-2d", &["particles.spacing=0.025", every], 30, Some(7));
        }
    }

    #[test]
    fn fast_particles_and_forced_repartitions_keep_the_bits() {
        // Migration stress: a dam break whose column falls through several
        // ranks' ranges, repartitioned every 5 steps.
        check_identity::<2>("dam-break-2d", &["particles.spacing=0.008"], 60, Some(5));
    }

    #[test]
    fn a_checkpoint_of_three_ranks_continues_on_two_and_on_one() {
        for solver in ["solver.method=wcsph", "solver.method=dfsph"] {
            restart_across_ranks(&load("dam-break-2d", &["particles.spacing=0.008", solver]));
        }
    }

    fn restart_across_ranks(scene: &Scene) {
        let (first, then) = (20, 20);
        let mut serial = Distributed::<_, 2>::from_scene(&Serial, scene).unwrap();
        for _ in 0..first + then {
            serial.step(f64::INFINITY).unwrap();
        }
        let expected = checkpoint(&serial).unwrap();
        let written = Threads::run(3, |comm| {
            let mut run = Distributed::<_, 2>::from_scene(comm, scene).unwrap();
            for _ in 0..first {
                run.step(f64::INFINITY).unwrap();
            }
            checkpoint(&run)
        });
        let state = RunState::from_bytes(written[0].as_ref().unwrap(), "three ranks").unwrap();
        assert!(state.rates_current, "the rates of the state travel with it");
        for ranks in [2, 1] {
            let end = Threads::run(ranks, |comm| {
                let mut run = Distributed::<_, 2>::from_state(comm, &state, scene).unwrap();
                for _ in 0..then {
                    run.step(f64::INFINITY).unwrap();
                }
                checkpoint(&run)
            });
            assert!(
                end[0].as_ref() == Some(&expected),
                "restarted on {ranks} ranks: not the bytes of the run that went on"
            );
        }
    }

    #[test]
    fn the_removed_are_listed_once_whatever_the_ranks() {
        // A block thrown down through the open floor of its box.
        let text = r#"
            dimension = 2
            end_time = 1.0
            gravity = [0.0, -9.81]
            [particles]
            spacing = 0.01
            support_ratio = 3.0
            kernel = "wendland-c2"
            rest_density = 1000.0
            [domain]
            min = [0.0, 0.0]
            max = [0.3, 0.3]
            [[fluid]]
            min = [0.05, 0.0]
            max = [0.25, 0.15]
            velocity = { type = "uniform", value = [0.3, -2.0] }
            [equation_of_state]
            type = "tait"
            max_speed = 5.0
            [density]
            method = "continuity"
        "#;
        let scene = Scene::parse(text, "thrown block").unwrap();
        let steps = 150;
        let mut serial = Distributed::<_, 2>::from_scene(&Serial, &scene).unwrap();
        let mut removed = Vec::new();
        for _ in 0..steps {
            removed.extend(serial.step(f64::INFINITY).unwrap().removed);
        }
        assert!(!removed.is_empty(), "the test needs particles that leave");
        removed.sort_unstable();
        let expected = checkpoint(&serial).unwrap();
        let parts = Threads::run(3, |comm| {
            let mut run = Distributed::<_, 2>::from_scene(comm, &scene).unwrap();
            let mut removed = Vec::new();
            for _ in 0..steps {
                removed.extend(run.step(f64::INFINITY).unwrap().removed);
            }
            (checkpoint(&run), removed)
        });
        assert!(parts[0].0.as_ref() == Some(&expected), "the state with removals differs on 3 ranks");
        for (_, seen) in &parts {
            let mut seen = seen.clone();
            seen.sort_unstable();
            assert_eq!(seen, removed, "every rank reports every removal");
        }
    }
}
