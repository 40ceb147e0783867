//! The machinery shared by the cell-based methods; they differ only in how a
//! cell's particles are found (their [`CellIndex`]).
//!
//! - Every particle gets a cell key; particles are sorted by (key, index), or
//!   by (key, id) for a search in id order, with a parallel radix sort, and their positions copied in that order, one array
//!   per axis (double precision, and single precision for the prefilter).
//! - After a step, when the cells are unchanged, only the particles whose key
//!   changed are moved: sorted among themselves and merged back (temporal
//!   coherence, Ihmsen et al. 2011). The result equals a full sort, so the order,
//!   and every sum taken over it, depends on the positions only, not on history.
//! - A query collects the ≤ 3^D cells adjacent to its own, sorts them by key,
//!   drops repeated keys (hash collisions), and merges contiguous slot ranges
//!   into runs, which the exact filter tests.
//! - Lists are filled cell by cell, in parallel over fixed chunks, so each
//!   cell's runs are computed and its candidates gathered once for all its
//!   particles.

use super::filter::{CellQuery, Isa, Run, SLACK, Soa, filter_cell, filter_run};
use super::lists::{CHUNK_ROWS, NeighbourLists};
use super::sort::{RadixSorter, Shared};
use super::{Extent, SearchMethod, Tie};
use crate::domain::Domain;
use crate::math::Vector;
use rayon::prelude::*;

/// The most cells adjacent to a cell, itself included.
pub(crate) const MAX_ADJACENT: usize = 27;

/// One cell adjacent to a query's: its key, its slots and how to separate.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Adjacent<const D: usize> {
    /// The cell's sort key.
    pub key: u32,
    /// Its slots.
    pub begin: u32,
    /// One past its last slot.
    pub end: u32,
    /// Subtracted from `x − x_j`: 0 or ±L per axis.
    pub shift: Vector<D>,
    /// Take the minimum image instead of the shift.
    pub minimum_image: bool,
    /// A lower bound of the squared distance from the query to the cell's
    /// points (0 where unknown).
    pub gap: f64,
}

/// How a method keys and finds cells.
pub(crate) trait CellIndex<const D: usize>: Clone + Default + Send + Sync + std::fmt::Debug {
    /// Sets up the cells for `n` particles within `bounds`; returns whether
    /// they are the same cells as at the last call (so keys are comparable).
    fn prepare(&mut self, n: usize, bounds: (Vector<D>, Vector<D>), domain: &Domain<D>, radius: f64) -> bool;

    /// The sort key of the cell holding `x`.
    fn key(&self, x: Vector<D>) -> u32;

    /// An upper bound of the keys.
    fn max_key(&self) -> u32;

    /// Builds the lookup from the keys of the sorted slots.
    fn index(&mut self, sorted_keys: &[u32]);

    /// Calls `f` for every cell adjacent to the cell of `x` (itself included).
    fn for_each_adjacent(&self, x: Vector<D>, f: impl FnMut(Adjacent<D>));

    /// The origin and extent of the region the positions (and their periodic
    /// images) lie in, for the single-precision copy.
    fn region(&self) -> (Vector<D>, Vector<D>);

    /// Whether two positions of the same key are in the same cell (keys of a
    /// hashed index collide).
    fn same_cell(&self, _a: Vector<D>, _b: Vector<D>) -> bool {
        true
    }

    /// Whether the keys follow the z-order curve (so the slot order is one).
    fn is_z_order(&self) -> bool {
        true
    }
}

/// The runs of one query, on the stack.
pub(crate) struct Runs<const D: usize> {
    runs: [Run<D>; MAX_ADJACENT],
    len: usize,
}

impl<const D: usize> Runs<D> {
    fn new() -> Self {
        Self { runs: [Run { begin: 0, end: 0, shift: Vector::zeros(), minimum_image: false }; MAX_ADJACENT], len: 0 }
    }

    fn as_slice(&self) -> &[Run<D>] {
        &self.runs[..self.len]
    }
}

/// A search over cells found through the index `I`.
#[derive(Clone, Debug)]
pub(crate) struct CellSearch<const D: usize, I> {
    isa: Isa,
    index: I,
    domain: Option<Domain<D>>,
    radius: f64,
    radius_squared: f64,
    /// Positions in slot order.
    soa: Soa<D>,
    /// Slot → particle index.
    order: Vec<u32>,
    /// Particle index → slot.
    slot: Vec<u32>,
    /// Cell key per slot.
    slot_key: Vec<u32>,
    /// Whether slot `s` is particle `s` for every `s`.
    identity: bool,
    /// Per slot: the largest reach of its cell's particles (set by
    /// [`SearchMethod::set_reaches`]; empty until then).
    cell_reach: Vec<f64>,
    /// Per slot: its particle's reach (set with `cell_reach`).
    slot_reach: Vec<f64>,
    keys: Vec<u32>,
    sorter: RadixSorter,
}

