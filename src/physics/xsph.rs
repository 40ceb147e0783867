//! XSPH (Monaghan 1989, "On the problem of penetration in particle methods",
//! J. Comput. Phys. 82, 1–15): particles move with a velocity smoothed over
//! their neighbours, `dx_i/dt = v_i + ε Σ_j m_j/ρ̄_ij (v_j − v_i) W_ij`, with
//! `ρ̄_ij = (ρ_i + ρ_j)/2` and `ε` dimensionless in [0, 1] (0.5 is usual).

use crate::math::Vector;
use crate::physics::pair::Pair;

/// The contribution of `j` to the velocity correction of `i` (m/s).
#[inline(always)]
pub fn correction<const D: usize>(pair: &Pair<D>, epsilon: f64) -> Vector<D> {
    pair.v_ij * (-epsilon * pair.m_j * pair.w / (0.5 * (pair.rho_i + pair.rho_j)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::{Kernel, KernelKind};
    use crate::physics::test_support::{Lattice, SCENE_KERNELS, assert_close};

    /// `ε` of the tests.
    const EPSILON: f64 = 0.5;

    /// A uniform velocity needs no correction.
    #[test]
    fn uniform_velocity_is_not_corrected() {
        let lattice = Lattice::<2>::new(KernelKind::WendlandC2, 0.01, 3.0).velocity(|_| Vector::new([0.3, -2.0]));
        assert_eq!(lattice.sum(|pair| correction(pair, EPSILON)), Vector::zeros());
    }

    /// When only `i` moves, with `u`, the correction pulls it back towards its resting
    /// neighbours: `−ε u (ρ_j/ρ̄_ij) Σ_j V_j W_ij`, where the lattice's partition of
    /// unity gives `Σ_{j≠i} V_j W_ij ≈ 1 − V W(0)`; in 2D and 3D at H = 3 dx.
    #[test]
    fn pulls_a_lone_moving_particle_towards_its_neighbours() {
        fn check<const D: usize>(u: Vector<D>) {
            // ρ_i differs from the neighbours' ρ_j to show that ρ̄_ij = 1250 divides.
            let (rho_i, rho_j) = (1500.0, 1000.0);
            // At H = 2 dx the Wendland lattice misses the partition of unity by 3.7%
            // (2D), 8.5% of the neighbours' share: too coarse to tell ρ̄_ij from ρ_i.
            for (kernel, ratio) in SCENE_KERNELS.into_iter().filter(|&(_, ratio)| ratio >= 3.0) {
                let lattice = Lattice::<D>::new(kernel, 0.01, ratio)
                    .density(move |_| rho_j)
                    .centre_density(rho_i)
                    .velocity(move |x| if x == Vector::zeros() { u } else { Vector::zeros() });
                let self_weight = lattice.volume() * kernel.w::<D>(0.0, lattice.support_radius);
                let expect = u * (-EPSILON * rho_j / (0.5 * (rho_i + rho_j)) * (1.0 - self_weight));
                let what = format!("{D}D, {kernel}, H = {ratio} dx");
                assert_close(lattice.sum(|pair| correction(pair, EPSILON)), expect, 0.02, &what);
            }
        }
        check(Vector::new([0.3, -2.0]));
        check(Vector::new([0.3, -2.0, 1.1]));
    }
}
