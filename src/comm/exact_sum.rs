//! Exact, order-independent sums of `f64`: a long fixed-point accumulator
//! (Kulisch & Miranker 1981) that holds every double exactly.
//!
//! A sum of floating-point numbers depends on the order of its terms. A
//! reduction over particles that live on different ranks, or in different
//! chunks of different thread counts, has no natural order; this accumulator
//! makes the order irrelevant: every term is added exactly into 32-bit limbs
//! spanning the whole range of `f64` (2^−1074 to 2^1024), so any grouping of
//! the same terms gives the same limbs, and [`ExactSum::value`] rounds them to
//! the nearest double once. Partial sums merge with [`ExactSum::merge`], across
//! threads or ranks, and travel as their limbs ([`ExactSum::limbs`]).
//!
//! ```
//! use sph::comm::ExactSum;
//! let terms = [1e16, 1.0, -1e16, 1e-3];
//! let mut forward = ExactSum::new();
//! terms.iter().for_each(|&x| forward.add(x));
//! let mut backward = ExactSum::new();
//! terms.iter().rev().for_each(|&x| backward.add(x));
//! assert_eq!(forward.value(), 1.001); // the plain sum in this order gives 1e-3
//! assert_eq!(forward.value().to_bits(), backward.value().to_bits());
//! ```

use rayon::prelude::*;

/// Limbs of 32 bits from 2^−1074 up: 2098 bits of range and some headroom.
pub const LIMBS: usize = 68;

/// The exponent of the lowest limb's lowest bit.
const LOWEST: i32 = -1074;

/// Terms between carry propagations: each adds less than 2^32 to a limb in
/// magnitude, so `i64` limbs cannot overflow before 2^30 of them.
const TERMS_BETWEEN_CARRIES: u32 = 1 << 30;

/// An exact sum of doubles: every term is added exactly into fixed-point
/// limbs, so any order or grouping of the same terms gives the same sum.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExactSum {
    /// Signed limbs, limb `k` worth `2^(32k − 1074)`; not carried.
    limbs: [i64; LIMBS],
    /// Terms added since the last carry propagation.
    pending: u32,
    /// Non-finite terms: NaN seen, +∞ seen, −∞ seen.
    nan: bool,
    plus_infinity: bool,
    minus_infinity: bool,
}

impl Default for ExactSum {
    fn default() -> Self {
        Self::new()
    }
}

impl ExactSum {
    /// The empty sum (zero).
    pub fn new() -> Self {
        Self { limbs: [0; LIMBS], pending: 0, nan: false, plus_infinity: false, minus_infinity: false }
    }

    /// The sum of `terms`.
    pub fn of(terms: impl IntoIterator<Item = f64>) -> Self {
        let mut sum = Self::new();
        for x in terms {
            sum.add(x);
        }
        sum
    }

    /// Adds `x` exactly.
    #[inline]
    pub fn add(&mut self, x: f64) {
        let bits = x.to_bits();
        let biased = ((bits >> 52) & 0x7ff) as i32;
        if biased == 0x7ff {
            if x.is_nan() {
                self.nan = true;
            } else if x > 0.0 {
                self.plus_infinity = true;
            } else {
                self.minus_infinity = true;
            }
            return;
        }
        let fraction = bits & ((1u64 << 52) - 1);
        let (mantissa, shift) =
            if biased == 0 { (fraction, 0) } else { (fraction | (1u64 << 52), (biased - 1) as u32) };
        if mantissa == 0 {
            return;
        }
        // x = mantissa · 2^(shift − 1074): the mantissa's bits start at bit `shift`.
        let (limb, offset) = ((shift / 32) as usize, shift % 32);
        let wide = (mantissa as u128) << offset;
        let negative = bits >> 63 == 1;
        for k in 0..3 {
            let part = ((wide >> (32 * k)) & 0xffff_ffff) as i64;
            if part != 0 {
                self.limbs[limb + k] += if negative { -part } else { part };
            }
        }
        self.pending += 1;
        if self.pending >= TERMS_BETWEEN_CARRIES {
            self.carry();
        }
    }

