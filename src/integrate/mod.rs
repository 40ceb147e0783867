//! Time integration: the schemes and the adaptive time step; individual
//! time steps in power-of-two bins ([`time_bins`]) with their limiter
//! ([`saitoh_makino2009`]).
//!
//! - **Leapfrog** (kick–drift–kick): `v ← v + a dt/2`, `x ← x + v dt`, new
//!   rates, `v ← v + a dt/2`; second order, symplectic, reversible.
//! - **Symplectic Euler**: `v ← v + a dt`, `x ← x + v dt`, new rates; first order.
//!
//! Densities integrated by the continuity equation follow the velocities.
//!
//! The step is the smallest of the limits ([`TimeStep`]), with `dx` the
//! particle spacing: CFL `dt ≤ C_cfl dx/(c₀ + v_max)`, force
//! `dt ≤ C_f √(dx/a_max)`, viscous `dt ≤ C_v dx²/ν`, and for an artificial
//! viscosity `dt ≤ C_cfl dx/(0.6 α c₀)`.

pub mod saitoh_makino2009;
pub mod time_bins;

use serde::{Deserialize, Serialize};

/// The time integrators (a scene's `integrator.type`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// Kick–drift–kick leapfrog.
    Leapfrog,
    /// Symplectic Euler: kick, then drift with the new velocity.
    SymplecticEuler,
}

/// The factors and inputs of the adaptive time step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeStep {
    /// `C_cfl` in (0, 1].
    pub cfl: f64,
    /// `C_f` in (0, 1].
    pub force: f64,
    /// `C_v` in (0, 1].
    pub viscous: f64,
    /// Largest step (s).
    pub max_dt: f64,
    /// Particle spacing `dx` (m).
    pub spacing: f64,
    /// Reference speed of sound `c₀` (m/s).
    pub sound_speed: f64,
    /// Kinematic viscosity `ν` (m²/s), if any.
    pub kinematic_viscosity: Option<f64>,
    /// The signal speed of an artificial viscosity, `0.6 α c₀` (m/s; 0 for
    /// none): Monaghan's (1992) condition `dt ≤ C_cfl dx/(c₀ + 0.6 α c₀)`
    /// taken as its own limit, `C_cfl dx/(0.6 α c₀)`, which binds only where
    /// `α` is beyond ~1.7 (an `α` of 10⁹ otherwise blows a run up in a step).
    pub viscous_signal: f64,
}

impl TimeStep {
    /// The step for the largest speed `v_max` and acceleration `a_max`.
    pub fn dt(&self, max_speed: f64, max_acceleration: f64) -> f64 {
        let dx = self.spacing;
        let mut dt = self.cfl * dx / (self.sound_speed + max_speed);
        if max_acceleration > 0.0 {
            dt = dt.min(self.force * (dx / max_acceleration).sqrt());
        }
        if let Some(nu) = self.kinematic_viscosity.filter(|&nu| nu > 0.0) {
            dt = dt.min(self.viscous * dx * dx / nu);
        }
        if self.viscous_signal > 0.0 {
            dt = dt.min(self.cfl * dx / self.viscous_signal);
        }
        dt.min(self.max_dt)
    }

