//! The Sedov–Taylor point explosion on a lattice, and the shock's radius
//! against the similarity solution ([`crate::exact::sedov1959`]).
//!
//! A square (cubic) lattice of spacing `dx` fills the box at density `ρ₀` and
//! the small pressure `p₀`; the energy `E` is added as heat to the particles
//! around the centre, weighted by the cubic spline of support [`DEPOSIT_RADIUS`]
//! spacings (so the blast starts a few smoothing lengths wide, not at one
//! particle, whose lattice position would set the shock's shape).

use crate::domain::Domain;
use crate::gas::{GasParticles, GasSimulation};
use crate::kernels::{Kernel, ScaledKernel, bspline::Cubic};
use crate::math::Vector;
use crate::physics::springel_hernquist2002::lattice_mass;
use crate::setup::fill_box;

/// The support of the energy's deposit, in lattice spacings.
pub const DEPOSIT_RADIUS: f64 = 3.0;

/// A blast: where, how strong, into what.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Blast<const D: usize> {
    /// The lattice's box, lower corner.
    pub min: Vector<D>,
    /// Upper corner.
    pub max: Vector<D>,
    /// Where the energy is deposited.
    pub centre: Vector<D>,
    /// The energy `E`.
    pub energy: f64,
    /// The ambient density `ρ₀`.
    pub density: f64,
    /// The ambient pressure `p₀`.
    pub pressure: f64,
}

/// The blast's particles, all of one mass (the one that gives the lattice
/// the density `ρ₀` exactly), smoothing lengths `hfact · dx` to start.
pub fn particles<K: Kernel, const D: usize>(
    kernel: K,
    blast: &Blast<D>,
    dx: f64,
    gamma: f64,
    hfact: f64,
) -> GasParticles<D> {
    let mass = lattice_mass::<K, D>(kernel, blast.density, dx, hfact);
    let deposit = ScaledKernel::<_, D>::new(Cubic, DEPOSIT_RADIUS * dx);
    let positions = fill_box(blast.min, blast.max, dx);
    let weights: Vec<f64> = positions.iter().map(|&x| deposit.w((x - blast.centre).norm())).collect();
    let total = weights.iter().sum::<f64>() * mass;
    let ambient = blast.pressure / ((gamma - 1.0) * blast.density);
    let mut p = GasParticles::default();
    for (x, w) in positions.into_iter().zip(weights) {
        let heat = if total > 0.0 { blast.energy * w / total } else { 0.0 };
        p.push(x, Vector::zeros(), mass, ambient + heat, hfact * dx);
    }
    p
}

/// The shock's radius: the centre of the densest spherical shell, in shells
/// of width `dr` about `centre` out to `reach`. The exact density peaks at the
/// shock; the smoothed one a smoothing length or so behind it.
pub fn shock_radius<K: Kernel, const D: usize>(
    sim: &GasSimulation<K, D>,
    centre: Vector<D>,
    dr: f64,
    reach: f64,
) -> f64 {
    densest_shell(sim, centre, dr, reach).0
}

/// The densest spherical shell of width `dr` about `centre` out to `reach`:
/// its centre's radius and its particles' mean density (the binned profile's
/// peak, which a shock's jump `(γ+1)/(γ−1)` bounds).
pub fn densest_shell<K: Kernel, const D: usize>(
    sim: &GasSimulation<K, D>,
    centre: Vector<D>,
    dr: f64,
    reach: f64,
) -> (f64, f64) {
    let bins = (reach / dr).ceil().max(1.0) as usize;
    let mut sums = vec![(0.0, 0usize); bins];
    let domain: &Domain<D> = sim.domain();
    for i in 0..sim.particles.len() {
        let k = (domain.separation(sim.particles.position[i], centre).norm() / dr) as usize;
        if k < bins {
            sums[k].0 += sim.density[i];
            sums[k].1 += 1;
        }
    }
    let mean = |k: usize| sums[k].0 / sums[k].1.max(1) as f64;
    let peak = (0..bins).max_by(|&a, &b| mean(a).total_cmp(&mean(b))).unwrap_or(0);
    ((peak as f64 + 0.5) * dr, mean(peak))
}
