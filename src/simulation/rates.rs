//! The rates of one state: neighbour search, densities, pressures, the wall
//! condition, then accelerations, density rates and XSPH corrections, in one
//! pass over each fluid particle's neighbours.

use super::lanes::{self, LaneInputs, LaneModel, LaneViscosity};
use super::{Model, Ranks, Simulation, SimulationError};
use crate::kernels::muller::{Spiky, Viscosity as ViscosityKernel};
use crate::kernels::{Kernel, KernelVisitor, ScaledKernel};
use crate::math::Vector;
use crate::particles::Particles;
use crate::physics::adami2012::{self, WallSums};
use crate::physics::density::DensityMethod;
use crate::physics::pair::Pair;
use crate::physics::pressure::Pressure;
use crate::physics::viscosity::{Viscosity, morris1997};
use crate::physics::{continuity, density, gravity, lind2012, molteni_colagrossi2009, xsph};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

impl<const D: usize> Simulation<D> {
    /// Recomputes every rate for the current positions, velocities and densities.
    #[cfg(test)]
    pub(crate) fn compute_rates(&mut self) -> Result<(), SimulationError> {
        self.compute_rates_with(&mut super::OneRank)
    }

    /// [`compute_rates`](Self::compute_rates) of the owned particles of a
    /// distributed run: particles go to their owners and ghosts arrive
    /// before the search, the owners' densities and wall states reach the
    /// ghosts between the passes, and the ghosts leave at the end.
    pub(crate) fn compute_rates_with(&mut self, ranks: &mut dyn Ranks<D>) -> Result<(), SimulationError> {
        self.attach_and_list(ranks)?;
        let kernel = self.model.kernel;
        kernel.visit(Pass::Rates(self, ranks));
        ranks.detach_ghosts(self);
        self.rates_current = true;
        Ok(())
    }

    /// The neighbour lists of the current state over the owned particles and
    /// the ghosts (which leave again, to come back in the same order with the
    /// next rates): what a run restarted on several ranks needs before its
    /// first step, which may begin from the rates of the checkpoint.
    pub(crate) fn relist_with(&mut self, ranks: &mut dyn Ranks<D>) -> Result<(), SimulationError> {
        self.attach_and_list(ranks)?;
        ranks.detach_ghosts(self);
        Ok(())
    }

    /// Sends the particles to their owners, attaches the ghosts and fills
    /// the lists of the owned fluid (the ghosts stay unless it fails).
    pub(crate) fn attach_and_list(&mut self, ranks: &mut dyn Ranks<D>) -> Result<(), SimulationError> {
        let start = Instant::now();
        ranks.attach_ghosts(self, true);
        let searched = self.update_search().map_err(|e| self.search_error(e));
        let searched = ranks.agree(searched);
        if searched.is_err() {
            ranks.detach_ghosts(self);
        }
        searched?;
        self.fill_fluid_lists();
        self.timings.search += start.elapsed().as_secs_f64();
        Ok(())
    }

    /// Lists for the owned fluid only: walls are found as neighbours of the
    /// fluid, ghosts are computed by their owners.
    fn fill_fluid_lists(&mut self) {
        if self.ghosts == 0 {
            self.search.fill_lists_except(&mut self.lists, &self.wall);
            return;
        }
        let owned = self.particles.len() - self.ghosts;
        self.skip.clear();
        self.skip.extend(self.wall.iter().enumerate().map(|(i, &w)| w || i >= owned));
        self.search.fill_lists_except(&mut self.lists, &self.skip);
    }
}

/// Per-particle inputs of the fast pair loops, rebuilt every step.
#[derive(Clone, Debug, Default)]
pub(crate) struct Scratch<const D: usize> {
    pressure_over_density2: Vec<f64>,
    continuity_velocity: Vec<Vector<D>>,
    viscous_velocity: Vec<Vector<D>>,
    viscous_weight: Vec<f64>,
    fluid: Vec<f64>,
}

