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

/// The switch of a gas's artificial viscosity: how each particle's `α`
/// follows the flow, between `alpha_min` and `alpha_max` (`[gas] switch`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViscositySwitch {
    /// Morris & Monaghan (1997): `α` rises with the compression `−∇·v`
    /// ([`crate::gas::morris_monaghan1997`]).
    #[serde(rename = "morris-monaghan-1997", alias = "morris-monaghan1997")]
    MorrisMonaghan1997,
    /// Cullen & Dehnen (2010): `α` rises with the convergence's rate
    /// `−d(∇·v)/dt` ([`crate::gas::cullen_dehnen2010`]).
    #[serde(rename = "cullen-dehnen-2010")]
    CullenDehnen2010,
    /// None: `α = alpha_max`.
    None,
}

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
    /// difference to use (for walls, the no-slip continuation); `h` is the
    /// kernel's smoothing length ([`Kernel::smoothing_length_ratio`](crate::kernels::Kernel::smoothing_length_ratio)),
    /// `regulariser` Morris's `η²` ([`morris1997::regulariser`]);
    /// `viscosity_laplacian` gives `∇²W_visc(r)` for the Müller form.
    #[inline(always)]
    pub fn acceleration<const D: usize>(
        &self,
        pair: &Pair<D>,
        h: f64,
        regulariser: f64,
        viscosity_laplacian: impl FnOnce() -> f64,
    ) -> Vector<D> {
        match *self {
            Viscosity::None => Vector::zeros(),
            Viscosity::Artificial { alpha, beta } => monaghan1992::acceleration(pair, h, alpha, beta),
            Viscosity::Morris { dynamic_viscosity } => morris1997::acceleration(pair, regulariser, dynamic_viscosity),
            Viscosity::Muller { dynamic_viscosity } => {
                muller2003::acceleration(pair, dynamic_viscosity, viscosity_laplacian())
            }
        }
    }

    /// Whether walls are no-slip for this model when the scene does not say:
    /// yes for the laminar viscosities (Morris et al. 1997, Adami et al. 2012
    /// resolve the boundary layer), no for artificial viscosity and none.
    /// Artificial viscosity is a numerical dissipation whose effective
    /// kinematic viscosity `α h c₀/8` is about a thousand times water's: a
    /// no-slip wall with it grows a boundary layer `√(α h c₀ t/8)` thick (6–8
    /// particle rows in the 2D dam break) where the real one is a fraction of
    /// a millimetre, so its walls are free-slip, as in Monaghan (1994).
    pub fn default_no_slip(&self) -> bool {
        matches!(self, Viscosity::Morris { .. } | Viscosity::Muller { .. })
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
