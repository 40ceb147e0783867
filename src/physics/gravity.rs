//! Gravity as a body acceleration `g` (m/s²) on every fluid particle, the same
//! as the report's body force `ρ_i g` per unit volume.

use crate::math::Vector;

/// The acceleration of gravity `g`.
#[inline(always)]
pub fn acceleration<const D: usize>(g: Vector<D>) -> Vector<D> {
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gravity is the acceleration `g` itself, unscaled.
    #[test]
    fn acceleration_is_g() {
        let g = Vector::new([0.5, 0.0, -9.81]);
        assert_eq!(acceleration(g), g);
    }
}
