//! Pressure forces, one file per formulation, chosen by name in the scene.
//!
//! - `monaghan-1992` ([`monaghan1992`]): `a_i = −Σ m_j (p_i/ρ_i² + p_j/ρ_j²) ∇_i W_ij`,
//!   antisymmetric in the pair: conserves momentum to round-off. The default.
//! - `muller-2003` ([`muller2003`]): the report's symmetric form,
//!   `a_i = −(1/ρ_i) Σ m_j (p_i + p_j)/(2 ρ_j) ∇W_spiky(r_ij)`, with the spiky
//!   kernel whatever the scene's kernel; it conserves momentum too, but tends to
//!   `−∇p/(2ρ)`, half the pressure gradient (see [`muller2003`]).

pub mod monaghan1992;
pub mod muller2003;

use super::pair::Pair;
use crate::math::Vector;

/// A pressure formulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Pressure {
    /// Monaghan (1992), momentum conserving.
    #[serde(rename = "monaghan-1992")]
    Monaghan1992,
    /// Müller, Charypar & Gross (2003), symmetric with the spiky kernel.
    #[serde(rename = "muller-2003")]
    Muller2003,
}

/// How a gas's pressure force is discretised (`[gas] formulation`; the
/// pair terms are in [`crate::gas`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GasFormulation {
    /// The standard density–energy SPH: `P_i = (γ − 1) ρ_i u_i`.
    #[default]
    DensityEnergy,
    /// Pressure–energy SPH, the smoothed pressure `P̄_i = (γ − 1) Σ_j m_j u_j W_ij(h_i)`
    /// ([`crate::gas::hopkins2013`]).
    PressureEnergy,
}

impl Pressure {
    /// The acceleration of `i` due to `j`. `spiky_grad` is `∇_i W_spiky(r_ij)`,
    /// used by the Müller form only.
    #[inline(always)]
    pub fn acceleration<const D: usize>(&self, pair: &Pair<D>, spiky_grad: impl FnOnce() -> Vector<D>) -> Vector<D> {
        match self {
            Pressure::Monaghan1992 => monaghan1992::acceleration(pair),
            Pressure::Muller2003 => muller2003::acceleration(pair, spiky_grad()),
        }
    }

    /// Whether the form needs the spiky kernel's gradient.
    pub fn uses_spiky(&self) -> bool {
        matches!(self, Pressure::Muller2003)
    }
}

/// The pressure solvers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolverMethod {
    /// Weakly compressible SPH: pressure from an equation of state.
    Wcsph,
    /// Divergence-free SPH (Bender & Koschier 2015, 2017).
    Dfsph,
    /// Implicit incompressible SPH (Ihmsen et al. 2014).
    Iisph,
    /// Predictive-corrective incompressible SPH (Solenthaler & Pajarola 2009).
    Pcisph,
}

impl SolverMethod {
    /// The name as in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Wcsph => "wcsph",
            Self::Dfsph => "dfsph",
            Self::Iisph => "iisph",
            Self::Pcisph => "pcisph",
        }
    }

    /// Whether the solver holds the density at the rest density by an
    /// iterative pressure solve (no equation of state).
    pub fn is_incompressible(self) -> bool {
        self != Self::Wcsph
    }
}

impl std::fmt::Display for SolverMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
