//! Domain decomposition: which rank owns which particles, and which copies of
//! other ranks' particles (ghosts) each rank needs.
//!
//! - **Cells and keys** ([`KeyGrid`]): a global grid over the box with cells at
//!   least the interaction reach wide, numbered along the z-order curve. It
//!   depends on the box and the reach only, not on the number of ranks.
//! - **Ownership** ([`Partition`]): each rank owns a range of keys. The ranges
//!   are chosen by cost (each particle weighs one plus its neighbour count)
//!   with integer arithmetic only, from the same table of cell costs on every
//!   rank ([`balance`]), so every rank computes the same splitters.
//! - **Migration** ([`migrate`]): particles go to the owner of their cell; a
//!   rank keeps its particles sorted by (key, id), so its order is a function of
//!   the state, not of the history.
//! - **Ghosts** ([`Halo`]): each rank receives, whole, every cell of another rank
//!   within the reach of its own cells. A particle is then computed by its owner
//!   with all its neighbours present, their positions the owner's own (periodic
//!   faces separate by the minimum image, as in the serial code, never by
//!   shifted copies), so its result does not depend on the decomposition.
//! - **Dry runs** ([`Report`]): the decomposition of a whole particle set for
//!   P ranks in one process, with the owned and ghost counts, bytes per step
//!   and neighbour ranks of each rank (`sph decompose`).

mod halo;
mod keys;
pub(crate) mod link;
mod report;

pub use halo::{Halo, migrate};
pub use keys::KeyGrid;
pub use report::{RankReport, Report, particle_costs};

use crate::comm::Communicator;
use crate::comm::wire::{decode, encode};
use thiserror::Error;

/// A decomposition that cannot be made, with the offending value.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DecompositionError {
    /// The cell width is zero, negative or not finite.
    #[error("the cell width of a decomposition must be finite and > 0, got {0}")]
    CellWidth(f64),
    /// No ranks, or more than the dry run handles.
    #[error("ranks must be in 1..={max}, got {ranks}")]
    Ranks {
        /// The number given.
        ranks: usize,
        /// The most allowed.
        max: usize,
    },
}

/// The most ranks a dry run decomposes for.
pub const MAX_DRY_RUN_RANKS: usize = 1024;

/// Ownership by key ranges: rank `r` owns the keys `starts[r]..starts[r + 1]`
/// (the last rank up to `u64::MAX`). A rank may own an empty range.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Partition {
    starts: Vec<u64>,
}

impl Partition {
    /// Every key on rank 0 of `ranks`, the others empty: the ownership before
    /// the first balance.
    pub fn all_on_first(ranks: usize) -> Self {
        let mut starts = vec![u64::MAX; ranks];
        starts[0] = 0;
        Self { starts }
    }

    /// The number of ranks.
    pub fn ranks(&self) -> usize {
        self.starts.len()
    }

    /// The first key of each rank.
    pub fn starts(&self) -> &[u64] {
        &self.starts
    }

    /// The rank that owns `key`.
    #[inline]
    pub fn owner(&self, key: u64) -> usize {
        self.starts.partition_point(|&s| s <= key) - 1
    }

    /// Key ranges with costs as equal as whole cells allow: `cells` are
    /// `(key, cost)` in increasing key order, each key once. Rank `r` starts at
    /// the cell boundary nearest to the cumulative cost `r·total/ranks` (ties
    /// to the earlier boundary), in exact integer arithmetic.
    pub fn balanced(cells: &[(u64, u64)], ranks: usize) -> Self {
        assert!(ranks > 0, "at least one rank");
        let total: u128 = cells.iter().map(|&(_, c)| c as u128).sum();
        let mut starts = vec![0u64; ranks];
        // prefix[i]: the cost of cells[..i].
        let mut prefix = Vec::with_capacity(cells.len() + 1);
        prefix.push(0u128);
        for &(_, c) in cells {
            prefix.push(prefix.last().copied().unwrap_or(0) + c as u128);
        }
        let mut boundary = 0usize;
        for (r, start) in starts.iter_mut().enumerate().skip(1) {
            // The boundary b (rank r starts at cells[b]) with prefix[b]·ranks
            // nearest to r·total, no earlier than the previous rank's.
            let target = r as u128 * total;
            let scaled = |b: usize| prefix[b] * ranks as u128;
            let mut b = boundary + prefix[boundary..].partition_point(|&p| p * (ranks as u128) < target);
            b = b.min(cells.len());
            if b > boundary && target - scaled(b - 1) <= scaled(b).saturating_sub(target) {
                b -= 1;
            }
            boundary = b;
            *start = if b < cells.len() { cells[b].0 } else { u64::MAX };
        }
        Self { starts }
    }

    /// The cost of each rank, from the same cell table.
    pub fn costs(&self, cells: &[(u64, u64)]) -> Vec<u64> {
        let mut costs = vec![0u64; self.ranks()];
        for &(key, cost) in cells {
            costs[self.owner(key)] += cost;
        }
        costs
    }
}

/// The largest rank cost over the mean (1 for a perfect balance).
pub fn imbalance(costs: &[u64]) -> f64 {
    let total: u128 = costs.iter().map(|&c| c as u128).sum();
    let max = costs.iter().copied().max().unwrap_or(0);
    if total == 0 { 1.0 } else { max as f64 * costs.len() as f64 / total as f64 }
}

/// The cost of each cell from per-particle keys and costs: `(key, cost)` in
/// increasing key order, each occupied key once.
pub fn cell_costs(keys: &[u64], costs: &[u64]) -> Vec<(u64, u64)> {
    let mut pairs: Vec<(u64, u64)> = keys.iter().copied().zip(costs.iter().copied()).collect();
    pairs.sort_unstable_by_key(|&(k, _)| k);
    merge_cells(pairs)
}

/// Sums the costs of equal keys in a key-sorted list.
fn merge_cells(sorted: Vec<(u64, u64)>) -> Vec<(u64, u64)> {
    let mut cells: Vec<(u64, u64)> = Vec::with_capacity(sorted.len());
    for (key, cost) in sorted {
        match cells.last_mut() {
            Some(last) if last.0 == key => last.1 += cost,
            _ => cells.push((key, cost)),
        }
    }
    cells
}

/// The partition balanced over every rank's cells: each rank passes the
/// costs of its own particles' cells (as [`cell_costs`] gives them); all
/// ranks gather the same table and compute the same splitters from it.
pub fn balance(comm: &impl Communicator, local_cells: &[(u64, u64)]) -> (Partition, Vec<u64>) {
    let flat: Vec<u64> = local_cells.iter().flat_map(|&(k, c)| [k, c]).collect();
    let all = comm.all_gather(encode(&flat));
    let mut pairs: Vec<(u64, u64)> = all
        .iter()
        .flat_map(|m| {
            let v = decode::<u64>(m);
            v.chunks_exact(2).map(|p| (p[0], p[1])).collect::<Vec<_>>()
        })
        .collect();
    pairs.sort_unstable_by_key(|&(k, _)| k);
    let cells = merge_cells(pairs);
    let partition = Partition::balanced(&cells, comm.size());
    let costs = partition.costs(&cells);
    (partition, costs)
}

#[cfg(test)]
mod tests;
