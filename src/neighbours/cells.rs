//! The uniform cells shared by the cell-based methods: geometry, cell
//! coordinates, the z-order (Morton) code of a cell, and the adjacent cells of a
//! cell with the periodic shift that separates a query from each.

use crate::domain::Domain;
use crate::math::Vector;
use rayon::prelude::*;

/// Most cells per particle of a dense cell table before open-axis cells are
/// widened to bound memory.
const MAX_CELLS_PER_PARTICLE: usize = 4;

/// Most cells along an axis (its Morton table has one entry a cell).
const MAX_CELLS_PER_AXIS: usize = 1 << 20;

/// One adjacent cell coordinate along an axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Neighbour {
    /// The cell coordinate.
    pub coord: usize,
    /// Subtracted from `x − x_j` along this axis: 0, or ±L across a periodic face.
    pub shift: f64,
    /// The axis is periodic with fewer than four cells: one cell may be adjacent
    /// on both sides, so the minimum image decides, not a shift.
    pub minimum_image: bool,
}

/// Cells at least `h` wide over the box (periodic axes) or the particles'
/// bounding box (open axes), numbered along a z-order curve.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CellGrid<const D: usize> {
    origin: Vector<D>,
    inverse_size: Vector<D>,
    size: Vector<D>,
    dims: [usize; D],
    periodic: [bool; D],
    length: Vector<D>,
    /// `spread[k][c]`: the bits of coordinate `c` along axis `k` placed in the code.
    spread: [Vec<u32>; D],
    code_space: usize,
}

impl<const D: usize> CellGrid<D> {
    /// Cells for `n` particles within `bounds` (their bounding box) with search
    /// radius `radius` in `domain`.
    ///
    /// Cells are a hair wider than the radius (a relative 1e-9), so that the
    /// rounding of a cell index, which can misplace only a point within ~1e-10
    /// cells of a face, never separates a pair closer than the radius by two cells.
    /// On open axes the cells sit on a fixed lattice of their width (the origin
    /// is a whole number of cells), so the grid, and with it the particles'
    /// order, is a function of the positions alone and stays the same while
    /// they move within their cells.
    ///
    /// The number of codes is bounded by a few per particle, for an index
    /// with a slot per code (a dense table).
    pub fn new(n: usize, bounds: (Vector<D>, Vector<D>), domain: &Domain<D>, radius: f64) -> Self {
        Self::with_limit(n, bounds, domain, radius, (MAX_CELLS_PER_PARTICLE * n).max(4096) << D)
    }

    /// [`new`](Self::new) for an index that stores the occupied cells only:
    /// the codes are bounded by their 32 bits (and [`MAX_CELLS_PER_AXIS`]),
    /// not by the particles, so a small radius keeps small cells where the
    /// particles spread over a box many radii wide (a dense core in an
    /// expanding envelope).
    pub fn sparse(n: usize, bounds: (Vector<D>, Vector<D>), domain: &Domain<D>, radius: f64) -> Self {
        Self::with_limit(n, bounds, domain, radius, u32::MAX as usize)
    }

