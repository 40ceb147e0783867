//! Typed values to and from the bytes of a message: little-endian, fixed size
//! per value, so a message means the same on every machine.

use crate::math::Vector;

/// A value with a fixed-size byte form.
pub trait Wire: Copy {
    /// Bytes per value.
    const SIZE: usize;
    /// Appends the bytes of `self`.
    fn put(&self, out: &mut Vec<u8>);
    /// The value from its `SIZE` bytes.
    fn get(bytes: &[u8]) -> Self;
}

macro_rules! wire_number {
    ($($t:ty),*) => {$(
        impl Wire for $t {
            const SIZE: usize = std::mem::size_of::<$t>();
            #[inline]
            fn put(&self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            #[inline]
            fn get(bytes: &[u8]) -> Self {
                let mut b = [0u8; std::mem::size_of::<$t>()];
                b.copy_from_slice(&bytes[..Self::SIZE]);
                <$t>::from_le_bytes(b)
            }
        }
    )*};
}
wire_number!(u8, u32, u64, i64, f64);

impl Wire for bool {
    const SIZE: usize = 1;
    fn put(&self, out: &mut Vec<u8>) {
        out.push(u8::from(*self));
    }
    fn get(bytes: &[u8]) -> Self {
        bytes[0] != 0
    }
}

impl<const D: usize> Wire for Vector<D> {
    const SIZE: usize = 8 * D;
    fn put(&self, out: &mut Vec<u8>) {
        for x in self.0 {
            x.put(out);
        }
    }
    fn get(bytes: &[u8]) -> Self {
        Vector::from_fn(|k| f64::get(&bytes[8 * k..]))
    }
}

/// The bytes of `values`.
pub fn encode<T: Wire>(values: &[T]) -> Vec<u8> {
    let mut out = Vec::with_capacity(values.len() * T::SIZE);
    for v in values {
        v.put(&mut out);
    }
    out
}

/// The values of `bytes` (whose length is a multiple of `T::SIZE`).
pub fn decode<T: Wire>(bytes: &[u8]) -> Vec<T> {
    bytes.chunks_exact(T::SIZE).map(T::get).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip() {
        let v = [Vector::new([1.5, -0.0, f64::MIN_POSITIVE])];
        assert_eq!(decode::<Vector<3>>(&encode(&v)), v);
        assert_eq!(decode::<u64>(&encode(&[u64::MAX, 7])), [u64::MAX, 7]);
        assert_eq!(decode::<bool>(&encode(&[true, false])), [true, false]);
        assert_eq!(encode(&[1u32]), [1, 0, 0, 0]);
        let nan = decode::<f64>(&encode(&[f64::NAN]))[0];
        assert!(nan.is_nan());
    }
}
