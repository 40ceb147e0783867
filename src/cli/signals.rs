//! SIGINT (Ctrl-C), SIGTERM (what `timeout` and batch schedulers send) and
//! SIGHUP: the first asks the command to stop at the next safe point (a run
//! writes a checkpoint, every command removes its temporaries).
//!
//! One user action often arrives as several signals: GNU `timeout`, a
//! terminal's Ctrl-C and batch schedulers signal the process *and* its
//! process group, and `mpirun` forwards what it receives to ranks that got it
//! already. So the signals within [`SAME_ACTION`] of the first are taken as
//! that one request; only a later, separate signal stops the process at once,
//! without a checkpoint.

use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// Signals this soon after the first are the same request.
pub const SAME_ACTION: Duration = Duration::from_secs(1);

/// What to do with a signal that arrives `since_first` after the first one
/// (`None` for the first): `true` to stop at once.
fn stops_at_once(since_first: Option<Duration>) -> bool {
    since_first.is_some_and(|d| d > SAME_ACTION)
}

/// Installs the handler (once); afterwards [`stop_requested`] reports a signal.
pub fn install() {
    static INSTALLED: OnceLock<()> = OnceLock::new();
    INSTALLED.get_or_init(|| {
        let first: Mutex<Option<Instant>> = Mutex::new(None);
        // Without a handler a signal still ends the process, only without a checkpoint.
        // The handler runs on one thread of ctrlc's, one signal after another.
        let _ = ctrlc::set_handler(move || {
            let mut first = first.lock().unwrap_or_else(|e| e.into_inner());
            let since = first.map(|t| t.elapsed());
            if first.is_none() {
                *first = Some(Instant::now());
            }
            sph::interrupt::request_stop();
            if stops_at_once(since) {
                eprintln!(
                    "\nsph: a second signal, {:.1} s after the first: stopping at once, without a checkpoint",
                    since.unwrap_or_default().as_secs_f64()
                );
                std::process::exit(130);
            }
        });
    });
}

/// Whether a signal asked the command to stop.
pub fn stop_requested() -> bool {
    sph::interrupt::stop_requested()
}

/// Fails with "interrupted" (and `what` was done) when a signal asked to stop.
pub fn check(what: impl FnOnce() -> String) -> anyhow::Result<()> {
    if stop_requested() {
        anyhow::bail!("interrupted: {}", what());
    }
    Ok(())
}
