//! Morris, J. P., Fox, P. J. & Zhu, Y. (1997), "Modeling low Reynolds number
//! incompressible flows using SPH", J. Comput. Phys. 136, 214–226, eq. (8):
//! `dv_i/dt = Σ_j m_j (μ_i + μ_j) (r_ij·∇_i W_ij) / (ρ_i ρ_j (r² + 0.01 h²)) v_ij`,
//! with `μ` the **dynamic** viscosity in Pa·s (here the same for all particles).

use crate::math::Vector;
use crate::physics::pair::Pair;

/// The acceleration of `i` due to `j` (m/s²); `h` is the smoothing length.
#[inline(always)]
pub fn acceleration<const D: usize>(pair: &Pair<D>, h: f64, dynamic_viscosity: f64) -> Vector<D> {
    let factor = pair.m_j * 2.0 * dynamic_viscosity * pair.r_ij.dot(pair.grad_w)
        / (pair.rho_i * pair.rho_j * (pair.r * pair.r + 0.01 * h * h));
    pair.v_ij * factor
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::KernelKind;
    use crate::physics::test_support::{
        Lattice, SCENE_KERNELS, assert_close, assert_momentum_conserving, hand_pair, quadratic_velocity,
    };

    /// On a lattice in a quadratic velocity field the sum approaches (μ/ρ_i)∇²v, in 2D and 3D.
    #[test]
    fn recovers_the_viscous_laplacian() {
        fn check<const D: usize>(centre: Vector<D>, tolerance: f64) {
            let (velocity, laplacian) = quadratic_velocity::<D>();
            // ρ_i differs from the neighbours' ρ_j to show which one divides.
            let (mu, rho_i, rho_j) = (1e-3, 1250.0, 1000.0);
            for (kernel, ratio) in SCENE_KERNELS {
                let lattice = Lattice::<D>::new(kernel, 0.01, ratio)
                    .centred_at(centre)
                    .density(move |_| rho_j)
                    .centre_density(rho_i)
                    .velocity(velocity);
                // The smoothing length, as the simulation passes it: half the support.
                let h = 0.5 * lattice.support_radius;
                let a = lattice.sum(|pair| acceleration(pair, h, mu));
                assert_close(a, laplacian * (mu / rho_i), tolerance, &format!("{D}D, {kernel}, H = {ratio} dx"));
            }
        }
        // Measured: 3.2% (2D) and 2.5% (3D) low at H = 2 dx, 1–1.5% at 3 dx; part of
        // it is the 0.01 h² in the denominator.
        check(Vector::new([0.03, -0.02]), 0.05);
        check(Vector::new([0.2, -0.1, 0.05]), 0.05);
    }

    /// One pair against the formula evaluated by hand, with `0.01 h²` of the smoothing length `h`.
    #[test]
    fn matches_the_formula_by_hand() {
        let pair = hand_pair();
        // r·∇W = −10, r² + 0.01 h² = 0.002525 with h = 0.05:
        // factor = 0.1 · 2 · 1e-3 · (−10)/(1000 · 1100 · 0.002525) = −7.2007201e-7, a = factor · v_ij.
        let expect = Vector::new([7.2007201e-7, 1.44014401e-6]);
        let a = acceleration(&pair, 0.05, 1e-3);
        assert!((a - expect).norm() < 1e-8 * expect.norm(), "{a:?} vs {expect:?}");
    }

    /// Uniform motion and a linear shear (no curvature) give no viscous force.
    #[test]
    fn no_force_without_curvature() {
        let uniform = Lattice::<2>::new(KernelKind::WendlandC2, 0.01, 3.0).velocity(|_| Vector::new([1.5, -0.5]));
        assert_eq!(uniform.sum(|pair| acceleration(pair, 0.015, 1e-3)), Vector::zeros());
        let shear = Lattice::<2>::new(KernelKind::WendlandC2, 0.01, 3.0).velocity(|x| Vector::new([40.0 * x[1], 0.0]));
        let net = shear.sum(|pair| acceleration(pair, 0.015, 1e-3));
        let scale: f64 = shear.sum(|pair| acceleration(pair, 0.015, 1e-3).norm());
        assert!(scale > 0.0 && net.norm() < 1e-13 * scale, "net {net:?} of Σ|a_ij| = {scale}");
    }

    /// The pair forces cancel, `m_i a_ij = −m_j a_ji`, for unequal masses and densities.
    #[test]
    fn pair_forces_conserve_momentum() {
        assert_momentum_conserving(|pair| acceleration(pair, 0.05, 1e-3));
    }
}
