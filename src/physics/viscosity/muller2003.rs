//! Müller, M., Charypar, D. & Gross, M. (2003), SCA 2003, eq. (14), as in the
//! report: `f_i = μ Σ_j m_j (v_j − v_i)/ρ_j ∇²W_visc(r_ij)`, `a_i = f_i/ρ_i`,
//! with `μ` the **dynamic** viscosity in Pa·s and the viscosity kernel's
//! Laplacian, which is positive everywhere in the support.

use crate::math::Vector;
use crate::physics::pair::Pair;

/// The acceleration of `i` due to `j` (m/s²); `laplacian` is `∇²W_visc(r_ij)`.
#[inline(always)]
pub fn acceleration<const D: usize>(pair: &Pair<D>, dynamic_viscosity: f64, laplacian: f64) -> Vector<D> {
    pair.v_ij * (-dynamic_viscosity * pair.m_j * laplacian / (pair.rho_j * pair.rho_i))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::{Kernel, KernelKind, muller::Viscosity};
    use crate::physics::test_support::{
        Lattice, UNEQUAL_SUPPORT, assert_close, assert_momentum_conserving, quadratic_velocity,
    };

    /// `a_ij` with the viscosity kernel's Laplacian for support `h`.
    fn term<const D: usize>(pair: &Pair<D>, h: f64, mu: f64) -> Vector<D> {
        acceleration(pair, mu, Viscosity.laplacian::<D>(pair.r, h))
    }

    /// On a lattice in a quadratic velocity field the sum approaches (μ/ρ_i)∇²v, in 2D and 3D.
    ///
    /// The estimate is consistent: with the kernel's normalisations
    /// `(1/2d) ∫ r² ∇²W_visc dV = 1` in every dimension, so the continuum sum of a
    /// quadratic field is exactly `∇²v`. On a lattice it is cruder than Morris's,
    /// since `∇²W_visc ∝ (1 − q)` has a kink at the support edge and a cusp at the
    /// centre: measured 14% (2D) and 1.2% (3D) off at H = 2 dx, 4.7% and 4.4% at
    /// 3 dx, 1.5% and 0.8% at 4 dx, 0.4% and 0.02% at 8 dx; the test takes 3 and 4 dx.
    #[test]
    fn recovers_the_viscous_laplacian() {
        fn check<const D: usize>(centre: Vector<D>, tolerance: f64) {
            let (velocity, laplacian) = quadratic_velocity::<D>();
            // ρ_i differs from the neighbours' ρ_j to show which one divides.
            let (mu, rho_i, rho_j) = (1e-3, 1250.0, 1000.0);
            for ratio in [3.0, 4.0] {
                let lattice = Lattice::<D>::new(KernelKind::WendlandC2, 0.01, ratio)
                    .centred_at(centre)
                    .density(move |_| rho_j)
                    .centre_density(rho_i)
                    .velocity(velocity);
                let h = lattice.support_radius;
                let a = lattice.sum(|pair| term(pair, h, mu));
                assert_close(a, laplacian * (mu / rho_i), tolerance, &format!("{D}D, H = {ratio} dx"));
            }
        }
        check(Vector::new([0.03, -0.02]), 0.07);
        check(Vector::new([0.2, -0.1, 0.05]), 0.07);
    }

    /// Uniform motion and a linear shear (no curvature) give no viscous force.
    #[test]
    fn no_force_without_curvature() {
        let uniform = Lattice::<2>::new(KernelKind::WendlandC2, 0.01, 3.0).velocity(|_| Vector::new([1.5, -0.5]));
        assert_eq!(uniform.sum(|pair| term(pair, 0.03, 1e-3)), Vector::zeros());
        let shear = Lattice::<2>::new(KernelKind::WendlandC2, 0.01, 3.0).velocity(|x| Vector::new([40.0 * x[1], 0.0]));
        let net = shear.sum(|pair| term(pair, 0.03, 1e-3));
        let scale: f64 = shear.sum(|pair| term(pair, 0.03, 1e-3).norm());
        assert!(scale > 0.0 && net.norm() < 1e-13 * scale, "net {net:?} of Σ|a_ij| = {scale}");
    }

    /// The pair forces cancel, `m_i a_ij = −m_j a_ji`, even for unequal masses and densities.
    #[test]
    fn pair_forces_conserve_momentum() {
        assert_momentum_conserving(|pair| term(pair, UNEQUAL_SUPPORT, 1e-3));
    }
}
