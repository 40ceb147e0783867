//! The pair terms of one rate evaluation of the gas: the velocity
//! gradients (∇·v, |∇×v|, summed over the smoothing-length solve's
//! candidates), the adaptive-softening term of self-gravity, and
//! each particle's acceleration, energy rate and switch rate summed over
//! its neighbours (the equations of the module above).

use super::{
    GasSettings, Rate, ViscositySwitch, balsara1995, cullen_dehnen2010, hopkins2013, morris_monaghan1997, price2008,
};
use crate::domain::Domain;
use crate::kernels::{Kernel, ScaledKernel};
use crate::math::Vector;
use crate::neighbours::NeighbourLists;
use crate::physics::springel_hernquist2002::{AtSolved, Candidate, SUPPORT_PER_H};

/// The thermal variable a rate evaluation is given.
#[derive(Clone, Copy)]
pub(super) enum Thermal {
    /// Specific internal energies `u`.
    Energy,
    /// Entropy functions `A`, turned into `u` at the new densities.
    Entropy,
}

/// The pair loops of one evaluation.
pub(super) struct Pass<'a, K: Kernel, const D: usize> {
    /// Each particle's kernel, at its `H = 2h`.
    pub(super) w: &'a [ScaledKernel<K, D>],
    pub(super) domain: &'a Domain<D>,
    pub(super) settings: &'a GasSettings,
    pub(super) lists: &'a NeighbourLists,
    pub(super) x: &'a [Vector<D>],
    pub(super) v: &'a [Vector<D>],
    pub(super) u: &'a [f64],
    pub(super) alpha: &'a [f64],
    pub(super) m: &'a [f64],
    pub(super) h: &'a [f64],
    pub(super) rho: &'a [f64],
    pub(super) omega: &'a [f64],
    /// `1/Ω` of every particle.
    pub(super) inverse_omega: &'a [f64],
    pub(super) pressure: &'a [f64],
    pub(super) sound: &'a [f64],
    /// Every particle's last acceleration (for Cullen & Dehnen's `∇·a`).
    pub(super) acceleration: &'a [Vector<D>],
    /// `∇·v` of every particle (for the rates, after the gradients).
    pub(super) divergence: &'a [f64],
    /// `|∇×v|` of every particle.
    pub(super) curl: &'a [f64],
    /// `P/(Ω ρ²)` of every particle, the pressure force's factor; in the
    /// pressure–energy scheme its `k_i`.
    pub(super) pressure_term: &'a [f64],
    /// The pressure–energy scheme's `ǔ` of every particle (empty in the standard scheme).
    pub(super) correction: &'a [f64],
    /// The Balsara factor of every particle (1 without the limiter).
    pub(super) limiter: &'a [f64],
    /// `ζ_i/Ω_i` of every particle, the adaptive-softening term (with self-gravity).
    pub(super) zeta: &'a [f64],
    /// `G` (0: no self-gravity).
    pub(super) constant: f64,
}

/// What each particle's smoothing-length solve gives the rates, summed
/// over its candidates at its solved `h`.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct AtSolvedSums {
    /// `∇·v_i`.
    pub(super) divergence: f64,
    /// `|∇×v_i|`.
    pub(super) curl: f64,
    /// The pressure–energy scheme's `(ū_i, ǔ_i)` ([`hopkins2013`]; zero in the standard one).
    pub(super) energies: (f64, f64),
}

/// `(∇·v_i, |∇×v_i|)` at each particle's solved `h`, from its neighbours
/// within `H_i` (Price 2012, eqs. 101–103, with the grad-h factor `Ω_i`):
/// `∇·v_i = −Σ_j m_j v_ij·∇W_ij(h_i) / (Ω_i ρ_i)` and the curl likewise, summed
/// over the smoothing-length solve's candidates; and with the specific
/// energies of the pressure–energy scheme, its smoothed energies.
pub(super) struct VelocityGradients<'a, K, const D: usize> {
    /// The kernel.
    pub(super) kernel: K,
    /// Every particle's velocity.
    pub(super) v: &'a [Vector<D>],
    /// Every particle's mass.
    pub(super) m: &'a [f64],
    /// Every particle's specific internal energy, for the pressure–energy
    /// scheme's sums (`None`: the standard scheme).
    pub(super) u: Option<&'a [f64]>,
}

