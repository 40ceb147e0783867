//! The exact Riemann solver of Toro (2009), ch. 4, for an ideal gas
//! `p = (γ − 1) ρ e`.
//!
//! Two constant states meet at `x = 0` at `t = 0`. The solution is
//! self-similar in `x/t`: a left wave (shock or rarefaction), the contact, a
//! right wave, and between them the star region of pressure `p*` and speed
//! `u*`. `p*` is the root of Toro's pressure function
//! `f(p) = f_L(p) + f_R(p) + u_R − u_L` (eq. 4.5), found by Newton–Raphson from
//! the two-rarefaction guess (eq. 4.46) to a relative change of 1e-12;
//! [`RiemannProblem::sample`] gives `(ρ, u, p)` at any `x/t` (section 4.5).
//! The tests check Toro's tabulated star states (Table 4.3).

use std::fmt;

/// A constant state of the gas: density, velocity, pressure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GasState {
    /// Density (kg/m³ or code units).
    pub density: f64,
    /// Velocity along the axis.
    pub velocity: f64,
    /// Pressure.
    pub pressure: f64,
}

impl GasState {
    /// `(ρ, u, p)`.
    pub fn new(density: f64, velocity: f64, pressure: f64) -> Self {
        Self { density, velocity, pressure }
    }

    /// The specific internal energy `p/((γ − 1) ρ)`.
    pub fn internal_energy(&self, gamma: f64) -> f64 {
        self.pressure / ((gamma - 1.0) * self.density)
    }

    fn sound_speed(&self, gamma: f64) -> f64 {
        (gamma * self.pressure / self.density).sqrt()
    }
}

/// The star region between the left and right waves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StarState {
    /// `p*`.
    pub pressure: f64,
    /// `u*`, the speed of the contact.
    pub velocity: f64,
    /// The density left of the contact.
    pub density_left: f64,
    /// The density right of the contact.
    pub density_right: f64,
}

/// Why a Riemann problem has no solution of this solver.
#[derive(Clone, Debug, PartialEq)]
pub enum RiemannError {
    /// A density or pressure is not positive and finite, or `γ ≤ 1`.
    NonPhysical(String),
    /// The states are so far apart that a vacuum forms (Toro eq. 4.40).
    Vacuum,
}

impl fmt::Display for RiemannError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RiemannError::NonPhysical(what) => write!(f, "non-physical Riemann problem: {what}"),
            RiemannError::Vacuum => write!(f, "the states generate a vacuum, which this solver does not handle"),
        }
    }
}

impl std::error::Error for RiemannError {}

/// A Riemann problem and its solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RiemannProblem {
    /// The state at `x < 0`.
    pub left: GasState,
    /// The state at `x > 0`.
    pub right: GasState,
    /// The ratio of specific heats `γ > 1`.
    pub gamma: f64,
    /// The star state.
    pub star: StarState,
}

impl RiemannProblem {
    /// Solves the problem for its star state.
    ///
    /// ```
    /// use sph::exact::{GasState, RiemannProblem};
    /// // Sod's shock tube.
    /// let sod = RiemannProblem::solve(GasState::new(1.0, 0.0, 1.0), GasState::new(0.125, 0.0, 0.1), 1.4).unwrap();
    /// assert!((sod.star.pressure - 0.30313).abs() < 1e-5);
    /// ```
    pub fn solve(left: GasState, right: GasState, gamma: f64) -> Result<Self, RiemannError> {
        if !(gamma > 1.0 && gamma.is_finite()) {
            return Err(RiemannError::NonPhysical(format!("γ = {gamma}; it must exceed 1")));
        }
        for (side, s) in [("left", left), ("right", right)] {
            let finite = s.density.is_finite() && s.pressure.is_finite() && s.velocity.is_finite();
            if !(finite && s.density > 0.0 && s.pressure > 0.0) {
                return Err(RiemannError::NonPhysical(format!(
                    "the {side} state (ρ, u, p) = ({}, {}, {}) needs ρ > 0, p > 0, all finite",
                    s.density, s.velocity, s.pressure
                )));
            }
        }
        let (cl, cr) = (left.sound_speed(gamma), right.sound_speed(gamma));
        let du = right.velocity - left.velocity;
        // Pressure positivity (Toro eq. 4.40).
        if 2.0 * (cl + cr) / (gamma - 1.0) <= du {
            return Err(RiemannError::Vacuum);
        }
        // The two-rarefaction guess (eq. 4.46), exact when both waves are rarefactions.
        let z = (gamma - 1.0) / (2.0 * gamma);
        let mut p = ((cl + cr - 0.5 * (gamma - 1.0) * du) / (cl / left.pressure.powf(z) + cr / right.pressure.powf(z)))
            .powf(1.0 / z)
            .max(1e-12 * left.pressure.min(right.pressure));
        for _ in 0..100 {
            let (fl, dl) = pressure_function(p, left, gamma);
            let (fr, dr) = pressure_function(p, right, gamma);
            let next = (p - (fl + fr + du) / (dl + dr)).max(1e-3 * p);
            let change = 2.0 * (next - p).abs() / (next + p);
            p = next;
            if change < 1e-12 {
                break;
            }
        }
        let (fl, _) = pressure_function(p, left, gamma);
        let (fr, _) = pressure_function(p, right, gamma);
        let u = 0.5 * (left.velocity + right.velocity) + 0.5 * (fr - fl);
        let star = StarState {
            pressure: p,
            velocity: u,
            density_left: star_density(p, left, gamma),
            density_right: star_density(p, right, gamma),
        };
        Ok(Self { left, right, gamma, star })
    }

