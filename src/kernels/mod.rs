//! Smoothing kernels with exact normalisation in 1, 2 and 3 dimensions.
//!
//! Convention (one meaning everywhere): `h` is the **compact support radius**,
//! `q = r / h`, and
//!
//! ```text
//! W(r, h) = C_d / h^d · f(q),   f(q) = 0 for q ≥ 1,
//! ```
//!
//! so `∫ W dV = 1` in `d` dimensions. A kernel provides its dimensionless shape
//! `f`, its derivatives and its normalisations `C_d`; the trait derives `W`,
//! `dW/dr`, `∇W` and `∇²W` from them.
//!
//! | name | family | shape `f(q)` | `H/h` |
//! |---|---|---|---|
//! | `cubic` | [`bspline::Cubic`] (M4) | `(1−q)³₊ − 4(½−q)³₊` | 2 |
//! | `quartic` | [`bspline::Quartic`] (M5) | `(1−q)⁴₊ − 5(⅗−q)⁴₊ + 10(⅕−q)⁴₊` | 2.5 |
//! | `quintic` | [`bspline::Quintic`] (M6) | `(1−q)⁵₊ − 6(⅔−q)⁵₊ + 15(⅓−q)⁵₊` | 3 |
//! | `wendland-c2` | [`wendland::WendlandC2`] | `(1−q)⁴(1+4q)` (1D: `(1−q)³(1+3q)`) | 2 |
//! | `wendland-c4` | [`wendland::WendlandC4`] | `(1−q)⁶(1+6q+35q²/3)` (1D: `(1−q)⁵(1+5q+8q²)`) | 2 |
//! | `wendland-c6` | [`wendland::WendlandC6`] | `(1−q)⁸(1+8q+25q²+32q³)` (1D: `(1−q)⁷(1+7q+19q²+21q³)`) | 2 |
//! | `poly6` | [`muller::Poly6`] | `(1−q²)³` | 2 |
//! | `spiky` | [`muller::Spiky`] | `(1−q)³` | 2 |
//! | `viscosity` | [`muller::Viscosity`] | for its Laplacian only; singular at `r = 0` | 2 |
//!
//! `H/h` ([`Kernel::smoothing_length_ratio`]) converts the support radius to
//! the smoothing length `h` of the papers, for the terms whose formulas use
//! it: the conventional ratio of each family (Monaghan 1992 and Morris et al.
//! 1997 for the B-splines, Dehnen & Aly 2012 for Wendland's); Müller et al.
//! write `h` for the support itself, and their kernels are as wide as the
//! cubic spline, so they take its ratio.
//!
//! Hot loops are generic over [`Kernel`] and monomorphised through
//! [`KernelKind::visit`]; elsewhere [`KernelKind`] is itself a kernel that
//! dispatches at run time.
//!
//! ```
//! use sph::kernels::{Kernel, KernelKind};
//! let k: KernelKind = "wendland-c2".parse().unwrap();
//! // The 2D normalisation of Wendland C2 is 7/π.
//! assert!((k.normalisation(2) - 7.0 / std::f64::consts::PI).abs() < 1e-15);
//! assert_eq!(k.w::<2>(1.0, 1.0), 0.0); // zero at the support radius
//! ```

pub mod bspline;
pub mod muller;
pub mod wendland;

use crate::math::Vector;
use std::fmt;
use std::str::FromStr;

