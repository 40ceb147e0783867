//! The continuity equation in SPH form (Monaghan 1992, eq. 2.17):
//! `dρ_i/dt = Σ_j m_j (v_i − v_j)·∇_i W_ij`.
//!
//! Use it instead of summation when the kernel support is cut by a free
//! surface (dam breaks, waves): summation there underestimates the density
//! and pulls surface particles together; the continuity equation keeps the
//! rest density at the surface. Summation fits closed or periodic flows.

use crate::physics::pair::Pair;

/// The contribution of `j` to `dρ_i/dt` (kg/m³/s).
#[inline(always)]
pub fn density_rate<const D: usize>(pair: &Pair<D>) -> f64 {
    pair.m_j * pair.v_ij.dot(pair.grad_w)
}
