//! Noh's (1987) implosion: cold gas falling on the centre at unit speed. The
//! shock leaves `ρ = ρ₀ ((γ+1)/(γ−1))^D` behind it (16 for `γ = 5/3` in 2D),
//! moving out at `(γ−1)/2`; ahead of it the infall compresses the gas to
//! `ρ₀ (1 + t/r)^(D−1)`.

use crate::gas::{GasParticles, GasSimulation};
use crate::kernels::Kernel;
use crate::math::Vector;
use crate::physics::springel_hernquist2002::lattice_mass;
use crate::setup::fill_box;

/// The implosion's particles on a lattice of spacing `dx` filling
/// `[min, max]`, density `rho`, velocity `−speed r̂` (zero at the centre), and
/// the pressure `pressure_ratio · ρ`.
#[allow(clippy::too_many_arguments)]
pub fn particles<K: Kernel, const D: usize>(
    kernel: K,
    min: Vector<D>,
    max: Vector<D>,
    dx: f64,
    rho: f64,
    speed: f64,
    pressure_ratio: f64,
    gamma: f64,
    hfact: f64,
) -> GasParticles<D> {
    let mass = lattice_mass::<K, D>(kernel, rho, dx, hfact);
    let mut p = GasParticles::default();
    for x in fill_box(min, max, dx) {
        let r = x.norm();
        let v = if r > 0.0 { x * (-speed / r) } else { Vector::zeros() };
        p.push(x, v, mass, pressure_ratio / (gamma - 1.0), hfact * dx);
    }
    p
}

/// The exact density behind the shock, for ambient density `rho`.
pub fn post_shock_density(rho: f64, gamma: f64, dimension: usize) -> f64 {
    rho * ((gamma + 1.0) / (gamma - 1.0)).powi(dimension as i32)
}

/// The mean density and the number of the moving particles with `r0 ≤ |x| < r1`.
pub fn density_between<K: Kernel, const D: usize>(sim: &GasSimulation<K, D>, r0: f64, r1: f64) -> (f64, usize) {
    let p = &sim.particles;
    let inside: Vec<f64> =
        (0..p.len()).filter(|&i| (r0..r1).contains(&p.position[i].norm())).map(|i| sim.density[i]).collect();
    (inside.iter().sum::<f64>() / inside.len().max(1) as f64, inside.len())
}
