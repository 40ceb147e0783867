//! The exact distance filter shared by the cell-based methods: test a query
//! point against contiguous candidates and keep the slots that pass.
//!
//! Candidates come in runs of slots sorted by cell, each with the periodic
//! shift of its cells, so the separation is `(x − x_j) − shift`. For shifts of
//! 0 or ±L this is bit for bit what [`Domain::separation`] computes for a pair
//! closer than half the box, and the squared length is summed in the same order
//! without fused multiply–adds: the fast methods agree exactly with the
//! brute-force reference. Runs of a periodic axis with fewer than four cells
//! take the full minimum image.
//!
//! To fill lists, the runs adjacent to a cell are first copied into one
//! contiguous block, so that each particle of the cell scans a single long
//! stretch of candidates instead of a dozen short runs.
//!
//! On x86-64 with AVX-512 the filter tests eight candidates per instruction and
//! compacts the accepted slots with a vector compress; elsewhere it runs a
//! branch-free scalar loop. Both give the same slots in the same order.

use crate::domain::Domain;
use crate::math::Vector;
use std::cell::RefCell;

/// A contiguous run of sorted slots and how to separate the query from them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Run<const D: usize> {
    /// First slot.
    pub begin: u32,
    /// One past the last slot.
    pub end: u32,
    /// Subtracted from `x − x_j`: 0 or ±L per axis.
    pub shift: Vector<D>,
    /// Take the minimum image on periodic axes instead of the shift.
    pub minimum_image: bool,
}

impl<const D: usize> Run<D> {
    /// The number of candidates.
    #[inline(always)]
    pub fn len(&self) -> usize {
        (self.end - self.begin) as usize
    }
}

/// Positions in slot order, one array per axis, in double precision and, for
/// the single-precision prefilter, as `(x − origin) / h` in `f32`.
#[derive(Clone, Debug)]
pub(crate) struct Soa<const D: usize> {
    coords: [Vec<f64>; D],
    single: [Vec<f32>; D],
    inverse_radius: f64,
    /// The half-width of the band of `r²/h²` around 1 where the single-precision
    /// test is not trusted; `None` where single precision is too coarse.
    band: Option<f32>,
}

impl<const D: usize> Default for Soa<D> {
    fn default() -> Self {
        Self {
            coords: std::array::from_fn(|_| Vec::new()),
            single: std::array::from_fn(|_| Vec::new()),
            inverse_radius: 1.0,
            band: None,
        }
    }
}

impl<const D: usize> Soa<D> {
    /// Refills with `positions[order[s]]` for every slot `s`; `origin` and
    /// `extent` bound the positions (and their periodic images within one box
    /// length), `radius` is the search radius.
    pub fn gather(
        &mut self,
        positions: &[Vector<D>],
        order: &[u32],
        origin: Vector<D>,
        extent: Vector<D>,
        radius: f64,
    ) {
        use rayon::prelude::*;
        let inverse = 1.0 / radius;
        for (k, axis) in self.coords.iter_mut().enumerate() {
            axis.clear();
            axis.par_extend(order.par_iter().map(|&i| positions[i as usize][k]));
        }
        for (k, (single, axis)) in self.single.iter_mut().zip(&self.coords).enumerate() {
            single.clear();
            single.par_extend(axis.par_iter().map(|&x| ((x - origin[k]) * inverse) as f32));
        }
        self.inverse_radius = inverse;
        // Coordinates (and periodic images) reach |v| ≤ m in units of h. Each of the
        // query, the candidate and their difference is rounded once (relative
        // 2⁻²⁴), so a component is off by at most 4m·2⁻²⁴ and r²/h² near 1 by
        // about 2√D·4m·2⁻²⁴; the band is four times that, plus the rounding of the squares.
        let m = (0..D).map(|k| 2.0 * extent[k] * inverse + 2.0).fold(0.0, f64::max);
        let band = 4.0 * 2.0 * (D as f64).sqrt() * 4.0 * m * f64::powi(2.0, -24) + 1e-5;
        self.band = (band < 1e-2).then_some(band as f32);
    }

    /// The single-precision image of `x + shift`, as stored.
    #[inline(always)]
    fn shift_single(&self, shift: f64) -> f32 {
        (shift * self.inverse_radius) as f32
    }

