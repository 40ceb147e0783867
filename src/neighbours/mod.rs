//! Fixed-radius neighbour search: every pair of particles closer than the
//! support radius `h`.
//!
//! One interface, [`NeighbourSearch`], serves density, forces and probes, over
//! several methods chosen by name ([`Method`]). Whatever the method, the answer
//! is exactly the brute-force one: particle `j ≠ i` is a neighbour of `i` when
//! the minimum-image separation `r_ij` (computed by [`Domain::separation`])
//! satisfies `|r_ij|² < h²` in double precision.
//!
//! ```
//! use sph::{domain::Domain, math::Vector, neighbours::{Method, NeighbourSearch}};
//! let domain = Domain::<2>::periodic_cube(1.0).unwrap();
//! let positions = vec![Vector::new([0.05, 0.5]), Vector::new([0.95, 0.5]), Vector::new([0.5, 0.5])];
//! let mut search = NeighbourSearch::new(Method::Grid, domain, 0.2).unwrap();
//! search.update(&positions).unwrap();
//! let mut found = Vec::new();
//! search.for_each_neighbour(0, |j, r_ij, r| found.push((j, r_ij[0], r)));
//! // Particle 1 is 0.1 away through the periodic boundary; particle 2 is too far.
//! assert_eq!(found.len(), 1);
//! assert_eq!(found[0].0, 1);
//! assert!((found[0].1 - 0.1).abs() < 1e-12);
//! ```

pub mod adaptive;
mod brute;
mod cell_search;
mod cells;
mod compact_hash;
mod filter;
mod grid;
mod lists;
mod sort;
mod spatial_hash;

pub use adaptive::{
    KEPT_LEVELS, LevelSearches, Reach, fill_adaptive_lists, fill_adaptive_lists_in_levels, fill_adaptive_lists_of,
    fill_symmetric_lists_of_rows, for_each_level,
};
use brute::Brute;
use compact_hash::CompactHash;
use grid::Grid;
pub use lists::{CHUNK_ROWS, NeighbourLists};
use spatial_hash::SpatialHash;

use crate::domain::Domain;
use crate::math::Vector;
use rayon::prelude::*;
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// A search that cannot be built or updated, with the offending value.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SearchError {
    /// The radius is zero, negative or not finite.
    #[error("the support radius H must be finite and > 0, got {0}")]
    RadiusNotPositive(f64),
    /// The radius reaches half a periodic edge, where the minimum image breaks down.
    #[error("the support radius H = {radius} must be < L/2 = {max} (axis {axis} is periodic with L = {length})")]
    RadiusTooLarge {
        /// The radius given.
        radius: f64,
        /// Half the periodic edge.
        max: f64,
        /// The periodic edge length.
        length: f64,
        /// The axis.
        axis: usize,
    },
    /// A position has a NaN or infinite coordinate.
    #[error("particle {index} has a non-finite position {position:?}")]
    NonFinite {
        /// The particle's index.
        index: usize,
        /// Its coordinates.
        position: Vec<f64>,
    },
    /// A position lies outside the box on a periodic axis.
    #[error(
        "particle {index} has coordinate {value} on periodic axis {axis}, outside [{min}, {max}); wrap positions into the box first"
    )]
    OutsidePeriodicBox {
        /// The particle's index.
        index: usize,
        /// The axis.
        axis: usize,
        /// The coordinate.
        value: f64,
        /// The lower bound of the box.
        min: f64,
        /// The upper bound of the box.
        max: f64,
    },
    /// More particles than 32-bit indices can name.
    #[error("{0} particles is more than the neighbour search supports (2^32 - 1)")]
    TooManyParticles(usize),
}

/// The available search methods, by their command-line names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// `brute`: every pair, O(N²); the reference for tests.
    Brute,
    /// `grid`: a uniform cell list, particles sorted along the z-order curve
    /// of their cells, a dense cell table; the fastest.
    Grid,
    /// `spatial-hash`: cells hashed into a table of about 2N buckets (Teschner
    /// et al. 2003); no grid bounds.
    SpatialHash,
    /// `compact-hash`: z-order sorted particles, a compact list of the used
    /// cells behind a small hash table, incremental updates (Ihmsen et al. 2011).
    CompactHash,
}

impl Method {
    /// Every method.
    pub const ALL: [Method; 4] = [Method::Brute, Method::Grid, Method::SpatialHash, Method::CompactHash];

