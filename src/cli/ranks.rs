//! The ranks of a command: one process, the processes of an MPI job (cargo
//! feature `mpi`), or ranks as threads of this process (`--ranks P`), and
//! how they agree that every one of them can go on.
//!
//! Every rank runs the command; the first one prints, shows the progress and
//! writes the files. Wherever one rank may fail alone (building its part,
//! writing a file), the ranks agree before the next collective, so a failure
//! anywhere stops every rank with the failing rank's message, never a hang.

use sph::comm::{Communicator, Serial, Threads};

pub use sph::engine::link::Reported;
#[cfg(feature = "mpi")]
use sph::engine::link::together;

/// Runs `work` on the ranks this process takes part in: the processes of an
/// MPI job (built with the `mpi` feature), else `in_process` ranks as
/// threads (`None`: one), and returns what the first rank returned.
pub fn with_ranks(
    in_process: Option<usize>,
    work: impl Fn(&dyn Communicator) -> anyhow::Result<()> + Sync,
) -> anyhow::Result<()> {
    #[cfg(feature = "mpi")]
    if sph::comm::launched_by_mpi().is_some() {
        let comm = sph::comm::Mpi::init()
            .ok_or_else(|| anyhow::anyhow!("MPI does not initialise with funnelled threading (MPI_THREAD_FUNNELED)"))?;
        let size = comm.size();
        if in_process.is_some_and(|p| p > 1) && size > 1 {
            let refused = anyhow::anyhow!(
                "--ranks splits one process into ranks; under mpirun with {size} processes, leave it out"
            );
            return together(&comm, Err(refused));
        }
        // Finalised when `comm` drops, before the process ends.
        return work(&comm);
    }
    #[cfg(not(feature = "mpi"))]
    if let Some(refusal) = sph::comm::launched_by_mpi().and_then(sph::comm::copies_without_mpi) {
        anyhow::bail!(refusal);
    }
    match in_process {
        None | Some(1) => work(&Serial),
        Some(p) => Threads::run(p, |comm| work(comm)).into_iter().next().unwrap_or(Ok(())),
    }
}
