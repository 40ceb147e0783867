//! Communication between ranks: the one interface a distributed run talks
//! through, whatever carries the messages.
//!
//! A rank is one process of a distributed run (or one thread of an in-process
//! one); it owns a part of the particles and exchanges the rest with the other
//! ranks through a [`Communicator`]:
//!
//! - [`Serial`]: one rank, the default build; every collective is the identity.
//! - [`Threads`]: P ranks as threads of one process, exchanging through shared
//!   memory; what the default `cargo test` uses to test the multi-rank logic.
//! - `Mpi` (cargo feature `mpi`): one rank per MPI process.
//!
//! Messages are bytes ([`wire`] encodes typed slices). Every collective is
//! deterministic: what a rank receives is ordered by source rank, reductions
//! of integers are exact, reductions of doubles are exact sums
//! ([`ExactSum`]) or minima and maxima, so a result does not depend on how
//! many ranks there are or on the timing of their messages. Collectives are
//! called by every rank in the same order, from one thread per rank.

mod exact_sum;
#[cfg(feature = "mpi")]
mod mpi;
mod serial;
mod threads;
pub mod wire;

pub use exact_sum::{ExactSum, LIMBS, par_exact_sum};
#[cfg(feature = "mpi")]
pub use mpi::Mpi;
pub use serial::Serial;
pub use threads::Threads;
use wire::{decode, encode};

/// The operations ranks need of each other. Implementors provide the first
/// three; the rest are built on them and may be overridden with native ones.
pub trait Communicator {
    /// This rank, `0..size()`.
    fn rank(&self) -> usize;

    /// The number of ranks.
    fn size(&self) -> usize;