impl<K: Kernel, const D: usize> AtSolved<D> for VelocityGradients<'_, K, D> {
    type Value = AtSolvedSums;

    fn at_solved(&self, i: usize, h: f64, rho: f64, omega: f64, candidates: &[Candidate<D>]) -> AtSolvedSums {
        let w = ScaledKernel::<K, D>::new(self.kernel, SUPPORT_PER_H * h);
        let (mut div, mut curl) = (0.0, [0.0f64; 3]);
        for c in candidates {
            if c.r >= w.support_radius() || c.r == 0.0 {
                continue;
            }
            let j = c.j as usize;
            let grad = c.r_ij * (w.dw_dr(c.r) / c.r);
            let v_ij = self.v[i] - self.v[j];
            div -= self.m[j] * v_ij.dot(grad);
            let cross = cross(v_ij, grad);
            for k in 0..3 {
                curl[k] -= self.m[j] * cross[k];
            }
        }
        let scale = 1.0 / (omega * rho);
        let energies = match self.u {
            Some(u) => hopkins2013::smoothed_energies(
                &w,
                self.m[i] * u[i],
                rho,
                omega,
                candidates.iter().map(|c| (c.r, self.m[c.j as usize] * u[c.j as usize])),
            ),
            None => (0.0, 0.0),
        };
        AtSolvedSums {
            divergence: div * scale,
            curl: (curl[0] * curl[0] + curl[1] * curl[1] + curl[2] * curl[2]).sqrt() * scale,
            energies,
        }
    }
}

/// `P_i/(Ω_i ρ_i²)` of every particle.
pub(super) fn pressure_terms(pressure: &[f64], omega: &[f64], rho: &[f64]) -> Vec<f64> {
    pressure.iter().zip(omega).zip(rho).map(|((p, omega), rho)| p / (omega * rho * rho)).collect()
}

/// The pressure–energy scheme's factor `k_i = (γ − 1) u_i/(ρ_i ū_i)` of every particle.
pub(super) fn pressure_energy_factors(gamma: f64, u: &[f64], rho: &[f64], smoothed: &[f64]) -> Vec<f64> {
    u.iter().zip(rho).zip(smoothed).map(|((&u, &rho), &s)| hopkins2013::factor(gamma, u, rho, s)).collect()
}

/// Every particle's Balsara factor, or 1 without the limiter.
pub(super) fn limiters(balsara: bool, divergence: &[f64], curl: &[f64], sound: &[f64], h: &[f64]) -> Vec<f64> {
    if !balsara {
        return vec![1.0; sound.len()];
    }
    (0..sound.len()).map(|k| balsara1995::limiter(divergence[k], curl[k], sound[k], h[k])).collect()
}

