//! A gas over several ranks: each owns the particles of its key range and
//! computes them with ghosts of the others', so that every particle gets the
//! bits it would get in one process.
//!
//! What a step asks of the other ranks ([`GasRanks`]): the smallest time
//! step; ghosts before the smoothing lengths are solved, reaching the first
//! round's search radius (`2.4 max h` over all ranks), wider if a round
//! searches further; the ghosts' smoothing lengths, densities and `Ω` once
//! their owners have solved them, and their velocity gradients where the
//! Balsara limiter reads them; and whether every rank succeeded. The
//! searches run in id order over the whole set's cells, with radii agreed
//! over the ranks, so each particle's sums run in the serial order.

use super::{GasError, GasSimulation};
use crate::comm::Communicator;
use crate::comm::OneRank;
use crate::decomposition::link::{Ghosted, Link};
use crate::decomposition::{KeyGrid, particle_costs};
use crate::engine::{REBALANCE_ABOVE, Scheme};
use crate::fields::{Entry, Field, FieldMut, PerParticle, Roles, entry};
use crate::io::checkpoint::RunState;
use crate::kernels::Kernel;
use crate::math::Vector;
use crate::neighbours::Whole;
use crate::physics::springel_hernquist2002::{SUPPORT_PER_H, first_reach};
use crate::scene::GasScene;

/// What a gas step of one rank asks of the others.
pub(crate) trait GasRanks<K: Kernel, const D: usize> {
    /// Sends every particle to the owner of its cell, then appends ghosts of
    /// every particle within `reach` of this rank's cells.
    fn attach_ghosts(&mut self, gas: &mut GasSimulation<K, D>, reach: f64);
    /// Attaches the ghosts again, reaching `reach` (collective).
    fn widen(&mut self, gas: &mut GasSimulation<K, D>, reach: f64);
    /// How far from this rank's particles the ghosts reach.
    fn reach(&self) -> f64;
    /// Copies the owners' current state into the ghosts.
    fn share(&mut self, gas: &mut GasSimulation<K, D>);
    /// Copies the owners' values of one array into its ghost entries.
    fn share_field(&mut self, field: FieldMut<'_, D>);
    /// Each ghost's value of `values` back to its owner, which keeps the
    /// smallest (collective).
    fn return_min(&mut self, values: &mut [f64]);
    /// Drops the ghosts.
    fn detach_ghosts(&mut self, gas: &mut GasSimulation<K, D>);
    /// Element-wise maxima over the ranks.
    fn max(&self, values: &mut [f64]);
    /// Every rank reports how its part went; all get the first failure, or `Ok`.
    fn agree_on(&self, local: Result<(), GasError>) -> Result<(), GasError>;
    /// Every rank's `values`, concatenated in rank order, and where this
    /// rank's begin (collective).
    fn all_gather(&self, values: Vec<f64>) -> (Vec<f64>, usize);
}

impl<K: Kernel, const D: usize> GasRanks<K, D> for OneRank {
    fn attach_ghosts(&mut self, _gas: &mut GasSimulation<K, D>, _reach: f64) {}
    fn widen(&mut self, _gas: &mut GasSimulation<K, D>, _reach: f64) {}
    fn reach(&self) -> f64 {
        f64::INFINITY
    }
    fn share(&mut self, _gas: &mut GasSimulation<K, D>) {}
    fn share_field(&mut self, _field: FieldMut<'_, D>) {}
    fn return_min(&mut self, _values: &mut [f64]) {}
    fn detach_ghosts(&mut self, _gas: &mut GasSimulation<K, D>) {}
    fn max(&self, _values: &mut [f64]) {}
    fn agree_on(&self, local: Result<(), GasError>) -> Result<(), GasError> {
        local
    }
    fn all_gather(&self, values: Vec<f64>) -> (Vec<f64>, usize) {
        (values, 0)
    }
}

impl<C: Communicator, K: Kernel, const D: usize> GasRanks<K, D> for Link<'_, C, D> {
    fn attach_ghosts(&mut self, gas: &mut GasSimulation<K, D>, reach: f64) {
        self.reach = reach;
        self.attach(gas, true);
    }

