//! The incompressible solvers: a pressure found each step so that the fluid
//! keeps its rest density, instead of one from an equation of state.
//!
//! One step, shared by the three methods:
//! ```text
//! [state: neighbours, ρ̂, S, viscous forces at x, v]
//!   ─► dt (CFL on the largest speed, force and viscous limits)
//!   ─► divergence solve: v ← v + dt a_p(k_v) with Dρ/Dt ≤ 0     (DFSPH only)
//!   ─► v* = v + dt (a_viscous + g)
//!   ─► density solve: v ← v* + dt a_p(k) with ρ(x + dt v) ≤ ρ₀
//!   ─► x ← x + dt v ─► neighbour search ─► ρ̂, S, viscous forces
//! ```
//! Each solve is a Jacobi iteration on the pressure field `k = ρ₀ p/ρ² ≥ 0`
//! (`passes`) that only raises pressures, as SPlisHSPlasH's solvers do: with
//! the residual `r_i` (the predicted compression),
//! `k_i ← k_i + ω max(r_i, 0)/(dt² S_i)`, where `−dt² S_i` is the residual's
//! derivative in `k_i` (a test checks it against a finite difference). The
//! largest eigenvalue of `S⁻¹A` is 2.1 on a lattice (Wendland C2,
//! `H = 2 dx`; measured by a test), so Jacobi converges only for
//! `ω < 2/2.1 = 0.95`: DFSPH's `ω = 1` diverges for this operator (slowly
//! enough that a few iterations hide it, not in a tank at rest), so DFSPH
//! takes `ω = 0.9`; IISPH and PCISPH keep their papers' `ω = ½`. Pressure
//! modes that produce no force (a checkerboard) are in the operator's null
//! space; a warm start below 1 keeps them from accumulating over the steps.
//! The methods differ in the residual, the diagonal, `ω` and the starting
//! guess:
//!
//! | method | residual | diagonal | ω | start |
//! |---|---|---|---|---|
//! | DFSPH ([`bender2017`]) | `ρ̂ + dt ∇·u − 1`; divergence solve `dt ∇·u` | `S_i` | 0.9 | half the last step's `k dt²` |
//! | IISPH ([`ihmsen2014`]) | `ρ̂ + dt ∇·u − 1` | `S_i` | ½ | half the last step's `k dt²` |
//! | PCISPH ([`solenthaler2009`]) | `ρ̂(x + dt u) − 1`, by summation | `S` of a full lattice neighbourhood | ½ | zero |
//!
//! The solve stops when the mean of `max(r_i, 0)` over the fluid is below the
//! tolerance and at least `min_iterations` were taken, or after
//! `max_iterations` (the step is then taken anyway and counted in
//! [`SolveStats::unconverged`]). Walls are the scene's wall particles, each
//! of volume `V = dx^D` (the lattice cell it fills: the walls are as deep as
//! the support, so the Akinci et al. 2012 volume `1/Σ_b W` that makes up for
//! a single layer is not needed), with pressure mirrored from the fluid
//! particle (`k_b = k_i`, continued hydrostatically) and their own velocity
//! in the divergence (a moving wall's, an inlet buffer's). The fluid in an
//! outflow zone starts each step from the velocity of the fluid at the
//! zone's entry (found before the first pass, instead of its viscous and
//! body forces) and each density solve from the zone's pressure, so the zone
//! holds its pressure wherever it is not compressed; the solves still correct
//! its compression, which a velocity imposed for the many steps slow fluid
//! near a wall spends in the zone would let grow. A floating body
//! moves inside the solves: each iteration gives its particles the velocity
//! the current pressure's load gives the body ([`coupling`]).

pub mod bender2017;
pub mod coupling;
pub mod ihmsen2014;
mod passes;
pub mod solenthaler2009;

use super::lanes::LaneViscosity;
use super::{OneRank, Ranks, Simulation, SimulationError, StepReport};
use crate::fields::FieldMut;
use crate::kernels::{Kernel, KernelVisitor};
use crate::math::Vector;
use crate::neighbours::NeighbourLists;
use crate::physics::pressure::SolverMethod;
use crate::physics::viscosity::{Viscosity, morris1997};
use coupling::Coupling;
use passes::{First, PairRowMut, PairTable, Pass, PassInputs, PassModel};
use rayon::prelude::*;
use std::time::Instant;

