//! Neighbour lists kept between steps: compressed sparse rows, cut into fixed
//! chunks that are filled in parallel.
//!
//! Row `r` holds one particle's neighbours. Rows are grouped in chunks of
//! [`CHUNK_ROWS`]; each chunk is a small CSR (its own index buffer and row
//! ends), so chunks are filled independently, in parallel, without a final
//! copy, and their buffers are reused: once sizes are stable, refilling does
//! not allocate. Rows follow the search's internal order; `row_of` maps a
//! particle to its row (the identity when the particles are stored in that
//! order, see [`NeighbourSearch::spatial_order`](super::NeighbourSearch::spatial_order)).

use rayon::prelude::*;

/// Rows per chunk: fixed, so the lists do not depend on the number of threads.
pub const CHUNK_ROWS: usize = 2048;

/// One chunk of rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Chunk {
    /// The neighbour indices of the chunk's rows, row after row.
    pub indices: Vec<u32>,
    /// `ends[r]`: one past the last index of local row `r`.
    pub ends: Vec<u32>,
}

/// Every particle's neighbours.
///
/// ```
/// use sph::{domain::Domain, math::Vector, neighbours::{Method, NeighbourLists, NeighbourSearch}};
/// let domain = Domain::<1>::open_cube(1.0).unwrap();
/// let x = vec![Vector::new([0.0]), Vector::new([0.1]), Vector::new([0.5])];
/// let mut search = NeighbourSearch::new(Method::Grid, domain, 0.2).unwrap();
/// search.update(&x).unwrap();
/// let mut lists = NeighbourLists::new();
/// search.fill_lists(&mut lists);
/// assert_eq!(lists.neighbours(0), &[1]);
/// assert_eq!(lists.neighbours(2), &[] as &[u32]);
/// assert_eq!(lists.pair_count(), 2);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NeighbourLists {
    pub(crate) chunks: Vec<Chunk>,
    /// Particle → row, or empty for the identity.
    pub(crate) row_of: Vec<u32>,
    pub(crate) len: usize,
}

impl NeighbourLists {
    /// Empty lists.
    pub fn new() -> Self {
        Self::default()
    }

    /// The number of particles.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The neighbours of particle `i` (particle indices, the particle itself not included).
    #[inline]
    pub fn neighbours(&self, i: usize) -> &[u32] {
        let row = if self.row_of.is_empty() { i } else { self.row_of[i] as usize };
        let chunk = &self.chunks[row / CHUNK_ROWS];
        let local = row % CHUNK_ROWS;
        let begin = if local == 0 { 0 } else { chunk.ends[local - 1] as usize };
        &chunk.indices[begin..chunk.ends[local] as usize]
    }

    /// The number of directed pairs: the total length of all lists.
    pub fn pair_count(&self) -> usize {
        self.chunks.iter().map(|c| c.indices.len()).sum()
    }

    /// Whether row `i` is particle `i` (the particles are in the search's order).
    pub fn is_in_particle_order(&self) -> bool {
        self.row_of.is_empty()
    }

    /// The lists as one flat CSR in particle order: neighbours of `i` are
    /// `indices[offsets[i]..offsets[i + 1]]`.
    pub fn to_csr(&self) -> (Vec<usize>, Vec<u32>) {
        let mut offsets = Vec::with_capacity(self.len + 1);
        let mut indices = Vec::with_capacity(self.pair_count());
        offsets.push(0);
        for i in 0..self.len {
            indices.extend_from_slice(self.neighbours(i));
            offsets.push(indices.len());
        }
        (offsets, indices)
    }

    /// Refills the lists of `rows` rows: `visit(row, out)` appends row `row`'s
    /// neighbours to `out`; chunks run in parallel.
    pub(crate) fn fill_rows(&mut self, rows: usize, visit: impl Fn(usize, &mut Vec<u32>) + Sync) {
        self.fill_chunks(rows, |first, chunk| {
            for row in first..(first + CHUNK_ROWS).min(rows) {
                visit(row, &mut chunk.indices);
                chunk.ends.push(chunk.indices.len() as u32);
            }
        });
    }

    /// Refills the lists chunk by chunk: `fill(first_row, chunk)` appends the
    /// rows `first_row..first_row + CHUNK_ROWS` (fewer in the last chunk) to the
    /// cleared `chunk`.
    pub(crate) fn fill_chunks(&mut self, rows: usize, fill: impl Fn(usize, &mut Chunk) + Sync) {
        self.len = rows;
        self.chunks.resize_with(rows.div_ceil(CHUNK_ROWS), Chunk::default);
        self.chunks.par_iter_mut().enumerate().for_each(|(c, chunk)| {
            chunk.indices.clear();
            chunk.ends.clear();
            fill(c * CHUNK_ROWS, chunk);
        });
    }
}
