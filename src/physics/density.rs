//! Density by kernel summation, `ρ_i = Σ_j m_j W(|x_i − x_j|, h)`, the particle
//! itself included (Gingold & Monaghan 1977; Monaghan 1992, eq. 2.7).

use crate::domain::Domain;
use crate::kernels::{Kernel, ScaledKernel};
use crate::math::Vector;
use crate::neighbours::{NeighbourLists, NeighbourSearch};
use rayon::prelude::*;

/// Writes the summation density of every particle into `density` and returns
/// the number of directed neighbour pairs (the particle itself not counted).
///
/// `search` must hold the particles' current positions with radius `h`; `mass`
/// and `density` have one entry per particle. Runs in parallel over particles;
/// each particle sums its neighbours in the search's fixed order, so the result
/// does not depend on the number of threads.
///
/// # Panics
/// If the kernel is not finite at the origin (the viscosity kernel), or the
/// lengths disagree.
///
/// ```
/// use sph::{kernels::wendland::WendlandC2, neighbours::{Method, NeighbourSearch}, physics::density, setup::BoxSetup};
/// let (domain, p) = BoxSetup::new(32, 1.0).build::<2>().unwrap();
/// let h = 4.0 / 32.0;
/// let mut search = NeighbourSearch::new(Method::Grid, domain, h).unwrap();
/// search.update(&p.position).unwrap();
/// let mut rho = vec![0.0; p.len()];
/// density::summation(WendlandC2, h, &search, &p.mass, &mut rho);
/// assert!((rho[0] - 1.0).abs() < 2e-3); // a lattice of unit density
/// ```
pub fn summation<K: Kernel, const D: usize>(
    kernel: K,
    h: f64,
    search: &NeighbourSearch<D>,
    mass: &[f64],
    density: &mut [f64],
) -> usize {
    assert!(
        kernel.is_finite_at_origin(),
        "the {} kernel has no finite value at r = 0 and cannot estimate densities",
        kernel.name()
    );
    assert_eq!(mass.len(), search.len(), "one mass per particle");
    assert_eq!(density.len(), search.len(), "one density per particle");
    let w = ScaledKernel::<K, D>::new(kernel, h);
    let w0 = w.w(0.0);
    density
        .par_iter_mut()
        .enumerate()
        .map(|(i, rho)| {
            // The lanes of `summation_from_lists`, so both give the same bits.
            let mut lanes = [0.0f64; LANES];
            let mut count = 0;
            search.for_each_neighbour(i, |j, _, r| {
                lanes[count % LANES] += mass[j] * w.w(r);
                count += 1;
            });
            *rho = mass[i] * w0 + reduce_lanes(&lanes);
            count
        })
        .sum()
}

/// Writes the summation density of every particle into `density`, from
/// neighbour lists already found: the form a time step uses, where the lists
/// serve density and forces alike.
///
/// `lists` must hold the neighbours within `h` of `positions` (in `domain`);
/// the pair separations are recomputed with [`Domain::separation`].
///
/// ```
/// use sph::{kernels::wendland::WendlandC2, neighbours::{Method, NeighbourLists, NeighbourSearch}, physics::density, setup::BoxSetup};
/// let (domain, p) = BoxSetup::new(16, 1.0).build::<3>().unwrap();
/// let h = 3.0 / 16.0;
/// let mut search = NeighbourSearch::new(Method::Grid, domain, h).unwrap();
/// search.update(&p.position).unwrap();
/// let mut lists = NeighbourLists::new();
/// search.fill_lists(&mut lists);
/// let mut rho = vec![0.0; p.len()];
/// density::summation_from_lists(WendlandC2, h, &domain, &lists, &p.position, &p.mass, &mut rho);
/// assert!((rho[7] - 1.0).abs() < 5e-3);
/// ```
pub fn summation_from_lists<K: Kernel, const D: usize>(
    kernel: K,
    h: f64,
    domain: &Domain<D>,
    lists: &NeighbourLists,
    positions: &[Vector<D>],
    mass: &[f64],
    density: &mut [f64],
) {
    assert!(
        kernel.is_finite_at_origin(),
        "the {} kernel has no finite value at r = 0 and cannot estimate densities",
        kernel.name()
    );
    assert_eq!(lists.len(), positions.len(), "one neighbour list per particle");
    assert_eq!(mass.len(), positions.len(), "one mass per particle");
    assert_eq!(density.len(), positions.len(), "one density per particle");
    let w = ScaledKernel::<K, D>::new(kernel, h);
    let w0 = w.w(0.0);
    let domain = *domain;
    density.par_iter_mut().enumerate().with_min_len(256).for_each(|(i, rho)| {
        let neighbours = lists.neighbours(i);
        let sum =
            crate::simd::vectorised(LaneSum { w: &w, domain: &domain, x: positions[i], neighbours, positions, mass });
        *rho = mass[i] * w0 + sum;
    });
}

