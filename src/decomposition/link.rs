//! One rank's link to the others during a run: the key grid, the partition,
//! the halo, and the ghosts it attaches to a particle set after the set's
//! owned particles. Any particle set that lists its arrays ([`PerParticle`])
//! and can say how many ghosts it holds ([`Ghosted`]) runs over it: the
//! liquid simulation and the gas alike.

use super::{Halo, KeyGrid, Partition, balance, cell_costs, imbalance, migrate};
use crate::comm::wire::{decode, encode};
use crate::comm::{Communicator, RankFailure};
use crate::fields::{self, FieldMut, PerParticle};
use crate::math::Vector;
use crate::neighbours::Whole;

/// A particle set that holds ghosts after its owned particles.
pub(crate) trait Ghosted<const D: usize>: PerParticle<D> {
    /// Records how many ghosts follow the owned particles.
    fn set_ghosts(&mut self, ghosts: usize);
    /// The number of ghosts after the owned particles.
    fn ghosts(&self) -> usize;
    /// Records the whole set across ranks, which sizes the search's cells.
    fn set_whole(&mut self, whole: Option<Whole<D>>);
}

/// One rank's link to the others: the decomposition and the halo.
pub(crate) struct Link<'c, C: Communicator, const D: usize> {
    /// The ranks.
    pub comm: &'c C,
    /// The global cells, numbered along the z-order curve.
    pub grid: KeyGrid<D>,
    /// Which rank owns which keys.
    pub partition: Partition,
    /// Whom this rank sends ghosts to, and receives them from.
    pub halo: Halo,
    /// The interaction reach the halo covers (m).
    pub reach: f64,
    /// Owned particles while ghosts are attached.
    pub owned: usize,
    /// How many of the attached ghosts came from each rank of the halo's
    /// `receive_from`, in that order.
    pub ghosts_from: Vec<usize>,
    /// The imbalance the last rebalance reached, by its own costs.
    pub reached: f64,
}

impl<'c, C: Communicator, const D: usize> Link<'c, C, D> {
    /// The link of this rank for the whole set `set` (the same on every rank,
    /// with each particle's `costs`), and keeps only this rank's particles of
    /// it: every rank has the same cells, hence the same splitters.
    pub fn split(comm: &'c C, grid: KeyGrid<D>, reach: f64, set: &mut impl PerParticle<D>, costs: &[u64]) -> Self {
        let partition = if comm.size() == 1 {
            Partition::all_on_first(1)
        } else {
            let keys: Vec<u64> = set.positions().iter().map(|&x| grid.key_of(x)).collect();
            let partition = Partition::balanced(&cell_costs(&keys, costs), comm.size());
            let mine: Vec<usize> = (0..set.len()).filter(|&i| partition.owner(keys[i]) == comm.rank()).collect();
            fields::select(set, &mine);
            partition
        };
        let halo = Halo { send: Vec::new(), receive_from: Vec::new() };
        Self { comm, grid, partition, halo, reach, owned: 0, ghosts_from: Vec::new(), reached: 1.0 }
    }

    /// Appends ghosts after the owned particles; first sends every particle
    /// to the owner of its cell and rebuilds the halo if `migrate_first` (else
    /// the ghosts of the last halo come back, in the same order, with their
    /// owners' current state).
    pub fn attach(&mut self, set: &mut impl Ghosted<D>, migrate_first: bool) {
        if migrate_first {
            migrate(self.comm, &self.grid, &self.partition, set);
            self.rebuild_halo(set);
            set.set_whole(Some(whole(self.comm, set.positions())));
        }
        self.owned = set.len();
        self.ghosts_from.clear();
        for message in self.halo.receive(self.comm, set) {
            let count = fields::unpack(set, &message);
            self.ghosts_from.push(count);
        }
        set.set_ghosts(self.ghosts_from.iter().sum());
    }

    /// The halo of the owned particles of `set` (no ghosts attached) for the
    /// current reach (collective).
    pub fn rebuild_halo(&mut self, set: &impl PerParticle<D>) {
        self.halo = Halo::new(self.comm, &self.grid, &self.partition, set, self.reach);
    }

    /// Copies the owners' current state into the ghosts.
    pub fn share(&mut self, set: &mut impl Ghosted<D>) {
        let mut at = self.owned;
        for message in self.halo.receive(self.comm, set) {
            at += fields::unpack_at(set, at, &message);
        }
    }

    /// Copies the owners' values of one array into its ghost entries (after
    /// the owned ones, in the order of the last attach).
    pub fn share_field(&mut self, mut field: FieldMut<'_, D>) {
        let messages = {
            let view = field.as_field();
            self.halo.receive_with(self.comm, |indices| fields::pack_field(&view, indices))
        };
        let mut at = self.owned;
        for message in messages {
            at += fields::unpack_field_at(field.reborrow(), at, &message);
        }
    }

