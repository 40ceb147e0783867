//! Criterion benchmarks of the neighbour search: 100k uniform random points in
//! 3D with ~50 neighbours, every method but brute force; and the lists of
//! adaptive radii over a centrally concentrated cloud, one search at the
//! largest radius against searches in levels.
//! `sph bench neighbours` measures larger sets.

use criterion::{Criterion, criterion_group, criterion_main};
use sph::domain::Domain;
use sph::math::Vector;
use sph::neighbours::{
    Method, NeighbourLists, NeighbourSearch, Reach, fill_adaptive_lists, fill_adaptive_lists_in_levels,
};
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

/// `n` points of a sphere of radius 1 with density ∝ r^−2.5 (a collapsed
/// cloud's core inside its envelope) and the support radii that hold about
/// 58 neighbours at each one's radius: from 0.19 at the edge to ~50 times less
/// at the centre.
fn concentrated_cloud(n: usize) -> (Domain<3>, Vec<Vector<3>>, Vec<f64>) {
    let domain = Domain::open_cube(2.0).unwrap();
    let uniform = random_positions(4 * n, &Domain::<3>::open_cube(1.0).unwrap(), 7);
    let (slope, neighbours) = (2.5, 58.0);
    let mut x = Vec::with_capacity(n);
    let mut radii = Vec::with_capacity(n);
    for pair in uniform.chunks(2) {
        // A direction from the first point (normalised, inside the unit ball only),
        // a radius from the second by the inverse of the enclosed mass r^(3 − slope).
        let d = pair[0] * 2.0 - Vector::splat(1.0);
        let norm = d.norm();
        if x.len() == n {
            break;
        }
        if !(1e-3..=1.0).contains(&norm) {
            continue;
        }
        let r = pair[1][0].max(1e-6).powf(1.0 / (3.0 - slope));
        x.push(d * (r / norm) + Vector::splat(1.0));
        let density = (3.0 - slope) * n as f64 * r.powf(-slope) / (4.0 * std::f64::consts::PI);
        radii.push((3.0 * neighbours / (4.0 * std::f64::consts::PI * density)).cbrt());
    }
    assert_eq!(x.len(), n, "enough directions inside the ball");
    (domain, x, radii)
}

fn adaptive(c: &mut Criterion) {
    let (domain, x, radii) = concentrated_cloud(50_000);
    let largest = radii.iter().copied().fold(0.0, f64::max);
    let ids: Vec<u64> = (0..x.len() as u64).collect();
    let mut group = c.benchmark_group("adaptive-lists-concentrated-3d");
    group.sample_size(10);
    let mut lists = NeighbourLists::new();
    group.bench_function("one-search/symmetric", |b| {
        b.iter(|| {
            let mut s = NeighbourSearch::new(Method::Grid, domain, largest).unwrap();
            s.update(&x).unwrap();
            fill_adaptive_lists(&s, &radii, Reach::Symmetric, &mut lists);
            black_box(lists.pair_count())
        })
    });
    group.bench_function("levels/symmetric", |b| {
        // New searches every time, as a first step builds them.
        b.iter(|| {
            fill_adaptive_lists_in_levels(
                &domain,
                &x,
                &ids,
                None,
                &radii,
                largest,
                Reach::Symmetric,
                x.len(),
                &mut lists,
                &mut sph::neighbours::LevelSearches::default(),
            )
            .unwrap();
            black_box(lists.pair_count())
        })
    });
    group.finish();
}

criterion_group!(benches, search, adaptive);
criterion_main!(benches);