    /// The fastest method, the default everywhere.
    pub const FASTEST: Method = Method::Grid;

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Brute => "brute",
            Method::Grid => "grid",
            Method::SpatialHash => "spatial-hash",
            Method::CompactHash => "compact-hash",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown method name.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("unknown search method `{0}`; expected one of: {names}", names = Method::ALL.map(Method::name).join(", "))]
pub struct UnknownMethod(pub String);

impl FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL.into_iter().find(|m| m.name() == s).ok_or_else(|| UnknownMethod(s.to_string()))
    }
}

/// What every search method does. The generic closures make this a static
/// interface; [`NeighbourSearch`] picks the method at run time.
pub(crate) trait SearchMethod<const D: usize>: Send + Sync {
    /// Rebuilds the structure for `positions`, which [`NeighbourSearch`] has
    /// checked (finite, inside the box on periodic axes, at most `u32::MAX`)
    /// and which lie within `extent.bounds`.
    fn rebuild(&mut self, positions: &[Vector<D>], extent: &Extent<'_, D>, domain: &Domain<D>, radius: f64);

    /// Calls `f(j, r_ij, |r_ij|)` for every neighbour `j ≠ i` of particle `i`.
    fn for_each_neighbour<F: FnMut(usize, Vector<D>, f64)>(&self, i: usize, f: F);

    /// [`for_each_neighbour`](Self::for_each_neighbour) of the neighbours
    /// closer than `reach` (at most the radius) alone; the cell methods scan
    /// only the cells within `reach`.
    fn for_each_neighbour_within<F: FnMut(usize, Vector<D>, f64)>(&self, i: usize, reach: f64, mut f: F) {
        self.for_each_neighbour(i, |j, r_ij, r| {
            if r < reach {
                f(j, r_ij, r)
            }
        })
    }

    /// Records each particle's reach, capped at `cap` (the radius), for
    /// [`for_each_neighbour_reaching`](Self::for_each_neighbour_reaching).
    fn set_reaches(&mut self, reaches: &[f64], cap: f64);

    /// Calls `f(j)` for every neighbour `j ≠ i` of particle `i` closer than
    /// the wider of `reach` and `j`'s own, in the order of
    /// [`for_each_neighbour`](Self::for_each_neighbour): the cell methods
    /// skip the cells no such neighbour can be in, and test the reaches with
    /// the distance in their vector filter.
    fn for_each_neighbour_reaching<F: FnMut(usize)>(&self, i: usize, reach: f64, f: F);

    /// Calls `f(j, x − x_j, |x − x_j|)` for every particle within the radius of
    /// the point `x` (wrapped into the box).
    fn for_each_within<F: FnMut(usize, Vector<D>, f64)>(&self, x: Vector<D>, f: F);

    /// Fills `lists` with every particle's neighbours, in the order of
    /// [`for_each_neighbour`](Self::for_each_neighbour); particles with
    /// `skip[i]` get empty lists.
    fn fill_lists(&self, lists: &mut NeighbourLists, skip: Option<&[bool]>) {
        let n = self.len();
        lists.fill_rows(n, |i, out| {
            if !skip.is_some_and(|s| s[i]) {
                self.for_each_neighbour(i, |j, _, _| out.push(j as u32));
            }
        });
        lists.row_of.clear();
    }

    /// The number of particles of the last rebuild.
    fn len(&self) -> usize;

    /// A z-order (Morton) permutation of the particles: new position `k` holds
    /// old particle `order[k]`.
    fn spatial_order(&self) -> Vec<usize>;
}

/// The whole particle set a search is a part of (on one rank of several):
/// its bounding box and its count over all ranks. A search sized by the
/// whole set has the same cells on every rank.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Whole<const D: usize> {
    /// The component-wise bounding box of all positions.
    pub bounds: (Vector<D>, Vector<D>),
    /// The number of particles.
    pub count: usize,
}

/// The order of particles within a cell: by a rank per particle (its id's
/// place among the ids) instead of by index.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tie {
    /// The ids the ranks were computed from.
    ids: Vec<u64>,
    /// `rank[i]`: the place of particle `i`'s id among the ids.
    pub rank: Vec<u32>,
    /// `by_rank[r]`: the particle of rank `r`.
    pub by_rank: Vec<u32>,
    /// Whether the ranks changed since the last rebuild.
    pub changed: bool,
}

