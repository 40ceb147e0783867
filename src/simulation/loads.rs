//! The fluid's loads on bodies: the force and torque of the pair terms
//! between fluid particles and a body's particles, as exact sums.
//!
//! A body's force is the reaction to what its particles do to the fluid,
//! `F_b = −Σ_i Σ_{j ∈ b} m_i a_ij`, and its torque about its centre `c`,
//! `τ_b = Σ_i Σ_{j ∈ b} (x_j − c) × (−m_i a_ij)`, over the owned fluid
//! particles `i` of every rank (each pair once). The pair accelerations
//! `a_ij` are the solver's own terms, so that the fluid's momentum change
//! from the body and the body's load cancel to round-off. Every component is
//! an exact sum ([`ExactSum`]): the same bits for any order of the
//! particles, any thread count and any number of ranks.

use super::{Ranks, Simulation};
use crate::bodies::Load;
use crate::bodies::quaternion::{cross, to3};
use crate::comm::ExactSum;
use crate::math::Vector;
use rayon::prelude::*;

/// Every body's load from `pair_acceleration(i, j)`, the acceleration of
/// fluid particle `i` from the body particle `j`.
pub(crate) fn sum_loads<const D: usize>(
    sim: &Simulation<D>,
    ranks: &mut dyn Ranks<D>,
    pair_acceleration: impl Fn(usize, usize) -> Vector<D> + Sync,
) -> Vec<Load<D>> {
    let (lists, wall, bodies, p) = (&sim.lists, &sim.wall, &sim.bodies, &sim.particles);
    let owned = p.len() - sim.ghosts;
    let centres: Vec<Vector<D>> = bodies.iter().map(|b| b.centre()).collect();
    // Per body: D force components, then 3 torque components.
    let width = D + 3;
    let empty = || vec![ExactSum::new(); bodies.len() * width];
    let mut sums = (0..owned)
        .into_par_iter()
        .filter(|&i| !wall[i])
        .fold(empty, |mut sums, i| {
            for &j in lists.neighbours(i) {
                let j = j as usize;
                if !wall[j] {
                    continue;
                }
                let Some((b, _)) = crate::bodies::owner_of(bodies, p.id[j]) else { continue };
                let f = pair_acceleration(i, j) * (-p.mass[i]);
                let torque = cross(to3(sim.domain.separation(p.position[j], centres[b])), to3(f));
                let row = &mut sums[b * width..(b + 1) * width];
                for k in 0..D {
                    row[k].add(f[k]);
                }
                for k in 0..3 {
                    row[D + k].add(torque[k]);
                }
            }
            sums
        })
        .reduce(empty, |mut a, b| {
            a.iter_mut().zip(&b).for_each(|(x, y)| x.merge(y));
            a
        });
    ranks.sum(&mut sums, &mut []);
    sums.chunks(width)
        .map(|row| Load {
            force: Vector::from_fn(|k| row[k].value()),
            torque: std::array::from_fn(|k| row[D + k].value()),
        })
        .collect()
}
