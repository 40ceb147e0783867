//! Pressure–energy SPH (Hopkins 2013, MNRAS 428, 2840, §2.3, with its
//! grad-h terms; Saitoh & Makino 2013's density-independent SPH): the
//! pressure is smoothed directly, `P̄_i = (γ − 1) Σ_j m_j u_j W_ij(h_i)`,
//! instead of being `(γ − 1) ρ_i u_i`. At a contact in pressure balance,
//! where `ρ` and `u` jump and `ρu` does not, `P̄` has no blip, so the
//! momentum equation has none of the standard scheme's "surface tension"
//! there, which damps shear instabilities across density contrasts.
//!
//! With `x_i = (γ − 1) m_i u_i` the particle volume is `x_i/P̄_i`; the
//! Lagrangian `Σ ½ m v² − Σ m u` with `h` set by the density, as in the
//! standard scheme (`ρ_i h_i^D = m_i η^D`), gives
//! ```text
//! a_i     = −Σ_j (γ−1)² m_j u_i u_j [f_ij/P̄_i ∇W_ij(h_i) + f_ji/P̄_j ∇W_ij(h_j)]
//! du_i/dt =  Σ_j (γ−1)² m_j u_i u_j f_ij/P̄_i v_ij·∇W_ij(h_i)
//! f_ij    = 1 − ǔ_i/u_j,   ǔ_i = h_i (∂P̄_i/∂h_i) / (D (γ−1) ρ_i Ω_i)
//! ```
//! so that the pair term of `∇W_ij(h_i)` is `m_j k_i (u_j − ǔ_i)` with
//! `k_i = (γ − 1) u_i/(ρ_i ū_i)` and the smoothed energy `ū_i = P̄_i/((γ − 1) ρ_i)`.
//! The same pair term in the standard scheme is `m_j P_i/(Ω_i ρ_i²)`; for a
//! uniform `u` the two agree (`ū = u`, `ǔ = u (Ω − 1)/Ω`). The two sums
//! cancel in the total energy pair by pair, as the standard scheme's do.
//!
//! The per-particle values are kept as energies (`ū_i`, `ǔ_i`) so that a
//! particle between its updates (individual time steps) shows its neighbours
//! `P̄ = (γ − 1) ρ ū` at its predicted density.

use crate::kernels::{Kernel, ScaledKernel};

/// `(ū_i, ǔ_i)` of particle `i` at its smoothing length `h` (support `H =
/// 2h` of `w`), density `ρ_i` and grad-h factor `Ω_i`, from its own `m_i u_i`
/// and its neighbours' `(r_ij, m_j u_j)` (any beyond the support count
/// nothing).
pub fn smoothed_energies<K: Kernel, const D: usize>(
    w: &ScaledKernel<K, D>,
    own: f64,
    rho: f64,
    omega: f64,
    neighbours: impl Iterator<Item = (f64, f64)>,
) -> (f64, f64) {
    let d = D as f64;
    let at_zero = w.w(0.0);
    // Σ m u W and Σ m u (D W + r dW/dr) = −h Σ m u ∂W/∂h.
    let (mut sum, mut slope) = (own * at_zero, own * d * at_zero);
    for (r, mu) in neighbours {
        if r < w.support_radius() {
            let value = w.w(r);
            sum += mu * value;
            slope += mu * (d * value + r * w.dw_dr(r));
        }
    }
    (sum / rho, -slope / (d * rho * omega))
}

/// `k_i = (γ − 1) u_i/(ρ_i ū_i)`, the factor of the pair terms (0 for a
/// particle with no internal energy, whose `ū` may vanish too).
#[inline]
pub fn factor(gamma: f64, u: f64, rho: f64, smoothed: f64) -> f64 {
    if u == 0.0 { 0.0 } else { (gamma - 1.0) * u / (rho * smoothed) }
}

/// The pair term of `∇W_ij(h_i)` per unit of `m_j`: `k_i (u_j − ǔ_i)`.
#[inline]
pub fn pair_term(factor_i: f64, correction_i: f64, u_j: f64) -> f64 {
    factor_i * (u_j - correction_i)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::bspline::Cubic;
    use crate::physics::springel_hernquist2002::SUPPORT_PER_H;

    /// The distances of a 2D lattice of spacing 1 from its point at the origin, out to `reach`.
    fn lattice(reach: f64) -> Vec<f64> {
        let n = reach.ceil() as i32;
        let mut r = Vec::new();
        for a in -n..=n {
            for b in -n..=n {
                if (a, b) != (0, 0) {
                    r.push(((a * a + b * b) as f64).sqrt());
                }
            }
        }
        r
    }

    /// With a uniform `u` the pressure–energy pair term is the standard
    /// scheme's `P/(Ω ρ²)`, at the density and `Ω` of the same sums.
    #[test]
    fn a_uniform_energy_gives_the_standard_pressure_term() {
        let (h, m, u, gamma) = (1.3, 0.7, 2.5, 5.0 / 3.0);
        let w = ScaledKernel::<Cubic, 2>::new(Cubic, SUPPORT_PER_H * h);
        let r = lattice(SUPPORT_PER_H * h);
        // ρ and Ω = 1 + h/(Dρ) ∂ρ/∂h, ∂W/∂h = −(D W + r W')/h.
        let rho = m * w.w(0.0) + r.iter().map(|&r| m * w.w(r)).sum::<f64>();
        let drho = -(m * 2.0 * w.w(0.0) + r.iter().map(|&r| m * (2.0 * w.w(r) + r * w.dw_dr(r))).sum::<f64>()) / h;
        let omega = 1.0 + h / (2.0 * rho) * drho;
        let (smoothed, correction) = smoothed_energies(&w, m * u, rho, omega, r.iter().map(|&r| (r, m * u)));
        assert!((smoothed / u - 1.0).abs() < 1e-14, "ū = {smoothed} against u = {u}");
        assert!((correction / (u * (omega - 1.0) / omega) - 1.0).abs() < 1e-12, "ǔ = {correction}");
        let standard = (gamma - 1.0) * rho * u / (omega * rho * rho);
        let term = pair_term(factor(gamma, u, rho, smoothed), correction, u);
        assert!((term / standard - 1.0).abs() < 1e-12, "{term} against {standard}");
    }

    /// `ǔ_i` is `h ∂P̄/∂h/(D (γ−1) ρ Ω)` by a central difference of `P̄` in `h`.
    #[test]
    fn the_correction_is_the_smoothed_pressures_slope_in_h() {
        let (h, gamma, rho, omega) = (1.1, 1.4, 0.9, 1.05);
        let r = lattice(3.0);
        let energy = |r: f64| 1.0 + 0.3 * r;
        let pbar = |h: f64| {
            let w = ScaledKernel::<Cubic, 2>::new(Cubic, SUPPORT_PER_H * h);
            (gamma - 1.0) * (w.w(0.0) + r.iter().map(|&r| energy(r) * w.w(r)).sum::<f64>())
        };
        let w = ScaledKernel::<Cubic, 2>::new(Cubic, SUPPORT_PER_H * h);
        let (smoothed, correction) = smoothed_energies(&w, 1.0, rho, omega, r.iter().map(|&r| (r, energy(r))));
        assert!((smoothed * (gamma - 1.0) * rho / pbar(h) - 1.0).abs() < 1e-14);
        let step = 1e-5;
        let slope = (pbar(h + step) - pbar(h - step)) / (2.0 * step);
        let expect = h * slope / (2.0 * (gamma - 1.0) * rho * omega);
        assert!((correction / expect - 1.0).abs() < 1e-7, "ǔ = {correction} against {expect}");
    }
}
