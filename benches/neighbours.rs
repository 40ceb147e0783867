//! Criterion benchmarks of the neighbour search: 100k uniform random points in
//! 3D with ~50 neighbours, every method but brute force.
//! `sph bench neighbours` measures larger sets.

use criterion::{Criterion, criterion_group, criterion_main};
use sph::domain::Domain;
use sph::math::Vector;
use sph::neighbours::{Method, NeighbourLists, NeighbourSearch};
use sph::setup::random_positions;
use std::hint::black_box;

fn points(n: usize, neighbours: f64) -> (Domain<3>, Vec<Vector<3>>) {
    let side = (n as f64 * 4.0 / 3.0 * std::f64::consts::PI / neighbours).cbrt();
    let domain = Domain::open_cube(side).unwrap();
    (domain, random_positions(n, &domain, 1))
}

fn search(c: &mut Criterion) {
    let (domain, positions) = points(100_000, 50.0);
    let mut group = c.benchmark_group("neighbours-100k-3d");
    group.sample_size(20);
    for method in Method::ALL.into_iter().filter(|&m| m != Method::Brute) {
        let mut s = NeighbourSearch::new(method, domain, 1.0).unwrap();
        s.update(&positions).unwrap();
        let order = s.spatial_order();
        let sorted: Vec<Vector<3>> = order.iter().map(|&k| positions[k]).collect();
        let mut lists = NeighbourLists::new();
        group.bench_function(format!("{method}/update+lists"), |b| {
            b.iter(|| {
                s.update(black_box(&sorted)).unwrap();
                s.fill_lists(&mut lists);
                black_box(lists.pair_count())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, search);
criterion_main!(benches);