impl<const D: usize> Scratch<D> {
    /// The inputs of the fast loops: these arrays with the particles' own.
    fn lane_inputs<'a>(
        &'a self,
        p: &'a Particles<D>,
        sound_speed: &'a [f64],
        wall_normal: &'a [Vector<D>],
        wall_depth: &'a [f64],
    ) -> LaneInputs<'a, D> {
        LaneInputs {
            position: &p.position,
            velocity: &self.continuity_velocity,
            viscous_velocity: &self.viscous_velocity,
            viscous_weight: &self.viscous_weight,
            fluid: &self.fluid,
            wall_normal,
            wall_depth,
            mass: &p.mass,
            density: &p.density,
            pressure_over_density2: &self.pressure_over_density2,
            sound_speed,
        }
    }
}

/// The fast loops' viscosity, when the model fits them.
fn lane_viscosity<const D: usize>(model: &Model<D>) -> Option<LaneViscosity> {
    if model.pressure != Pressure::Monaghan1992 || model.xsph > 0.0 || model.shifting > 0.0 {
        return None;
    }
    match model.viscosity {
        Viscosity::None => Some(LaneViscosity::None),
        Viscosity::Artificial { alpha, beta } => Some(LaneViscosity::Artificial(alpha, beta)),
        Viscosity::Morris { dynamic_viscosity } => Some(LaneViscosity::Morris(dynamic_viscosity)),
        Viscosity::Muller { .. } => None,
    }
}

impl<const D: usize> Simulation<D> {
    fn lane_model<K: Kernel>(&self, kernel: K, viscosity: LaneViscosity) -> LaneModel<K, D> {
        let m = &self.model;
        let c0 = m.eos.reference_sound_speed();
        LaneModel {
            kernel: m.scaled_kernel(kernel),
            domain: self.domain,
            h: m.smoothing_length,
            viscosity,
            closest_wall: 0.5 * m.spacing,
            morris_regulariser: morris1997::regulariser(kernel, m.smoothing_length),
            no_slip: m.no_slip,
            diffusion: m.diffusion * m.smoothing_length * c0,
            hydrostatic: m.gravity * (m.rest_density / (c0 * c0)),
        }
    }

    /// Fills the scratch inputs of the fast loops from the current state.
    fn fill_scratch(&mut self) {
        let (p, wall, no_slip) = (&self.particles, &self.wall, self.model.no_slip);
        let s = &mut self.scratch;
        s.pressure_over_density2.clear();
        s.pressure_over_density2.par_extend(p.pressure.par_iter().zip(&p.density).map(|(&pr, &rho)| pr / (rho * rho)));
        // Walls carry their own velocity (zero for still walls).
        s.continuity_velocity.clear();
        s.continuity_velocity.par_extend(p.velocity.par_iter().copied());
        s.viscous_velocity.clear();
        s.viscous_velocity.par_extend(p.velocity.par_iter().copied());
        s.viscous_weight.clear();
        s.viscous_weight.par_extend(wall.par_iter().map(|&w| if w && !no_slip { 0.0 } else { 1.0 }));
        s.fluid.clear();
        s.fluid.par_extend(wall.par_iter().map(|&w| if w { 0.0 } else { 1.0 }));
    }
}

/// One fluid particle's lane loop, as vectorisable work.
struct LaneAt<'a, K: Kernel, const D: usize> {
    model: &'a LaneModel<K, D>,
    i: usize,
    neighbours: &'a [u32],
    inputs: &'a LaneInputs<'a, D>,
}

/// The pressure and viscous acceleration ([`lanes::acceleration`]).
struct Acceleration<'a, K: Kernel, const D: usize>(LaneAt<'a, K, D>);

impl<K: Kernel, const D: usize> crate::simd::LaneWork for Acceleration<'_, K, D> {
    type Output = Vector<D>;
    #[inline(always)]
    fn run(self) -> Vector<D> {
        let LaneAt { model, i, neighbours, inputs } = self.0;
        lanes::acceleration(model, i, neighbours, inputs)
    }
}

