use super::*;
use crate::comm::{Communicator, Threads};
use crate::domain::Domain;
use crate::fields::PerParticle;
use crate::fields::tests::Points;
use crate::math::Vector;
use crate::setup::{lattice, random_positions};

/// Rank counts every multi-rank test runs over.
const RANKS: [usize; 5] = [1, 2, 3, 4, 7];

/// Points of a test: a random set with some on cell faces and some repeated.
fn points<const D: usize>(domain: &Domain<D>, n: usize, width: f64, seed: u64) -> Vec<Vector<D>> {
    let mut x = random_positions(n, domain, seed);
    // On cell faces: coordinates that are whole multiples of the cell size.
    let grid = KeyGrid::new(domain, width).unwrap();
    let size = grid.cell_size();
    for (i, p) in x.iter_mut().enumerate().take(n / 4) {
        let k = i % D;
        p[k] = domain.min()[k] + size[k] * ((i / D) % grid.dims()[k] as usize) as f64;
    }
    // Duplicates: exact copies of earlier points.
    let copies: Vec<Vector<D>> = x.iter().step_by(17).copied().collect();
    x.extend(copies);
    x
}

/// The ids of every point within `reach` of point `i`, by brute force.
fn brute_neighbours<const D: usize>(domain: &Domain<D>, set: &Points<D>, i: usize, reach: f64) -> Vec<u64> {
    let mut ids: Vec<u64> = (0..set.len())
        .filter(|&j| j != i && domain.separation(set.position[i], set.position[j]).norm_squared() < reach * reach)
        .map(|j| set.id[j])
        .collect();
    ids.sort_unstable();
    ids
}

/// The distributed decomposition of `all` on each rank count: from a
/// round-robin start, balance, migrate, build the halo and exchange ghosts;
/// then check ownership, splitters, ids and halo completeness on every rank.
fn check_distributed<const D: usize>(domain: Domain<D>, all: Points<D>, reach: f64) {
    let grid = KeyGrid::new(&domain, reach).unwrap();
    let expected: Vec<Vec<u64>> = (0..all.len()).map(|i| brute_neighbours(&domain, &all, i, reach)).collect();
    let by_id: std::collections::HashMap<u64, usize> = all.id.iter().enumerate().map(|(i, &id)| (id, i)).collect();
    for ranks in RANKS {
        let results = Threads::run(ranks, |comm| {
            let me = comm.rank();
            let mut set = all.clone();
            let mine: Vec<usize> = (0..all.len()).filter(|i| i % comm.size() == me).collect();
            crate::fields::select(&mut set, &mine);
            // Costs: one plus a weight that varies, so the balance is by cost.
            let keys: Vec<u64> = set.position.iter().map(|&x| grid.key_of(x)).collect();
            let costs: Vec<u64> = set.id.iter().map(|&id| 1 + id % 5).collect();
            let (partition, rank_costs) = balance(comm, &cell_costs(&keys, &costs));
            migrate(comm, &grid, &partition, &mut set);
            let halo = Halo::new(comm, &grid, &partition, &set, reach);
            let mut ghosts = Points::<D>::default();
            for message in halo.receive(comm, &set) {
                crate::fields::unpack(&mut ghosts, &message);
            }
            // Every owned particle: its neighbours among owned and ghosts are
            // the global ones.
            let owned = set.len();
            let mut local = set.clone();
            let message = crate::fields::pack(&ghosts, &(0..ghosts.len()).collect::<Vec<_>>());
            crate::fields::unpack(&mut local, &message);
            let complete =
                (0..owned).all(|i| brute_neighbours(&domain, &local, i, reach) == expected[by_id[&local.id[i]]]);
            let owners_right = set.position.iter().all(|&x| partition.owner(grid.key_of(x)) == me);
            let sorted = set.position.iter().zip(&set.id).map(|(&x, &id)| (grid.key_of(x), id)).collect::<Vec<_>>();
            let in_order = sorted.windows(2).all(|w| w[0] < w[1]);
            let values_travelled = set.id.iter().zip(&set.value).all(|(&id, &v)| v == id as f64 / 2.0)
                && ghosts.id.iter().zip(&ghosts.flag).all(|(&id, &f)| f == (id % 3 == 0));
            (partition, rank_costs, set.id.clone(), complete, owners_right, in_order, values_travelled, ghosts.len())
        });
        let mut ids: Vec<u64> = Vec::new();
        let first = &results[0].0;
        for (rank, (partition, costs, owned, complete, owners_right, in_order, values, _)) in results.iter().enumerate()
        {
            assert_eq!(partition, first, "the splitters of rank {rank} of {ranks} differ from rank 0's");
            assert!(*complete, "rank {rank} of {ranks} misses neighbours (D = {D})");
            assert!(*owners_right && *in_order && *values, "rank {rank} of {ranks}");
            assert_eq!(costs.iter().sum::<u64>(), all.id.iter().map(|&id| 1 + id % 5).sum::<u64>());
            ids.extend(owned);
        }
        ids.sort_unstable();
        assert_eq!(ids, all.id, "ids are not conserved on {ranks} ranks");
        if ranks == 1 {
            assert_eq!(results[0].7, 0, "one rank has no ghosts");
        }
    }
}

