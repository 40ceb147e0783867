//! Monaghan, J. J. (1992), "Smoothed particle hydrodynamics", Annu. Rev.
//! Astron. Astrophys. 30, eq. (4.1)–(4.2): the artificial viscosity
//! `Π_ij = (−α c̄ μ_ij + β μ_ij²)/ρ̄_ij` for approaching pairs (`v_ij·r_ij < 0`),
//! `μ_ij = h v_ij·r_ij/(r² + 0.01 h²)`, and `dv_i/dt = −Σ_j m_j Π_ij ∇_i W_ij`.
//! `α`, `β` are dimensionless.

use crate::math::Vector;
use crate::physics::pair::Pair;

/// The acceleration of `i` due to `j` (m/s²); `h` is the smoothing length.
#[inline(always)]
pub fn acceleration<const D: usize>(pair: &Pair<D>, h: f64, alpha: f64, beta: f64) -> Vector<D> {
    let vr = pair.v_ij.dot(pair.r_ij);
    if vr >= 0.0 {
        return Vector::zeros();
    }
    let mu = h * vr / (pair.r * pair.r + 0.01 * h * h);
    let c = 0.5 * (pair.c_i + pair.c_j);
    let rho = 0.5 * (pair.rho_i + pair.rho_j);
    let pi = (-alpha * c * mu + beta * mu * mu) / rho;
    pair.grad_w * (-pair.m_j * pi)
}
