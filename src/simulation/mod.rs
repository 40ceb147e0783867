//! Weakly compressible SPH: a [`Simulation`] built from a [`Scene`](crate::scene::Scene) and moved
//! step by step.
//!
//! One step (see [`Simulation::step`]):
//! ```text
//! kick ─► [continuity: ρ += dt·dρ/dt, with the kicked velocities at the old positions]
//!      ─► drift (+ XSPH, shifting) ─► neighbour search ─► [summation density]
//!      ─► equation of state ─► wall pressures (Adami 2012) ─► forces ─► kick
//!      ─► checks ─► [remeshing | z-order reordering]
//! ```
//! Neighbour lists are kept for the fluid only; walls are found as neighbours
//! of the fluid, and wall particles take their values from the fluid around them.
//! Fluid and wall particles are stored together; `wall[i]` tells them apart.
//! Every `reorder_every` steps all arrays are permuted along the z-order curve
//! of the search, so that the next search finds them in its own order and
//! neighbours are near in memory. Every parallel loop writes per particle and
//! every sum runs in a fixed order: the result is the same, bit for bit, for
//! any number of threads, and a run restarted from a checkpoint continues as
//! the run that never stopped.

mod build;
pub mod damping;
mod distributed;
pub mod incompressible;
mod lanes;
mod loads;
pub mod open_boundaries;
pub mod probes;
mod rates;
mod remesh;
mod state;

use crate::comm::par_exact_sum;
use crate::domain::Domain;
use crate::fields::{Entry, Field, FieldMut, PerParticle, Roles, entry};
use crate::integrate::IntegratorKind;
use crate::integrate::{TimeStep, kicks};
use crate::kernels::KernelKind;
use crate::math::Vector;
use crate::neighbours::{Method, NeighbourLists, NeighbourSearch, SearchError};
use crate::particles::Particles;
use crate::physics::density::DensityMethod;
use crate::physics::eos::EquationOfState;
use crate::physics::lind2012;
use crate::physics::pressure::Pressure;
use crate::physics::pressure::SolverMethod;
use crate::physics::viscosity::Viscosity;
use rayon::prelude::*;
use std::time::Instant;
use thiserror::Error;

pub use build::{BuildError, bytes_per_particle, count_particles, lattice_neighbours};
pub use distributed::Distributed;
pub(crate) use distributed::{OneRank, Ranks};
pub use incompressible::{SolveSettings, SolveStats};

/// Why a simulation stopped.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimulationError {
    /// A position, velocity or density became NaN or infinite.
    #[error("step {step}, t = {time:.6e} s: particle {id} has a non-finite {field} ({value}) at x = {position:?}")]
    NonFinite {
        /// The step.
        step: u64,
        /// The time.
        time: f64,
        /// The particle's id.
        id: u64,
        /// The field.
        field: &'static str,
        /// Its value, as text.
        value: String,
        /// The particle's position.
        position: Vec<f64>,
    },
    /// The density strayed too far from the rest density.
    #[error(
        "step {step}, t = {time:.6e} s: particle {id} at x = {position:?} has ρ/ρ₀ − 1 = {error:.4}, beyond the bound {bound} (output.max_density_error); the run is unstable or under-resolved"
    )]
    DensityError {
        /// The step.
        step: u64,
        /// The time.
        time: f64,
        /// The particle's id.
        id: u64,
        /// The particle's position.
        position: Vec<f64>,
        /// `ρ/ρ₀ − 1`.
        error: f64,
        /// The bound.
        bound: f64,
    },
    /// The time step fell so low that the run cannot reach its end.
    #[error(
        "step {step}, t = {time:.6e} s: the time step collapsed to dt = {dt:.3e} s ({why}); particle {id} at x = {position:?} moves at {speed:.3e} m/s and accelerates at {acceleration:.3e} m/s², the largest; {advice}"
    )]
    TimeStepCollapsed {
        /// Which limit of the step, and so which key of the scene, is at fault.
        advice: &'static str,
        /// The step.
        step: u64,
        /// The time.
        time: f64,
        /// The step size.
        dt: f64,
        /// Why it cannot go on.
        why: String,
        /// The fastest (or most accelerated) particle's id.
        id: u64,
        /// Its position.
        position: Vec<f64>,
        /// The largest speed.
        speed: f64,
        /// The largest acceleration.
        acceleration: f64,
    },
    /// An incompressible solver's fluid moves faster than the scene's sound
    /// speed: a runaway (WCSPH stops on its density error instead).
    #[error(
        "step {step}, t = {time:.6e} s: particle {id} at x = {position:?} moves at {speed:.3e} m/s, faster than the scene's sound speed c0 = {sound_speed:.3e} m/s (10 × equation_of_state.max_speed, the flow speed the scene expects); the run is unstable, or the gravity, a force or a velocity of the scene is far off"
    )]
    Runaway {
        /// The step.
        step: u64,
        /// The time.
        time: f64,
        /// The particle's id.
        id: u64,
        /// Its position.
        position: Vec<f64>,
        /// The largest speed.
        speed: f64,
        /// The scene's reference sound speed.
        sound_speed: f64,
    },
    /// A moving wall's motion takes it out of the domain.
    #[error(
        "t = {time:.6e} s: the motion of wall `{body}` takes its particle {id} to x = {position:?}, outside the domain; enlarge `domain` or change the motion"
    )]
    BodyLeftDomain {
        /// The time.
        time: f64,
        /// The body's name.
        body: String,
        /// The particle's id.
        id: u64,
        /// Where the motion puts it.
        position: Vec<f64>,
    },
    /// The neighbour search refused the state.
    #[error(transparent)]
    Search(#[from] SearchError),
    /// Another rank of a distributed run stopped; every rank stops with it.
    #[error("rank {rank} stopped: {message}")]
    OnRank {
        /// The lowest rank that failed.
        rank: usize,
        /// Its error.
        message: String,
    },
}