    /// Adds the terms of another sum.
    pub fn merge(&mut self, other: &ExactSum) {
        let mut other = other.clone();
        other.carry();
        self.carry();
        for (a, b) in self.limbs.iter_mut().zip(other.limbs) {
            *a += b;
        }
        self.pending = 1;
        self.nan |= other.nan;
        self.plus_infinity |= other.plus_infinity;
        self.minus_infinity |= other.minus_infinity;
        self.carry();
    }

    /// Propagates carries: every limb but the top one into `[0, 2^32)`.
    fn carry(&mut self) {
        if self.pending == 0 {
            return;
        }
        let mut carry = 0i64;
        for limb in self.limbs.iter_mut().take(LIMBS - 1) {
            let v = *limb + carry;
            *limb = v & 0xffff_ffff;
            carry = v >> 32;
        }
        self.limbs[LIMBS - 1] += carry;
        self.pending = 0;
    }

    /// The exact sum rounded to the nearest double (ties to even; a zero sum
    /// is +0); ±∞ where it overflows, NaN where a term was NaN or both infinities were added.
    pub fn value(&self) -> f64 {
        if self.nan || (self.plus_infinity && self.minus_infinity) {
            return f64::NAN;
        }
        if self.plus_infinity {
            return f64::INFINITY;
        }
        if self.minus_infinity {
            return f64::NEG_INFINITY;
        }
        let mut sum = self.clone();
        sum.carry();
        let negative = sum.limbs[LIMBS - 1] < 0;
        if negative {
            // The magnitude, limb by limb: the two's complement of the limbs.
            for limb in sum.limbs.iter_mut() {
                *limb = -*limb;
            }
            sum.pending = 1;
            sum.carry();
        }
        let Some(top) = sum.limbs.iter().rposition(|&l| l != 0) else {
            return 0.0;
        };
        // The top three limbs (at least 65 significant bits) and a sticky bit
        // for everything below: one correctly rounded conversion.
        let low = top.saturating_sub(2);
        let mut wide = 0u128;
        for k in (low..=top).rev() {
            wide = (wide << 32) | sum.limbs[k] as u128;
        }
        if sum.limbs[..low].iter().any(|&l| l != 0) {
            wide |= 1;
        }
        let magnitude = scale(wide as f64, 32 * low as i32 + LOWEST);
        if negative { -magnitude } else { magnitude }
    }

    /// The carried limbs, the form a sum travels in between ranks.
    pub fn limbs(&self) -> [i64; LIMBS] {
        let mut sum = self.clone();
        sum.carry();
        sum.limbs
    }

    /// Whether a term was NaN, +∞ and −∞, in that order: the non-finite state
    /// that travels with the limbs.
    pub fn non_finite(&self) -> [bool; 3] {
        [self.nan, self.plus_infinity, self.minus_infinity]
    }

    /// A sum from its limbs and non-finite flags (as [`limbs`](Self::limbs)
    /// and [`non_finite`](Self::non_finite) give them).
    pub fn from_parts(limbs: [i64; LIMBS], non_finite: [bool; 3]) -> Self {
        let [nan, plus_infinity, minus_infinity] = non_finite;
        Self { limbs, pending: 1, nan, plus_infinity, minus_infinity }
    }
}

/// The exact sum of a parallel iterator's terms: the same bits for any
/// number of threads, since any grouping gives the same limbs.
pub fn par_exact_sum(terms: impl ParallelIterator<Item = f64>) -> ExactSum {
    terms
        .fold(ExactSum::new, |mut sum, x| {
            sum.add(x);
            sum
        })
        .reduce(ExactSum::new, |mut a, b| {
            a.merge(&b);
            a
        })
}

