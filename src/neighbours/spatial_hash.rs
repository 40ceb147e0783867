//! `spatial-hash`: optimised spatial hashing (Teschner, Heidelberger, Müller,
//! Pomeranets & Gross 2003).
//!
//! The integer cell coordinates `(i, j, k)` of a cell `h` wide (on the lattice
//! `floor(x / h)`, unbounded on open axes, so no grid bounds are needed) are
//! hashed as `(i·73856093 xor j·19349663 xor k·83492791) mod T` into a table of
//! `T` buckets, `T` the first prime ≥ 2N. Particles are sorted by bucket. A
//! bucket may hold particles of several cells (a collision): a query visits
//! the buckets of its 3^D adjacent cells, each once, and the exact distance
//! test rejects the strangers. Periodic axes wrap the cell coordinates, and
//! since a bucket mixes cells, separations take the full minimum image.

use super::cell_search::{Adjacent, CellIndex, CellSearch};
use super::sort::Shared;
use crate::domain::Domain;
use crate::math::Vector;
use rayon::prelude::*;

/// Spatial-hashing search.
pub(crate) type SpatialHash<const D: usize> = CellSearch<D, BucketIndex<D>>;

/// The primes of Teschner et al. 2003.
const PRIMES: [i64; 3] = [73_856_093, 19_349_663, 83_492_791];

/// The cell lattice and the hash table of buckets.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct BucketIndex<const D: usize> {
    /// The table size T (a prime).
    buckets: u32,
    inverse_size: [f64; D],
    /// Cells per periodic axis (0 on open axes).
    dims: [i64; D],
    min: [f64; D],
    bounds: Option<(Vector<D>, Vector<D>)>,
    /// `bucket_start[b]..bucket_start[b + 1]` are the slots of bucket `b`.
    bucket_start: Vec<u32>,
}

impl<const D: usize> Default for BucketIndex<D> {
    fn default() -> Self {
        Self { buckets: 1, inverse_size: [1.0; D], dims: [0; D], min: [0.0; D], bounds: None, bucket_start: vec![0, 0] }
    }
}

/// The first prime ≥ `n` (n ≥ 2).
fn next_prime(n: u64) -> u64 {
    let is_prime = |m: u64| m >= 2 && (2..).take_while(|d| d * d <= m).all(|d| !m.is_multiple_of(d));
    (n.max(2)..).find(|&m| is_prime(m)).unwrap_or(2)
}

impl<const D: usize> BucketIndex<D> {
    /// The integer coordinates of the cell holding `x`.
    #[inline(always)]
    fn coords(&self, x: Vector<D>) -> [i64; D] {
        std::array::from_fn(|k| {
            if self.dims[k] > 0 {
                (((x[k] - self.min[k]) * self.inverse_size[k]) as i64).min(self.dims[k] - 1)
            } else {
                (x[k] * self.inverse_size[k]).floor() as i64
            }
        })
    }

    #[inline(always)]
    fn hash(&self, c: [i64; D]) -> u32 {
        let mut h = 0i64;
        for k in 0..D {
            h ^= c[k].wrapping_mul(PRIMES[k]);
        }
        (h as u64 % self.buckets as u64) as u32
    }
}

impl<const D: usize> CellIndex<D> for BucketIndex<D> {
    fn prepare(&mut self, n: usize, bounds: (Vector<D>, Vector<D>), domain: &Domain<D>, radius: f64) -> bool {
        let width = radius * (1.0 + 1e-9);
        let (length, periodic) = (domain.length(), domain.periodic());
        let mut next = Self {
            buckets: next_prime(2 * n as u64).min(u32::MAX as u64 - 1) as u32,
            dims: std::array::from_fn(|k| if periodic[k] { ((length[k] / width).floor() as i64).max(1) } else { 0 }),
            min: domain.min().0,
            bounds: Some(bounds),
            ..Self::default()
        };
        next.inverse_size =
            std::array::from_fn(|k| if periodic[k] { next.dims[k] as f64 / length[k] } else { 1.0 / width });
        let same = next.buckets == self.buckets && next.inverse_size == self.inverse_size && next.dims == self.dims;
        next.bucket_start = std::mem::take(&mut self.bucket_start);
        *self = next;
        same
    }

    #[inline(always)]
    fn key(&self, x: Vector<D>) -> u32 {
        self.hash(self.coords(x))
    }

    fn max_key(&self) -> u32 {
        self.buckets.saturating_sub(1)
    }

    fn index(&mut self, sorted: &[u32]) {
        let buckets = self.buckets as usize;
        let n = sorted.len();
        self.bucket_start.resize(buckets + 1, 0);
        let start = Shared(self.bucket_start.as_mut_ptr());
        (0..n + 1).into_par_iter().with_min_len(4096).for_each(|s| {
            let from = if s == 0 { 0 } else { sorted[s - 1] as usize + 1 };
            let to = if s == n { buckets } else { sorted[s] as usize };
            for b in from..=to {
                // SAFETY: the ranges from..=to partition 0..=buckets over s.
                unsafe { *start.at(b) = s as u32 };
            }
        });
    }

    #[inline]
    fn for_each_adjacent(&self, x: Vector<D>, mut f: impl FnMut(Adjacent<D>)) {
        let home = self.coords(x);
        let minimum_image = self.dims.iter().any(|&d| d > 0);
        let mut offset = [-1i64; D];
        loop {
            let cell: [i64; D] = std::array::from_fn(|k| {
                let c = home[k] + offset[k];
                if self.dims[k] > 0 { c.rem_euclid(self.dims[k]) } else { c }
            });
            let b = self.hash(cell);
            let (begin, end) = (self.bucket_start[b as usize], self.bucket_start[b as usize + 1]);
            // A bucket may hold cells anywhere: no gap is known.
            f(Adjacent { key: b, begin, end, shift: Vector::zeros(), minimum_image, gap: 0.0 });
            let mut k = 0;
            loop {
                offset[k] += 1;
                if offset[k] <= 1 {
                    break;
                }
                offset[k] = -1;
                k += 1;
                if k == D {
                    return;
                }
            }
        }
    }

    fn region(&self) -> (Vector<D>, Vector<D>) {
        let (lo, hi) = self.bounds.unwrap_or((Vector::zeros(), Vector::zeros()));
        (lo, hi - lo)
    }

    fn same_cell(&self, a: Vector<D>, b: Vector<D>) -> bool {
        self.coords(a) == self.coords(b)
    }

    fn is_z_order(&self) -> bool {
        false
    }
}