/// The continuity equation's rate ([`lanes::density_rate`]).
struct DensityRate<'a, K: Kernel, const D: usize>(LaneAt<'a, K, D>);

impl<K: Kernel, const D: usize> crate::simd::LaneWork for DensityRate<'_, K, D> {
    type Output = f64;
    #[inline(always)]
    fn run(self) -> f64 {
        let LaneAt { model, i, neighbours, inputs } = self.0;
        lanes::density_rate(model, i, neighbours, inputs)
    }
}

/// [`lanes::acceleration`] with the best vector instructions of the CPU.
#[inline(always)]
fn lane_acceleration<K: Kernel, const D: usize>(
    model: &LaneModel<K, D>,
    i: usize,
    neighbours: &[u32],
    inputs: &LaneInputs<D>,
) -> Vector<D> {
    crate::simd::vectorised(Acceleration(LaneAt { model, i, neighbours, inputs }))
}

/// [`lanes::density_rate`] with the best vector instructions of the CPU.
#[inline(always)]
fn lane_density_rate<K: Kernel, const D: usize>(
    model: &LaneModel<K, D>,
    i: usize,
    neighbours: &[u32],
    inputs: &LaneInputs<D>,
) -> f64 {
    crate::simd::vectorised(DensityRate(LaneAt { model, i, neighbours, inputs }))
}

/// The pair passes, run with the scene's kernel as a concrete type.
enum Pass<'a, const D: usize> {
    /// Search done: densities, pressures, walls, forces ([`rates`]).
    Rates(&'a mut Simulation<D>, &'a mut dyn Ranks<D>),
    /// The continuity equation's rates ([`density_rates`]).
    DensityRates(&'a mut Simulation<D>),
}

impl<const D: usize> KernelVisitor for Pass<'_, D> {
    type Output = ();
    fn visit<K: Kernel>(self, kernel: K) {
        match self {
            Self::Rates(sim, ranks) => {
                rates(sim, kernel, ranks);
                sim.extend_into_outflow(kernel, ranks);
            }
            Self::DensityRates(sim) => density_rates(sim, kernel),
        }
    }
}

