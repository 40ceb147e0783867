//! Neighbour lists with a radius per particle, for adaptive smoothing lengths.
//!
//! A fixed-radius search whose radius is at least the largest `H_i` finds
//! every candidate; each particle's list then keeps the candidates within its
//! reach, with the same comparison `|r_ij| < H` as the fixed-radius search:
//! - [`Reach::Gather`]: `|r_ij| < H_i`, the density sum's neighbours;
//! - [`Reach::Symmetric`]: `|r_ij| < max(H_i, H_j)`, the forces' neighbours
//!   (every pair is then in both lists, as momentum conservation needs).
//!
//! One search at the largest radius ([`fill_adaptive_lists`]) is the simple
//! path. Where the radii span orders of magnitude (a collapsing cloud: a dense
//! core inside a diffuse envelope) it scans, for each particle of the core,
//! cells as wide as the envelope's largest radius, most of the set. The
//! levelled path ([`for_each_level`], [`fill_adaptive_lists_in_levels`])
//! searches each particle at its own scale instead: level `k` is a search at
//! `largest · 2^−k`, and a particle is queried in the deepest level whose
//! radius still covers its own, so its candidates are within twice its
//! radius. A symmetric row holds the neighbours found at its own level (those
//! whose reach is at most that level's radius) and those of the shallower
//! levels whose reach holds the row ([`fill_symmetric_lists_of_rows`]).
//!
//! The lists are exact: the tests compare both paths with brute force.

use super::lists::CHUNK_ROWS;
use super::{Method, NeighbourLists, NeighbourSearch, SearchError, Whole, check_positions};
use crate::domain::Domain;
use crate::math::Vector;
use rayon::prelude::*;

/// Levels of the levelled search: the deepest searches at `largest · 2^−(LEVELS−1)`,
/// radii spanning a factor of 128 (a density contrast of 2·10⁶ at a fixed
/// number of neighbours in 3D); particles narrower still are queried at the
/// deepest level.
pub const LEVELS: usize = 8;

/// Which pairs the lists hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reach {
    /// `|r_ij| < H_i`.
    Gather,
    /// `|r_ij| < max(H_i, H_j)`.
    Symmetric,
}

impl Reach {
    /// Whether `j` at distance `r` is in `i`'s list.
    #[inline(always)]
    pub fn holds(self, r: f64, radius_i: f64, radius_j: f64) -> bool {
        match self {
            Reach::Gather => r < radius_i,
            Reach::Symmetric => r < radius_i.max(radius_j),
        }
    }
}

/// Fills `lists` (in particle order) with each particle's neighbours within
/// its reach. `radii` are the support radii `H_i`; the search must have been
/// updated with the particles' positions, with a radius at least the largest
/// `H_i` (checked: a smaller one would miss pairs).
pub fn fill_adaptive_lists<const D: usize>(
    search: &NeighbourSearch<D>,
    radii: &[f64],
    reach: Reach,
    lists: &mut NeighbourLists,
) {
    fill_adaptive_lists_of(search, radii, reach, radii.len(), lists);
}

/// [`fill_adaptive_lists`] for the first `rows` particles only (e.g. a
/// rank's own, before its ghosts); their neighbours are any of the particles.
pub fn fill_adaptive_lists_of<const D: usize>(
    search: &NeighbourSearch<D>,
    radii: &[f64],
    reach: Reach,
    rows: usize,
    lists: &mut NeighbourLists,
) {
    assert_eq!(radii.len(), search.len(), "one radius per particle");
    assert!(rows <= radii.len(), "{rows} rows of {} particles", radii.len());
    let largest = radii.iter().copied().fold(0.0, f64::max);
    assert!(
        largest <= search.radius(),
        "the largest support radius {largest} exceeds the search radius {}",
        search.radius()
    );
    lists.row_of.clear();
    lists.fill_rows(rows, |i, out| {
        search.for_each_neighbour(i, |j, _, r| {
            if reach.holds(r, radii[i], radii[j]) {
                out.push(j as u32);
            }
        });
    });
}

