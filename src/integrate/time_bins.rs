//! Individual time steps in power-of-two bins (Hernquist & Katz 1989, ApJS
//! 70, 419; as GADGET, Phantom and SWIFT run them).
//!
//! A *span* from one synchronisation point to the next is cut into
//! `2^(bins−1)` ticks. Each particle steps by a power of two of ticks, the
//! longest its own criteria allow, and a step may only begin at a tick its
//! length divides, so the steps of every bin end together at the span's end:
//! every particle is synchronised there, where frames and checkpoints are
//! written. A substep ends where the earliest step ends; the particles whose
//! steps end there (the *active* ones) get new densities, smoothing lengths
//! and forces, the others are drifted and their velocities and thermal
//! variables predicted. The limiter of [`super::saitoh_makino2009`] keeps
//! neighbours' steps within a few bins of each other.

/// The time bins of individual steps by default: steps down to 1/2048 of
/// the longest.
pub const DEFAULT_TIME_BINS: u32 = 12;

/// The limiter's level difference by default: neighbours' steps within a
/// factor of 2, as Phantom keeps them (Saitoh & Makino 2009 allow 4).
pub const DEFAULT_LIMITER: u32 = 1;

/// The most time bins: steps down to `2^−30` of the longest.
pub const MAX_TIME_BINS: u32 = 31;

/// The longest power of two of ticks, at most `limit`, whose length in time
/// (`ticks · tick`) is at most `desired`; at least one tick.
pub fn longest_ticks(desired: f64, tick: f64, limit: u64) -> u64 {
    debug_assert!(limit.is_power_of_two(), "a limit of {limit} ticks");
    let mut ticks = limit;
    while ticks > 1 && ticks as f64 * tick > desired {
        ticks /= 2;
    }
    ticks
}

/// The step, in ticks, that a particle active at tick `now` of a span of
/// `total` ticks may take: the longest power of two within `desired` that
/// divides `now` (so that it ends on its bin's grid) and ends by the span's
/// end. At the span's start (`now = 0`) any length up to the span.
pub fn next_ticks(desired: f64, tick: f64, now: u64, total: u64) -> u64 {
    debug_assert!(now < total, "tick {now} of {total}");
    let aligned = if now == 0 { total } else { 1u64 << now.trailing_zeros() };
    longest_ticks(desired, tick, aligned.min(total))
}

/// The bin of a step of `ticks` in a span of `total` ticks: 0 for the whole
/// span, one more for each halving.
pub fn bin_of(ticks: u64, total: u64) -> usize {
    (total / ticks.max(1)).trailing_zeros() as usize
}

/// The span from a synchronisation point: the longest step any particle
/// wants, no longer than `2^(bins−1)` times the shortest (the bins' reach),
/// and landing on `left`, the time to the next frame or the end, without a
/// sliver of a last span (a span past half of what is left takes half).
pub fn span(shortest: f64, longest: f64, bins: u32, left: f64) -> f64 {
    let reach = shortest * (1u64 << (bins - 1)) as f64;
    let span = longest.min(reach);
    if span >= left {
        left
    } else if span > 0.5 * left {
        0.5 * left
    } else {
        span
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_is_the_longest_power_of_two_within_the_criteria() {
        assert_eq!(longest_ticks(1.0, 0.1, 16), 8);
        assert_eq!(longest_ticks(0.8, 0.1, 16), 8, "a length equal to the criterion is allowed");
        assert_eq!(longest_ticks(0.79, 0.1, 16), 4);
        assert_eq!(longest_ticks(100.0, 0.1, 16), 16, "no longer than the limit");
        assert_eq!(longest_ticks(1e-9, 0.1, 16), 1, "at least one tick");
    }

    #[test]
    fn a_step_begins_where_its_length_divides_the_tick() {
        // At tick 12 of 16 a step of at most 4 ticks, ending at 16.
        assert_eq!(next_ticks(100.0, 1.0, 12, 16), 4);
        assert_eq!(next_ticks(100.0, 1.0, 8, 16), 8);
        assert_eq!(next_ticks(100.0, 1.0, 7, 16), 1);
        assert_eq!(next_ticks(100.0, 1.0, 0, 16), 16);
        assert_eq!(next_ticks(2.5, 1.0, 8, 16), 2);
        for now in 0..16 {
            for desired in [0.5, 1.0, 3.0, 9.0, 20.0] {
                let t = next_ticks(desired, 1.0, now, 16);
                assert!(now % t == 0 && now + t <= 16, "tick {now}: {t}");
            }
        }
    }

    #[test]
    fn bins_count_halvings() {
        assert_eq!(bin_of(16, 16), 0);
        assert_eq!(bin_of(4, 16), 2);
        assert_eq!(bin_of(1, 16), 4);
    }

    #[test]
    fn a_span_lands_on_the_next_frame() {
        assert_eq!(span(0.01, 1.0, 4, 10.0), 0.08, "the bins reach 8 times the shortest");
        assert_eq!(span(0.01, 0.05, 4, 10.0), 0.05, "the longest wanted");
        assert_eq!(span(0.01, 1.0, 4, 0.06), 0.06, "what is left");
        assert_eq!(span(0.01, 1.0, 4, 0.1), 0.05, "half of what is left rather than a sliver");
        assert_eq!(span(0.01, f64::INFINITY, 1, 0.1), 0.01, "one bin: the global step");
    }
}