fn rates<K: Kernel, const D: usize>(sim: &mut Simulation<D>, kernel: K, ranks: &mut dyn Ranks<D>) {
    let start = Instant::now();
    let model = sim.model.clone();
    let w: ScaledKernel<K, D> = model.scaled_kernel(kernel);
    let domain = sim.domain;
    let n = sim.particles.len();
    let (lists, wall) = (&sim.lists, &sim.wall);
    let p = &mut sim.particles;

    // Densities: summation, or those integrated by the continuity equation.
    if model.density == DensityMethod::Summation {
        density::summation_from_lists(
            kernel,
            model.support_radius,
            &domain,
            lists,
            &p.position,
            &p.mass,
            &mut p.density,
        );
        // The lattice-normalised kernel's value (the sum above is the continuum kernel's).
        let value = model.lattice_normalisation.0;
        p.density.par_iter_mut().zip(wall).filter(|(_, w)| !**w).for_each(|(rho, _)| *rho *= value);
        if ranks.distributed() {
            // The ghosts' densities are their owners' (summed over all their
            // neighbours). Collective: every rank shares, ghosts or not.
            ranks.share(sim);
        }
    }
    let wall = &sim.wall;
    let p = &mut sim.particles;
    // Fluid pressures and sound speeds.
    let eos = model.eos;
    sim.sound_speed.resize(n, 0.0);
    p.pressure.par_iter_mut().zip(&mut sim.sound_speed).zip(&p.density).zip(wall).for_each(
        |(((pr, c), &rho), &is_wall)| {
            if !is_wall {
                *pr = eos.pressure(rho);
                *c = eos.sound_speed(rho);
            }
        },
    );
    // The outflow zones hold their pressure.
    let mut sound = std::mem::take(&mut sim.sound_speed);
    sim.hold_outflow_pressure(&mut sound);
    sim.sound_speed = sound;
    let (lists, wall) = (&sim.lists, &sim.wall);
    let p = &mut sim.particles;
    // The wall condition (Adami et al. 2012) from the fluid neighbours, for the
    // walls that have any: those in some fluid particle's list.
    let (rho, pressure) = (&p.density, &p.pressure);
    let g = model.gravity;
    // Marking is idempotent, so the set (and its order, by index) does not
    // depend on the threads.
    let seen: Vec<AtomicBool> = (0..n).map(|_| AtomicBool::new(false)).collect();
    (0..n).into_par_iter().filter(|&i| !wall[i]).for_each(|i| {
        for &j in lists.neighbours(i) {
            if wall[j as usize] {
                seen[j as usize].store(true, Ordering::Relaxed);
            }
        }
    });
    let search = &sim.search;
    // Fluid ghosts have no lists: the walls near them are found by search.
    (n - sim.ghosts..n).into_par_iter().filter(|&i| !wall[i]).for_each(|i| {
        search.for_each_neighbour(i, |j, _, _| {
            if wall[j] {
                seen[j].store(true, Ordering::Relaxed);
            }
        });
    });
    let touched: Vec<u32> =
        (0..n as u32).into_par_iter().filter(|&i| seen[i as usize].load(Ordering::Relaxed)).collect();
    let (bodies, id, position) = (&sim.bodies, &p.id, &p.position);
    let walls: Vec<(usize, f64)> = touched
        .par_iter()
        .map(|&i| {
            let i = i as usize;
            let mut sums = WallSums::<D>::default();
            search.for_each_neighbour(i, |f, r_wf, r| {
                if !wall[f] {
                    sums.add(w.w(r), pressure[f], rho[f], r_wf);
                }
            });
            let rest = eos.pressure(model.rest_density);
            // A moving wall's own acceleration enters as −a_w (Adami et al. 2012, eq. 27).
            let a_w = crate::bodies::owner_of(bodies, id[i])
                .map_or(Vector::zeros(), |(b, _)| bodies[b].wall_acceleration_at(position[i]));
            let p_w = sums.finish(g - a_w).unwrap_or(rest);
            // A wall pushes, it does not pull: below the rest pressure the fluid
            // leaves the wall (see `adami2012::no_suction`).
            (i, adami2012::no_suction(p_w, rest))
        })
        .collect();
    // Walls without fluid neighbours rest at the rest state; no fluid sees them.
    // A wall particle fills the lattice volume (the model's particle volume): its mass follows its
    // density (Adami et al. 2012 give wall particles volumes, not masses), so
    // that m/ρ is the same volume for walls as for the fluid beside them.
    let volume = model.particle_volume();
    let (rest_pressure, rest_sound) = (eos.pressure(model.rest_density), eos.sound_speed(model.rest_density));
    for i in (0..n).filter(|&i| wall[i]) {
        p.pressure[i] = rest_pressure;
        p.density[i] = model.rest_density;
        p.mass[i] = model.rest_density * volume;
        sim.sound_speed[i] = rest_sound;
    }
    for (i, p_w) in walls {
        p.pressure[i] = p_w;
        p.density[i] = eos.density(p_w);
        p.mass[i] = p.density[i] * volume;
        sim.sound_speed[i] = eos.sound_speed(p.density[i]);
    }
    if ranks.distributed() {
        // The ghost walls' states are their owners' (collective).
        ranks.share(sim);
        for i in n - sim.ghosts..n {
            if sim.wall[i] {
                sim.sound_speed[i] = eos.sound_speed(sim.particles.density[i]);
            }
        }
    }
    sim.timings.density += start.elapsed().as_secs_f64();

    // Forces and rates, one pass over each fluid particle's neighbours.
    let start = Instant::now();
    let fast = lane_viscosity(&model).filter(|_| !sim.reference_loops);
    if let Some(viscosity) = fast {
        sim.fill_scratch();
        let lane_model = sim.lane_model(kernel, viscosity);
        let p = &sim.particles;
        let inputs = sim.scratch.lane_inputs(p, &sim.sound_speed, &sim.wall_normal, &sim.wall_depth);
        let (lists, wall, g) = (&sim.lists, &sim.wall, gravity::acceleration(model.gravity));
        sim.acceleration.par_iter_mut().enumerate().with_min_len(64).for_each(|(i, a)| {
            *a = if wall[i] {
                Vector::zeros()
            } else {
                lane_acceleration(&lane_model, i, lists.neighbours(i), &inputs) + g
            };
        });
        sim.xsph.iter_mut().for_each(|x| *x = Vector::zeros());
        sim.concentration_gradient.iter_mut().for_each(|x| *x = Vector::zeros());
        sim.timings.forces += start.elapsed().as_secs_f64();
        body_loads(sim, kernel, ranks);
        return;
    }
    let shifting = model.shifting > 0.0;
    let mut acceleration = std::mem::take(&mut sim.acceleration);
    let mut smoothing = std::mem::take(&mut sim.xsph);
    let mut gradient = std::mem::take(&mut sim.concentration_gradient);
    let pairs = ReferencePairs::new(sim, kernel);
    let (lists, wall) = (&sim.lists, &sim.wall);
    acceleration.par_iter_mut().zip(&mut smoothing).zip(&mut gradient).enumerate().with_min_len(64).for_each(
        |(i, ((a, xs), gc))| {
            *a = Vector::zeros();
            *xs = Vector::zeros();
            *gc = Vector::zeros();
            if wall[i] {
                return;
            }
            let (mut acc, mut smooth, mut grad_c) = (Vector::<D>::zeros(), Vector::<D>::zeros(), Vector::<D>::zeros());
            for &j in lists.neighbours(i) {
                let j = j as usize;
                let (pair_acceleration, mut pair) = pairs.acceleration(i, j);
                acc += pair_acceleration;
                if shifting {
                    grad_c += lind2012::concentration_gradient(&pair);
                }
                if model.xsph > 0.0 && !wall[j] {
                    pair.w = pairs.w.w(pair.r);
                    smooth += xsph::correction(&pair, model.xsph);
                }
            }
            *a = acc + gravity::acceleration(model.gravity);
            *xs = smooth;
            *gc = grad_c;
        },
    );
    (sim.acceleration, sim.xsph, sim.concentration_gradient) = (acceleration, smoothing, gradient);
    sim.timings.forces += start.elapsed().as_secs_f64();
    body_loads(sim, kernel, ranks);
}