/// The level of a particle of support radius `radius` under a largest radius
/// `largest`: the deepest `k < LEVELS` with `largest · 2^−k ≥ radius`, and the
/// level's search radius (a power-of-two fraction of `largest`, exact).
pub fn level_of(radius: f64, largest: f64) -> (usize, f64) {
    debug_assert!(radius <= largest, "radius {radius} above the largest {largest}");
    // The binary exponent of the ratio is its logarithm's floor up to the
    // rounding of the division; the comparisons below, exact, settle it.
    let mut k = if radius > 0.0 {
        let exponent = ((largest / radius).to_bits() >> 52 & 0x7ff) as i64 - 1023;
        exponent.clamp(0, LEVELS as i64 - 1) as usize
    } else {
        LEVELS - 1
    };
    while k > 0 && largest * half_power(k) < radius {
        k -= 1;
    }
    while k + 1 < LEVELS && largest * half_power(k + 1) >= radius {
        k += 1;
    }
    (k, largest * half_power(k))
}

/// `2^−k`, exactly.
fn half_power(k: usize) -> f64 {
    debug_assert!(k < 1023);
    f64::from_bits((1023 - k as u64) << 52)
}

/// The level searches of earlier calls of [`for_each_level`], kept so that a
/// level rebuilds into the memory of an earlier one instead of allocating
/// its own, and, where an earlier search had the same radius, sorts only the
/// particles that changed cells since. A search gives the same neighbours
/// in the same order however it was built. At most [`KEPT_LEVELS`] are kept;
/// a clone starts empty (they are scratch).
#[derive(Debug, Default)]
pub struct LevelSearches<const D: usize> {
    kept: Vec<NeighbourSearch<D>>,
}

/// The most level searches a [`LevelSearches`] keeps.
pub const KEPT_LEVELS: usize = 2;

impl<const D: usize> Clone for LevelSearches<D> {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl<const D: usize> LevelSearches<D> {
    /// A compact-hash search at `radius` in `domain`: a kept one of that
    /// radius, else a kept one set to it, else a new one.
    fn take(&mut self, domain: &Domain<D>, radius: f64) -> Result<NeighbourSearch<D>, SearchError> {
        let same = self.kept.iter().position(|s| s.radius == radius && s.domain == *domain);
        match same.map(|k| self.kept.swap_remove(k)).or_else(|| self.kept.pop()) {
            Some(mut search) => {
                search.set_radius(*domain, radius)?;
                Ok(search)
            }
            None => NeighbourSearch::new(Method::CompactHash, *domain, radius),
        }
    }