    fn widen(&mut self, gas: &mut GasSimulation<K, D>, reach: f64) {
        self.detach(gas);
        self.reach = reach;
        self.rebuild_halo(gas);
        self.attach(gas, false);
    }

    fn reach(&self) -> f64 {
        self.reach
    }

    fn share(&mut self, gas: &mut GasSimulation<K, D>) {
        Link::share(self, gas);
    }

    fn share_field(&mut self, field: FieldMut<'_, D>) {
        Link::share_field(self, field);
    }

    fn return_min(&mut self, values: &mut [f64]) {
        Link::return_min(self, values);
    }

    fn detach_ghosts(&mut self, gas: &mut GasSimulation<K, D>) {
        self.detach(gas);
    }

    fn max(&self, values: &mut [f64]) {
        self.comm.all_reduce_max_f64(values);
    }

    fn agree_on(&self, local: Result<(), GasError>) -> Result<(), GasError> {
        // A rank that only learnt of another's failure has nothing to report.
        let message = match &local {
            Err(GasError::Elsewhere) | Ok(()) => None,
            Err(e) => Some(e.to_string()),
        };
        match self.agreement(message) {
            Ok(()) => local,
            Err(failure) if failure.rank == self.comm.rank() => local,
            Err(failure) => Err(GasError::OnRank { rank: failure.rank, message: failure.message }),
        }
    }

    fn all_gather(&self, values: Vec<f64>) -> (Vec<f64>, usize) {
        let bytes = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let parts = self.comm.all_gather(bytes);
        let decode = |part: &Vec<u8>| -> Vec<f64> {
            part.chunks_exact(8).map(|b| f64::from_le_bytes(std::array::from_fn(|k| b[k]))).collect()
        };
        let rank = self.comm.rank();
        let offset = parts[..rank].iter().map(|p| p.len() / 8).sum();
        (parts.iter().flat_map(decode).collect(), offset)
    }
}

/// Every per-particle array of a gas: what reordering permutes, what
/// travels with a particle to another rank, and, by their roles, what
/// checkpoints and frames hold (the predicted values and the potentials
/// are rebuilt by the step that reads them, the steps' ticks at each span's
/// start).
macro_rules! gas_fields {
    ($gas:expr, $field:ident, $($r:tt)*) => {{
        let g = $($r)* *$gas;
        let p = $($r)* g.particles;
        let mut fields = vec![
            entry("position", Roles::STATE, $field::Vector($($r)* p.position)),
            entry("velocity", Roles::SHOWN, $field::Vector($($r)* p.velocity)),
            entry("acceleration", Roles::STATE, $field::Vector($($r)* g.rates.acceleration)),
            entry("predicted_velocity", Roles::TRAVELS, $field::Vector($($r)* g.predicted.velocity)),
            entry("mass", Roles::SHOWN, $field::Scalar($($r)* p.mass)),
            entry("internal_energy", Roles::SHOWN, $field::Scalar($($r)* p.internal_energy)),
            entry("smoothing_length", Roles::SHOWN, $field::Scalar($($r)* p.smoothing_length)),
            entry("alpha", Roles::SHOWN, $field::Scalar($($r)* g.alpha)),
            entry("density", Roles::SHOWN, $field::Scalar($($r)* g.density)),
            entry("omega", Roles::STATE, $field::Scalar($($r)* g.omega)),
            entry("pressure", Roles::SHOWN, $field::Scalar($($r)* g.pressure)),
            entry("sound_speed", Roles::STATE, $field::Scalar($($r)* g.sound_speed)),
            entry("divergence", Roles::STATE, $field::Scalar($($r)* g.divergence)),
            entry("curl", Roles::STATE, $field::Scalar($($r)* g.curl)),
            entry("potential", Roles::TRAVELS, $field::Scalar($($r)* g.potential)),
            entry("energy_rate", Roles::STATE, $field::Scalar($($r)* g.rates.energy)),
            entry("heating_rate", Roles::STATE, $field::Scalar($($r)* g.rates.heating)),
            entry("alpha_rate", Roles::STATE, $field::Scalar($($r)* g.rates.alpha)),
            entry("signal_speed", Roles::STATE, $field::Scalar($($r)* g.rates.signal)),
            entry("predicted_thermal", Roles::TRAVELS, $field::Scalar($($r)* g.predicted.thermal)),
            entry("predicted_alpha", Roles::TRAVELS, $field::Scalar($($r)* g.predicted.alpha)),
            entry("id", Roles::SHOWN, $field::Integer($($r)* p.id)),
            entry("fixed", Roles::FRAMES, $field::Flag($($r)* p.fixed)),
            entry("step_start", Roles::TRAVELS, $field::Integer($($r)* g.step_start)),
            entry("step_ticks", Roles::TRAVELS, $field::Integer($($r)* g.step_ticks)),
        ];
        // Inactive neighbours' terms are read on a substep: a restart needs them.
        let softening = if g.settings.gravity.is_some() { Roles::STATE } else { Roles::TRAVELS };
        fields.push(entry("softening_term", softening, $field::Scalar($($r)* g.softening_term)));
        if g.settings.entropy {
            fields.push(entry("entropy", Roles::STATE, $field::Scalar($($r)* g.entropy)));
        }
        if g.settings.formulation == super::GasFormulation::PressureEnergy {
            // Inactive neighbours' smoothed energies are read on a substep.
            fields.push(entry("smoothed_energy", Roles::STATE, $field::Scalar($($r)* g.smoothed_energy)));
            fields.push(entry("energy_correction", Roles::STATE, $field::Scalar($($r)* g.energy_correction)));
        }
        fields
    }};
}

impl<K: Kernel, const D: usize> PerParticle<D> for GasSimulation<K, D> {
    fn registry(&self) -> Vec<Entry<Field<'_, D>>> {
        gas_fields!(self, Field, &)
    }

