//! A parallel, stable least-significant-digit radix sort of particle indices by
//! a 32-bit key (their cell code).
//!
//! Stability makes the result unique — ascending key, ties in index order — so
//! it is the same for any number of threads.

use rayon::prelude::*;

const DIGIT_BITS: u32 = 11;
const BUCKETS: usize = 1 << DIGIT_BITS;
/// Below this many elements one thread sorts alone.
const PARALLEL_THRESHOLD: usize = 1 << 15;

/// Reusable buffers for [`sort_by_key`].
#[derive(Clone, Debug, Default)]
pub(crate) struct RadixSorter {
    keys: Vec<u32>,
    scratch_keys: Vec<u32>,
    scratch_order: Vec<u32>,
    histograms: Vec<[u32; BUCKETS]>,
}

/// A slice written at disjoint positions by several threads (the radix
/// scatter here, the cell tables of the searches).
#[derive(Clone, Copy)]
pub(super) struct Shared(pub(super) *mut u32);
// SAFETY: used only where every position is written by exactly one thread.
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

impl Shared {
    /// Element `i` (a method, so that closures capture the wrapper whole).
    #[inline(always)]
    pub(super) fn at(&self, i: usize) -> *mut u32 {
        self.0.wrapping_add(i)
    }
}

impl RadixSorter {
    /// Writes into `order` the indices `0..keys.len()` sorted by `keys[i]`
    /// (stable), and returns the keys in that order. `max_key` bounds the keys.
    pub fn sort(&mut self, keys: &[u32], max_key: u32, order: &mut Vec<u32>) -> &[u32] {
        let n = keys.len();
        order.clear();
        order.par_extend((0..n as u32).into_par_iter());
        self.keys.clear();
        self.keys.extend_from_slice(keys);
        self.scratch_keys.resize(n, 0);
        self.scratch_order.resize(n, 0);
        let bits = 32 - max_key.leading_zeros();
        let passes = bits.div_ceil(DIGIT_BITS);
        let chunks = if n < PARALLEL_THRESHOLD { 1 } else { rayon::current_num_threads().max(1) * 4 };
        let chunk = n.div_ceil(chunks).max(1);
        self.histograms.resize(n.div_ceil(chunk), [0; BUCKETS]);
        for pass in 0..passes {
            let shift = pass * DIGIT_BITS;
            let digit = |k: u32| ((k >> shift) as usize) & (BUCKETS - 1);
            // Histogram per chunk.
            self.histograms.par_iter_mut().zip(self.keys.par_chunks(chunk)).for_each(|(h, ks)| {
                h.fill(0);
                for &k in ks {
                    h[digit(k)] += 1;
                }
            });
            // Exclusive prefix over (digit, chunk): where each chunk writes each digit.
            let mut total = 0u32;
            for b in 0..BUCKETS {
                for h in self.histograms.iter_mut() {
                    let c = h[b];
                    h[b] = total;
                    total += c;
                }
            }
            let (dst_keys, dst_order) =
                (Shared(self.scratch_keys.as_mut_ptr()), Shared(self.scratch_order.as_mut_ptr()));
            self.histograms.par_iter_mut().zip(self.keys.par_chunks(chunk).zip(order.par_chunks(chunk))).for_each(
                |(h, (ks, os))| {
                    let (dk, dor) = (dst_keys, dst_order);
                    for (&k, &o) in ks.iter().zip(os) {
                        let d = digit(k);
                        let at = h[d] as usize;
                        h[d] += 1;
                        // SAFETY: the prefix sums give every element its own
                        // position below n, written by this chunk only.
                        unsafe {
                            *dk.0.add(at) = k;
                            *dor.0.add(at) = o;
                        }
                    }
                },
            );
            std::mem::swap(&mut self.keys, &mut self.scratch_keys);
            std::mem::swap(order, &mut self.scratch_order);
        }
        &self.keys
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sorts_stably_whatever_the_size() {
        for n in [0usize, 1, 7, 1000, 100_000] {
            let keys: Vec<u32> = (0..n as u64).map(|i| ((i * 2654435761) % 5000) as u32).collect();
            let mut order = Vec::new();
            let mut sorter = RadixSorter::default();
            let sorted = sorter.sort(&keys, 4999, &mut order).to_vec();
            let mut expect: Vec<u32> = (0..n as u32).collect();
            expect.sort_by_key(|&i| (keys[i as usize], i));
            assert_eq!(order, expect, "n = {n}");
            assert_eq!(sorted, expect.iter().map(|&i| keys[i as usize]).collect::<Vec<_>>());
        }
        // Keys of the full 32 bits.
        let keys = vec![u32::MAX, 0, 1 << 31, 5];
        let mut order = Vec::new();
        RadixSorter::default().sort(&keys, u32::MAX, &mut order);
        assert_eq!(order, vec![1, 3, 2, 0]);
    }
}
