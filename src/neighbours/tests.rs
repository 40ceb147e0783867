//! Every method against the brute-force reference: the same pairs, the same
//! separations to the last bit.

use super::*;
use proptest::prelude::*;

/// Each particle's neighbours as sorted `(j, r_ij bits, |r_ij| bits)`.
type PairSet = Vec<Vec<(usize, Vec<u64>, u64)>>;

fn pair_set<const D: usize>(method: Method, domain: Domain<D>, radius: f64, positions: &[Vector<D>]) -> PairSet {
    let mut search = NeighbourSearch::new(method, domain, radius).unwrap();
    search.update(positions).unwrap();
    (0..positions.len())
        .map(|i| {
            let mut list = Vec::new();
            search.for_each_neighbour(i, |j, r_ij, r| list.push((j, r_ij.0.map(f64::to_bits).to_vec(), r.to_bits())));
            list.sort();
            list
        })
        .collect()
}

/// The portable scalar filter, whatever the machine: its pair set.
fn scalar_grid_pair_set<const D: usize>(
    domain: Domain<D>,
    radius: f64,
    positions: &[Vector<D>],
) -> (PairSet, NeighbourLists) {
    let mut grid = Grid::with_isa(filter::Isa::Scalar);
    let bounds = check_positions(&domain, positions).unwrap();
    grid.rebuild(positions, &super::Extent { bounds, count: positions.len(), tie: None }, &domain, radius);
    let set = (0..positions.len())
        .map(|i| {
            let mut list = Vec::new();
            grid.for_each_neighbour(i, |j, r_ij, r| list.push((j, r_ij.0.map(f64::to_bits).to_vec(), r.to_bits())));
            list.sort();
            list
        })
        .collect();
    let mut lists = NeighbourLists::new();
    grid.fill_lists(&mut lists, None);
    (set, lists)
}

fn assert_all_methods_agree<const D: usize>(domain: Domain<D>, radius: f64, positions: &[Vector<D>]) {
    let reference = pair_set(Method::Brute, domain, radius, positions);
    let (scalar, scalar_lists) = scalar_grid_pair_set(domain, radius, positions);
    assert_eq!(scalar, reference, "the scalar grid filter");
    for method in Method::ALL {
        let found = pair_set(method, domain, radius, positions);
        for i in 0..positions.len() {
            assert_eq!(found[i], reference[i], "{method}: neighbours of particle {i} at {:?}", positions[i]);
        }
        // Lists and point queries agree with the closure.
        let mut search = NeighbourSearch::new(method, domain, radius).unwrap();
        search.update(positions).unwrap();
        let mut lists = NeighbourLists::new();
        search.fill_lists(&mut lists);
        assert_eq!(lists.len(), positions.len());
        if method == Method::Grid {
            assert_eq!(lists.to_csr(), scalar_lists.to_csr(), "vector and scalar filters fill the same lists");
        }
        // Skipped particles get empty lists; the others keep theirs.
        let skip: Vec<bool> = (0..positions.len()).map(|i| i % 3 == 1).collect();
        let mut partial = NeighbourLists::new();
        search.fill_lists_except(&mut partial, &skip);
        for (i, &skipped) in skip.iter().enumerate() {
            let expect: &[u32] = if skipped { &[] } else { lists.neighbours(i) };
            assert_eq!(partial.neighbours(i), expect, "{method}: list of {i} with skips");
        }
        for (i, expect) in reference.iter().enumerate() {
            let mut from_lists: Vec<usize> = lists.neighbours(i).iter().map(|&j| j as usize).collect();
            from_lists.sort();
            assert_eq!(from_lists, expect.iter().map(|e| e.0).collect::<Vec<_>>(), "{method}: list of {i}");
            let mut within = Vec::new();
            search.for_each_within(positions[i], |j, _, _| within.push(j));
            within.sort();
            let mut with_self: Vec<usize> = expect.iter().map(|e| e.0).chain([i]).collect();
            with_self.sort();
            assert_eq!(within, with_self, "{method}: point query at particle {i}");
            // Narrower queries: the reference's neighbours closer than the reach, in the full query's order.
            let mut full = Vec::new();
            search.for_each_neighbour(i, |j, _, r| full.push((j, r.to_bits())));
            for fraction in [1.0, 0.7, 0.45, 0.2] {
                let reach = radius * fraction;
                let mut narrow = Vec::new();
                search.for_each_neighbour_within(i, reach, |j, _, r| narrow.push((j, r.to_bits())));
                let expect: Vec<(usize, u64)> =
                    full.iter().copied().filter(|&(_, r)| f64::from_bits(r) < reach).collect();
                assert_eq!(narrow, expect, "{method}: neighbours of {i} within {reach}");
            }
        }
        // Symmetric reaches: every pair closer than the wider of the two, in the full query's order.
        let reaches: Vec<f64> =
            (0..positions.len()).map(|i| radius * (0.2 + 0.8 * (i as f64 * 0.618).fract())).collect();
        search.set_reaches(&reaches);
        for i in 0..positions.len() {
            let holds = |j: usize, r: f64| r < reaches[i].max(reaches[j]);
            let mut full = Vec::new();
            search.for_each_neighbour(i, |j, _, r| {
                if holds(j, r) {
                    full.push(j)
                }
            });
            // Exactly those, in the same order: the search drops the others itself.
            let mut reaching = Vec::new();
            search.for_each_neighbour_reaching(i, reaches[i], |j| reaching.push(j));
            assert_eq!(reaching, full, "{method}: neighbours of {i} reaching it or reached");
        }
    }
}

