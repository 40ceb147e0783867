//! Self-gravity of a gas: every particle attracts every other, through the
//! tree of [`crate::gravity`], softened by both particles' kernels at their
//! own smoothing lengths, `φ_ij = ½ (φ(r, H_i) + φ(r, H_j))` (Price &
//! Monaghan 2007).
//!
//! Because the softening lengths are the smoothing lengths, they change as
//! the particles move, and the equations of motion from the Lagrangian
//! carry the term of that change (Price & Monaghan 2007, eqs. 26 and 35):
//! ```text
//! a_i += −(G/2) Σ_j m_j [ (ζ_i/Ω_i) ∇_i W_ij(h_i) + (ζ_j/Ω_j) ∇_i W_ij(h_j) ],
//! ζ_i  = (∂h_i/∂ρ_i) Σ_j m_j ∂φ(r_ij, h_i)/∂h_i ,
//! ```
//! an extra attraction between neighbours that the SPH pair loop adds. The
//! thermal energy gains nothing; the conserved total is `K + U + W` with
//! `W = ½ Σ_i m_i Φ_i`, each `Φ_i` including the particle's own kernel,
//! `G m_i φ(0, H_i)`.
//!
//! **Over ranks.** Each rank sends its particles' positions, masses and
//! supports to every rank; each builds the tree of the whole set in id
//! order, the same on every rank, and walks it for its own particles only.
//! A particle's field does not depend on which others are walked
//! ([`Tree::field_of`]), so its bits are those of one process. The tree is
//! not distributed: each rank holds every particle's five numbers and id.

use super::SelfGravity;
use super::distributed::GasRanks;
use crate::gravity::{Softening, Tree};
use crate::kernels::Kernel;
use crate::math::Vector;

/// Numbers a particle sends: position (3), mass, support, id.
const RECORD: usize = 6;

/// The acceleration and potential `Φ_i` (with `G` and the particle's own
/// kernel) of each of this rank's `active` particles (zero for the others),
/// from every rank's (collective).
#[allow(clippy::too_many_arguments)]
pub(crate) fn field<K: Kernel, const D: usize>(
    ranks: &dyn GasRanks<K, D>,
    position: &[Vector<D>],
    mass: &[f64],
    support: &[f64],
    id: &[u64],
    softening: &Softening,
    gravity: SelfGravity,
    active: &[bool],
) -> Vec<(Vector<D>, f64)> {
    let n = position.len();
    let mine: Vec<f64> = (0..n)
        .flat_map(|i| {
            let x = position[i];
            let coordinate = |k: usize| if k < D { x[k] } else { 0.0 };
            [coordinate(0), coordinate(1), coordinate(2), mass[i], support[i], f64::from_bits(id[i])]
        })
        .collect();
    let (all, start) = ranks.all_gather(mine);
    // This rank's first record.
    let offset = start / RECORD;
    let record = |g: usize| &all[g * RECORD..(g + 1) * RECORD];
    let total = all.len() / RECORD;
    // The whole set in id order: the same tree on every rank.
    let mut order: Vec<usize> = (0..total).collect();
    order.sort_unstable_by_key(|&g| record(g)[5].to_bits());
    let x: Vec<Vector<3>> = order.iter().map(|&g| Vector::new([record(g)[0], record(g)[1], record(g)[2]])).collect();
    let m: Vec<f64> = order.iter().map(|&g| record(g)[3]).collect();
    let h: Vec<f64> = order.iter().map(|&g| record(g)[4]).collect();
    let wanted: Vec<bool> = order.iter().map(|&g| (offset..offset + n).contains(&g) && active[g - offset]).collect();
    let tree = Tree::new(&x, &m, &h);
    let (acceleration, potential) = tree.field_of(&wanted, softening, gravity.constant, gravity.theta);
    let mut field = vec![(Vector::zeros(), 0.0); n];
    for (k, &g) in order.iter().enumerate().filter(|&(k, _)| wanted[k]) {
        let i = g - offset;
        let own = gravity.constant * mass[i] * softening.self_potential(support[i]);
        field[i] = (Vector::from_fn(|c| acceleration[k][c]), potential[k] + own);
    }
    field
}