/// Lanes of the pair sums: neighbours are taken eight at a time, each lane
/// summing its own, and the lanes added in a fixed order at the end, so the
/// result does not depend on how the work is split, and the kernel evaluations
/// of a group can run as one vector instruction.
const LANES: usize = 8;

/// [`lane_sum`]'s arguments, as vectorisable work.
struct LaneSum<'a, K: Kernel, const D: usize> {
    w: &'a ScaledKernel<K, D>,
    domain: &'a Domain<D>,
    x: Vector<D>,
    neighbours: &'a [u32],
    positions: &'a [Vector<D>],
    mass: &'a [f64],
}

impl<K: Kernel, const D: usize> crate::simd::LaneWork for LaneSum<'_, K, D> {
    type Output = f64;
    #[inline(always)]
    fn run(self) -> f64 {
        lane_sum(self.w, self.domain, self.x, self.neighbours, self.positions, self.mass)
    }
}

/// `Σ_j m_j W(|x − x_j|)` over `neighbours`, in lanes.
#[inline(always)]
fn lane_sum<K: Kernel, const D: usize>(
    w: &ScaledKernel<K, D>,
    domain: &Domain<D>,
    x: Vector<D>,
    neighbours: &[u32],
    positions: &[Vector<D>],
    mass: &[f64],
) -> f64 {
    let periodic = domain.any_periodic();
    let mut lanes = [0.0f64; LANES];
    let mut r = [0.0f64; LANES];
    let mut m = [0.0f64; LANES];
    for group in neighbours.chunks(LANES) {
        for (l, &j) in group.iter().enumerate() {
            let j = j as usize;
            let d = if periodic { domain.separation(x, positions[j]) } else { x - positions[j] };
            r[l] = d.norm();
            m[l] = mass[j];
        }
        // A short group leaves its tail lanes from the last group: mask them.
        m[group.len()..].fill(0.0);
        for l in 0..LANES {
            lanes[l] += m[l] * w.w(r[l]);
        }
    }
    reduce_lanes(&lanes)
}

/// The lanes added in a fixed tree order.
#[inline(always)]
fn reduce_lanes(lanes: &[f64; LANES]) -> f64 {
    let pairs = [lanes[0] + lanes[1], lanes[2] + lanes[3], lanes[4] + lanes[5], lanes[6] + lanes[7]];
    (pairs[0] + pairs[1]) + (pairs[2] + pairs[3])
}

