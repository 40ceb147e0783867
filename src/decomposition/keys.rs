//! The global cell grid of a decomposition and its z-order (Morton) keys.
//!
//! The grid depends on the box and a cell width only, never on the number of
//! ranks or on where particles are: every rank, and every run of the same
//! scene on any number of ranks, numbers the cells alike.

use super::DecompositionError;
use crate::domain::Domain;
use crate::math::Vector;

/// Cells at least `width` wide over the box, numbered along the z-order curve.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyGrid<const D: usize> {
    origin: Vector<D>,
    size: Vector<D>,
    inverse_size: Vector<D>,
    dims: [u64; D],
    periodic: [bool; D],
    /// `spread[k][byte][v]`: the key bits of value `v` of byte `byte` of the
    /// coordinate along axis `k`.
    spread: Box<[[[u64; 256]; 8]; D]>,
}

impl<const D: usize> KeyGrid<D> {
    /// The grid over `domain` with cells at least `width` wide (a hair wider,
    /// relatively 1e-9, so that rounding never puts two points closer than
    /// `width` two cells apart). Long axes get wider cells so that a key fits
    /// 63 bits.
    pub fn new(domain: &Domain<D>, width: f64) -> Result<Self, DecompositionError> {
        if !(width.is_finite() && width > 0.0) {
            return Err(DecompositionError::CellWidth(width));
        }
        let max_bits = 63 / D as u32;
        let width = width * (1.0 + 1e-9);
        let length = domain.length();
        let dims: [u64; D] = std::array::from_fn(|k| {
            let cells = (length[k] / width).floor();
            if cells >= (1u64 << max_bits) as f64 { 1u64 << max_bits } else { (cells as u64).max(1) }
        });
        let size = Vector::from_fn(|k| length[k] / dims[k] as f64);
        let bits: [u32; D] = std::array::from_fn(|k| 64 - (dims[k] - 1).leading_zeros());
        // Bit `level` of each axis that still has bits at that level, in turn.
        let mut position = [[0u32; 64]; D];
        let mut next = 0;
        for level in 0..64u32 {
            for k in 0..D {
                if level < bits[k] {
                    position[k][level as usize] = next;
                    next += 1;
                }
            }
        }
        let mut spread = Box::new([[[0u64; 256]; 8]; D]);
        for k in 0..D {
            for byte in 0..8 {
                for v in 0..256usize {
                    let mut key = 0u64;
                    for bit in 0..8 {
                        let level = 8 * byte + bit;
                        if v >> bit & 1 == 1 && (level as u32) < bits[k] {
                            key |= 1 << position[k][level];
                        }
                    }
                    spread[k][byte][v] = key;
                }
            }
        }
        Ok(Self {
            origin: domain.min(),
            size,
            inverse_size: size.map(|s| 1.0 / s),
            dims,
            periodic: domain.periodic(),
            spread,
        })
    }

    /// The cells per axis.
    pub fn dims(&self) -> [u64; D] {
        self.dims
    }

    /// The cell size per axis (m), at least the width asked for unless an axis
    /// is shorter than it (then one cell spans the axis).
    pub fn cell_size(&self) -> Vector<D> {
        self.size
    }

    /// The layers of adjacent cells that hold every point within `reach` of
    /// a cell's points.
    pub fn layers(&self, reach: f64) -> u64 {
        let smallest = self.size.0.iter().copied().fold(f64::INFINITY, f64::min);
        ((reach * (1.0 + 1e-9) / smallest).ceil() as u64).max(1)
    }

    /// The cell of `x`, clamped into the grid (a point outside an open box
    /// belongs to the nearest cell).
    #[inline]
    pub fn coords(&self, x: Vector<D>) -> [u64; D] {
        std::array::from_fn(|k| {
            let c = ((x[k] - self.origin[k]) * self.inverse_size[k]).floor();
            if c.is_nan() || c < 0.0 { 0 } else { (c as u64).min(self.dims[k] - 1) }
        })
    }

