//! The Gresho–Chan (1990) vortex: a steady rotation held by its pressure
//! gradient, which a scheme must keep without dissipating it (Springel 2010;
//! Read & Hayfield 2012; Dehnen & Aly 2012 ran it against the kernel).
//!
//! At density 1 about the box's centre:
//! ```text
//! v_φ(r) = 5r            P(r) = 5 + 12.5 r²                        r < 0.2
//!          2 − 5r               9 + 12.5 r² − 20 r + 4 ln(5r)      0.2 ≤ r < 0.4
//!          0                    3 + 4 ln 2                         0.4 ≤ r
//! ```
//! The error is the mean `|v_φ,i − v_φ(r_i)|` over the particles within
//! [`ERROR_RADIUS`] of the centre.

use crate::domain::Domain;
use crate::gas::{GasParticles, GasSimulation};
use crate::kernels::Kernel;
use crate::math::Vector;
use crate::physics::springel_hernquist2002::lattice_mass;
use crate::setup::fill_box;

/// The radius within which the velocity error is measured.
pub const ERROR_RADIUS: f64 = 0.5;

/// The exact azimuthal velocity at radius `r`.
pub fn azimuthal_velocity(r: f64) -> f64 {
    if r < 0.2 {
        5.0 * r
    } else if r < 0.4 {
        2.0 - 5.0 * r
    } else {
        0.0
    }
}

/// The exact pressure at radius `r`.
pub fn pressure(r: f64) -> f64 {
    if r < 0.2 {
        5.0 + 12.5 * r * r
    } else if r < 0.4 {
        9.0 + 12.5 * r * r - 20.0 * r + 4.0 * (5.0 * r).ln()
    } else {
        3.0 + 4.0 * 2f64.ln()
    }
}

/// The vortex's particles on a square lattice of spacing `dx` filling the
/// periodic `domain`, density 1, the rotation about the domain's centre; the
/// pressure is set afterwards ([`GasSimulation::set_pressure`] with
/// [`pressure_at`]), so that it holds at the SPH density. The internal energy
/// is the exact one to start.
pub fn particles<K: Kernel>(kernel: K, domain: &Domain<2>, dx: f64, gamma: f64, hfact: f64) -> GasParticles<2> {
    let mass = lattice_mass::<K, 2>(kernel, 1.0, dx, hfact);
    let centre = (domain.min() + domain.max()) * 0.5;
    let mut p = GasParticles::default();
    for x in fill_box(domain.min(), domain.max(), dx) {
        let d = domain.separation(x, centre);
        let r = d.norm();
        let v = if r > 0.0 { Vector::new([-d[1], d[0]]) * (azimuthal_velocity(r) / r) } else { Vector::zeros() };
        p.push(x, v, mass, pressure(r) / (gamma - 1.0), hfact * dx);
    }
    p
}

/// The exact pressure at `x` in `domain`.
pub fn pressure_at(domain: &Domain<2>, x: Vector<2>) -> f64 {
    let centre = (domain.min() + domain.max()) * 0.5;
    pressure(domain.separation(x, centre).norm())
}

/// The mean `|v_φ − v_φ(r)|` over the particles within [`ERROR_RADIUS`] of
/// the box's centre, in the plane of the first two axes (a 2D gas).
pub fn velocity_error<K: Kernel, const D: usize>(sim: &GasSimulation<K, D>) -> f64 {
    assert!(D >= 2, "the vortex is 2D");
    let domain = sim.domain();
    let centre = (domain.min() + domain.max()) * 0.5;
    let (mut sum, mut count) = (0.0, 0usize);
    for (x, v) in sim.particles.position.iter().zip(&sim.particles.velocity) {
        let d = domain.separation(*x, centre);
        let r = d.norm();
        if r >= ERROR_RADIUS || r == 0.0 {
            continue;
        }
        let v_phi = (d[0] * v[1] - d[1] * v[0]) / r;
        sum += (v_phi - azimuthal_velocity(r)).abs();
        count += 1;
    }
    sum / count.max(1) as f64
}
