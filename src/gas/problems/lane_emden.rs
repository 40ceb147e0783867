//! The `n = 1` polytrope: a gas star with `P = Kρ²` (`γ = 2`) in hydrostatic
//! equilibrium under its own gravity. The Lane–Emden equation of index 1
//! has the solution `θ(ξ) = sin ξ/ξ`, so with `ξ = πr/R`
//! ```text
//! ρ(r) = ρ_c sin ξ/ξ,   ρ_c = πM/(4R³),   K = 2GR²/π,
//! M(<r)/M = (sin ξ − ξ cos ξ)/π,   W = −3GM²/(4R),   U = −W/3,
//! ```
//! and the dynamical time `√(R³/(GM))` (Chandrasekhar 1939; Price 2012).

use crate::gas::gingold_monaghan1977::Relaxation;
use crate::gas::{GasParticles, GasSimulation};
use crate::kernels::Kernel;
use crate::math::Vector;
use std::f64::consts::PI;

/// The star.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polytrope {
    /// `M`.
    pub mass: f64,
    /// `R`.
    pub radius: f64,
    /// `G`.
    pub constant: f64,
}

impl Polytrope {
    /// `ρ_c = πM/(4R³)`.
    pub fn central_density(&self) -> f64 {
        PI * self.mass / (4.0 * self.radius.powi(3))
    }

    /// `K = 2GR²/π`.
    pub fn adiabat(&self) -> f64 {
        2.0 * self.constant * self.radius * self.radius / PI
    }

    /// `ρ(r)`, zero beyond `R`.
    pub fn density(&self, r: f64) -> f64 {
        let xi = PI * r / self.radius;
        if xi >= PI {
            0.0
        } else if xi > 0.0 {
            self.central_density() * xi.sin() / xi
        } else {
            self.central_density()
        }
    }

    /// The exact potential energy `−3GM²/(4R)`.
    pub fn potential_energy(&self) -> f64 {
        -0.75 * self.constant * self.mass * self.mass / self.radius
    }

    /// The dynamical time `√(R³/(GM))`.
    pub fn dynamical_time(&self) -> f64 {
        (self.radius.powi(3) / (self.constant * self.mass)).sqrt()
    }

    /// The damped relaxation onto SPH's equilibrium for `dynamical_times`
    /// dynamical times, with the damping time [`DAMPING_TIME`] of one.
    pub fn relaxation(&self, dynamical_times: f64) -> Relaxation {
        let t = self.dynamical_time();
        Relaxation { adiabat: self.adiabat(), duration: dynamical_times * t, damping_time: DAMPING_TIME * t }
    }

    /// The particles: a stretched lattice of spacing `spacing·R` before the
    /// stretch, at rest, with `u = Kρ(r)` of the profile and first-guess
    /// smoothing lengths `hfact (m/ρ)^⅓` (not yet in SPH's equilibrium:
    /// [`relaxation`](Self::relaxation)).
    pub fn particles(&self, spacing: f64, hfact: f64) -> GasParticles<3> {
        let x = crate::setup::stretched_ball(spacing, self.radius, |f| radius_of_fraction(f) / PI);
        let m = self.mass / x.len() as f64;
        let k = self.adiabat();
        let mut p = GasParticles::default();
        // The density a little inside the edge, for the outermost guesses.
        let floor = self.density(0.95 * self.radius);
        for x in x {
            let rho = self.density(x.norm());
            p.push(x, Vector::zeros(), m, k * rho, hfact * (m / rho.max(floor)).cbrt());
        }
        p
    }
}

/// The damping time of the relaxation, in dynamical times: about critical
/// damping, `τ = 1/(2ω)`, for the slowest radial oscillation (a uniform
/// sphere with `γ = 2` has `ω² = 2GM/R³`; a centrally condensed star rings
/// faster), so that the faster modes decay as `exp(−2t/t_dyn)`.
pub const DAMPING_TIME: f64 = 0.25;

/// Particles averaged for [`central_density`].
pub const CENTRAL_PARTICLES: usize = 32;

/// The central density of a gas: the mean SPH density of the
/// [`CENTRAL_PARTICLES`] moving particles nearest its centre of mass.
pub fn central_density<K: Kernel, const D: usize>(sim: &GasSimulation<K, D>) -> f64 {
    let p = &sim.particles;
    let moving: Vec<usize> = (0..p.len()).filter(|&i| !p.fixed[i]).collect();
    let mass: f64 = moving.iter().map(|&i| p.mass[i]).sum();
    let centre = moving.iter().fold(Vector::<D>::zeros(), |c, &i| c + p.position[i] * p.mass[i]) / mass;
    let mut by_distance: Vec<(f64, usize)> = moving.iter().map(|&i| ((p.position[i] - centre).norm(), i)).collect();
    let k = CENTRAL_PARTICLES.min(by_distance.len());
    if k == 0 {
        return 0.0;
    }
    by_distance.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
    by_distance[..k].iter().map(|&(_, i)| sim.density[i]).sum::<f64>() / k as f64
}

/// `ξ` in `[0, π]` with `(sin ξ − ξ cos ξ)/π = f`, by bisection (the
/// left side rises monotonically from 0 to 1).
fn radius_of_fraction(f: f64) -> f64 {
    let fraction = |xi: f64| (xi.sin() - xi * xi.cos()) / PI;
    let (mut lo, mut hi) = (0.0, PI);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if fraction(mid) < f {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The profile holds the mass `M`, and the stretched lattice follows it.
    #[test]
    fn the_profile_holds_its_mass_and_the_particles_follow_it() {
        let star = Polytrope { mass: 2.0, radius: 1.5, constant: 1.0 };
        // ∫ 4πr² ρ dr by the midpoint rule.
        let n = 100_000;
        let dr = star.radius / n as f64;
        let mass: f64 = (0..n).map(|k| (k as f64 + 0.5) * dr).map(|r| 4.0 * PI * r * r * star.density(r) * dr).sum();
        assert!((mass / star.mass - 1.0).abs() < 1e-8, "{mass}");
        let p = star.particles(0.05, 1.2);
        let count = p.len() as f64;
        for r in [0.3, 0.6, 0.9, 1.2] {
            let inside = p.position.iter().filter(|x| x.norm() < r).count() as f64 / count;
            let xi = PI * r / star.radius;
            let exact = (xi.sin() - xi * xi.cos()) / PI;
            assert!((inside - exact).abs() < 0.02, "M(<{r}) = {inside} against {exact}");
        }
        assert!(p.position.iter().all(|x| x.norm() <= star.radius));
    }
}