    /// Sends `send[r]` to every rank `r` (an empty message included) and
    /// returns what every rank sent to this one, indexed by source rank.
    /// `send.len()` must be `size()`.
    fn all_to_all(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>>;

    /// A sparse exchange: sends each `(rank, message)` of `send` and returns
    /// the messages from the ranks in `receive_from`, in that order. Every rank
    /// that sends to this one must be listed, and no rank twice.
    fn exchange(&self, send: Vec<(usize, Vec<u8>)>, receive_from: &[usize]) -> Vec<Vec<u8>> {
        let mut all = vec![Vec::new(); self.size()];
        for (rank, message) in send {
            all[rank] = message;
        }
        let mut received = self.all_to_all(all);
        receive_from.iter().map(|&r| std::mem::take(&mut received[r])).collect()
    }

    /// Every rank's `mine`, indexed by rank.
    fn all_gather(&self, mine: Vec<u8>) -> Vec<Vec<u8>> {
        self.all_to_all(vec![mine; self.size()])
    }

    /// Element-wise sums over the ranks, exact (panics on overflow).
    fn all_reduce_sum_u64(&self, values: &mut [u64]) {
        let all = self.all_gather(encode(values));
        for (k, v) in values.iter_mut().enumerate() {
            *v =
                all.iter().map(|m| decode::<u64>(m)[k]).fold(0u64, |a, b| a.checked_add(b).expect("sum overflows u64"));
        }
    }

    /// Element-wise maxima over the ranks (NaN if any rank has NaN).
    fn all_reduce_max_f64(&self, values: &mut [f64]) {
        let all = self.all_gather(encode(values));
        for (k, v) in values.iter_mut().enumerate() {
            *v = all.iter().map(|m| decode::<f64>(m)[k]).fold(f64::NEG_INFINITY, nan_max);
        }
    }

    /// Element-wise minima over the ranks (NaN if any rank has NaN).
    fn all_reduce_min_f64(&self, values: &mut [f64]) {
        for v in values.iter_mut() {
            *v = -*v;
        }
        self.all_reduce_max_f64(values);
        for v in values.iter_mut() {
            *v = -*v;
        }
    }

    /// Merges every rank's partial sums: afterwards each holds the exact sum
    /// of all ranks' terms, the same bits on every rank.
    fn all_reduce_exact(&self, sums: &mut [ExactSum]) {
        let mut bytes = Vec::with_capacity(sums.len() * (LIMBS * 8 + 3));
        for s in sums.iter() {
            bytes.extend(encode(&s.limbs()));
            bytes.extend(s.non_finite().map(u8::from));
        }
        let all = self.all_gather(bytes);
        let record = LIMBS * 8 + 3;
        for (k, s) in sums.iter_mut().enumerate() {
            let mut total = ExactSum::new();
            for message in &all {
                let part = &message[k * record..(k + 1) * record];
                let limbs: Vec<i64> = decode(&part[..LIMBS * 8]);
                let flags = [part[LIMBS * 8] != 0, part[LIMBS * 8 + 1] != 0, part[LIMBS * 8 + 2] != 0];
                total.merge(&ExactSum::from_parts(limbs.try_into().expect("LIMBS limbs"), flags));
            }
            *s = total;
        }
    }

    /// Every rank reports how its part of a phase went; every rank gets the
    /// same answer: `Ok` if all succeeded, else the lowest failing rank and its
    /// message. Called where a rank may fail alone, so that no rank waits for
    /// one that has stopped.
    fn all_ok(&self, local: Result<(), String>) -> Result<(), RankFailure> {
        let mine = match local {
            Ok(()) => Vec::new(),
            Err(message) => {
                let mut bytes = vec![1u8];
                bytes.extend(message.into_bytes());
                bytes
            }
        };
        let all = self.all_gather(mine);
        match all.iter().enumerate().find(|(_, m)| !m.is_empty()) {
            None => Ok(()),
            Some((rank, m)) => Err(RankFailure { rank, message: String::from_utf8_lossy(&m[1..]).into_owned() }),
        }
    }
}

/// A reference to a communicator is one, so that `&dyn Communicator` serves
/// where a communicator type is asked for; every operation is the referent's.
impl<C: Communicator + ?Sized> Communicator for &C {
    fn rank(&self) -> usize {
        (**self).rank()
    }
    fn size(&self) -> usize {
        (**self).size()
    }
    fn all_to_all(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        (**self).all_to_all(send)
    }
    fn exchange(&self, send: Vec<(usize, Vec<u8>)>, receive_from: &[usize]) -> Vec<Vec<u8>> {
        (**self).exchange(send, receive_from)
    }
    fn all_gather(&self, mine: Vec<u8>) -> Vec<Vec<u8>> {
        (**self).all_gather(mine)
    }
    fn all_reduce_sum_u64(&self, values: &mut [u64]) {
        (**self).all_reduce_sum_u64(values)
    }
    fn all_reduce_max_f64(&self, values: &mut [f64]) {
        (**self).all_reduce_max_f64(values)
    }
    fn all_reduce_min_f64(&self, values: &mut [f64]) {
        (**self).all_reduce_min_f64(values)
    }
    fn all_reduce_exact(&self, sums: &mut [ExactSum]) {
        (**self).all_reduce_exact(sums)
    }
    fn all_ok(&self, local: Result<(), String>) -> Result<(), RankFailure> {
        (**self).all_ok(local)
    }
}

/// A failure on one rank, as every rank learns of it.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("rank {rank}: {message}")]
pub struct RankFailure {
    /// The lowest rank that failed.
    pub rank: usize,
    /// Its message.
    pub message: String,
}

/// The larger of two doubles, NaN if either is.
fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() { f64::NAN } else { a.max(b) }
}

/// The only rank of a run that is not split: every answer is its own. The
/// solvers' rank links implement their traits for it.
pub(crate) struct OneRank;

/// Why a build without MPI that mpirun started as `size` copies refuses to
/// run (each would run the whole scene), if it does: for more than one copy.
pub fn copies_without_mpi(size: usize) -> Option<String> {
    (size > 1).then(|| {
        format!(
            "this sph was built without MPI, and mpirun started {size} copies of it that would each run the whole scene: build it with `cargo build --release --features mpi`"
        )
    })
}

