//! One templated set of checks, run for every kernel in every dimension.

use super::*;
use std::f64::consts::PI;

/// The kernels that estimate densities (all but the viscosity kernel).
fn density_kernels() -> impl Iterator<Item = KernelKind> {
    KernelKind::ALL.into_iter().filter(|k| k.is_finite_at_origin())
}

/// Gauss–Legendre nodes and weights on [-1, 1] by Newton iteration.
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let step = p1 / dp;
                x -= step;
                if step.abs() < 1e-16 {
                    break;
                }
            }
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

/// ∫_0^1 g(q) dq: 10-point Gauss–Legendre on 60 equal pieces (every B-spline
/// breakpoint is a multiple of 1/60, so polynomial pieces integrate exactly),
/// with the first piece graded geometrically towards 0 for the integrable
/// singularities of the viscosity kernel.
fn integrate_unit(g: impl Fn(f64) -> f64) -> f64 {
    let rule = gauss_legendre(10);
    let piece = |a: f64, b: f64| -> f64 {
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        rule.iter().map(|&(x, w)| w * half * g(mid + half * x)).sum()
    };
    let mut total = 0.0;
    for k in 1..60 {
        total += piece(k as f64 / 60.0, (k + 1) as f64 / 60.0);
    }
    let mut b = 1.0 / 60.0;
    for _ in 0..60 {
        total += piece(0.5 * b, b);
        b *= 0.5;
    }
    total
}

fn sphere_surface(dim: usize) -> f64 {
    match dim {
        1 => 2.0,
        2 => 2.0 * PI,
        _ => 4.0 * PI,
    }
}

fn for_each_kernel_and_dim(mut check: impl FnMut(KernelKind, usize)) {
    for kernel in KernelKind::ALL {
        for dim in 1..=3 {
            check(kernel, dim);
        }
    }
}

fn w_dyn(k: KernelKind, dim: usize, r: f64, h: f64) -> f64 {
    match dim {
        1 => k.w::<1>(r, h),
        2 => k.w::<2>(r, h),
        _ => k.w::<3>(r, h),
    }
}

fn dw_dyn(k: KernelKind, dim: usize, r: f64, h: f64) -> f64 {
    match dim {
        1 => k.dw_dr::<1>(r, h),
        2 => k.dw_dr::<2>(r, h),
        _ => k.dw_dr::<3>(r, h),
    }
}

#[test]
fn integral_of_w_is_one_in_every_dimension() {
    for_each_kernel_and_dim(|k, dim| {
        let h = 0.37;
        // ∫ W dV = ∫_0^h W(r) S_d r^(d-1) dr, with r = h q.
        let integral =
            integrate_unit(|q| w_dyn(k, dim, q * h, h) * sphere_surface(dim) * (q * h).powi(dim as i32 - 1) * h);
        assert!((integral - 1.0).abs() < 1e-10, "{k} in {dim}D: ∫W dV = {integral}");
    });
}