/// The physical model of a scene, resolved to numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Model<const D: usize> {
    /// The smoothing kernel.
    pub kernel: KernelKind,
    /// Support radius `H` (m).
    pub support_radius: f64,
    /// Smoothing length `h = H / (H/h)` (m), the `h` of the papers' formulas,
    /// with the kernel's own ratio ([`Kernel::smoothing_length_ratio`](crate::kernels::Kernel::smoothing_length_ratio)).
    pub smoothing_length: f64,
    /// Particle spacing `dx` (m).
    pub spacing: f64,
    /// The kernel normalised on the particle lattice: its value divided by
    /// the lattice sum ([`lattice_sum`](crate::kernels::lattice_sum)), its
    /// derivatives by the lattice gradient moment
    /// ([`lattice_gradient_moment`](crate::kernels::lattice_gradient_moment)),
    /// so that on the lattice a summation density is the particles' density,
    /// a pressure gradient and a viscous Laplacian are exact. `(value, derivative)`.
    pub lattice_normalisation: (f64, f64),
    /// Rest density `ρ₀` (kg/m³).
    pub rest_density: f64,
    /// Body acceleration (m/s²).
    pub gravity: Vector<D>,
    /// The equation of state.
    pub eos: EquationOfState,
    /// How density is found.
    pub density: DensityMethod,
    /// `δ` of δ-SPH (0 = off).
    pub diffusion: f64,
    /// The pressure force.
    pub pressure: Pressure,
    /// The viscous force.
    pub viscosity: Viscosity,
    /// No-slip walls.
    pub no_slip: bool,
    /// XSPH `ε` (0 = off).
    pub xsph: f64,
    /// Shifting factor `A` (0 = off).
    pub shifting: f64,
    /// Steps between remeshings (0 = never).
    pub remesh_every: u64,
    /// The integrator.
    pub integrator: IntegratorKind,
    /// The time-step control.
    pub time_step: TimeStep,
    /// Stop when max |ρ/ρ₀ − 1| exceeds this.
    pub max_density_error: f64,
    /// Steps between reorderings (0: never).
    pub reorder_every: u64,
    /// The pressure solver.
    pub solver: SolverMethod,
    /// The iterations of the incompressible solvers.
    pub solve: SolveSettings,
    /// Damping zones.
    pub damping: Vec<damping::Damping<D>>,
    /// Inlets, outflow and deletion zones.
    pub open: open_boundaries::OpenBoundaries<D>,
}

/// Wall-clock seconds spent in each part of the steps so far.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timings {
    /// Neighbour search: structure and lists.
    pub search: f64,
    /// Summation density, equation of state and wall pressures.
    pub density: f64,
    /// Forces and density rates.
    pub forces: f64,
    /// Kicks, drift, checks and reordering.
    pub integrate: f64,
    /// The divergence-free solve (DFSPH).
    pub divergence_solve: f64,
    /// The density solve of the incompressible solvers.
    pub pressure_solve: f64,
}