    fn registry_mut(&mut self) -> Vec<Entry<FieldMut<'_, D>>> {
        gas_fields!(self, FieldMut, &mut)
    }

    fn positions(&self) -> &[Vector<D>] {
        &self.particles.position
    }

    fn ids(&self) -> &[u64] {
        &self.particles.id
    }
}

impl<K: Kernel, const D: usize> Ghosted<D> for GasSimulation<K, D> {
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

impl<K: Kernel, const D: usize> GasSimulation<K, D> {
    /// How far from a rank's cells its ghosts reach at the next step: the
    /// first search of the smoothing lengths, `2.4 max h` (a step whose
    /// search must reach further widens the halo).
    pub fn halo_reach(&self) -> f64 {
        first_reach(self.particles.smoothing_length.iter().copied().fold(0.0, f64::max))
    }
}

/// One rank of a gas distributed over the ranks of `comm`.
pub struct GasDistributed<'c, C: Communicator, K: Kernel, const D: usize> {
    /// This rank's particles (the owned ones between steps).
    pub gas: GasSimulation<K, D>,
    /// The last step taken (the checkpoint's on a restart, 0 at the start).
    pub dt: f64,
    link: Link<'c, C, D>,
}

/// The whole gas on the first rank with the last step taken: what a frame's
/// diagnostics row and a checkpoint are written from.
pub struct GatheredGas<K: Kernel, const D: usize> {
    /// The particles, in id order.
    pub gas: GasSimulation<K, D>,
    /// The last step taken.
    pub dt: f64,
}

impl<'c, C: Communicator, K: Kernel, const D: usize> GasDistributed<'c, C, K, D> {
    /// This rank's part of the scene's initial state: every rank builds the
    /// whole set, and keeps the particles of its key range, balanced by the
    /// particles' neighbour counts.
    pub fn from_scene(comm: &'c C, scene: &GasScene, kernel: K) -> Result<Self, GasError> {
        Self::from_scene_reporting(comm, scene, kernel, &mut |_| true)
    }