/// How density is found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DensityMethod {
    /// Integrate the continuity equation.
    Continuity,
    /// Kernel summation every step.
    Summation,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::KernelKind;
    use crate::neighbours::Method;
    use crate::setup::{Arrangement, BoxSetup};

    /// Independent reference: the double sum over all pairs and periodic images.
    fn reference<const D: usize>(
        kernel: KernelKind,
        h: f64,
        domain: &Domain<D>,
        x: &[Vector<D>],
        m: &[f64],
    ) -> Vec<f64> {
        x.iter()
            .map(|&xi| x.iter().zip(m).map(|(&xj, &mj)| mj * kernel.w::<D>(domain.separation(xi, xj).norm(), h)).sum())
            .collect()
    }

    #[test]
    fn summation_matches_the_double_sum() {
        let setup = BoxSetup::new(12, 1.0).with_arrangement(Arrangement::Perturbed { sigma: 0.3, seed: 9 });
        let (domain, p) = setup.build::<3>().unwrap();
        for kernel in [KernelKind::Cubic, KernelKind::WendlandC6, KernelKind::Spiky] {
            let h = 0.21;
            let mut search = NeighbourSearch::new(Method::Grid, domain, h).unwrap();
            search.update(&p.position).unwrap();
            let mut rho = vec![0.0; p.len()];
            let pairs = kernel.visit(Visit { h, search: &search, mass: &p.mass, rho: &mut rho });
            let expect = reference(kernel, h, &domain, &p.position, &p.mass);
            for i in 0..p.len() {
                assert!((rho[i] / expect[i] - 1.0).abs() < 1e-12, "{kernel}: {} vs {}", rho[i], expect[i]);
            }
            let mut lists = crate::neighbours::NeighbourLists::new();
            search.fill_lists(&mut lists);
            let mut from_lists = vec![0.0; p.len()];
            kernel.visit(FromLists {
                h,
                domain: &domain,
                lists: &lists,
                x: &p.position,
                mass: &p.mass,
                rho: &mut from_lists,
            });
            assert_eq!(from_lists, rho, "{kernel}: lists and closure sum the same pairs in the same order");
            assert!(pairs > 0);
        }
    }

    struct Visit<'a, const D: usize> {
        h: f64,
        search: &'a NeighbourSearch<D>,
        mass: &'a [f64],
        rho: &'a mut [f64],
    }
    impl<const D: usize> crate::kernels::KernelVisitor for Visit<'_, D> {
        type Output = usize;
        fn visit<K: Kernel>(self, kernel: K) -> usize {
            summation(kernel, self.h, self.search, self.mass, self.rho)
        }
    }

    struct FromLists<'a, const D: usize> {
        h: f64,
        domain: &'a Domain<D>,
        lists: &'a crate::neighbours::NeighbourLists,
        x: &'a [Vector<D>],
        mass: &'a [f64],
        rho: &'a mut [f64],
    }
    impl<const D: usize> crate::kernels::KernelVisitor for FromLists<'_, D> {
        type Output = ();
        fn visit<K: Kernel>(self, kernel: K) {
            summation_from_lists(kernel, self.h, self.domain, self.lists, self.x, self.mass, self.rho)
        }
    }

    #[test]
    fn every_vector_level_gives_the_scalar_lane_sum_to_the_bit() {
        let (domain, p) =
            BoxSetup::new(10, 1.0).with_arrangement(Arrangement::Random { seed: 2 }).build::<3>().unwrap();
        let w = ScaledKernel::<_, 3>::new(crate::kernels::bspline::Quintic, 0.3);
        let neighbours: Vec<u32> = (1..p.len() as u32).collect();
        for count in [0, 1, 7, 8, 9, 100, 999] {
            let list = &neighbours[..count];
            let scalar = lane_sum(&w, &domain, p.position[0], list, &p.position, &p.mass);
            for level in crate::simd::available_levels() {
                let work = LaneSum {
                    w: &w,
                    domain: &domain,
                    x: p.position[0],
                    neighbours: list,
                    positions: &p.position,
                    mass: &p.mass,
                };
                let vector = crate::simd::at_level(level, work);
                assert_eq!(scalar.to_bits(), vector.to_bits(), "{count} neighbours, {level:?}");
            }
        }
    }

    #[test]
    #[should_panic(expected = "no finite value")]
    fn viscosity_kernel_is_refused() {
        let (domain, p) = BoxSetup::new(4, 1.0).build::<2>().unwrap();
        let mut search = NeighbourSearch::new(Method::Grid, domain, 0.3).unwrap();
        search.update(&p.position).unwrap();
        summation(crate::kernels::muller::Viscosity, 0.3, &search, &p.mass, &mut vec![0.0; p.len()]);
    }
}
