//! The simulation box: an axis-aligned box whose axes are each open or periodic.
//!
//! On a periodic axis positions live in `[min, max)` and the separation of two
//! particles is the *minimum image*: the shortest of the periodic copies. On an
//! open axis the box only records the region of interest (for set-ups, plots and
//! the cell grid); particles may leave it.

use crate::math::Vector;
use thiserror::Error;

/// A domain that cannot be built, with the offending value.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DomainError {
    /// An extent is not strictly positive and finite.
    #[error("box axis {axis}: the extent must satisfy min < max and both be finite, got [{min}, {max}]")]
    BadExtent {
        /// The axis (0 = x).
        axis: usize,
        /// The lower bound given.
        min: f64,
        /// The upper bound given.
        max: f64,
    },
}

/// An axis-aligned box, open or periodic per axis.
///
/// ```
/// use sph::{domain::Domain, math::Vector};
/// let unit = Domain::<2>::periodic_cube(1.0).unwrap();
/// // Wrapping brings a position back into [0, 1).
/// assert_eq!(unit.wrap(Vector::new([1.25, -0.25])).0, [0.25, 0.75]);
/// // The minimum-image separation of two particles across the boundary.
/// let d = unit.separation(Vector::new([0.05, 0.5]), Vector::new([0.95, 0.5]));
/// assert!((d[0] - 0.1).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain<const D: usize> {
    min: Vector<D>,
    max: Vector<D>,
    periodic: [bool; D],
    length: Vector<D>,
    half_length: Vector<D>,
}

impl<const D: usize> Domain<D> {
    /// A box `[min, max)` with the given periodic axes.
    pub fn new(min: Vector<D>, max: Vector<D>, periodic: [bool; D]) -> Result<Self, DomainError> {
        for axis in 0..D {
            let (lo, hi) = (min[axis], max[axis]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(DomainError::BadExtent { axis, min: lo, max: hi });
            }
        }
        let length = max - min;
        Ok(Self { min, max, periodic, length, half_length: length * 0.5 })
    }

    /// The periodic box `[0, side)^D`, the set-up of the density study.
    pub fn periodic_cube(side: f64) -> Result<Self, DomainError> {
        Self::new(Vector::zeros(), Vector::splat(side), [true; D])
    }

    /// The open box `[0, side)^D` (no axis periodic).
    pub fn open_cube(side: f64) -> Result<Self, DomainError> {
        Self::new(Vector::zeros(), Vector::splat(side), [false; D])
    }

    /// The lower corner.
    pub fn min(&self) -> Vector<D> {
        self.min
    }

    /// The upper corner.
    pub fn max(&self) -> Vector<D> {
        self.max
    }

    /// The edge lengths `max - min`.
    pub fn length(&self) -> Vector<D> {
        self.length
    }

    /// Which axes are periodic.
    pub fn periodic(&self) -> [bool; D] {
        self.periodic
    }

    /// Whether any axis is periodic.
    pub fn any_periodic(&self) -> bool {
        self.periodic.iter().any(|&p| p)
    }

    /// The volume (area in 2D, length in 1D) of the box.
    pub fn volume(&self) -> f64 {
        self.length.0.iter().product()
    }

    /// The largest support radius the minimum image allows: just below half the
    /// shortest periodic edge, or infinity if no axis is periodic.
    pub fn max_radius(&self) -> f64 {
        (0..D).filter(|&k| self.periodic[k]).map(|k| self.half_length[k]).fold(f64::INFINITY, f64::min)
    }

    /// Whether `x` lies in `[min, max)` on every axis.
    pub fn contains(&self, x: Vector<D>) -> bool {
        (0..D).all(|k| x[k] >= self.min[k] && x[k] < self.max[k])
    }

    /// The first periodic axis along which `x` lies outside `[min, max)`, if any.
    /// Open axes never count: particles may leave the box along them. A NaN
    /// coordinate on a periodic axis counts as outside.
    pub fn periodic_axis_outside(&self, x: Vector<D>) -> Option<usize> {
        (0..D).find(|&k| self.periodic[k] && !(x[k] >= self.min[k] && x[k] < self.max[k]))
    }

    /// Maps a position into `[min, max)` along every periodic axis; open axes are
    /// left as they are.
    #[inline]
    pub fn wrap(&self, mut x: Vector<D>) -> Vector<D> {
        for k in 0..D {
            if self.periodic[k] {
                x[k] = wrap_coordinate(x[k], self.min[k], self.length[k]);
            }
        }
        x
    }