fn domain_with<const D: usize>(side: f64, periodic: [bool; D]) -> Domain<D> {
    Domain::new(Vector::zeros(), Vector::splat(side), periodic).unwrap()
}

fn positions_from<const D: usize>(raw: &[f64], side: f64) -> Vec<Vector<D>> {
    raw.chunks_exact(D).map(|c| Vector::from_fn(|k| (c[k] * side).min(side * (1.0 - f64::EPSILON)))).collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_sets_match_brute_force_1d(raw in prop::collection::vec(0.0..1.0f64, 0..120), periodic: bool, radius in 0.01..0.49f64) {
        let domain = domain_with::<1>(1.0, [periodic]);
        assert_all_methods_agree(domain, radius, &positions_from::<1>(&raw, 1.0));
    }

    #[test]
    fn random_sets_match_brute_force_2d(raw in prop::collection::vec(0.0..1.0f64, 0..400), periodic: [bool; 2], radius in 0.02..0.49f64) {
        let domain = domain_with::<2>(2.0, periodic);
        assert_all_methods_agree(domain, radius * 2.0, &positions_from::<2>(&raw, 2.0));
    }

    #[test]
    fn random_sets_match_brute_force_3d(raw in prop::collection::vec(0.0..1.0f64, 0..900), periodic: [bool; 3], radius in 0.05..0.49f64) {
        let domain = domain_with::<3>(1.0, periodic);
        assert_all_methods_agree(domain, radius, &positions_from::<3>(&raw, 1.0));
    }

    #[test]
    fn clustered_open_sets_match_brute_force(raw in prop::collection::vec(-50.0..50.0f64, 0..300), radius in 0.5..20.0f64) {
        // Open domain, particles far outside the nominal box: the grid follows their bounding box.
        let domain = domain_with::<3>(1.0, [false; 3]);
        let positions: Vec<Vector<3>> = raw.chunks_exact(3).map(|c| Vector::new([c[0], c[1] * c[1] * 0.01, c[2]])).collect();
        assert_all_methods_agree(domain, radius, &positions);
    }
}

#[test]
fn pairs_exactly_at_the_radius_are_excluded_and_just_inside_included() {
    // Spacing 0.25 on a lattice with radius 0.25: neighbours at exactly H are not neighbours.
    let domain = domain_with::<2>(1.0, [true, true]);
    let lattice = crate::setup::lattice::<2>(4, 1.0);
    let exact = pair_set(Method::Brute, domain, 0.25, &lattice);
    assert!(exact.iter().all(|l| l.is_empty()), "pairs at exactly H must not count");
    assert_all_methods_agree(domain, 0.25, &lattice);
    let inside = 0.25_f64.next_up();
    let found = pair_set(Method::Grid, domain, inside, &lattice);
    assert!(found.iter().all(|l| l.len() == 4), "just above the spacing, each has its 4 lattice neighbours");
    assert_all_methods_agree(domain, inside, &lattice);
    // Open domain, a pair at exactly H and one a hair inside.
    let open = domain_with::<1>(1.0, [false]);
    let line = vec![Vector::new([0.0]), Vector::new([0.5]), Vector::new([1.0_f64.next_down()])];
    let found = pair_set(Method::Grid, open, 0.5, &line);
    assert_eq!(found[0].iter().map(|e| e.0).collect::<Vec<_>>(), Vec::<usize>::new());
    assert_eq!(found[1].iter().map(|e| e.0).collect::<Vec<_>>(), vec![2]);
    assert_all_methods_agree(open, 0.5, &line);
}

