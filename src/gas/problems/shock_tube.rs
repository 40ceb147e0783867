//! Shock tubes with equal-mass particles, Sod's (1978) among them, and their
//! errors against the exact solution ([`crate::exact::toro2009`]).
//!
//! Sod's tube: `x ∈ [−0.5, 0.5]`, the interface at 0, `(ρ, v, p) = (1, 0, 1) |
//! (0.125, 0, 0.1)`, `γ = 1.4`: `n` particles on the left and `n/8` on the
//! right, a sharp jump, and beyond each end [`WALL_LAYERS`] particles held
//! fixed, with the spacing and state of their side (the waves do not reach
//! them by `t = 0.2`). The errors are the mean absolute differences over the
//! particles in `|x| ≤ 0.45`, the measure of PySPH's shock-tube examples.

use crate::domain::Domain;
use crate::exact::{GasState, RiemannProblem};
use crate::gas::{GasParticles, GasSimulation};
use crate::kernels::Kernel;
use crate::math::Vector;
use crate::physics::springel_hernquist2002::lattice_mass;

/// Fixed particles beyond each end.
pub const WALL_LAYERS: usize = 12;

/// Sod's left state.
pub const LEFT: GasState = GasState { density: 1.0, velocity: 0.0, pressure: 1.0 };
/// Sod's right state.
pub const RIGHT: GasState = GasState { density: 0.125, velocity: 0.0, pressure: 0.1 };

/// A tube `[min, max]` with `left` below the interface and `right` above it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tube {
    /// The state below the interface.
    pub left: GasState,
    /// The state above it.
    pub right: GasState,
    /// The tube's left end.
    pub min: f64,
    /// The tube's right end.
    pub max: f64,
    /// Where the states meet.
    pub interface: f64,
}

/// Sod's tube.
pub const SOD: Tube = Tube { left: LEFT, right: RIGHT, min: -0.5, max: 0.5, interface: 0.0 };

impl Tube {
    /// The exact solution for `γ`.
    pub fn exact(&self, gamma: f64) -> Result<RiemannProblem, crate::exact::RiemannError> {
        RiemannProblem::solve(self.left, self.right, gamma)
    }

    /// The spacing on each side, `(left, right)`, for the spacing `dense` on
    /// the denser side: equal masses, so the other side's spacing is `dense`
    /// times the density ratio, rounded to fill its side with whole cells.
    pub fn spacings(&self, dense: f64) -> (f64, f64) {
        let (lo, hi) = (self.interface - self.min, self.max - self.interface);
        let rho_max = self.left.density.max(self.right.density);
        let fill = |length: f64, rho: f64| {
            let dx = dense * rho_max / rho;
            length / (length / dx).round().max(1.0)
        };
        (fill(lo, self.left.density), fill(hi, self.right.density))
    }
}

/// The exact solution of Sod's problem for `γ`.
pub fn exact(gamma: f64) -> RiemannProblem {
    SOD.exact(gamma).expect("Sod's problem has a solution")
}

/// Sod's tube: `left` particles on the left (a multiple of 8), of the mass
/// that gives the left lattice its density exactly ([`lattice_mass`]).
pub fn particles<K: Kernel>(kernel: K, left: usize, gamma: f64, hfact: f64) -> (Domain<1>, GasParticles<1>) {
    assert!(left >= 8 && left.is_multiple_of(8), "the left count {left} must be a positive multiple of 8");
    tube_particles(kernel, &SOD, 0.5 / left as f64, gamma, hfact)
}

/// A tube's particles for the spacing `dense` on the denser side
/// ([`Tube::spacings`]), of the mass that gives the denser lattice its density
/// exactly, [`WALL_LAYERS`] fixed particles beyond each end; the box reaches a
/// spacing beyond the walls.
pub fn tube_particles<K: Kernel>(
    kernel: K,
    tube: &Tube,
    dense: f64,
    gamma: f64,
    hfact: f64,
) -> (Domain<1>, GasParticles<1>) {
    let (dx_left, dx_right) = tube.spacings(dense);
    let denser = if tube.left.density >= tube.right.density { (tube.left, dx_left) } else { (tube.right, dx_right) };
    let mass = lattice_mass::<K, 1>(kernel, denser.0.density, denser.1, hfact);
    let mut p = GasParticles::<1>::default();
    let mut add = |x: f64, state: GasState, dx: f64, fixed: bool| {
        p.push(Vector::new([x]), Vector::new([state.velocity]), mass, state.internal_energy(gamma), hfact * dx);
        *p.fixed.last_mut().expect("just pushed") = fixed;
    };
    let left = ((tube.interface - tube.min) / dx_left).round() as usize;
    let right = ((tube.max - tube.interface) / dx_right).round() as usize;
    for k in 0..left + WALL_LAYERS {
        let x = tube.interface - (left + WALL_LAYERS - k) as f64 * dx_left + 0.5 * dx_left;
        add(x, tube.left, dx_left, k < WALL_LAYERS);
    }
    for k in 0..right + WALL_LAYERS {
        add(tube.interface + (k as f64 + 0.5) * dx_right, tube.right, dx_right, k >= right);
    }
    let low = tube.min - (WALL_LAYERS as f64 + 1.0) * dx_left;
    let high = tube.max + (WALL_LAYERS as f64 + 1.0) * dx_right;
    let domain = Domain::new(Vector::new([low]), Vector::new([high]), [false]).expect("a valid box");
    (domain, p)
}

/// The mean absolute errors of `(ρ, v, p, u)` over the moving particles
/// within `half_width` of the interface `x0`, at the simulation's time (a 1D
/// gas: the first components of positions and velocities).
pub fn errors<K: Kernel, const D: usize>(
    sim: &GasSimulation<K, D>,
    exact: &RiemannProblem,
    x0: f64,
    half_width: f64,
) -> [f64; 4] {
    let (p, t, g) = (&sim.particles, sim.time, sim.settings().gamma);
    let mut sums = [0.0; 4];
    let mut count = 0;
    for i in 0..p.len() {
        let x = p.position[i][0];
        if p.fixed[i] || (x - x0).abs() > half_width {
            continue;
        }
        let e = exact.at(x, t, x0);
        let got = [sim.density[i], p.velocity[i][0], sim.pressure[i], p.internal_energy[i]];
        let want = [e.density, e.velocity, e.pressure, e.internal_energy(g)];
        for k in 0..4 {
            sums[k] += (got[k] - want[k]).abs();
        }
        count += 1;
    }
    sums.map(|s| s / count.max(1) as f64)
}

/// The mean pressure of the moving particles in the plateau between a left
/// rarefaction's tail and the contact, away from both by `margin` (Sod's
/// wave pattern: a rarefaction to the left, a shock to the right).
pub fn plateau_pressure<K: Kernel, const D: usize>(
    sim: &GasSimulation<K, D>,
    exact: &RiemannProblem,
    x0: f64,
    margin: f64,
) -> f64 {
    let (p, t) = (&sim.particles, sim.time);
    let g = exact.gamma;
    let left = exact.left;
    let c_left = (g * left.pressure / left.density).sqrt();
    let tail = (exact.star.velocity - c_left * (exact.star.pressure / left.pressure).powf((g - 1.0) / (2.0 * g))) * t;
    let contact = exact.star.velocity * t;
    let (mut sum, mut count) = (0.0, 0);
    for i in 0..p.len() {
        let x = p.position[i][0] - x0;
        if !p.fixed[i] && x > tail + margin && x < contact - margin {
            sum += sim.pressure[i];
            count += 1;
        }
    }
    sum / count.max(1) as f64
}