#[test]
fn published_normalisations() {
    let expect_2d = [
        (KernelKind::Cubic, 80.0 / (7.0 * PI)),
        (KernelKind::WendlandC2, 7.0 / PI),
        (KernelKind::WendlandC6, 78.0 / (7.0 * PI)),
    ];
    let expect_3d = [
        (KernelKind::Cubic, 16.0 / PI),
        (KernelKind::WendlandC2, 21.0 / (2.0 * PI)),
        (KernelKind::WendlandC6, 1365.0 / (64.0 * PI)),
    ];
    for (k, c) in expect_2d {
        assert_eq!(k.normalisation(2), c, "{k}");
    }
    for (k, c) in expect_3d {
        assert_eq!(k.normalisation(3), c, "{k}");
    }
    // Müller et al. 2003, in their h-as-support form.
    let h: f64 = 0.8;
    let r = 0.3;
    let poly6_3d = 315.0 / (64.0 * PI * h.powi(9)) * (h * h - r * r).powi(3);
    assert!((KernelKind::Poly6.w::<3>(r, h) / poly6_3d - 1.0).abs() < 1e-14);
    let spiky_3d = 15.0 / (PI * h.powi(6)) * (h - r).powi(3);
    assert!((KernelKind::Spiky.w::<3>(r, h) / spiky_3d - 1.0).abs() < 1e-14);
    let visc_lap_3d = 45.0 / (PI * h.powi(6)) * (h - r);
    assert!((KernelKind::Viscosity.laplacian::<3>(r, h) / visc_lap_3d - 1.0).abs() < 1e-14);
    let visc_lap_2d = 40.0 / (PI * h.powi(4)) * (1.0 - r / h);
    assert!((KernelKind::Viscosity.laplacian::<2>(r, h) / visc_lap_2d - 1.0).abs() < 1e-14);
    // The corrected 2D spiky gradient of the report, −30/(πh⁴) · (1−q)²/q · r⃗, projected on r⃗/r.
    let spiky_grad_2d = -30.0 / (PI * h.powi(4)) * (1.0 - r / h).powi(2) / (r / h) * r;
    assert!((KernelKind::Spiky.dw_dr::<2>(r, h) / spiky_grad_2d - 1.0).abs() < 1e-14);
}

#[test]
fn w_is_non_negative_and_vanishes_at_and_beyond_support() {
    for_each_kernel_and_dim(|k, dim| {
        let h = 1.3;
        for i in 1..=2000 {
            let r = h * i as f64 / 2000.0;
            let w = w_dyn(k, dim, r, h);
            assert!(w >= 0.0, "{k} in {dim}D: W({r}) = {w} < 0");
        }
        for r in [h, h * (1.0 + 1e-15), 1.5 * h, 10.0 * h] {
            assert_eq!(w_dyn(k, dim, r, h), 0.0, "{k} in {dim}D: W({r}) with h = {h}");
            assert_eq!(dw_dyn(k, dim, r, h), 0.0, "{k} in {dim}D: dW/dr({r})");
            assert_eq!(k.shape_second_derivative(dim, r / h), 0.0, "{k} in {dim}D: f''");
        }
        // Continuous at the support radius.
        assert!(w_dyn(k, dim, h * (1.0 - 1e-9), h) < 1e-12, "{k} in {dim}D: W jumps at h");
    });
}

#[test]
fn derivatives_match_finite_differences() {
    for_each_kernel_and_dim(|k, dim| {
        let h = 0.9;
        for i in 1..200 {
            let q = i as f64 / 200.0;
            if k == KernelKind::Viscosity && q < 0.05 {
                continue; // the singular terms make central differences inaccurate there
            }
            let r = q * h;
            let e = 1e-6 * h;
            let fd = (w_dyn(k, dim, r + e, h) - w_dyn(k, dim, r - e, h)) / (2.0 * e);
            let exact = dw_dyn(k, dim, r, h);
            let scale = w_dyn(k, dim, 0.5 * h, h) / h + exact.abs();
            assert!(
                (fd - exact).abs() < 1e-6 * scale,
                "{k} in {dim}D at q = {q}: dW/dr = {exact}, finite difference {fd}"
            );
            let e = 1e-6;
            let fd2 = (k.shape_derivative(dim, q + e) - k.shape_derivative(dim, q - e)) / (2.0 * e);
            let exact2 = k.shape_second_derivative(dim, q);
            assert!(
                (fd2 - exact2).abs() < 1e-5 * (1.0 + exact2.abs()),
                "{k} in {dim}D at q = {q}: f'' = {exact2}, finite difference {fd2}"
            );
        }
    });
}