/// The reference pair terms of the momentum equation: the pressure and
/// viscous acceleration of fluid particle `i` from neighbour `j`, over the
/// current state (what the fast loops compute in lanes).
struct ReferencePairs<'a, K: Kernel, const D: usize> {
    model: &'a Model<D>,
    domain: crate::domain::Domain<D>,
    w: ScaledKernel<K, D>,
    spiky: ScaledKernel<Spiky, D>,
    viscosity_kernel: ScaledKernel<ViscosityKernel, D>,
    regulariser: f64,
    p: &'a Particles<D>,
    wall: &'a [bool],
    sound: &'a [f64],
    wall_normal: &'a [Vector<D>],
    wall_depth: &'a [f64],
}

impl<'a, K: Kernel, const D: usize> ReferencePairs<'a, K, D> {
    fn new(sim: &'a Simulation<D>, kernel: K) -> Self {
        let model = &sim.model;
        Self {
            model,
            domain: sim.domain,
            w: model.scaled_kernel(kernel),
            spiky: ScaledKernel::new(Spiky, model.support_radius),
            viscosity_kernel: ScaledKernel::new(ViscosityKernel, model.support_radius),
            regulariser: morris1997::regulariser(kernel, model.smoothing_length),
            p: &sim.particles,
            wall: &sim.wall,
            sound: &sim.sound_speed,
            wall_normal: &sim.wall_normal,
            wall_depth: &sim.wall_depth,
        }
    }

