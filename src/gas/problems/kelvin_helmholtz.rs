//! The Kelvin–Helmholtz instability set up as McNally, Lyra & Passy (2012,
//! ApJS 201, 18) made it well posed: a smooth shear layer, so that the
//! linear growth converges with resolution.
//!
//! In the periodic unit box, with `ρ₁ = 1`, `ρ₂ = 2`, `U₁ = 0.5`, `U₂ = −0.5`,
//! `ρ_m = (ρ₁ − ρ₂)/2`, `U_m = (U₁ − U₂)/2` and the half-width `L = 0.025`:
//! ```text
//! ρ(y) = ρ₁ − ρ_m e^{(y − 1/4)/L}      v_x(y) = U₁ − U_m e^{(y − 1/4)/L}      0 ≤ y < 1/4
//!        ρ₂ + ρ_m e^{(1/4 − y)/L}               U₂ + U_m e^{(1/4 − y)/L}      1/4 ≤ y < 1/2
//!        ρ₂ + ρ_m e^{(y − 3/4)/L}               U₂ + U_m e^{(y − 3/4)/L}      1/2 ≤ y < 3/4
//!        ρ₁ − ρ_m e^{(3/4 − y)/L}               U₁ − U_m e^{(3/4 − y)/L}      3/4 ≤ y < 1
//! ```
//! `P = 2.5`, `γ = 5/3` and the seed `v_y = 0.01 sin(4πx)`.
//!
//! Equal-mass particles: each row of the lattice has `round(√(ρ/ρ₂)/dx)`
//! particles (`dx` the dense layer's spacing), and the rows sit at the heights
//! where the mass below them matches `∫ρ dy`, so that the smooth profile is
//! in the particles' spacing, not in their masses.

use crate::gas::{GasParticles, GasSimulation};
use crate::kernels::Kernel;
use crate::math::Vector;
use std::f64::consts::PI;

pub use crate::scene::gas::ShearLayer;

/// McNally et al.'s layer.
pub const MCNALLY: ShearLayer = ShearLayer {
    outer_density: 1.0,
    inner_density: 2.0,
    outer_velocity: 0.5,
    inner_velocity: -0.5,
    width: 0.025,
    pressure: 2.5,
    seed: 0.01,
};

impl ShearLayer {
    /// `(ρ₁, ρ₂ or U₁, U₂)`'s profile at height `y ∈ [0, 1)`.
    fn profile(&self, outer: f64, inner: f64, y: f64) -> f64 {
        let mean = 0.5 * (outer - inner);
        let l = self.width;
        if y < 0.25 {
            outer - mean * ((y - 0.25) / l).exp()
        } else if y < 0.5 {
            inner + mean * ((0.25 - y) / l).exp()
        } else if y < 0.75 {
            inner + mean * ((y - 0.75) / l).exp()
        } else {
            outer - mean * ((0.75 - y) / l).exp()
        }
    }

    /// The density at height `y`.
    pub fn density(&self, y: f64) -> f64 {
        self.profile(self.outer_density, self.inner_density, y.rem_euclid(1.0))
    }

    /// The shear velocity at height `y`.
    pub fn velocity(&self, y: f64) -> f64 {
        self.profile(self.outer_velocity, self.inner_velocity, y.rem_euclid(1.0))
    }

    /// `∫₀^y ρ dy'` for `y ∈ [0, ½]`.
    pub fn mass_below(&self, y: f64) -> f64 {
        let (r1, r2, l) = (self.outer_density, self.inner_density, self.width);
        let mean = 0.5 * (r1 - r2);
        let lower = |y: f64| r1 * y - mean * l * (((y - 0.25) / l).exp() - (-0.25 / l).exp());
        if y <= 0.25 { lower(y) } else { lower(0.25) + r2 * (y - 0.25) + mean * l * (1.0 - ((0.25 - y) / l).exp()) }
    }

