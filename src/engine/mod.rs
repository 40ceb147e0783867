//! One engine for every scheme: the run loop that steps a scheme over its
//! ranks and writes its frames, checkpoints, diagnostics and summary, shows
//! the progress and honours a stop, the same for the liquid solvers and the
//! gas.
//!
//! A scheme takes part through two traits. [`Scheme`] is one rank's part of
//! the state: its time, a step (collective), the whole state gathered on the
//! first rank, rebalancing. [`Record`] is what the first rank writes of the
//! gathered state into the run folder: frames (with their diagnostics rows),
//! checkpoints and the summary. A [`Sampler`] adds what a scheme samples
//! between frames on every rank (probes, bodies). [`run`] is the loop; every
//! rank calls it, and wherever one rank may fail alone the ranks agree
//! ([`link::together`]) before the next collective.

pub mod folder;
pub mod link;
pub mod progress;

use crate::comm::Communicator;
use crate::io::checkpoint::RunState;
use crate::io::run_folder::{RunFolder, Status};
use folder::{CHECKPOINT, significant};
use link::{stop_requested, stopped, together};
use std::path::Path;
use std::time::Instant;

/// The imbalance of the ranks' costs past which they are rebalanced (SWIFT's 5%).
pub const REBALANCE_ABOVE: f64 = 1.05;

/// One rank's part of a run of a scheme.
pub trait Scheme {
    /// The whole state on the first rank, in id order: what frames,
    /// checkpoints and the summary are written from.
    type Whole;
    /// The unit of time in messages: `" s"` in SI units, `""` in code units.
    const TIME_UNIT: &'static str;
    /// The simulated time.
    fn time(&self) -> f64;
    /// The steps taken since the start of the scene (across restarts).
    fn steps(&self) -> u64;
    /// The number of ranks.
    fn ranks(&self) -> usize;
    /// Advances one step (collective) towards `end_time`; a scheme whose
    /// steps land on the frames' times (the gas) steps towards `frame_time`,
    /// the next frame's, first. Returns the ids of the particles that left
    /// the domain and were removed.
    fn step(&mut self, frame_time: f64, end_time: f64) -> anyhow::Result<Vec<u64>>;
    /// The whole state on the first rank, `None` on the others (collective).
    fn gather(&self) -> Option<Self::Whole>;
    /// Rebalances the ranks when their costs differ by more than
    /// [`REBALANCE_ABOVE`] (collective).
    fn keep_balanced(&mut self);
}

/// What the first rank writes of a scheme's gathered state `W`.
pub trait Record<W> {
    /// The run folder.
    fn folder(&mut self) -> &mut RunFolder;
    /// The run folder, to close.
    fn into_folder(self) -> RunFolder;
    /// Writes frame `k` and its diagnostics row.
    fn frame(&mut self, whole: &W, k: u64) -> anyhow::Result<()>;
    /// The checkpoint of `whole`, whose next frame is `next_frame`, run to `end_time`.
    fn checkpoint(&self, whole: &W, next_frame: u64, end_time: f64) -> RunState;
    /// Prints and writes the summary of the finished run and closes the folder.
    fn finish(self, whole: &W, run: &Finished) -> anyhow::Result<()>;
}

/// What a scheme samples between frames, on every rank.
pub trait Sampler<S: Scheme, R> {
    /// Samples what is due at the scheme's time into the first rank's
    /// `record` (collective).
    fn sample(&mut self, scheme: &S, record: Option<&mut R>, comm: &dyn Communicator) -> anyhow::Result<()>;
    /// Writes what the samples show once the run has reached `end_time`.
    fn close(&mut self, record: Option<&mut R>, end_time: f64) -> anyhow::Result<()>;
}

/// A scheme that samples nothing between frames.
pub struct NoSamples;

impl<S: Scheme, R> Sampler<S, R> for NoSamples {
    fn sample(&mut self, _scheme: &S, _record: Option<&mut R>, _comm: &dyn Communicator) -> anyhow::Result<()> {
        Ok(())
    }
    fn close(&mut self, _record: Option<&mut R>, _end_time: f64) -> anyhow::Result<()> {
        Ok(())
    }
}

/// Where a run goes and how far.
pub struct Plan<'a> {
    /// The run folder.
    pub dir: &'a Path,
    /// The time to reach.
    pub end_time: f64,
    /// The simulated time between frames.
    pub interval: f64,
    /// Steps between checkpoints (0: at the end and on a stop only).
    pub checkpoint_every: u64,
    /// The first frame to write.
    pub next_frame: u64,
    /// The time of the checkpoint in the run folder that the run continues, if any.
    pub last_checkpoint: Option<f64>,
    /// When the set-up began.
    pub setup: Instant,
}

/// How a run went, for its summary.
pub struct Finished {
    /// Steps taken by this run.
    pub steps: u64,
    /// The simulated time this run started from.
    pub start_time: f64,
    /// Wall time of the stepping (s).
    pub wall_s: f64,
    /// Wall time of the set-up (s).
    pub setup_s: f64,
    /// Particles that left the domain during this run.
    pub removed: usize,
    /// The number of ranks.
    pub ranks: usize,
}

