//! The Sedov–Taylor point explosion (Sedov 1959, *Similarity and Dimensional
//! Methods in Mechanics*; Taylor 1950): an energy `E` released at a point in a
//! cold gas of density `ρ₀` drives a strong shock to the radius
//! `R(t) = ξ₀ (E t²/ρ₀)^(1/(n+2))` in `n = 1, 2, 3` dimensions (planar,
//! cylindrical, spherical).
//!
//! The flow behind the shock is self-similar: with `ξ = r/R` and the shock
//! speed `Ṙ = δ R/t`, `δ = 2/(n+2)`, write `u = Ṙ f(ξ)`, `ρ = ρ₀ g(ξ)`,
//! `p = ρ₀ Ṙ² h(ξ)`. The Euler equations become, with `j = n − 1`,
//! ```text
//! g f' + (f − ξ) g'                 = −j g f/ξ                       (mass)
//! (f − ξ) f' + h'/g                 = −(δ − 1)/δ · f                 (momentum)
//! (f − ξ) S' + 2(δ − 1)/δ · S       = 0,   S = h g^(−γ)              (entropy)
//! ```
//! integrated here from the strong-shock jump at `ξ = 1`, `(f, g, h) =
//! (2/(γ+1), (γ+1)/(γ−1), 2/(γ+1))`, inwards by fourth-order Runge–Kutta.
//! The energy `E = ρ₀ δ² σ_n R^(n+2)/t² ∫₀¹ (½ g f² + h/(γ−1)) ξ^(n−1) dξ`
//! (`σ_n` = 2, 2π, 4π) gives `ξ₀`. The tests check `ξ₀` against the classical
//! values (1.033 for `γ = 7/5` and 1.1517 for `γ = 5/3` in 3D).

use std::f64::consts::PI;

/// Steps of the inward integration.
const STEPS: usize = 20_000;

/// The self-similar solution for one dimension and `γ`.
#[derive(Clone, Debug, PartialEq)]
pub struct SedovTaylor {
    /// Dimension `n`.
    pub dimension: usize,
    /// `γ`.
    pub gamma: f64,
    /// `ξ₀`.
    pub xi0: f64,
    /// `(ξ, f, g, h)` from the shock inwards.
    table: Vec<[f64; 4]>,
}

