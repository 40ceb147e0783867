//! Müller, M., Charypar, D. & Gross, M. (2003), SCA 2003, eq. (14), as in the
//! report: `f_i = μ Σ_j m_j (v_j − v_i)/ρ_j ∇²W_visc(r_ij)`, `a_i = f_i/ρ_i`,
//! with `μ` the **dynamic** viscosity in Pa·s and the viscosity kernel's
//! Laplacian, which is positive everywhere in the support.

use crate::math::Vector;
use crate::physics::pair::Pair;

/// The acceleration of `i` due to `j` (m/s²); `laplacian` is `∇²W_visc(r_ij)`.
#[inline(always)]
pub fn acceleration<const D: usize>(pair: &Pair<D>, dynamic_viscosity: f64, laplacian: f64) -> Vector<D> {
    pair.v_ij * (-dynamic_viscosity * pair.m_j * laplacian / (pair.rho_j * pair.rho_i))
}