    /// The reverse of [`share_field`](Self::share_field): each ghost's value
    /// of `values` (owned entries, then the ghosts') goes back to its owner,
    /// which keeps the smaller of its own and every returned one (collective).
    pub fn return_min(&self, values: &mut [f64]) {
        let mut at = self.owned;
        let mut send = Vec::with_capacity(self.ghosts_from.len());
        for (&rank, &count) in self.halo.receive_from.iter().zip(&self.ghosts_from) {
            send.push((rank, encode(&values[at..at + count])));
            at += count;
        }
        let sources: Vec<usize> = self.halo.send.iter().map(|(rank, _)| *rank).collect();
        let received = self.comm.exchange(send, &sources);
        for ((_, indices), message) in self.halo.send.iter().zip(received) {
            let returned: Vec<f64> = decode(&message);
            for (&i, value) in indices.iter().zip(returned) {
                values[i] = values[i].min(value);
            }
        }
    }

    /// Drops the ghosts.
    pub fn detach(&mut self, set: &mut impl Ghosted<D>) {
        if set.ghosts() > 0 {
            let owned: Vec<usize> = (0..self.owned).collect();
            fields::select(set, &owned);
            set.set_ghosts(0);
        }
    }

    /// Whether this rank owns the point `x` (its cell's key is in its range).
    pub fn owns(&self, x: Vector<D>) -> bool {
        self.partition.owner(self.grid.key_of(x)) == self.comm.rank()
    }

    /// Every rank reports whether its part failed, and how; all get the
    /// lowest failing rank's message, or `Ok`.
    pub fn agreement(&self, local: Option<String>) -> Result<(), RankFailure> {
        self.comm.all_ok(local.map_or(Ok(()), Err))
    }

    /// The whole set on the first rank, its particles in id order, with each
    /// rank's `extra` bytes by rank (collective; `None` on the other ranks).
    /// On one rank, `set` itself.
    pub fn gather<S: Ghosted<D> + Clone>(&self, set: &S, extra: Vec<u8>) -> Option<(S, Vec<Vec<u8>>)> {
        let comm = self.comm;
        let (mut whole, extras) = if comm.size() == 1 {
            (set.clone(), vec![extra])
        } else {
            let everyone: Vec<usize> = (0..set.len()).collect();
            let mut message = encode(&[extra.len() as u64]);
            message.extend(extra);
            message.extend(fields::pack(set, &everyone));
            let mut send = vec![Vec::new(); comm.size()];
            send[0] = message;
            let received = comm.all_to_all(send);
            if comm.rank() != 0 {
                return None;
            }
            let mut whole = set.clone();
            fields::select(&mut whole, &[]);
            let mut extras = Vec::with_capacity(received.len());
            for message in &received {
                let length = decode::<u64>(&message[..8])[0] as usize;
                extras.push(message[8..8 + length].to_vec());
                fields::unpack(&mut whole, &message[8 + length..]);
            }
            (whole, extras)
        };
        let ids = whole.ids();
        let mut order: Vec<usize> = (0..whole.len()).collect();
        order.sort_unstable_by_key(|&i| ids[i]);
        fields::select(&mut whole, &order);
        whole.set_ghosts(0);
        whole.set_whole(None);
        Some((whole, extras))
    }

    /// The largest rank cost over the mean, with this rank's particles costing
    /// `costs` (collective).
    pub fn imbalance(&self, costs: &[u64]) -> f64 {
        let mut totals = vec![0u64; self.comm.size()];
        totals[self.comm.rank()] = costs.iter().sum();
        self.comm.all_reduce_sum_u64(&mut totals);
        imbalance(&totals)
    }

    /// Rebalances the key ranges by the owned particles' `costs` (collective);
    /// particles move to their new owners at the next migration.
    pub fn rebalance(&mut self, positions: &[Vector<D>], costs: &[u64]) {
        let keys: Vec<u64> = positions.iter().map(|&x| self.grid.key_of(x)).collect();
        let (partition, rank_costs) = balance(self.comm, &cell_costs(&keys, costs));
        self.partition = partition;
        self.reached = imbalance(&rank_costs);
    }

    /// Rebalances when the cost imbalance exceeds `threshold` (collective),
    /// unless the last rebalance could do no better than the imbalance now;
    /// returns the imbalance it found, and whether it rebalanced.
    pub fn keep_balanced(&mut self, positions: &[Vector<D>], costs: &[u64], threshold: f64) -> (f64, bool) {
        if self.comm.size() == 1 {
            return (1.0, false);
        }
        let now = self.imbalance(costs);
        if now <= threshold || now <= self.reached * threshold {
            return (now, false);
        }
        self.rebalance(positions, costs);
        (now, true)
    }
}

/// The bounding box and count of every rank's positions together (collective).
pub(crate) fn whole<const D: usize>(comm: &impl Communicator, positions: &[Vector<D>]) -> Whole<D> {
    let mut extremes: Vec<f64> = vec![f64::NEG_INFINITY; 2 * D];
    for x in positions {
        for k in 0..D {
            extremes[k] = extremes[k].max(-x[k]);
            extremes[D + k] = extremes[D + k].max(x[k]);
        }
    }
    comm.all_reduce_max_f64(&mut extremes);
    let mut count = [positions.len() as u64];
    comm.all_reduce_sum_u64(&mut count);
    Whole {
        bounds: (Vector::from_fn(|k| -extremes[k]), Vector::from_fn(|k| extremes[D + k])),
        count: count[0] as usize,
    }
}
