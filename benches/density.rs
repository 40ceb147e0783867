//! Criterion benchmark of the density pass over neighbour lists already found:
//! 100k uniform random points in 3D, ~50 neighbours, Wendland C2.
//! `sph bench density` measures larger sets.

use criterion::{Criterion, criterion_group, criterion_main};
use sph::domain::Domain;
use sph::kernels::wendland::WendlandC2;
use sph::neighbours::{Method, NeighbourLists, NeighbourSearch};
use sph::physics::density::summation_from_lists;
use sph::setup::random_positions;
use std::hint::black_box;

fn density(c: &mut Criterion) {
    let n = 100_000;
    let side = (n as f64 * 4.0 / 3.0 * std::f64::consts::PI / 50.0).cbrt();
    let domain = Domain::<3>::open_cube(side).unwrap();
    let positions = random_positions(n, &domain, 1);
    let mut search = NeighbourSearch::new(Method::FASTEST, domain, 1.0).unwrap();
    search.update(&positions).unwrap();
    let order = search.spatial_order();
    let positions: Vec<_> = order.iter().map(|&k| positions[k]).collect();
    search.update(&positions).unwrap();
    let mut lists = NeighbourLists::new();
    search.fill_lists(&mut lists);
    let mass = vec![1.0; n];
    let mut rho = vec![0.0; n];
    c.bench_function("density-100k-3d-wendland-c2", |b| {
        b.iter(|| {
            summation_from_lists(WendlandC2, 1.0, &domain, &lists, black_box(&positions), &mass, &mut rho);
            black_box(rho[0])
        })
    });
}

criterion_group!(benches, density);
criterion_main!(benches);