    /// The acceleration of `i` from `j` and the pair it came from.
    #[inline]
    fn acceleration(&self, i: usize, j: usize) -> (Vector<D>, Pair<D>) {
        let (p, model) = (self.p, self.model);
        let r_ij = self.domain.separation(p.position[i], p.position[j]);
        let r = r_ij.norm();
        let pair = Pair {
            r_ij,
            r,
            grad_w: self.w.gradient(r_ij, r),
            w: 0.0,
            v_ij: p.velocity[i] - p.velocity[j],
            m_j: p.mass[j],
            rho_i: p.density[i],
            rho_j: p.density[j],
            p_i: p.pressure[i],
            p_j: p.pressure[j],
            c_i: self.sound[i],
            c_j: self.sound[j],
        };
        let mut acc = model.pressure.acceleration(&pair, || self.spiky.gradient(r_ij, r));
        let h = model.smoothing_length;
        if !self.wall[j] {
            acc += model.viscosity.acceleration(&pair, h, self.regulariser, || self.viscosity_kernel.laplacian(r));
            return (acc, pair);
        }
        if model.no_slip {
            // No-slip wall: the fluid's velocity relative to the wall continued through the face.
            let fluid_distance = r_ij.dot(self.wall_normal[j]) - self.wall_depth[j];
            let mut viscous = pair;
            viscous.v_ij =
                pair.v_ij * morris1997::no_slip_factor(self.wall_depth[j], fluid_distance, 0.5 * model.spacing);
            acc += model.viscosity.acceleration(&viscous, h, self.regulariser, || self.viscosity_kernel.laplacian(r));
        }
        (acc, pair)
    }
}

/// The fluid's loads on the bodies from the reference pair terms.
fn body_loads<K: Kernel, const D: usize>(sim: &mut Simulation<D>, kernel: K, ranks: &mut dyn Ranks<D>) {
    if sim.bodies.is_empty() {
        return;
    }
    let start = Instant::now();
    let pairs = ReferencePairs::new(sim, kernel);
    let loads = super::loads::sum_loads(sim, ranks, |i, j| pairs.acceleration(i, j).0);
    for (body, load) in sim.bodies.iter_mut().zip(loads) {
        body.load = load;
    }
    sim.take_loads();
    sim.timings.forces += start.elapsed().as_secs_f64();
}