/// The settings of the iterative solves, from the scene's `[solver]` table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveSettings {
    /// Mean compression the density solve leaves (a fraction).
    pub density_tolerance: f64,
    /// Mean density change per step the divergence solve leaves (a fraction).
    pub divergence_tolerance: f64,
    /// Iterations the density solve takes at least (the divergence solve one).
    pub min_iterations: u32,
    /// Iterations each solve takes at most.
    pub max_iterations: u32,
    /// The largest eigenvalue of the solves' operator on the particle
    /// lattice ([`lattice_eigenvalue`]), which bounds the relaxation (0: not found).
    pub lattice_eigenvalue: f64,
}

/// How one solve iterates: the method's choices (see the [module table](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iteration {
    /// Relaxation `ω` of the Jacobi update.
    pub relaxation: f64,
    /// The start: this factor times the last step's field.
    pub warm_start: f64,
    /// The residual is the compression at predicted positions by summation
    /// (PCISPH), not the one predicted from the velocity divergence.
    pub predicted_positions: bool,
    /// The diagonal is that of a full lattice neighbourhood (PCISPH's `δ`),
    /// not each particle's own.
    pub prototype_diagonal: bool,
}

/// The largest eigenvalue of the solves' operator `S⁻¹A` on the particle
/// lattice of `D` dimensions at `H = ratio·dx`, from its Fourier symbol.
///
/// On the lattice `Σ_j ∇W_ij = 0`, so a pressure mode `k = e^{iq·x}` makes
/// the compression `dt² |g(q)|² k` with `g(q) = Σ_j sin(q·d_j) ∇W(d_j)` over
/// the lattice offsets `d_j`, and the diagonal is `S = Σ_j |∇W(d_j)|²` (the
/// volumes cancel): `λ(q) = |g(q)|²/S`, here maximised over a grid of the
/// Brillouin zone `[0, π/dx]^D` (the symbol is even in every component of
/// `q`). Jacobi with relaxation `ω` converges where `ω λ_max < 2`; it is 2.1
/// in 2D and 2.5 in 3D at `H = 2 dx`, measured on the solves' own passes by
/// a test.
pub fn lattice_eigenvalue<const D: usize>(kernel: impl Kernel, ratio: f64) -> f64 {
    let reach = ratio.ceil() as i64;
    let side = 2 * reach + 1;
    let mut offsets: Vec<(Vector<D>, Vector<D>)> = Vec::new();
    for flat in 0..side.pow(D as u32) {
        let mut rest = flat;
        let d = Vector::<D>::from_fn(|_| {
            let n = (rest % side - reach) as f64;
            rest /= side;
            n
        });
        let r = d.norm();
        if r > 0.0 && r < ratio {
            offsets.push((d, d * (kernel.dw_dr::<D>(r, ratio) / r)));
        }
    }
    let diagonal: f64 = offsets.iter().map(|(_, g)| g.norm_squared()).sum();
    if diagonal <= 0.0 {
        return 0.0;
    }
    // Enough points per axis to resolve the symbol's peak (a trigonometric
    // polynomial of degree `reach`), with the wavelengths of 2, 3, 4, 6 and
    // 8 spacings among them.
    let points: usize = match D {
        1 => 241,
        2 => 49,
        _ => 25,
    };
    let mut largest = 0.0f64;
    for flat in 0..points.pow(D as u32) {
        let mut rest = flat;
        let q = Vector::<D>::from_fn(|_| {
            let n = rest % points;
            rest /= points;
            std::f64::consts::PI * n as f64 / (points - 1) as f64
        });
        let g = offsets.iter().fold(Vector::<D>::zeros(), |g, (d, grad)| g + *grad * q.dot(*d).sin());
        largest = largest.max(g.norm_squared() / diagonal);
    }
    largest
}

/// The largest `ω λ_max` a solve relaxes with: 5% from the limit 2 of
/// convergence.
pub const RELAXATION_MARGIN: f64 = 1.9;

/// Iterations and errors of the solves.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveStats {
    /// Density-solve iterations of the last step.
    pub pressure_iterations: u32,
    /// Divergence-solve iterations of the last step.
    pub divergence_iterations: u32,
    /// The density solve's mean compression at its end, last step (fraction).
    pub density_error: f64,
    /// Steps taken with these solvers.
    pub steps: u64,
    /// Density-solve iterations over all steps.
    pub total_pressure_iterations: u64,
    /// Divergence-solve iterations over all steps.
    pub total_divergence_iterations: u64,
    /// Solves that stopped at `max_iterations` above the tolerance.
    pub unconverged: u64,
}