/// Totals over the fluid particles.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostics<const D: usize> {
    /// Simulated time (s).
    pub time: f64,
    /// The last step (s).
    pub dt: f64,
    /// `Σ ½ m v²` (J).
    pub kinetic_energy: f64,
    /// `Σ −m g·x` (J).
    pub potential_energy: f64,
    /// `Σ m v` (kg·m/s).
    pub momentum: Vector<D>,
    /// `Σ m |v|` (kg·m/s), the scale against which momentum drift is measured.
    pub momentum_scale: f64,
    /// The largest density error over the fluid: `|ρ/ρ₀ − 1|` for WCSPH,
    /// the compression `max(ρ/ρ₀ − 1, 0)` for the incompressible solvers
    /// (whose summation density is rightly low at a free surface).
    pub max_density_error: f64,
    /// The mean of the same over the fluid.
    pub mean_density_error: f64,
    /// Density-solve iterations of the last step (0 for WCSPH).
    pub pressure_iterations: u32,
    /// Divergence-solve iterations of the last step (0 but for DFSPH).
    pub divergence_iterations: u32,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// `Σ m` over the fluid but the outflow zones' buffers (kg; per metre of
    /// depth in 2D): the mass between the open boundaries.
    pub fluid_mass: f64,
    /// Fluid particles that came in through the inlets so far.
    pub inflow: usize,
    /// Fluid particles removed so far (through outlets or for leaving the domain).
    pub removed: usize,
}

/// A simulation in progress.
#[derive(Clone, Debug)]
pub struct Simulation<const D: usize> {
    /// The model.
    pub model: Model<D>,
    /// The box.
    pub domain: Domain<D>,
    /// Fluid and wall particles. For walls, `density`, `pressure` are the
    /// values of the wall condition.
    pub particles: Particles<D>,
    /// Which particles are walls.
    pub wall: Vec<bool>,
    /// Accelerations of the last rates.
    pub acceleration: Vec<Vector<D>>,
    /// `dρ/dt` of the last rates (continuity).
    pub density_rate: Vec<f64>,
    /// XSPH velocity corrections of the last rates.
    pub xsph: Vec<Vector<D>>,
    /// Concentration gradients `∇C` of the last rates (for shifting).
    pub concentration_gradient: Vec<Vector<D>>,
    /// For walls: the unit normal of the wall face the particle lines,
    /// pointing into the fluid (zero for fluid particles).
    pub wall_normal: Vec<Vector<D>>,
    /// For walls: the particle's depth below that face, ≥ 0 (m; zero for fluid).
    pub wall_depth: Vec<f64>,
    /// The incompressible solvers' pressure field `k = ρ₀p/ρ²` of the last
    /// density solve (m²/s²), their warm start.
    pub pressure_stiffness: Vec<f64>,
    /// The same of the last divergence solve (DFSPH).
    pub divergence_stiffness: Vec<f64>,
    /// Iterations and errors of the incompressible solves.
    pub solve_stats: SolveStats,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// The last step (s).
    pub dt: f64,
    /// The ids of the fluid particles removed: for leaving the domain, or
    /// through a deletion or outflow zone.
    pub removed: Vec<u64>,
    /// The bodies: named, moving and floating walls, with their loads.
    pub bodies: Vec<crate::bodies::Body<D>>,
    /// Fluid points the set-up left out: in a mesh wall's solid or within
    /// half a spacing of its surface and a spacing of its particles, or
    /// within three quarters of a spacing of a box wall's particles.
    pub cleared: usize,
    /// Whether `acceleration` etc. hold the rates of the current state.
    pub(crate) rates_current: bool,
    /// Whether the reference pair loops are used instead of the fast lane
    /// loops (tests compare the two).
    pub(crate) reference_loops: bool,
    /// Time spent so far.
    pub timings: Timings,
    search: NeighbourSearch<D>,
    lists: NeighbourLists,
    /// Scratch: sound speed per particle.
    sound_speed: Vec<f64>,
    /// Scratch of the fast pair loops.
    scratch: rates::Scratch<D>,
    /// Scratch of the incompressible solvers.
    incompressible: incompressible::Scratch<D>,
    /// The initial lattice of the fluid, for remeshing (empty when off).
    lattice: Vec<Vector<D>>,
    /// Ghosts (copies of other ranks' particles) after the owned particles,
    /// while a step's rates are computed; 0 otherwise.
    pub(crate) ghosts: usize,
    /// The whole particle set across ranks, which sizes the search's cells
    /// (`None`: this set is the whole).
    pub(crate) whole: Option<crate::neighbours::Whole<D>>,
    /// Scratch: the particles without lists (walls and ghosts).
    skip: Vec<bool>,
}

