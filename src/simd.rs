//! Run-time detection of the vector instructions the fast paths use, and the
//! one entry point that compiles a closure for the best of them.
//!
//! The lane loops of the crate are plain Rust written so that they vectorise;
//! [`vectorised`] runs them inside a function compiled for AVX-512 or for
//! AVX2 with FMA, whichever the CPU has, so one binary runs well on both
//! Intel and AMD machines. Rust never fuses a multiply and an add on its own,
//! so every level gives the same bits (the tests compare them).

use std::sync::OnceLock;

/// The vector instructions a fast path may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// AVX-512 F and VL, with FMA and POPCNT.
    Avx512,
    /// AVX2 with FMA.
    Avx2,
    /// The target's baseline (SSE2 on x86-64).
    Baseline,
}

/// The best level of the running CPU; `SPH_SCALAR=1` forces
/// [`Level::Baseline`].
pub fn level() -> Level {
    static DETECTED: OnceLock<Level> = OnceLock::new();
    *DETECTED.get_or_init(|| {
        if std::env::var_os("SPH_SCALAR").is_some_and(|v| v == "1") {
            return Level::Baseline;
        }
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx512f") && has!("avx512vl") && has!("fma") && has!("popcnt") {
                return Level::Avx512;
            }
            if has!("avx2") && has!("fma") {
                return Level::Avx2;
            }
        }
        Level::Baseline
    })
}

/// Whether the CPU has AVX-512 (F, VL) with FMA and POPCNT, and `SPH_SCALAR=1`
/// is not set.
pub fn has_avx512() -> bool {
    level() == Level::Avx512
}

/// The levels this CPU can run, best first (for tests that compare them).
pub fn available_levels() -> Vec<Level> {
    let best = level();
    [Level::Avx512, Level::Avx2, Level::Baseline]
        .into_iter()
        .filter(|&l| match best {
            Level::Avx512 => true,
            Level::Avx2 => l != Level::Avx512,
            Level::Baseline => l == Level::Baseline,
        })
        .collect()
}

/// Work whose body is compiled for the vector level it runs at.
///
/// Implementations mark [`LaneWork::run`] `#[inline(always)]`, and so do the
/// functions it calls: that is what puts the lane loops inside the function
/// compiled for the level, where they become vector code (a closure would
/// not do: the compiler may keep it out of line, in baseline code).
pub trait LaneWork {
    /// What the work gives.
    type Output;
    /// Does the work.
    fn run(self) -> Self::Output;
}

/// Runs `work` compiled for the best vector level of the CPU.
#[inline(always)]
pub fn vectorised<W: LaneWork>(work: W) -> W::Output {
    run_at(level(), work)
}

/// Runs `work` compiled for `level`, which must be one of
/// [`available_levels`] (checked).
pub fn at_level<W: LaneWork>(level: Level, work: W) -> W::Output {
    assert!(available_levels().contains(&level), "{level:?} is not available on this CPU");
    run_at(level, work)
}

/// [`at_level`] for a level known to be available.
#[inline(always)]
fn run_at<W: LaneWork>(level: Level, work: W) -> W::Output {
    #[cfg(target_arch = "x86_64")]
    match level {
        // SAFETY: the CPU supports AVX-512F, VL, FMA and POPCNT (the level is available).
        Level::Avx512 => unsafe { avx512(work) },
        // SAFETY: the CPU supports AVX2 and FMA (the level is available).
        Level::Avx2 => unsafe { avx2(work) },
        Level::Baseline => work.run(),
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = level;
        work.run()
    }
}

/// `work` compiled for AVX-512.
///
/// # Safety
/// The CPU must support AVX-512F, AVX-512VL, FMA and POPCNT.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,fma,popcnt")]
unsafe fn avx512<W: LaneWork>(work: W) -> W::Output {
    work.run()
}

/// `work` compiled for AVX2 with FMA.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn avx2<W: LaneWork>(work: W) -> W::Output {
    work.run()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_best_level_is_available_and_the_baseline_always() {
        let levels = available_levels();
        assert_eq!(levels[0], level());
        assert_eq!(*levels.last().unwrap(), Level::Baseline);
    }

    /// A loop the compiler vectorises differently at each level.
    struct SumOfSquares<'a>(&'a [f64]);
    impl LaneWork for SumOfSquares<'_> {
        type Output = f64;
        #[inline(always)]
        fn run(self) -> f64 {
            let mut lanes = [0.0f64; 8];
            for chunk in self.0.chunks(8) {
                for (l, v) in chunk.iter().enumerate() {
                    lanes[l] += v * v * 1.5 + v;
                }
            }
            lanes.iter().sum::<f64>()
        }
    }

    #[test]
    fn every_level_gives_the_same_bits() {
        let x: Vec<f64> = (0..1003).map(|i| (i as f64 * 0.37).sin()).collect();
        let reference = SumOfSquares(&x).run();
        for level in available_levels() {
            assert_eq!(at_level(level, SumOfSquares(&x)).to_bits(), reference.to_bits(), "{level:?}");
        }
    }
}