/// A smoothing kernel: a shape `f(q)` on `[0, 1)` and its normalisations.
///
/// Implementors provide the dimensionless shape and its derivatives; the
/// provided methods give the dimensional kernel for a support radius `h`.
/// Every shape method returns 0 for `q ≥ 1`.
pub trait Kernel: Copy + Send + Sync + fmt::Debug + 'static {
    /// The name used on the command line and in scene files.
    fn name(&self) -> &'static str;

    /// The normalisation `C_d` that makes `∫ W dV = 1` in `dim` dimensions
    /// (`dim` = 1, 2 or 3).
    fn normalisation(&self, dim: usize) -> f64;

    /// `H/h`: the support radius in units of the kernel's own smoothing
    /// length `h`, the `h` of the formulas that need one (the `0.01 h²` of
    /// viscosities, δ-SPH's `δ h c₀`, shifting's `A h |v| Δt`): 2 for the cubic
    /// spline (M4), 2.5 for the quartic (M5), 3 for the quintic (M6), 2 for the
    /// Wendland kernels, 2 for Müller's (whose widths are those of the cubic).
    fn smoothing_length_ratio(&self) -> f64;

    /// The shape `f(q)`, zero for `q ≥ 1`.
    fn shape(&self, dim: usize, q: f64) -> f64;

    /// The derivative `f'(q)`, zero for `q ≥ 1`.
    fn shape_derivative(&self, dim: usize, q: f64) -> f64;

    /// The second derivative `f''(q)`, zero for `q ≥ 1`.
    fn shape_second_derivative(&self, dim: usize, q: f64) -> f64;

    /// `f'(q)/q`, the factor of the gradient (`∇W ∝ r_ij f'(q)/q`), zero for
    /// `q ≥ 1`. The default divides, and gives 0 at `q = 0`; kernels whose
    /// `f'` carries a factor `q` override it with the polynomial, which hot
    /// loops evaluate without a division.
    #[inline(always)]
    fn shape_derivative_over_q(&self, dim: usize, q: f64) -> f64 {
        if q > 0.0 { self.shape_derivative(dim, q) / q } else { 0.0 }
    }

    /// The radial Laplacian of the shape, `f''(q) + (dim − 1) f'(q) / q`.
    ///
    /// At `q = 0` the default uses the limit `dim · f''(0)`, valid for kernels
    /// with `f'(0) = 0`; kernels with a cusp or a singularity override it.
    fn shape_laplacian(&self, dim: usize, q: f64) -> f64 {
        if q == 0.0 {
            dim as f64 * self.shape_second_derivative(dim, 0.0)
        } else {
            self.shape_second_derivative(dim, q) + (dim as f64 - 1.0) * self.shape_derivative(dim, q) / q
        }
    }

    /// Whether `W(0, h)` is finite, so that the kernel can estimate a density
    /// (false for the Müller viscosity kernel in 2D and 3D).
    fn is_finite_at_origin(&self) -> bool {
        true
    }

    /// Whether the kernel is flat at its centre, `f'(0) = 0`, so that
    /// `(dW/dr)/r` stays finite as `r → 0` (true for every kernel but the
    /// spiky and viscosity kernels, whose cusp makes it diverge). Terms built
    /// on `(dW/dr)/r` need no regulariser for such kernels.
    fn flat_at_origin(&self) -> bool {
        true
    }

    /// `W(r, h)` in `D` dimensions.
    #[inline(always)]
    fn w<const D: usize>(&self, r: f64, h: f64) -> f64 {
        ScaledKernel::<Self, D>::new(*self, h).w(r)
    }

    /// `dW/dr` in `D` dimensions.
    #[inline(always)]
    fn dw_dr<const D: usize>(&self, r: f64, h: f64) -> f64 {
        ScaledKernel::<Self, D>::new(*self, h).dw_dr(r)
    }

    /// `∇_i W(|r_ij|, h)` for the separation `r_ij = x_i − x_j` of length `r`;
    /// zero at `r = 0`.
    #[inline(always)]
    fn gradient<const D: usize>(&self, r_ij: Vector<D>, r: f64, h: f64) -> Vector<D> {
        ScaledKernel::<Self, D>::new(*self, h).gradient(r_ij, r)
    }

    /// `∇²W(r, h)` in `D` dimensions.
    #[inline(always)]
    fn laplacian<const D: usize>(&self, r: f64, h: f64) -> f64 {
        ScaledKernel::<Self, D>::new(*self, h).laplacian(r)
    }
}

