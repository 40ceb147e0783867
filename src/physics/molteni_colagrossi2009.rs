//! Density diffusion, δ-SPH: Molteni, D. & Colagrossi, A. (2009), "A simple
//! procedure to improve the pressure evaluation in hydrodynamic context using
//! the SPH", Comput. Phys. Commun. 180, 861–872:
//! `dρ_i/dt += δ h c₀ Σ_j ψ_ij·∇_i W_ij · m_j/ρ_j`, `ψ_ij = 2 (ρ_j − ρ_i) (x_j − x_i)/|x_ij|²`.
//!
//! It damps the spurious high-frequency pressure noise of the continuity
//! equation. `δ` is dimensionless (0.1 is usual), `h` the smoothing length.
//! Applied between fluid particles only.
//!
//! Under gravity the density difference is taken relative to its hydrostatic
//! part, `ρ_j − ρ_i − ρ₀ g·(x_j − x_i)/c₀²` (Fourtakas, Dominguez, Vacondio &
//! Rogers 2019, Comput. Fluids 190, 346–361, linearised): otherwise the term
//! diffuses the hydrostatic stratification itself and bends the pressure
//! away from `ρ₀ g d`.

use crate::math::Vector;
use crate::physics::pair::Pair;

/// The contribution of `j` to `dρ_i/dt` (kg/m³/s); `hydrostatic` is
/// `ρ₀ g / c₀²` (zero without gravity).
#[inline(always)]
pub fn density_rate<const D: usize>(
    pair: &Pair<D>,
    delta: f64,
    h: f64,
    sound_speed: f64,
    hydrostatic: Vector<D>,
) -> f64 {
    // x_j − x_i = −r_ij.
    let excess = pair.rho_j - pair.rho_i + hydrostatic.dot(pair.r_ij);
    // ψ_ij·∇_i W with (x_j − x_i)·∇_i W = −r_ij·∇_i W.
    let psi_dot_grad = -2.0 * excess * pair.r_ij.dot(pair.grad_w) / (pair.r * pair.r);
    delta * h * sound_speed * psi_dot_grad * pair.m_j / pair.rho_j
}