impl<const D: usize, I: CellIndex<D>> Default for CellSearch<D, I> {
    fn default() -> Self {
        Self::with_isa(Isa::detect())
    }
}

impl<const D: usize, I: CellIndex<D>> CellSearch<D, I> {
    /// A search whose filter uses `isa`.
    pub(crate) fn with_isa(isa: Isa) -> Self {
        Self {
            isa,
            index: I::default(),
            domain: None,
            radius: 0.0,
            radius_squared: 0.0,
            soa: Soa::default(),
            order: Vec::new(),
            slot: Vec::new(),
            slot_key: Vec::new(),
            identity: true,
            cell_reach: Vec::new(),
            slot_reach: Vec::new(),
            keys: Vec::new(),
            sorter: RadixSorter::default(),
        }
    }

    /// The runs of slots adjacent to the cell of `x` (those `keep` accepts),
    /// in key order, repeated keys dropped, contiguous ranges merged.
    #[inline]
    fn runs(&self, x: Vector<D>, keep: impl Fn(&Adjacent<D>) -> bool, out: &mut Runs<D>) {
        let mut adjacent =
            [Adjacent { key: 0, begin: 0, end: 0, shift: Vector::zeros(), minimum_image: false, gap: 0.0 };
                MAX_ADJACENT];
        // Sort keys: the cell key above, the entry's index in the low five bits.
        let mut keys = [0u64; MAX_ADJACENT];
        let mut n = 0;
        self.index.for_each_adjacent(x, |a| {
            if keep(&a) {
                adjacent[n] = a;
                keys[n] = (a.key as u64) << 5 | n as u64;
                n += 1;
            }
        });
        let keys = &mut keys[..n];
        keys.sort_unstable();
        out.len = 0;
        let mut last_key = None;
        for &k in keys.iter() {
            let a = adjacent[(k & 31) as usize];
            // A key seen already (two adjacent cells hashed together): its slots are visited.
            if last_key.replace(a.key) == Some(a.key) || a.begin == a.end {
                continue;
            }
            if let Some(last) = out.len.checked_sub(1).map(|l| &mut out.runs[l])
                && last.end == a.begin
                && last.shift == a.shift
                && last.minimum_image == a.minimum_image
            {
                last.end = a.end;
                continue;
            }
            out.runs[out.len] = Run { begin: a.begin, end: a.end, shift: a.shift, minimum_image: a.minimum_image };
            out.len += 1;
        }
    }

    /// Calls `f(slot, r_ij, r²)` for every slot within `reach` (at most the
    /// radius) of `x`, except `skip`.
    #[inline]
    fn scan(&self, x: Vector<D>, reach: f64, skip: u32, mut f: impl FnMut(usize, Vector<D>, f64)) {
        let Some(domain) = &self.domain else { return };
        let mut runs = Runs::new();
        // A hair wide of `reach²`: the caller's test `|r| < reach` decides.
        let radius_squared = if reach < self.radius { (reach * (1.0 + 1e-12)).powi(2) } else { self.radius_squared };
        self.runs(x, |a| a.gap < radius_squared, &mut runs);
        self.scan_runs(x, &runs, skip, radius_squared, None, |s, run| {
            let r_ij = self.soa.separation(x, s, run, domain);
            f(s, r_ij, r_ij.norm_squared())
        });
    }

    /// Calls `f(slot, run)` for every slot of `runs` with `r² < radius_squared`,
    /// except `skip`, and with `reaching = (reach, reaches)` (a reach per slot)
    /// only those with `|r| < max(reach, reaches[slot])`.
    #[inline]
    fn scan_runs(
        &self,
        x: Vector<D>,
        runs: &Runs<D>,
        skip: u32,
        radius_squared: f64,
        reaching: Option<(f64, &[f64])>,
        mut f: impl FnMut(usize, &Run<D>),
    ) {
        let Some(domain) = &self.domain else { return };
        const BLOCK: u32 = 64;
        let mut accepted = [0u32; BLOCK as usize + SLACK];
        for run in runs.as_slice() {
            let mut start = run.begin;
            while start < run.end {
                let part = Run { begin: start, end: (start + BLOCK).min(run.end), ..*run };
                // SAFETY: `accepted` holds BLOCK + SLACK ≥ part.len() + SLACK slots,
                // and the reaches (set in slot order) cover every slot.
                let count = unsafe {
                    filter_run(
                        self.isa,
                        x,
                        &self.soa,
                        &part,
                        domain,
                        radius_squared,
                        skip,
                        reaching,
                        accepted.as_mut_ptr(),
                    )
                };
                for &s in &accepted[..count] {
                    f(s as usize, run);
                }
                start = part.end;
            }
        }
    }

