//! Monaghan, J. J. (1992), "Smoothed particle hydrodynamics", Annu. Rev.
//! Astron. Astrophys. 30, 543–574, eq. (3.3):
//! `dv_i/dt = −Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²) ∇_i W_ij`.
//!
//! The factor is symmetric in `i, j` and `∇_i W_ij = −∇_j W_ji`, so the pair
//! forces cancel exactly and total momentum is conserved to round-off.

use crate::math::Vector;
use crate::physics::pair::Pair;

/// The acceleration of `i` due to `j` (m/s²).
#[inline(always)]
pub fn acceleration<const D: usize>(pair: &Pair<D>) -> Vector<D> {
    let factor = pair.p_i / (pair.rho_i * pair.rho_i) + pair.p_j / (pair.rho_j * pair.rho_j);
    pair.grad_w * (-pair.m_j * factor)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::KernelKind;
    use crate::physics::test_support::{Lattice, SCENE_KERNELS, assert_close, assert_momentum_conserving};

    /// The pair forces cancel, `m_i a_ij = −m_j a_ji`, for unequal masses, densities and pressures.
    #[test]
    fn pair_forces_conserve_momentum() {
        assert_momentum_conserving(acceleration);
    }

    /// A constant pressure exerts no net force on a particle with a full lattice neighbourhood.
    #[test]
    fn constant_pressure_exerts_no_net_force() {
        fn check<const D: usize>(ratio: f64) {
            let lattice = Lattice::<D>::new(KernelKind::WendlandC2, 0.01, ratio).pressure(|_| 1e5);
            let net = lattice.sum(acceleration);
            // The scale of the cancelling terms: each pair pushes with Σ|a_ij|.
            let scale: f64 = lattice.sum(|pair| acceleration(pair).norm());
            assert!(scale > 1e3, "{D}D, H = {ratio} dx: the pairs must push, Σ|a_ij| = {scale}");
            assert!(net.norm() < 1e-13 * scale, "{D}D, H = {ratio} dx: net {net:?} of Σ|a_ij| = {scale}");
        }
        for ratio in [2.0, 3.0] {
            check::<2>(ratio);
            check::<3>(ratio);
        }
    }

    /// In 3D the sum over a lattice in a linear pressure field approaches −∇p/ρ
    /// (the 2D case is `simulation::tests::pressure_force_recovers_the_pressure_gradient`).
    #[test]
    fn recovers_the_pressure_gradient_in_3d() {
        let grad = Vector::new([300.0, -120.0, 450.0]);
        let rho = 1000.0;
        for (kernel, ratio) in SCENE_KERNELS {
            let lattice = Lattice::<3>::new(kernel, 0.01, ratio)
                .centred_at(Vector::new([0.2, -0.1, 0.05]))
                .density(move |_| rho)
                .pressure(move |x| 1e4 + grad.dot(x));
            let a = lattice.sum(acceleration);
            assert_close(a, grad * (-1.0 / rho), 0.03, &format!("{kernel}, H = {ratio} dx"));
        }
    }
}