/// `dρ/dt` of the continuity equation (and δ-SPH) at the current positions
/// with the current velocities, over the current lists.
fn density_rates<K: Kernel, const D: usize>(sim: &mut Simulation<D>, kernel: K) {
    let start = Instant::now();
    let fast = lane_viscosity(&sim.model).filter(|_| !sim.reference_loops);
    if let Some(viscosity) = fast {
        sim.fill_scratch();
        let lane_model = sim.lane_model(kernel, viscosity);
        let p = &sim.particles;
        let inputs = sim.scratch.lane_inputs(p, &sim.sound_speed, &sim.wall_normal, &sim.wall_depth);
        let (lists, wall) = (&sim.lists, &sim.wall);
        sim.density_rate.par_iter_mut().enumerate().with_min_len(64).for_each(|(i, rate)| {
            *rate = if wall[i] { 0.0 } else { lane_density_rate(&lane_model, i, lists.neighbours(i), &inputs) };
        });
        sim.timings.density += start.elapsed().as_secs_f64();
        return;
    }
    let model = &sim.model;
    let w: ScaledKernel<K, D> = model.scaled_kernel(kernel);
    let domain = sim.domain;
    let (lists, wall, p) = (&sim.lists, &sim.wall, &sim.particles);
    let (position, velocity, rho, mass) = (&p.position, &p.velocity, &p.density, &p.mass);
    let (delta, h, c0) = (model.diffusion, model.smoothing_length, model.eos.reference_sound_speed());
    let hydrostatic = model.gravity * (model.rest_density / (c0 * c0));
    sim.density_rate.par_iter_mut().enumerate().with_min_len(64).for_each(|(i, drho)| {
        *drho = 0.0;
        if wall[i] {
            return;
        }
        let (x_i, v_i) = (position[i], velocity[i]);
        let mut rate = 0.0;
        for &j in lists.neighbours(i) {
            let j = j as usize;
            let r_ij = domain.separation(x_i, position[j]);
            let r = r_ij.norm();
            let wall_j = wall[j];
            let pair = Pair {
                r_ij,
                r,
                grad_w: w.gradient(r_ij, r),
                w: 0.0,
                // Walls are at rest.
                v_ij: v_i - velocity[j],
                m_j: mass[j],
                rho_i: rho[i],
                rho_j: rho[j],
                p_i: 0.0,
                p_j: 0.0,
                c_i: 0.0,
                c_j: 0.0,
            };
            rate += continuity::density_rate(&pair);
            if delta > 0.0 && !wall_j {
                rate += molteni_colagrossi2009::density_rate(&pair, delta, h, c0, hydrostatic);
            }
        }
        *drho = rate;
    });
    sim.timings.density += start.elapsed().as_secs_f64();
}

impl<const D: usize> Simulation<D> {
    /// Integrates the continuity equation over `dt` with the current velocities
    /// at the current (pre-drift) positions: density is advanced like a
    /// position, from the velocity just kicked, which keeps the scheme symplectic.
    #[cfg(test)]
    pub(crate) fn advance_density(&mut self, dt: f64) {
        self.advance_density_with(dt, &mut super::OneRank)
    }

    /// [`advance_density`](Self::advance_density) of a distributed run: the
    /// ghosts of the last rates come back with their kicked velocities, in
    /// the same order, so the lists of the last search hold.
    pub(crate) fn advance_density_with(&mut self, dt: f64, ranks: &mut dyn Ranks<D>) {
        if self.model.density != DensityMethod::Continuity {
            return;
        }
        ranks.attach_ghosts(self, false);
        let kernel = self.model.kernel;
        kernel.visit(Pass::DensityRates(self));
        ranks.detach_ghosts(self);
        let start = Instant::now();
        let p = &mut self.particles;
        p.density.par_iter_mut().zip(&self.density_rate).zip(&self.wall).for_each(|((rho, rate), w)| {
            if !*w {
                *rho += rate * dt;
            }
        });
        self.timings.integrate += start.elapsed().as_secs_f64();
    }

    /// A search error in terms of the run: step, time, particle id.
    pub(crate) fn search_error(&self, e: crate::neighbours::SearchError) -> SimulationError {
        match e {
            crate::neighbours::SearchError::NonFinite { index, position } => SimulationError::NonFinite {
                step: self.step,
                time: self.time,
                id: self.particles.id[index],
                field: "position",
                value: format!("{position:?}"),
                position,
            },
            other => SimulationError::Search(other),
        }
    }

    /// Rebuilds the search for the current positions, in id order (a
    /// particle's neighbours come in an order that does not depend on how the
    /// particles are stored, or on which rank holds them).
    pub(crate) fn update_search(&mut self) -> Result<(), crate::neighbours::SearchError> {
        self.search.update_in_id_order(&self.particles.position, &self.particles.id, self.whole)
    }

    /// Rebuilds the neighbour lists for the current positions (after a reordering).
    pub(crate) fn refresh_lists(&mut self) -> Result<(), SimulationError> {
        let start = Instant::now();
        self.update_search()?;
        self.fill_fluid_lists();
        self.timings.search += start.elapsed().as_secs_f64();
        Ok(())
    }
}