/// Runs `scheme` to the plan's end time (on every rank; `record` on the
/// first): frame 0 if the run starts at t = 0, a frame whenever a frame's
/// time is reached and at the end, a checkpoint every `checkpoint_every`
/// steps, at the end and on a stop (then the run ends with the restart
/// command), the progress on the first rank, and the summary.
pub fn run<S: Scheme, R: Record<S::Whole>>(
    scheme: &mut S,
    mut record: Option<R>,
    sampler: &mut impl Sampler<S, R>,
    plan: Plan,
    comm: &dyn Communicator,
) -> anyhow::Result<()> {
    let Plan { dir, end_time, interval, checkpoint_every, mut next_frame, mut last_checkpoint, setup } = plan;
    let unit = S::TIME_UNIT;
    let checkpoint = dir.join(CHECKPOINT);
    // Gathers the state and writes the checkpoint (collective).
    let write_checkpoint = |record: &mut Option<R>, scheme: &S, next_frame: u64| {
        let written = match (record.as_mut(), scheme.gather()) {
            (Some(record), Some(whole)) => {
                let state = record.checkpoint(&whole, next_frame, end_time);
                record
                    .folder()
                    .record(&[CHECKPOINT])
                    .map_err(anyhow::Error::from)
                    .and_then(|path| state.write(&path).map_err(anyhow::Error::from))
            }
            _ => Ok(()),
        };
        together(comm, written)
    };
    // Gathers the state and writes frame `k` (collective).
    let write_frame = |record: &mut Option<R>, scheme: &S, k: u64| {
        let written = match (record.as_mut(), scheme.gather()) {
            (Some(record), Some(whole)) => record.frame(&whole, k),
            _ => Ok(()),
        };
        together(comm, written)
    };
    let setup_s = setup.elapsed().as_secs_f64();
    let bar = if comm.rank() == 0 {
        progress::bar((end_time * 1e6).round() as u64, &format!("µ{unit} simulated"))
    } else {
        indicatif::ProgressBar::hidden()
    };
    let started = Instant::now();
    let (start_time, start_step) = (scheme.time(), scheme.steps());
    if scheme.time() <= 0.0 && next_frame == 0 {
        write_frame(&mut record, scheme, 0)?;
        next_frame = 1;
    }
    sampler.sample(scheme, record.as_mut(), comm)?;
    let mut removed = 0usize;
    while scheme.time() < end_time * (1.0 - 1e-12) {
        let frame_time = next_frame as f64 * interval;
        let gone = match scheme.step(frame_time, end_time) {
            Ok(gone) => gone,
            Err(e) => {
                bar.finish_and_clear();
                let kept = match last_checkpoint {
                    Some(t) => {
                        format!("; the last good checkpoint is {} (t = {}{unit})", checkpoint.display(), significant(t))
                    }
                    None => String::new(),
                };
                return Err(stopped(comm, format!("the run stopped: {e}{kept}")));
            }
        };
        if !gone.is_empty() {
            removed += gone.len();
            if comm.rank() == 0 {
                let shown: Vec<String> = gone.iter().take(8).map(u64::to_string).collect();
                bar.suspend(|| {
                    eprintln!(
                        "warning: t = {:.6}{unit}: {} fluid particle(s) left the domain and were removed (ids {}{})",
                        scheme.time(),
                        gone.len(),
                        shown.join(", "),
                        if gone.len() > 8 { ", …" } else { "" }
                    )
                });
            }
        }
        let steps = scheme.steps() - start_step;
        sampler.sample(scheme, record.as_mut(), comm)?;
        let t = scheme.time();
        if t >= frame_time * (1.0 - 1e-9) || t >= end_time * (1.0 - 1e-12) {
            write_frame(&mut record, scheme, next_frame)?;
            next_frame += 1;
        }
        if checkpoint_every > 0 && steps.is_multiple_of(checkpoint_every) {
            write_checkpoint(&mut record, scheme, next_frame)?;
            last_checkpoint = Some(scheme.time());
        }
        if stop_requested(comm) {
            bar.finish_and_clear();
            write_checkpoint(&mut record, scheme, next_frame)?;
            let finished = record.map_or(Ok(()), |r| r.into_folder().finish(Status::Interrupted));
            together(comm, finished.map_err(anyhow::Error::from))?;
            return Err(stopped(
                comm,
                format!(
                    "interrupted at t = {}{unit}, step {}: checkpoint written to {}; continue with `sph run --restart {}`",
                    significant(scheme.time()),
                    scheme.steps(),
                    checkpoint.display(),
                    checkpoint.display()
                ),
            ));
        }
        scheme.keep_balanced();
        bar.set_position((scheme.time() * 1e6).round() as u64);
        if steps.is_multiple_of(20) {
            let rate = steps as f64 / started.elapsed().as_secs_f64().max(1e-9);
            bar.set_message(format!("t = {:.5}{unit}, {rate:.0} steps/s", scheme.time()));
        }
    }
    bar.finish_and_clear();
    write_checkpoint(&mut record, scheme, next_frame)?;
    let closed = sampler.close(record.as_mut(), end_time);
    together(comm, closed)?;
    let wall_s = started.elapsed().as_secs_f64();
    let run =
        Finished { steps: scheme.steps() - start_step, start_time, wall_s, setup_s, removed, ranks: scheme.ranks() };
    let finished = match (record, scheme.gather()) {
        (Some(record), Some(whole)) => record.finish(&whole, &run),
        _ => Ok(()),
    };
    together(comm, finished)
}
