//! The time-step limiter of Saitoh & Makino (2009, ApJ 697, L99): a
//! particle's step may be at most `2^levels` times any neighbour's, and a
//! particle whose neighbour takes a much shorter step is woken at once, not
//! at the end of its own step, which a shock would otherwise cross before it
//! noticed.
//!
//! A woken particle's step is cut to end at the first tick of the allowed
//! length after now; the opening kick it was given for the longer step is
//! taken back to the shorter one (Durier & Dalla Vecchia 2012, MNRAS 419,
//! 465, as SWIFT does), so its kicks still add up to its step.

/// The longest step, in ticks, that the neighbours of a particle stepping
/// `ticks` may take.
pub fn allowed_for_neighbours(ticks: u64, levels: u32) -> u64 {
    ticks.saturating_mul(1u64 << levels)
}

/// The new end of the step `[start, start + ticks)` of a particle that may
/// step at most `allowed` ticks (a power of two), at tick `now` inside it:
/// the first multiple of `allowed` after `now`, if that comes before its
/// end; `None` if its step already ends in time.
pub fn woken_end(start: u64, ticks: u64, now: u64, allowed: u64) -> Option<u64> {
    let end = (now / allowed + 1) * allowed;
    (end < start + ticks).then_some(end)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbours_stay_within_the_levels() {
        assert_eq!(allowed_for_neighbours(2, 2), 8);
        assert_eq!(allowed_for_neighbours(u64::MAX / 2, 2), u64::MAX, "no overflow");
    }

    #[test]
    fn a_woken_step_ends_on_the_next_tick_of_the_allowed_length() {
        // A step over ticks [0, 16) woken at tick 5 by a neighbour allowing 2 ticks: it ends at 6.
        assert_eq!(woken_end(0, 16, 5, 2), Some(6));
        assert_eq!(woken_end(0, 16, 4, 4), Some(8));
        assert_eq!(woken_end(8, 8, 12, 4), None, "it ends at 16 anyway");
        assert_eq!(woken_end(0, 16, 5, 16), None);
    }
}