impl Tie {
    /// Updates the ranks for `ids` (distinct), recomputing them only if the ids changed.
    fn update(&mut self, ids: &[u64]) {
        self.changed = self.ids != ids;
        if !self.changed {
            return;
        }
        self.ids.clear();
        self.ids.extend_from_slice(ids);
        self.by_rank.clear();
        self.by_rank.par_extend((0..ids.len() as u32).into_par_iter());
        self.by_rank.par_sort_unstable_by_key(|&i| ids[i as usize]);
        self.rank.resize(ids.len(), 0);
        let rank = sort::Shared(self.rank.as_mut_ptr());
        self.by_rank.par_iter().enumerate().for_each(|(r, &i)| {
            // SAFETY: `by_rank` is a permutation: each i is written once.
            unsafe { *rank.at(i as usize) = r as u32 };
        });
    }
}

/// What a rebuild sizes its cells by and orders a cell's particles by.
pub(crate) struct Extent<'a, const D: usize> {
    /// A box holding every position (of the whole set).
    pub bounds: (Vector<D>, Vector<D>),
    /// The particles of the whole set.
    pub count: usize,
    /// The order within a cell; by index if none.
    pub tie: Option<&'a Tie>,
}

/// The methods' structures, one variant each.
#[derive(Clone, Debug)]
enum Structure<const D: usize> {
    Brute(Brute<D>),
    Grid(Box<Grid<D>>),
    SpatialHash(Box<SpatialHash<D>>),
    CompactHash(Box<CompactHash<D>>),
}

macro_rules! on_structure {
    ($structure:expr, $s:ident => $body:expr) => {
        match $structure {
            Structure::Brute($s) => $body,
            Structure::Grid($s) => $body,
            Structure::SpatialHash($s) => $body,
            Structure::CompactHash($s) => $body,
        }
    };
}

/// A neighbour search over one domain and radius, rebuilt by [`update`]
/// whenever the particles move.
///
/// [`update`]: Self::update
#[derive(Clone, Debug)]
pub struct NeighbourSearch<const D: usize> {
    method: Method,
    domain: Domain<D>,
    radius: f64,
    len: usize,
    structure: Structure<D>,
    tie: Tie,
}

