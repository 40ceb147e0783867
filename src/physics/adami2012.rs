//! Solid walls of boundary particles: Adami, S., Hu, X. Y. & Adams, N. A.
//! (2012), "A generalized wall boundary condition for smoothed particle
//! hydrodynamics", J. Comput. Phys. 231, 7057–7075, eq. (22)–(27).
//!
//! Each wall particle `w` takes the pressure the fluid would have there,
//! extrapolated from its fluid neighbours `f` with the hydrostatic correction,
//! `p_w = (Σ_f p_f W_wf + (g − a_w)·Σ_f ρ_f r_wf W_wf) / Σ_f W_wf`,
//! its density from the equation of state at that pressure, and, for no-slip,
//! the velocity `2 v_wall − Σ_f v_f W_wf / Σ_f W_wf` in viscous terms. Fluid
//! particles then see walls as fluid: the pressure keeps them out, the
//! extrapolation gives the hydrostatic pressure at the wall (why this model:
//! it holds a tank at rest with the right pressure, which the hydrostatic test
//! checks, and needs no tuning of repulsive forces).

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
    /// `Σ_f v_f W_wf`.
    pub velocity: Vector<D>,
}

impl<const D: usize> Default for WallSums<D> {
    fn default() -> Self {
        Self { weight: 0.0, pressure: 0.0, density_offset: Vector::zeros(), velocity: Vector::zeros() }
    }
}

impl<const D: usize> WallSums<D> {
    /// Adds fluid neighbour `f` at `r_wf = x_w − x_f` with kernel value `w`.
    #[inline(always)]
    pub fn add(&mut self, w: f64, p_f: f64, rho_f: f64, v_f: Vector<D>, r_wf: Vector<D>) {
        self.weight += w;
        self.pressure += p_f * w;
        self.density_offset += r_wf * (rho_f * w);
        self.velocity += v_f * w;
    }

    /// The wall pressure and the extrapolated fluid velocity at the wall, for a
    /// static wall under gravity `g`; `None` without fluid neighbours.
    pub fn finish(&self, g: Vector<D>) -> Option<(f64, Vector<D>)> {
        if self.weight <= 0.0 {
            return None;
        }
        let p = (self.pressure + g.dot(self.density_offset)) / self.weight;
        Some((p, self.velocity / self.weight))
    }
}
