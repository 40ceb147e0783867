//! Müller, M., Charypar, D. & Gross, M. (2003), "Particle-based fluid
//! simulation for interactive applications", SCA 2003, eq. (10), as in the
//! report: `f_i = −Σ_j m_j (p_i + p_j)/(2 ρ_j) ∇W_spiky(r_ij)`, and
//! `a_i = f_i / ρ_i` (the force is per unit volume).
//!
//! The spiky kernel is used whatever the scene's kernel: its gradient does not
//! vanish at the centre and keeps particles from clustering. With unequal
//! densities the pair forces do not cancel exactly.

use crate::math::Vector;
use crate::physics::pair::Pair;

/// The acceleration of `i` due to `j` (m/s²); `spiky_grad` is `∇_i W_spiky(r_ij)`.
#[inline(always)]
pub fn acceleration<const D: usize>(pair: &Pair<D>, spiky_grad: Vector<D>) -> Vector<D> {
    spiky_grad * (-pair.m_j * (pair.p_i + pair.p_j) / (2.0 * pair.rho_j * pair.rho_i))
}
