//! A uniform cell list: the box is cut into cells at least `h` wide, particles
//! are sorted by cell with a counting sort, and each particle tests the
//! particles of its own and the adjacent cells.
//!
//! Cells are numbered with x varying fastest, so the three adjacent cells along
//! x are one contiguous run of sorted particles: a 3D query scans 9 runs, not 27
//! cells.

use super::SearchMethod;
use super::scan::{Run, filter_run};
use crate::domain::Domain;
use crate::math::Vector;
use rayon::prelude::*;
use std::ops::Range;

/// Most cells per particle on open axes, before cells are widened to bound memory.
const MAX_CELLS_PER_PARTICLE: usize = 4;

/// Up to two intervals of adjacent cells along one axis, each with its periodic
/// shift (`None`: take the minimum image).
type Adjacent = [Option<(Range<usize>, Option<f64>)>; 2];

/// The cell geometry: origin, cell size and counts per axis.
#[derive(Clone, Copy, Debug)]
struct Cells<const D: usize> {
    origin: Vector<D>,
    inverse_size: Vector<D>,
    dims: [usize; D],
    periodic: [bool; D],
}

impl<const D: usize> Cells<D> {
    /// Cells at least `radius` wide covering `positions` (open axes) or the box (periodic axes).
    fn new(positions: &[Vector<D>], domain: &Domain<D>, radius: f64) -> Self {
        let periodic = domain.periodic();
        let (mut lo, mut hi) = (domain.min(), domain.max());
        if (0..D).any(|k| !periodic[k]) && !positions.is_empty() {
            let (blo, bhi) = bounding_box(positions);
            for k in 0..D {
                if !periodic[k] {
                    lo[k] = blo[k];
                    hi[k] = bhi[k];
                }
            }
        }
        // A hair wider than the radius, so that a rounding error in a cell index
        // (within ~1e-10 cells of a face) can never separate a pair by two cells.
        let radius = radius * (1.0 + 1e-9);
        let mut size = Vector::splat(radius);
        let mut dims = [1usize; D];
        let limit = (MAX_CELLS_PER_PARTICLE * positions.len()).max(4096);
        loop {
            for k in 0..D {
                let extent = hi[k] - lo[k];
                if periodic[k] {
                    // Whole cells of at least `radius`: the periodic image of a cell boundary is a cell boundary.
                    dims[k] = ((extent / radius).floor() as usize).max(1);
                    size[k] = extent / dims[k] as f64;
                } else {
                    dims[k] = (extent / size[k]).floor() as usize + 1;
                }
            }
            let total = dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
            match total {
                Some(t) if t <= limit => break,
                // Widen the open-axis cells: still correct (cells ≥ h), just more candidates.
                _ if (0..D).any(|k| !periodic[k]) => {
                    for k in 0..D {
                        if !periodic[k] {
                            size[k] *= 2.0;
                        }
                    }
                }
                _ => break,
            }
        }
        Self { origin: lo, inverse_size: size.map(|s| 1.0 / s), dims, periodic }
    }

    fn count(&self) -> usize {
        self.dims.iter().product()
    }

    /// The cell coordinates of a point (clamped into the grid).
    #[inline]
    fn coords(&self, x: Vector<D>) -> [usize; D] {
        std::array::from_fn(|k| {
            let c = ((x[k] - self.origin[k]) * self.inverse_size[k]).floor();
            if c <= 0.0 { 0 } else { (c as usize).min(self.dims[k] - 1) }
        })
    }

    #[inline]
    fn flat(&self, coords: [usize; D]) -> usize {
        let mut index = 0;
        for k in (0..D).rev() {
            index = index * self.dims[k] + coords[k];
        }
        index
    }

    /// The cells adjacent to `c` along axis `k` (itself included, each once), as
    /// at most two intervals with the periodic shift of each: `+L` for cells
    /// reached across the upper face, `−L` across the lower one. `None` as the
    /// shift marks a periodic axis of fewer than four cells, where the whole row
    /// is adjacent and the minimum image decides.
    #[inline]
    fn adjacent(&self, k: usize, c: usize, length: f64) -> Adjacent {
        let d = self.dims[k];
        if self.periodic[k] {
            if d <= 3 {
                [Some((0..d, None)), None]
            } else if c == 0 {
                [Some((d - 1..d, Some(-length))), Some((0..2, Some(0.0)))]
            } else if c == d - 1 {
                [Some((d - 2..d, Some(0.0))), Some((0..1, Some(length)))]
            } else {
                [Some((c - 1..c + 2, Some(0.0))), None]
            }
        } else {
            [Some((c.saturating_sub(1)..(c + 2).min(d), Some(0.0))), None]
        }
    }