/// A kernel with its support radius fixed, its dimensional factors precomputed:
/// the form hot loops use.
///
/// ```
/// use sph::kernels::{Kernel, ScaledKernel, wendland::WendlandC2};
/// let w = ScaledKernel::<_, 3>::new(WendlandC2, 0.1);
/// assert_eq!(w.w(0.05), WendlandC2.w::<3>(0.05, 0.1));
/// ```
#[derive(Clone, Copy, Debug)]
pub struct ScaledKernel<K: Kernel, const D: usize> {
    kernel: K,
    h: f64,
    inv_h: f64,
    value_scale: f64,
    derivative_scale: f64,
    laplacian_scale: f64,
}

impl<K: Kernel, const D: usize> ScaledKernel<K, D> {
    /// The kernel `kernel` with support radius `h` in `D` dimensions.
    #[inline(always)]
    pub fn new(kernel: K, h: f64) -> Self {
        let inv_h = 1.0 / h;
        let value_scale = kernel.normalisation(D) * inv_h.powi(D as i32);
        Self {
            kernel,
            h,
            inv_h,
            value_scale,
            derivative_scale: value_scale * inv_h,
            laplacian_scale: value_scale * inv_h * inv_h,
        }
    }

    /// The kernel with its value multiplied by `value` and its derivatives
    /// (gradient, `dW/dr`, Laplacian) by `derivative`: a kernel normalised on a
    /// particle lattice rather than in the continuum (see [`lattice_sum`] and
    /// [`lattice_gradient_moment`]).
    #[inline(always)]
    pub fn normalised(kernel: K, h: f64, value: f64, derivative: f64) -> Self {
        let plain = Self::new(kernel, h);
        Self {
            value_scale: plain.value_scale * value,
            derivative_scale: plain.derivative_scale * derivative,
            laplacian_scale: plain.laplacian_scale * derivative,
            ..plain
        }
    }

    /// The kernel.
    pub fn kernel(&self) -> K {
        self.kernel
    }

    /// The support radius.
    pub fn support_radius(&self) -> f64 {
        self.h
    }

    /// `W(r)`.
    #[inline(always)]
    pub fn w(&self, r: f64) -> f64 {
        self.value_scale * self.kernel.shape(D, r * self.inv_h)
    }

    /// `dW/dr`.
    #[inline(always)]
    pub fn dw_dr(&self, r: f64) -> f64 {
        self.derivative_scale * self.kernel.shape_derivative(D, r * self.inv_h)
    }

    /// `(dW/dr)/r`, so that `∇_i W = r_ij · dw_dr_over_r(r)`; for `r > 0`
    /// (at `r = 0` it is the limit where the kernel has one, else 0).
    #[inline(always)]
    pub fn dw_dr_over_r(&self, r: f64) -> f64 {
        self.derivative_scale * self.inv_h * self.kernel.shape_derivative_over_q(D, r * self.inv_h)
    }

    /// `∇_i W` for the separation `r_ij = x_i − x_j` of length `r > 0`; zero at `r = 0`.
    #[inline(always)]
    pub fn gradient(&self, r_ij: Vector<D>, r: f64) -> Vector<D> {
        if r > 0.0 { r_ij * (self.dw_dr(r) / r) } else { Vector::zeros() }
    }

    /// `∇²W(r)`.
    #[inline(always)]
    pub fn laplacian(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 1.0 { 0.0 } else { self.laplacian_scale * self.kernel.shape_laplacian(D, q) }
    }
}

/// The kernels by name: the run-time choice of the command line and scene files.
///
/// It implements [`Kernel`] by dispatching on every call; hot loops use
/// [`KernelKind::visit`] to run code monomorphised for the concrete kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KernelKind {
    /// Cubic B-spline (M4), [`bspline::Cubic`].
    Cubic,
    /// Quartic B-spline (M5), [`bspline::Quartic`].
    Quartic,
    /// Quintic B-spline (M6), [`bspline::Quintic`].
    Quintic,
    /// Wendland C2, [`wendland::WendlandC2`].
    WendlandC2,
    /// Wendland C4, [`wendland::WendlandC4`].
    WendlandC4,
    /// Wendland C6, [`wendland::WendlandC6`].
    WendlandC6,
    /// Müller et al. 2003 poly6, [`muller::Poly6`].
    Poly6,
    /// Müller et al. 2003 spiky, [`muller::Spiky`].
    Spiky,
    /// Müller et al. 2003 viscosity kernel (Laplacian only), [`muller::Viscosity`].
    Viscosity,
}

