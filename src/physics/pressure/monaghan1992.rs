//! Monaghan, J. J. (1992), "Smoothed particle hydrodynamics", Annu. Rev.
//! Astron. Astrophys. 30, 543–574, eq. (3.3):
//! `dv_i/dt = −Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²) ∇_i W_ij`.
//!
//! The factor is symmetric in `i, j` and `∇_i W_ij = −∇_j W_ji`, so the pair
//! forces cancel exactly and total momentum is conserved to round-off.

use crate::math::Vector;
use crate::physics::pair::Pair;

/// The acceleration of `i` due to `j` (m/s²).
#[inline(always)]
pub fn acceleration<const D: usize>(pair: &Pair<D>) -> Vector<D> {
    let factor = pair.p_i / (pair.rho_i * pair.rho_i) + pair.p_j / (pair.rho_j * pair.rho_j);
    pair.grad_w * (-pair.m_j * factor)
}
