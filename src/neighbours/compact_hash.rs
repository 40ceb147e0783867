//! `compact-hash`: compact hashing (Ihmsen, Akinci, Becker & Teschner 2011,
//! "A parallel SPH implementation on multi-core CPUs").
//!
//! Particles are sorted along the z-order (Morton) curve of their cells; the
//! *used* cells form a compact list (code, first slot), and a small open-
//! addressing hash table (twice the used cells, a power of two) maps a cell's
//! code to its entry. Memory is proportional to the used cells, not to the
//! box. Between steps only the particles that changed cell are moved (the
//! incremental re-sort of [`CellSearch`], which the paper introduced).

use super::cell_search::{Adjacent, CellIndex, CellSearch};
use super::cells::CellGrid;
use crate::domain::Domain;
use crate::math::Vector;

/// Compact-hashing search.
pub(crate) type CompactHash<const D: usize> = CellSearch<D, HashIndex<D>>;

const EMPTY: u32 = u32::MAX;

/// Used cells in z-order, found through a hash table.
#[derive(Clone, Debug, Default)]
pub(crate) struct HashIndex<const D: usize> {
    cells: Option<CellGrid<D>>,
    /// The used cells in code order: (code, first slot), then a sentinel (·, n).
    used: Vec<(u32, u32)>,
    /// Open addressing with linear probing: an index into `used`, or `EMPTY`.
    table: Vec<u32>,
}

impl<const D: usize> HashIndex<D> {
    #[inline(always)]
    fn bucket(&self, code: u32) -> usize {
        // Fibonacci hashing of the code into the power-of-two table.
        let bits = self.table.len().trailing_zeros();
        if bits == 0 { 0 } else { ((code as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - bits)) as usize }
    }

    /// The slots of the cell with `code`, if it is used.
    #[inline]
    fn lookup(&self, code: u32) -> Option<(u32, u32)> {
        let mask = self.table.len() - 1;
        let mut b = self.bucket(code);
        loop {
            let entry = self.table[b];
            if entry == EMPTY {
                return None;
            }
            let (c, begin) = self.used[entry as usize];
            if c == code {
                return Some((begin, self.used[entry as usize + 1].1));
            }
            b = (b + 1) & mask;
        }
    }
}

impl<const D: usize> CellIndex<D> for HashIndex<D> {
    fn prepare(&mut self, n: usize, bounds: (Vector<D>, Vector<D>), domain: &Domain<D>, radius: f64) -> bool {
        let cells = CellGrid::sparse(n, bounds, domain, radius);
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
        self.used.clear();
        for (s, &code) in sorted.iter().enumerate() {
            if s == 0 || sorted[s - 1] != code {
                self.used.push((code, s as u32));
            }
        }
        let cells = self.used.len();
        self.used.push((EMPTY, sorted.len() as u32));
        self.table.clear();
        self.table.resize((2 * cells).next_power_of_two().max(2), EMPTY);
        let mask = self.table.len() - 1;
        for (entry, &(code, _)) in self.used[..cells].iter().enumerate() {
            let mut b = self.bucket(code);
            while self.table[b] != EMPTY {
                b = (b + 1) & mask;
            }
            self.table[b] = entry as u32;
        }
    }

    #[inline]
    fn for_each_adjacent(&self, x: Vector<D>, mut f: impl FnMut(Adjacent<D>)) {
        let Some(cells) = &self.cells else { return };
        cells.for_each_adjacent(x, |code, shift, minimum_image, gap| {
            if let Some((begin, end)) = self.lookup(code) {
                f(Adjacent { key: code, begin, end, shift, minimum_image, gap });
            }
        });
    }

    fn region(&self) -> (Vector<D>, Vector<D>) {
        self.cells.as_ref().map_or((Vector::zeros(), Vector::zeros()), |c| (c.origin(), c.extent()))
    }
}
