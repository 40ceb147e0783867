//! The continuity equation in SPH form (Monaghan 1992, eq. 2.17):
//! `dρ_i/dt = Σ_j m_j (v_i − v_j)·∇_i W_ij`.
//!
//! Use it instead of summation when the kernel support is cut by a free
//! surface (dam breaks, waves): summation there underestimates the density
//! and pulls surface particles together; the continuity equation keeps the
//! rest density at the surface. Summation fits closed or periodic flows.

use crate::physics::pair::Pair;

/// The contribution of `j` to `dρ_i/dt` (kg/m³/s).
#[inline(always)]
pub fn density_rate<const D: usize>(pair: &Pair<D>) -> f64 {
    pair.m_j * pair.v_ij.dot(pair.grad_w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vector;
    use crate::physics::test_support::{Lattice, SCENE_KERNELS, assert_close};

    /// On a lattice in a linear velocity field `v = A x + v₀` the rate approaches
    /// `dρ_i/dt = −ρ ∇·v = −ρ trace(A)`, in 2D and 3D.
    #[test]
    fn recovers_minus_rho_times_the_divergence() {
        fn check<const D: usize>(a: [[f64; D]; D], centre: Vector<D>) {
            let rho = 1000.0;
            let trace: f64 = (0..D).map(|k| a[k][k]).sum();
            for (kernel, ratio) in SCENE_KERNELS {
                let lattice = Lattice::<D>::new(kernel, 0.01, ratio)
                    .centred_at(centre)
                    .density(move |_| rho)
                    .velocity(move |x| Vector::from_fn(|k| 0.7 + (0..D).map(|b| a[k][b] * x[b]).sum::<f64>()));
                let rate = lattice.sum(density_rate);
                let what = format!("{D}D, {kernel}, H = {ratio} dx");
                assert_close(Vector::new([rate]), Vector::new([-rho * trace]), 0.03, &what);
            }
        }
        check([[0.8, -1.2], [0.7, 0.5]], Vector::new([0.03, -0.02]));
        check([[0.8, -1.2, 0.3], [0.7, 0.5, -0.9], [0.2, 1.1, -0.4]], Vector::new([0.2, -0.1, 0.05]));
    }
}