impl<K: Kernel, const D: usize> Pass<'_, K, D> {
    /// `ζ_i/Ω_i` of Price & Monaghan (2007): `ζ_i = (∂h_i/∂ρ_i) Σ_j m_j
    /// ∂φ(r_ij, h_i)/∂h_i`, over the neighbours within `H_i` and the particle
    /// itself, with `∂h/∂ρ = −h/(Dρ)` (the product is the same in `h` or `H`).
    pub(super) fn softening_gradient(&self, i: usize, softening: &crate::gravity::Softening) -> f64 {
        let support = self.w[i].support_radius();
        let mut sum = self.m[i] * softening.potential_by_support(0.0, support);
        for &j in self.lists.neighbours(i) {
            let j = j as usize;
            let r = self.domain.separation(self.x[i], self.x[j]).norm();
            if j != i && r < support {
                sum += self.m[j] * softening.potential_by_support(r, support);
            }
        }
        -support / (D as f64 * self.rho[i]) * sum / self.omega[i]
    }

    /// The rates of moving particle `i`.
    pub(super) fn rates(&self, i: usize) -> Rate<D> {
        let s = self.settings;
        let (x_i, v_i, h_i, rho_i) = (self.x[i], self.v[i], self.h[i], self.rho[i]);
        let own = self.pressure_term[i];
        let f_i_limiter = self.limiter[i];
        let (mut a, mut du, mut heating, mut signal) = (Vector::<D>::zeros(), 0.0, 0.0, self.sound[i]);
        // Cullen & Dehnen's d(∇·v)/dt: Σ m_j (v_i − v_j)_b ∂_a W_ij(h_i) and Σ m_j (a_i − a_j)·∇W_ij(h_i).
        let rate_of_divergence = s.switch == ViscositySwitch::CullenDehnen2010;
        let conductivity_limit = |alpha: f64| {
            if s.switch == ViscositySwitch::None || !s.conductivity_limiter {
                1.0
            } else {
                price2008::shock_limiter(alpha, s.alpha_min, s.alpha_max)
            }
        };
        let (mut gradient, mut divergence_of_a) = ([[0.0f64; D]; D], 0.0);
        for &j in self.lists.neighbours(i) {
            let j = j as usize;
            let r_ij = self.domain.separation(x_i, self.x[j]);
            let r = r_ij.norm();
            if r == 0.0 {
                continue;
            }
            let unit = r_ij * (1.0 / r);
            // dW/dr is zero beyond each kernel's support.
            let (f_i, f_j) = (self.w[i].dw_dr(r), self.w[j].dw_dr(r));
            let v_ij = v_i - self.v[j];
            let w = v_ij.dot(unit);
            let m_j = self.m[j];
            if rate_of_divergence && f_i != 0.0 {
                let grad = unit * f_i;
                divergence_of_a -= m_j * (self.acceleration[i] - self.acceleration[j]).dot(grad);
                for (row, &g) in gradient.iter_mut().zip(grad.0.iter()) {
                    for (entry, &v) in row.iter_mut().zip(v_ij.0.iter()) {
                        *entry -= m_j * v * g;
                    }
                }
            }
            let (mine, other) = if self.correction.is_empty() {
                (own, self.pressure_term[j])
            } else {
                (
                    hopkins2013::pair_term(own, self.correction[i], self.u[j]),
                    hopkins2013::pair_term(self.pressure_term[j], self.correction[j], self.u[i]),
                )
            };
            let mut radial = -m_j * (mine * f_i + other * f_j);
            du += mine * m_j * w * f_i;
            let f_mean = 0.5 * (f_i + f_j);
            // 1/ρ̄_ij, for the viscosity and the conductivity.
            let inverse_rho_mean = 2.0 / (rho_i + self.rho[j]);
            let c_mean = 0.5 * (self.sound[i] + self.sound[j]);
            signal = signal.max(self.sound[i].max(self.sound[j]) - 2.0 * w.min(0.0));
            if w < 0.0 {
                let h_mean = 0.5 * (h_i + self.h[j]);
                let mu = h_mean * v_ij.dot(r_ij) / (r * r + 0.01 * h_mean * h_mean);
                let alpha = 0.5 * (self.alpha[i] + self.alpha[j]) * 0.5 * (f_i_limiter + self.limiter[j]);
                let pi = (-alpha * c_mean * mu + 2.0 * alpha * mu * mu) * inverse_rho_mean;
                radial -= m_j * pi * f_mean;
                heating += 0.5 * m_j * pi * w * f_mean;
            }
            if self.constant > 0.0 {
                // The adaptive softening's pull (Price & Monaghan 2007, eq. 35).
                radial -= 0.5 * self.constant * m_j * (self.zeta[i] * f_i + self.zeta[j] * f_j);
            }
            if s.conductivity > 0.0 {
                let f_bar = 0.5 * (f_i * self.inverse_omega[i] + f_j * self.inverse_omega[j]);
                // Under self-gravity the pressure gradient holds the gas up:
                // a pressure-driven signal would drain the heat of a star.
                let vsig = if self.constant > 0.0 {
                    price2008::flow_signal_speed(w)
                } else {
                    price2008::signal_speed(self.pressure[i], self.pressure[j], inverse_rho_mean)
                };
                let alpha_u = s.conductivity * conductivity_limit(self.alpha[i].max(self.alpha[j]));
                heating += m_j * price2008::energy_rate(alpha_u, vsig, self.u[i], self.u[j], f_bar, inverse_rho_mean);
            }
            a += unit * radial;
        }
        let alpha_rate = match s.switch {
            ViscositySwitch::MorrisMonaghan1997 => morris_monaghan1997::alpha_rate(
                self.alpha[i],
                s.alpha_min,
                s.alpha_max,
                self.divergence[i],
                h_i,
                self.sound[i],
            ),
            // α_loc, in the rate's place: the next step starts from it.
            ViscositySwitch::CullenDehnen2010 => {
                let scale = 1.0 / (self.omega[i] * rho_i);
                // d(∇·v)/dt = ∇·a − Σ_ab ∂_a v_b ∂_b v_a, with ∂_a v_b = scale · gradient[a][b].
                let mut square = 0.0;
                for (a, row) in gradient.iter().enumerate() {
                    for (b, &entry) in row.iter().enumerate() {
                        square += entry * gradient[b][a];
                    }
                }
                let divergence_rate = scale * divergence_of_a - scale * scale * square;
                cullen_dehnen2010::local_alpha(
                    divergence_rate,
                    self.divergence[i],
                    self.curl[i],
                    h_i,
                    self.sound[i],
                    s.alpha_min,
                    s.alpha_max,
                )
            }
            ViscositySwitch::None => 0.0,
        };
        Rate { acceleration: a, energy: du + heating, heating, alpha: alpha_rate, signal }
    }
}

/// `a × b` for `D ≤ 3` (in 2D the `z` component, in 1D zero), as three components.
fn cross<const D: usize>(a: Vector<D>, b: Vector<D>) -> [f64; 3] {
    match D {
        2 => [0.0, 0.0, a[0] * b[1] - a[1] * b[0]],
        3 => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]],
        _ => [0.0; 3],
    }
}
