//! Particle shifting: Lind, S. J., Xu, R., Stansby, P. K. & Rogers, B. D.
//! (2012), "Incompressible smoothed particle hydrodynamics for free-surface
//! flows: a generalised diffusion-based algorithm for stability and
//! validations for impulsive flows and propagating waves", J. Comput. Phys.
//! 231, 1499–1523, eq. (22)–(24).
//!
//! Each step a particle also moves by `δr_i = −A h |v_i| Δt ∇C_i`, down the
//! gradient of the particle concentration `C_i = Σ_j (m_j/ρ_j) W_ij`, which
//! keeps the particles evenly spread where the flow would string them out
//! (stagnation points, the Taylor–Green vortex). `A` is dimensionless (about
//! 1–6; 2 in the paper), `h` the smoothing length. For flows without a free
//! surface: at a surface `∇C` points inward and would pull particles out.

use crate::math::Vector;
use crate::physics::pair::Pair;

/// The contribution of `j` to `∇C_i`.
#[inline(always)]
pub fn concentration_gradient<const D: usize>(pair: &Pair<D>) -> Vector<D> {
    pair.grad_w * (pair.m_j / pair.rho_j)
}

/// The shift `δr_i` for the concentration gradient `grad_c` of a particle with
/// speed `speed` over the step `dt`.
#[inline(always)]
pub fn shift<const D: usize>(grad_c: Vector<D>, factor: f64, h: f64, speed: f64, dt: f64) -> Vector<D> {
    grad_c * (-factor * h * speed * dt)
}
