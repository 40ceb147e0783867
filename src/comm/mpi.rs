//! One rank per MPI process (cargo feature `mpi`), through rsmpi.
//!
//! MPI is initialised with funnelled threading: rayon runs inside each rank,
//! and every MPI call comes from the thread that initialised it, the one that
//! steps the simulation. Messages are bytes; the all-to-all sends their sizes
//! first, then the bytes with `MPI_Alltoallv`. A rank that panics aborts the
//! whole job (`MPI_Abort`), so no rank waits for one that has stopped.

use super::Communicator;
use mpi::datatype::{Partition, PartitionMut};
use mpi::environment::Universe;
use mpi::topology::SimpleCommunicator;
use mpi::traits::{Communicator as _, CommunicatorCollectives as _};
use mpi::{Count, Threading};

/// The communicator of one MPI process, over `MPI_COMM_WORLD`.
pub struct Mpi {
    world: SimpleCommunicator,
    rank: usize,
    size: usize,
    /// Finalises MPI when dropped.
    _universe: Universe,
}

impl std::fmt::Debug for Mpi {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mpi").field("rank", &self.rank).field("size", &self.size).finish()
    }
}

impl Mpi {
    /// Initialises MPI (once per process); `None` if it was initialised
    /// already or the library refuses funnelled threading.
    pub fn init() -> Option<Self> {
        let (universe, threading) = mpi::initialize_with_threading(Threading::Funneled)?;
        if threading < Threading::Funneled {
            return None;
        }
        let world = universe.world();
        let (rank, size) = (world.rank() as usize, world.size() as usize);
        let report = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            report(info);
            eprintln!("error: rank {rank} of {size} failed; stopping every rank");
            // SAFETY: MPI is initialised; aborting the world communicator ends
            // every process of the job and does not return.
            unsafe {
                mpi::ffi::MPI_Abort(mpi::ffi::RSMPI_COMM_WORLD, 2);
            }
        }));
        Some(Self { world, rank, size, _universe: universe })
    }
}

/// Counts as MPI takes them; a message of 2 GiB or more is refused.
fn count(bytes: usize) -> Count {
    Count::try_from(bytes).unwrap_or_else(|_| panic!("a message of {bytes} bytes: MPI counts stop at 2 GiB"))
}

/// Exclusive prefix sums: the displacements of consecutive messages.
fn displacements(counts: &[Count]) -> Vec<Count> {
    counts
        .iter()
        .scan(0 as Count, |at, &c| {
            let here = *at;
            *at = at.checked_add(c).expect("messages of 2 GiB or more in all");
            Some(here)
        })
        .collect()
}

impl Communicator for Mpi {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.size
    }

    fn all_to_all(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        assert_eq!(send.len(), self.size, "one message per rank");
        let send_counts: Vec<Count> = send.iter().map(|m| count(m.len())).collect();
        let mut receive_counts = vec![0 as Count; self.size];
        self.world.all_to_all_into(&send_counts[..], &mut receive_counts[..]);
        let (send_at, receive_at) = (displacements(&send_counts), displacements(&receive_counts));
        // Buffers of at least one byte: two empty vectors share one dangling
        // address, which MPI takes for a send buffer aliasing the receive buffer.
        let mut flat: Vec<u8> = send.concat();
        flat.reserve(1);
        let total: usize = receive_counts.iter().map(|&c| c as usize).sum();
        let mut buffer = vec![0u8; total.max(1)];
        {
            let outgoing = Partition::new(&flat[..], &send_counts[..], &send_at[..]);
            let mut incoming = PartitionMut::new(&mut buffer[..], &receive_counts[..], &receive_at[..]);
            self.world.all_to_all_varcount_into(&outgoing, &mut incoming);
        }
        receive_counts
            .iter()
            .zip(&receive_at)
            .map(|(&c, &at)| buffer[at as usize..(at + c) as usize].to_vec())
            .collect()
    }
}
