//! Particle shifting: Lind, S. J., Xu, R., Stansby, P. K. & Rogers, B. D.
//! (2012), "Incompressible smoothed particle hydrodynamics for free-surface
//! flows: a generalised diffusion-based algorithm for stability and
//! validations for impulsive flows and propagating waves", J. Comput. Phys.
//! 231, 1499–1523, eq. (22)–(24).
//!
//! Each step a particle also moves by `δr_i = −A h |v_i| Δt ∇C_i`, down the
//! gradient of the particle concentration `C_i = Σ_j (m_j/ρ_j) W_ij`, which
//! keeps the particles evenly spread where the flow would string them out
//! (stagnation points, the Taylor–Green vortex). `A` is dimensionless (about
//! 1–6; 2 in the paper), `h` the smoothing length. For flows without a free
//! surface: at a surface `∇C` points inward and would pull particles out.

use crate::math::Vector;
use crate::physics::pair::Pair;

/// The contribution of `j` to `∇C_i`.
#[inline(always)]
pub fn concentration_gradient<const D: usize>(pair: &Pair<D>) -> Vector<D> {
    pair.grad_w * (pair.m_j / pair.rho_j)
}

/// The shift `δr_i` for the concentration gradient `grad_c` of a particle with
/// speed `speed` over the step `dt`.
#[inline(always)]
pub fn shift<const D: usize>(grad_c: Vector<D>, factor: f64, h: f64, speed: f64, dt: f64) -> Vector<D> {
    grad_c * (-factor * h * speed * dt)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::{Kernel, KernelKind};
    use crate::physics::test_support::{Lattice, SCENE_KERNELS, assert_close};
    use std::f64::consts::PI;

    /// The kernel integrated over the plane (line in 2D) at distance `s` from the
    /// particle, `∫ W dA`, by the midpoint rule in the radius `ρ` of the plane.
    fn plane_weight<const D: usize>(kernel: KernelKind, h: f64, s: f64) -> f64 {
        let n = 20_000;
        let reach = (h * h - s * s).sqrt();
        let dr = reach / n as f64;
        (0..n)
            .map(|k| {
                let rho = (k as f64 + 0.5) * dr;
                // The measure of the circle of radius ρ in the plane: 2 points in 2D, 2πρ in 3D.
                let measure = if D == 2 { 2.0 } else { 2.0 * PI * rho };
                measure * kernel.w::<D>((rho * rho + s * s).sqrt(), h) * dr
            })
            .sum()
    }

    /// A full uniform lattice has no concentration gradient.
    #[test]
    fn no_gradient_inside_the_fluid() {
        fn check<const D: usize>() {
            for (kernel, ratio) in SCENE_KERNELS {
                let lattice = Lattice::<D>::new(kernel, 0.01, ratio);
                let net = lattice.sum(concentration_gradient);
                let scale: f64 = lattice.sum(|pair| concentration_gradient(pair).norm());
                assert!(scale > 10.0 && net.norm() < 1e-13 * scale, "{D}D, {kernel}: {net:?} of Σ = {scale}");
            }
        }
        check::<2>();
        check::<3>();
    }

    /// In the top row of a lattice cut by a free surface, `∇C` points into the fluid
    /// with the magnitude of the continuum, `−∫_surface W dA` with the surface half a
    /// spacing above the row (the lattice cells end there); in 2D and 3D.
    #[test]
    fn gradient_points_into_the_fluid_at_a_free_surface() {
        fn check<const D: usize>() {
            let up = Vector::<D>::from_fn(|k| if k == D - 1 { 1.0 } else { 0.0 });
            for (kernel, ratio) in SCENE_KERNELS {
                // ρ_i differs from the neighbours' ρ_j: the volumes are m_j/ρ_j.
                let lattice =
                    Lattice::<D>::new(kernel, 0.01, ratio).centre_density(1250.0).keep(move |x| x.dot(up) <= 0.0);
                let grad = lattice.sum(concentration_gradient);
                let expect = up * -plane_weight::<D>(kernel, lattice.support_radius, 0.5 * lattice.spacing);
                // Measured 1–5% off; the error falls as H/dx grows (0.9% at 8 dx in 2D).
                assert_close(grad, expect, 0.07, &format!("{D}D, {kernel}, H = {ratio} dx"));
            }
        }
        check::<2>();
        check::<3>();
    }

    /// The shift is `−A h |v| Δt ∇C`, linear in each factor and uncapped, down the
    /// gradient: outward at a free surface, where `∇C` points in.
    #[test]
    fn shift_moves_down_the_gradient() {
        let grad_c = Vector::new([3.0, -50.0]);
        let (a, h, speed, dt) = (2.0, 0.015, 1.5, 1e-3);
        let dr = shift(grad_c, a, h, speed, dt);
        let expect = Vector::new([-2.0 * 0.015 * 1.5e-3 * 3.0, 2.0 * 0.015 * 1.5e-3 * 50.0]);
        assert!((dr - expect).norm() < 1e-15, "{dr:?} vs {expect:?}");
        assert!(dr[1] > 0.0, "outward at a surface below y: {dr:?}");
        assert_eq!(shift(grad_c, a, h, 0.0, dt), Vector::zeros());
        // Ten times faster, ten times further: no cap.
        let fast = shift(grad_c, a, h, 10.0 * speed, dt);
        assert!((fast - dr * 10.0).norm() < 1e-15, "{fast:?}");
    }
}