impl<const D: usize> NeighbourSearch<D> {
    /// A search with `method` for pairs closer than `radius` in `domain`.
    ///
    /// The radius must be finite, positive and below half of every periodic edge.
    pub fn new(method: Method, domain: Domain<D>, radius: f64) -> Result<Self, SearchError> {
        check_radius(&domain, radius)?;
        let structure = match method {
            Method::Brute => Structure::Brute(Brute::default()),
            Method::Grid => Structure::Grid(Box::default()),
            Method::SpatialHash => Structure::SpatialHash(Box::default()),
            Method::CompactHash => Structure::CompactHash(Box::default()),
        };
        Ok(Self { method, domain, radius, len: 0, structure, tie: Tie::default() })
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The search radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The domain.
    pub fn domain(&self) -> &Domain<D> {
        &self.domain
    }

    /// The number of particles of the last update.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the last update had no particles.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Rebuilds the search for new positions. Refuses non-finite positions and
    /// positions outside the box on a periodic axis, leaving the search as it was.
    /// Runs on a worker of the current rayon pool (the caller waits once, not
    /// once per parallel pass).
    pub fn update(&mut self, positions: &[Vector<D>]) -> Result<(), SearchError> {
        let bounds = check_positions(&self.domain, positions)?;
        let extent = Extent { bounds, count: positions.len(), tie: None };
        let (domain, radius) = (&self.domain, self.radius);
        let structure = &mut self.structure;
        rayon::scope(|_| on_structure!(structure, s => s.rebuild(positions, &extent, domain, radius)));
        self.len = positions.len();
        Ok(())
    }

    /// Rebuilds the search as [`update`](Self::update) does, with the
    /// particles of a cell visited in the order of their (distinct) `ids`
    /// rather than their indices, and with the cells of the `whole` set
    /// (all ranks') if given. The neighbours of a particle then come in an
    /// order that depends on the positions and ids of the particles near it
    /// only: the same on every rank that holds them, however the particles
    /// are stored.
    pub fn update_in_id_order(
        &mut self,
        positions: &[Vector<D>],
        ids: &[u64],
        whole: Option<Whole<D>>,
    ) -> Result<(), SearchError> {
        let bounds = check_positions(&self.domain, positions)?;
        self.rebuild_in_id_order(positions, bounds, ids, whole);
        Ok(())
    }

    /// [`update_in_id_order`](Self::update_in_id_order) of positions that
    /// [`check_positions`] passed, with the bounds it found.
    pub(crate) fn rebuild_in_id_order(
        &mut self,
        positions: &[Vector<D>],
        bounds: (Vector<D>, Vector<D>),
        ids: &[u64],
        whole: Option<Whole<D>>,
    ) {
        assert_eq!(ids.len(), positions.len(), "one id per particle");
        self.tie.update(ids);
        let extent = match whole {
            Some(w) => Extent { bounds: w.bounds, count: w.count, tie: Some(&self.tie) },
            None => Extent { bounds, count: positions.len(), tie: Some(&self.tie) },
        };
        let (domain, radius) = (&self.domain, self.radius);
        let structure = &mut self.structure;
        rayon::scope(|_| on_structure!(structure, s => s.rebuild(positions, &extent, domain, radius)));
        self.len = positions.len();
    }

    /// Moves the search to `radius` in `domain` (checked as [`new`](Self::new)
    /// checks them), keeping its memory; the next update rebuilds it there.
    pub(crate) fn set_radius(&mut self, domain: Domain<D>, radius: f64) -> Result<(), SearchError> {
        check_radius(&domain, radius)?;
        self.domain = domain;
        self.radius = radius;
        Ok(())
    }

    /// Calls `f(j, r_ij, |r_ij|)` for every neighbour `j ≠ i` of particle `i`,
    /// with `r_ij = x_i − x_j` the minimum-image separation.
    #[inline]
    pub fn for_each_neighbour<F: FnMut(usize, Vector<D>, f64)>(&self, i: usize, f: F) {
        assert!(i < self.len, "particle {i} out of range: the search holds {} particles", self.len);
        on_structure!(&self.structure, s => s.for_each_neighbour(i, f))
    }

    /// [`for_each_neighbour`](Self::for_each_neighbour) of the neighbours
    /// closer than `reach` alone, in the same order: a query narrower than
    /// the search's radius, which scans only the cells within its reach.
    #[inline]
    pub fn for_each_neighbour_within<F: FnMut(usize, Vector<D>, f64)>(&self, i: usize, reach: f64, f: F) {
        assert!(i < self.len, "particle {i} out of range: the search holds {} particles", self.len);
        assert!(reach <= self.radius, "the reach {reach} exceeds the search radius {}", self.radius);
        on_structure!(&self.structure, s => s.for_each_neighbour_within(i, reach, f))
    }

    /// Records each particle's reach `R_j` (`reaches` in particle order,
    /// capped at the radius), for
    /// [`for_each_neighbour_reaching`](Self::for_each_neighbour_reaching).
    /// An update forgets them.
    pub fn set_reaches(&mut self, reaches: &[f64]) {
        assert_eq!(reaches.len(), self.len, "one reach per particle");
        let cap = self.radius;
        on_structure!(&mut self.structure, s => s.set_reaches(reaches, cap))
    }

    /// Calls `f(j)` for every neighbour `j` of `i` closer than
    /// `max(reach, R_j)` and no other, with `R_j` from
    /// [`set_reaches`](Self::set_reaches) (the pairs of symmetric lists), in
    /// the order of [`for_each_neighbour`](Self::for_each_neighbour). The cell
    /// methods skip the cells beyond both reaches, and test each candidate's
    /// reach, stored beside its position, in the distance filter.
    #[inline]
    pub fn for_each_neighbour_reaching<F: FnMut(usize)>(&self, i: usize, reach: f64, f: F) {
        assert!(i < self.len, "particle {i} out of range: the search holds {} particles", self.len);
        on_structure!(&self.structure, s => s.for_each_neighbour_reaching(i, reach, f))
    }

    /// Calls `f(j, x − x_j, |x − x_j|)` for every particle `j` closer than the
    /// radius to the point `x` (any point; wrapped into the box first).
    pub fn for_each_within<F: FnMut(usize, Vector<D>, f64)>(&self, x: Vector<D>, f: F) {
        assert!(x.is_finite(), "query point {x:?} is not finite");
        let x = self.domain.wrap(x);
        on_structure!(&self.structure, s => s.for_each_within(x, f))
    }

    /// Fills `lists` with every particle's neighbours, in parallel. The lists'
    /// buffers are reused, so repeated calls of similar size do not allocate.
    pub fn fill_lists(&self, lists: &mut NeighbourLists) {
        rayon::scope(|_| on_structure!(&self.structure, s => s.fill_lists(lists, None)))
    }

    /// Like [`fill_lists`](Self::fill_lists), but the particles with
    /// `skip[i]` get empty lists (they still appear in the others' lists).
    pub fn fill_lists_except(&self, lists: &mut NeighbourLists, skip: &[bool]) {
        assert_eq!(skip.len(), self.len, "one flag per particle");
        rayon::scope(|_| on_structure!(&self.structure, s => s.fill_lists(lists, Some(skip))))
    }

    /// A permutation along the z-order (Morton) curve of the search's cells:
    /// new position `k` holds old particle `order[k]`. Storing the particles in
    /// this order (e.g. with [`Particles::permute`](crate::particles::Particles::permute))
    /// puts neighbours near in memory and, for the cell methods, makes the
    /// next search's internal order the particles' own.
    pub fn spatial_order(&self) -> Vec<usize> {
        on_structure!(&self.structure, s => s.spatial_order())
    }
}

/// Refuses a radius that is not positive, or not below half a periodic edge.
pub fn check_radius<const D: usize>(domain: &Domain<D>, radius: f64) -> Result<(), SearchError> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(SearchError::RadiusNotPositive(radius));
    }
    for axis in 0..D {
        let length = domain.length()[axis];
        if domain.periodic()[axis] && radius >= 0.5 * length {
            return Err(SearchError::RadiusTooLarge { radius, max: 0.5 * length, length, axis });
        }
    }
    Ok(())
}

