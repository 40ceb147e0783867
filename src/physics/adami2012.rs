//! Solid walls of boundary particles: Adami, S., Hu, X. Y. & Adams, N. A.
//! (2012), "A generalized wall boundary condition for smoothed particle
//! hydrodynamics", J. Comput. Phys. 231, 7057–7075, eq. (22)–(27).
//!
//! Each wall particle `w` takes the pressure the fluid would have there,
//! extrapolated from its fluid neighbours `f` with the hydrostatic correction,
//! `p_w = (Σ_f p_f W_wf + (g − a_w)·Σ_f ρ_f r_wf W_wf) / Σ_f W_wf`,
//! its density from the equation of state at that pressure, and its volume
//! `dx^D` (so its mass is that density times the volume). Fluid particles then
//! see walls as fluid: the pressure keeps them out, the extrapolation gives the
//! hydrostatic pressure at the wall (why this model: it holds a tank at rest
//! with the right pressure, which the hydrostatic test checks, and needs no
//! tuning of repulsive forces). The paper's no-slip wall velocity (the
//! Shepard-averaged fluid velocity, mirrored) is replaced by the per-pair
//! linear continuation of Morris et al. (1997), exact for a linear shear (see
//! [`crate::physics::viscosity::morris1997::no_slip_factor`]).

use crate::math::Vector;

/// Sums over the fluid neighbours of one wall particle.
#[derive(Clone, Copy, Debug)]
pub struct WallSums<const D: usize> {
    /// `Σ_f W_wf`.
    pub weight: f64,
    /// `Σ_f p_f W_wf`.
    pub pressure: f64,
    /// `Σ_f ρ_f r_wf W_wf`.
    pub density_offset: Vector<D>,
}

impl<const D: usize> Default for WallSums<D> {
    fn default() -> Self {
        Self { weight: 0.0, pressure: 0.0, density_offset: Vector::zeros() }
    }
}

impl<const D: usize> WallSums<D> {
    /// Adds fluid neighbour `f` at `r_wf = x_w − x_f` with kernel value `w`.
    #[inline(always)]
    pub fn add(&mut self, w: f64, p_f: f64, rho_f: f64, r_wf: Vector<D>) {
        self.weight += w;
        self.pressure += p_f * w;
        self.density_offset += r_wf * (rho_f * w);
    }

    /// The wall pressure under the body acceleration `g` (gravity less the
    /// wall's own acceleration, for a moving wall); `None` without
    /// fluid neighbours.
    pub fn finish(&self, g: Vector<D>) -> Option<f64> {
        if self.weight <= 0.0 {
            return None;
        }
        Some((self.pressure + g.dot(self.density_offset)) / self.weight)
    }
}

/// The wall pressure kept at or above the rest pressure `rest`: a wall
/// pushes the fluid, it does not hold it by suction.
///
/// Where fluid separates from a wall (a collapsing column leaving the wall
/// behind it, a wave drawing back) the extrapolated pressure falls below the
/// rest pressure; with the weakly compressible equation of state that tension
/// pulls the fluid particles next to the wall into tight clumps that stay glued
/// to it above the free surface (the tensile instability). Real water there
/// separates (it ventilates or cavitates) rather than hangs on: clipping the
/// wall's pressure at the rest pressure lets it, and changes nothing where the
/// fluid presses on the wall.
#[inline(always)]
pub fn no_suction(pressure: f64, rest: f64) -> f64 {
    pressure.max(rest)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::eos::EquationOfState;
    use crate::physics::test_support::{Lattice, SCENE_KERNELS};

    /// Two fluid neighbours with hand-picked weights against the formula evaluated by hand.
    #[test]
    fn matches_the_formula_by_hand() {
        let mut sums = WallSums::<2>::default();
        sums.add(2.0, 100.0, 1000.0, Vector::new([0.0, -0.1]));
        sums.add(1.0, 400.0, 1010.0, Vector::new([0.1, -0.2]));
        // Σ W = 3, Σ p W = 600, Σ ρ r W = (0, −200) + (101, −202) = (101, −402),
        // g·Σ ρ r W = 4020 with g = (0, −10): p_w = 4620/3 = 1540.
        let p = sums.finish(Vector::new([0.0, -10.0])).unwrap();
        assert!((p - 1540.0).abs() < 1e-12 * 1540.0, "{p}");
        assert!(WallSums::<2>::default().finish(Vector::new([0.0, -10.0])).is_none(), "no fluid, no pressure");
    }

    /// Suction is clipped at the rest pressure; pressing is kept.
    #[test]
    fn walls_push_and_do_not_pull() {
        assert_eq!(no_suction(-130.0, 0.0), 0.0);
        assert_eq!(no_suction(2500.0, 0.0), 2500.0);
        assert_eq!(no_suction(50.0, 100.0), 100.0, "the rest pressure includes the background");
    }

    /// A wall particle below fluid at the hydrostatic pressure `p = ρ₀ |g| (y_s − y)`
    /// gets the hydrostatic pressure at its own position, exactly at constant density
    /// and within `|g| max|ρ_f − ρ₀| H` for the weakly compressible density; in 2D and 3D.
    #[test]
    fn extrapolates_the_hydrostatic_pressure() {
        fn check<const D: usize>() {
            let (rho0, surface, dx) = (1000.0, 0.4, 0.01);
            let up = Vector::<D>::from_fn(|k| if k == D - 1 { 1.0 } else { 0.0 });
            let g = up * -9.81;
            let eos = EquationOfState::Tait { rest_density: rho0, sound_speed: 20.0, gamma: 7.0, background: 0.0 };
            let pressure = move |x: Vector<D>| rho0 * 9.81 * (surface - x.dot(up));
            for (kernel, ratio) in SCENE_KERNELS {
                // Fluid fills y ≥ 0; the wall particles sit in the rows below it that
                // the fluid reaches, off the fluid's columns.
                for row in (1..).take_while(|&row| (row as f64) < ratio) {
                    let side = Vector::from_fn(|k| if k + 1 < D { 0.3 * (k + 1) as f64 * dx } else { 0.0 });
                    let wall = up * (-(row as f64) * dx) + side;
                    let expect = pressure(wall);
                    for compressible in [false, true] {
                        let density = move |x| if compressible { eos.density(pressure(x)) } else { rho0 };
                        let lattice = Lattice::<D>::new(kernel, dx, ratio)
                            .centred_at(wall)
                            .keep(move |x| x.dot(up) >= 0.0)
                            .density(density)
                            .pressure(pressure);
                        let mut sums = WallSums::<D>::default();
                        let mut excess = 0.0f64;
                        for pair in lattice.pairs() {
                            sums.add(pair.w, pair.p_j, pair.rho_j, pair.r_ij);
                            excess = excess.max((pair.rho_j - rho0).abs());
                        }
                        let p_w = sums.finish(g).expect("the wall has fluid neighbours");
                        let bound = if compressible { 9.81 * excess * lattice.support_radius } else { 1e-12 * expect };
                        assert!(
                            (p_w - expect).abs() <= bound,
                            "{D}D, {kernel}, H = {ratio} dx, row {row}, compressible {compressible}: \
                             {p_w} Pa vs {expect} Pa (bound {bound} Pa)"
                        );
                    }
                }
            }
        }
        check::<2>();
        check::<3>();
    }
}
