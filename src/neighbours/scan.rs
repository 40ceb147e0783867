//! The exact distance filter shared by the cell-based methods: test a query
//! point against a contiguous run of candidates sorted by cell.
//!
//! A run carries the periodic shift of its cells, so the separation is
//! `(x − x_j) − shift`: for shifts of 0 or ±L this is bit for bit what
//! [`Domain::separation`] computes for a pair closer than half the box, and the
//! fast methods agree exactly with the brute-force reference. Runs of a
//! periodic axis with fewer than four cells, where one cell can be reached with
//! two shifts, take the full minimum image instead.

use crate::domain::Domain;
use crate::math::Vector;

/// A contiguous run of sorted slots and how to separate the query from them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Run<const D: usize> {
    /// First slot.
    pub begin: u32,
    /// One past the last slot.
    pub end: u32,
    /// Subtracted from `x − x_j`: 0 or ±L per axis.
    pub shift: Vector<D>,
    /// Take the minimum image on periodic axes instead of the shift.
    pub minimum_image: bool,
}

/// Candidates tested before the accepted ones are passed on; bounds the scratch.
const BLOCK: usize = 64;

/// Calls `f(slot, r_ij, r²)` for every slot of `run` (except `skip`) within
/// `r² < radius_squared` of `x`, in slot order.
///
/// The distance test is branch-free: accepted slots are compacted into a small
/// buffer first, so the unpredictable accept/reject costs no mispredictions.
#[inline(always)]
pub(crate) fn filter_run<const D: usize>(
    x: Vector<D>,
    sorted: &[Vector<D>],
    run: &Run<D>,
    domain: &Domain<D>,
    radius_squared: f64,
    skip: u32,
    f: &mut impl FnMut(usize, Vector<D>, f64),
) {
    let separation = |xj: Vector<D>| if run.minimum_image { domain.separation(x, xj) } else { (x - xj) - run.shift };
    let mut accepted = [0u32; BLOCK];
    let mut start = run.begin;
    while start < run.end {
        let stop = (start + BLOCK as u32).min(run.end);
        let mut count = 0;
        for s in start..stop {
            let r2 = separation(sorted[s as usize]).norm_squared();
            accepted[count] = s;
            count += ((r2 < radius_squared) & (s != skip)) as usize;
        }
        for &s in &accepted[..count] {
            let r_ij = separation(sorted[s as usize]);
            f(s as usize, r_ij, r_ij.norm_squared());
        }
        start = stop;
    }
}
