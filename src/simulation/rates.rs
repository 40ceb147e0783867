//! The rates of one state: neighbour search, densities, pressures, the wall
//! condition, then accelerations, density rates and XSPH corrections, in one
//! pass over each fluid particle's neighbours.

use super::{Simulation, SimulationError};
use crate::kernels::muller::{Spiky, Viscosity as ViscosityKernel};
use crate::kernels::{Kernel, KernelVisitor, ScaledKernel};
use crate::math::Vector;
use crate::physics::adami2012::WallSums;
use crate::physics::pair::Pair;
use crate::physics::{continuity, density, gravity, lind2012, molteni_colagrossi2009, xsph};
use crate::scene::DensityMethod;
use rayon::prelude::*;
use std::time::Instant;

impl<const D: usize> Simulation<D> {
    /// Recomputes every rate for the current positions, velocities and densities.
    pub(crate) fn compute_rates(&mut self) -> Result<(), SimulationError> {
        let start = Instant::now();
        self.search.update(&self.particles.position)?;
        self.search.fill_lists(&mut self.lists);
        self.timings.search += start.elapsed().as_secs_f64();
        let kernel = self.model.kernel;
        kernel.visit(Rates { sim: self });
        self.rates_current = true;
        Ok(())
    }
}

struct Rates<'a, const D: usize> {
    sim: &'a mut Simulation<D>,
}

impl<const D: usize> KernelVisitor for Rates<'_, D> {
    type Output = ();
    fn visit<K: Kernel>(self, kernel: K) {
        rates(self.sim, kernel);
    }
}

fn rates<K: Kernel, const D: usize>(sim: &mut Simulation<D>, kernel: K) {
    let start = Instant::now();
    let model = sim.model.clone();
    let w = ScaledKernel::<K, D>::new(kernel, model.support_radius);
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
    }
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
    // The wall condition (Adami et al. 2012) from the fluid neighbours.
    let (position, velocity, rho, pressure) = (&p.position, &p.velocity, &p.density, &p.pressure);
    let g = model.gravity;
    let walls: Vec<(usize, f64, Vector<D>)> = (0..n)
        .into_par_iter()
        .filter(|&i| wall[i])
        .map(|i| {
            let mut sums = WallSums::<D>::default();
            for &f in lists.neighbours(i) {
                let f = f as usize;
                if wall[f] {
                    continue;
                }
                let r_wf = domain.separation(position[i], position[f]);
                sums.add(w.w(r_wf.norm()), pressure[f], rho[f], velocity[f], r_wf);
            }
            let (p_w, v_f) = sums.finish(g).unwrap_or((0.0, Vector::zeros()));
            (i, p_w, v_f)
        })
        .collect();
    for (i, p_w, v_f) in walls {
        p.pressure[i] = p_w;
        p.density[i] = eos.density(p_w);
        sim.sound_speed[i] = eos.sound_speed(p.density[i]);
        // No slip: the wall particle moves opposite to the fluid, so the
        // velocity vanishes at the wall face (static walls).
        sim.wall_velocity[i] = -v_f;
    }
    sim.timings.density += start.elapsed().as_secs_f64();

    // Forces and rates, one pass over each fluid particle's neighbours.
    let start = Instant::now();
    let spiky = ScaledKernel::<Spiky, D>::new(Spiky, model.support_radius);
    let viscosity_kernel = ScaledKernel::<ViscosityKernel, D>::new(ViscosityKernel, model.support_radius);
    let h = model.smoothing_length;
    let (position, velocity, rho, pressure, mass) = (&p.position, &p.velocity, &p.density, &p.pressure, &p.mass);
    let (sound, wall_velocity) = (&sim.sound_speed, &sim.wall_velocity);
    let shifting = model.shifting > 0.0;
    sim.acceleration
        .par_iter_mut()
        .zip(&mut sim.xsph)
        .zip(&mut sim.concentration_gradient)
        .enumerate()
        .with_min_len(64)
        .for_each(|(i, ((a, xs), gc))| {
            *a = Vector::zeros();
            *xs = Vector::zeros();
            *gc = Vector::zeros();
            if wall[i] {
                return;
            }
            let (x_i, v_i) = (position[i], velocity[i]);
            let (mut acc, mut smooth, mut grad_c) = (Vector::<D>::zeros(), Vector::<D>::zeros(), Vector::<D>::zeros());
            for &j in lists.neighbours(i) {
                let j = j as usize;
                let r_ij = domain.separation(x_i, position[j]);
                let r = r_ij.norm();
                let grad_w = w.gradient(r_ij, r);
                let wall_j = wall[j];
                let mut pair = Pair {
                    r_ij,
                    r,
                    grad_w,
                    w: 0.0,
                    v_ij: if wall_j { v_i } else { v_i - velocity[j] },
                    m_j: mass[j],
                    rho_i: rho[i],
                    rho_j: rho[j],
                    p_i: pressure[i],
                    p_j: pressure[j],
                    c_i: sound[i],
                    c_j: sound[j],
                };
                acc += model.pressure.acceleration(&pair, || spiky.gradient(r_ij, r));
                if shifting {
                    grad_c += lind2012::concentration_gradient(&pair);
                }
                if model.xsph > 0.0 && !wall_j {
                    pair.w = w.w(r);
                    smooth += xsph::correction(&pair, model.xsph);
                }
                if wall_j {
                    if !model.no_slip {
                        continue;
                    }
                    pair.v_ij = v_i - wall_velocity[j];
                }
                acc += model.viscosity.acceleration(&pair, h, || viscosity_kernel.laplacian(r));
            }
            *a = acc + gravity::acceleration(model.gravity);
            *xs = smooth;
            *gc = grad_c;
        });
    sim.timings.forces += start.elapsed().as_secs_f64();
}

struct DensityRates<'a, const D: usize> {
    sim: &'a mut Simulation<D>,
}

impl<const D: usize> KernelVisitor for DensityRates<'_, D> {
    type Output = ();
    fn visit<K: Kernel>(self, kernel: K) {
        density_rates(self.sim, kernel);
    }
}

/// `dρ/dt` of the continuity equation (and δ-SPH) at the current positions
/// with the current velocities, over the current lists.
fn density_rates<K: Kernel, const D: usize>(sim: &mut Simulation<D>, kernel: K) {
    let start = Instant::now();
    let model = &sim.model;
    let w = ScaledKernel::<K, D>::new(kernel, model.support_radius);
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
                v_ij: if wall_j { v_i } else { v_i - velocity[j] },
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
    pub(crate) fn advance_density(&mut self, dt: f64) {
        if self.model.density != DensityMethod::Continuity {
            return;
        }
        let kernel = self.model.kernel;
        kernel.visit(DensityRates { sim: self });
        let start = Instant::now();
        let p = &mut self.particles;
        p.density.par_iter_mut().zip(&self.density_rate).zip(&self.wall).for_each(|((rho, rate), w)| {
            if !*w {
                *rho += rate * dt;
            }
        });
        self.timings.integrate += start.elapsed().as_secs_f64();
    }

    /// Rebuilds the neighbour lists for the current positions (after a reordering).
    pub(crate) fn refresh_lists(&mut self) -> Result<(), SimulationError> {
        let start = Instant::now();
        self.search.update(&self.particles.position)?;
        self.search.fill_lists(&mut self.lists);
        self.timings.search += start.elapsed().as_secs_f64();
        Ok(())
    }
}
