//! P ranks as threads of one process, exchanging through shared memory.
//!
//! [`Threads::run`] starts P threads, gives each its rank's communicator and
//! returns their results in rank order. A collective deposits each rank's
//! messages in a shared table and waits at a barrier until every rank has;
//! a second barrier keeps the table until every rank has taken its messages.
//! A rank that panics marks the group failed, and every rank waiting in a
//! collective then panics too ("rank r failed"), so a failure never hangs the
//! group; `run` re-raises the first rank's own panic. A collective that some
//! rank never calls fails after two minutes instead of hanging.

use super::Communicator;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};

/// How long a rank waits in a collective before it takes the group to be
/// stuck (a rank that never calls it) and fails, rather than hang.
const PATIENCE: std::time::Duration = std::time::Duration::from_secs(120);

/// The communicator of one rank of an in-process group.
#[derive(Debug)]
pub struct Threads {
    rank: usize,
    size: usize,
    hub: Arc<Hub>,
}

#[derive(Debug)]
struct Hub {
    state: Mutex<State>,
    changed: Condvar,
}

#[derive(Debug)]
struct State {
    /// `mail[destination][source]`.
    mail: Vec<Vec<Vec<u8>>>,
    /// Ranks that reached the current barrier.
    arrived: usize,
    /// Barriers passed.
    generation: u64,
    /// The first rank that failed.
    failed: Option<usize>,
}

impl Threads {
    /// Runs `work` on `ranks` threads, each with its rank's communicator, and
    /// returns the results by rank. A panic on any rank stops every rank and
    /// is raised again here.
    pub fn run<T: Send>(ranks: usize, work: impl Fn(&Threads) -> T + Sync) -> Vec<T> {
        assert!(ranks > 0, "at least one rank");
        let hub = Arc::new(Hub {
            state: Mutex::new(State {
                mail: vec![vec![Vec::new(); ranks]; ranks],
                arrived: 0,
                generation: 0,
                failed: None,
            }),
            changed: Condvar::new(),
        });
        let outcomes: Vec<std::thread::Result<T>> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..ranks)
                .map(|rank| {
                    let comm = Threads { rank, size: ranks, hub: hub.clone() };
                    let work = &work;
                    std::thread::Builder::new()
                        .name(format!("rank-{rank}"))
                        .stack_size(8 << 20)
                        .spawn_scoped(scope, move || {
                            let guard = FailOnPanic(&comm);
                            let result = work(&comm);
                            std::mem::forget(guard);
                            result
                        })
                        .expect("a thread for a rank")
                })
                .collect();
            handles.into_iter().map(|h| h.join()).collect()
        });
        let first_failed = hub.lock().failed;
        let mut results = Vec::with_capacity(ranks);
        let mut panics = Vec::new();
        for (rank, outcome) in outcomes.into_iter().enumerate() {
            match outcome {
                Ok(value) => results.push(value),
                Err(payload) => panics.push((rank, payload)),
            }
        }
        if !panics.is_empty() {
            let index = panics.iter().position(|(r, _)| Some(*r) == first_failed).unwrap_or(0);
            std::panic::resume_unwind(panics.swap_remove(index).1);
        }
        results
    }

    /// Waits until every rank has arrived; panics if a rank failed.
    fn barrier<'a>(&'a self, mut state: MutexGuard<'a, State>) -> MutexGuard<'a, State> {
        if let Some(rank) = state.failed {
            drop(state);
            panic!("rank {rank} failed");
        }
        let generation = state.generation;
        state.arrived += 1;
        if state.arrived == self.size {
            state.arrived = 0;
            state.generation += 1;
            self.hub.changed.notify_all();
            return state;
        }
        let started = std::time::Instant::now();
        while state.generation == generation {
            if let Some(rank) = state.failed {
                drop(state);
                panic!("rank {rank} failed");
            }
            if started.elapsed() > PATIENCE {
                drop(state);
                panic!(
                    "rank {} waited {} s in a collective that not every rank called: the ranks disagree on the sequence of collectives",
                    self.rank,
                    PATIENCE.as_secs()
                );
            }
            let (next, _) = self.hub.changed.wait_timeout(state, PATIENCE / 10).unwrap_or_else(|e| e.into_inner());
            state = next;
        }
        state
    }
}

impl Hub {
    fn lock(&self) -> MutexGuard<'_, State> {
        // A rank that panicked while holding the lock left no partial update
        // that matters: every rank stops at the next barrier anyway.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// Marks the group failed if the rank's work unwinds.
struct FailOnPanic<'a>(&'a Threads);

impl Drop for FailOnPanic<'_> {
    fn drop(&mut self) {
        let mut state = self.0.hub.lock();
        state.failed.get_or_insert(self.0.rank);
        self.0.hub.changed.notify_all();
    }
}

impl Communicator for Threads {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.size
    }

    fn all_to_all(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        assert_eq!(send.len(), self.size, "one message per rank");
        let mut state = self.hub.lock();
        for (destination, message) in send.into_iter().enumerate() {
            state.mail[destination][self.rank] = message;
        }
        let mut state = self.barrier(state);
        let received = std::mem::replace(&mut state.mail[self.rank], vec![Vec::new(); self.size]);
        drop(self.barrier(state));
        received
    }
}
