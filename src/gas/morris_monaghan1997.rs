//! The artificial-viscosity switch of Morris & Monaghan (1997, J. Comput.
//! Phys. 136, 41), in the form of Rosswog et al. (2000): each particle
//! carries its own `α_i`, raised where the flow is compressed and decaying
//! towards `α_min` elsewhere,
//! ```text
//! dα_i/dt = −(α_i − α_min)/τ_i + max(−∇·v_i, 0) (α_max − α_i),   τ_i = h_i/(σ c_i)
//! ```
//! with `σ` = [`DECAY`] (so `α` relaxes within a few smoothing lengths behind a
//! shock). `α_max` bounds it from above: the source vanishes there.

/// `σ` of the decay time `τ = h/(σ c)`.
pub const DECAY: f64 = 0.1;

/// `dα/dt` of a particle.
#[inline]
pub fn alpha_rate(alpha: f64, alpha_min: f64, alpha_max: f64, divergence: f64, h: f64, sound_speed: f64) -> f64 {
    let decay = if h > 0.0 { (alpha - alpha_min) * DECAY * sound_speed / h } else { 0.0 };
    -decay + (-divergence).max(0.0) * (alpha_max - alpha)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compression_raises_alpha_and_it_decays_elsewhere() {
        // At α_min in an expanding flow: no change.
        assert_eq!(alpha_rate(0.1, 0.1, 1.0, 2.0, 0.01, 1.0), 0.0);
        // Compression: the source (α_max − α)|∇·v|.
        assert!((alpha_rate(0.1, 0.1, 1.0, -3.0, 0.01, 1.0) - 2.7).abs() < 1e-12);
        // No compression: decay at σ c/h.
        assert!((alpha_rate(0.6, 0.1, 1.0, 0.0, 0.01, 1.0) + 0.5 * DECAY * 100.0).abs() < 1e-12);
        // At α_max the source stops.
        assert!(alpha_rate(1.0, 0.1, 1.0, -1e3, 0.01, 0.0) == 0.0);
    }
}