    /// Sorts the slots by (key, index), or (key, tie rank), from scratch.
    fn sort(&mut self, positions: &[Vector<D>], tie: Option<&Tie>) {
        self.keys.clear();
        let index = &self.index;
        match tie {
            None => self.keys.par_extend(positions.par_iter().map(|&x| index.key(x))),
            // Keys in rank order: the stable sort then orders equal keys by rank.
            Some(t) => self.keys.par_extend(t.by_rank.par_iter().map(|&i| index.key(positions[i as usize]))),
        }
        let sorted = self.sorter.sort(&self.keys, self.index.max_key(), &mut self.order);
        self.slot_key.clear();
        self.slot_key.extend_from_slice(sorted);
        if let Some(t) = tie {
            self.order.par_iter_mut().for_each(|r| *r = t.by_rank[*r as usize]);
        }
    }

    /// Re-sorts after the particles moved within unchanged cells: only the
    /// particles whose key changed are moved (sorted among themselves and
    /// merged back). Returns false, doing nothing, when too many moved for this
    /// to pay.
    fn resort(&mut self, positions: &[Vector<D>], tie: Option<&Tie>) -> bool {
        if tie.is_some_and(|t| t.changed) {
            return false;
        }
        let n = positions.len();
        self.keys.clear();
        let index = &self.index;
        self.keys.par_extend(self.order.par_iter().map(|&i| index.key(positions[i as usize])));
        let moved = self.keys.par_iter().zip(&self.slot_key).filter(|(a, b)| a != b).count();
        if moved == 0 {
            return true;
        }
        if moved > n / 8 {
            return false;
        }
        // Within a key: by index, or by tie rank (mapped back below).
        let key = |k: u32, i: u32| (k as u64) << 32 | tie.map_or(i, |t| t.rank[i as usize]) as u64;
        let mut movers: Vec<u64> = Vec::with_capacity(moved);
        let mut stayers: Vec<u64> = Vec::with_capacity(n - moved);
        for ((&k, &old), &i) in self.keys.iter().zip(&self.slot_key).zip(&self.order) {
            if k == old { stayers.push(key(k, i)) } else { movers.push(key(k, i)) }
        }
        movers.sort_unstable();
        let (mut a, mut b) = (0, 0);
        for s in 0..n {
            let take_stayer = b == movers.len() || (a < stayers.len() && stayers[a] < movers[b]);
            let k = if take_stayer {
                a += 1;
                stayers[a - 1]
            } else {
                b += 1;
                movers[b - 1]
            };
            self.slot_key[s] = (k >> 32) as u32;
            self.order[s] = tie.map_or(k as u32, |t| t.by_rank[k as u32 as usize]);
        }
        true
    }
}

impl<const D: usize, I: CellIndex<D>> SearchMethod<D> for CellSearch<D, I> {
    fn rebuild(&mut self, positions: &[Vector<D>], extent: &Extent<'_, D>, domain: &Domain<D>, radius: f64) {
        let n = positions.len();
        let same_cells = self.index.prepare(extent.count, extent.bounds, domain, radius)
            && self.order.len() == n
            && self.domain.as_ref() == Some(domain)
            && self.radius == radius;
        if !(same_cells && self.resort(positions, extent.tie)) {
            self.sort(positions, extent.tie);
        }
        self.slot.resize(n, 0);
        let slot = Shared(self.slot.as_mut_ptr());
        self.order.par_iter().enumerate().for_each(|(s, &i)| {
            // SAFETY: `order` is a permutation: each i is written once.
            unsafe { *slot.at(i as usize) = s as u32 };
        });
        self.index.index(&self.slot_key);
        let (origin, extent) = self.index.region();
        self.soa.gather(positions, &self.order, origin, extent, radius);
        self.identity = self.order.par_iter().enumerate().all(|(s, &i)| s == i as usize);
        self.domain = Some(*domain);
        self.radius = radius;
        self.radius_squared = radius * radius;
        self.cell_reach.clear();
    }

    fn for_each_neighbour<F: FnMut(usize, Vector<D>, f64)>(&self, i: usize, mut f: F) {
        let s = self.slot[i];
        self.scan(self.soa.get(s as usize), self.radius, s, |t, r_ij, r2| f(self.order[t] as usize, r_ij, r2.sqrt()));
    }