    fn with_limit(n: usize, bounds: (Vector<D>, Vector<D>), domain: &Domain<D>, radius: f64, limit: usize) -> Self {
        let periodic = domain.periodic();
        let (mut lo, mut hi) = (domain.min(), domain.max());
        for k in 0..D {
            if !periodic[k] && n > 0 {
                lo[k] = bounds.0[k];
                hi[k] = bounds.1[k];
            }
        }
        let width = radius * (1.0 + 1e-9);
        let mut origin = lo;
        let mut size = Vector::splat(width);
        let mut dims = [1usize; D];
        let mut scale = 1.0;
        loop {
            for k in 0..D {
                let extent = hi[k] - lo[k];
                if periodic[k] {
                    // Whole cells across the box: a periodic image of a face is a face.
                    dims[k] = ((extent / (width * scale)).floor().min(1e15) as usize).max(1);
                    size[k] = extent / dims[k] as f64;
                } else {
                    size[k] = width * scale;
                    let first = (lo[k] / size[k]).floor();
                    origin[k] = first * size[k];
                    dims[k] = (((hi[k] - origin[k]) / size[k]).floor().clamp(0.0, 1e15) as usize) + 1;
                }
            }
            let space = dims.iter().try_fold(1usize, |a, &d| {
                let d = d.checked_next_power_of_two().filter(|&d| d <= MAX_CELLS_PER_AXIS)?;
                a.checked_mul(d)
            });
            // Too many cells for memory or a 32-bit code: wider cells are still
            // correct (at least h wide), they only bring more candidates.
            match space {
                Some(s) if s <= limit && s <= u32::MAX as usize => break,
                _ => scale *= 2.0,
            }
        }
        let spread = morton_spread(dims);
        let code_space = dims.iter().map(|d| d.next_power_of_two()).product();
        Self {
            origin,
            inverse_size: size.map(|s| 1.0 / s),
            size,
            dims,
            periodic,
            length: domain.length(),
            spread,
            code_space,
        }
    }

    /// The number of codes (`cell code < code_space()`); codes of a
    /// non-power-of-two grid have gaps.
    pub fn code_space(&self) -> usize {
        self.code_space
    }

    /// The cells per axis.
    #[cfg(test)]
    pub fn dims(&self) -> [usize; D] {
        self.dims
    }

    /// The lower corner of the first cell.
    pub fn origin(&self) -> Vector<D> {
        self.origin
    }

    /// The extent covered by the cells per axis.
    pub fn extent(&self) -> Vector<D> {
        Vector::from_fn(|k| self.size[k] * self.dims[k] as f64)
    }

    /// The cell coordinates of a point, clamped into the grid.
    #[inline(always)]
    pub fn coords(&self, x: Vector<D>) -> [usize; D] {
        // `as usize` truncates towards zero (floor for the non-negative values
        // here) and saturates: negative rounding noise becomes cell 0.
        std::array::from_fn(|k| (((x[k] - self.origin[k]) * self.inverse_size[k]) as usize).min(self.dims[k] - 1))
    }

    /// The z-order code of the cell at `coords`.
    #[inline(always)]
    pub fn code(&self, coords: [usize; D]) -> u32 {
        self.spread.iter().zip(coords).fold(0, |code, (spread, c)| code | spread[c])
    }

    /// The code of the cell holding `x`.
    #[inline(always)]
    pub fn code_of(&self, x: Vector<D>) -> u32 {
        self.code(self.coords(x))
    }

    /// The adjacent coordinates of `c` along axis `k`, the cell itself included,
    /// each once, with their shifts. Returns how many were written.
    #[inline]
    pub fn adjacent(&self, k: usize, c: usize, out: &mut [Neighbour; 3]) -> usize {
        let d = self.dims[k];
        let plain = |coord| Neighbour { coord, shift: 0.0, minimum_image: false };
        if self.periodic[k] {
            if d <= 3 {
                for (i, slot) in out.iter_mut().enumerate().take(d) {
                    *slot = Neighbour { coord: i, shift: 0.0, minimum_image: true };
                }
                return d;
            }
            let l = self.length[k];
            out[0] = if c == 0 { Neighbour { coord: d - 1, shift: -l, minimum_image: false } } else { plain(c - 1) };
            out[1] = plain(c);
            out[2] = if c == d - 1 { Neighbour { coord: 0, shift: l, minimum_image: false } } else { plain(c + 1) };
            3
        } else {
            let mut n = 0;
            for coord in c.saturating_sub(1)..(c + 2).min(d) {
                out[n] = plain(coord);
                n += 1;
            }
            n
        }
    }

