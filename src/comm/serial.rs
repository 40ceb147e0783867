//! One rank: the default build, where every collective returns its input.

use super::Communicator;

/// The communicator of a run on one rank.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Serial;

impl Communicator for Serial {
    fn rank(&self) -> usize {
        0
    }

    fn size(&self) -> usize {
        1
    }

    fn all_to_all(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        assert_eq!(send.len(), 1, "one message per rank");
        send
    }

    fn all_reduce_sum_u64(&self, _values: &mut [u64]) {}

    fn all_reduce_max_f64(&self, _values: &mut [f64]) {}

    fn all_reduce_exact(&self, _sums: &mut [super::ExactSum]) {}
}