/// `f'(q)/q` (the gradient factor of the hot loops) times `q` is `f'(q)`,
/// and the scaled `(dW/dr)/r` is `dW/dr` over `r`, for every kernel.
#[test]
fn gradient_factor_is_the_derivative_over_r() {
    for_each_kernel_and_dim(|k, dim| {
        for i in 1..200 {
            let q = i as f64 / 200.0;
            let (over_q, derivative) = (k.shape_derivative_over_q(dim, q), k.shape_derivative(dim, q));
            assert!(
                (over_q * q - derivative).abs() <= 1e-12 * derivative.abs().max(1e-300),
                "{k} in {dim}D at q = {q}: f'/q = {over_q}, f' = {derivative}"
            );
        }
        assert_eq!(k.shape_derivative_over_q(dim, 1.0), 0.0, "{k} in {dim}D at q = 1");
    });
    let w = ScaledKernel::<_, 3>::new(KernelKind::WendlandC2, 0.3);
    for r in [0.01, 0.1, 0.2, 0.29] {
        let expect = w.dw_dr(r) / r;
        assert!((w.dw_dr_over_r(r) - expect).abs() <= 1e-12 * expect.abs(), "r = {r}");
    }
    // Wendland's f'(q)/q has a finite limit at 0 (−20 for C2 in 2D/3D).
    assert_eq!(KernelKind::WendlandC2.shape_derivative_over_q(3, 0.0), -20.0);
}

#[test]
fn laplacian_is_the_radial_laplacian() {
    for_each_kernel_and_dim(|k, dim| {
        let h = 1.1;
        for i in 1..100 {
            let q = i as f64 / 100.0;
            let r = q * h;
            let radial = (k.shape_second_derivative(dim, q) + (dim as f64 - 1.0) * k.shape_derivative(dim, q) / q)
                * k.normalisation(dim)
                / h.powi(dim as i32 + 2);
            let lap = match dim {
                1 => k.laplacian::<1>(r, h),
                2 => k.laplacian::<2>(r, h),
                _ => k.laplacian::<3>(r, h),
            };
            assert!((lap - radial).abs() < 1e-9 * (1.0 + radial.abs()), "{k} in {dim}D at q = {q}: {lap} vs {radial}");
        }
    });
}

#[test]
fn gradient_points_along_the_separation() {
    let k = KernelKind::WendlandC2;
    let r_ij = Vector::new([0.3, -0.4]);
    let g = k.gradient::<2>(r_ij, 0.5, 1.0);
    let expect = r_ij * (k.dw_dr::<2>(0.5, 1.0) / 0.5);
    assert_eq!(g, expect);
    assert!(g[0] < 0.0 && g[1] > 0.0, "the gradient at i points towards j");
    assert_eq!(k.gradient::<2>(Vector::zeros(), 0.0, 1.0), Vector::zeros());
}

/// Σ_j V W(x − x_j) and Σ_j V ∇W(x − x_j) over an unbounded lattice of spacing
/// `dx`, evaluated at an off-lattice point `x`.
fn lattice_moments<const D: usize>(k: KernelKind, dx: f64, h: f64, x: Vector<D>) -> (f64, Vector<D>) {
    let reach = (h / dx).ceil() as i64 + 1;
    let volume = dx.powi(D as i32);
    let mut zeroth = 0.0;
    let mut first = Vector::zeros();
    let count = (2 * reach + 1).pow(D as u32);
    for mut flat in 0..count {
        let mut xj = Vector::<D>::zeros();
        for c in 0..D {
            xj[c] = ((flat % (2 * reach + 1)) - reach) as f64 * dx;
            flat /= 2 * reach + 1;
        }
        let r_ij = x - xj;
        let r = r_ij.norm();
        zeroth += volume * k.w::<D>(r, h);
        first += k.gradient::<D>(r_ij, r, h) * volume;
    }
    (zeroth, first)
}