    /// [`from_scene`](Self::from_scene), calling `progress` with the fraction
    /// done of the initial condition's relaxation (which every rank runs
    /// whole, in one process, with the same bits) and stopping it when that
    /// returns false.
    pub fn from_scene_reporting(
        comm: &'c C,
        scene: &GasScene,
        kernel: K,
        progress: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Self, GasError> {
        Self::split(comm, GasSimulation::from_scene_reporting(scene, kernel, progress)?)
    }

    /// This rank's part of a checkpoint's state, written on any number of
    /// ranks: it continues exactly as the run that wrote it would have.
    pub fn from_state(comm: &'c C, state: &RunState, scene: &GasScene, kernel: K) -> Result<Self, GasError> {
        let mut run = Self::split(comm, GasSimulation::from_state(state, scene, kernel)?)?;
        run.dt = state.dt;
        Ok(run)
    }

    /// Keeps the particles of this rank's key range of the whole set `gas`.
    pub fn split(comm: &'c C, mut gas: GasSimulation<K, D>) -> Result<Self, GasError> {
        // Cells as wide as the first search of a step, on the scene's box.
        let reach = gas.halo_reach();
        let width = if reach > 0.0 { reach } else { 1.0 };
        let grid = KeyGrid::new(&gas.domain, width).map_err(|e| GasError::Invalid(e.to_string()))?;
        let costs = if comm.size() == 1 {
            Vec::new()
        } else {
            let radii: Vec<f64> = gas.particles.smoothing_length.iter().map(|h| SUPPORT_PER_H * h).collect();
            let active: Vec<bool> = gas.particles.fixed.iter().map(|f| !f).collect();
            particle_costs(&gas.domain, &gas.particles.position, &radii, &active).map_err(GasError::Search)?
        };
        let link = Link::split(comm, grid, reach, &mut gas, &costs);
        Ok(Self { gas, dt: 0.0, link })
    }

    /// The number of ranks.
    pub fn ranks(&self) -> usize {
        self.link.comm.size()
    }

    /// This rank.
    pub fn rank(&self) -> usize {
        self.link.comm.rank()
    }

    /// Advances every rank by one step (collective), towards `end_time`;
    /// returns the step taken. On one rank, [`GasSimulation::step`].
    pub fn step(&mut self, end_time: f64) -> Result<f64, GasError> {
        if self.ranks() == 1 {
            return self.gas.step(end_time);
        }
        self.gas.step_with(end_time, &mut self.link)
    }

    /// The whole gas on the first rank, its particles in id order
    /// (collective; `None` on the other ranks): the same for any number of
    /// ranks, what outputs and checkpoints are written from. Its neighbour
    /// lists are not of its particles: it is for reading.
    pub fn gather(&self) -> Option<GasSimulation<K, D>> {
        self.link.gather(&self.gas, Vec::new()).map(|(whole, _)| whole)
    }

    /// Rebalances when the cost imbalance exceeds `threshold` (collective),
    /// unless the last rebalance could do no better; returns the imbalance it
    /// found, and whether it rebalanced.
    pub fn keep_balanced(&mut self, threshold: f64) -> (f64, bool) {
        let costs = self.costs();
        self.link.keep_balanced(&self.gas.particles.position, &costs, threshold)
    }

    /// Rebalances the key ranges by the particles' current costs (collective).
    pub fn rebalance(&mut self) {
        let costs = self.costs();
        self.link.rebalance(&self.gas.particles.position, &costs);
    }

    /// Each owned particle's cost: one plus its neighbours in the last lists.
    fn costs(&self) -> Vec<u64> {
        let lists = &self.gas.lists;
        (0..self.gas.particles.len())
            .map(|i| 1 + if i < lists.len() { lists.neighbours(i).len() as u64 } else { 0 })
            .collect()
    }
}

impl<C: Communicator, K: Kernel, const D: usize> Scheme for GasDistributed<'_, C, K, D> {
    type Whole = GatheredGas<K, D>;
    const TIME_UNIT: &'static str = "";

    fn time(&self) -> f64 {
        self.gas.time
    }

    fn steps(&self) -> u64 {
        self.gas.steps
    }

    fn ranks(&self) -> usize {
        GasDistributed::ranks(self)
    }

    /// Steps land on the frames' times and on the end time exactly.
    fn step(&mut self, frame_time: f64, end_time: f64) -> anyhow::Result<Vec<u64>> {
        let target = frame_time.min(end_time);
        let target = if target > self.gas.time { target } else { end_time };
        self.dt = GasDistributed::step(self, target)?;
        Ok(Vec::new())
    }

    fn gather(&self) -> Option<GatheredGas<K, D>> {
        GasDistributed::gather(self).map(|gas| GatheredGas { gas, dt: self.dt })
    }

    fn keep_balanced(&mut self) {
        GasDistributed::keep_balanced(self, REBALANCE_ABOVE);
    }
}

#[cfg(test)]
mod tests;