    /// Calls `f(code, shift, minimum_image, gap²)` for every cell adjacent to
    /// the cell of `x` (itself included), each once, x fastest. `gap²` is a
    /// lower bound of the squared distance from `x` to any point of the cell
    /// (0 on axes of the minimum image): a query narrower than the cells may
    /// skip the cells it does not reach. The bound is a millionth of a cell
    /// short of the true gap per axis, beyond the rounding that may misplace a
    /// point by ~1e-10 cells.
    #[inline]
    pub fn for_each_adjacent(&self, x: Vector<D>, mut f: impl FnMut(u32, Vector<D>, bool, f64)) {
        let home = self.coords(x);
        let mut axes = [[Neighbour { coord: 0, shift: 0.0, minimum_image: false }; 3]; D];
        let mut gaps = [[0.0f64; 3]; D];
        let mut counts = [0usize; D];
        for k in 0..D {
            counts[k] = self.adjacent(k, home[k], &mut axes[k]);
            if axes[k][0].minimum_image {
                continue;
            }
            // Where x sits in its cell, in cells.
            let t = (x[k] - self.origin[k]) * self.inverse_size[k] - home[k] as f64;
            let below = (t - 1e-6).max(0.0) * self.size[k];
            let above = (1.0 - t - 1e-6).max(0.0) * self.size[k];
            for a in 0..counts[k] {
                let n = axes[k][a];
                // A periodic axis's wrapped neighbour lies below if its shift is negative.
                let side = if n.shift != 0.0 { n.shift } else { n.coord as f64 - home[k] as f64 };
                gaps[k][a] = if side < 0.0 {
                    below * below
                } else if side > 0.0 {
                    above * above
                } else {
                    0.0
                };
            }
        }
        // An odometer over the per-axis choices, x fastest (no divisions).
        let mut digit = [0usize; D];
        loop {
            let mut code = 0;
            let mut shift = Vector::zeros();
            let mut minimum_image = false;
            let mut gap = 0.0;
            for k in 0..D {
                let n = axes[k][digit[k]];
                code |= self.spread[k][n.coord];
                shift[k] = n.shift;
                minimum_image |= n.minimum_image;
                gap += gaps[k][digit[k]];
            }
            f(code, shift, minimum_image, gap);
            let mut k = 0;
            loop {
                digit[k] += 1;
                if digit[k] < counts[k] {
                    break;
                }
                digit[k] = 0;
                k += 1;
                if k == D {
                    return;
                }
            }
        }
    }
}

/// For each axis, the placement of a coordinate's bits in the cell code: bit
/// levels are interleaved across the axes that still have bits at that level,
/// so the code space is the product of the per-axis powers of two (at most 2^D
/// times the number of cells, even for elongated grids).
fn morton_spread<const D: usize>(dims: [usize; D]) -> [Vec<u32>; D] {
    let bits: [u32; D] = std::array::from_fn(|k| dims[k].next_power_of_two().trailing_zeros());
    // position[k][level]: the code bit that carries bit `level` of axis k.
    let mut position = [[0u32; 32]; D];
    let mut next = 0;
    for level in 0..32 {
        for k in 0..D {
            if level < bits[k] {
                position[k][level as usize] = next;
                next += 1;
            }
        }
    }
    std::array::from_fn(|k| {
        (0..dims[k])
            .map(|c| {
                (0..bits[k]).filter(|&level| c >> level & 1 == 1).map(|level| 1u32 << position[k][level as usize]).sum()
            })
            .collect()
    })
}