    /// The height in `[0, ½]` with `mass` below it (bisection).
    fn height_of(&self, mass: f64) -> f64 {
        let (mut lo, mut hi) = (0.0, 0.5);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if self.mass_below(mid) < mass {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The particles for the dense layer's spacing `dx`, `γ`, `η`: rows of
    /// equal-mass particles (see the module's notes), mirrored about `y = ½`.
    pub fn particles(&self, dx: f64, gamma: f64, hfact: f64) -> GasParticles<2> {
        let dense = self.outer_density.max(self.inner_density);
        let nominal = dense * dx * dx;
        let half = self.mass_below(0.5);
        // Rows from y = 0 up: (particles, mass coordinate of the row's bottom).
        let mut rows: Vec<(usize, f64)> = Vec::new();
        let mut below = 0.0;
        while below < half - 0.5 * nominal / dx {
            let mut n = (1.0 / dx).round().max(1.0) as usize;
            for _ in 0..3 {
                let centre = self.height_of(below + 0.5 * n as f64 * nominal);
                n = ((self.density(centre) / dense).sqrt() / dx).round().max(1.0) as usize;
            }
            rows.push((n, below));
            below += n as f64 * nominal;
        }
        // Scale the masses so that the rows hold the half box's mass exactly.
        let scale = half / below;
        let mass = nominal * scale;
        let mut p = GasParticles::default();
        for &(n, bottom) in &rows {
            let y = self.height_of(scale * (bottom + 0.5 * n as f64 * nominal));
            for y in [y, 1.0 - y] {
                let rho = self.density(y);
                let h = hfact * (mass / rho).sqrt();
                for j in 0..n {
                    let x = (j as f64 + 0.5) / n as f64;
                    let v = Vector::new([self.velocity(y), self.seed * (4.0 * PI * x).sin()]);
                    p.push(Vector::new([x, y]), v, mass, self.pressure / ((gamma - 1.0) * rho), h);
                }
            }
        }
        p
    }
}

/// The mode amplitude of McNally et al. (their eqs. 10–13): with
/// `d_i = exp(−4π|y_i − ¼|)` below `y = ½` and `exp(−4π|(1 − y_i) − ¼|)`
/// above, `s_i = v_y,i sin(4πx_i) d_i`, `c_i = v_y,i cos(4πx_i) d_i`, each summed
/// with the particle's volume `m_i/ρ_i`: `M = 2 √((S/D)² + (C/D)²)`.
pub fn mode_amplitude<K: Kernel, const D: usize>(sim: &GasSimulation<K, D>) -> f64 {
    assert!(D >= 2, "the layer is 2D");
    let p = &sim.particles;
    let (mut s, mut c, mut d) = (0.0, 0.0, 0.0);
    for i in 0..p.len() {
        let (x, y) = (p.position[i][0], p.position[i][1]);
        let weight = p.mass[i] / sim.density[i];
        let distance = if y < 0.5 { (y - 0.25).abs() } else { (1.0 - y - 0.25).abs() };
        let di = (-4.0 * PI * distance).exp() * weight;
        let vy = p.velocity[i][1];
        s += vy * (4.0 * PI * x).sin() * di;
        c += vy * (4.0 * PI * x).cos() * di;
        d += di;
    }
    2.0 * ((s / d).powi(2) + (c / d).powi(2)).sqrt()
}

/// McNally et al.'s converged reference (their Fig. 4: the Pencil Code at
/// 4096², as digitised), `(t, M)`: the amplitude dips to 0.0081 by t ≈ 0.2,
/// then grows, bending over from t ≈ 1.1.
pub const REFERENCE: [(f64, f64); 4] = [(0.5, 0.01050), (1.0, 0.04749), (1.2, 0.07978), (1.5, 0.14795)];

/// The growth rate of `ln M` fitted to the reference over [`GROWTH_WINDOW`];
/// the linear theory of this compressible, periodic profile gives 2.83 for
/// its fastest mode at `k = 4π` (the sharp interface's `k ΔU √(ρ₁ρ₂)/(ρ₁+ρ₂)`
/// would be 5.92).
pub const REFERENCE_GROWTH_RATE: f64 = 2.85;

/// The times over which the growth rate is fitted: the linear phase.
pub const GROWTH_WINDOW: (f64, f64) = (0.6, 1.2);

/// The least-squares slope of `ln M` against `t` over the samples `(t, M)`
/// inside [`GROWTH_WINDOW`]; `None` with fewer than three.
pub fn growth_rate(samples: &[(f64, f64)]) -> Option<f64> {
    let inside: Vec<(f64, f64)> = samples
        .iter()
        .filter(|(t, m)| *t >= GROWTH_WINDOW.0 - 1e-9 && *t <= GROWTH_WINDOW.1 + 1e-9 && *m > 0.0)
        .map(|&(t, m)| (t, m.ln()))
        .collect();
    if inside.len() < 3 {
        return None;
    }
    let n = inside.len() as f64;
    let (mt, my) = (inside.iter().map(|p| p.0).sum::<f64>() / n, inside.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = inside.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum();
    let sxx: f64 = inside.iter().map(|p| (p.0 - mt).powi(2)).sum();
    Some(sxy / sxx)
}
