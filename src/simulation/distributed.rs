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
use crate::comm::{Communicator, ExactSum, par_exact_sum};
use crate::decomposition::{Halo, KeyGrid, Partition, balance, cell_costs, migrate, particle_costs};
use crate::fields::{self, PerParticle};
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
    /// Drops the ghosts.
    fn detach_ghosts(&mut self, sim: &mut Simulation<D>);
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

/// The only rank: every answer is its own.
pub(crate) struct OneRank;

impl<const D: usize> Ranks<D> for OneRank {
    fn distributed(&self) -> bool {
        false
    }
    fn attach_ghosts(&mut self, _sim: &mut Simulation<D>, _migrate: bool) {}
    fn share(&mut self, _sim: &mut Simulation<D>) {}
    fn detach_ghosts(&mut self, _sim: &mut Simulation<D>) {}
    fn max(&self, _values: &mut [f64]) {}
    fn agree_on(&self, local: Result<(), SimulationError>) -> Result<(), SimulationError> {
        local
    }
}

/// One rank's link to the others: the decomposition and the halo.
struct Link<'c, C: Communicator, const D: usize> {
    comm: &'c C,
    grid: KeyGrid<D>,
    partition: Partition,
    halo: Halo,
    /// The interaction reach (m).
    reach: f64,
    /// Owned particles while ghosts are attached.
    owned: usize,
}

impl<C: Communicator, const D: usize> Ranks<D> for Link<'_, C, D> {
    fn distributed(&self) -> bool {
        true
    }

    fn attach_ghosts(&mut self, sim: &mut Simulation<D>, migrate_first: bool) {
        if migrate_first {
            migrate(self.comm, &self.grid, &self.partition, sim);
            self.halo = Halo::new(self.comm, &self.grid, &self.partition, sim, self.reach);
            sim.whole = Some(whole(self.comm, sim.positions()));
        }
        self.owned = sim.particles.len();
        let mut ghosts = 0;
        for message in self.halo.receive(self.comm, sim) {
            ghosts += fields::unpack(sim, &message);
        }
        sim.ghosts = ghosts;
    }

    fn share(&mut self, sim: &mut Simulation<D>) {
        let mut at = self.owned;
        for message in self.halo.receive(self.comm, sim) {
            at += fields::unpack_at(sim, at, &message);
        }
    }

    fn detach_ghosts(&mut self, sim: &mut Simulation<D>) {
        if sim.ghosts > 0 {
            let owned: Vec<usize> = (0..self.owned).collect();
            fields::select(sim, &owned);
            sim.ghosts = 0;
        }
    }

    fn max(&self, values: &mut [f64]) {
        self.comm.all_reduce_max_f64(values);
    }

    fn agree_on(&self, local: Result<(), SimulationError>) -> Result<(), SimulationError> {
        let message = local.as_ref().err().map(ToString::to_string);
        match self.comm.all_ok(message.map_or(Ok(()), Err)) {
            Ok(()) => Ok(()),
            Err(failure) if failure.rank == self.comm.rank() => local,
            Err(failure) => Err(SimulationError::OnRank { rank: failure.rank, message: failure.message }),
        }
    }
}

