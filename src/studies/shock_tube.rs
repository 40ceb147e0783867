//! Sod's (1978) shock tube with equal-mass particles, and its errors against
//! the exact solution ([`crate::exact::toro2009`]).
//!
//! `x ∈ [−0.5, 0.5]`, the interface at 0, `(ρ, v, p) = (1, 0, 1) | (0.125, 0,
//! 0.1)`, `γ = 1.4`: `n` particles on the left and `n/8` on the right, a sharp
//! jump, and beyond each end [`WALL_LAYERS`] particles held fixed, with the
//! spacing and state of their side (the waves do not reach them by `t =
//! 0.2`). The errors are the mean absolute differences over the particles in
//! `|x| ≤ 0.45`, the measure of PySPH's shock-tube examples.

use crate::domain::Domain;
use crate::exact::{GasState, RiemannProblem};
use crate::gas::{GasParticles, GasSimulation};
use crate::kernels::Kernel;
use crate::math::Vector;
use crate::physics::springel_hernquist2002::lattice_mass;

/// Fixed particles beyond each end.
pub const WALL_LAYERS: usize = 12;

/// The left and right states.
pub const LEFT: GasState = GasState { density: 1.0, velocity: 0.0, pressure: 1.0 };
/// The right state.
pub const RIGHT: GasState = GasState { density: 0.125, velocity: 0.0, pressure: 0.1 };

/// The exact solution of Sod's problem for `γ`.
pub fn exact(gamma: f64) -> RiemannProblem {
    RiemannProblem::solve(LEFT, RIGHT, gamma).expect("Sod's problem has a solution")
}

/// The tube's box and particles: `left` particles on the left (a multiple of
/// 8), of the mass that gives the left lattice its density exactly
/// ([`lattice_mass`]).
pub fn particles<K: Kernel>(kernel: K, left: usize, gamma: f64, hfact: f64) -> (Domain<1>, GasParticles<1>) {
    assert!(left >= 8 && left.is_multiple_of(8), "the left count {left} must be a positive multiple of 8");
    let right = left / 8;
    let (dx_left, dx_right) = (0.5 / left as f64, 0.5 / right as f64);
    let mass = lattice_mass::<K, 1>(kernel, LEFT.density, dx_left, hfact);
    let mut p = GasParticles::<1>::default();
    let mut add = |x: f64, state: GasState, dx: f64, fixed: bool| {
        p.position.push(Vector::new([x]));
        p.velocity.push(Vector::new([state.velocity]));
        p.mass.push(mass);
        p.internal_energy.push(state.internal_energy(gamma));
        p.fixed.push(fixed);
        p.smoothing_length.push(hfact * dx);
    };
    for k in 0..left + WALL_LAYERS {
        let x = -0.5 + (k as f64 + 0.5) * dx_left - WALL_LAYERS as f64 * dx_left;
        add(x, LEFT, dx_left, k < WALL_LAYERS);
    }
    for k in 0..right + WALL_LAYERS {
        add((k as f64 + 0.5) * dx_right, RIGHT, dx_right, k >= right);
    }
    let reach = 0.5 + (WALL_LAYERS as f64 + 1.0) * dx_right;
    let domain = Domain::new(Vector::new([-reach]), Vector::new([reach]), [false]).expect("a valid box");
    (domain, p)
}

/// The mean absolute errors of `(ρ, v, p, u)` over the moving particles in
/// `|x| ≤ half_width`, at the simulation's time.
pub fn errors<K: Kernel>(sim: &GasSimulation<K, 1>, exact: &RiemannProblem, half_width: f64) -> [f64; 4] {
    let (p, t, g) = (&sim.particles, sim.time, sim.settings().gamma);
    let mut sums = [0.0; 4];
    let mut count = 0;
    for i in 0..p.len() {
        let x = p.position[i][0];
        if p.fixed[i] || x.abs() > half_width {
            continue;
        }
        let e = exact.at(x, t, 0.0);
        let got = [sim.density[i], p.velocity[i][0], sim.pressure[i], p.internal_energy[i]];
        let want = [e.density, e.velocity, e.pressure, e.internal_energy(g)];
        for k in 0..4 {
            sums[k] += (got[k] - want[k]).abs();
        }
        count += 1;
    }
    sums.map(|s| s / count.max(1) as f64)
}

/// The mean pressure of the moving particles in the plateau between the
/// rarefaction's tail and the shock, away from the contact by `margin`.
pub fn plateau_pressure<K: Kernel>(sim: &GasSimulation<K, 1>, exact: &RiemannProblem, margin: f64) -> f64 {
    let (p, t) = (&sim.particles, sim.time);
    let g = exact.gamma;
    let c_left = (g * LEFT.pressure / LEFT.density).sqrt();
    let tail = (exact.star.velocity - c_left * (exact.star.pressure / LEFT.pressure).powf((g - 1.0) / (2.0 * g))) * t;
    let contact = exact.star.velocity * t;
    let (mut sum, mut count) = (0.0, 0);
    for i in 0..p.len() {
        let x = p.position[i][0];
        if !p.fixed[i] && x > tail + margin && x < contact - margin {
            sum += sim.pressure[i];
            count += 1;
        }
    }
    sum / count.max(1) as f64
}