#[test]
fn particles_on_cell_faces_duplicates_and_tiny_sets() {
    for periodic in [[true; 3], [false; 3], [true, false, true]] {
        let domain = domain_with::<3>(1.0, periodic);
        // Every coordinate a multiple of the radius: particles sit on cell faces and corners.
        let radius = 0.125;
        let mut positions = Vec::new();
        for a in 0..8 {
            for b in [0usize, 3, 7] {
                positions.push(Vector::new([a as f64 * radius, b as f64 * radius, 0.0]));
            }
        }
        // Duplicates at one point.
        positions.extend([Vector::new([0.5, 0.5, 0.5]); 5]);
        assert_all_methods_agree(domain, radius, &positions);
        assert_all_methods_agree(domain, radius.next_up(), &positions);
        assert_all_methods_agree(domain, 0.3, &positions);
        // Empty and single-particle sets.
        assert_all_methods_agree::<3>(domain, radius, &[]);
        assert_all_methods_agree(domain, radius, &[Vector::new([0.9, 0.1, 0.5])]);
    }
    let dup = pair_set(Method::Grid, domain_with::<2>(1.0, [false; 2]), 0.1, &[Vector::new([0.3, 0.3]); 3]);
    assert!(dup.iter().all(|l| l.len() == 2 && l.iter().all(|e| e.2 == 0)));
}

#[test]
fn few_cells_across_a_periodic_box_are_not_visited_twice() {
    // L/H just above 2 and 3: two or three cells per periodic axis.
    for radius in [0.49, 0.34, 0.26] {
        let domain = domain_with::<2>(1.0, [true, true]);
        let positions =
            positions_from::<2>(&(0..200).map(|k| ((k * 7919) % 1000) as f64 / 1000.0).collect::<Vec<_>>(), 1.0);
        assert_all_methods_agree(domain, radius, &positions);
    }
}

#[test]
fn bad_radii_and_positions_are_refused() {
    let domain = domain_with::<2>(1.0, [true, false]);
    assert_eq!(NeighbourSearch::new(Method::Grid, domain, 0.0).unwrap_err(), SearchError::RadiusNotPositive(0.0));
    assert!(matches!(NeighbourSearch::new(Method::Grid, domain, -1.0), Err(SearchError::RadiusNotPositive(_))));
    assert!(matches!(NeighbourSearch::new(Method::Grid, domain, f64::NAN), Err(SearchError::RadiusNotPositive(_))));
    let err = NeighbourSearch::new(Method::Grid, domain, 0.5).unwrap_err();
    assert!(matches!(err, SearchError::RadiusTooLarge { axis: 0, .. }), "{err}");
    // Open axes allow any radius.
    assert!(NeighbourSearch::new(Method::Grid, domain_with::<2>(1.0, [false; 2]), 7.0).is_ok());
    for method in Method::ALL {
        let mut search = NeighbourSearch::new(method, domain, 0.1).unwrap();
        let err = search.update(&[Vector::new([0.5, 0.5]), Vector::new([0.5, f64::NAN])]).unwrap_err();
        assert!(matches!(err, SearchError::NonFinite { index: 1, .. }), "{err}");
        let err = search.update(&[Vector::new([f64::INFINITY, 0.5])]).unwrap_err();
        assert!(matches!(err, SearchError::NonFinite { index: 0, .. }), "{err}");
        let err = search.update(&[Vector::new([1.0, 0.5])]).unwrap_err();
        assert!(matches!(err, SearchError::OutsidePeriodicBox { index: 0, axis: 0, .. }), "{err}");
        // Outside the nominal box on the open axis is fine.
        search.update(&[Vector::new([0.5, 7.5])]).unwrap();
    }
    assert!("octree".parse::<Method>().unwrap_err().to_string().contains("grid"));
}

#[test]
fn lists_are_identical_for_one_and_two_threads() {
    let domain = domain_with::<3>(1.0, [true; 3]);
    let positions = crate::setup::random_positions::<3>(20_000, &domain, 11);
    let lists_with = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            Method::ALL
                .iter()
                .filter(|&&m| m != Method::Brute)
                .map(|&m| {
                    let mut search = NeighbourSearch::new(m, domain, 0.08).unwrap();
                    search.update(&positions).unwrap();
                    let mut lists = NeighbourLists::new();
                    search.fill_lists(&mut lists);
                    lists
                })
                .collect::<Vec<_>>()
        })
    };
    let one = lists_with(1);
    let two = lists_with(2);
    assert!(one[0].pair_count() > 20_000 * 30);
    for (a, b) in one.iter().zip(&two) {
        assert_eq!(a.to_csr(), b.to_csr());
    }
}

