//! The artificial-viscosity switch of Cullen & Dehnen (2010, MNRAS 408,
//! 669), in the form Phantom runs it (Price et al. 2018, PASA 35, e031,
//! §2.2.9): a shock is told from a compression by the *rate* at which the
//! flow converges, `d(∇·v)/dt < 0`, so viscosity rises ahead of a shock and
//! stays off in a smooth convergent or shearing flow:
//! ```text
//! A_i = ξ_i max(−d(∇·v_i)/dt, 0),   ξ_i = max(−∇·v_i, 0)² / (max(−∇·v_i, 0)² + |∇×v_i|²)
//! α_loc,i = clamp(10 h_i² A_i / c_i², α_min, α_max)
//! ```
//! with `d(∇·v)/dt = ∇·a − Σ_ab ∂_a v_b ∂_b v_a` from the particles' last
//! accelerations. At the start of each of its steps a particle takes
//! `α_loc` if that is higher, else decays towards it over the step `Δt`,
//! implicitly: `α ← (α + Δt α_loc/τ)/(1 + Δt/τ)`, `τ = h/(σ c)`, σ =
//! [`DECAY`]. `α_min = 0` is safe: the shock raises `α` before it arrives.

/// `σ` of the decay time `τ = h/(σ c)`.
pub const DECAY: f64 = 0.1;

/// The factor of `α_loc = SOURCE h² A / c²`.
pub const SOURCE: f64 = 10.0;

/// `ξ`: 1 in a pure compression, 0 in a pure shear or an expansion (and 1
/// where the flow is at rest, where `A` vanishes anyway).
#[inline]
pub fn shock_limiter(divergence: f64, curl: f64) -> f64 {
    let compression = (-divergence).max(0.0).powi(2);
    let total = compression + curl * curl;
    if total > f64::EPSILON { compression / total } else { 1.0 }
}

/// `α_loc` of a particle from its `d(∇·v)/dt`, `∇·v`, `|∇×v|`, `h` and `c`.
#[inline]
pub fn local_alpha(
    divergence_rate: f64,
    divergence: f64,
    curl: f64,
    h: f64,
    sound_speed: f64,
    alpha_min: f64,
    alpha_max: f64,
) -> f64 {
    let source = SOURCE * h * h * shock_limiter(divergence, curl) * (-divergence_rate).max(0.0);
    let c2 = sound_speed * sound_speed;
    if c2 > f64::EPSILON { (source / c2).clamp(alpha_min, alpha_max) } else { alpha_min }
}

/// `α` at the start of a step of length `dt`, from the last `α` and `α_loc`.
#[inline]
pub fn next_alpha(alpha: f64, alpha_loc: f64, dt: f64, h: f64, sound_speed: f64) -> f64 {
    if alpha < alpha_loc {
        return alpha_loc;
    }
    let rate = if h > 0.0 { DECAY * sound_speed / h } else { 0.0 };
    (alpha + dt * alpha_loc * rate) / (1.0 + dt * rate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_steepening_compression_raises_alpha_and_shear_does_not() {
        // A pure compression converging faster: ξ = 1, α_loc = 10 h² |d∇·v/dt| / c².
        let (h, c) = (0.01, 1.0);
        let alpha = local_alpha(-500.0, -2.0, 0.0, h, c, 0.0, 1.0);
        assert!((alpha - 10.0 * h * h * 500.0).abs() < 1e-12, "α_loc = {alpha}");
        // Strong enough, it saturates at α_max.
        assert_eq!(local_alpha(-1e6, -2.0, 0.0, h, c, 0.0, 1.0), 1.0);
        // Slowing convergence, or expansion: no source, α_min.
        assert_eq!(local_alpha(500.0, -2.0, 0.0, h, c, 0.0, 1.0), 0.0);
        // An expansion with vorticity: ξ = 0. (A curl-free one that slows
        // down keeps ξ = 1, as in Phantom: the flow is about to converge.)
        assert_eq!(local_alpha(-500.0, 2.0, 1.0, h, c, 0.05, 1.0), 0.05);
        assert!(local_alpha(-500.0, 2.0, 0.0, h, c, 0.05, 1.0) > 0.05);
        // A shear-dominated flow: ξ ≈ |∇·v|²/|∇×v|², the source nearly gone.
        let shear = local_alpha(-500.0, -0.01, 10.0, h, c, 0.0, 1.0);
        assert!(shear < 1e-6 * alpha, "α_loc in shear {shear}");
        assert!((shock_limiter(-1.0, 1.0) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn alpha_jumps_up_and_decays_implicitly() {
        // Below α_loc: straight to it.
        assert_eq!(next_alpha(0.1, 0.8, 1e-3, 0.01, 1.0), 0.8);
        // Above: towards α_loc over τ = h/(σ c) = 0.1, implicit (never past it).
        let (h, c, dt) = (0.01, 1.0, 0.05);
        let next = next_alpha(1.0, 0.0, dt, h, c);
        assert!((next - 1.0 / (1.0 + dt * DECAY * c / h)).abs() < 1e-15, "α = {next}");
        assert!(next_alpha(1.0, 0.2, 1e3, h, c) > 0.2);
        // Many short steps: the exponential decay exp(−t/τ).
        let mut alpha = 1.0;
        for _ in 0..10_000 {
            alpha = next_alpha(alpha, 0.0, 1e-5, h, c);
        }
        assert!((alpha - (-0.1f64 / (h / (DECAY * c))).exp()).abs() < 1e-4, "α = {alpha}");
    }
}