/// What one step did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepReport {
    /// Ids of fluid particles that left the open domain and were removed.
    pub removed: Vec<u64>,
}

impl<const D: usize> Model<D> {
    /// The scene's kernel at its support radius, normalised on the lattice
    /// ([`Model::lattice_normalisation`]).
    pub fn scaled_kernel<K: crate::kernels::Kernel>(&self, kernel: K) -> crate::kernels::ScaledKernel<K, D> {
        let (value, derivative) = self.lattice_normalisation;
        crate::kernels::ScaledKernel::normalised(kernel, self.support_radius, value, derivative)
    }

    /// The volume of a lattice particle, `dx^D` (m^D).
    pub fn particle_volume(&self) -> f64 {
        self.spacing.powi(D as i32)
    }
}

impl<const D: usize> Simulation<D> {
    /// The number of fluid particles.
    pub fn fluid_count(&self) -> usize {
        self.wall.iter().filter(|&&w| !w).count()
    }

    /// The number of wall particles.
    pub fn wall_count(&self) -> usize {
        self.wall.iter().filter(|&&w| w).count()
    }

    /// Advances by one step, up to `end_time` at most, and returns what happened.
    ///
    /// The step runs on a worker of the current rayon pool (called from
    /// outside the pool, the caller waits once per step rather than once per
    /// parallel loop).
    pub fn step(&mut self, end_time: f64) -> Result<StepReport, SimulationError> {
        rayon::scope(|_| self.step_in_pool(end_time, &mut OneRank))
    }

    /// [`step`](Self::step) with `ranks` the other ranks of a distributed run
    /// (on a worker of the pool for one rank, on the rank's own thread for several).
    pub(crate) fn step_in_pool(
        &mut self,
        end_time: f64,
        ranks: &mut dyn Ranks<D>,
    ) -> Result<StepReport, SimulationError> {
        if self.model.solver.is_incompressible() {
            return self.step_incompressible(end_time, ranks);
        }
        if !self.rates_current {
            self.compute_rates_with(ranks)?;
        }
        let start = Instant::now();
        let dt = self.next_dt(end_time, ranks);
        let dt = ranks.agree(dt)?;
        let (first, second) = kicks(self.model.integrator);
        self.kick(first * dt);
        self.kick_bodies(first * dt);
        self.timings.integrate += start.elapsed().as_secs_f64();
        self.advance_density_with(dt, ranks);
        let start = Instant::now();
        let report = self.drift(dt);
        self.drift_bodies(dt);
        ranks.agree(self.place_bodies(self.time + dt))?;
        self.timings.integrate += start.elapsed().as_secs_f64();
        self.compute_rates_with(ranks)?;
        let start = Instant::now();
        if second > 0.0 {
            self.kick(second * dt);
            self.kick_bodies(second * dt);
        }
        self.damp(dt);
        self.time += dt;
        self.step += 1;
        self.dt = dt;
        ranks.agree(self.check())?;
        self.timings.integrate += start.elapsed().as_secs_f64();
        if self.model.remesh_every > 0 && self.step.is_multiple_of(self.model.remesh_every) {
            let lattice = std::mem::take(&mut self.lattice);
            let result = self.remesh(&lattice, ranks);
            self.lattice = lattice;
            result?;
            return Ok(report);
        }
        if ranks.distributed() {
            // Each rank's particles are kept in (key, id) order as they migrate.
            return Ok(report);
        }
        if self.model.reorder_every > 0 && self.step.is_multiple_of(self.model.reorder_every) && self.reorder() {
            self.refresh_lists()?;
        }
        Ok(report)
    }