#[test]
fn an_updated_search_gives_the_lists_of_a_fresh_one() {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    for periodic in [[true; 3], [false; 3]] {
        let domain = domain_with::<3>(1.0, periodic);
        let mut positions = crate::setup::random_positions::<3>(20_000, &domain, 3);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let jitter = Normal::new(0.0, 0.002).unwrap();
        for method in Method::ALL.into_iter().filter(|&m| m != Method::Brute) {
            let mut search = NeighbourSearch::new(method, domain, 0.05).unwrap();
            search.update(&positions).unwrap();
            for _ in 0..3 {
                for x in &mut positions {
                    *x = domain.wrap(*x + Vector::from_fn(|_| jitter.sample(&mut rng)));
                }
                search.update(&positions).unwrap();
                let mut updated = NeighbourLists::new();
                search.fill_lists(&mut updated);
                let mut fresh = NeighbourSearch::new(method, domain, 0.05).unwrap();
                fresh.update(&positions).unwrap();
                let mut again = NeighbourLists::new();
                fresh.fill_lists(&mut again);
                assert_eq!(updated.to_csr(), again.to_csr(), "{method}, periodic {periodic:?}");
            }
        }
    }
}

/// The neighbour ids of every particle, in the order visited, by id of the particle.
fn visit_orders<const D: usize>(
    method: Method,
    domain: Domain<D>,
    radius: f64,
    positions: &[Vector<D>],
    ids: &[u64],
    whole: Option<Whole<D>>,
) -> std::collections::BTreeMap<u64, (Vec<u64>, Vec<u64>)> {
    let mut search = NeighbourSearch::new(method, domain, radius).unwrap();
    // First with a few particles elsewhere along the periodic x axis: the
    // second update moves them back on the incremental path where there is one.
    let moved: Vec<Vector<D>> = positions
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            let mut y = x;
            if ids[i].is_multiple_of(16) {
                y[0] += 0.1;
            }
            domain.wrap(y)
        })
        .collect();
    search.update_in_id_order(&moved, ids, whole).unwrap();
    search.update_in_id_order(positions, ids, whole).unwrap();
    let mut lists = NeighbourLists::new();
    search.fill_lists(&mut lists);
    (0..positions.len())
        .map(|i| {
            let mut visited = Vec::new();
            search.for_each_neighbour(i, |j, _, _| visited.push(ids[j]));
            let listed = lists.neighbours(i).iter().map(|&j| ids[j as usize]).collect();
            (ids[i], (visited, listed))
        })
        .collect()
}

/// A search in id order visits the neighbours of a particle in the same
/// order however the particles are stored, and on a part of the set that
/// holds its neighbours, sized by the whole: the order a distributed run
/// relies on.
#[test]
fn id_order_does_not_depend_on_storage_or_on_the_rest_of_the_set() {
    let domain = Domain::<2>::new(Vector::zeros(), Vector::new([1.0, 0.6]), [true, false]).unwrap();
    let radius = 0.08;
    let mut positions = crate::setup::random_positions(700, &domain, 9);
    positions.extend(positions.clone().into_iter().step_by(23)); // duplicates
    let ids: Vec<u64> = (0..positions.len() as u64).map(|i| i * 7 + 3).collect();
    let bounds = check_positions(&domain, &positions).unwrap();
    let whole = Whole { bounds, count: positions.len() };
    // A reversed and interleaved storage order.
    let n = positions.len();
    let shuffle: Vec<usize> = (0..n).map(|k| (k * 389) % n).collect();
    assert!(crate::particles::is_permutation(&shuffle, n));
    let shuffled_x: Vec<Vector<2>> = shuffle.iter().map(|&i| positions[i]).collect();
    let shuffled_ids: Vec<u64> = shuffle.iter().map(|&i| ids[i]).collect();
    // The particles of the left 40% of the box (and, wrapped, near x = 1).
    let part: Vec<usize> = (0..n).filter(|&i| positions[i][0] < 0.4 || positions[i][0] > 0.95).collect();
    let part_x: Vec<Vector<2>> = part.iter().map(|&i| positions[i]).collect();
    let part_ids: Vec<u64> = part.iter().map(|&i| ids[i]).collect();
    for method in Method::ALL {
        let stored = visit_orders(method, domain, radius, &positions, &ids, None);
        let reordered = visit_orders(method, domain, radius, &shuffled_x, &shuffled_ids, None);
        assert_eq!(stored, reordered, "{method}: the order depends on the storage");
        for (id, (visited, listed)) in &stored {
            assert_eq!(visited, listed, "{method}: lists and queries differ for id {id}");
        }
        let sized = visit_orders(method, domain, radius, &positions, &ids, Some(whole));
        let on_part = visit_orders(method, domain, radius, &part_x, &part_ids, Some(whole));
        let mut checked = 0;
        for &i in &part {
            let id = ids[i];
            // Particles whose whole neighbourhood is in the part.
            if (0.1..0.3).contains(&positions[i][0]) {
                assert_eq!(on_part[&id], sized[&id], "{method}: id {id} at {:?}", positions[i]);
                checked += 1;
            }
        }
        assert!(checked > 100);
    }
}
