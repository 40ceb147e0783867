//! Self-gravity: Newtonian gravity between all particles, softened by the
//! SPH kernel within its support.
//!
//! - [`price_monaghan2007`]: the kernel-softened potential and force of any
//!   kernel, `Softening`;
//! - [`barnes_hut1986`]: the octree with quadrupole moments and the walk,
//!   `Tree`;
//! - [`direct`]: direct summation, the oracle.
//!
//! Accelerations include `G`; potentials are per unit mass, without the
//! particle's own kernel, whose term [`self_energy`] gives.

pub mod barnes_hut1986;
pub mod direct;
pub mod price_monaghan2007;

pub use barnes_hut1986::{Interactions, Tree};

/// The default opening angle of the tree: the 99th percentile of the force
/// error below 1e-3 on a Plummer sphere (`sph bench gravity`).
pub const DEFAULT_THETA: f64 = 0.5;
pub use price_monaghan2007::Softening;

/// The gravitational potential energy `½ Σ_i m_i Φ_i + Σ_i m_i² φ(0, H_i)/2`
/// of particles with potentials `potential` (from a tree or direct sum) and
/// their own kernels' terms (with `G`).
pub fn potential_energy(mass: &[f64], support: &[f64], potential: &[f64], softening: &Softening, constant: f64) -> f64 {
    let pairs: f64 = mass.iter().zip(potential).map(|(m, p)| 0.5 * m * p).sum();
    pairs + self_energy(mass, support, softening, constant)
}

/// The particles' own kernels' share of the potential energy, `½ G Σ m_i² φ(0, H_i)`.
pub fn self_energy(mass: &[f64], support: &[f64], softening: &Softening, constant: f64) -> f64 {
    mass.iter()
        .zip(support)
        .filter(|(_, h)| **h > 0.0)
        .map(|(m, h)| 0.5 * constant * m * m * softening.self_potential(*h))
        .sum()
}

