//! `grid`: a uniform cell list, the fastest method here.
//!
//! Cells a hair wider than `h` cover the box (the particles' bounding box on
//! open axes) and are numbered along a z-order (Morton) curve. A dense table
//! `cell_start[code]` (the code space is at most 2^D times the number of cells)
//! makes a cell's particles one contiguous slice, found with one load; the 3^D
//! adjacent cells of a query merge into about a dozen contiguous runs.
//!
//! The rest is shared with the other cell methods ([`CellSearch`]): radix sort
//! and incremental re-sort, the candidates of a cell gathered once for all its
//! particles, and the exact filter, sixteen single-precision candidates per
//! AVX-512 instruction with an exact double-precision decision near the radius.
//!
//! Why this design: sorting by cell makes candidates contiguous and vectorisable;
//! the z-order keeps the adjacent cells near in memory; a dense table is the
//! cheapest lookup there is, and its memory is bounded by the particle count.

use super::cell_search::{Adjacent, CellIndex, CellSearch};
use super::cells::CellGrid;
use super::sort::Shared;
use crate::domain::Domain;
use crate::math::Vector;
use rayon::prelude::*;

/// Uniform cell-list search.
pub(crate) type Grid<const D: usize> = CellSearch<D, DenseIndex<D>>;

/// Cells in z-order with a dense start table.
#[derive(Clone, Debug, Default)]
pub(crate) struct DenseIndex<const D: usize> {
    cells: Option<CellGrid<D>>,
    /// `cell_start[code]..cell_start[code + 1]` are the slots of cell `code`.
    cell_start: Vec<u32>,
}

impl<const D: usize> CellIndex<D> for DenseIndex<D> {
    fn prepare(&mut self, n: usize, bounds: (Vector<D>, Vector<D>), domain: &Domain<D>, radius: f64) -> bool {
        let cells = CellGrid::new(n, bounds, domain, radius);
        let same = self.cells.as_ref() == Some(&cells);
        self.cells = Some(cells);
        same
    }

    #[inline(always)]
    fn key(&self, x: Vector<D>) -> u32 {
        self.cells.as_ref().map_or(0, |c| c.code_of(x))
    }

    fn max_key(&self) -> u32 {
        self.cells.as_ref().map_or(0, |c| (c.code_space() - 1) as u32)
    }

    fn index(&mut self, sorted: &[u32]) {
        let codes = self.cells.as_ref().map_or(1, |c| c.code_space());
        let n = sorted.len();
        // cell_start[c] = the first slot whose code is ≥ c; each c written once.
        self.cell_start.resize(codes + 1, 0);
        let start = Shared(self.cell_start.as_mut_ptr());
        (0..n + 1).into_par_iter().with_min_len(4096).for_each(|s| {
            let from = if s == 0 { 0 } else { sorted[s - 1] as usize + 1 };
            let to = if s == n { codes } else { sorted[s] as usize };
            for c in from..=to {
                // SAFETY: the ranges from..=to partition 0..=codes over s.
                unsafe { *start.at(c) = s as u32 };
            }
        });
    }

    #[inline]
    fn for_each_adjacent(&self, x: Vector<D>, mut f: impl FnMut(Adjacent<D>)) {
        let Some(cells) = &self.cells else { return };
        cells.for_each_adjacent(x, |code, shift, minimum_image, gap| {
            let (begin, end) = (self.cell_start[code as usize], self.cell_start[code as usize + 1]);
            f(Adjacent { key: code, begin, end, shift, minimum_image, gap });
        });
    }

    fn region(&self) -> (Vector<D>, Vector<D>) {
        self.cells.as_ref().map_or((Vector::zeros(), Vector::zeros()), |c| (c.origin(), c.extent()))
    }
}