    /// The runs of sorted slots adjacent to the cell `home`: one per row of cells
    /// along x (split where a periodic x row wraps). At most `2 · 3^(D−1)`.
    #[inline]
    fn runs(&self, home: [usize; D], length: Vector<D>, cell_start: &[u32], out: &mut RunList<D>) {
        out.len = 0;
        let axes: [Adjacent; D] = std::array::from_fn(|k| self.adjacent(k, home[k], length[k]));
        // Walk the rows (every combination of the other axes' adjacent cells).
        let mut coords = [0usize; D];
        let mut shift = Vector::<D>::zeros();
        let mut minimum_image = false;
        self.walk_rows(&axes, D - 1, &mut coords, &mut shift, &mut minimum_image, cell_start, out);
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn walk_rows(
        &self,
        axes: &[Adjacent; D],
        k: usize,
        coords: &mut [usize; D],
        shift: &mut Vector<D>,
        minimum_image: &mut bool,
        cell_start: &[u32],
        out: &mut RunList<D>,
    ) {
        if k == 0 {
            for (range, s) in axes[0].iter().flatten() {
                coords[0] = range.start;
                let first = self.flat(*coords);
                shift[0] = s.unwrap_or(0.0);
                out.push(Run {
                    begin: cell_start[first],
                    end: cell_start[first + range.len()],
                    shift: *shift,
                    minimum_image: *minimum_image || s.is_none(),
                });
            }
            return;
        }
        let outer = *minimum_image;
        for (range, s) in axes[k].iter().flatten() {
            for c in range.clone() {
                coords[k] = c;
                // A wrapped interval of one cell carries the shift; the others none.
                shift[k] = match s {
                    Some(l) if range.len() == 1 => *l,
                    _ => 0.0,
                };
                *minimum_image = outer || s.is_none();
                self.walk_rows(axes, k - 1, coords, shift, minimum_image, cell_start, out);
            }
        }
        *minimum_image = outer;
    }
}

/// The runs of one query, on the stack.
pub(crate) struct RunList<const D: usize> {
    runs: [Run<D>; 18],
    len: usize,
}

impl<const D: usize> RunList<D> {
    fn new() -> Self {
        Self { runs: [Run { begin: 0, end: 0, shift: Vector::zeros(), minimum_image: false }; 18], len: 0 }
    }
    #[inline]
    fn push(&mut self, run: Run<D>) {
        if run.end > run.begin {
            self.runs[self.len] = run;
            self.len += 1;
        }
    }
    fn as_slice(&self) -> &[Run<D>] {
        &self.runs[..self.len]
    }
}

/// The component-wise bounding box of non-empty `positions`.
fn bounding_box<const D: usize>(positions: &[Vector<D>]) -> (Vector<D>, Vector<D>) {
    positions
        .par_iter()
        .fold(
            || (Vector::splat(f64::INFINITY), Vector::splat(f64::NEG_INFINITY)),
            |(lo, hi), x| (Vector::from_fn(|k| lo[k].min(x[k])), Vector::from_fn(|k| hi[k].max(x[k]))),
        )
        .reduce(
            || (Vector::splat(f64::INFINITY), Vector::splat(f64::NEG_INFINITY)),
            |(a, b), (c, d)| (Vector::from_fn(|k| a[k].min(c[k])), Vector::from_fn(|k| b[k].max(d[k]))),
        )
}

/// Uniform cell-list search.
#[derive(Clone, Debug, Default)]
pub struct Grid<const D: usize> {
    geometry: Option<(Cells<D>, Domain<D>)>,
    radius_squared: f64,
    /// `cell_start[c]..cell_start[c + 1]` are the sorted slots of cell `c`.
    cell_start: Vec<u32>,
    /// Positions in cell order.
    sorted: Vec<Vector<D>>,
    /// Slot → particle index.
    order: Vec<u32>,
    /// Particle index → slot.
    slot: Vec<u32>,
    /// Scratch: each particle's cell.
    cell_of: Vec<u32>,
}

impl<const D: usize> Grid<D> {
    /// Visits every slot adjacent to `x`'s cell within the radius, except `skip`.
    #[inline]
    fn scan(&self, x: Vector<D>, skip: u32, mut f: impl FnMut(usize, Vector<D>, f64)) {
        let Some((cells, domain)) = &self.geometry else { return };
        let mut runs = RunList::new();
        cells.runs(cells.coords(x), domain.length(), &self.cell_start, &mut runs);
        let mut visit = |s: usize, r_ij: Vector<D>, r2: f64| f(self.order[s] as usize, r_ij, r2.sqrt());
        for run in runs.as_slice() {
            filter_run(x, &self.sorted, run, domain, self.radius_squared, skip, &mut visit);
        }
    }
}

impl<const D: usize> SearchMethod<D> for Grid<D> {
    fn rebuild(&mut self, positions: &[Vector<D>], domain: &Domain<D>, radius: f64) {
        let cells = Cells::new(positions, domain, radius);
        let n = positions.len();
        self.cell_of.clear();
        self.cell_of.par_extend(positions.par_iter().map(|&x| cells.flat(cells.coords(x)) as u32));
        // Counting sort by cell, stable in particle index.
        self.cell_start.clear();
        self.cell_start.resize(cells.count() + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..cells.count() {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.order.resize(n, 0);
        self.slot.resize(n, 0);
        let mut next: Vec<u32> = self.cell_start[..cells.count()].to_vec();
        for (i, &c) in self.cell_of.iter().enumerate() {
            let s = &mut next[c as usize];
            self.order[*s as usize] = i as u32;
            self.slot[i] = *s;
            *s += 1;
        }
        self.sorted.clear();
        self.sorted.par_extend(self.order.par_iter().map(|&i| positions[i as usize]));
        self.geometry = Some((cells, *domain));
        self.radius_squared = radius * radius;
    }

    fn for_each_neighbour<F: FnMut(usize, Vector<D>, f64)>(&self, i: usize, f: F) {
        let s = self.slot[i];
        self.scan(self.sorted[s as usize], s, f);
    }

    fn for_each_within<F: FnMut(usize, Vector<D>, f64)>(&self, x: Vector<D>, f: F) {
        self.scan(x, u32::MAX, f);
    }
}