/// Relative errors `|a − a_ref| / |a_ref|` of accelerations against a reference.
pub fn relative_errors(a: &[crate::math::Vector<3>], reference: &[crate::math::Vector<3>]) -> Vec<f64> {
    a.iter().zip(reference).map(|(a, b)| (*a - *b).norm() / b.norm().max(f64::MIN_POSITIVE)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::bspline::Cubic;
    use crate::math::Vector;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// A uniform sphere of radius 1 and mass 1: `n` random points inside.
    fn uniform_sphere(n: usize, seed: u64) -> Vec<Vector<3>> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut points = Vec::with_capacity(n);
        while points.len() < n {
            let p = Vector::<3>::from_fn(|_| rng.random_range(-1.0..1.0));
            if p.norm_squared() <= 1.0 {
                points.push(p);
            }
        }
        points
    }

    fn percentile(mut v: Vec<f64>, p: f64) -> f64 {
        v.sort_by(f64::total_cmp);
        v[((v.len() - 1) as f64 * p).round() as usize]
    }

    /// The tree against direct summation on a Plummer sphere: the 99th
    /// percentile of the relative force error below 1e-3 at the default θ
    /// (at θ = 0.5, 0.4, 0.3, 0.2: 2.6e-3, 9.7e-4, 2.7e-4, 4.6e-5), and the
    /// error falling with θ; potentials likewise.
    #[test]
    fn the_tree_matches_direct_summation_and_improves_as_theta_falls() {
        let n = 4000;
        let x = crate::setup::plummer_sphere(n, 1);
        let m = vec![1.0 / n as f64; n];
        let h = vec![0.05; n];
        let s = Softening::new(Cubic);
        let (direct, phi_direct) = direct::field(&x, &m, &h, &s, 1.0);
        let tree = Tree::new(&x, &m, &h);
        let mut last = f64::INFINITY;
        for theta in [1.0, 0.8, 0.65, DEFAULT_THETA, 0.35, 0.2] {
            let (a, phi) = tree.field(&s, 1.0, theta);
            let p99 = percentile(relative_errors(&a, &direct), 0.99);
            assert!(p99 < last, "θ = {theta}: p99 {p99} did not fall from {last}");
            last = p99;
            if theta == DEFAULT_THETA {
                assert!(p99 < 1e-3, "θ = {theta}: 99th percentile error {p99}");
                let worst = phi.iter().zip(&phi_direct).map(|(a, b)| ((a - b) / b).abs()).fold(0.0, f64::max);
                assert!(worst < 1e-3, "potential error {worst}");
            }
        }
        // θ = 0 opens every node: the direct sum, to round-off.
        let (a, _) = tree.field(&s, 1.0, 0.0);
        assert!(percentile(relative_errors(&a, &direct), 1.0) < 1e-12);
    }

    /// The interaction count: at θ = 0 every particle meets every particle
    /// (itself included) and no node; the count falls as θ grows, nodes
    /// taking the place of many particles.
    #[test]
    fn the_interactions_are_n_squared_at_theta_zero_and_fall_with_theta() {
        let n = 3000;
        let x = crate::setup::plummer_sphere(n, 4);
        let tree = Tree::new(&x, &vec![1.0 / n as f64; n], &vec![0.05; n]);
        let all = tree.interactions(0.0);
        assert_eq!(all, Interactions { nodes: 0, particles: (n * n) as u64 });
        let mut last = all.total();
        for theta in [0.3, DEFAULT_THETA, 0.8] {
            let count = tree.interactions(theta);
            assert!(count.nodes > 0 && count.total() < last, "θ = {theta}: {count:?} after {last}");
            last = count.total();
        }
        // 1 682 201 at θ = 0.8: each particle meets about 560 sources, not 3 000.
        assert!(last < (n * n / 4) as u64, "θ = 0.8: {last} interactions of {n}² pairs");
    }

    /// Asking for some particles' field gives each of them the bits of the
    /// whole field: what lets each rank compute its own.
    #[test]
    fn a_subset_gets_the_bits_of_the_whole_field() {
        let n = 2000;
        let x = crate::setup::plummer_sphere(n, 3);
        let m = vec![1.0 / n as f64; n];
        let h: Vec<f64> = (0..n).map(|i| 0.02 + 0.001 * (i % 5) as f64).collect();
        let s = Softening::new(Cubic);
        let tree = Tree::new(&x, &m, &h);
        let (a, phi) = tree.field(&s, 1.0, DEFAULT_THETA);
        let wanted: Vec<bool> = (0..n).map(|i| i % 3 == 1).collect();
        let (b, psi) = tree.field_of(&wanted, &s, 1.0, DEFAULT_THETA);
        for i in 0..n {
            if wanted[i] {
                assert_eq!((a[i], phi[i]), (b[i], psi[i]), "particle {i}");
            } else {
                assert_eq!((b[i], psi[i]), (Vector::zeros(), 0.0), "particle {i}");
            }
        }
    }

    /// The same bits on one thread and on several.
    #[test]
    fn the_tree_gives_the_same_bits_on_any_thread_count() {
        let n = 3000;
        let x = crate::setup::plummer_sphere(n, 2);
        let m: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64).collect();
        let h = vec![0.1; n];
        let s = Softening::new(Cubic);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| Tree::new(&x, &m, &h).field(&s, 1.0, 0.6))
        };
        let (a1, p1) = run(1);
        let (a4, p4) = run(4);
        assert!(a1.iter().zip(&a4).all(|(a, b)| a.0.map(f64::to_bits) == b.0.map(f64::to_bits)));
        assert!(p1.iter().zip(&p4).all(|(a, b)| a.to_bits() == b.to_bits()));
    }

    /// A uniform sphere's potential energy against −3/5 G M²/R: the sampling
    /// noise of 20 000 points and the softening (H = 0.05) each shift it by
    /// well under 1%.
    #[test]
    fn a_uniform_sphere_has_the_potential_energy_of_theory() {
        let n = 20_000;
        let x = uniform_sphere(n, 3);
        let m = vec![1.0 / n as f64; n];
        let h = vec![0.05; n];
        let s = Softening::new(Cubic);
        let (_, phi) = Tree::new(&x, &m, &h).field(&s, 1.0, 0.5);
        let energy = potential_energy(&m, &h, &phi, &s, 1.0);
        assert!((energy / -0.6 - 1.0).abs() < 0.01, "W = {energy} against −0.6");
        // G scales it.
        let (_, phi2) = Tree::new(&x, &m, &h).field(&s, 2.0, 0.5);
        assert!((potential_energy(&m, &h, &phi2, &s, 2.0) / energy - 2.0).abs() < 1e-12);
    }
}
