//! Moving particles to their owners, and the ghosts each rank receives.

use super::{KeyGrid, Partition};
use crate::comm::Communicator;
use crate::fields::{PerParticle, pack, select, unpack};
use rayon::prelude::*;

/// Sends every particle of `set` to the owner of its cell and appends the
/// particles others send here; afterwards the set is sorted by (key, id).
/// Returns how many particles left this rank.
pub fn migrate<const D: usize>(
    comm: &impl Communicator,
    grid: &KeyGrid<D>,
    partition: &Partition,
    set: &mut impl PerParticle<D>,
) -> usize {
    let me = comm.rank();
    let keys: Vec<u64> = set.positions().par_iter().with_min_len(4096).map(|&x| grid.key_of(x)).collect();
    let mut leaving = vec![Vec::new(); comm.size()];
    let mut staying = Vec::with_capacity(set.len());
    for (i, &key) in keys.iter().enumerate() {
        let owner = partition.owner(key);
        if owner == me {
            staying.push(i);
        } else {
            leaving[owner].push(i);
        }
    }
    let left = set.len() - staying.len();
    let messages: Vec<Vec<u8>> =
        leaving.iter().map(|indices| if indices.is_empty() { Vec::new() } else { pack(set, indices) }).collect();
    let received = comm.all_to_all(messages);
    if left > 0 {
        select(set, &staying);
    }
    for message in &received {
        unpack(set, message);
    }
    sort_by_key_and_id(grid, set);
    left
}

/// Sorts a set by (cell key, id).
fn sort_by_key_and_id<const D: usize>(grid: &KeyGrid<D>, set: &mut impl PerParticle<D>) {
    let (positions, ids) = (set.positions(), set.ids());
    let mut order: Vec<(u64, u64, usize)> =
        (0..set.len()).into_par_iter().with_min_len(4096).map(|i| (grid.key_of(positions[i]), ids[i], i)).collect();
    if order.par_windows(2).all(|w| (w[0].0, w[0].1) <= (w[1].0, w[1].1)) {
        return;
    }
    order.par_sort_unstable();
    let order: Vec<usize> = order.into_iter().map(|(_, _, i)| i).collect();
    select(set, &order);
}

/// Which particles a rank sends to which ranks as ghosts, and from which it
/// receives: every particle in a cell within `layers` cells of a cell another
/// rank owns goes to that rank.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Halo {
    /// `(rank, indices of the particles it gets)`, by rank.
    pub send: Vec<(usize, Vec<usize>)>,
    /// The ranks this one receives ghosts from, in increasing order.
    pub receive_from: Vec<usize>,
}

impl Halo {
    /// The halo of this rank's `set` (owned particles, sorted by key as
    /// [`migrate`] leaves them) for interactions within `reach`. Collective:
    /// the ranks tell each other whom they send to.
    pub fn new<const D: usize>(
        comm: &impl Communicator,
        grid: &KeyGrid<D>,
        partition: &Partition,
        set: &impl PerParticle<D>,
        reach: f64,
    ) -> Self {
        let send = Self::destinations(grid, partition, set.positions(), reach, comm.rank());
        let flags: Vec<Vec<u8>> =
            (0..comm.size()).map(|r| if send.iter().any(|(s, _)| *s == r) { vec![1] } else { Vec::new() }).collect();
        let receive_from =
            comm.all_to_all(flags).iter().enumerate().filter(|(_, m)| !m.is_empty()).map(|(r, _)| r).collect();
        Self { send, receive_from }
    }

    /// For the particles at `positions` owned by rank `me`: the ranks other
    /// than `me` that own a cell within `layers` of each particle's cell, with
    /// the particles each gets (in the order of `positions`).
    pub fn destinations<const D: usize>(
        grid: &KeyGrid<D>,
        partition: &Partition,
        positions: &[crate::math::Vector<D>],
        reach: f64,
        me: usize,
    ) -> Vec<(usize, Vec<usize>)> {
        let layers = grid.layers(reach);
        let mut by_rank: Vec<Vec<usize>> = vec![Vec::new(); partition.ranks()];
        let (mut adjacent, mut ranks) = (Vec::new(), Vec::new());
        let mut last_cell = None;
        for (i, &x) in positions.iter().enumerate() {
            let coords = grid.coords(x);
            if last_cell != Some(coords) {
                grid.adjacent_keys(coords, layers, &mut adjacent);
                ranks.clear();
                ranks.extend(adjacent.iter().map(|&k| partition.owner(k)).filter(|&r| r != me));
                ranks.sort_unstable();
                ranks.dedup();
                last_cell = Some(coords);
            }
            for &r in &ranks {
                by_rank[r].push(i);
            }
        }
        by_rank.into_iter().enumerate().filter(|(_, v)| !v.is_empty()).collect()
    }

    /// Sends this rank's particles to the ranks that hold them as ghosts and
    /// returns the messages of the particles it holds as ghosts, by source
    /// rank (for [`unpack`](crate::fields::unpack), or
    /// [`unpack_at`](crate::fields::unpack_at) to refresh ghosts in place).
    pub fn receive<const D: usize>(&self, comm: &impl Communicator, set: &impl PerParticle<D>) -> Vec<Vec<u8>> {
        self.receive_with(comm, |indices| pack(set, indices))
    }

    /// [`receive`](Self::receive) with each message made by `pack` from the
    /// indices a rank gets (e.g. one array's values, to refresh it in the ghosts).
    pub fn receive_with(&self, comm: &impl Communicator, pack: impl Fn(&[usize]) -> Vec<u8>) -> Vec<Vec<u8>> {
        let send = self.send.iter().map(|(r, indices)| (*r, pack(indices))).collect();
        comm.exchange(send, &self.receive_from)
    }
}
