//! XSPH (Monaghan 1989, "On the problem of penetration in particle methods",
//! J. Comput. Phys. 82, 1–15): particles move with a velocity smoothed over
//! their neighbours, `dx_i/dt = v_i + ε Σ_j m_j/ρ̄_ij (v_j − v_i) W_ij`, with
//! `ρ̄_ij = (ρ_i + ρ_j)/2` and `ε` dimensionless in [0, 1] (0.5 is usual).

use crate::math::Vector;
use crate::physics::pair::Pair;

/// The contribution of `j` to the velocity correction of `i` (m/s).
#[inline(always)]
pub fn correction<const D: usize>(pair: &Pair<D>, epsilon: f64) -> Vector<D> {
    pair.v_ij * (-epsilon * pair.m_j * pair.w / (0.5 * (pair.rho_i + pair.rho_j)))
}