    /// The solution `(ρ, u, p)` at `x/t = s` (Toro section 4.5).
    pub fn sample(&self, s: f64) -> GasState {
        let g = self.gamma;
        let StarState { pressure: ps, velocity: us, .. } = self.star;
        // Mirror the right side onto the left: u → −u, s → −s.
        let (w, s, sign, rho_star) = if s <= us {
            (self.left, s, 1.0, self.star.density_left)
        } else {
            let r = self.right;
            (GasState::new(r.density, -r.velocity, r.pressure), -s, -1.0, self.star.density_right)
        };
        let us = sign * us;
        let c = w.sound_speed(g);
        let state = if ps > w.pressure {
            // Shock, at speed u − c √((γ+1)/(2γ) p*/p + (γ−1)/(2γ)) (eq. 4.52).
            let speed = w.velocity - c * ((g + 1.0) / (2.0 * g) * ps / w.pressure + (g - 1.0) / (2.0 * g)).sqrt();
            if s <= speed { w } else { GasState::new(rho_star, us, ps) }
        } else {
            // Rarefaction: head u − c, tail u* − c* (eqs. 4.54–4.56).
            let c_star = c * (ps / w.pressure).powf((g - 1.0) / (2.0 * g));
            if s <= w.velocity - c {
                w
            } else if s >= us - c_star {
                GasState::new(rho_star, us, ps)
            } else {
                let k = 2.0 / (g + 1.0) + (g - 1.0) / ((g + 1.0) * c) * (w.velocity - s);
                GasState::new(
                    w.density * k.powf(2.0 / (g - 1.0)),
                    2.0 / (g + 1.0) * (c + 0.5 * (g - 1.0) * w.velocity + s),
                    w.pressure * k.powf(2.0 * g / (g - 1.0)),
                )
            }
        };
        GasState::new(state.density, sign * state.velocity, state.pressure)
    }

    /// The solution at position `x` and time `t > 0`, the interface at `x0`.
    pub fn at(&self, x: f64, t: f64, x0: f64) -> GasState {
        self.sample((x - x0) / t)
    }
}

/// Toro's `f_K(p)` and its derivative (eqs. 4.6–4.7, 4.37).
fn pressure_function(p: f64, w: GasState, g: f64) -> (f64, f64) {
    let c = w.sound_speed(g);
    if p > w.pressure {
        let a = 2.0 / ((g + 1.0) * w.density);
        let b = (g - 1.0) / (g + 1.0) * w.pressure;
        let root = (a / (p + b)).sqrt();
        ((p - w.pressure) * root, root * (1.0 - 0.5 * (p - w.pressure) / (b + p)))
    } else {
        let ratio = p / w.pressure;
        let f = 2.0 * c / (g - 1.0) * (ratio.powf((g - 1.0) / (2.0 * g)) - 1.0);
        (f, ratio.powf(-(g + 1.0) / (2.0 * g)) / (w.density * c))
    }
}

