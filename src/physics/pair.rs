//! The quantities of one interacting pair, computed once and shared by every
//! term, so that the terms read like their papers.

use crate::math::Vector;

/// Particle `i` and its neighbour `j`.
#[derive(Clone, Copy, Debug)]
pub struct Pair<const D: usize> {
    /// The separation `x_i − x_j` (minimum image).
    pub r_ij: Vector<D>,
    /// Its length.
    pub r: f64,
    /// `∇_i W(r_ij)` of the scene's kernel.
    pub grad_w: Vector<D>,
    /// `W(r_ij)` of the scene's kernel.
    pub w: f64,
    /// `v_i − v_j`.
    pub v_ij: Vector<D>,
    /// Mass of `j`.
    pub m_j: f64,
    /// Densities.
    pub rho_i: f64,
    /// Density of `j`.
    pub rho_j: f64,
    /// Pressures.
    pub p_i: f64,
    /// Pressure of `j`.
    pub p_j: f64,
    /// Sound speeds.
    pub c_i: f64,
    /// Sound speed of `j`.
    pub c_j: f64,
}