/// The size of the MPI job that started this process, from the launcher's
/// environment (Open MPI, MPICH and Slurm's PMI), if any.
pub fn launched_by_mpi() -> Option<usize> {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "MPI_LOCALNRANKS"]
        .iter()
        .find_map(|name| std::env::var(name).ok()?.parse().ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The collectives give the same answers on the serial and the threaded
    /// communicators, and on every rank of the latter.
    #[test]
    fn collectives_agree_across_ranks() {
        for ranks in [1, 2, 3, 7] {
            let results = Threads::run(ranks, |comm| {
                let r = comm.rank() as u64;
                let mut counts = [r, 2 * r + 1];
                comm.all_reduce_sum_u64(&mut counts);
                let mut extremes = [r as f64 - 1.5, -(r as f64)];
                comm.all_reduce_max_f64(&mut extremes);
                let mut lows = [r as f64 + 0.5];
                comm.all_reduce_min_f64(&mut lows);
                // Terms that cancel only when summed exactly: 1e16 on rank 0,
                // −1e16 on the last, 1 on every rank.
                let mut sum = ExactSum::new();
                if r == 0 {
                    sum.add(1e16);
                }
                if r as usize == comm.size() - 1 {
                    sum.add(-1e16);
                }
                sum.add(1.0);
                let mut sums = [sum];
                comm.all_reduce_exact(&mut sums);
                // Rank r sends r + 10·d bytes' worth to rank d.
                let send = (0..comm.size()).map(|d| vec![(r + 10 * d as u64) as u8; 1 + r as usize]).collect();
                let received = comm.all_to_all(send);
                let from_left = comm.exchange(
                    vec![((comm.rank() + 1) % comm.size(), vec![r as u8])],
                    &[(comm.rank() + comm.size() - 1) % comm.size()],
                );
                (counts, extremes, lows, sums[0].value(), received, from_left)
            });
            let p = ranks as u64;
            for (rank, (counts, extremes, lows, sum, received, from_left)) in results.into_iter().enumerate() {
                assert_eq!(counts, [p * (p - 1) / 2, p * (p - 1) + p]);
                assert_eq!(extremes, [p as f64 - 2.5, 0.0]);
                assert_eq!(lows, [0.5]);
                assert_eq!(sum, if ranks == 1 { 1.0 } else { p as f64 });
                for (source, message) in received.iter().enumerate() {
                    assert_eq!(message, &vec![(source + 10 * rank) as u8; 1 + source]);
                }
                assert_eq!(from_left, vec![vec![((rank + ranks - 1) % ranks) as u8]]);
            }
        }
        let serial = Serial;
        let mut counts = [3u64];
        serial.all_reduce_sum_u64(&mut counts);
        assert_eq!((serial.rank(), serial.size(), counts), (0, 1, [3]));
    }

    #[test]
    fn a_failure_on_one_rank_reaches_every_rank() {
        let results = Threads::run(4, |comm| {
            let local = if comm.rank() == 2 { Err("blew up".to_string()) } else { Ok(()) };
            comm.all_ok(local)
        });
        for result in results {
            assert_eq!(result, Err(RankFailure { rank: 2, message: "blew up".into() }));
        }
        assert_eq!(Threads::run(3, |comm| comm.all_ok(Ok(()))), vec![Ok(()); 3]);
    }

    /// The refusal of copies started by mpirun without MPI, tested in every
    /// build (the whole command is tested in `cli_ranks` without the feature).
    #[test]
    fn copies_started_by_mpirun_without_mpi_are_refused_with_the_way_out() {
        let refusal = copies_without_mpi(4).unwrap();
        assert!(refusal.contains("started 4 copies") && refusal.contains("--features mpi"), "{refusal}");
        assert_eq!(copies_without_mpi(1), None, "one copy is a serial run");
    }
}