/// Code to run with a concrete kernel type, for [`KernelKind::visit`].
pub trait KernelVisitor {
    /// What the visit returns.
    type Output;
    /// Runs with the concrete kernel.
    fn visit<K: Kernel>(self, kernel: K) -> Self::Output;
}

macro_rules! dispatch {
    ($kind:expr, $k:ident => $body:expr) => {
        match $kind {
            KernelKind::Cubic => {
                let $k = bspline::Cubic;
                $body
            }
            KernelKind::Quartic => {
                let $k = bspline::Quartic;
                $body
            }
            KernelKind::Quintic => {
                let $k = bspline::Quintic;
                $body
            }
            KernelKind::WendlandC2 => {
                let $k = wendland::WendlandC2;
                $body
            }
            KernelKind::WendlandC4 => {
                let $k = wendland::WendlandC4;
                $body
            }
            KernelKind::WendlandC6 => {
                let $k = wendland::WendlandC6;
                $body
            }
            KernelKind::Poly6 => {
                let $k = muller::Poly6;
                $body
            }
            KernelKind::Spiky => {
                let $k = muller::Spiky;
                $body
            }
            KernelKind::Viscosity => {
                let $k = muller::Viscosity;
                $body
            }
        }
    };
}

impl KernelKind {
    /// Every kernel, in the order of the documentation.
    pub const ALL: [KernelKind; 9] = [
        KernelKind::Cubic,
        KernelKind::Quartic,
        KernelKind::Quintic,
        KernelKind::WendlandC2,
        KernelKind::WendlandC4,
        KernelKind::WendlandC6,
        KernelKind::Poly6,
        KernelKind::Spiky,
        KernelKind::Viscosity,
    ];

    /// Runs `visitor` with the concrete kernel type of this kind.
    pub fn visit<V: KernelVisitor>(self, visitor: V) -> V::Output {
        dispatch!(self, k => visitor.visit(k))
    }

    /// Runs `visitor` with the concrete kernel type of the B-splines and the
    /// Wendland kernels, and with `KernelKind` itself, which dispatches on
    /// every call, for the three kernels of Müller et al.: seven
    /// monomorphisations of the visitor's code where [`KernelKind::visit`]
    /// makes nine. For code generic over kernel and dimension that is large
    /// and seldom run with the graphics kernels (a whole solver with its
    /// output); those kernels then run it at the speed of run-time dispatch.
    pub fn visit_sharing_muller<V: KernelVisitor>(self, visitor: V) -> V::Output {
        match self {
            KernelKind::Cubic => visitor.visit(bspline::Cubic),
            KernelKind::Quartic => visitor.visit(bspline::Quartic),
            KernelKind::Quintic => visitor.visit(bspline::Quintic),
            KernelKind::WendlandC2 => visitor.visit(wendland::WendlandC2),
            KernelKind::WendlandC4 => visitor.visit(wendland::WendlandC4),
            KernelKind::WendlandC6 => visitor.visit(wendland::WendlandC6),
            KernelKind::Poly6 | KernelKind::Spiky | KernelKind::Viscosity => visitor.visit(self),
        }
    }

    /// The names accepted by [`FromStr`], comma-separated, for messages.
    pub fn names() -> String {
        Self::ALL.iter().map(|k| k.name()).collect::<Vec<_>>().join(", ")
    }
}

