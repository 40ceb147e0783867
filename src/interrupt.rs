//! Long work that a user can watch and stop: set-up that may take minutes
//! (filling a mesh of 10⁶ faces with lattice points) reports how far it is
//! to a reporter the program installs ([`set_reporter`], e.g. a progress bar)
//! and polls [`stop_requested`] between pieces, ending with [`Interrupted`]
//! once a stop was requested ([`request_stop`], e.g. by a signal handler).
//!
//! The request is one flag for the process, as a signal is.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

/// What a reporter is told: what is being done, how much of it, of how much.
pub type Reporter = Box<dyn Fn(&'static str, u64, u64) + Send + Sync>;

static REPORTER: OnceLock<Reporter> = OnceLock::new();

/// Asks long work to stop at its next piece.
pub fn request_stop() {
    STOP.store(true, Ordering::SeqCst);
}

/// Whether a stop was requested.
pub fn stop_requested() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// Installs the reporter of long work (once; later calls are ignored).
pub fn set_reporter(reporter: Reporter) {
    let _ = REPORTER.set(reporter);
}

/// Reports that `done` of `total` pieces of `what` are done (`done == total`
/// at the end).
pub fn report(what: &'static str, done: u64, total: u64) {
    if let Some(reporter) = REPORTER.get() {
        reporter(what, done, total);
    }
}

/// Long work that stopped because a stop was requested.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("interrupted while {0}")]
pub struct Interrupted(pub &'static str);

/// `Err(Interrupted(what))` once a stop was requested.
pub fn check(what: &'static str) -> Result<(), Interrupted> {
    if stop_requested() { Err(Interrupted(what)) } else { Ok(()) }
}

/// Runs `work` over `items` in pieces of `piece` items (each piece in
/// parallel inside `work`), reporting after each piece when the whole is
/// large (more than `report_above` items) and stopping between pieces once
/// a stop was requested.
pub fn in_pieces<T, R>(
    what: &'static str,
    items: &[T],
    piece: usize,
    report_above: usize,
    work: impl FnMut(&[T]) -> Vec<R>,
) -> Result<Vec<R>, Interrupted> {
    in_pieces_until(what, items, piece, report_above, work, stop_requested)
}

/// [`in_pieces`] with `stop` in place of [`stop_requested`].
fn in_pieces_until<T, R>(
    what: &'static str,
    items: &[T],
    piece: usize,
    report_above: usize,
    mut work: impl FnMut(&[T]) -> Vec<R>,
    stop: impl Fn() -> bool,
) -> Result<Vec<R>, Interrupted> {
    let total = items.len() as u64;
    let shown = items.len() > report_above;
    let mut out = Vec::with_capacity(items.len());
    for chunk in items.chunks(piece.max(1)) {
        if stop() {
            return Err(Interrupted(what));
        }
        out.extend(work(chunk));
        if shown {
            report(what, out.len() as u64, total);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn work_in_pieces_is_whole_and_stops_on_request() {
        let items: Vec<u32> = (0..10).collect();
        let doubled = in_pieces("doubling", &items, 3, usize::MAX, |c| c.iter().map(|x| 2 * x).collect()).unwrap();
        assert_eq!(doubled, (0..10).map(|x| 2 * x).collect::<Vec<_>>());
        // A request of its own, not the process's (other tests run beside this one).
        let request = AtomicBool::new(false);
        let mut pieces = 0;
        let stopped = in_pieces_until(
            "counting",
            &items,
            3,
            usize::MAX,
            |c| {
                pieces += 1;
                if pieces == 2 {
                    request.store(true, Ordering::SeqCst);
                }
                c.to_vec()
            },
            || request.load(Ordering::SeqCst),
        );
        assert_eq!(stopped, Err(Interrupted("counting")));
        assert_eq!(pieces, 2, "no piece starts after the request");
    }
}
