//! Remeshing (Chaniotis, Poulikakos & Koumoutsakos 2002, "Remeshed smoothed
//! particle hydrodynamics for the simulation of viscous and heat conducting
//! flows", J. Comput. Phys. 182, 67–90).
//!
//! Every few steps the particles' mass and momentum are interpolated back
//! onto the initial lattice with the M4′ kernel (Monaghan 1985), a tensor
//! product of `M4′(s) = 1 − 5s²/2 + 3|s|³/2` for `|s| < 1` and
//! `(2 − |s|)²(1 − |s|)/2` for `1 ≤ |s| < 2`, `s` in lattice spacings. M4′ is
//! a partition of unity on the lattice, so mass and momentum are conserved
//! and the interpolation is third-order accurate. Remeshing undoes the
//! Lagrangian distortion of the particle arrangement (which ruins SPH
//! gradients near stagnation points); it applies to fully periodic boxes of
//! fluid only. The remeshed particles' densities are their masses over the
//! lattice volume, and their rates are computed at once.

use super::{Ranks, Simulation};
use crate::math::Vector;
use rayon::prelude::*;

/// The M4′ kernel at `s` lattice spacings.
#[inline(always)]
pub fn m4_prime(s: f64) -> f64 {
    let a = s.abs();
    if a < 1.0 {
        1.0 - 2.5 * a * a + 1.5 * a * a * a
    } else if a < 2.0 {
        0.5 * (2.0 - a) * (2.0 - a) * (1.0 - a)
    } else {
        0.0
    }
}

impl<const D: usize> Simulation<D> {
    /// Interpolates mass and momentum onto the lattice `lattice` (spacing
    /// `dx`): the nodes this rank owns become its particles, each with its
    /// node's index as id, and their rates are computed.
    pub(crate) fn remesh(
        &mut self,
        lattice: &[Vector<D>],
        ranks: &mut dyn Ranks<D>,
    ) -> Result<(), super::SimulationError> {
        let dx = self.model.spacing;
        let domain = self.domain;
        let reach = remesh_reach::<D>(dx);
        let mut search = crate::neighbours::NeighbourSearch::new(
            crate::neighbours::Method::FASTEST,
            domain,
            reach.min(0.999 * domain.max_radius()),
        )?;
        // Every particle within the reach of an owned node, ghosts included,
        // on the cells of the whole set: each node sums the particles in the
        // order a single process would.
        ranks.attach_ghosts(self, true);
        let searched = search.update_in_id_order(&self.particles.position, &self.particles.id, self.whole);
        let searched = ranks.agree(searched.map_err(|e| self.search_error(e)));
        if searched.is_err() {
            ranks.detach_ghosts(self);
        }
        searched?;
        let (ids, nodes): (Vec<u64>, Vec<Vector<D>>) =
            lattice.iter().enumerate().filter(|(_, x)| ranks.owns(**x)).map(|(k, &x)| (k as u64, x)).unzip();
        let p = &self.particles;
        let new: Vec<(f64, Vector<D>)> = nodes
            .par_iter()
            .map(|&node| {
                let (mut mass, mut momentum) = (0.0, Vector::<D>::zeros());
                search.for_each_within(node, |j, r, _| {
                    let w: f64 = (0..D).map(|k| m4_prime(r[k] / dx)).product();
                    if w != 0.0 {
                        mass += w * p.mass[j];
                        momentum += p.velocity[j] * (w * p.mass[j]);
                    }
                });
                (mass, momentum)
            })
            .collect();
        ranks.detach_ghosts(self);
        let n = nodes.len();
        let rho0 = self.model.rest_density;
        let eos = self.model.eos;
        let p = &mut self.particles;
        p.position = nodes;
        p.mass = new.iter().map(|&(m, _)| m).collect();
        p.velocity = new.iter().map(|&(m, mv)| if m > 0.0 { mv / m } else { Vector::zeros() }).collect();
        p.id = ids;
        // A lattice particle fills dx^D: its density is its mass over that volume
        // (the summation density replaces it at once; the continuity equation starts from it).
        let volume = self.model.particle_volume();
        p.density = p.mass.iter().map(|&m| if m > 0.0 { m / volume } else { rho0 }).collect();
        p.pressure = p.density.iter().map(|&rho| eos.pressure(rho)).collect();
        self.wall = vec![false; n];
        self.acceleration = vec![Vector::zeros(); n];
        self.density_rate = vec![0.0; n];
        self.xsph = vec![Vector::zeros(); n];
        self.concentration_gradient = vec![Vector::zeros(); n];
        self.wall_normal = vec![Vector::zeros(); n];
        self.wall_depth = vec![0.0; n];
        self.rates_current = false;
        // The rates of the remeshed state, so that a frame written now shows it.
        self.compute_rates_with(ranks)
    }
}

/// The reach of remeshing: the corners of the 4×4(×4) M4′ support of a node.
pub(crate) fn remesh_reach<const D: usize>(spacing: f64) -> f64 {
    2.0 * spacing * (D as f64).sqrt() * (1.0 + 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn m4_prime_is_a_partition_of_unity_and_reproduces_linear_functions() {
        for k in 0..20 {
            let x = k as f64 / 20.0;
            let weights: Vec<(f64, f64)> = (-3..=3).map(|i| (i as f64, m4_prime(x - i as f64))).collect();
            let sum: f64 = weights.iter().map(|w| w.1).sum();
            let first: f64 = weights.iter().map(|w| w.0 * w.1).sum();
            let second: f64 = weights.iter().map(|w| w.0 * w.0 * w.1).sum();
            assert!((sum - 1.0).abs() < 1e-14 && (first - x).abs() < 1e-14 && (second - x * x).abs() < 1e-13, "{x}");
        }
    }
}