#[test]
fn lattice_moments_are_one_and_zero_in_2d_and_3d() {
    // H = 4 spacings (about 50 neighbours in 2D, 270 in 3D), at a point off the lattice.
    // The spiky kernel's cusp at the centre makes its sums the least accurate.
    let (dx, h) = (0.1, 0.4);
    for k in density_kernels() {
        let (tol, tol_gradient) = if k == KernelKind::Spiky { (5e-2, 0.15) } else { (2e-3, 2e-2) };
        for x in [[0.0, 0.0, 0.0], [0.013, 0.041, 0.029], [0.05, 0.05, 0.05]] {
            let (m0, m1) = lattice_moments::<2>(k, dx, h, Vector::new([x[0], x[1]]));
            assert!((m0 - 1.0).abs() < tol, "{k} 2D at {x:?}: Σ V W = {m0}");
            assert!(m1.norm() * h < tol_gradient, "{k} 2D at {x:?}: h Σ V ∇W = {:?}", m1 * h);
            let (m0, m1) = lattice_moments::<3>(k, dx, h, Vector::new(x));
            assert!((m0 - 1.0).abs() < tol, "{k} 3D at {x:?}: Σ V W = {m0}");
            assert!(m1.norm() * h < tol_gradient, "{k} 3D at {x:?}: h Σ V ∇W = {:?}", m1 * h);
        }
    }
}

#[test]
fn names_round_trip_and_unknown_names_are_refused() {
    for k in KernelKind::ALL {
        assert_eq!(k.name().parse::<KernelKind>().unwrap(), k);
        assert_eq!(k.to_string(), k.name());
    }
    let err = "gaussian".parse::<KernelKind>().unwrap_err().to_string();
    assert!(err.contains("gaussian") && err.contains("wendland-c2"), "{err}");
    assert_eq!(
        KernelKind::names(),
        "cubic, quartic, quintic, wendland-c2, wendland-c4, wendland-c6, poly6, spiky, viscosity"
    );
}

#[test]
fn viscosity_kernel_is_refused_for_density_and_has_positive_laplacian() {
    assert!(!KernelKind::Viscosity.is_finite_at_origin());
    assert!(density_kernels().count() == 8);
    for dim in 1..=3 {
        for i in 0..100 {
            let q = i as f64 / 100.0;
            assert!(KernelKind::Viscosity.shape_laplacian(dim, q) > 0.0);
        }
    }
}

#[test]
fn visitor_runs_the_concrete_kernel() {
    struct Name;
    impl KernelVisitor for Name {
        type Output = &'static str;
        fn visit<K: Kernel>(self, kernel: K) -> &'static str {
            kernel.name()
        }
    }
    for k in KernelKind::ALL {
        assert_eq!(k.visit(Name), k.name());
    }
}

