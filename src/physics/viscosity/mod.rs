//! Viscous forces, one file per formulation, chosen by name in the scene.
//!
//! | name | file | coefficient |
//! |---|---|---|
//! | `artificial` | [`monaghan1992`] | dimensionless `α`, `β` |
//! | `morris-1997` | [`morris1997`] | dynamic viscosity `μ` in Pa·s |
//! | `muller-2003` | [`muller2003`] | dynamic viscosity `μ` in Pa·s |
//!
//! All three are antisymmetric in the pair (`m_i a_i←j = −m_j a_j←i`, for
//! any masses and densities) and conserve momentum to round-off.

pub mod monaghan1992;
pub mod morris1997;
pub mod muller2003;

use super::pair::Pair;
use crate::math::Vector;

/// A viscosity formulation with its coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Viscosity {
    /// No viscous force.
    None,
    /// Monaghan's artificial viscosity.
    Artificial {
        /// Linear coefficient `α` (dimensionless, typically 0.01–0.1 for water).
        alpha: f64,
        /// Quadratic coefficient `β` (dimensionless, 0 for water).
        beta: f64,
    },
    /// Morris, Fox & Zhu (1997) laminar viscosity.
    Morris {
        /// Dynamic viscosity `μ` (Pa·s).
        dynamic_viscosity: f64,
    },
    /// Müller et al. (2003) with the viscosity kernel's Laplacian.
    Muller {
        /// Dynamic viscosity `μ` (Pa·s).
        dynamic_viscosity: f64,
    },
}

impl Viscosity {
    /// The acceleration of `i` due to `j`. `v_ij` in `pair` is the velocity
    /// difference to use (for walls, the extrapolated wall velocity); `h` is
    /// half the support radius; `viscosity_laplacian` gives `∇²W_visc(r)` for
    /// the Müller form.
    #[inline(always)]
    pub fn acceleration<const D: usize>(
        &self,
        pair: &Pair<D>,
        h: f64,
        viscosity_laplacian: impl FnOnce() -> f64,
    ) -> Vector<D> {
        match *self {
            Viscosity::None => Vector::zeros(),
            Viscosity::Artificial { alpha, beta } => monaghan1992::acceleration(pair, h, alpha, beta),
            Viscosity::Morris { dynamic_viscosity } => morris1997::acceleration(pair, h, dynamic_viscosity),
            Viscosity::Muller { dynamic_viscosity } => {
                muller2003::acceleration(pair, dynamic_viscosity, viscosity_laplacian())
            }
        }
    }

    /// The kinematic viscosity `ν` (m²/s) at rest density `rho0`, for the
    /// viscous time-step limit; `None` for artificial viscosity or none.
    pub fn kinematic(&self, rho0: f64) -> Option<f64> {
        match *self {
            Viscosity::Morris { dynamic_viscosity } | Viscosity::Muller { dynamic_viscosity } => {
                Some(dynamic_viscosity / rho0)
            }
            _ => None,
        }
    }
}