    /// The position in slot `s`.
    #[inline(always)]
    pub fn get(&self, s: usize) -> Vector<D> {
        Vector::from_fn(|k| self.coords[k][s])
    }

    /// The separation of `x` from slot `s` in `run`.
    #[inline(always)]
    pub fn separation(&self, x: Vector<D>, s: usize, run: &Run<D>, domain: &Domain<D>) -> Vector<D> {
        let xj = self.get(s);
        if run.minimum_image { domain.separation(x, xj) } else { (x - xj) - run.shift }
    }
}

/// Which instruction set the filter uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Isa {
    /// Portable branch-free scalar code.
    Scalar,
    /// AVX-512 (F and VL, with POPCNT), eight lanes of `f64`.
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Isa {
    /// The best the running machine supports; `SPH_SCALAR=1` forces scalar.
    pub fn detect() -> Self {
        if std::env::var_os("SPH_SCALAR").is_some_and(|v| v == "1") {
            return Isa::Scalar;
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("popcnt")
        {
            return Isa::Avx512;
        }
        Isa::Scalar
    }
}

/// Elements of slack the vector filter may write past the accepted slots.
pub(crate) const SLACK: usize = 8;

/// Candidates as the filter reads them: `len` positions (one pointer per
/// axis) and their slots, given either as an array or as `first, first + 1, …`.
#[derive(Clone, Copy)]
struct Candidates<const D: usize> {
    coords: [*const f64; D],
    slots: Option<*const u32>,
    first: u32,
    len: usize,
    shift: Vector<D>,
    minimum_image: bool,
    /// For a symmetric query: the query's reach and the candidates' own (one
    /// per candidate); a candidate is accepted only closer than the wider.
    reaching: Option<(f64, *const f64)>,
}

impl<const D: usize> Candidates<D> {
    #[inline(always)]
    unsafe fn position(&self, i: usize) -> Vector<D> {
        // SAFETY: the caller keeps i < len, and every pointer covers len elements.
        Vector::from_fn(|k| unsafe { *self.coords[k].add(i) })
    }

    /// Whether candidate `i` at squared distance `r2` is within the wider of
    /// the two reaches (always, without reaches).
    #[inline(always)]
    unsafe fn reaches(&self, i: usize, r2: f64) -> bool {
        match self.reaching {
            // SAFETY: as above.
            Some((reach, own)) => r2.sqrt() < reach.max(unsafe { *own.add(i) }),
            None => true,
        }
    }

    #[inline(always)]
    unsafe fn slot(&self, i: usize) -> u32 {
        match self.slots {
            // SAFETY: as above.
            Some(p) => unsafe { *p.add(i) },
            None => self.first + i as u32,
        }
    }
}

/// Writes to `dst` the slots of the accepted candidates and returns how many.
///
/// # Safety
/// `dst` must be valid for `c.len + SLACK` writes, and `c`'s pointers for `c.len` reads.
#[inline(always)]
unsafe fn filter<const D: usize>(
    isa: Isa,
    x: Vector<D>,
    c: &Candidates<D>,
    domain: &Domain<D>,
    radius_squared: f64,
    skip: u32,
    dst: *mut u32,
) -> usize {
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Isa::Avx512` is detected only on CPUs with its features; the caller gives the room.
        Isa::Avx512 if !c.minimum_image => unsafe { avx512::filter(x, c, radius_squared, skip, dst) },
        // SAFETY: the caller gives the room.
        _ => unsafe { scalar(x, c, domain, radius_squared, skip, dst) },
    }
}

/// The portable filter: the accept test is a branch-free increment, so the
/// unpredictable accept/reject costs no mispredictions.
///
/// # Safety
/// As [`filter`].
#[inline(always)]
unsafe fn scalar<const D: usize>(
    x: Vector<D>,
    c: &Candidates<D>,
    domain: &Domain<D>,
    radius_squared: f64,
    skip: u32,
    dst: *mut u32,
) -> usize {
    let mut count = 0;
    for i in 0..c.len {
        // SAFETY: i < len; count ≤ i.
        unsafe {
            let xj = c.position(i);
            let r_ij = if c.minimum_image { domain.separation(x, xj) } else { (x - xj) - c.shift };
            let s = c.slot(i);
            *dst.add(count) = s;
            let r2 = r_ij.norm_squared();
            count += ((r2 < radius_squared) & (s != skip) && c.reaches(i, r2)) as usize;
        }
    }
    count
}

/// Writes the accepted slots of `run`, except `skip`, to `dst` and returns how
/// many. With `reaching = (reach, reaches)` (a reach per slot), a slot `s` is
/// accepted only if also `|r| < max(reach, reaches[s])`.
///
/// # Safety
/// `dst` must be valid for writes of `run.len() + SLACK` elements, and
/// `reaches` must hold every slot of `run`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn filter_run<const D: usize>(
    isa: Isa,
    x: Vector<D>,
    soa: &Soa<D>,
    run: &Run<D>,
    domain: &Domain<D>,
    radius_squared: f64,
    skip: u32,
    reaching: Option<(f64, &[f64])>,
    dst: *mut u32,
) -> usize {
    let begin = run.begin as usize;
    debug_assert!(reaching.is_none_or(|(_, reaches)| reaches.len() >= run.end as usize));
    let c = Candidates {
        // SAFETY: begin ≤ end ≤ the number of slots.
        coords: std::array::from_fn(|k| unsafe { soa.coords[k].as_ptr().add(begin) }),
        slots: None,
        first: run.begin,
        len: run.len(),
        shift: run.shift,
        minimum_image: run.minimum_image,
        // SAFETY: the caller's reaches cover the run.
        reaching: reaching.map(|(reach, reaches)| (reach, unsafe { reaches.as_ptr().add(begin) })),
    };
    // SAFETY: the candidates are within the arrays; the caller gives the room.
    unsafe { filter(isa, x, &c, domain, radius_squared, skip, dst) }
}

/// The slots of one cell and the runs they share, for [`filter_cell`].
pub(crate) struct CellQuery<'a, const D: usize> {
    /// The query slots (all in one cell).
    pub slots: std::ops::Range<usize>,
    /// The runs adjacent to the cell, in order.
    pub runs: &'a [Run<D>],
    /// Slot → particle index, or `None` when slots are particle indices.
    pub remap: Option<&'a [u32]>,
    /// The search radius.
    pub radius: f64,
}

/// The candidates of one cell copied together, reused between cells.
#[derive(Default)]
struct Block {
    /// `(x_j + shift − origin) / h` in single precision, per axis.
    coords: [Vec<f32>; 3],
    /// The particle index of each candidate (what the lists hold).
    ids: Vec<u32>,
    /// For each run: its end in the block.
    run_ends: Vec<usize>,
    /// Scratch for the second row of a pair of queries.
    row: Vec<u32>,
}

thread_local! {
    static BLOCK: RefCell<Block> = RefCell::new(Block::default());
}

/// Appends the neighbours of every slot of `query.slots` to `indices` (as
/// particle indices) and each slot's end to `ends`, in the order of the runs.
pub(crate) fn filter_cell<const D: usize>(
    isa: Isa,
    soa: &Soa<D>,
    query: &CellQuery<D>,
    domain: &Domain<D>,
    indices: &mut Vec<u32>,
    ends: &mut Vec<u32>,
) {
    let radius_squared = query.radius * query.radius;
    let total: usize = query.runs.iter().map(Run::len).sum();
    indices.reserve(query.slots.len() * total + SLACK32);
    match isa {
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 if soa.band.is_some() && !query.runs.iter().any(|r| r.minimum_image) => {
            BLOCK.with_borrow_mut(|block| {
                // SAFETY: `Isa::Avx512` is detected only on CPUs with its features.
                unsafe { avx512::cell(soa, query, block, domain, radius_squared, indices, ends) }
            })
        }
        _ => {
            for t in query.slots.clone() {
                let x = soa.get(t);
                let begin = indices.len();
                for run in query.runs {
                    indices.reserve(run.len() + SLACK);
                    let len = indices.len();
                    // SAFETY: room for the run plus SLACK was reserved; the filter
                    // initialises the elements it counts.
                    unsafe {
                        let count = filter_run(
                            isa,
                            x,
                            soa,
                            run,
                            domain,
                            radius_squared,
                            t as u32,
                            None,
                            indices.as_mut_ptr().add(len),
                        );
                        indices.set_len(len + count);
                    }
                }
                finish_row(query, indices, begin, ends);
            }
        }
    }
}

/// Maps a finished row's slots to particle indices and records its end.
#[inline(always)]
fn finish_row<const D: usize>(query: &CellQuery<D>, indices: &mut [u32], begin: usize, ends: &mut Vec<u32>) {
    if let Some(order) = query.remap {
        for j in &mut indices[begin..] {
            *j = order[*j as usize];
        }
    }
    ends.push(indices.len() as u32);
}

/// Elements of slack the single-precision filter may write past the accepted slots.
const SLACK32: usize = 16;

impl Block {
    /// Copies the runs of `query` from the single-precision positions, periodic
    /// shifts applied, padded to a whole vector with far-away entries.
    #[inline(always)]
    fn fill<const D: usize>(&mut self, soa: &Soa<D>, query: &CellQuery<D>) {
        let total: usize = query.runs.iter().map(Run::len).sum();
        let padded = total + 16;
        for axis in &mut self.coords[..D] {
            axis.clear();
            axis.resize(padded, f32::MAX);
        }
        self.ids.clear();
        self.ids.resize(padded, u32::MAX);
        self.run_ends.clear();
        let mut at = 0;
        for run in query.runs {
            let range = run.begin as usize..run.end as usize;
            let to = at..at + run.len();
            for k in 0..D {
                let out = &mut self.coords[k][to.clone()];
                out.copy_from_slice(&soa.single[k][range.clone()]);
                if run.shift[k] != 0.0 {
                    let shift = soa.shift_single(run.shift[k]);
                    for v in out {
                        *v += shift;
                    }
                }
            }
            match query.remap {
                Some(order) => self.ids[to].copy_from_slice(&order[range]),
                None => {
                    for (id, s) in self.ids[to].iter_mut().zip(run.begin..run.end) {
                        *id = s;
                    }
                }
            }
            at += run.len();
            self.run_ends.push(at);
        }
    }
}

/// The run holding block entry `i` (runs ending at `run_ends`), and the entry's slot.
#[inline]
fn locate<const D: usize>(run_ends: &[usize], runs: &[Run<D>], i: usize) -> (usize, usize) {
    let r = run_ends.partition_point(|&end| end <= i);
    let start = if r == 0 { 0 } else { run_ends[r - 1] };
    (r, runs[r].begin as usize + (i - start))
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{Block, Candidates, CellQuery, Soa, locate};
    use crate::domain::Domain;
    use crate::math::Vector;
    use std::arch::x86_64::*;

    /// [`super::filter_cell`] for AVX-512: a single-precision test of sixteen
    /// candidates per instruction over the whole block, two queries at a time,
    /// with pairs in the band around the radius tested again in double precision.
    /// Not for runs that take the minimum image.
    ///
    /// # Safety
    /// The CPU must support AVX-512F, AVX-512VL and POPCNT, and `indices` must
    /// have spare room for every slot's candidates plus `SLACK32`.
    #[target_feature(enable = "avx512f,avx512vl,popcnt")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn cell<const D: usize>(
        soa: &Soa<D>,
        query: &CellQuery<D>,
        block: &mut Block,
        domain: &Domain<D>,
        radius_squared: f64,
        indices: &mut Vec<u32>,
        ends: &mut Vec<u32>,
    ) {
        block.fill(soa, query);
        let band = soa.band.unwrap_or(0.0);
        let Block { coords, ids, run_ends, row } = block;
        let run_ends: &[usize] = run_ends;
        let view = View::<D> {
            coords: std::array::from_fn(|k| coords[k].as_ptr()),
            ids: ids.as_ptr(),
            len: *run_ends.last().unwrap_or(&0),
            band,
        };
        // The run holding the query cell itself: its queries' own entries in the block.
        let first = query.slots.start as u32;
        let own_run = query.runs.iter().position(|r| r.begin <= first && first < r.end).unwrap_or(0);
        let own_offset = if own_run == 0 { 0 } else { run_ends[own_run - 1] };
        let own_of = |t: usize| own_offset + (t - query.runs[own_run].begin as usize);
        let scaled = |t: usize| -> [__m512; D] { std::array::from_fn(|k| _mm512_set1_ps(soa.single[k][t])) };
        // The exact test of block entry `i` for the query at `x`, as the double-precision filter makes it.
        let exact_for = |x: Vector<D>| {
            move |i: usize| -> bool {
                let (r, slot) = locate(run_ends, query.runs, i);
                soa.separation(x, slot, &query.runs[r], domain).norm_squared() < radius_squared
            }
        };
        let mut t = query.slots.start;
        while t < query.slots.end {
            let (xa, start) = (soa.get(t), indices.len());
            let ea = exact_for(xa);
            if t + 1 < query.slots.end {
                // Two queries at once: row `t` goes straight into the lists, row
                // `t + 1` into the scratch row, appended after it.
                let xb = soa.get(t + 1);
                let eb = exact_for(xb);
                row.clear();
                row.reserve(view.len + 16);
                // SAFETY: both destinations have room for all candidates plus 16.
                let count = unsafe {
                    scan::<D, 2>(
                        &view,
                        [scaled(t), scaled(t + 1)],
                        [own_of(t), own_of(t + 1)],
                        [indices.as_mut_ptr().add(start), row.as_mut_ptr()],
                        [&ea, &eb],
                    )
                };
                // SAFETY: `scan` wrote that many elements to each.
                unsafe {
                    indices.set_len(start + count[0]);
                    row.set_len(count[1]);
                }
                ends.push(indices.len() as u32);
                indices.extend_from_slice(row);
                ends.push(indices.len() as u32);
                t += 2;
            } else {
                // SAFETY: room for all candidates plus 16.
                let count =
                    unsafe { scan::<D, 1>(&view, [scaled(t)], [own_of(t)], [indices.as_mut_ptr().add(start)], [&ea]) };
                // SAFETY: `scan` wrote that many elements.
                unsafe { indices.set_len(start + count[0]) };
                ends.push(indices.len() as u32);
                t += 1;
            }
        }
    }

    /// The block as the scan reads it.
    struct View<const D: usize> {
        coords: [*const f32; D],
        ids: *const u32,
        len: usize,
        band: f32,
    }

    /// Scans the block for `Q` queries at once (positions `q` relative to the
    /// cell, own block entries `own`), writing accepted particle indices to
    /// `dst[a]`; returns the counts. `exact[a](i)` decides entries in the band.
    ///
    /// The loop accepts band entries provisionally and notes where they went;
    /// they are decided afterwards, so the loop itself makes no call.
    ///
    /// # Safety
    /// The CPU must support AVX-512F; each `dst[a]` must have room for the
    /// block's candidates plus 16.
    #[target_feature(enable = "avx512f,avx512vl,popcnt")]
    #[inline]
    unsafe fn scan<const D: usize, const Q: usize>(
        block: &View<D>,
        q: [[__m512; D]; Q],
        own: [usize; Q],
        dst: [*mut u32; Q],
        exact: [&dyn Fn(usize) -> bool; Q],
    ) -> [usize; Q] {
        const NOTES: usize = 32;
        let lo = _mm512_set1_ps(1.0 - block.band);
        let hi = _mm512_set1_ps(1.0 + block.band);
        let mut written = [0usize; Q];
        // (block offset, written before, accepted lanes, band lanes) of iterations with band lanes.
        // Left uninitialised: only the first `noted[a]` are ever read.
        let mut notes = [[std::mem::MaybeUninit::<(usize, usize, u16, u16)>::uninit(); NOTES]; Q];
        let mut noted = [0usize; Q];
        // Strips of vectors: the compressed lanes go to a fixed staging slot per
        // vector, and are packed into the row after the strip. Storing straight
        // at `dst + written` would make every store address wait for the
        // previous comparison, which serialises the loop.
        const STRIP: usize = 32;
        let mut stage = [[_mm512_setzero_si512(); STRIP]; Q];
        let mut counts = [[0u32; STRIP]; Q];
        let mut strip_start = 0;
        while strip_start < block.len {
            let vectors = (block.len - strip_start).div_ceil(16).min(STRIP);
            for j in 0..vectors {
                let i = strip_start + 16 * j;
                // SAFETY: the block is padded to a whole vector past `len`.
                let p: [__m512; D] = std::array::from_fn(|k| unsafe { _mm512_loadu_ps(block.coords[k].add(i)) });
                // SAFETY: as above.
                let ids = unsafe { _mm512_loadu_si512(block.ids.add(i) as *const __m512i) };
                for a in 0..Q {
                    let mut r2 = _mm512_setzero_ps();
                    for k in 0..D {
                        let d = _mm512_sub_ps(q[a][k], p[k]);
                        r2 = if k == 0 { _mm512_mul_ps(d, d) } else { _mm512_fmadd_ps(d, d, r2) };
                    }
                    // Padding lanes hold f32::MAX: r² overflows to infinity and fails both tests.
                    let own_bit = if own[a].wrapping_sub(i) < 16 { 1u16 << (own[a] - i) } else { 0 };
                    let accept = _mm512_cmp_ps_mask(r2, hi, _CMP_LT_OQ) & !own_bit;
                    let band = _kandn_mask16(_mm512_cmp_ps_mask(r2, lo, _CMP_LT_OQ), accept);
                    if band != 0 {
                        if noted[a] < NOTES {
                            // `before` is filled in when the strip is packed.
                            notes[a][noted[a]].write((i, 0, accept, band));
                        }
                        noted[a] += 1;
                    }
                    stage[a][j] = _mm512_maskz_compress_epi32(accept, ids);
                    counts[a][j] = _cvtmask16_u32(accept).count_ones();
                }
            }
            for a in 0..Q {
                let mut cursor = noted[a].min(NOTES);
                // The notes of this strip are the last ones; find the first of them.
                while cursor > 0 {
                    // SAFETY: notes below `noted[a]` are written.
                    let (i, ..) = unsafe { notes[a][cursor - 1].assume_init() };
                    if i < strip_start {
                        break;
                    }
                    cursor -= 1;
                }
                for j in 0..vectors {
                    let i = strip_start + 16 * j;
                    while cursor < noted[a].min(NOTES) {
                        // SAFETY: as above.
                        let (ni, _, accept, band) = unsafe { notes[a][cursor].assume_init() };
                        if ni != i {
                            break;
                        }
                        notes[a][cursor].write((ni, written[a], accept, band));
                        cursor += 1;
                    }
                    // SAFETY: written ≤ i, and the destination has room for len + 16.
                    unsafe { _mm512_storeu_si512(dst[a].add(written[a]) as *mut __m512i, stage[a][j]) };
                    written[a] += counts[a][j] as usize;
                }
            }
            strip_start += 16 * STRIP;
        }
        for a in 0..Q {
            if noted[a] > NOTES {
                // Many pairs at the radius (a lattice at H = a multiple of its spacing):
                // decide every lane of the row again, exactly.
                written[a] = 0;
                for i in (0..block.len).step_by(16) {
                    for lane in 0..16.min(block.len - i) {
                        if i + lane != own[a] && exact[a](i + lane) {
                            // SAFETY: written ≤ i + lane < len.
                            unsafe { *dst[a].add(written[a]) = *block.ids.add(i + lane) };
                            written[a] += 1;
                        }
                    }
                }
                continue;
            }
            // Drop the band entries that fail the exact test, keeping the order.
            let mut removed = 0;
            let mut read = 0;
            for note in &notes[a][..noted[a]] {
                // SAFETY: the first `noted[a]` notes were written in the loop.
                let (i, before, accept, band) = unsafe { note.assume_init() };
                let mut bits = band;
                while bits != 0 {
                    let lane = bits.trailing_zeros();
                    let at = before + (accept & ((1u16 << lane) - 1)).count_ones() as usize;
                    if !exact[a](i + lane as usize) {
                        // Shift the entries between the last removal and this one down.
                        // SAFETY: read ≤ at < written, all within what was written.
                        unsafe { std::ptr::copy(dst[a].add(read), dst[a].add(read - removed), at - read) };
                        removed += 1;
                        read = at + 1;
                    }
                    bits &= bits - 1;
                }
            }
            if removed > 0 {
                // SAFETY: as above.
                unsafe { std::ptr::copy(dst[a].add(read), dst[a].add(read - removed), written[a] - read) };
                written[a] -= removed;
            }
        }
        written
    }

    /// Eight candidates at a time: load, separate, square and sum in the scalar
    /// order, compare, compress the accepted slots and store them.
    ///
    /// # Safety
    /// The CPU must support AVX-512F, AVX-512VL and POPCNT; `dst` must be valid
    /// for `c.len + SLACK` writes and `c`'s pointers for `c.len` reads.
    #[target_feature(enable = "avx512f,avx512vl,popcnt")]
    #[inline]
    pub(super) unsafe fn filter<const D: usize>(
        x: Vector<D>,
        c: &Candidates<D>,
        radius_squared: f64,
        skip: u32,
        dst: *mut u32,
    ) -> usize {
        // Most candidates need no shift: `(x − x_j) − 0` is `x − x_j` exactly, so skip it.
        // SAFETY (all four): forwarded from the caller.
        match (c.shift == Vector::zeros(), c.reaching.is_some()) {
            (true, false) => unsafe { filter_shifted::<D, false, false>(x, c, radius_squared, skip, dst) },
            (false, false) => unsafe { filter_shifted::<D, true, false>(x, c, radius_squared, skip, dst) },
            (true, true) => unsafe { filter_shifted::<D, false, true>(x, c, radius_squared, skip, dst) },
            (false, true) => unsafe { filter_shifted::<D, true, true>(x, c, radius_squared, skip, dst) },
        }
    }

    /// [`filter`] with the shift subtraction and the reach test compiled in or
    /// out. The square root is the correctly rounded one, as in scalar code, so
    /// the reach test agrees with it bit for bit.
    ///
    /// # Safety
    /// As [`filter`].
    #[target_feature(enable = "avx512f,avx512vl,popcnt")]
    #[inline]
    unsafe fn filter_shifted<const D: usize, const SHIFTED: bool, const REACHING: bool>(
        x: Vector<D>,
        c: &Candidates<D>,
        radius_squared: f64,
        skip: u32,
        dst: *mut u32,
    ) -> usize {
        let query: [__m512d; D] = std::array::from_fn(|k| _mm512_set1_pd(x[k]));
        let shift: [__m512d; D] = std::array::from_fn(|k| _mm512_set1_pd(c.shift[k]));
        let limit = _mm512_set1_pd(radius_squared);
        let (reach, own) = c.reaching.unwrap_or((0.0, std::ptr::null()));
        let reach = _mm512_set1_pd(reach);
        let lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        let skip = _mm256_set1_epi32(skip as i32);
        let mut written = 0;
        let mut i = 0;
        while i < c.len {
            let n = (c.len - i).min(8);
            let valid: __mmask8 = if n == 8 { 0xff } else { ((1u32 << n) - 1) as u8 };
            let mut r2 = _mm512_setzero_pd();
            for k in 0..D {
                // SAFETY: lanes beyond the candidates are masked off and not read.
                let p = unsafe { _mm512_maskz_loadu_pd(valid, c.coords[k].add(i)) };
                let d = _mm512_sub_pd(query[k], p);
                let d = if SHIFTED { _mm512_sub_pd(d, shift[k]) } else { d };
                let sq = _mm512_mul_pd(d, d);
                r2 = if k == 0 { sq } else { _mm512_add_pd(r2, sq) };
            }
            let slots = match c.slots {
                // SAFETY: as above.
                Some(p) => unsafe { _mm256_maskz_loadu_epi32(valid, p.add(i) as *const i32) },
                None => _mm256_add_epi32(_mm256_set1_epi32((c.first as usize + i) as i32), lanes),
            };
            let mut accept =
                _mm512_mask_cmp_pd_mask(valid, r2, limit, _CMP_LT_OQ) & _mm256_cmpneq_epi32_mask(slots, skip);
            if REACHING {
                // SAFETY: the reaches cover the candidates; lanes beyond are masked off.
                let wider = _mm512_max_pd(reach, unsafe { _mm512_maskz_loadu_pd(valid, own.add(i)) });
                accept &= _mm512_cmp_pd_mask(_mm512_sqrt_pd(r2), wider, _CMP_LT_OQ);
            }
            let packed = _mm256_maskz_compress_epi32(accept, slots);
            // SAFETY: written ≤ i, so written + 8 ≤ len + SLACK.
            unsafe { _mm256_storeu_si256(dst.add(written) as *mut __m256i, packed) };
            written += accept.count_ones() as usize;
            i += n;
        }
        written
    }
}
