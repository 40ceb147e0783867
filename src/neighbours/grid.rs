//! A uniform cell list, the fastest method here.
//!
//! Design:
//! - cells a hair wider than `h` over the box (the particles' bounding box on
//!   open axes), numbered along a z-order (Morton) curve;
//! - particles sorted by cell code with a parallel radix sort, their positions
//!   copied in that order, one array per axis;
//! - a dense table `cell_start[code]` (the code space is at most 2^D times the
//!   number of cells), so a cell's particles are one contiguous slice;
//! - a query merges its ≤ 3^D adjacent cells into maximal contiguous runs of
//!   slots (neighbouring codes, empty cells in between) and tests each run with
//!   the shared exact filter, eight candidates per AVX-512 instruction;
//! - lists are filled cell by cell, in parallel over fixed chunks, so each
//!   cell's runs are computed once for all its particles.
//!
//! Particles stored in the same z-order ([`spatial_order`]) make the search's
//! slots the particles' own indices, and neighbours near in space near in memory.
//!
//! [`spatial_order`]: super::NeighbourSearch::spatial_order

use super::SearchMethod;
use super::cells::CellGrid;
use super::filter::{CellQuery, Isa, Run, SLACK, Soa, filter_cell, filter_run};
use super::lists::{CHUNK_ROWS, NeighbourLists};
use super::sort::RadixSorter;
use crate::domain::Domain;
use crate::math::Vector;
use rayon::prelude::*;

/// The most runs a query can have (one per adjacent cell).
const MAX_RUNS: usize = 27;

/// Uniform cell-list search.
#[derive(Clone, Debug)]
pub struct Grid<const D: usize> {
    isa: Isa,
    geometry: Option<(CellGrid<D>, Domain<D>)>,
    radius: f64,
    radius_squared: f64,
    /// `cell_start[code]..cell_start[code + 1]` are the slots of cell `code`.
    cell_start: Vec<u32>,
    /// Positions in slot order.
    soa: Soa<D>,
    /// Slot → particle index.
    order: Vec<u32>,
    /// Particle index → slot.
    slot: Vec<u32>,
    /// Cell code per slot.
    slot_code: Vec<u32>,
    /// Whether slot `s` is particle `s` for every `s`.
    identity: bool,
    keys: Vec<u32>,
    sorter: RadixSorter,
}

impl<const D: usize> Default for Grid<D> {
    fn default() -> Self {
        Self::with_isa(Isa::detect())
    }
}

/// The runs of one query, on the stack.
struct Runs<const D: usize> {
    runs: [Run<D>; MAX_RUNS],
    len: usize,
}

impl<const D: usize> Runs<D> {
    fn new() -> Self {
        Self { runs: [Run { begin: 0, end: 0, shift: Vector::zeros(), minimum_image: false }; MAX_RUNS], len: 0 }
    }

    fn as_slice(&self) -> &[Run<D>] {
        &self.runs[..self.len]
    }
}

impl<const D: usize> Grid<D> {
    /// A grid whose filter uses `isa`.
    pub(crate) fn with_isa(isa: Isa) -> Self {
        Self {
            isa,
            geometry: None,
            radius: 0.0,
            radius_squared: 0.0,
            cell_start: Vec::new(),
            soa: Soa::default(),
            order: Vec::new(),
            slot: Vec::new(),
            slot_code: Vec::new(),
            identity: true,
            keys: Vec::new(),
            sorter: RadixSorter::default(),
        }
    }