impl Kernel for KernelKind {
    fn name(&self) -> &'static str {
        dispatch!(self, k => k.name())
    }
    fn normalisation(&self, dim: usize) -> f64 {
        dispatch!(self, k => k.normalisation(dim))
    }
    fn smoothing_length_ratio(&self) -> f64 {
        dispatch!(self, k => k.smoothing_length_ratio())
    }
    fn shape(&self, dim: usize, q: f64) -> f64 {
        dispatch!(self, k => k.shape(dim, q))
    }
    fn shape_derivative(&self, dim: usize, q: f64) -> f64 {
        dispatch!(self, k => k.shape_derivative(dim, q))
    }
    fn shape_second_derivative(&self, dim: usize, q: f64) -> f64 {
        dispatch!(self, k => k.shape_second_derivative(dim, q))
    }
    fn shape_derivative_over_q(&self, dim: usize, q: f64) -> f64 {
        dispatch!(self, k => k.shape_derivative_over_q(dim, q))
    }
    fn shape_laplacian(&self, dim: usize, q: f64) -> f64 {
        dispatch!(self, k => k.shape_laplacian(dim, q))
    }
    fn is_finite_at_origin(&self) -> bool {
        dispatch!(self, k => k.is_finite_at_origin())
    }
    fn flat_at_origin(&self) -> bool {
        dispatch!(self, k => k.flat_at_origin())
    }
}

impl fmt::Display for KernelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown kernel name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown kernel `{0}`; expected one of: {names}", names = KernelKind::names())]
pub struct UnknownKernel(pub String);

impl FromStr for KernelKind {
    type Err = UnknownKernel;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL.into_iter().find(|k| k.name() == s).ok_or_else(|| UnknownKernel(s.to_string()))
    }
}

/// `Σ_j dx^D W(|x_j|, H)` over the sites `x_j = n dx` (`n ∈ ℤ^D`, the
/// origin included) of a lattice with `H = ratio · dx`: the summation density
/// of a lattice of particles of mass `ρ dx^D`, over `ρ`. It tends to 1 as the
/// support covers more sites (1.005 for Wendland C2 at `H = 3 dx` in 2D,
/// 1.00006 for the quintic spline).
pub fn lattice_sum<const D: usize>(kernel: impl Kernel, ratio: f64) -> f64 {
    let reach = ratio.ceil() as i64;
    let side = 2 * reach + 1;
    let mut sum = 0.0;
    for flat in 0..side.pow(D as u32) {
        let mut rest = flat;
        let mut r2 = 0.0;
        for _ in 0..D {
            let n = (rest % side - reach) as f64;
            rest /= side;
            r2 += n * n;
        }
        sum += kernel.w::<D>(r2.sqrt(), ratio);
    }
    sum
}

/// `−(1/D) Σ_j dx^D r_j·∇W(r_j)` over the sites of the lattice of
/// [`lattice_sum`]: the factor by which SPH gradients (of a linear field,
/// `Σ_j V_j (f_j − f_i) ∇W`) and the Laplacians built on `(dW/dr)/r` come out
/// on the lattice, 1 in the continuum. 0.976 for Wendland C2 at `H = 2 dx` in
/// 2D, 0.997 at `3 dx`: a tank of water at rest on the lattice holds a
/// pressure `1/0.976` times the hydrostatic one unless gradients are divided by it.
pub fn lattice_gradient_moment<const D: usize>(kernel: impl Kernel, ratio: f64) -> f64 {
    let reach = ratio.ceil() as i64;
    let side = 2 * reach + 1;
    let mut sum = 0.0;
    for flat in 0..side.pow(D as u32) {
        let mut rest = flat;
        let mut r2 = 0.0;
        for _ in 0..D {
            let n = (rest % side - reach) as f64;
            rest /= side;
            r2 += n * n;
        }
        let r = r2.sqrt();
        // r·∇W = r dW/dr.
        sum -= r * kernel.dw_dr::<D>(r, ratio);
    }
    sum / D as f64
}

/// `Σ c · (a − q)ⁿ₊` and its first two derivatives in `q`: the piecewise
/// polynomials of the B-splines. The truncation is a clamp, not a branch, so
/// loops over pairs vectorise.
#[inline(always)]
pub(crate) fn truncated_power_sum<const N: usize>(q: f64, n: i32, terms: &[(f64, f64); N], order: u32) -> f64 {
    let mut sum = 0.0;
    for &(c, a) in terms {
        let t = (a - q).max(0.0);
        sum += match order {
            0 => c * t.powi(n),
            1 => -c * n as f64 * t.powi(n - 1),
            _ => c * (n * (n - 1)) as f64 * t.powi(n - 2),
        };
    }
    sum
}

#[cfg(test)]
mod tests;