/// Per-particle scratch of the solvers.
#[derive(Clone, Debug, Default)]
pub(crate) struct Scratch<const D: usize> {
    /// `ρ̂` at the current positions.
    density_ratio: Vec<f64>,
    /// `S_i`.
    diagonal: Vec<f64>,
    /// `Σ_j V_j v_ij·∇W_ij` at the current positions and velocities (1/s).
    divergence: Vec<f64>,
    /// Velocities with walls zero.
    velocity: Vec<Vector<D>>,
    /// The velocities of the last pressure pass.
    trial: Vec<Vector<D>>,
    /// The base velocities of a solve.
    base: Vec<Vector<D>>,
    /// Predicted positions (PCISPH).
    predicted: Vec<Vector<D>>,
    /// Residuals.
    residual: Vec<f64>,
    /// `V = m/ρ₀`.
    volume: Vec<f64>,
    /// 1 for fluid, 0 for walls.
    fluid: Vec<f64>,
    /// The pairs' `V_j ∇W_ij`, found by the first pass.
    pairs: PairTable<D>,
}

/// The mean of `max(r, 0)` over the fluid of every rank, its sum exact (the
/// same bits whatever the order of the terms and the ranks that hold them).
fn mean_compression<const D: usize>(residual: &[f64], wall: &[bool], ranks: &dyn Ranks<D>) -> f64 {
    let fluid = || residual.par_iter().zip(wall).filter(|(_, w)| !**w);
    let mut count = [fluid().count() as u64];
    let mut sum = [crate::comm::par_exact_sum(fluid().map(|(r, _)| r.max(0.0)))];
    ranks.sum(&mut sum, &mut count);
    if count[0] == 0 { 0.0 } else { sum[0].value() / count[0] as f64 }
}

/// The method's iteration, for the density solve.
fn iteration(method: SolverMethod) -> Iteration {
    match method {
        SolverMethod::Iisph => ihmsen2014::ITERATION,
        SolverMethod::Pcisph => solenthaler2009::ITERATION,
        _ => bender2017::DENSITY_ITERATION,
    }
}

/// The first pass for fluid particle `i`, filling its row of the pair table.
struct FirstPass<'a, K: Kernel, const D: usize> {
    model: &'a PassModel<K, D>,
    lists: &'a NeighbourLists,
    inputs: &'a PassInputs<'a, D>,
    i: usize,
    row: PairRowMut<'a, D>,
}
impl<K: Kernel, const D: usize> crate::simd::LaneWork for FirstPass<'_, K, D> {
    type Output = First<D>;
    #[inline(always)]
    fn run(self) -> First<D> {
        passes::first(self.model, self.i, self.lists.neighbours(self.i), self.inputs, self.row)
    }
}

/// [`PressurePass`] on the pair table: the iterations' fast path.
struct TablePressurePass<'a, const D: usize> {
    lists: &'a NeighbourLists,
    pairs: &'a PairTable<D>,
    fluid: &'a [f64],
    wall_rise: f64,
    stiffness: &'a [f64],
    base: &'a [Vector<D>],
    dt: f64,
}
impl<const D: usize> Pass for TablePressurePass<'_, D> {
    type Output = Vector<D>;
    #[inline(always)]
    fn run(&self, i: usize) -> Vector<D> {
        let (neighbours, row) = (self.lists.neighbours(i), self.pairs.row(i));
        passes::pressure_from_table(
            i,
            neighbours,
            row,
            self.fluid,
            self.wall_rise,
            self.stiffness,
            self.base[i],
            self.dt,
        )
    }
}

/// [`DivergencePass`] on the pair table: the iterations' fast path.
struct TableDivergencePass<'a, const D: usize>(&'a NeighbourLists, &'a PairTable<D>, &'a [Vector<D>]);
impl<const D: usize> Pass for TableDivergencePass<'_, D> {
    type Output = f64;
    #[inline(always)]
    fn run(&self, i: usize) -> f64 {
        passes::divergence_from_table(i, self.0.neighbours(i), self.1.row(i), self.2)
    }
}