/// `x · 2^e` for `x ≥ 1` and `−1074 ≤ e ≤ 1023`: exact unless the result
/// overflows, or is subnormal (then rounded once).
fn scale(x: f64, e: i32) -> f64 {
    let power = |e: i32| f64::from_bits(((e + 1023) as u64) << 52);
    if e < -1022 {
        // x · 2^(e + 1022) stays normal and exact; the last factor rounds once.
        x * power(e + 1022) * power(-1022)
    } else {
        x * power(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The exact sum of doubles by big rationals: i128 is enough for terms of
    /// similar exponent, checked here with terms that are integers times 2^−40.
    fn reference(terms: &[i64]) -> f64 {
        let total: i128 = terms.iter().map(|&t| t as i128).sum();
        total as f64 / 2f64.powi(40)
    }

    #[test]
    fn sums_are_exact_and_correctly_rounded() {
        assert_eq!(ExactSum::of([1e16, 1.0, -1e16]).value(), 1.0);
        assert_eq!(ExactSum::of([0.1, 0.2]).value(), 0.1 + 0.2); // one rounding, as IEEE
        assert_eq!(ExactSum::of([1.0, 2f64.powi(-53)]).value(), 1.0); // a tie rounds to even
        assert_eq!(ExactSum::of([1.0, 2f64.powi(-53), 2f64.powi(-100)]).value(), 1.0 + f64::EPSILON);
        assert_eq!(ExactSum::of([-3.5, 1.25]).value(), -2.25);
        assert_eq!(ExactSum::of([f64::MAX, -f64::MAX, 5e-324]).value(), 5e-324);
        assert_eq!(ExactSum::of([5e-324, 5e-324]).value(), 1e-323);
        assert_eq!(ExactSum::of([f64::MAX, f64::MAX]).value(), f64::INFINITY);
        assert_eq!(ExactSum::of([f64::MIN_POSITIVE, -5e-324]).value(), f64::MIN_POSITIVE - 5e-324);
        assert_eq!(ExactSum::new().value(), 0.0);
        assert!(ExactSum::of([1.0, f64::NAN]).value().is_nan());
        assert!(ExactSum::of([f64::INFINITY, f64::NEG_INFINITY]).value().is_nan());
        assert_eq!(ExactSum::of([f64::NEG_INFINITY, 1.0]).value(), f64::NEG_INFINITY);
    }

    #[test]
    fn many_terms_carry_without_overflow() {
        let mut sum = ExactSum::new();
        for _ in 0..100_000 {
            sum.add(f64::MAX / 1e6);
            sum.add(-f64::MAX / 1e6);
            sum.add(0.75);
        }
        assert_eq!(sum.value(), 75_000.0);
    }

    proptest! {
        #[test]
        fn any_order_and_grouping_gives_the_exact_sum(
            terms in prop::collection::vec(-(1i64 << 50)..(1i64 << 50), 0..200),
            split in 0usize..200,
            seed in any::<u64>(),
        ) {
            let values: Vec<f64> = terms.iter().map(|&t| t as f64 / 2f64.powi(40)).collect();
            let whole = ExactSum::of(values.iter().copied());
            prop_assert_eq!(whole.value(), reference(&terms));
            // Another order, in two merged parts.
            let mut shuffled = values.clone();
            let n = shuffled.len();
            let mut state = seed | 1;
            for i in (1..n).rev() {
                state ^= state << 13; state ^= state >> 7; state ^= state << 17;
                shuffled.swap(i, (state % (i as u64 + 1)) as usize);
            }
            let cut = split.min(n);
            let mut left = ExactSum::of(shuffled[..cut].iter().copied());
            let right = ExactSum::of(shuffled[cut..].iter().copied());
            left.merge(&right);
            prop_assert_eq!(left.value().to_bits(), whole.value().to_bits());
            let travelled = ExactSum::from_parts(left.limbs(), left.non_finite());
            prop_assert_eq!(travelled.value().to_bits(), whole.value().to_bits());
        }

        #[test]
        fn wide_ranges_match_a_two_sum_reference(a in any::<f64>(), b in any::<f64>()) {
            prop_assume!(a.is_finite() && b.is_finite());
            // Two terms: the exact sum rounded once is the IEEE sum (a zero sum is +0).
            prop_assert_eq!(ExactSum::of([a, b]).value().to_bits(), ((a + b) + 0.0).to_bits());
        }
    }
}