    /// The z-order key of the cell at `coords`.
    #[inline]
    pub fn key(&self, coords: [u64; D]) -> u64 {
        let mut key = 0;
        for (k, &c) in coords.iter().enumerate() {
            for (byte, table) in self.spread[k].iter().enumerate() {
                let v = (c >> (8 * byte)) & 0xff;
                if v != 0 {
                    key |= table[v as usize];
                }
            }
        }
        key
    }

    /// The key of the cell of `x`.
    #[inline]
    pub fn key_of(&self, x: Vector<D>) -> u64 {
        self.key(self.coords(x))
    }

    /// The keys of the cells within `layers` cells of `coords` on every axis
    /// (itself included), wrapped on periodic axes, each once, in increasing order.
    pub fn adjacent_keys(&self, coords: [u64; D], layers: u64, out: &mut Vec<u64>) {
        out.clear();
        let ranges: [Vec<u64>; D] = std::array::from_fn(|k| {
            let (c, d, n) = (coords[k] as i64, layers as i64, self.dims[k] as i64);
            let mut axis: Vec<u64> = if self.periodic[k] {
                (c - d..=c + d).map(|x| x.rem_euclid(n) as u64).collect()
            } else {
                ((c - d).max(0)..=(c + d).min(n - 1)).map(|x| x as u64).collect()
            };
            axis.sort_unstable();
            axis.dedup();
            axis
        });
        let mut digit = [0usize; D];
        loop {
            out.push(self.key(std::array::from_fn(|k| ranges[k][digit[k]])));
            let mut k = 0;
            loop {
                digit[k] += 1;
                if digit[k] < ranges[k].len() {
                    break;
                }
                digit[k] = 0;
                k += 1;
                if k == D {
                    out.sort_unstable();
                    return;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_distinct_and_follow_the_z_curve() {
        let domain = Domain::<2>::new(Vector::zeros(), Vector::new([4.0, 2.0]), [false, true]).unwrap();
        let grid = KeyGrid::new(&domain, 0.5).unwrap();
        assert_eq!(grid.dims(), [7, 3]); // 4/0.5 and 2/0.5 would be 8 and 4 cells, but cells are a hair wider
        let mut keys: Vec<u64> = (0..7).flat_map(|x| (0..3).map(move |y| [x, y])).map(|c| grid.key(c)).collect();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), 21);
        // x bits 0..3, y bits 0..2 interleave x0 y0 x1 y1 x2.
        assert_eq!(grid.key([1, 0]), 0b1);
        assert_eq!(grid.key([0, 1]), 0b10);
        assert_eq!(grid.key([2, 0]), 0b100);
        assert_eq!(grid.key([4, 2]), 0b10000 | 0b1000);
        assert_eq!(grid.coords(Vector::new([-1.0, 1.99])), [0, 2]);
        assert_eq!(grid.coords(Vector::new([9.0, f64::NAN])), [6, 0]);
    }

    #[test]
    fn adjacent_cells_wrap_on_periodic_axes_only() {
        let domain = Domain::<2>::new(Vector::zeros(), Vector::new([1.0, 1.0]), [true, false]).unwrap();
        let grid = KeyGrid::new(&domain, 0.25).unwrap();
        assert_eq!(grid.dims(), [3, 3]);
        let mut out = Vec::new();
        grid.adjacent_keys([0, 0], 1, &mut out);
        assert_eq!(out.len(), 6); // x wraps over all 3 columns, y is open: 2 rows
        grid.adjacent_keys([1, 1], 5, &mut out);
        assert_eq!(out.len(), 9); // each cell once
        let grid = KeyGrid::new(&domain, 0.1).unwrap();
        assert_eq!(grid.layers(0.1), 1);
        assert_eq!(grid.layers(0.25), 3);
        assert!(KeyGrid::new(&domain, 0.0).is_err());
        assert!(KeyGrid::new(&domain, f64::NAN).is_err());
    }
}