/// Refuses non-finite positions and positions outside the box on periodic
/// axes; otherwise returns their bounding box, found in the same pass.
pub fn check_positions<const D: usize>(
    domain: &Domain<D>,
    positions: &[Vector<D>],
) -> Result<(Vector<D>, Vector<D>), SearchError> {
    if positions.len() > u32::MAX as usize {
        return Err(SearchError::TooManyParticles(positions.len()));
    }
    let bad = |x: &Vector<D>| !x.is_finite() || domain.periodic_axis_outside(*x).is_some();
    // Per chunk: the bounding box and the first bad index.
    type Partial<const D: usize> = (Vector<D>, Vector<D>, Option<usize>);
    let empty = || -> Partial<D> { (Vector::splat(f64::INFINITY), Vector::splat(f64::NEG_INFINITY), None) };
    let (lo, hi, first_bad) = positions
        .par_iter()
        .enumerate()
        .fold(empty, |(lo, hi, b), (i, x)| {
            let b = b.or(bad(x).then_some(i));
            (Vector::from_fn(|k| lo[k].min(x[k])), Vector::from_fn(|k| hi[k].max(x[k])), b)
        })
        .reduce(empty, |(a, b, i), (c, d, j)| {
            let first = match (i, j) {
                (Some(i), Some(j)) => Some(i.min(j)),
                (i, j) => i.or(j),
            };
            (Vector::from_fn(|k| a[k].min(c[k])), Vector::from_fn(|k| b[k].max(d[k])), first)
        });
    match first_bad {
        None => Ok((lo, hi)),
        Some(index) => {
            let x = positions[index];
            if !x.is_finite() {
                return Err(SearchError::NonFinite { index, position: x.0.to_vec() });
            }
            let axis = domain.periodic_axis_outside(x).unwrap_or(0);
            let (min, max) = (domain.min(), domain.max());
            Err(SearchError::OutsidePeriodicBox { index, axis, value: x[axis], min: min[axis], max: max[axis] })
        }
    }
}

#[cfg(test)]
mod tests;

/// A z-order (Morton) permutation of `positions` over cells of width `radius`:
/// new position `k` holds old particle `order[k]`, ties in index order.
pub fn morton_order<const D: usize>(positions: &[Vector<D>], domain: &Domain<D>, radius: f64) -> Vec<usize> {
    let cells = cells::CellGrid::new(positions.len(), cells::bounding_box(positions), domain, radius);
    let keys: Vec<u32> = positions.par_iter().map(|&x| cells.code_of(x)).collect();
    let mut order = Vec::new();
    sort::RadixSorter::default().sort(&keys, (cells.code_space() - 1) as u32, &mut order);
    order.into_iter().map(|i| i as usize).collect()
}