    /// Re-sorts after the particles moved, when the cells are the same as last
    /// time: only the particles that changed cell are moved (sorted among
    /// themselves and merged back), the rest keep their order. The result is the
    /// same as a full sort, by cell code and then particle index. Returns false
    /// (and does nothing) when too many particles moved for this to pay.
    fn resort_incrementally(&mut self, positions: &[Vector<D>], cells: &CellGrid<D>) -> bool {
        let n = positions.len();
        self.keys.clear();
        self.keys.par_extend(self.order.par_iter().map(|&i| cells.code_of(positions[i as usize])));
        let moved = self.keys.par_iter().zip(&self.slot_code).filter(|(a, b)| a != b).count();
        if moved == 0 {
            return true;
        }
        if moved > n / 8 {
            return false;
        }
        let key = |code: u32, i: u32| (code as u64) << 32 | i as u64;
        let mut movers: Vec<u64> = Vec::with_capacity(moved);
        let mut stayers: Vec<u64> = Vec::with_capacity(n - moved);
        for ((&code, &old), &i) in self.keys.iter().zip(&self.slot_code).zip(&self.order) {
            if code == old { stayers.push(key(code, i)) } else { movers.push(key(code, i)) }
        }
        movers.sort_unstable();
        // Merge the two sorted sequences.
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
            self.slot_code[s] = (k >> 32) as u32;
            self.order[s] = k as u32;
        }
        true
    }

    /// The runs of slots adjacent to the cell at `home`, merged where contiguous.
    #[inline]
    fn runs(&self, cells: &CellGrid<D>, home: [usize; D], out: &mut Runs<D>) {
        let mut adjacent = [(0u32, Vector::<D>::zeros(), false); MAX_RUNS];
        // Sort keys: the code above, the entry's index in the low five bits.
        let mut keys = [0u64; MAX_RUNS];
        let mut n = 0;
        cells.for_each_adjacent(home, |code, shift, minimum_image| {
            adjacent[n] = (code, shift, minimum_image);
            keys[n] = (code as u64) << 5 | n as u64;
            n += 1;
        });
        let keys = &mut keys[..n];
        keys.sort_unstable();
        out.len = 0;
        for &key in keys.iter() {
            let (code, shift, minimum_image) = adjacent[(key & 31) as usize];
            let (begin, end) = (self.cell_start[code as usize], self.cell_start[code as usize + 1]);
            if begin == end {
                continue;
            }
            if let Some(last) = out.len.checked_sub(1).map(|l| &mut out.runs[l])
                && last.end == begin
                && last.shift == shift
                && last.minimum_image == minimum_image
            {
                last.end = end;
                continue;
            }
            out.runs[out.len] = Run { begin, end, shift, minimum_image };
            out.len += 1;
        }
    }

    /// Calls `f(slot, r_ij, r²)` for every slot within the radius of `x`, except `skip`.
    #[inline]
    fn scan(&self, x: Vector<D>, skip: u32, mut f: impl FnMut(usize, Vector<D>, f64)) {
        let Some((cells, domain)) = &self.geometry else { return };
        let mut runs = Runs::new();
        self.runs(cells, cells.coords(x), &mut runs);
        const BLOCK: u32 = 64;
        let mut accepted = [0u32; BLOCK as usize + SLACK];
        for run in runs.as_slice() {
            let mut start = run.begin;
            while start < run.end {
                let part = Run { begin: start, end: (start + BLOCK).min(run.end), ..*run };
                // SAFETY: `accepted` holds BLOCK + SLACK ≥ part.len() + SLACK slots.
                let count = unsafe {
                    filter_run(self.isa, x, &self.soa, &part, domain, self.radius_squared, skip, accepted.as_mut_ptr())
                };
                for &s in &accepted[..count] {
                    let r_ij = self.soa.separation(x, s as usize, run, domain);
                    f(s as usize, r_ij, r_ij.norm_squared());
                }
                start = part.end;
            }
        }
    }
}

/// A slice written at disjoint positions by several threads.
#[derive(Clone, Copy)]
struct Shared(*mut u32);
// SAFETY: used only where every position is written by exactly one thread.
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

impl Shared {
    /// The element `i` (taking `self` whole keeps closures capturing the wrapper).
    #[inline(always)]
    fn at(&self, i: usize) -> *mut u32 {
        // SAFETY (of the callers): i is within the slice.
        self.0.wrapping_add(i)
    }
}

