//! The O(N²) reference search: every pair is tested. It defines the answer the
//! fast methods must reproduce exactly, and is meant for tests and tiny sets.

use super::SearchMethod;
use crate::domain::Domain;
use crate::math::Vector;

/// Brute-force search over all pairs.
#[derive(Clone, Debug, Default)]
pub(crate) struct Brute<const D: usize> {
    positions: Vec<Vector<D>>,
    /// The particles in the order they are visited (by index if empty).
    visit: Vec<u32>,
    domain: Option<Domain<D>>,
    radius_squared: f64,
    /// Each particle's reach (set by [`SearchMethod::set_reaches`]).
    reaches: Vec<f64>,
}

impl<const D: usize> Brute<D> {
    #[inline]
    fn scan(&self, x: Vector<D>, skip: Option<usize>, mut f: impl FnMut(usize, Vector<D>, f64)) {
        let Some(domain) = &self.domain else { return };
        let n = self.positions.len();
        for k in 0..n {
            let j = if self.visit.is_empty() { k } else { self.visit[k] as usize };
            if Some(j) == skip {
                continue;
            }
            let r_ij = domain.separation(x, self.positions[j]);
            let r2 = r_ij.norm_squared();
            if r2 < self.radius_squared {
                f(j, r_ij, r2.sqrt());
            }
        }
    }
}

impl<const D: usize> SearchMethod<D> for Brute<D> {
    fn rebuild(&mut self, positions: &[Vector<D>], extent: &super::Extent<'_, D>, domain: &Domain<D>, radius: f64) {
        self.visit.clear();
        if let Some(tie) = extent.tie {
            self.visit.extend_from_slice(&tie.by_rank);
        }
        self.positions.clear();
        self.positions.extend_from_slice(positions);
        self.domain = Some(*domain);
        self.radius_squared = radius * radius;
        self.reaches.clear();
    }

    fn set_reaches(&mut self, reaches: &[f64], cap: f64) {
        self.reaches.clear();
        self.reaches.extend(reaches.iter().map(|&r| r.min(cap)));
    }

    fn for_each_neighbour_reaching<F: FnMut(usize)>(&self, i: usize, reach: f64, mut f: F) {
        assert_eq!(self.reaches.len(), self.positions.len(), "set the reaches after the rebuild");
        let reaches = &self.reaches;
        self.scan(self.positions[i], Some(i), |j, _, r| {
            if r < reach.max(reaches[j]) {
                f(j)
            }
        });
    }

    fn for_each_neighbour<F: FnMut(usize, Vector<D>, f64)>(&self, i: usize, f: F) {
        self.scan(self.positions[i], Some(i), f);
    }

    fn for_each_within<F: FnMut(usize, Vector<D>, f64)>(&self, x: Vector<D>, f: F) {
        self.scan(x, None, f);
    }

    fn len(&self) -> usize {
        self.positions.len()
    }

    fn spatial_order(&self) -> Vec<usize> {
        let Some(domain) = &self.domain else { return Vec::new() };
        super::morton_order(&self.positions, domain, self.radius_squared.sqrt())
    }
}