    /// Keeps `search` for a later level; the oldest kept goes first.
    fn keep(&mut self, search: NeighbourSearch<D>) {
        if self.kept.len() == KEPT_LEVELS {
            self.kept.remove(0);
        }
        self.kept.push(search);
    }
}

/// Calls `visit(search, level_radius, members)` for every level that has
/// members, shallowest first: `members` are the queried particles of that
/// level, in the order given, and `search` holds every particle of
/// `positions` at the level's radius, with a cell's particles in id order and
/// the cells of the `whole` set if given (so that a particle's candidates come
/// in the same order on every rank that holds them). `queries` are pairs
/// `(particle, support radius)` with radii at most `largest`, which every rank
/// of a distributed set must agree on. With `reaches` (every particle's
/// support radius), each level's search holds them, capped at its radius,
/// for [`NeighbourSearch::for_each_neighbour_reaching`]. The searches build
/// into `levels` (see [`LevelSearches`]) and stay there for the next call.
#[allow(clippy::too_many_arguments)]
pub fn for_each_level<const D: usize>(
    domain: &Domain<D>,
    positions: &[Vector<D>],
    ids: &[u64],
    whole: Option<Whole<D>>,
    largest: f64,
    queries: impl IntoIterator<Item = (usize, f64)>,
    reaches: Option<&[f64]>,
    levels: &mut LevelSearches<D>,
    mut visit: impl FnMut(&NeighbourSearch<D>, f64, &[usize]),
) -> Result<(), SearchError> {
    let mut members: [Vec<usize>; LEVELS] = Default::default();
    for (i, radius) in queries {
        assert!(radius <= largest, "the support radius {radius} of particle {i} exceeds the largest radius {largest}");
        members[level_of(radius, largest).0].push(i);
    }
    // One check of the positions serves every level.
    let bounds = check_positions(domain, positions)?;
    for (k, level) in members.iter().enumerate() {
        if level.is_empty() {
            continue;
        }
        let radius = largest * half_power(k);
        // Compact hashing: its cells are as small as the level's radius even
        // where the particles spread over a box thousands of radii wide; a
        // dense cell table would widen them to bound its memory.
        let mut search = levels.take(domain, radius)?;
        search.rebuild_in_id_order(positions, bounds, ids, whole);
        if let Some(reaches) = reaches {
            search.set_reaches(reaches);
        }
        visit(&search, radius, level);
        levels.keep(search);
    }
    Ok(())
}

/// Fills `lists` with the first `rows` particles' neighbours within their
/// reach, as [`fill_adaptive_lists_of`] does, over levelled searches
/// ([`for_each_level`]); `largest` is at least every radius (of all ranks).
/// Gather rows come in their level search's order; symmetric rows are
/// [`fill_symmetric_lists_of_rows`]'s of every row. Either order depends on
/// the particles near the row's only, not on how many ranks hold the set.
#[allow(clippy::too_many_arguments)]
pub fn fill_adaptive_lists_in_levels<const D: usize>(
    domain: &Domain<D>,
    positions: &[Vector<D>],
    ids: &[u64],
    whole: Option<Whole<D>>,
    radii: &[f64],
    largest: f64,
    reach: Reach,
    rows: usize,
    lists: &mut NeighbourLists,
    levels: &mut LevelSearches<D>,
) -> Result<(), SearchError> {
    let n = positions.len();
    assert_eq!(radii.len(), n, "one radius per particle");
    assert_eq!(ids.len(), n, "one id per particle");
    assert!(rows <= n, "{rows} rows of {n} particles");
    if reach == Reach::Symmetric {
        let every: Vec<usize> = (0..rows).collect();
        return fill_symmetric_lists_of_rows(
            domain, positions, ids, whole, radii, largest, &every, rows, lists, levels,
        );
    }
    let mut gather: Vec<Vec<u32>> = vec![Vec::new(); rows];
    for_each_level(
        domain,
        positions,
        ids,
        whole,
        largest,
        (0..rows).map(|i| (i, radii[i])),
        None,
        levels,
        |search, _, members| {
            let found: Vec<Vec<u32>> = members
                .par_iter()
                .map_init(Vec::new, |row: &mut Vec<u32>, &i| {
                    row.clear();
                    search.for_each_neighbour_within(i, radii[i], |j, _, _| row.push(j as u32));
                    row.to_vec()
                })
                .collect();
            for (&i, row) in members.iter().zip(found) {
                gather[i] = row;
            }
        },
    )?;
    lists.row_of.clear();
    lists.fill_rows(rows, |i, out| out.extend_from_slice(&gather[i]));
    Ok(())
}

/// Symmetric lists (`|r_ij| < max(H_i, H_j)`) for the particles `rows`
/// only, of the first `owned` (the others get empty rows): the lists of the
/// particles active on a substep of individual time steps. A row's
/// neighbours of smaller or equal reach come from a search at the row's own
/// level over every particle; those whose reach is the wider, from a search
/// at each shallower level over that level's particles alone, so no
/// particle outside the rows is queried. A row holds its own level's
/// neighbours in that search's order, then those of each shallower level
/// that its own search did not find, in that level's search's order (the
/// whole set's cells, a cell's particles in id order): an order of the
/// particles near the row only, not of how many ranks hold the set.
#[allow(clippy::too_many_arguments)]
pub fn fill_symmetric_lists_of_rows<const D: usize>(
    domain: &Domain<D>,
    positions: &[Vector<D>],
    ids: &[u64],
    whole: Option<Whole<D>>,
    radii: &[f64],
    largest: f64,
    rows: &[usize],
    owned: usize,
    lists: &mut NeighbourLists,
    levels: &mut LevelSearches<D>,
) -> Result<(), SearchError> {
    let n = positions.len();
    assert_eq!(radii.len(), n, "one radius per particle");
    assert_eq!(ids.len(), n, "one id per particle");
    assert!(owned <= n, "{owned} rows of {n} particles");
    // The cells of the whole set, also for the searches over one level's
    // particles: their order is then that of any rank holding them.
    let whole = Some(match whole {
        Some(whole) => whole,
        None => Whole { bounds: check_positions(domain, positions)?, count: n },
    });
    // Each row's neighbours from its own level (in its search's order), and those
    // found from the shallower levels (whose reach is the wider).
    let mut found: Vec<Vec<u32>> = vec![Vec::new(); rows.len()];
    let mut wider: Vec<Vec<u32>> = vec![Vec::new(); rows.len()];
    let mut slot = vec![usize::MAX; owned];
    for (s, &i) in rows.iter().enumerate() {
        slot[i] = s;
    }
    // Each row's own level: every neighbour within the level's radius.
    let mut deepest_row_level = 0;
    for_each_level(
        domain,
        positions,
        ids,
        whole,
        largest,
        rows.iter().map(|&i| (i, radii[i])),
        Some(radii),
        levels,
        |search, _, members| {
            let rows_found: Vec<Vec<u32>> = members
                .par_iter()
                .map_init(Vec::new, |row: &mut Vec<u32>, &i| {
                    row.clear();
                    // Within the level, a reach capped at its radius keeps the
                    // same pairs; one whose reach is wider joins from its own level.
                    search.for_each_neighbour_reaching(i, radii[i], |j| row.push(j as u32));
                    row.to_vec()
                })
                .collect();
            for (&i, row) in members.iter().zip(rows_found) {
                found[slot[i]] = row;
            }
        },
    )?;
    for &i in rows {
        deepest_row_level = deepest_row_level.max(level_of(radii[i], largest).0);
    }
    // The particles of each level shallower than a row's: those whose reach
    // may exceed the row's level radius.
    // A particle is shallower than level `d` exactly where that level's radius does not cover it.
    let deepest_radius = largest * half_power(deepest_row_level);
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); LEVELS];
    for (j, &radius) in radii.iter().enumerate() {
        if radius > deepest_radius {
            members[level_of(radius, largest).0].push(j);
        }
    }
    for (k, level) in members.iter().enumerate() {
        if level.is_empty() {
            continue;
        }
        let radius = largest * half_power(k);
        let points: Vec<Vector<D>> = level.iter().map(|&j| positions[j]).collect();
        let level_ids: Vec<u64> = level.iter().map(|&j| ids[j]).collect();
        let mut search = NeighbourSearch::new(Method::CompactHash, *domain, radius)?;
        // In id order within the whole set's cells: the order of the ids and positions alone.
        search.update_in_id_order(&points, &level_ids, whole)?;
        let extra: Vec<(usize, Vec<u32>)> = rows
            .par_iter()
            .enumerate()
            .filter(|&(_, &i)| level_of(radii[i], largest).0 > k)
            .map(|(s, &i)| {
                let mut row = Vec::new();
                search.for_each_within(positions[i], |m, _, r| {
                    let j = level[m];
                    // Those within the row's level radius are in its own search's part already.
                    if j != i && r < radii[j] && !found[s].contains(&(j as u32)) {
                        row.push(j as u32);
                    }
                });
                (s, row)
            })
            .collect();
        for (s, row) in extra {
            wider[s].extend(row);
        }
    }
    lists.row_of.clear();
    lists.fill_chunks(owned, |first, chunk| {
        for &s in &slot[first..(first + CHUNK_ROWS).min(owned)] {
            if s != usize::MAX {
                chunk.indices.extend_from_slice(&found[s]);
                chunk.indices.extend_from_slice(&wider[s]);
            }
            chunk.ends.push(chunk.indices.len() as u32);
        }
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Domain;
    use crate::math::Vector;
    use crate::neighbours::Method;

    /// Positions clustered towards one corner, and radii that vary by a factor
    /// of eight, some exactly at a pair's distance.
    fn cloud(domain: &Domain<2>) -> (Vec<Vector<2>>, Vec<f64>) {
        let n = 600;
        let mut x: Vec<Vector<2>> = (0..n)
            .map(|i| {
                let (s, t) = ((i as f64 * 0.618_034).fract(), (i as f64 * 0.754_877).fract());
                domain.wrap(Vector::new([s * s, t]))
            })
            .collect();
        x.push(Vector::new([0.5, 0.5]));
        x.push(Vector::new([0.5625, 0.5])); // 0.0625 from the last: exactly a radius below
        let mut h: Vec<f64> = (0..x.len()).map(|i| 0.02 + 0.14 * (i as f64 * 0.414).fract()).collect();
        let last = h.len() - 1;
        h[last] = 0.0625;
        (x, h)
    }

    #[test]
    fn lists_are_brute_force() {
        for periodic in [false, true] {
            let domain = if periodic { Domain::<2>::periodic_cube(1.0) } else { Domain::<2>::open_cube(1.0) }.unwrap();
            let (x, h) = cloud(&domain);
            let largest = h.iter().copied().fold(0.0, f64::max);
            for method in Method::ALL {
                let mut search = NeighbourSearch::new(method, domain, largest).unwrap();
                search.update(&x).unwrap();
                for reach in [Reach::Gather, Reach::Symmetric] {
                    let mut lists = NeighbourLists::new();
                    fill_adaptive_lists(&search, &h, reach, &mut lists);
                    let mut pairs = 0;
                    for i in 0..x.len() {
                        let mut got = lists.neighbours(i).to_vec();
                        got.sort_unstable();
                        let within = |j: usize| {
                            let r = domain.separation(x[i], x[j]).norm();
                            match reach {
                                Reach::Gather => r < h[i],
                                Reach::Symmetric => r < h[i] || r < h[j],
                            }
                        };
                        let want: Vec<u32> = (0..x.len()).filter(|&j| j != i && within(j)).map(|j| j as u32).collect();
                        assert_eq!(got, want, "{method:?} {reach:?} periodic {periodic}, particle {i}");
                        pairs += got.len();
                    }
                    assert!(pairs > x.len(), "the cloud has pairs");
                }
            }
        }
    }

    /// The brute-force lists of `reach`, sorted by index.
    fn brute_force<const D: usize>(domain: &Domain<D>, x: &[Vector<D>], h: &[f64], reach: Reach, i: usize) -> Vec<u32> {
        let within = |j: usize| {
            let r = domain.separation(x[i], x[j]).norm();
            match reach {
                Reach::Gather => r < h[i],
                Reach::Symmetric => r < h[i] || r < h[j],
            }
        };
        (0..x.len()).filter(|&j| j != i && within(j)).map(|j| j as u32).collect()
    }

    #[test]
    fn levelled_lists_are_brute_force_in_an_order_of_the_ids_and_positions() {
        for periodic in [false, true] {
            let domain = if periodic { Domain::<2>::periodic_cube(1.0) } else { Domain::<2>::open_cube(1.0) }.unwrap();
            let (x, mut h) = cloud(&domain);
            // Radii over four orders of magnitude: the deepest level holds the
            // smallest ones, and every level has members.
            for (i, radius) in h.iter_mut().enumerate().step_by(7) {
                *radius *= 10f64.powi(-(((i / 7) % 4) as i32));
            }
            let largest = h.iter().copied().fold(0.0, f64::max);
            let occupied: std::collections::BTreeSet<usize> = h.iter().map(|&r| level_of(r, largest).0).collect();
            assert!(occupied.contains(&0) && occupied.contains(&(LEVELS - 1)), "levels {occupied:?}");
            let mut levels = LevelSearches::default();
            // Ids in an order unrelated to the indices.
            let ids: Vec<u64> = (0..x.len() as u64).map(|i| (i * 7919) % 1_000_003).collect();
            for reach in [Reach::Gather, Reach::Symmetric] {
                let mut lists = NeighbourLists::new();
                fill_adaptive_lists_in_levels(
                    &domain,
                    &x,
                    &ids,
                    None,
                    &h,
                    largest,
                    reach,
                    x.len(),
                    &mut lists,
                    &mut levels,
                )
                .unwrap();
                // The same set in reverse index order: each row's neighbours,
                // as ids, come in the same order (it depends on the ids and
                // positions alone, as on any number of ranks).
                let x_r: Vec<Vector<2>> = x.iter().rev().copied().collect();
                let ids_r: Vec<u64> = ids.iter().rev().copied().collect();
                let h_r: Vec<f64> = h.iter().rev().copied().collect();
                let mut lists_r = NeighbourLists::new();
                fill_adaptive_lists_in_levels(
                    &domain,
                    &x_r,
                    &ids_r,
                    None,
                    &h_r,
                    largest,
                    reach,
                    x.len(),
                    &mut lists_r,
                    &mut levels,
                )
                .unwrap();
                let mut pairs = 0;
                for i in 0..x.len() {
                    let got = lists.neighbours(i).to_vec();
                    let as_ids = |row: &[u32], ids: &[u64]| row.iter().map(|&j| ids[j as usize]).collect::<Vec<_>>();
                    assert_eq!(
                        as_ids(&got, &ids),
                        as_ids(lists_r.neighbours(x.len() - 1 - i), &ids_r),
                        "{reach:?} periodic {periodic}: row {i}'s order depends on the indices"
                    );
                    let mut sorted = got.clone();
                    sorted.sort_unstable();
                    assert_eq!(
                        sorted,
                        brute_force(&domain, &x, &h, reach, i),
                        "{reach:?} periodic {periodic}, row {i}"
                    );
                    pairs += got.len();
                }
                assert!(pairs > x.len(), "the cloud has pairs");
            }
        }
    }

    #[test]
    fn levelled_rows_of_a_part_see_every_particle() {
        // The first rows only (a rank's own): their neighbours among all.
        let domain = Domain::<2>::open_cube(1.0).unwrap();
        let (x, h) = cloud(&domain);
        let largest = h.iter().copied().fold(0.0, f64::max);
        let ids: Vec<u64> = (0..x.len() as u64).collect();
        let rows = 200;
        let mut lists = NeighbourLists::new();
        let mut levels = LevelSearches::default();
        fill_adaptive_lists_in_levels(
            &domain,
            &x,
            &ids,
            None,
            &h,
            largest,
            Reach::Symmetric,
            rows,
            &mut lists,
            &mut levels,
        )
        .unwrap();
        assert_eq!(lists.len(), rows);
        for i in 0..rows {
            let mut got = lists.neighbours(i).to_vec();
            got.sort_unstable();
            assert_eq!(got, brute_force(&domain, &x, &h, Reach::Symmetric, i), "row {i}");
        }
    }

    #[test]
    fn kept_level_searches_give_the_lists_of_new_ones() {
        // Searches kept from earlier calls (the same radii, then others, then
        // moved particles, some across cells) give the lists of new searches.
        let domain = Domain::<2>::periodic_cube(1.0).unwrap();
        let (mut x, h) = cloud(&domain);
        let ids: Vec<u64> = (0..x.len() as u64).map(|i| (i * 7919) % 1_000_003).collect();
        let rows: Vec<usize> = (0..x.len()).step_by(2).collect();
        let mut kept = LevelSearches::default();
        for round in 0..6 {
            let scale = if round % 3 == 2 { 0.7 } else { 1.0 };
            let radii: Vec<f64> = h.iter().map(|r| r * scale).collect();
            let largest = radii.iter().copied().fold(0.0, f64::max);
            let lists_of = |levels: &mut LevelSearches<2>, x: &[Vector<2>]| {
                let mut lists = NeighbourLists::new();
                fill_symmetric_lists_of_rows(
                    &domain,
                    x,
                    &ids,
                    None,
                    &radii,
                    largest,
                    &rows,
                    x.len(),
                    &mut lists,
                    levels,
                )
                .unwrap();
                (0..x.len()).map(|i| lists.neighbours(i).to_vec()).collect::<Vec<_>>()
            };
            assert_eq!(lists_of(&mut kept, &x), lists_of(&mut LevelSearches::default(), &x), "round {round}");
            assert!(kept.kept.len() <= KEPT_LEVELS);
            if round >= 3 {
                for (i, xi) in x.iter_mut().enumerate() {
                    *xi = domain.wrap(*xi + Vector::from_fn(|k| 0.004 * ((i * (k + 3)) as f64 * 0.37).sin()));
                }
            }
        }
    }

    #[test]
    fn symmetric_rows_of_a_subset_are_the_brute_force_lists() {
        // Every third of the first 200 (the active ones of a substep); the rest empty.
        for periodic in [false, true] {
            let domain = if periodic { Domain::<2>::periodic_cube(1.0) } else { Domain::<2>::open_cube(1.0) }.unwrap();
            let (x, h) = cloud(&domain);
            let largest = h.iter().copied().fold(0.0, f64::max);
            let ids: Vec<u64> = (0..x.len() as u64).collect();
            let owned = 200;
            let rows: Vec<usize> = (0..owned).step_by(3).collect();
            let mut lists = NeighbourLists::new();
            let mut levels = LevelSearches::default();
            fill_symmetric_lists_of_rows(&domain, &x, &ids, None, &h, largest, &rows, owned, &mut lists, &mut levels)
                .unwrap();
            assert_eq!(lists.len(), owned);
            let mut pairs = 0;
            for i in 0..owned {
                let expected = if i % 3 == 0 { brute_force(&domain, &x, &h, Reach::Symmetric, i) } else { Vec::new() };
                let mut got = lists.neighbours(i).to_vec();
                got.sort_unstable();
                assert_eq!(got, expected, "row {i}");
                pairs += expected.len();
            }
            assert!(pairs > rows.len(), "the rows have neighbours");
        }
    }

    #[test]
    fn a_level_covers_its_radius_and_no_deeper_one_does() {
        let largest = 0.3;
        for radius in [0.3, 0.15, 0.15 * (1.0 + 1e-15), 0.0375, 0.03, 1e-3, 1e-9] {
            let (k, level) = level_of(radius, largest);
            assert!(level >= radius, "{radius}: level {k} at {level}");
            assert!(k == LEVELS - 1 || 0.5 * level < radius, "{radius}: level {k} is not the deepest");
        }
        assert_eq!(level_of(0.15, 0.3), (1, 0.15), "a radius on a level's edge belongs to it");
        assert_eq!(level_of(1e-9, 0.3).0, LEVELS - 1, "the deepest level takes the smallest radii");
        // Against the definition, on radii at and beside every level's edge.
        for largest in [0.3, 1.0, 0.1 + 0.2, 7.0 / 3.0] {
            for k in 0..LEVELS + 2 {
                let edge = largest * 0.5f64.powi(k as i32);
                for radius in [edge, edge.next_up(), edge.next_down(), edge * 0.75, edge * 1.3] {
                    if radius > largest {
                        continue;
                    }
                    let deepest = (0..LEVELS).rev().find(|&d| largest * 0.5f64.powi(d as i32) >= radius).unwrap();
                    assert_eq!(
                        level_of(radius, largest),
                        (deepest, largest * 0.5f64.powi(deepest as i32)),
                        "{radius} of {largest}"
                    );
                }
            }
        }
    }

    #[test]
    fn symmetric_lists_hold_each_pair_both_ways() {
        let domain = Domain::<2>::open_cube(1.0).unwrap();
        let (x, h) = cloud(&domain);
        let mut search = NeighbourSearch::new(Method::Grid, domain, 0.16).unwrap();
        search.update(&x).unwrap();
        let mut lists = NeighbourLists::new();
        fill_adaptive_lists(&search, &h, Reach::Symmetric, &mut lists);
        for i in 0..x.len() {
            for &j in lists.neighbours(i) {
                assert!(lists.neighbours(j as usize).contains(&(i as u32)), "{i} → {j} but not back");
            }
        }
        // The pair exactly one radius apart is not a neighbour of the gather lists.
        let last = x.len() - 1;
        fill_adaptive_lists(&search, &h, Reach::Gather, &mut lists);
        assert!(!lists.neighbours(last).contains(&(last as u32 - 1)));
    }

    #[test]
    #[should_panic(expected = "exceeds the search radius")]
    fn a_search_narrower_than_a_radius_is_refused() {
        let domain = Domain::<2>::open_cube(1.0).unwrap();
        let (x, h) = cloud(&domain);
        let mut search = NeighbourSearch::new(Method::Grid, domain, 0.1).unwrap();
        search.update(&x).unwrap();
        fill_adaptive_lists(&search, &h, Reach::Gather, &mut NeighbourLists::new());
    }
}