impl<const D: usize> SearchMethod<D> for Grid<D> {
    fn rebuild(&mut self, positions: &[Vector<D>], bounds: (Vector<D>, Vector<D>), domain: &Domain<D>, radius: f64) {
        let n = positions.len();
        let cells = CellGrid::new(n, bounds, domain, radius);
        let codes = cells.code_space();
        let same_cells =
            self.order.len() == n && self.geometry.as_ref().is_some_and(|(c, d)| *c == cells && d == domain);
        if !(same_cells && self.resort_incrementally(positions, &cells)) {
            self.keys.clear();
            self.keys.par_extend(positions.par_iter().map(|&x| cells.code_of(x)));
            let sorted = self.sorter.sort(&self.keys, (codes - 1) as u32, &mut self.order);
            self.slot_code.clear();
            self.slot_code.extend_from_slice(sorted);
        }
        // Inverse permutation.
        self.slot.resize(n, 0);
        let slot = Shared(self.slot.as_mut_ptr());
        self.order.par_iter().enumerate().for_each(|(s, &i)| {
            // SAFETY: `order` is a permutation: each i is written once.
            unsafe { *slot.at(i as usize) = s as u32 };
        });
        // cell_start[c] = the first slot whose code is ≥ c; each c written once.
        self.cell_start.resize(codes + 1, 0);
        let start = Shared(self.cell_start.as_mut_ptr());
        let slot_code = &self.slot_code;
        (0..n + 1).into_par_iter().with_min_len(4096).for_each(|s| {
            let from = if s == 0 { 0 } else { slot_code[s - 1] as usize + 1 };
            let to = if s == n { codes } else { slot_code[s] as usize };
            for c in from..=to {
                // SAFETY: the ranges from..=to partition 0..=codes over s.
                unsafe { *start.at(c) = s as u32 };
            }
        });
        self.soa.gather(positions, &self.order, cells.origin(), cells.extent(), radius);
        self.identity = self.order.par_iter().enumerate().all(|(s, &i)| s == i as usize);
        self.geometry = Some((cells, *domain));
        self.radius = radius;
        self.radius_squared = radius * radius;
    }

    fn for_each_neighbour<F: FnMut(usize, Vector<D>, f64)>(&self, i: usize, mut f: F) {
        let s = self.slot[i];
        self.scan(self.soa.get(s as usize), s, |t, r_ij, r2| f(self.order[t] as usize, r_ij, r2.sqrt()));
    }

    fn for_each_within<F: FnMut(usize, Vector<D>, f64)>(&self, x: Vector<D>, mut f: F) {
        self.scan(x, u32::MAX, |t, r_ij, r2| f(self.order[t] as usize, r_ij, r2.sqrt()));
    }

    fn fill_lists(&self, lists: &mut NeighbourLists) {
        let n = self.order.len();
        let Some((cells, domain)) = &self.geometry else {
            lists.fill_rows(0, |_, _| {});
            return;
        };
        lists.fill_chunks(n, |first, chunk| {
            let last = (first + CHUNK_ROWS).min(n);
            let mut runs = Runs::new();
            let mut s = first;
            while s < last {
                // The slots of this cell within the chunk share one set of runs.
                let code = self.slot_code[s];
                let cell_end = (self.cell_start[code as usize + 1] as usize).min(last);
                let x0 = self.soa.get(s);
                self.runs(cells, cells.coords(x0), &mut runs);
                let query = CellQuery {
                    slots: s..cell_end,
                    runs: runs.as_slice(),
                    remap: (!self.identity).then_some(&self.order[..]),
                    radius: self.radius,
                };
                filter_cell(self.isa, &self.soa, &query, domain, &mut chunk.indices, &mut chunk.ends);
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
        self.order.iter().map(|&i| i as usize).collect()
    }
}
