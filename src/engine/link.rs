//! How the ranks of a run agree: every rank's outcome of a piece of work
//! that one rank may fail alone (building its part, writing a file), agreed
//! before the next collective so that a failure anywhere stops every rank
//! with the failing rank's message, never a hang; and the collective stop.

use crate::comm::Communicator;

/// An error the first rank reports: the other ranks end with exit code 2
/// without a message of their own.
#[derive(Debug, thiserror::Error)]
#[error("another rank reports why the run stopped")]
pub struct Reported;

/// An error and its causes on one line.
pub fn one_line(e: &anyhow::Error) -> String {
    e.chain().map(|c| c.to_string()).collect::<Vec<_>>().join(": ")
}

/// Every rank's `local` outcome, agreed (collective): `Ok` on every rank if
/// all succeeded; else, on the first rank, its own error or the failing
/// rank's message, and [`Reported`] on the others.
pub fn together<T>(comm: &dyn Communicator, local: anyhow::Result<T>) -> anyhow::Result<T> {
    let message = local.as_ref().err().map(one_line);
    match comm.all_ok(message.map_or(Ok(()), Err)) {
        Ok(()) => local,
        Err(_) if comm.rank() != 0 => Err(Reported.into()),
        Err(failure) if failure.rank == 0 => local,
        Err(failure) => Err(anyhow::anyhow!("rank {} of {}: {}", failure.rank, comm.size(), failure.message)),
    }
}

/// A failed step: the first rank says why; the others end without a word.
pub fn stopped(comm: &dyn Communicator, why: String) -> anyhow::Error {
    if comm.rank() == 0 { anyhow::anyhow!(why) } else { Reported.into() }
}

/// Whether a signal asked any rank to stop (collective).
pub fn stop_requested(comm: &dyn Communicator) -> bool {
    let mut flag = [if crate::interrupt::stop_requested() { 1.0 } else { 0.0 }];
    if comm.size() > 1 {
        comm.all_reduce_max_f64(&mut flag);
    }
    flag[0] > 0.0
}