    /// The next step: the time-step limits for the current speeds and
    /// accelerations, cut to reach `end_time`; an error if it collapsed.
    fn next_dt(&self, end_time: f64, ranks: &dyn Ranks<D>) -> Result<f64, SimulationError> {
        let (max_speed, mut max_acceleration, culprit) = self.maxima(ranks);
        let c0 = self.model.eos.reference_sound_speed();
        if self.model.solver.is_incompressible() && max_speed > c0 {
            return Err(SimulationError::Runaway {
                step: self.step,
                time: self.time,
                id: self.particles.id.get(culprit).copied().unwrap_or(0),
                position: self.particles.position.get(culprit).map(|x| x.0.to_vec()).unwrap_or_default(),
                speed: max_speed,
                sound_speed: c0,
            });
        }
        if self.model.solver.is_incompressible() {
            // The pressure is implicit and the viscous forces are bounded by the
            // viscous limit: the force limit is on the body force.
            max_acceleration = self.model.gravity.norm();
        }
        let mut dt = self.model.time_step.dt(max_speed, max_acceleration);
        let floor = if end_time.is_finite() { end_time / crate::limits::MAX_STEPS } else { 0.0 };
        if !(dt > floor && self.time + dt > self.time) {
            let why = if dt > floor {
                "t + dt rounds to t".to_string()
            } else {
                format!("below end_time/10⁹ = {floor:.3e} s: more than 10⁹ steps to go")
            };
            let id = self.particles.id.get(culprit).copied().unwrap_or(0);
            let position = self.particles.position.get(culprit).map(|x| x.0.to_vec()).unwrap_or_default();
            return Err(SimulationError::TimeStepCollapsed {
                advice: self.model.time_step.limiting(max_speed, max_acceleration),
                step: self.step,
                time: self.time,
                dt,
                why,
                id,
                position,
                speed: max_speed,
                acceleration: max_acceleration,
            });
        }
        let remaining = end_time - self.time;
        if self.model.solver.is_incompressible() && remaining > 0.0 && remaining < 10.0 * dt {
            // The pressure of an incompressible step holds the density within it,
            // and the part that corrects a compression scales as 1/dt²: a sliver of a
            // last step would carry it magnified. The last ten steps share what
            // remains equally (each at least 0.9 of the limit).
            let steps = (remaining / dt).ceil().max(1.0);
            dt = remaining / steps;
        } else if remaining > 0.0 && remaining < dt {
            dt = remaining;
        }
        Ok(dt)
    }

