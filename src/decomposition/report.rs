//! The decomposition of a whole particle set for P ranks, in one process: what
//! each rank would own, receive and send (`sph decompose`).

use super::{Halo, KeyGrid, Partition, cell_costs, imbalance};
use crate::domain::Domain;
use crate::math::Vector;
use crate::neighbours::{Method, NeighbourSearch, SearchError};
use rayon::prelude::*;
use serde::Serialize;

/// One rank of a dry-run decomposition.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RankReport {
    /// The rank.
    pub rank: usize,
    /// Particles it owns.
    pub owned: usize,
    /// Ghosts it receives each step.
    pub ghosts: usize,
    /// Its cost (Σ over owned particles of 1 + neighbours).
    pub cost: u64,
    /// Ranks it exchanges ghosts with (sends to or receives from).
    pub neighbour_ranks: usize,
    /// Ghost bytes it sends each step.
    pub bytes_per_step: u64,
}

/// A dry-run decomposition.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// The ranks.
    pub ranks: usize,
    /// Particles in all.
    pub particles: usize,
    /// The largest rank cost over the mean.
    pub imbalance: f64,
    /// Ghosts over particles, summed over the ranks.
    pub ghost_fraction: f64,
    /// Ghost bytes sent per step by all ranks together.
    pub bytes_per_step: u64,
    /// The most neighbour ranks of any rank.
    pub max_neighbour_ranks: usize,
    /// The cells of the key grid per axis.
    pub cells: Vec<u64>,
    /// Cell layers a halo spans.
    pub layers: u64,
    /// Each rank.
    pub per_rank: Vec<RankReport>,
}

impl Report {
    /// The decomposition of particles at `positions` with per-particle `costs`
    /// for `ranks` ranks on `grid`, with ghosts for interactions within
    /// `reach`, each ghost carrying `ghost_bytes` per step.
    pub fn new<const D: usize>(
        grid: &KeyGrid<D>,
        positions: &[Vector<D>],
        costs: &[u64],
        reach: f64,
        ranks: usize,
        ghost_bytes: u64,
    ) -> Self {
        let keys: Vec<u64> = positions.par_iter().map(|&x| grid.key_of(x)).collect();
        let partition = Partition::balanced(&cell_costs(&keys, costs), ranks);
        let mut order: Vec<usize> = (0..positions.len()).collect();
        order.sort_unstable_by_key(|&i| keys[i]);
        let sorted: Vec<Vector<D>> = order.iter().map(|&i| positions[i]).collect();
        // Owned particles are contiguous in key order.
        let bounds: Vec<usize> = (0..=ranks)
            .map(|r| if r == ranks { order.len() } else { order.partition_point(|&i| keys[i] < partition.starts()[r]) })
            .collect();
        let sends: Vec<Vec<(usize, Vec<usize>)>> = (0..ranks)
            .into_par_iter()
            .map(|r| Halo::destinations(grid, &partition, &sorted[bounds[r]..bounds[r + 1]], reach, r))
            .collect();
        let rank_costs: Vec<u64> =
            (0..ranks).map(|r| order[bounds[r]..bounds[r + 1]].iter().map(|&i| costs[i]).sum()).collect();
        let mut ghosts = vec![0usize; ranks];
        let mut partners = vec![std::collections::BTreeSet::new(); ranks];
        for (r, send) in sends.iter().enumerate() {
            for (d, indices) in send {
                ghosts[*d] += indices.len();
                partners[r].insert(*d);
                partners[*d].insert(r);
            }
        }
        let per_rank: Vec<RankReport> = (0..ranks)
            .map(|r| RankReport {
                rank: r,
                owned: bounds[r + 1] - bounds[r],
                ghosts: ghosts[r],
                cost: rank_costs[r],
                neighbour_ranks: partners[r].len(),
                bytes_per_step: sends[r].iter().map(|(_, v)| v.len() as u64).sum::<u64>() * ghost_bytes,
            })
            .collect();
        let total_ghosts: usize = ghosts.iter().sum();
        Self {
            ranks,
            particles: positions.len(),
            imbalance: imbalance(&rank_costs),
            ghost_fraction: if positions.is_empty() { 0.0 } else { total_ghosts as f64 / positions.len() as f64 },
            bytes_per_step: per_rank.iter().map(|r| r.bytes_per_step).sum(),
            max_neighbour_ranks: per_rank.iter().map(|r| r.neighbour_ranks).max().unwrap_or(0),
            cells: grid.dims().to_vec(),
            layers: grid.layers(reach),
            per_rank,
        }
    }
}

/// The cost of each particle: one plus its neighbours `j` with
/// `|x_i − x_j| < max(H_i, H_j)` (the symmetric reach of adaptive lists; all
/// equal for the liquid solvers), counting only pairs with an `active` side
/// (a wall particle costs its fluid neighbours, not its fellow walls).
pub fn particle_costs<const D: usize>(
    domain: &Domain<D>,
    positions: &[Vector<D>],
    reach: &[f64],
    active: &[bool],
) -> Result<Vec<u64>, SearchError> {
    let largest = reach.iter().copied().fold(0.0, f64::max);
    let mut search = NeighbourSearch::new(Method::FASTEST, *domain, largest)?;
    search.update(positions)?;
    Ok((0..positions.len())
        .into_par_iter()
        .map(|i| {
            let mut n = 1;
            search.for_each_neighbour(i, |j, _, r| {
                if r < reach[i].max(reach[j]) && (active[i] || active[j]) {
                    n += 1;
                }
            });
            n
        })
        .collect())
}