#[cfg(test)]
struct PressurePass<'a, K: Kernel, const D: usize> {
    model: &'a PassModel<K, D>,
    lists: &'a NeighbourLists,
    inputs: &'a PassInputs<'a, D>,
    stiffness: &'a [f64],
    base: &'a [Vector<D>],
    dt: f64,
}
#[cfg(test)]
impl<K: Kernel, const D: usize> Pass for PressurePass<'_, K, D> {
    type Output = Vector<D>;
    #[inline(always)]
    fn run(&self, i: usize) -> Vector<D> {
        passes::pressure(self.model, i, self.lists.neighbours(i), self.inputs, self.stiffness, self.base[i], self.dt)
    }
}

#[cfg(test)]
struct DivergencePass<'a, K: Kernel, const D: usize>(
    &'a PassModel<K, D>,
    &'a NeighbourLists,
    &'a PassInputs<'a, D>,
    &'a [Vector<D>],
);
#[cfg(test)]
impl<K: Kernel, const D: usize> Pass for DivergencePass<'_, K, D> {
    type Output = f64;
    #[inline(always)]
    fn run(&self, i: usize) -> f64 {
        passes::divergence(self.0, i, self.1.neighbours(i), self.2, self.3)
    }
}

struct DensityPass<'a, K: Kernel, const D: usize>(
    &'a PassModel<K, D>,
    &'a NeighbourLists,
    &'a PassInputs<'a, D>,
    &'a [Vector<D>],
);
impl<K: Kernel, const D: usize> Pass for DensityPass<'_, K, D> {
    type Output = f64;
    #[inline(always)]
    fn run(&self, i: usize) -> f64 {
        passes::density_at(self.0, i, self.1.neighbours(i), self.2, self.3)
    }
}

/// Runs `pass` for every fluid particle `i` into `out[i]` (walls get `at_wall(i)`).
fn for_fluid<P: Pass>(pass: &P, wall: &[bool], out: &mut [P::Output], at_wall: impl Fn(usize) -> P::Output + Sync) {
    out.par_iter_mut().enumerate().with_min_len(64).for_each(|(i, o)| {
        *o = if wall[i] { at_wall(i) } else { passes::run(pass, i) };
    });
}

/// Which solve a residual belongs to.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Target {
    /// `ρ̂ ≤ 1` after the step.
    Density,
    /// `Dρ̂/Dt ≤ 0` where the fluid is at its rest density.
    Divergence,
}

