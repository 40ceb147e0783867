//! Morris, J. P., Fox, P. J. & Zhu, Y. (1997), "Modeling low Reynolds number
//! incompressible flows using SPH", J. Comput. Phys. 136, 214–226, eq. (8):
//! `dv_i/dt = Σ_j m_j (μ_i + μ_j) (r_ij·∇_i W_ij) / (ρ_i ρ_j (r² + 0.01 h²)) v_ij`,
//! with `μ` the **dynamic** viscosity in Pa·s (here the same for all particles).

use crate::math::Vector;
use crate::physics::pair::Pair;

/// The acceleration of `i` due to `j` (m/s²); `h` is the smoothing length.
#[inline(always)]
pub fn acceleration<const D: usize>(pair: &Pair<D>, h: f64, dynamic_viscosity: f64) -> Vector<D> {
    let factor = pair.m_j * 2.0 * dynamic_viscosity * pair.r_ij.dot(pair.grad_w)
        / (pair.rho_i * pair.rho_j * (pair.r * pair.r + 0.01 * h * h));
    pair.v_ij * factor
}
