//! Small fixed-size linear algebra: the [`Vector`] type every other module uses.
//!
//! The dimension is a const generic, so one code path serves 1D, 2D and 3D; the
//! compiler unrolls the per-component loops for each `D`.

use std::fmt;
use std::ops::{Add, AddAssign, Div, DivAssign, Index, IndexMut, Mul, MulAssign, Neg, Sub, SubAssign};

/// A vector of `D` double-precision components (position, velocity, force, ...).
///
/// ```
/// use sph::math::Vector;
/// let a = Vector::new([3.0, 4.0]);
/// assert_eq!(a.norm(), 5.0);
/// assert_eq!((a * 2.0)[1], 8.0);
/// ```
#[derive(Clone, Copy, PartialEq)]
#[repr(transparent)]
pub struct Vector<const D: usize>(pub [f64; D]);

impl<const D: usize> Vector<D> {
    /// The vector with the given components.
    #[inline(always)]
    pub const fn new(components: [f64; D]) -> Self {
        Self(components)
    }

    /// The zero vector.
    #[inline(always)]
    pub const fn zeros() -> Self {
        Self([0.0; D])
    }

    /// A vector with every component equal to `value`.
    #[inline(always)]
    pub const fn splat(value: f64) -> Self {
        Self([value; D])
    }

    /// A vector whose component `k` is `f(k)`.
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Self(std::array::from_fn(f))
    }

    /// The components as an array.
    #[inline(always)]
    pub const fn to_array(self) -> [f64; D] {
        self.0
    }

    /// The scalar product.
    #[inline(always)]
    pub fn dot(self, other: Self) -> f64 {
        let mut sum = 0.0;
        for k in 0..D {
            sum += self.0[k] * other.0[k];
        }
        sum
    }

    /// The squared Euclidean length.
    #[inline(always)]
    pub fn norm_squared(self) -> f64 {
        self.dot(self)
    }

    /// The Euclidean length.
    #[inline(always)]
    pub fn norm(self) -> f64 {
        self.norm_squared().sqrt()
    }

    /// The component-wise product.
    #[inline(always)]
    pub fn component_mul(self, other: Self) -> Self {
        Self::from_fn(|k| self.0[k] * other.0[k])
    }

    /// Applies `f` to every component.
    #[inline(always)]
    pub fn map(self, mut f: impl FnMut(f64) -> f64) -> Self {
        Self::from_fn(|k| f(self.0[k]))
    }

    /// The largest absolute component (the max norm).
    #[inline(always)]
    pub fn max_abs(self) -> f64 {
        self.0.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
    }

    /// Whether every component is finite (neither NaN nor infinite).
    #[inline(always)]
    pub fn is_finite(self) -> bool {
        self.0.iter().all(|x| x.is_finite())
    }
}

impl<const D: usize> Default for Vector<D> {
    fn default() -> Self {
        Self::zeros()
    }
}

impl<const D: usize> fmt::Debug for Vector<D> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.0)
    }
}

impl<const D: usize> From<[f64; D]> for Vector<D> {
    fn from(components: [f64; D]) -> Self {
        Self(components)
    }
}

impl<const D: usize> Index<usize> for Vector<D> {
    type Output = f64;
    #[inline(always)]
    fn index(&self, k: usize) -> &f64 {
        &self.0[k]
    }
}

impl<const D: usize> IndexMut<usize> for Vector<D> {
    #[inline(always)]
    fn index_mut(&mut self, k: usize) -> &mut f64 {
        &mut self.0[k]
    }
}

macro_rules! componentwise {
    ($trait:ident, $method:ident, $assign_trait:ident, $assign_method:ident, $op:tt) => {
        impl<const D: usize> $trait for Vector<D> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                Self::from_fn(|k| self.0[k] $op other.0[k])
            }
        }
        impl<const D: usize> $assign_trait for Vector<D> {
            #[inline(always)]
            fn $assign_method(&mut self, other: Self) {
                for k in 0..D {
                    self.0[k] = self.0[k] $op other.0[k];
                }
            }
        }
    };
}
componentwise!(Add, add, AddAssign, add_assign, +);
componentwise!(Sub, sub, SubAssign, sub_assign, -);

macro_rules! scalar {
    ($trait:ident, $method:ident, $assign_trait:ident, $assign_method:ident, $op:tt) => {
        impl<const D: usize> $trait<f64> for Vector<D> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, s: f64) -> Self {
                Self::from_fn(|k| self.0[k] $op s)
            }
        }
        impl<const D: usize> $assign_trait<f64> for Vector<D> {
            #[inline(always)]
            fn $assign_method(&mut self, s: f64) {
                for k in 0..D {
                    self.0[k] = self.0[k] $op s;
                }
            }
        }
    };
}
scalar!(Mul, mul, MulAssign, mul_assign, *);
scalar!(Div, div, DivAssign, div_assign, /);

impl<const D: usize> Mul<Vector<D>> for f64 {
    type Output = Vector<D>;
    #[inline(always)]
    fn mul(self, v: Vector<D>) -> Vector<D> {
        v * self
    }
}

impl<const D: usize> Neg for Vector<D> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|x| -x)
    }
}

impl<const D: usize> std::iter::Sum for Vector<D> {
    fn sum<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Self::zeros(), |a, b| a + b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic_is_componentwise() {
        let a = Vector::new([1.0, 2.0, 3.0]);
        let b = Vector::new([0.5, -1.0, 4.0]);
        assert_eq!((a + b).0, [1.5, 1.0, 7.0]);
        assert_eq!((a - b).0, [0.5, 3.0, -1.0]);
        assert_eq!((a * 2.0).0, [2.0, 4.0, 6.0]);
        assert_eq!((2.0 * a).0, [2.0, 4.0, 6.0]);
        assert_eq!((a / 2.0).0, [0.5, 1.0, 1.5]);
        assert_eq!((-a).0, [-1.0, -2.0, -3.0]);
        assert_eq!(a.dot(b), 0.5 - 2.0 + 12.0);
        assert_eq!(a.component_mul(b).0, [0.5, -2.0, 12.0]);
        let mut c = a;
        c += b;
        c -= b;
        c *= 3.0;
        c /= 3.0;
        assert_eq!(c, a);
        assert_eq!([a, b].into_iter().sum::<Vector<3>>(), a + b);
    }

    #[test]
    fn norms() {
        let v = Vector::new([-3.0, 4.0]);
        assert_eq!(v.norm_squared(), 25.0);
        assert_eq!(v.norm(), 5.0);
        assert_eq!(v.max_abs(), 4.0);
        assert!(v.is_finite());
        assert!(!Vector::new([f64::NAN]).is_finite());
        assert_eq!(Vector::<1>::new([-2.0]).norm(), 2.0);
    }
}
