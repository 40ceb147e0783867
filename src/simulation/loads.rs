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
use crate::bodies::quaternion::{cross, to3};
use crate::bodies::{Body, Load};
use crate::comm::ExactSum;
use crate::domain::Domain;
use crate::math::Vector;
use crate::particles::Particles;
use rayon::prelude::*;

/// A fluid–body pair: the owned fluid particle `i`, the body particle `j`
/// and the body `b` it belongs to (indices).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct BodyPair {
    /// The fluid particle.
    pub i: u32,
    /// The body's particle.
    pub j: u32,
    /// The body.
    pub b: u32,
}

/// Every pair of an owned fluid particle with a particle of a body that
/// `keep` keeps, in the order of the fluid particles and their neighbours.
pub(crate) fn body_pairs<const D: usize>(
    sim: &Simulation<D>,
    keep: impl Fn(&Body<D>) -> bool + Sync + Send,
) -> Vec<BodyPair> {
    let (lists, wall, bodies, p) = (&sim.lists, &sim.wall, &sim.bodies, &sim.particles);
    let owned = p.len() - sim.ghosts;
    (0..owned)
        .into_par_iter()
        .filter(|&i| !wall[i])
        .flat_map_iter(|i| {
            let keep = &keep;
            lists.neighbours(i).iter().filter_map(move |&j| {
                if !wall[j as usize] {
                    return None;
                }
                let (b, _) = crate::bodies::owner_of(bodies, p.id[j as usize])?;
                keep(&bodies[b]).then_some(BodyPair { i: i as u32, j, b: b as u32 })
            })
        })
        .collect()
}

/// Every body's load from `pair_acceleration(i, j)`, the acceleration of
/// fluid particle `i` from the body particle `j`, over `pairs` (from
/// [`body_pairs`] of the same state) of the bodies and particles given.
pub(crate) fn sum_over_pairs<const D: usize>(
    (bodies, p, domain): (&[Body<D>], &Particles<D>, Domain<D>),
    pairs: &[BodyPair],
    ranks: &mut dyn Ranks<D>,
    pair_acceleration: impl Fn(usize, usize) -> Vector<D> + Sync,
) -> Vec<Load<D>> {
    let centres: Vec<Vector<D>> = bodies.iter().map(|b| b.centre()).collect();
    // Per body: D force components, then 3 torque components.
    let width = D + 3;
    let empty = || vec![ExactSum::new(); bodies.len() * width];
    let mut sums = pairs
        .par_iter()
        .fold(empty, |mut sums, pair| {
            let (i, j, b) = (pair.i as usize, pair.j as usize, pair.b as usize);
            let f = pair_acceleration(i, j) * (-p.mass[i]);
            let torque = cross(to3(domain.separation(p.position[j], centres[b])), to3(f));
            let row = &mut sums[b * width..(b + 1) * width];
            for k in 0..D {
                row[k].add(f[k]);
            }
            for k in 0..3 {
                row[D + k].add(torque[k]);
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

/// Every body's load from `pair_acceleration(i, j)` over all its pairs with
/// the owned fluid ([`body_pairs`] and [`sum_over_pairs`]).
pub(crate) fn sum_loads<const D: usize>(
    sim: &Simulation<D>,
    ranks: &mut dyn Ranks<D>,
    pair_acceleration: impl Fn(usize, usize) -> Vector<D> + Sync,
) -> Vec<Load<D>> {
    let pairs = body_pairs(sim, |_| true);
    sum_over_pairs((&sim.bodies, &sim.particles, sim.domain), &pairs, ranks, pair_acceleration)
}
