//! Relaxation of a star onto SPH's own equilibrium by damped motion
//! (Gingold & Monaghan 1977, who found their polytropes' equilibria with a
//! velocity-damping force; Price et al. 2018 relax stars by shifting).
//!
//! A star laid out on the exact profile is not in SPH's equilibrium: the
//! smoothed density differs from the profile near the surface and from
//! point to point of the lattice, and the star rings about the equilibrium
//! it lacks. Relaxing moves the particles under pressure and gravity with
//! every particle held on the adiabat `P = K ρ^γ` (its internal energy set
//! from its SPH density after each step, so that viscosity heats nothing)
//! and the velocities damped by `exp(−Δt/τ)` each step. The modes whose
//! frequency `ω` exceeds `1/(2τ)` decay as `exp(−t/(2τ))`, the slower ones
//! as `exp(−ω²τ t)`. At the end the velocities, the time, the step count and
//! the viscosities start again from zero and the initial values, on the
//! adiabat: the state a run starts from.

use super::{GasError, GasSimulation};
use crate::kernels::Kernel;
use crate::math::Vector;

/// A damped relaxation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Relaxation {
    /// `K` of `P = K ρ^γ`.
    pub adiabat: f64,
    /// How long the damped motion runs.
    pub duration: f64,
    /// The damping time `τ`.
    pub damping_time: f64,
}

impl<K: Kernel, const D: usize> GasSimulation<K, D> {
    /// Relaxes the gas as [`Relaxation`] says (in one process; a duration of
    /// 0 only puts it on the adiabat at its SPH densities), calling
    /// `progress` with the fraction done after each step; it returns whether
    /// to go on ([`GasError::Interrupted`] if not).
    pub fn relax(&mut self, relaxation: &Relaxation, progress: &mut dyn FnMut(f64) -> bool) -> Result<(), GasError> {
        let Relaxation { adiabat, duration, damping_time } = *relaxation;
        if !(duration.is_finite() && duration >= 0.0 && damping_time.is_finite() && damping_time > 0.0) {
            return Err(GasError::Invalid(format!(
                "a relaxation needs a finite duration ≥ 0 and a damping time > 0; got {duration} and {damping_time}"
            )));
        }
        if !(self.time == 0.0 && self.steps == 0) {
            return Err(GasError::Invalid(format!("relaxation starts a run; this gas is at t = {}", self.time)));
        }
        let alpha = self.alpha.clone();
        self.set_adiabat(adiabat)?;
        while self.time < duration {
            let dt = self.step(duration)?;
            let damping = (-dt / damping_time).exp();
            self.hold_on_adiabat(adiabat, damping);
            if !progress(self.time / duration) {
                return Err(GasError::Interrupted);
            }
        }
        let p = &mut self.particles;
        for i in (0..p.len()).filter(|&i| !p.fixed[i]) {
            p.velocity[i] = Vector::zeros();
        }
        self.alpha = alpha;
        self.time = 0.0;
        self.steps = 0;
        self.set_adiabat(adiabat)
    }

    /// Damps the moving particles' velocities by `damping` and sets their
    /// thermal variable on the adiabat `K` at their SPH densities.
    fn hold_on_adiabat(&mut self, adiabat: f64, damping: f64) {
        let g = self.settings.gamma;
        let entropy = self.settings.entropy;
        let p = &mut self.particles;
        for i in (0..p.len()).filter(|&i| !p.fixed[i]) {
            p.velocity[i] *= damping;
            p.internal_energy[i] = adiabat * self.density[i].powf(g - 1.0) / (g - 1.0);
            if entropy {
                self.entropy[i] = adiabat;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::gas::{GasError, GasSimulation};
    use crate::kernels::bspline::Cubic;
    use crate::scene::gas::GasScene;

    fn star(relaxation: &str) -> GasScene {
        let keys = ["particles.spacing=0.2".to_string(), format!("initial.relaxation={relaxation}")];
        GasScene::load_with("polytrope-3d", &keys).unwrap().0
    }

    /// A relaxed star starts at rest, at t = 0 with no steps taken, on its
    /// adiabat `u = Kρ/(γ − 1)` (K = 2/π), with less kinetic energy gained in
    /// its first step than the star laid out on the exact profile. (How
    /// much less it rings: `gas::tests::a_polytrope_stays_in_equilibrium`.)
    #[test]
    fn a_relaxed_star_starts_at_rest_on_its_adiabat() {
        let mut relaxed = GasSimulation::<Cubic, 3>::from_scene(&star("3"), Cubic).unwrap();
        let mut raw = GasSimulation::<Cubic, 3>::from_scene(&star("0"), Cubic).unwrap();
        assert_eq!((relaxed.time, relaxed.steps), (0.0, 0));
        assert!(relaxed.particles.velocity.iter().all(|v| v.norm() == 0.0));
        // On the adiabat to the smoothing lengths' tolerance: the rates of the
        // start solve the densities once more, from the u's densities.
        let (k, tolerance) = (2.0 / std::f64::consts::PI, relaxed.settings().smoothing.tolerance);
        for (u, rho) in relaxed.particles.internal_energy.iter().zip(&relaxed.density) {
            assert!((u / (k * rho) - 1.0).abs() < 10.0 * tolerance, "u = {u} off the adiabat at ρ = {rho}");
        }
        let dt = 1e-3;
        relaxed.step(dt).unwrap();
        raw.step(dt).unwrap();
        let (after, before) = (relaxed.energies().0, raw.energies().0);
        assert!(after < 0.1 * before, "kinetic energy after a step: {after:.3e} relaxed, {before:.3e} not");
    }

    /// A progress callback that says stop ends the relaxation with
    /// [`GasError::Interrupted`].
    #[test]
    fn a_relaxation_stops_when_asked() {
        let scene = star("1");
        let stopped = GasSimulation::<Cubic, 3>::from_scene_reporting(&scene, Cubic, &mut |f| f < 0.1);
        assert_eq!(stopped.err(), Some(GasError::Interrupted));
    }
}