    /// The largest fluid speed and acceleration, and the index of the particle
    /// that limits the step most (the fastest, or the most accelerated where
    /// the force limit is the tighter).
    fn maxima(&self, ranks: &dyn Ranks<D>) -> (f64, f64, usize) {
        let wall = &self.wall;
        // (|v|², index), (|a|², index); ties go to the lower index, so the
        // result does not depend on the threads.
        type Max = ((f64, usize), (f64, usize));
        let pick = |a: (f64, usize), b: (f64, usize)| if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) { b } else { a };
        // Moving walls count for the speed (still walls are at rest).
        let moving = !self.bodies.is_empty() || !self.model.open.inlets.is_empty();
        let ((v2, fastest), (a2, hardest)) = (0..self.particles.len())
            .into_par_iter()
            .filter(|&i| !wall[i] || moving)
            .map(|i| {
                let a2 = if wall[i] { 0.0 } else { self.acceleration[i].norm_squared() };
                ((self.particles.velocity[i].norm_squared(), i), (a2, i))
            })
            .reduce(|| ((0.0, 0), (0.0, 0)), |a: Max, b: Max| (pick(a.0, b.0), pick(a.1, b.1)));
        let mut squares = [v2, a2];
        ranks.max(&mut squares);
        let (speed, acceleration) = (squares[0].sqrt(), squares[1].sqrt());
        let ts = &self.model.time_step;
        let by_force = acceleration > 0.0
            && ts.force * (ts.spacing / acceleration).sqrt() < ts.cfl * ts.spacing / (ts.sound_speed + speed);
        (speed, acceleration, if by_force { hardest } else { fastest })
    }

    /// `v ← v + a·dt`, fluid only (but the fluid an outflow zone holds).
    fn kick(&mut self, dt: f64) {
        let (open, p) = (&self.model.open, &mut self.particles);
        p.velocity.par_iter_mut().zip(&p.position).zip(&self.acceleration).zip(&self.wall).for_each(
            |(((v, x), a), w)| {
                if !*w && open.outflow_at(*x).is_none() {
                    *v += *a * dt;
                }
            },
        );
    }

    /// The damping zones' relaxation of the fluid's velocities over `dt`.
    fn damp(&mut self, dt: f64) {
        let zones = &self.model.damping;
        if zones.is_empty() {
            return;
        }
        let p = &mut self.particles;
        p.velocity.par_iter_mut().zip(&p.position).zip(&self.wall).for_each(|((v, x), w)| {
            if !*w {
                *v *= zones.iter().map(|z| z.factor(*x, dt)).product::<f64>();
            }
        });
    }

    /// `x ← x + (v + v_xsph)·dt`, wrapped on periodic axes (the fluid an
    /// outflow zone holds moves at its velocity alone); then the open
    /// boundaries: fluid that leaves the domain on an open axis, enters a
    /// deletion zone or leaves an outflow zone is removed (those that left the
    /// domain are reported), and the inlets' buffers move on and feed the fluid.
    fn drift(&mut self, dt: f64) -> StepReport {
        let domain = self.domain;
        let (factor, h) = (self.model.shifting, self.model.smoothing_length);
        let open = &self.model.open;
        let p = &mut self.particles;
        let held: Vec<bool> = if open.outlets.is_empty() {
            Vec::new()
        } else {
            (0..p.len()).map(|i| !self.wall[i] && open.outflow_at(p.position[i]).is_some()).collect()
        };
        p.position
            .par_iter_mut()
            .enumerate()
            .zip(&p.velocity)
            .zip(&self.xsph)
            .zip(&self.concentration_gradient)
            .zip(&self.wall)
            .for_each(|(((((i, x), v), s), c), w)| {
                if *w {
                    return;
                }
                if held.get(i).copied().unwrap_or(false) {
                    *x = domain.wrap(*x + *v * dt);
                    return;
                }
                let shift = if factor > 0.0 { lind2012::shift(*c, factor, h, v.norm(), dt) } else { Vector::zeros() };
                *x = domain.wrap(*x + (*v + *s) * dt + shift);
            });
        let outside = |i: usize| p.position[i].is_finite() && !domain.contains(p.position[i]);
        let through_outlet = |i: usize| {
            let x = p.position[i];
            open.deletes(x) || (held.get(i).copied().unwrap_or(false) && open.outflow_at(x).is_none())
        };
        let leaving: Vec<usize> =
            (0..p.len()).filter(|&i| !self.wall[i] && (outside(i) || through_outlet(i))).collect();
        let ids: Vec<u64> = leaving.iter().filter(|&&i| outside(i)).map(|&i| p.id[i]).collect();
        if !leaving.is_empty() {
            let gone: Vec<u64> = leaving.iter().map(|&i| p.id[i]).collect();
            let mut keep = vec![true; p.len()];
            for &i in &leaving {
                keep[i] = false;
            }
            let order: Vec<usize> = (0..p.len()).filter(|&i| keep[i]).collect();
            self.select(&order);
            self.removed.extend(&gone);
        }
        self.advance_inlets(self.time, dt);
        self.feed();
        StepReport { removed: ids }
    }

    /// Moves every wall body to its pose at `t`: its particles' places,
    /// velocities and normals. An error if one would leave the domain.
    pub(crate) fn place_bodies(&mut self, t: f64) -> Result<(), SimulationError> {
        if !self.bodies.iter().any(|b| b.moves()) {
            return Ok(());
        }
        for body in &mut self.bodies {
            body.move_to(t);
        }
        let (bodies, domain) = (&self.bodies, self.domain);
        let p = &mut self.particles;
        let outside = (p.position.par_iter_mut(), p.velocity.par_iter_mut(), self.wall_normal.par_iter_mut())
            .into_par_iter()
            .zip(&p.id)
            .zip(&self.wall)
            .filter(|(_, w)| **w)
            .filter_map(|((x_v_n, &id), _)| {
                let (x, v, n) = x_v_n;
                let (b, k) = crate::bodies::owner_of(bodies, id)?;
                let body = &bodies[b];
                if !body.moves() {
                    return None;
                }
                let (place, velocity, normal) = body.particle(k);
                (*x, *v, *n) = (domain.wrap(place), velocity, normal);
                (!domain.contains(*x)).then(|| (id, body.name.clone(), x.0.to_vec()))
            })
            .min_by_key(|(id, _, _)| *id);
        match outside {
            Some((id, body, position)) => Err(SimulationError::BodyLeftDomain { time: t, body, id, position }),
            None => Ok(()),
        }
    }

    /// The floating bodies' rigid states, in the order of the scene's walls.
    pub fn floating(&self) -> impl Iterator<Item = &crate::bodies::Rigid<D>> {
        self.bodies.iter().filter_map(|b| match &b.kind {
            crate::bodies::BodyKind::Floating(rigid) => Some(rigid),
            _ => None,
        })
    }

    fn floating_mut(&mut self) -> impl Iterator<Item = &mut crate::bodies::Rigid<D>> {
        self.bodies.iter_mut().filter_map(|b| match &mut b.kind {
            crate::bodies::BodyKind::Floating(rigid) => Some(rigid),
            _ => None,
        })
    }

    /// The floating bodies take their new loads under gravity
    /// ([`Rigid::take_load`](crate::bodies::Rigid::take_load)).
    pub(crate) fn take_loads(&mut self) {
        let g = self.model.gravity;
        for body in &mut self.bodies {
            if let crate::bodies::BodyKind::Floating(rigid) = &mut body.kind {
                rigid.take_load(&body.load, g);
            }
        }
    }

    /// Kicks the floating bodies by the accelerations of their loads over
    /// `dt`; their particles take the new velocities (where they are).
    fn kick_bodies(&mut self, dt: f64) {
        let mut any = false;
        for body in &mut self.bodies {
            if let crate::bodies::BodyKind::Floating(rigid) = &mut body.kind {
                rigid.kick_taken(dt);
                any = true;
            }
        }
        if !any {
            return;
        }
        let (bodies, p) = (&self.bodies, &mut self.particles);
        p.velocity.par_iter_mut().zip(&p.id).zip(&self.wall).filter(|(_, w)| **w).for_each(|((v, &id), _)| {
            if let Some((b, k)) = crate::bodies::owner_of(bodies, id)
                && matches!(bodies[b].kind, crate::bodies::BodyKind::Floating(_))
            {
                *v = bodies[b].particle(k).1;
            }
        });
    }

    /// Drifts the floating bodies over `dt` (their particles follow in
    /// [`place_bodies`](Self::place_bodies)).
    fn drift_bodies(&mut self, dt: f64) {
        for body in &mut self.bodies {
            if let crate::bodies::BodyKind::Floating(rigid) = &mut body.kind {
                rigid.drift(dt);
            }
        }
    }

    /// Keeps particles `order[0], order[1], …` in that order, in every array.
    fn select(&mut self, order: &[usize]) {
        crate::fields::select(self, order);
    }

    /// Permutes every array along the search's z-order; returns whether
    /// anything moved (the neighbour lists then refer to the old order).
    fn reorder(&mut self) -> bool {
        let order = self.search.spatial_order();
        let moved = order.len() == self.particles.len() && order.iter().enumerate().any(|(k, &i)| k != i);
        if moved {
            self.select(&order);
        }
        moved
    }

    /// Refuses non-finite states and densities beyond the bound.
    fn check(&self) -> Result<(), SimulationError> {
        let p = &self.particles;
        let rho0 = self.model.rest_density;
        let bad = (0..p.len()).into_par_iter().find_first(|&i| {
            !self.wall[i] && (!p.position[i].is_finite() || !p.velocity[i].is_finite() || !p.density[i].is_finite())
        });
        if let Some(i) = bad {
            let (field, value) = if !p.position[i].is_finite() {
                ("position", format!("{:?}", p.position[i].0))
            } else if !p.velocity[i].is_finite() {
                ("velocity", format!("{:?}", p.velocity[i].0))
            } else {
                ("density", p.density[i].to_string())
            };
            return Err(SimulationError::NonFinite {
                step: self.step,
                time: self.time,
                id: p.id[i],
                field,
                value,
                position: p.position[i].0.to_vec(),
            });
        }
        let bound = self.model.max_density_error;
        let worst = (0..p.len())
            .into_par_iter()
            .filter(|&i| !self.wall[i])
            .map(|i| (self.density_error(p.density[i] / rho0), i))
            .reduce(|| (0.0, usize::MAX), |a, b| if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) { b } else { a });
        if worst.0 > bound {
            let i = worst.1;
            return Err(SimulationError::DensityError {
                step: self.step,
                time: self.time,
                id: p.id[i],
                position: p.position[i].0.to_vec(),
                error: p.density[i] / rho0 - 1.0,
                bound,
            });
        }
        Ok(())
    }

    /// The density error of a particle at `ρ/ρ₀ = ratio`: `|ratio − 1|` for
    /// WCSPH, the compression `max(ratio − 1, 0)` for the incompressible solvers.
    fn density_error(&self, ratio: f64) -> f64 {
        if self.model.solver.is_incompressible() { (ratio - 1.0).max(0.0) } else { (ratio - 1.0).abs() }
    }

    /// Totals over the fluid, each sum exact (the same bits whatever the
    /// order of the particles, the threads or the ranks).
    pub fn diagnostics(&self) -> Diagnostics<D> {
        let p = &self.particles;
        let g = self.model.gravity;
        let rho0 = self.model.rest_density;
        let fluid = || (0..p.len()).into_par_iter().filter(|&i| !self.wall[i]);
        let sum = |term: &(dyn Fn(usize) -> f64 + Sync)| par_exact_sum(fluid().map(term)).value();
        let error = |i: usize| self.density_error(p.density[i] / rho0);
        Diagnostics {
            time: self.time,
            dt: self.dt,
            kinetic_energy: sum(&|i| 0.5 * p.mass[i] * p.velocity[i].norm_squared()),
            potential_energy: sum(&|i| -p.mass[i] * g.dot(p.position[i])),
            momentum: Vector::from_fn(|k| sum(&|i| p.mass[i] * p.velocity[i][k])),
            momentum_scale: sum(&|i| p.mass[i] * p.velocity[i].norm()),
            max_density_error: fluid().map(error).reduce(|| 0.0, f64::max),
            mean_density_error: {
                let n = fluid().count();
                if n > 0 { sum(&error) / n as f64 } else { 0.0 }
            },
            pressure_iterations: self.solve_stats.pressure_iterations,
            divergence_iterations: self.solve_stats.divergence_iterations,
            fluid_particles: fluid().count(),
            fluid_mass: {
                let open = &self.model.open;
                sum(&|i| if open.outflow_at(p.position[i]).is_some() { 0.0 } else { p.mass[i] })
            },
            inflow: {
                let open = &self.model.open;
                let fluid_in = fluid().filter(|&i| open.came_in(p.id[i])).count();
                fluid_in + self.removed.iter().filter(|&&id| open.came_in(id)).count()
            },
            removed: self.removed.len(),
        }
    }

    /// The neighbour search method.
    pub fn search_method(&self) -> Method {
        self.search.method()
    }
}