#[test]
fn every_particle_is_owned_once_and_every_halo_is_complete_1d_2d_3d() {
    let periodic = Domain::<1>::new(Vector::zeros(), Vector::new([1.0]), [true]).unwrap();
    check_distributed(periodic, Points::new(points(&periodic, 300, 0.03, 1)), 0.03);
    let open = Domain::<1>::new(Vector::new([-1.0]), Vector::new([1.0]), [false]).unwrap();
    check_distributed(open, Points::new(points(&open, 300, 0.05, 2)), 0.05);
    let mixed = Domain::<2>::new(Vector::zeros(), Vector::new([1.0, 0.5]), [true, false]).unwrap();
    check_distributed(mixed, Points::new(points(&mixed, 600, 0.07, 3)), 0.07);
    let periodic = Domain::<3>::periodic_cube(1.0).unwrap();
    check_distributed(periodic, Points::new(points(&periodic, 800, 0.15, 4)), 0.15);
    let open = Domain::<3>::open_cube(1.0).unwrap();
    check_distributed(open, Points::new(points(&open, 800, 0.2, 5)), 0.2);
}

#[test]
fn a_reach_beyond_one_cell_takes_more_layers() {
    // Cells of 0.1 and a reach of 0.25: three layers of cells.
    let domain = Domain::<2>::periodic_cube(1.0).unwrap();
    let grid = KeyGrid::new(&domain, 0.1).unwrap();
    let all = Points::new(points(&domain, 400, 0.1, 6));
    let reach = 0.25;
    let keys: Vec<u64> = all.position.iter().map(|&x| grid.key_of(x)).collect();
    let partition = Partition::balanced(&cell_costs(&keys, &vec![1; keys.len()]), 4);
    let mut order: Vec<usize> = (0..all.len()).collect();
    order.sort_by_key(|&i| keys[i]);
    for r in 0..4 {
        let owned: Vec<usize> = order.iter().copied().filter(|&i| partition.owner(keys[i]) == r).collect();
        let positions: Vec<Vector<2>> = owned.iter().map(|&i| all.position[i]).collect();
        let sends = Halo::destinations(&grid, &partition, &positions, reach, r);
        // Every pair (i owned by r, j owned by s ≠ r) within the reach: i is sent to s.
        for (k, &i) in owned.iter().enumerate() {
            for (&key, &x) in keys.iter().zip(&all.position) {
                let s = partition.owner(key);
                if s != r && domain.separation(all.position[i], x).norm() < reach {
                    let sent = sends.iter().find(|(d, _)| *d == s).is_some_and(|(_, v)| v.contains(&k));
                    assert!(sent, "particle {i} of rank {r} is not sent to rank {s}");
                }
            }
        }
    }
}