/// The whole-step visitor.
struct StepPass<'a, 'r, const D: usize>(&'a mut Simulation<D>, f64, &'a mut (dyn Ranks<D> + 'r));
impl<const D: usize> KernelVisitor for StepPass<'_, '_, D> {
    type Output = Result<StepReport, SimulationError>;
    fn visit<K: Kernel>(self, kernel: K) -> Self::Output {
        self.0.incompressible_step(kernel, self.1, self.2)
    }
}

struct RatesPass<'a, 'r, const D: usize>(&'a mut Simulation<D>, &'a mut (dyn Ranks<D> + 'r));
impl<const D: usize> KernelVisitor for RatesPass<'_, '_, D> {
    type Output = ();
    fn visit<K: Kernel>(self, kernel: K) {
        // The outflow zones carry the velocity upstream into them, before the
        // first pass, whose viscous forces see it: a step's rates are then a
        // function of its state.
        self.0.extend_into_outflow(kernel, self.1);
        self.0.incompressible_first_pass(kernel);
    }
}

impl<const D: usize> Simulation<D> {
    fn pass_model<K: Kernel>(&self, kernel: K) -> PassModel<K, D> {
        let m = &self.model;
        let viscosity = match m.viscosity {
            Viscosity::Artificial { alpha, beta } => LaneViscosity::Artificial(alpha, beta),
            Viscosity::Morris { dynamic_viscosity } => LaneViscosity::Morris(dynamic_viscosity),
            // The scene refuses Müller's viscosity with these solvers.
            Viscosity::None | Viscosity::Muller { .. } => LaneViscosity::None,
        };
        PassModel {
            kernel: m.scaled_kernel(kernel),
            domain: self.domain,
            h: m.smoothing_length,
            viscosity,
            sound_speed: m.eos.reference_sound_speed(),
            rest_density: m.rest_density,
            morris_regulariser: morris1997::regulariser(kernel, m.smoothing_length),
            no_slip: m.no_slip,
            closest_wall: 0.5 * m.spacing,
            gravity: m.gravity,
        }
    }

    /// Search, then densities, diagonals, divergences and the non-pressure
    /// accelerations (into `acceleration`) at the current state; pressures
    /// from the last solve's `k`.
    pub(crate) fn incompressible_rates(&mut self) -> Result<(), SimulationError> {
        self.incompressible_rates_with(&mut OneRank)
    }

    /// [`incompressible_rates`](Self::incompressible_rates) of the owned
    /// particles of a distributed run, with ghosts that leave at the end
    /// (to come back in the same order for the next step's solves).
    pub(crate) fn incompressible_rates_with(&mut self, ranks: &mut dyn Ranks<D>) -> Result<(), SimulationError> {
        self.attach_and_list(ranks)?;
        let kernel = self.model.kernel;
        kernel.visit(RatesPass(self, ranks));
        ranks.detach_ghosts(self);
        self.rates_current = true;
        Ok(())
    }

    /// One step of the scene's incompressible solver.
    pub(crate) fn step_incompressible(
        &mut self,
        end_time: f64,
        ranks: &mut dyn Ranks<D>,
    ) -> Result<StepReport, SimulationError> {
        let kernel = self.model.kernel;
        kernel.visit(StepPass(self, end_time, ranks))
    }

    fn fill_inputs(&mut self) {
        let n = self.particles.len();
        let (p, wall, rho0) = (&self.particles, &self.wall, self.model.rest_density);
        let s = &mut self.incompressible;
        s.velocity.clear();
        // Walls carry their own velocity (zero for still walls).
        s.velocity.par_extend(p.velocity.par_iter().copied());
        s.volume.clear();
        s.volume.par_extend(p.mass.par_iter().map(|&m| m / rho0));
        s.fluid.clear();
        s.fluid.par_extend(wall.par_iter().map(|&w| if w { 0.0 } else { 1.0 }));
        for v in [&mut s.density_ratio, &mut s.diagonal, &mut s.divergence, &mut s.residual] {
            v.resize(n, 0.0);
        }
        for v in [&mut s.trial, &mut s.base, &mut s.predicted] {
            v.resize(n, Vector::zeros());
        }
        self.pressure_stiffness.resize(n, 0.0);
        self.divergence_stiffness.resize(n, 0.0);
    }

    fn incompressible_first_pass<K: Kernel>(&mut self, kernel: K) {
        let start = Instant::now();
        let n = self.particles.len();
        // Walls fill their lattice cell: mass ρ₀ V.
        let wall_mass = self.model.rest_density * self.model.particle_volume();
        for i in (0..n).filter(|&i| self.wall[i]) {
            self.particles.mass[i] = wall_mass;
        }
        self.fill_inputs();
        let model = self.pass_model(kernel);
        let s = &mut self.incompressible;
        let inputs = PassInputs {
            position: &self.particles.position,
            velocity: &s.velocity,
            volume: &s.volume,
            fluid: &s.fluid,
            wall_normal: &self.wall_normal,
            wall_depth: &self.wall_depth,
        };
        s.pairs.resize(&self.lists);
        let mut blocks = s.pairs.rows_mut();
        let mut out = vec![First::<D>::default(); n];
        let (lists, wall) = (&self.lists, &self.wall);
        // Ghosts are computed by their owners.
        let owned = n - self.ghosts;
        out.par_chunks_mut(passes::TABLE_BLOCK).zip(blocks.par_iter_mut()).for_each(|(out, (first, rows))| {
            for ((o, row), i) in out.iter_mut().zip(rows.drain(..)).zip(*first..) {
                *o = if wall[i] || i >= owned {
                    First { density_ratio: 1.0, ..Default::default() }
                } else {
                    crate::simd::vectorised(FirstPass { model: &model, lists, inputs: &inputs, i, row })
                };
            }
        });
        drop(blocks);
        let g = self.model.gravity;
        let rho0 = self.model.rest_density;
        let s = &mut self.incompressible;
        let p = &mut self.particles;
        let k = &self.pressure_stiffness;
        (
            &mut s.density_ratio,
            &mut s.diagonal,
            &mut s.divergence,
            &mut self.acceleration,
            &mut p.density,
            &mut p.pressure,
        )
            .into_par_iter()
            .zip(&out)
            .zip(&self.wall)
            .enumerate()
            .for_each(|(i, (((rho, diag, div, a, density, pressure), f), &is_wall))| {
                *rho = f.density_ratio;
                *diag = f.diagonal;
                *div = f.divergence;
                *a = if is_wall { Vector::zeros() } else { f.viscous + g };
                *density = rho0 * f.density_ratio;
                // p = k ρ²/ρ₀.
                *pressure = if is_wall { 0.0 } else { k[i] * rho0 * f.density_ratio * f.density_ratio };
            });
        self.timings.density += start.elapsed().as_secs_f64();
    }

    fn incompressible_step<K: Kernel>(
        &mut self,
        kernel: K,
        end_time: f64,
        ranks: &mut dyn Ranks<D>,
    ) -> Result<StepReport, SimulationError> {
        if !self.rates_current {
            self.incompressible_rates_with(ranks)?;
        }
        let dt = self.next_dt(end_time, ranks);
        let dt = ranks.agree(dt)?;
        // The ghosts of the rates come back, with their owners' warm starts.
        ranks.attach_ghosts(self, false);
        let viscous_loads = self.viscous_loads(kernel, ranks);
        let method = self.model.solver;
        let settings = self.model.solve;
        self.solve_stats.divergence_iterations = 0;
        if method == SolverMethod::Dfsph {
            let start = Instant::now();
            let (iterations, _) =
                self.solve(kernel, dt, Target::Divergence, bender2017::DIVERGENCE_ITERATION, settings, &[], ranks);
            self.solve_stats.divergence_iterations = iterations;
            self.timings.divergence_solve += start.elapsed().as_secs_f64();
        }
        let start = Instant::now();
        // v* = v + dt (a_viscous + g), but for the outflow zones' fluid.
        self.kick(dt);
        self.timings.integrate += start.elapsed().as_secs_f64();
        let start = Instant::now();
        // The floating bodies move with the pressure of the solve (`coupling`).
        let (iterations, error) =
            self.solve(kernel, dt, Target::Density, iteration(method), settings, &viscous_loads, ranks);
        let pressure_loads = self.pressure_loads(kernel, ranks);
        ranks.detach_ghosts(self);
        for ((body, viscous), pressure) in self.bodies.iter_mut().zip(viscous_loads).zip(pressure_loads) {
            body.load = crate::bodies::Load {
                force: viscous.force + pressure.force,
                torque: std::array::from_fn(|k| viscous.torque[k] + pressure.torque[k]),
            };
        }
        let stats = &mut self.solve_stats;
        stats.pressure_iterations = iterations;
        stats.density_error = error;
        stats.steps += 1;
        stats.total_pressure_iterations += iterations as u64;
        stats.total_divergence_iterations += stats.divergence_iterations as u64;
        self.timings.pressure_solve += start.elapsed().as_secs_f64();
        let start = Instant::now();
        let report = self.drift(dt);
        self.drift_bodies(dt);
        ranks.agree(self.place_bodies(self.time + dt))?;
        self.damp(dt);
        self.time += dt;
        self.step += 1;
        self.dt = dt;
        self.timings.integrate += start.elapsed().as_secs_f64();
        self.incompressible_rates_with(ranks)?;
        let start = Instant::now();
        ranks.agree(self.check())?;
        self.timings.integrate += start.elapsed().as_secs_f64();
        if !ranks.distributed()
            && self.model.reorder_every > 0
            && self.step.is_multiple_of(self.model.reorder_every)
            && self.reorder()
        {
            // The per-particle fields of the state, in the new order.
            self.incompressible_rates()?;
        }
        Ok(report)
    }

    /// The passes' inputs from the state and the last [`fill_inputs`](Self::fill_inputs).
    fn pass_inputs(&self) -> PassInputs<'_, D> {
        let s = &self.incompressible;
        PassInputs {
            position: &self.particles.position,
            velocity: &s.velocity,
            volume: &s.volume,
            fluid: &s.fluid,
            wall_normal: &self.wall_normal,
            wall_depth: &self.wall_depth,
        }
    }

    /// The viscous part of the bodies' loads, at the velocities of the step's
    /// start (those of the first pass).
    fn viscous_loads<K: Kernel>(&mut self, kernel: K, ranks: &mut dyn Ranks<D>) -> Vec<crate::bodies::Load<D>> {
        if self.bodies.is_empty() {
            return Vec::new();
        }
        self.fill_inputs();
        let model = self.pass_model(kernel);
        let inputs = self.pass_inputs();
        super::loads::sum_loads(self, ranks, |i, j| passes::viscous(&model, i, &[j as u32], &inputs))
    }

    /// The pressure part of the bodies' loads: the solves' pressure terms
    /// between the fluid and the bodies' particles (with DFSPH, those of the
    /// divergence solve too, whose impulse the fluid also took).
    fn pressure_loads<K: Kernel>(&mut self, kernel: K, ranks: &mut dyn Ranks<D>) -> Vec<crate::bodies::Load<D>> {
        if self.bodies.is_empty() {
            return Vec::new();
        }
        let density_model = self.pass_model(kernel);
        let mut divergence_model = self.pass_model(kernel);
        divergence_model.gravity = Vector::zeros();
        let dfsph = self.model.solver == SolverMethod::Dfsph;
        let inputs = self.pass_inputs();
        let (k, k_divergence) = (&self.pressure_stiffness, &self.divergence_stiffness);
        super::loads::sum_loads(self, ranks, |i, j| {
            let pair = [j as u32];
            let mut a = passes::pressure(&density_model, i, &pair, &inputs, k, Vector::zeros(), 1.0);
            if dfsph {
                a += passes::pressure(&divergence_model, i, &pair, &inputs, k_divergence, Vector::zeros(), 1.0);
            }
            a
        })
    }

    /// The Jacobi relaxation of `how` for this scene: the method's, or less
    /// where the lattice's largest eigenvalue would make it diverge.
    pub(crate) fn relaxation(&self, how: Iteration) -> f64 {
        let lambda = self.model.solve.lattice_eigenvalue;
        if lambda > 0.0 { how.relaxation.min(RELAXATION_MARGIN / lambda) } else { how.relaxation }
    }

    /// One projected Jacobi solve; the velocities become those of its last
    /// iterate, and the floating bodies', under `other_loads` (per body,
    /// none if empty) besides the solve's pressure, those of its last
    /// pressure ([`coupling`]). Returns the iterations taken and the final
    /// mean compression.
    #[allow(clippy::too_many_arguments)]
    fn solve<K: Kernel>(
        &mut self,
        kernel: K,
        dt: f64,
        target: Target,
        how: Iteration,
        settings: SolveSettings,
        other_loads: &[crate::bodies::Load<D>],
        ranks: &mut dyn Ranks<D>,
    ) -> (u32, f64) {
        self.fill_inputs();
        let n = self.particles.len();
        // Owned particles first, then ghosts, which their owners compute.
        let owned = n - self.ghosts;
        let mut model = self.pass_model(kernel);
        // The divergence solve's field is no physical pressure: walls mirror it
        // without the hydrostatic rise.
        let wall_rise = if target == Target::Divergence { 0.0 } else { 1.0 };
        if target == Target::Divergence {
            model.gravity = Vector::zeros();
        }
        let (tolerance, min_iterations) = match target {
            Target::Density => (settings.density_tolerance, settings.min_iterations),
            Target::Divergence => (settings.divergence_tolerance, 1),
        };
        let mut k = match target {
            Target::Density => std::mem::take(&mut self.pressure_stiffness),
            Target::Divergence => std::mem::take(&mut self.divergence_stiffness),
        };
        // The warm start keeps the impulse k·dt² of the last step (as
        // SPlisHSPlasH does): after a short step the pressure that corrected a
        // compression within it is not carried into a long one.
        let ratio = if self.dt > 0.0 { self.dt / dt } else { 1.0 };
        let warm = how.warm_start * ratio * ratio;
        k.par_iter_mut().for_each(|k| *k *= warm);
        // The outflow zones' fluid starts from the zone's pressure, which the
        // iterations only raise where the zone is compressed.
        let open = &self.model.open;
        if open.has_outflow() && target == Target::Density {
            let rho0 = self.model.rest_density;
            k.par_iter_mut().zip(&self.particles.position).zip(&self.wall).for_each(|((k, x), &w)| {
                if let Some(outlet) = open.outflow_at(*x).filter(|_| !w) {
                    *k = k.max(outlet.pressure / rho0);
                }
            });
        }
        let prototype = if how.prototype_diagonal {
            solenthaler2009::prototype_diagonal(&model.kernel, self.model.spacing)
        } else {
            0.0
        };
        let relaxation = self.relaxation(how);
        let body_gravity = if target == Target::Divergence { Vector::zeros() } else { self.model.gravity };
        let mut coupling = Coupling::new(self, other_loads, body_gravity);
        let s = &mut self.incompressible;
        s.base.clear();
        s.base.extend_from_slice(&self.particles.velocity);
        let wall = &self.wall;
        let surface = 1.0 - settings.density_tolerance;
        let mut iterations = 0;
        let error = loop {
            if let Some(coupling) = &mut coupling {
                let inputs = PassInputs {
                    position: &self.particles.position,
                    velocity: &s.velocity,
                    volume: &s.volume,
                    fluid: &s.fluid,
                    wall_normal: &self.wall_normal,
                    wall_depth: &self.wall_depth,
                };
                let loads = coupling.loads((&self.bodies, &self.particles, self.domain), ranks, |i, j| {
                    passes::pressure(&model, i, &[j as u32], &inputs, &k, Vector::zeros(), 1.0)
                });
                coupling.follow(&loads, dt, &self.particles.position, &mut s.velocity);
            }
            let inputs = PassInputs {
                position: &self.particles.position,
                velocity: &s.velocity,
                volume: &s.volume,
                fluid: &s.fluid,
                wall_normal: &self.wall_normal,
                wall_depth: &self.wall_depth,
            };
            let pressure = TablePressurePass {
                lists: &self.lists,
                pairs: &s.pairs,
                fluid: &s.fluid,
                wall_rise,
                stiffness: &k,
                base: &s.base,
                dt,
            };
            let velocity = &s.velocity;
            for_fluid(&pressure, wall, &mut s.trial[..owned], |i| velocity[i]);
            ranks.share_field(FieldMut::Vector(&mut s.trial));
            if how.predicted_positions {
                let (x, domain) = (&self.particles.position, self.domain);
                s.predicted.par_iter_mut().enumerate().for_each(|(i, y)| {
                    *y = if wall[i] { x[i] } else { domain.wrap(x[i] + s.trial[i] * dt) };
                });
                // Floating bodies move with their velocity of this pressure.
                for &(i, _) in coupling.iter().flat_map(|c| &c.particles) {
                    s.predicted[i] = domain.wrap(x[i] + s.trial[i] * dt);
                }
                let density = DensityPass(&model, &self.lists, &inputs, &s.predicted);
                for_fluid(&density, wall, &mut s.residual[..owned], |_| 0.0);
                s.residual[..owned].par_iter_mut().for_each(|r| *r -= 1.0);
            } else {
                let divergence = TableDivergencePass(&self.lists, &s.pairs, &s.trial);
                for_fluid(&divergence, wall, &mut s.residual[..owned], |_| 0.0);
                let (rho, residual) = (&s.density_ratio, &mut s.residual[..owned]);
                residual.par_iter_mut().enumerate().for_each(|(i, r)| {
                    *r = match target {
                        Target::Density => rho[i] + dt * *r - 1.0,
                        // Below the rest density (a free surface) the fluid may compress.
                        Target::Divergence if rho[i] < surface => (dt * *r).min(0.0),
                        Target::Divergence => dt * *r,
                    };
                });
            }
            let error = mean_compression(&s.residual[..owned], &wall[..owned], ranks);
            if (error <= tolerance && iterations >= min_iterations) || iterations >= settings.max_iterations {
                break error;
            }
            let (diagonal, residual) = (&s.diagonal, &s.residual);
            let scale = relaxation / (dt * dt);
            k[..owned].par_iter_mut().enumerate().for_each(|(i, k)| {
                let d = if how.prototype_diagonal { prototype } else { diagonal[i] };
                // Only compressed particles raise their pressure.
                if !wall[i] && d > 0.0 {
                    *k += scale * residual[i].max(0.0) / d;
                }
            });
            ranks.share_field(FieldMut::Scalar(&mut k));
            iterations += 1;
        };
        if error > tolerance {
            self.solve_stats.unconverged += 1;
        }
        let (p, wall) = (&mut self.particles, &self.wall);
        p.velocity.par_iter_mut().zip(&s.trial).zip(wall).for_each(|((v, u), &w)| {
            if !w {
                *v = *u;
            }
        });
        debug_assert_eq!(k.len(), n);
        match target {
            Target::Density => self.pressure_stiffness = k,
            Target::Divergence => self.divergence_stiffness = k,
        }
        if let Some(coupling) = coupling {
            coupling.finish(self);
        }
        (iterations, error)
    }
}

#[cfg(test)]
mod tests;
