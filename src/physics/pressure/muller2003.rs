//! Müller, M., Charypar, D. & Gross, M. (2003), "Particle-based fluid
//! simulation for interactive applications", SCA 2003, eq. (10), as in the
//! report: `f_i = −Σ_j m_j (p_i + p_j)/(2 ρ_j) ∇W_spiky(r_ij)`, and
//! `a_i = f_i / ρ_i` (the force is per unit volume).
//!
//! The spiky kernel is used whatever the scene's kernel: its gradient does not
//! vanish at the centre and keeps particles from clustering.
//!
//! `m_i a_i←j = −m_j a_j←i` for any masses and densities, so total momentum is
//! conserved. But the form is not a consistent gradient estimate: in a linear
//! pressure field `Σ_j V_j p_i ∇W_ij` vanishes by symmetry and only half of
//! `(p_i + p_j)/2` survives, so the sum tends to `−∇p/(2ρ_i)`, not `−∇p/ρ_i`
//! (the tests measure this). To hold a fluid at rest against gravity the
//! pressure gradient must then be `2ρ₀ g`, twice the physical one. The form
//! is kept as published, for the report's experiments; use `monaghan-1992`
//! for quantitative work.

use crate::math::Vector;
use crate::physics::pair::Pair;

/// The acceleration of `i` due to `j` (m/s²); `spiky_grad` is `∇_i W_spiky(r_ij)`.
#[inline(always)]
pub fn acceleration<const D: usize>(pair: &Pair<D>, spiky_grad: Vector<D>) -> Vector<D> {
    spiky_grad * (-pair.m_j * (pair.p_i + pair.p_j) / (2.0 * pair.rho_j * pair.rho_i))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::{Kernel, muller::Spiky};
    use crate::physics::test_support::{Lattice, UNEQUAL_SUPPORT, assert_close, assert_momentum_conserving};

    /// On a lattice in a linear pressure field the sum approaches −∇p/(2ρ_i), half
    /// the pressure gradient: `Σ_j V_j p_i ∇W_ij` vanishes, so `(p_i + p_j)/2` keeps
    /// only half of the consistent estimate `Σ_j V_j p_j ∇W_ij ≈ ∇p`.
    #[test]
    fn recovers_half_the_pressure_gradient() {
        fn check<const D: usize>(grad: Vector<D>, centre: Vector<D>) {
            // ρ_i differs from the neighbours' ρ_j to show which one divides.
            let (rho_i, rho_j) = (1250.0, 1000.0);
            // The spiky gradient, finite at r → 0, sums poorly on a coarse lattice:
            // at H = 2 dx the sum misses by 11% (2D) and 4% (3D); it converges to
            // exactly one half as H/dx grows (0.2% at 8 dx).
            for ratio in [3.0, 4.0] {
                let lattice = Lattice::<D>::new(crate::kernels::KernelKind::WendlandC2, 0.01, ratio)
                    .centred_at(centre)
                    .density(move |_| rho_j)
                    .centre_density(rho_i)
                    .pressure(move |x| 1e4 + grad.dot(x));
                let h = lattice.support_radius;
                let a = lattice.sum(|pair| acceleration(pair, Spiky.gradient::<D>(pair.r_ij, pair.r, h)));
                assert_close(a, grad * (-0.5 / rho_i), 0.05, &format!("{D}D, H = {ratio} dx"));
            }
        }
        check(Vector::new([300.0, -120.0]), Vector::new([0.03, -0.02]));
        check(Vector::new([300.0, -120.0, 450.0]), Vector::new([0.2, -0.1, 0.05]));
    }

    /// The pair forces cancel, `m_i a_ij = −m_j a_ji`, even for unequal masses and densities.
    #[test]
    fn pair_forces_conserve_momentum() {
        assert_momentum_conserving(|pair| acceleration(pair, Spiky.gradient::<3>(pair.r_ij, pair.r, UNEQUAL_SUPPORT)));
    }
}
