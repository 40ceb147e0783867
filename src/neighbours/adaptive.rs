//! Neighbour lists with a radius per particle, for adaptive smoothing lengths.
//!
//! A fixed-radius search whose radius is at least the largest `H_i` finds
//! every candidate; each particle's list then keeps the candidates within its
//! reach, with the same comparison `|r_ij| < H` as the fixed-radius search:
//! - [`Reach::Gather`]: `|r_ij| < H_i`, the density sum's neighbours;
//! - [`Reach::Symmetric`]: `|r_ij| < max(H_i, H_j)`, the forces' neighbours
//!   (every pair is then in both lists, as momentum conservation needs).
//!
//! The lists are exact: the tests compare them with brute force.

use super::{NeighbourLists, NeighbourSearch};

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
