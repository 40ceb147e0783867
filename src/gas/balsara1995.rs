//! The Balsara (1995, J. Comput. Phys. 121, 357) limiter: artificial
//! viscosity scaled by `f_i = |∇·v|/(|∇·v| + |∇×v| + ε c_i/h_i)`, close to 1 in
//! a compression and to 0 in a shear flow, where viscosity would only damp the
//! vorticity. `ε` = [`EPSILON`] keeps it finite where both vanish.

/// `ε`, against division by zero in a flow at rest.
pub const EPSILON: f64 = 1e-4;

/// `f_i`.
#[inline]
pub fn limiter(divergence: f64, curl: f64, sound_speed: f64, h: f64) -> f64 {
    let d = divergence.abs();
    let floor = if h > 0.0 { EPSILON * sound_speed / h } else { 0.0 };
    let total = d + curl.abs() + floor;
    if total > 0.0 { d / total } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compression_keeps_viscosity_and_shear_removes_it() {
        assert!(limiter(-10.0, 0.0, 1.0, 0.01) > 0.999);
        assert!(limiter(-0.01, 10.0, 1.0, 0.01) < 0.002);
        assert_eq!(limiter(0.0, 0.0, 0.0, 0.01), 0.0);
        assert!((limiter(1.0, 1.0, 0.0, 0.01) - 0.5).abs() < 1e-15);
    }
}
