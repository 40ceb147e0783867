//! Damping zones (sponge layers) that absorb waves at the end of a tank: in
//! a zone beginning at the plane through `start` normal to `end − start` and
//! reaching full strength at `end`, each step multiplies the fluid's
//! velocities by `exp(−σ f² dt)`, with `f` the distance into the zone over
//! its length (capped at 1) and `σ` the rate at full strength (1/s). The
//! quadratic ramp lets a wave enter without reflecting off the zone's edge.

use crate::math::Vector;

/// A damping zone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Damping<const D: usize> {
    /// Where the zone begins (m).
    pub start: Vector<D>,
    /// The unit direction into the zone.
    pub direction: Vector<D>,
    /// The distance from `start` to full strength (m, > 0).
    pub length: f64,
    /// The rate `σ` at full strength (1/s).
    pub rate: f64,
}

impl<const D: usize> Damping<D> {
    /// The zone from `start` to `end` (distinct points) at rate `rate`.
    pub fn new(start: Vector<D>, end: Vector<D>, rate: f64) -> Self {
        let length = (end - start).norm();
        Self { start, direction: (end - start) / length, length, rate }
    }

    /// The factor a velocity at `x` is multiplied by over a step `dt`: 1
    /// outside the zone.
    pub fn factor(&self, x: Vector<D>, dt: f64) -> f64 {
        let f = ((x - self.start).dot(self.direction) / self.length).min(1.0);
        if f <= 0.0 { 1.0 } else { (-self.rate * f * f * dt).exp() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_factor_ramps_quadratically_from_start_to_end() {
        let zone = Damping::<2>::new(Vector::new([2.0, 0.0]), Vector::new([4.0, 0.0]), 10.0);
        assert_eq!(zone.factor(Vector::new([1.9, 0.3]), 0.01), 1.0);
        assert_eq!(zone.factor(Vector::new([2.0, 0.3]), 0.01), 1.0);
        let half = zone.factor(Vector::new([3.0, -0.2]), 0.01);
        assert!((half - (-10.0f64 * 0.25 * 0.01).exp()).abs() < 1e-15);
        let full = (-10.0f64 * 0.01).exp();
        assert!((zone.factor(Vector::new([4.0, 0.0]), 0.01) - full).abs() < 1e-15);
        assert!((zone.factor(Vector::new([9.0, 0.0]), 0.01) - full).abs() < 1e-15, "full strength beyond the end");
    }
}