/// The per-particle arrays of a simulation, once, for both borrows.
macro_rules! simulation_fields {
    ($sim:expr, $field:ident, $($r:tt)*) => {{
        // The incompressible solvers' warm starts are their state; WCSPH's are unused.
        let warm = if $sim.model.solver.is_incompressible() { Roles::STATE } else { Roles::TRAVELS };
        let p = $($r)* $sim.particles;
        vec![
            entry("position", Roles::STATE, $field::Vector($($r)* p.position)),
            entry("velocity", Roles::SHOWN, $field::Vector($($r)* p.velocity)),
            entry("acceleration", Roles::SHOWN, $field::Vector($($r)* $sim.acceleration)),
            entry("xsph", Roles::STATE, $field::Vector($($r)* $sim.xsph)),
            entry("concentration_gradient", Roles::STATE, $field::Vector($($r)* $sim.concentration_gradient)),
            entry("wall_normal", Roles::TRAVELS, $field::Vector($($r)* $sim.wall_normal)),
            entry("mass", Roles::SHOWN, $field::Scalar($($r)* p.mass)),
            entry("density", Roles::SHOWN, $field::Scalar($($r)* p.density)),
            entry("pressure", Roles::SHOWN, $field::Scalar($($r)* p.pressure)),
            entry("density_rate", Roles::STATE, $field::Scalar($($r)* $sim.density_rate)),
            entry("wall_depth", Roles::TRAVELS, $field::Scalar($($r)* $sim.wall_depth)),
            entry("pressure_stiffness", warm, $field::Scalar($($r)* $sim.pressure_stiffness)),
            entry("divergence_stiffness", warm, $field::Scalar($($r)* $sim.divergence_stiffness)),
            entry("id", Roles::SHOWN, $field::Integer($($r)* p.id)),
            entry("wall", Roles::FRAMES, $field::Flag($($r)* $sim.wall)),
        ]
    }};
}

/// Every per-particle array of the state (not the per-step scratch): what
/// reordering permutes, what travels with a particle to another rank, and,
/// by their roles, what checkpoints and frames hold. The wall particles'
/// normals and depths are the scene's geometry, rebuilt on a restart.
impl<const D: usize> PerParticle<D> for Simulation<D> {
    fn registry(&self) -> Vec<Entry<Field<'_, D>>> {
        simulation_fields!(self, Field, &)
    }

    fn registry_mut(&mut self) -> Vec<Entry<FieldMut<'_, D>>> {
        simulation_fields!(self, FieldMut, &mut)
    }

    fn positions(&self) -> &[Vector<D>] {
        &self.particles.position
    }

    fn ids(&self) -> &[u64] {
        &self.particles.id
    }
}

#[cfg(test)]
mod tests;