    fn for_each_neighbour_within<F: FnMut(usize, Vector<D>, f64)>(&self, i: usize, reach: f64, mut f: F) {
        let s = self.slot[i];
        self.scan(self.soa.get(s as usize), reach, s, |t, r_ij, r2| {
            let r = r2.sqrt();
            if r < reach {
                f(self.order[t] as usize, r_ij, r)
            }
        });
    }

    fn set_reaches(&mut self, reaches: &[f64], cap: f64) {
        assert_eq!(reaches.len(), self.order.len(), "one reach per particle");
        let (order, keys) = (&self.order, &self.slot_key);
        self.slot_reach.clear();
        self.slot_reach.extend(order.iter().map(|&i| reaches[i as usize].min(cap)));
        self.cell_reach.clear();
        self.cell_reach.extend_from_slice(&self.slot_reach);
        // The maximum over each run of equal keys (a cell, or a bucket of cells), at each of its slots.
        let mut begin = 0;
        while begin < keys.len() {
            let end = begin + keys[begin..].iter().take_while(|&&k| k == keys[begin]).count();
            let largest = self.cell_reach[begin..end].iter().copied().fold(0.0, f64::max);
            self.cell_reach[begin..end].fill(largest);
            begin = end;
        }
    }

    fn for_each_neighbour_reaching<F: FnMut(usize)>(&self, i: usize, reach: f64, mut f: F) {
        assert_eq!(self.cell_reach.len(), self.order.len(), "set the reaches after the rebuild");
        let s = self.slot[i];
        if self.domain.is_none() {
            return;
        }
        let x = self.soa.get(s as usize);
        let mut runs = Runs::new();
        // A cell is scanned if its nearest point is within the wider of the reaches.
        self.runs(
            x,
            |a| a.begin < a.end && a.gap < reach.max(self.cell_reach[a.begin as usize]).min(self.radius).powi(2),
            &mut runs,
        );
        // The candidate's own reach sits beside its position, in slot order:
        // the filter tests it with the distance.
        let reaching = Some((reach, &self.slot_reach[..]));
        self.scan_runs(x, &runs, s, self.radius_squared, reaching, |t, _| f(self.order[t] as usize));
    }

    fn for_each_within<F: FnMut(usize, Vector<D>, f64)>(&self, x: Vector<D>, mut f: F) {
        self.scan(x, self.radius, u32::MAX, |t, r_ij, r2| f(self.order[t] as usize, r_ij, r2.sqrt()));
    }

    fn fill_lists(&self, lists: &mut NeighbourLists, skip: Option<&[bool]>) {
        let n = self.order.len();
        let Some(domain) = &self.domain else {
            lists.fill_rows(0, |_, _| {});
            return;
        };
        let skipped = |t: usize| skip.is_some_and(|skip| skip[self.order[t] as usize]);
        lists.fill_chunks(n, |first, chunk| {
            let last = (first + CHUNK_ROWS).min(n);
            let mut runs = Runs::new();
            let mut s = first;
            while s < last {
                // The slots of this cell within the chunk share one set of runs.
                let (key, x) = (self.slot_key[s], self.soa.get(s));
                let cell_end = s
                    + (s..last)
                        .take_while(|&t| self.slot_key[t] == key && self.index.same_cell(x, self.soa.get(t)))
                        .count();
                let mut computed = false;
                let mut t = s;
                while t < cell_end {
                    if skipped(t) {
                        chunk.ends.push(chunk.indices.len() as u32);
                        t += 1;
                        continue;
                    }
                    if !computed {
                        self.runs(x, |_| true, &mut runs);
                        computed = true;
                    }
                    let end = t + (t..cell_end).take_while(|&u| !skipped(u)).count();
                    let query = CellQuery {
                        slots: t..end,
                        runs: runs.as_slice(),
                        remap: (!self.identity).then_some(&self.order[..]),
                        radius: self.radius,
                    };
                    filter_cell(self.isa, &self.soa, &query, domain, &mut chunk.indices, &mut chunk.ends);
                    t = end;
                }
                s = cell_end;
            }
        });
        lists.row_of.clear();
        if !self.identity {
            lists.row_of.extend_from_slice(&self.slot);
        }
    }

    fn len(&self) -> usize {
        self.order.len()
    }

    fn spatial_order(&self) -> Vec<usize> {
        if self.index.is_z_order() {
            return self.order.iter().map(|&i| i as usize).collect();
        }
        let Some(domain) = &self.domain else { return Vec::new() };
        let mut positions = vec![Vector::zeros(); self.order.len()];
        for (s, &i) in self.order.iter().enumerate() {
            positions[i as usize] = self.soa.get(s);
        }
        super::morton_order(&positions, domain, self.radius)
    }
}