/// The bounding box and count of every rank's positions together.
fn whole<const D: usize>(comm: &impl Communicator, positions: &[Vector<D>]) -> Whole<D> {
    let mut extremes: Vec<f64> = vec![f64::NEG_INFINITY; 2 * D];
    for x in positions {
        for k in 0..D {
            extremes[k] = extremes[k].max(-x[k]);
            extremes[D + k] = extremes[D + k].max(x[k]);
        }
    }
    comm.all_reduce_max_f64(&mut extremes);
    let mut count = [positions.len() as u64];
    comm.all_reduce_sum_u64(&mut count);
    Whole {
        bounds: (Vector::from_fn(|k| -extremes[k]), Vector::from_fn(|k| extremes[D + k])),
        count: count[0] as usize,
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
        let mut sim = Simulation::<D>::from_scene(scene)?;
        if sim.model.solver.is_incompressible() || sim.model.remesh_every > 0 {
            return Err(super::BuildError::NotDistributed(
                "a distributed run takes the WCSPH solver without remeshing for now: solver.method = \"wcsph\", remesh_every = 0"
                    .into(),
            ));
        }
        let reach = sim.model.support_radius;
        let grid = KeyGrid::new(&sim.domain, reach)?;
        let n = sim.particles.len();
        let active: Vec<bool> = sim.wall.iter().map(|w| !w).collect();
        let costs = particle_costs(&sim.domain, &sim.particles.position, &vec![reach; n], &active)?;
        let keys: Vec<u64> = sim.particles.position.iter().map(|&x| grid.key_of(x)).collect();
        // Every rank has the whole set: the same cells, the same splitters.
        let partition = Partition::balanced(&cell_costs(&keys, &costs), comm.size());
        let mine: Vec<usize> = (0..n).filter(|&i| partition.owner(keys[i]) == comm.rank()).collect();
        fields::select(&mut sim, &mine);
        let halo = Halo { send: Vec::new(), receive_from: Vec::new() };
        Ok(Self { sim, link: Link { comm, grid, partition, halo, reach, owned: 0 } })
    }

    /// Advances every rank by one step (collective), up to `end_time` at most.
    ///
    /// Call it from the rank's own thread, never from a worker of the rayon
    /// pool: a collective waits for the other ranks, and a worker that waits
    /// could hold up the parallel loops those ranks are waiting in.
    pub fn step(&mut self, end_time: f64) -> Result<StepReport, SimulationError> {
        self.sim.step_in_pool(end_time, &mut self.link)
    }

    /// The largest rank cost over the mean, with each particle's cost one
    /// plus its neighbours in the last lists (collective).
    pub fn imbalance(&self) -> f64 {
        let mut costs = vec![0u64; self.link.comm.size()];
        costs[self.link.comm.rank()] = self.costs().iter().sum();
        self.link.comm.all_reduce_sum_u64(&mut costs);
        crate::decomposition::imbalance(&costs)
    }

    /// Rebalances the key ranges by the particles' current costs (collective);
    /// particles move to their new owners at the next step.
    pub fn rebalance(&mut self) {
        let keys: Vec<u64> = self.sim.particles.position.iter().map(|&x| self.link.grid.key_of(x)).collect();
        let (partition, _) = balance(self.link.comm, &cell_costs(&keys, &self.costs()));
        self.link.partition = partition;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::comm::Threads;

    /// A state's bits, by id: position, velocity, density, pressure, mass.
    type Bits = Vec<(u64, Vec<u64>)>;

    fn bits<const D: usize>(sim: &Simulation<D>) -> Bits {
        let p = &sim.particles;
        let mut out: Bits = (0..p.len())
            .map(|i| {
                let mut b: Vec<u64> = p.position[i].0.iter().chain(&p.velocity[i].0).map(|x| x.to_bits()).collect();
                b.extend([p.density[i], p.pressure[i], p.mass[i], sim.time, sim.dt].map(f64::to_bits));
                b.push(sim.wall[i] as u64);
                (p.id[i], b)
            })
            .collect();
        out.sort_unstable_by_key(|(id, _)| *id);
        out
    }

    /// `steps` steps of the scene in one process, and on each rank count
    /// (with a repartition every `repartition` steps, if any): the same bits.
    fn check_identity<const D: usize>(name: &str, overrides: &[&str], steps: usize, repartition: Option<usize>) {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let (scene, _) = Scene::load_with(name, &overrides).unwrap();
        let mut serial = Simulation::<D>::from_scene(&scene).unwrap();
        for _ in 0..steps {
            serial.step(f64::INFINITY).unwrap();
        }
        let expected = bits(&serial);
        for ranks in [1, 2, 3, 4, 7] {
            let parts = Threads::run(ranks, |comm| {
                let mut run = Distributed::<_, D>::from_scene(comm, &scene).unwrap();
                for step in 0..steps {
                    run.step(f64::INFINITY).unwrap();
                    if repartition.is_some_and(|every| (step + 1) % every == 0) {
                        run.rebalance();
                    }
                }
                (bits(&run.sim), run.sim.particles.len(), run.totals())
            });
            let mut merged: Bits = parts.iter().flat_map(|(b, _, _)| b.clone()).collect();
            merged.sort_unstable_by_key(|(id, _)| *id);
            assert_eq!(merged.len(), expected.len(), "{name} on {ranks} ranks: particles lost or repeated");
            for (a, b) in merged.iter().zip(&expected) {
                assert_eq!(a, b, "{name} on {ranks} ranks: particle {} differs from the serial run", a.0);
            }
            // Exact totals: the same on every rank, and the serial diagnostics'.
            let d = serial.diagnostics();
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
    fn a_periodic_flow_has_the_same_bits_on_any_number_of_ranks() {
        check_identity::<2>("taylor-green-2d", &["particles.spacing=0.025", "remeshing.every=0"], 50, None);
    }

    #[test]
    fn fast_particles_and_forced_repartitions_keep_the_bits() {
        // Migration stress: a dam break whose column falls through several
        // ranks' ranges, repartitioned every 5 steps.
        check_identity::<2>("dam-break-2d", &["particles.spacing=0.008"], 60, Some(5));
    }
}