#[test]
fn visiting_with_shared_muller_kernels_runs_the_same_kernel() {
    /// The kernel's name and its shape and derivative at a few radii, and
    /// whether it came as the run-time-dispatched `KernelKind`.
    struct Values;
    impl KernelVisitor for Values {
        type Output = (&'static str, Vec<f64>, bool);
        fn visit<K: Kernel>(self, kernel: K) -> Self::Output {
            let values = [0.1, 0.45, 0.8].into_iter().flat_map(|q| [kernel.shape(3, q), kernel.shape_derivative(2, q)]);
            let dispatched = std::any::TypeId::of::<K>() == std::any::TypeId::of::<KernelKind>();
            (kernel.name(), values.collect(), dispatched)
        }
    }
    for k in KernelKind::ALL {
        let (name, values, dispatched) = k.visit_sharing_muller(Values);
        let (concrete_name, concrete_values, _) = k.visit(Values);
        assert_eq!((name, &values), (concrete_name, &concrete_values), "{k}");
        assert_eq!(dispatched, matches!(k, KernelKind::Poly6 | KernelKind::Spiky | KernelKind::Viscosity), "{k}");
    }
}

/// `H/h`: for the B-splines `h` is the knot spacing, so every knot of the
/// shape (where one of its truncated powers starts) sits at a multiple of `h/2`;
/// Wendland's and Müller's kernels take `H = 2h`.
#[test]
fn smoothing_length_ratios_follow_the_knots() {
    // The knots of each B-spline shape, in units of H (where a truncated power starts).
    let knots: [(KernelKind, &[f64]); 3] = [
        (KernelKind::Cubic, &[0.5, 1.0]),
        (KernelKind::Quartic, &[0.2, 0.6, 1.0]),
        (KernelKind::Quintic, &[1.0 / 3.0, 2.0 / 3.0, 1.0]),
    ];
    for (k, at) in knots {
        let ratio = k.smoothing_length_ratio();
        for &q in at {
            let in_half_h = 2.0 * q * ratio;
            assert!(
                (in_half_h - in_half_h.round()).abs() < 1e-12,
                "{}: knot at q = {q} is {in_half_h} half-h",
                k.name()
            );
        }
    }
    let ratios = [KernelKind::Cubic, KernelKind::Quartic, KernelKind::Quintic].map(|k| k.smoothing_length_ratio());
    assert_eq!(ratios, [2.0, 2.5, 3.0]);
    for k in
        [KernelKind::WendlandC2, KernelKind::WendlandC4, KernelKind::WendlandC6, KernelKind::Poly6, KernelKind::Spiky]
    {
        assert_eq!(k.smoothing_length_ratio(), 2.0, "{k}");
    }
}

/// `(dW/dr)/r` has a finite limit at the centre exactly for the kernels that
/// say they are flat there.
#[test]
fn flat_kernels_have_a_finite_gradient_factor_at_the_centre() {
    for_each_kernel_and_dim(|k, dim| {
        let near = |q: f64| k.shape_derivative(dim, q) / q;
        let (a, b) = (near(1e-4), near(1e-6));
        if k.flat_at_origin() {
            assert!((a - b).abs() < 1e-2 * b.abs().max(1.0), "{k} {dim}D: f'(q)/q {a} at 1e-4, {b} at 1e-6");
        } else {
            assert!(b.abs() > 50.0 * a.abs(), "{k} {dim}D: f'(q)/q does not diverge: {a}, {b}");
        }
    });
    assert!(!KernelKind::Spiky.flat_at_origin() && KernelKind::Quintic.flat_at_origin());
}

/// The lattice sum and gradient moment against a direct sum written out for
/// one case, and both tend to 1 as the support covers more sites.
#[test]
fn lattice_sums_and_moments() {
    // Wendland C2 in 1D, H = 2.5 dx: sites −2…2, W(r) = (5/4)/H · (1−q)³(1+3q).
    let f = |q: f64| if q < 1.0 { (1.0 - q).powi(3) * (1.0 + 3.0 * q) } else { 0.0 };
    let by_hand: f64 = (-2..=2).map(|n: i32| 1.25 / 2.5 * f(n.abs() as f64 / 2.5)).sum();
    assert!((lattice_sum::<1>(KernelKind::WendlandC2, 2.5) - by_hand).abs() < 1e-14);
    // dW/dr = (5/4)/H² f'(q), f'(q) = −12 q (1−q)²; moment = −Σ r dW/dr (1D).
    let fp = |q: f64| if q < 1.0 { -12.0 * q * (1.0 - q).powi(2) } else { 0.0 };
    let moment: f64 = (-2..=2).map(|n: i32| -(n.abs() as f64) * 1.25 / (2.5 * 2.5) * fp(n.abs() as f64 / 2.5)).sum();
    assert!((lattice_gradient_moment::<1>(KernelKind::WendlandC2, 2.5) - moment).abs() < 1e-14);
    for k in [KernelKind::Quintic, KernelKind::WendlandC2, KernelKind::WendlandC6] {
        let far = (lattice_sum::<2>(k, 6.0) - 1.0).abs() + (lattice_gradient_moment::<2>(k, 6.0) - 1.0).abs();
        assert!(far < 2e-3, "{k}: {far}");
        let (s3, m3) = (lattice_sum::<3>(k, 4.0), lattice_gradient_moment::<3>(k, 4.0));
        assert!((s3 - 1.0).abs() < 5e-3 && (m3 - 1.0).abs() < 5e-3, "{k} 3D: {s3} {m3}");
    }
    // The figure quoted in the docs.
    assert!((lattice_gradient_moment::<2>(KernelKind::WendlandC2, 2.0) - 0.976).abs() < 1e-3);
}
