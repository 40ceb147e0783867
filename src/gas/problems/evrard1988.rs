//! Evrard's (1988) collapse: a cold, static gas sphere of mass `M` and
//! radius `R` with `ρ(r) = M/(2πR² r)`, so `M(<r) = M r²/R²`, and
//! `u = 0.05 G M/R`, which falls in, bounces and virialises (Evrard 1988,
//! MNRAS 235, 911; Springel 2005, fig. 8). Its potential energy is
//! `W = −2GM²/(3R)`, and the total `E = W + U` is conserved.

use crate::gas::GasParticles;

/// A reference for the energies `(t, K, U, W)`: the 1D spherical solution
/// that Shadowfax ships as profiles (Vandenbroucke & De Rijcke 2016, Astron.
/// Comput. 16, 109; `rundir/testsuite/evrard/exact3d`, whose files are 0.03
/// apart in time), integrated over its cells for each energy. The 1D
/// solution's own total drifts by about 2% before t ≈ 1.3 and jumps by about
/// 5% when the shock reaches the edge, so its values after that are good to
/// about ±5%. No paper prints these curves as numbers.
pub const REFERENCE_ENERGIES: [(f64, f64, f64, f64); 9] = [
    (0.0, 0.0, 0.0500, -0.6667),
    (0.5, 0.129, 0.077, -0.828),
    (0.8, 0.413, 0.474, -1.511),
    (1.0, 0.275, 1.581, -2.484),
    (1.2, 0.120, 1.447, -2.197),
    (1.5, 0.296, 0.770, -1.659),
    (2.0, 0.284, 0.765, -1.642),
    (2.5, 0.265, 0.837, -1.704),
    (3.0, 0.254, 0.812, -1.677),
];
use crate::math::Vector;

/// The sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// `M`.
    pub mass: f64,
    /// `R`.
    pub radius: f64,
    /// `u` in units of `G M/R`.
    pub energy: f64,
    /// `G`.
    pub constant: f64,
}

impl Sphere {
    /// `ρ(r)` for `r < R`.
    pub fn density(&self, r: f64) -> f64 {
        self.mass / (2.0 * std::f64::consts::PI * self.radius * self.radius * r)
    }

    /// The exact potential energy `−2GM²/(3R)`.
    pub fn potential_energy(&self) -> f64 {
        -2.0 * self.constant * self.mass * self.mass / (3.0 * self.radius)
    }

    /// The particles: a stretched lattice of spacing `spacing·R` before the
    /// stretch, at rest, with first-guess smoothing lengths `hfact (m/ρ)^⅓`.
    pub fn particles(&self, spacing: f64, hfact: f64) -> GasParticles<3> {
        // M(<r)/M = (r/R)², so r/R = √f.
        let x = crate::setup::stretched_ball(spacing, self.radius, f64::sqrt);
        let m = self.mass / x.len() as f64;
        let u = self.energy * self.constant * self.mass / self.radius;
        let mut p = GasParticles::default();
        for x in x {
            let rho = self.density(x.norm().max(1e-3 * self.radius));
            p.push(x, Vector::zeros(), m, u, hfact * (m / rho).cbrt());
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stretched lattice follows `M(<r) ∝ r²`.
    #[test]
    fn the_particles_follow_the_profile() {
        let sphere = Sphere { mass: 1.0, radius: 2.0, energy: 0.05, constant: 1.0 };
        let p = sphere.particles(0.05, 1.2);
        let n = p.len() as f64;
        assert!((n / (4.0 / 3.0 * std::f64::consts::PI / 0.05f64.powi(3)) - 1.0).abs() < 0.02, "{n}");
        for r in [0.5, 1.0, 1.5] {
            let inside = p.position.iter().filter(|x| x.norm() < r).count() as f64 / n;
            assert!((inside - (r / 2.0).powi(2)).abs() < 0.02, "M(<{r}) = {inside}");
        }
        assert!((p.mass.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(p.internal_energy.iter().all(|&u| (u - 0.025).abs() < 1e-15));
    }
}