    /// Which limit sets [`dt`](Self::dt), and what in a scene sets that
    /// limit: the advice of a step that collapsed.
    pub fn limiting(&self, max_speed: f64, max_acceleration: f64) -> &'static str {
        let dx = self.spacing;
        let cfl = self.cfl * dx / (self.sound_speed + max_speed);
        let force = if max_acceleration > 0.0 { self.force * (dx / max_acceleration).sqrt() } else { f64::INFINITY };
        let viscous = match self.kinematic_viscosity.filter(|&nu| nu > 0.0) {
            Some(nu) => self.viscous * dx * dx / nu,
            None => f64::INFINITY,
        };
        let artificial = if self.viscous_signal > 0.0 { self.cfl * dx / self.viscous_signal } else { f64::INFINITY };
        let smallest = cfl.min(force).min(viscous).min(artificial).min(self.max_dt);
        if viscous <= smallest {
            "the viscous limit C_v dx²/ν sets it: the viscosity of [viscosity] is far too large for this spacing"
        } else if artificial <= smallest {
            "the artificial viscosity's limit C_cfl dx/(0.6 α c0) sets it: viscosity.alpha is far too large"
        } else if self.max_dt <= smallest {
            "integrator.max_dt sets it"
        } else if force <= smallest {
            "the force limit sets it: the gravity, a body force or the viscosity ([viscosity]) of the scene is far off, or the run is unstable"
        } else {
            "the CFL limit sets it: a velocity of the scene is far off, or the run is unstable"
        }
    }
}

/// How much of the step each kick takes: leapfrog kicks twice by half a step,
/// symplectic Euler once by a whole step before the drift.
pub fn kicks(kind: IntegratorKind) -> (f64, f64) {
    match kind {
        IntegratorKind::Leapfrog => (0.5, 0.5),
        IntegratorKind::SymplecticEuler => (1.0, 0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_smallest_limit_wins() {
        let ts = TimeStep {
            cfl: 0.25,
            force: 0.25,
            viscous: 0.125,
            max_dt: 1.0,
            spacing: 0.01,
            sound_speed: 20.0,
            kinematic_viscosity: None,
            viscous_signal: 0.0,
        };
        assert_eq!(ts.dt(0.0, 0.0), 0.25 * 0.01 / 20.0);
        assert_eq!(ts.dt(0.0, 1e6), 0.25 * (0.01f64 / 1e6).sqrt());
        let viscous = TimeStep { kinematic_viscosity: Some(1.0), ..ts };
        assert_eq!(viscous.dt(0.0, 0.0), 0.125 * 1e-4);
        assert_eq!(TimeStep { max_dt: 1e-9, ..ts }.dt(0.0, 0.0), 1e-9);
        // An artificial viscosity's limit binds only for a large α.
        let alpha = |a: f64| TimeStep { viscous_signal: 0.6 * a * 20.0, ..ts };
        assert_eq!(alpha(0.1).dt(0.0, 0.0), ts.dt(0.0, 0.0));
        assert_eq!(alpha(1e9).dt(0.0, 0.0), 0.25 * 0.01 / (0.6 * 1e9 * 20.0));
        assert!(alpha(1e9).limiting(0.0, 0.0).contains("viscosity.alpha"));
        assert!(viscous.limiting(0.0, 0.0).contains("[viscosity]"));
        assert!(ts.limiting(0.0, 1e6).contains("force"));
        assert_eq!(kicks(IntegratorKind::Leapfrog), (0.5, 0.5));
    }

    /// A harmonic oscillator: leapfrog is second order, symplectic Euler first.
    #[test]
    fn schemes_have_their_order() {
        let run = |kind: IntegratorKind, dt: f64| {
            let (first, second) = kicks(kind);
            let (mut x, mut v) = (1.0f64, 0.0f64);
            let mut a = -x;
            // To t = 1 (not a whole period, where symplectic Euler's O(dt) distortion cancels).
            let steps = (1.0 / dt).round() as usize;
            for _ in 0..steps {
                v += a * first * dt;
                x += v * dt;
                a = -x;
                v += a * second * dt;
            }
            let t = steps as f64 * dt;
            (x - t.cos()).abs() + (v + t.sin()).abs()
        };
        for kind in [IntegratorKind::Leapfrog, IntegratorKind::SymplecticEuler] {
            let (coarse, fine) = (run(kind, 0.01), run(kind, 0.005));
            let order = (coarse / fine).log2();
            let expect = if kind == IntegratorKind::Leapfrog { 2.0 } else { 1.0 };
            assert!((order - expect).abs() < 0.3, "{kind:?}: order {order}");
        }
    }
}