/// The density behind the wave of side `w` (eqs. 4.50, 4.53).
fn star_density(p: f64, w: GasState, g: f64) -> f64 {
    let ratio = p / w.pressure;
    if p > w.pressure {
        let m = (g - 1.0) / (g + 1.0);
        w.density * (ratio + m) / (m * ratio + 1.0)
    } else {
        w.density * ratio.powf(1.0 / g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Toro's five tests (Table 4.1) and his exact star states (Table 4.3):
    /// `(left, right, p*, u*, ρ*L, ρ*R)`.
    /// `(left (ρ, u, p), right, p*, u*, ρ*L, ρ*R)`.
    type Case = ([f64; 3], [f64; 3], f64, f64, f64, f64);
    const TORO: [Case; 5] = [
        ([1.0, 0.0, 1.0], [0.125, 0.0, 0.1], 0.30313, 0.92745, 0.42632, 0.26557),
        ([1.0, -2.0, 0.4], [1.0, 2.0, 0.4], 0.00189, 0.0, 0.02185, 0.02185),
        ([1.0, 0.0, 1000.0], [1.0, 0.0, 0.01], 460.894, 19.5975, 0.57506, 5.99924),
        ([1.0, 0.0, 0.01], [1.0, 0.0, 100.0], 46.0950, -6.19633, 5.99242, 0.57511),
        ([5.99924, 19.5975, 460.894], [5.99242, -6.19633, 46.0950], 1691.64, 8.68975, 14.2823, 31.0426),
    ];

    fn state(s: [f64; 3]) -> GasState {
        GasState::new(s[0], s[1], s[2])
    }

    /// Agreement to the digits Toro prints (five or six significant figures).
    fn close(a: f64, b: f64, what: &str, test: usize) {
        let tolerance = 6e-5 * b.abs().max(1e-3) + 5e-6;
        assert!((a - b).abs() <= tolerance, "test {}: {what} = {a}, Toro {b}", test + 1);
    }

    #[test]
    fn star_states_are_toros() {
        for (n, &(l, r, p, u, rl, rr)) in TORO.iter().enumerate() {
            let s = RiemannProblem::solve(state(l), state(r), 1.4).unwrap().star;
            close(s.pressure, p, "p*", n);
            close(s.velocity, u, "u*", n);
            close(s.density_left, rl, "ρ*L", n);
            close(s.density_right, rr, "ρ*R", n);
        }
    }

    #[test]
    fn the_solution_is_continuous_across_rarefactions_and_keeps_the_star_state() {
        let sod = RiemannProblem::solve(state(TORO[0].0), state(TORO[0].1), 1.4).unwrap();
        // Far left and right: the initial states.
        assert_eq!(sod.sample(-10.0), sod.left);
        assert_eq!(sod.sample(10.0), sod.right);
        // The rarefaction fan joins the left state and the star state continuously.
        let c = (1.4f64).sqrt();
        let head = sod.sample(-c + 1e-9);
        assert!((head.density - 1.0).abs() < 1e-6 && (head.pressure - 1.0).abs() < 1e-6);
        let c_star = c * (sod.star.pressure).powf(0.4 / 2.8);
        let tail = sod.sample(sod.star.velocity - c_star - 1e-9);
        assert!((tail.pressure - sod.star.pressure).abs() < 1e-6);
        assert!((tail.velocity - sod.star.velocity).abs() < 1e-6);
        // Either side of the contact: the pressure and speed of the star, two densities.
        let (a, b) = (sod.sample(sod.star.velocity - 1e-9), sod.sample(sod.star.velocity + 1e-9));
        assert_eq!((a.pressure, a.velocity), (b.pressure, b.velocity));
        assert_eq!((a.density, b.density), (sod.star.density_left, sod.star.density_right));
        // The shock satisfies the Rankine–Hugoniot mass condition: ρ*R (u* − S) = ρR (0 − S).
        let s = 0.92745 + 0.8; // between the contact and the shock
        assert_eq!(sod.sample(s).density, sod.star.density_right);
        let g = 1.4;
        let shock = -(g * 0.1f64 / 0.125).sqrt()
            * ((g + 1.0) / (2.0 * g) * sod.star.pressure / 0.1 + (g - 1.0) / (2.0 * g)).sqrt();
        let shock = -shock; // right-moving
        let mass = sod.star.density_right * (sod.star.velocity - shock) - 0.125 * (0.0 - shock);
        assert!(mass.abs() < 1e-10, "mass flux through the shock {mass}");
        assert_eq!(sod.sample(shock - 1e-9).density, sod.star.density_right);
        assert_eq!(sod.sample(shock + 1e-9), sod.right);
    }

    #[test]
    fn mirrored_problems_give_mirrored_solutions() {
        let (l, r) = (state(TORO[2].0), state(TORO[2].1));
        let a = RiemannProblem::solve(l, r, 1.4).unwrap();
        let flip = |s: GasState| GasState::new(s.density, -s.velocity, s.pressure);
        let b = RiemannProblem::solve(flip(r), flip(l), 1.4).unwrap();
        for s in [-30.0, -5.0, -0.3, 0.0, 1.0, 7.0, 19.0, 25.0] {
            let (x, y) = (a.sample(s), flip(b.sample(-s)));
            assert!((x.density - y.density).abs() < 1e-9 * x.density, "{s}");
            assert!((x.pressure - y.pressure).abs() < 1e-9 * x.pressure, "{s}");
        }
    }

    #[test]
    fn bad_states_are_refused() {
        let good = GasState::new(1.0, 0.0, 1.0);
        assert!(matches!(RiemannProblem::solve(good, good, 1.0), Err(RiemannError::NonPhysical(_))));
        assert!(matches!(
            RiemannProblem::solve(GasState::new(-1.0, 0.0, 1.0), good, 1.4),
            Err(RiemannError::NonPhysical(_))
        ));
        let apart = |u: f64| RiemannProblem::solve(GasState::new(1.0, -u, 0.4), GasState::new(1.0, u, 0.4), 1.4);
        assert_eq!(apart(10.0), Err(RiemannError::Vacuum));
        assert!(apart(2.0).is_ok());
    }
}