/// The component-wise bounding box of `positions` (infinite bounds when empty).
pub(crate) fn bounding_box<const D: usize>(positions: &[Vector<D>]) -> (Vector<D>, Vector<D>) {
    let empty = || (Vector::splat(f64::INFINITY), Vector::splat(f64::NEG_INFINITY));
    positions
        .par_iter()
        .fold(empty, |(lo, hi), x| (Vector::from_fn(|k| lo[k].min(x[k])), Vector::from_fn(|k| hi[k].max(x[k]))))
        .reduce(empty, |(a, b), (c, d)| (Vector::from_fn(|k| a[k].min(c[k])), Vector::from_fn(|k| b[k].max(d[k]))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_codes_are_distinct_and_follow_the_z_curve() {
        let spread = morton_spread([4usize, 4]);
        let code = |x: usize, y: usize| spread[0][x] | spread[1][y];
        assert_eq!([code(0, 0), code(1, 0), code(0, 1), code(1, 1), code(2, 0)], [0, 1, 2, 3, 4]);
        // Elongated grid: codes stay within the product of powers of two.
        let dims = [40usize, 3, 5];
        let spread = morton_spread(dims);
        let mut seen = std::collections::HashSet::new();
        for x in 0..40 {
            for y in 0..3 {
                for z in 0..5 {
                    let c = spread[0][x] | spread[1][y] | spread[2][z];
                    assert!((c as usize) < 64 * 4 * 8);
                    assert!(seen.insert(c));
                }
            }
        }
    }

    /// Two particles 1 000 radii apart: a dense table widens its cells to
    /// bound its slots; the sparse grid keeps them at the radius.
    #[test]
    fn sparse_cells_stay_at_the_radius_where_dense_ones_widen() {
        let domain = Domain::<3>::open_cube(1.0).unwrap();
        let positions = vec![Vector::splat(0.5), Vector::splat(1000.5)];
        let bounds = bounding_box(&positions);
        let dense = CellGrid::new(positions.len(), bounds, &domain, 1.0);
        let sparse = CellGrid::sparse(positions.len(), bounds, &domain, 1.0);
        assert!(dense.dims().iter().all(|&d| d <= 32), "dense {:?}", dense.dims());
        assert_eq!(sparse.dims(), [1001; 3]);
        // Along one axis the Morton table bounds the cells, not the code.
        let line = vec![Vector::new([0.0, 0.0, 0.0]), Vector::new([1e7, 0.0, 0.0])];
        let sparse = CellGrid::sparse(line.len(), bounding_box(&line), &domain, 1.0);
        assert!(sparse.dims()[0] <= MAX_CELLS_PER_AXIS, "{:?}", sparse.dims());
    }

    #[test]
    fn adjacent_cells_wrap_with_shifts() {
        let domain = Domain::<2>::new(Vector::zeros(), Vector::new([1.0, 1.0]), [true, false]).unwrap();
        let positions = vec![Vector::new([0.5, 0.0]), Vector::new([0.5, 0.95])];
        let grid = CellGrid::new(positions.len(), bounding_box(&positions), &domain, 0.1);
        assert_eq!(grid.dims(), [9, 10]);
        let mut out = [Neighbour { coord: 0, shift: 0.0, minimum_image: false }; 3];
        assert_eq!(grid.adjacent(0, 0, &mut out), 3);
        assert_eq!((out[0].coord, out[0].shift), (8, -1.0));
        assert_eq!(grid.adjacent(1, 0, &mut out), 2);
        // The cells a query of radius `reach` at `x` may find neighbours in.
        let count = |x: [f64; 2], reach: f64| {
            let mut count = 0;
            grid.for_each_adjacent(Vector::new(x), |_, _, _, gap| count += (gap < reach * reach) as usize);
            count
        };
        // Every adjacent cell, then those a query of the cells' width reaches (not the far corners).
        assert_eq!(count([0.05, 0.0], 1.0), 6);
        assert_eq!(count([0.05, 0.0], 0.1), 4);
        // A narrower reach away from the faces: its own cell alone.
        assert_eq!(count([0.05, 0.05], 0.02), 1);
        // Near the periodic face: the wrapped cell too.
        assert_eq!(count([0.005, 0.05], 0.02), 2);
        // Near the upper face of an open axis: the cell above.
        assert_eq!(count([0.05, 0.095], 0.02), 2);
        // Near a corner: the three cells around it.
        assert_eq!(count([0.005, 0.095], 0.02), 4);
        // A corner cell beyond the reach though both its faces are within it.
        assert_eq!(count([0.005, 0.095], 0.0055), 3);
    }
}