#[test]
fn splitters_balance_cost_in_integers() {
    // Ten cells of cost 1..=10: total 55; two ranks split nearest 27.5.
    let cells: Vec<(u64, u64)> = (0..10).map(|k| (k * 3, k + 1)).collect();
    let p = Partition::balanced(&cells, 2);
    assert_eq!(p.starts(), [0, 21]); // rank 0 takes 1+…+7 = 28, 0.5 above half the total; 21 would be 6.5 below
    assert_eq!(p.costs(&cells), [28, 27]);
    assert_eq!(p.owner(20), 0);
    assert_eq!(p.owner(21), 1);
    assert_eq!(p.owner(u64::MAX - 1), 1);
    // More ranks than cells: empty ranks, every key still owned once.
    let few = [(5u64, 3u64), (9, 3)];
    let p = Partition::balanced(&few, 7);
    assert_eq!(p.costs(&few).iter().sum::<u64>(), 6);
    assert_eq!(p.costs(&few).iter().filter(|&&c| c > 0).count(), 2);
    let empty = Partition::balanced(&[], 3);
    assert_eq!(empty.owner(12), empty.owner(0));
    assert_eq!(imbalance(&[2, 2, 2]), 1.0);
    assert_eq!(imbalance(&[3, 1]), 1.5);
    assert_eq!(Partition::all_on_first(3).owner(1 << 62), 0);
}

#[test]
fn uniform_lattices_balance_within_five_percent() {
    for ranks in RANKS {
        let x: Vec<Vector<3>> = lattice(24, 1.0);
        let domain = Domain::<3>::periodic_cube(1.0).unwrap();
        let reach = 2.0 / 24.0;
        let active = vec![true; x.len()];
        let costs = particle_costs(&domain, &x, &vec![reach; x.len()], &active).unwrap();
        let grid = KeyGrid::new(&domain, reach).unwrap();
        let report = Report::new(&grid, &x, &costs, reach, ranks, 100);
        assert!(report.imbalance <= 1.05, "{ranks} ranks: imbalance {}", report.imbalance);
        assert_eq!(report.per_rank.iter().map(|r| r.owned).sum::<usize>(), x.len());
        let x2: Vec<Vector<2>> = lattice(100, 1.0);
        let domain = Domain::<2>::periodic_cube(1.0).unwrap();
        let reach = 3.0 / 100.0;
        let costs = particle_costs(&domain, &x2, &vec![reach; x2.len()], &vec![true; x2.len()]).unwrap();
        let grid = KeyGrid::new(&domain, reach).unwrap();
        let report = Report::new(&grid, &x2, &costs, reach, ranks, 100);
        assert!(report.imbalance <= 1.05, "2D, {ranks} ranks: imbalance {}", report.imbalance);
        if ranks == 1 {
            assert_eq!((report.ghost_fraction, report.bytes_per_step, report.max_neighbour_ranks), (0.0, 0, 0));
        } else {
            assert!(report.ghost_fraction > 0.0 && report.max_neighbour_ranks >= 1);
            let ghosts: usize = report.per_rank.iter().map(|r| r.ghosts).sum();
            assert_eq!(report.bytes_per_step, 100 * ghosts as u64);
        }
    }
}

#[test]
fn the_dam_break_balances_within_ten_percent() {
    let (scene, _) = crate::scene::Scene::load("dam-break-2d").unwrap();
    let sim = crate::simulation::Simulation::<2>::from_scene(&scene).unwrap();
    let reach = sim.model.support_radius;
    let x = &sim.particles.position;
    let active: Vec<bool> = sim.wall.iter().map(|w| !w).collect();
    let costs = particle_costs(&sim.domain, x, &vec![reach; x.len()], &active).unwrap();
    let grid = KeyGrid::new(&sim.domain, reach).unwrap();
    for ranks in RANKS {
        let report = Report::new(&grid, x, &costs, reach, ranks, 1);
        assert!(report.imbalance <= 1.10, "{ranks} ranks: imbalance {}", report.imbalance);
    }
}