    /// The separation `a - b`, taking the nearest periodic image on periodic
    /// axes. Both points must lie inside the box on periodic axes (see [`wrap`]).
    ///
    /// This is the one definition of a pair's separation: every neighbour search
    /// and every force computes it through this function, so fast paths agree
    /// with the brute-force reference to the last bit.
    ///
    /// [`wrap`]: Self::wrap
    #[inline(always)]
    pub fn separation(&self, a: Vector<D>, b: Vector<D>) -> Vector<D> {
        let mut d = a - b;
        for k in 0..D {
            if self.periodic[k] {
                d[k] = minimum_image(d[k], self.length[k], self.half_length[k]);
            }
        }
        d
    }
}

/// One coordinate wrapped into `[min, min + length)`.
#[inline]
fn wrap_coordinate(x: f64, min: f64, length: f64) -> f64 {
    let mut t = x - min;
    if !(0.0..length).contains(&t) {
        t -= length * (t / length).floor();
        // Rounding can land exactly on `length` (for tiny negative t) or just below 0.
        if t >= length {
            t -= length;
        }
        if t < 0.0 {
            t = 0.0;
        }
    }
    let wrapped = min + t;
    // min + t may round up to min + length.
    if wrapped >= min + length { min } else { wrapped }
}

/// The minimum image of one separation component `d`, with `|d| < length`.
#[inline(always)]
pub fn minimum_image(d: f64, length: f64, half_length: f64) -> f64 {
    if d > half_length {
        d - length
    } else if d < -half_length {
        d + length
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_empty_or_infinite_extents() {
        assert!(Domain::<2>::periodic_cube(0.0).is_err());
        assert!(Domain::<2>::periodic_cube(-1.0).is_err());
        assert!(Domain::<1>::periodic_cube(f64::INFINITY).is_err());
        assert!(Domain::<1>::periodic_cube(f64::NAN).is_err());
    }

    #[test]
    fn wrap_lands_in_half_open_box() {
        let d = Domain::<1>::new(Vector::new([-1.0]), Vector::new([2.0]), [true]).unwrap();
        for x in [-1.0, -4.0, 2.0, 5.0, 1.999, -1e-17 - 1.0, 2.0 + 1e-15, 1e9 + 0.3, -7.5] {
            let w = d.wrap(Vector::new([x]))[0];
            assert!((-1.0..2.0).contains(&w), "{x} -> {w}");
            // The wrapped coordinate is a periodic image of x.
            let shift = (x - w) / 3.0;
            assert!((shift - shift.round()).abs() < 1e-6, "{x} -> {w}");
        }
        // Tiny negative offsets must not round up to the upper bound.
        let unit = Domain::<1>::periodic_cube(1.0).unwrap();
        assert!(unit.wrap(Vector::new([-1e-300]))[0] < 1.0);
        assert!(unit.wrap(Vector::new([-1e-17]))[0] < 1.0);
    }

    #[test]
    fn only_periodic_axes_bound_the_positions() {
        let d = Domain::<3>::new(Vector::zeros(), Vector::splat(1.0), [false, true, true]).unwrap();
        assert_eq!(d.periodic_axis_outside(Vector::new([5.0, 0.5, 0.0])), None);
        assert_eq!(d.periodic_axis_outside(Vector::new([0.5, 1.0, 0.5])), Some(1));
        assert_eq!(d.periodic_axis_outside(Vector::new([-3.0, 0.5, -1e-300])), Some(2));
        assert_eq!(d.periodic_axis_outside(Vector::new([0.5, f64::NAN, 0.5])), Some(1));
    }

    #[test]
    fn open_axes_are_not_wrapped() {
        let d = Domain::<2>::new(Vector::zeros(), Vector::splat(1.0), [true, false]).unwrap();
        assert_eq!(d.wrap(Vector::new([1.5, 1.5])).0, [0.5, 1.5]);
        assert_eq!(d.separation(Vector::new([0.9, 0.9]), Vector::new([0.1, 0.1])).0[1], 0.8);
        assert!((d.separation(Vector::new([0.9, 0.9]), Vector::new([0.1, 0.1]))[0] + 0.2).abs() < 1e-15);
        assert_eq!(d.max_radius(), 0.5);
        assert_eq!(Domain::<2>::open_cube(1.0).unwrap().max_radius(), f64::INFINITY);
    }

    #[test]
    fn separation_is_shortest_image_and_antisymmetric() {
        let d = Domain::<3>::periodic_cube(2.0).unwrap();
        let a = Vector::new([0.1, 1.9, 1.0]);
        let b = Vector::new([1.9, 0.1, 1.5]);
        let s = d.separation(a, b);
        let expect = [0.2, -0.2, -0.5];
        for k in 0..3 {
            assert!((s[k] - expect[k]).abs() < 1e-14);
        }
        assert_eq!(d.separation(b, a), -s);
        assert_eq!(d.volume(), 8.0);
    }
}