impl SedovTaylor {
    /// Solves the similarity equations for `dimension ∈ {1, 2, 3}` and `γ > 1`.
    pub fn new(dimension: usize, gamma: f64) -> Result<Self, String> {
        if !(1..=3).contains(&dimension) {
            return Err(format!("dimension {dimension}; allowed 1, 2, 3"));
        }
        if !(gamma > 1.0 && gamma < 10.0) {
            return Err(format!("γ = {gamma}; allowed (1, 10)"));
        }
        let n = dimension as f64;
        let delta = 2.0 / (n + 2.0);
        let j = n - 1.0;
        let g1 = gamma + 1.0;
        let rates = |xi: f64, y: [f64; 3]| -> [f64; 3] {
            let [f, g, h] = y;
            let s = h * g.powf(-gamma);
            let w = f - xi;
            let ds = -2.0 * (delta - 1.0) / delta * s / w;
            let c2 = gamma * h / g;
            let mass = -j * g * f / xi;
            let momentum = -(delta - 1.0) / delta * f - ds * g.powf(gamma - 1.0);
            let det = c2 - w * w;
            let df = (mass * c2 / g - w * momentum) / det;
            let dg = (g * momentum - w * mass) / det;
            let dh = ds * g.powf(gamma) + gamma * h * dg / g;
            [df, dg, dh]
        };
        let mut y = [2.0 / g1, g1 / (gamma - 1.0), 2.0 / g1];
        let mut xi = 1.0;
        // Uniform steps in ξ down to a small ξ, where the integrand is negligible.
        let end = 1e-4;
        let step = (1.0 - end) / STEPS as f64;
        let integrand = |xi: f64, y: [f64; 3]| (0.5 * y[1] * y[0] * y[0] + y[2] / (gamma - 1.0)) * xi.powf(n - 1.0);
        let mut table = vec![[xi, y[0], y[1], y[2]]];
        let mut integral = 0.0;
        let mut previous = integrand(xi, y);
        for _ in 0..STEPS {
            let add = |y: [f64; 3], k: [f64; 3], s: f64| [y[0] + s * k[0], y[1] + s * k[1], y[2] + s * k[2]];
            let h = -step;
            let k1 = rates(xi, y);
            let k2 = rates(xi + 0.5 * h, add(y, k1, 0.5 * h));
            let k3 = rates(xi + 0.5 * h, add(y, k2, 0.5 * h));
            let k4 = rates(xi + h, add(y, k3, h));
            let next: [f64; 3] = std::array::from_fn(|c| y[c] + h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]));
            if !(next.iter().all(|v| v.is_finite()) && next[1] > 0.0) {
                // The density vanishes at the centre as a high power of ξ; below
                // ξ = 0.01 what is left of the integral is far below the
                // tolerances (ξⁿ h(0)), and the last values stand for the rest.
                if xi < 0.01 {
                    break;
                }
                return Err(format!(
                    "the similarity equations broke down at ξ = {xi} for n = {dimension}, γ = {gamma}"
                ));
            }
            y = next;
            xi += h;
            let now = integrand(xi, y);
            integral += 0.5 * step * (previous + now);
            previous = now;
            table.push([xi, y[0], y[1], y[2]]);
        }
        let sigma = match dimension {
            1 => 2.0,
            2 => 2.0 * PI,
            _ => 4.0 * PI,
        };
        let alpha = delta * delta * sigma * integral;
        Ok(Self { dimension, gamma, xi0: alpha.powf(-1.0 / (n + 2.0)), table })
    }

    /// The shock radius at time `t` for energy `energy` in density `rho0`.
    pub fn shock_radius(&self, energy: f64, rho0: f64, t: f64) -> f64 {
        self.xi0 * (energy * t * t / rho0).powf(1.0 / (self.dimension as f64 + 2.0))
    }

    /// `(ρ, u, p)` at radius `r` and time `t`; the undisturbed cold gas beyond the shock.
    pub fn at(&self, r: f64, t: f64, energy: f64, rho0: f64) -> (f64, f64, f64) {
        let radius = self.shock_radius(energy, rho0, t);
        let xi = r / radius;
        if xi >= 1.0 {
            return (rho0, 0.0, 0.0);
        }
        let speed = 2.0 / (self.dimension as f64 + 2.0) * radius / t;
        // The table runs from ξ = 1 down in equal steps.
        let step = self.table[0][0] - self.table[1][0];
        let k = (((1.0 - xi) / step) as usize).min(self.table.len() - 2);
        let (a, b) = (self.table[k], self.table[k + 1]);
        let s = ((a[0] - xi) / (a[0] - b[0])).clamp(0.0, 1.0);
        let lerp = |c: usize| a[c] + s * (b[c] - a[c]);
        (rho0 * lerp(2), speed * lerp(1), rho0 * speed * speed * lerp(3))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classical_constants() {
        // Taylor's and Sedov's ξ₀ for air and for a monatomic gas in 3D.
        let air = SedovTaylor::new(3, 1.4).unwrap().xi0;
        assert!((air - 1.033).abs() < 1e-3, "ξ₀ = {air}");
        let monatomic = SedovTaylor::new(3, 5.0 / 3.0).unwrap().xi0;
        assert!((monatomic - 1.1517).abs() < 2e-4, "ξ₀ = {monatomic}");
        for n in 1..=2 {
            eprintln!("n = {n}, γ = 5/3: ξ₀ = {:.5}", SedovTaylor::new(n, 5.0 / 3.0).unwrap().xi0);
        }
    }

    #[test]
    fn the_profile_holds_the_energy_and_the_shock_jump() {
        for n in 1..=3 {
            let s = SedovTaylor::new(n, 5.0 / 3.0).unwrap();
            let (e, rho0, t) = (1.0, 1.0, 0.05);
            let radius = s.shock_radius(e, rho0, t);
            // Just behind the shock: the strong-shock jump, ρ = 4 ρ₀.
            let (rho, _, _) = s.at(radius * (1.0 - 1e-9), t, e, rho0);
            assert!((rho - 4.0).abs() < 1e-6, "n = {n}: ρ = {rho}");
            // The energy of the sampled profile is E (midpoint rule on a fine grid).
            let sigma = [2.0, 2.0 * PI, 4.0 * PI][n - 1];
            let cells = 100_000;
            let total: f64 = (0..cells)
                .map(|k| {
                    let r = (k as f64 + 0.5) / cells as f64 * radius;
                    let (rho, u, p) = s.at(r, t, e, rho0);
                    (0.5 * rho * u * u + p / (s.gamma - 1.0)) * sigma * r.powi(n as i32 - 1) * radius / cells as f64
                })
                .sum();
            assert!((total - e).abs() < 2e-3, "n = {n}: energy {total}");
        }
    }

    #[test]
    fn bad_arguments_are_refused() {
        assert!(SedovTaylor::new(4, 1.4).is_err());
        assert!(SedovTaylor::new(3, 1.0).is_err());
    }
}
