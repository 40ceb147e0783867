//! Gas scenes: compressible SPH with adaptive smoothing lengths (see
//! [`crate::gas`]). A scene file with a `[gas]` table is a gas scene.
//!
//! Every key, its default and its range (the units of the problem, usually
//! dimensionless):
//!
//! ```toml
//! name = "sod-1d"               # optional label
//! dimension = 1                 # 1, 2 or 3 (as the initial condition allows)
//! end_time = 0.15               # > 0
//!
//! [particles]
//! spacing = 0.00078125          # > 0: the lattice spacing in the densest region; other
//!                               # regions take the spacing that gives equal masses
//! kernel = "cubic"              # any density kernel; the support is H = 2h for every kernel
//! hfact = 1.2                   # η in [0.8, 4]: h solves ρ(h) h^D = m η^D (Springel & Hernquist 2002)
//! tolerance = 1e-6              # in [1e-12, 1e-2]: relative tolerance of each h
//!
//! [domain]                      # the box the gas fills at the start
//! min = [-0.5]
//! max = [0.5]
//! periodic = [false]            # per axis (default: none); other axes are open, the
//!                               # shock tube's ends are walls of fixed particles
//!
//! [gas]
//! gamma = 1.4                   # > 1: p = (γ − 1) ρ u
//! cfl = 0.3                     # in [0.001, 1]: dt ≤ cfl h/v_sig, v_sig = max_j(max(c_i, c_j) − 2 min(0, v_ij·r̂_ij))
//! force = 0.25                  # in [0.001, 1]: dt ≤ force √(h/|a|); 0.03 with [gravity], where the
//!                               # cold gas's steps are set by it (Evrard's energy: 1.5e-3 at 0.25, 1.5e-4)
//! switch = "morris-monaghan-1997"   # the viscosity switch: "morris-monaghan-1997" | "cullen-dehnen-2010"
//!                               # | "none" (α = alpha_max)
//! alpha_min = 0.1               # in [0, alpha_max]
//! alpha_max = 1.0               # in [0, 10]; β = 2α
//! balsara = false               # the Balsara (1995) limiter, for shear flows
//! conductivity = 1.0            # α_u of Price (2008) in [0, 10]; 0 = off
//! conductivity_limiter = true   # with a switch, α_u × (1 − (α − α_min)/(α_max − α_min)) of the pair's
//!                               # larger viscosity α (SPHENIX's limiter, Borrow et al. 2022): no
//!                               # conduction in a shock, where it would spread the shell's density
//! entropy = false               # evolve A = P/ρ^γ instead of u (GADGET-2's choice): A holds
//!                               # exactly where the flow is adiabatic, the energy only approximately
//! formulation = "density-energy"    # the pressure force: "density-energy" (standard SPH, P = (γ−1)ρu)
//!                               # | "pressure-energy" (Hopkins 2013: P̄ = (γ−1)Σ m u W, no blip at
//!                               # a contact; for shear flows across densities; not with entropy)
//! time_bins = 12                # in [1, 31]: individual time steps in power-of-two bins, the
//!                               # shortest 2^-(time_bins-1) of the longest; 1 = one global step
//! limiter = 1                   # in [0, 31]: a particle's step is at most 2^limiter times its
//!                               # neighbours' (Saitoh & Makino 2009); a neighbour's short step wakes it
//!
//! [initial]                     # one of:
//! type = "shock-tube"           # left | right states meeting at `interface` (default: the middle), 1D
//! left = { density = 1.0, velocity = 0.0, pressure = 1.0 }
//! right = { density = 0.125, velocity = 0.0, pressure = 0.1 }
//! # type = "sedov"              # energy (1) at centre (the origin) in density (1), pressure (1e-6); 2D, 3D
//! # type = "noh"                # density (1) falling in at speed (1), p = pressure_ratio (1e-12) ρ; 2D, 3D
//! # type = "gresho"             # the Gresho–Chan vortex about the box's centre; 2D, periodic square
//! # type = "kelvin-helmholtz"   # McNally et al. (2012): outer_density (1), inner_density (2),
//!                               # outer_velocity (0.5), inner_velocity (−0.5), width (0.025),
//!                               # pressure (2.5), seed (0.01); 2D, the periodic unit box
//! # type = "evrard"             # Evrard (1988): a cold sphere of mass (1) and radius (1) with
//!                               # ρ ∝ 1/r and u = energy (0.05) G M/R, at rest; 3D, with [gravity]
//! # type = "polytrope"          # the n = 1 polytrope of mass (1) and radius (1) in equilibrium:
//!                               # ρ ∝ sin(πr/R)/(πr/R), P = Kρ², K = 2GR²/π; 3D, γ = 2, with [gravity];
//!                               # relaxed onto SPH's equilibrium by damped motion for relaxation
//!                               # (3, in [0, 20]) dynamical times before t = 0
//!                               # Both stretch a cubic lattice of the unit ball (`spacing`, in
//!                               # units of the radius) along its radii to the profile's mass.
//!
//! [gravity]                     # self-gravity (3D, open boxes); without this table, none
//! constant = 1.0                # G > 0 in the scene's units (default 1)
//! units = "code"                # "code" (G = constant) | "si" (G = 6.674 30e-11 m³ kg⁻¹ s⁻², CODATA 2018)
//! theta = 0.5                   # the tree's opening angle in [0, 1]; 0 = direct summation
//!
//! [output]
//! interval = 0.01               # between frames, ≥ end_time/10⁶; the last frame is at end_time
//! vtk = true                    # VTU frames and a .pvd series (ParaView)
//! png = "density"               # "density" | "pressure" | "speed" | "none"
//! csv = false                   # CSV frames (with internal_energy and smoothing_length)
//! ply = false                   # PLY point clouds, binary, with the same extra properties
//! hdf5 = false                  # HDF5 snapshots, SWIFT's layout, with the same fields (feature `hdf5`)
//! checkpoint_every = 2000       # steps between checkpoints (0: only at the end and on Ctrl-C)
//! ```
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

use super::{SceneError, num, positive, vector};
use crate::kernels::{Kernel, KernelKind};
pub use crate::physics::viscosity::ViscositySwitch;
use serde::{Deserialize, Serialize};

/// A gas scene. See the [module documentation](self) for every key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GasScene {
    /// A label for messages and outputs.
    pub name: Option<String>,
    /// 1, 2 or 3.
    pub dimension: usize,
    /// The time to reach.
    pub end_time: f64,
    /// Spacing, kernel, `η`.
    pub particles: GasParticlesConfig,
    /// The box the gas fills.
    pub domain: GasDomainConfig,
    /// The scheme.
    pub gas: GasConfig,
    /// The initial condition.
    pub initial: InitialGas,
    /// Self-gravity, if any.
    #[serde(default)]
    pub gravity: Option<GravityConfig>,
    /// What to write and when.
    #[serde(default)]
    pub output: GasOutputConfig,
}

/// The gravitational constant in SI units (CODATA 2018), m³ kg⁻¹ s⁻².
pub const G_SI: f64 = 6.674_30e-11;

/// The units `G` is given in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GravityUnits {
    /// The scene's own: `G = constant`.
    Code,
    /// SI: `G` = [`G_SI`].
    Si,
}

/// `[gravity]` of a gas scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityConfig {
    /// `G` in code units (`units = "code"` only).
    pub constant: Option<f64>,
    /// The units of `G`.
    #[serde(default = "code_units")]
    pub units: GravityUnits,
    /// The opening angle.
    #[serde(default = "default_theta")]
    pub theta: f64,
}

fn code_units() -> GravityUnits {
    GravityUnits::Code
}
fn default_theta() -> f64 {
    crate::gravity::DEFAULT_THETA
}

impl GravityConfig {
    /// `G`.
    pub fn constant(&self) -> f64 {
        match self.units {
            GravityUnits::Code => self.constant.unwrap_or(1.0),
            GravityUnits::Si => G_SI,
        }
    }
}

/// `[particles]` of a gas scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GasParticlesConfig {
    /// The lattice spacing in the densest region.
    pub spacing: f64,
    /// The kernel.
    #[serde(default = "cubic")]
    pub kernel: KernelKind,
    /// `η`.
    #[serde(default = "default_hfact")]
    pub hfact: f64,
    /// The relative tolerance of the smoothing lengths.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
}

fn cubic() -> KernelKind {
    KernelKind::Cubic
}
fn default_hfact() -> f64 {
    1.2
}
fn default_tolerance() -> f64 {
    1e-6
}

/// `[domain]` of a gas scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GasDomainConfig {
    /// Lower corner.
    pub min: Vec<f64>,
    /// Upper corner.
    pub max: Vec<f64>,
    /// Periodic axes.
    pub periodic: Option<Vec<bool>>,
}

impl GasDomainConfig {
    /// Whether axis `k` is periodic.
    pub fn is_periodic(&self, k: usize) -> bool {
        self.periodic.as_ref().is_some_and(|p| p.get(k).copied().unwrap_or(false))
    }
}

/// `[gas]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GasConfig {
    /// `γ`.
    #[serde(default = "default_gamma")]
    pub gamma: f64,
    /// The Courant factor.
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// The force condition's factor (`None`: [`GasConfig::force_factor`]'s default).
    #[serde(default)]
    pub force: Option<f64>,
    /// The viscosity switch.
    #[serde(default = "morris_monaghan")]
    pub switch: ViscositySwitch,
    /// `α_min`.
    #[serde(default = "default_alpha_min")]
    pub alpha_min: f64,
    /// `α_max`.
    #[serde(default = "one")]
    pub alpha_max: f64,
    /// The Balsara limiter.
    #[serde(default)]
    pub balsara: bool,
    /// Price's `α_u`.
    #[serde(default = "one")]
    pub conductivity: f64,
    /// The conductivity stood down where the viscosity switch finds a shock.
    #[serde(default = "yes")]
    pub conductivity_limiter: bool,
    /// Evolve the entropy function instead of the internal energy.
    #[serde(default)]
    pub entropy: bool,
    /// The pressure force's discretisation.
    #[serde(default)]
    pub formulation: crate::physics::pressure::GasFormulation,
    /// The power-of-two bins of individual time steps (1: a global step).
    #[serde(default = "default_time_bins")]
    pub time_bins: u32,
    /// The limiter's level difference between neighbours' bins.
    #[serde(default = "default_limiter")]
    pub limiter: u32,
}

fn default_gamma() -> f64 {
    1.4
}
fn default_cfl() -> f64 {
    0.3
}
fn morris_monaghan() -> ViscositySwitch {
    ViscositySwitch::MorrisMonaghan1997
}
fn default_time_bins() -> u32 {
    crate::integrate::time_bins::DEFAULT_TIME_BINS
}
fn default_limiter() -> u32 {
    crate::integrate::time_bins::DEFAULT_LIMITER
}
fn default_alpha_min() -> f64 {
    0.1
}
fn one() -> f64 {
    1.0
}

/// The force condition's factor without self-gravity, by default.
pub const DEFAULT_FORCE: f64 = 0.25;

/// The force condition's factor with self-gravity, by default: a cold
/// collapsing gas steps by this condition, not by its sound speed, and with
/// individual steps its bulk takes the longest steps; Evrard's collapse at
/// 8 217 particles holds its energy to 1.5e-4 with it, to 1.5e-3 with 0.25.
pub const DEFAULT_FORCE_WITH_GRAVITY: f64 = 0.03;

impl GasConfig {
    /// The force condition's factor: the scene's, or the default with or
    /// without self-gravity.
    pub fn force_factor(&self, gravity: bool) -> f64 {
        self.force.unwrap_or(if gravity { DEFAULT_FORCE_WITH_GRAVITY } else { DEFAULT_FORCE })
    }
}

/// A gas state `(ρ, v, p)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GasStateConfig {
    /// Density, > 0.
    pub density: f64,
    /// Velocity.
    #[serde(default)]
    pub velocity: f64,
    /// Pressure, > 0.
    pub pressure: f64,
}

/// `[initial]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum InitialGas {
    /// Two states meeting at a sharp interface.
    ShockTube {
        /// Below the interface.
        left: GasStateConfig,
        /// Above it.
        right: GasStateConfig,
        /// Where they meet (default: the middle).
        interface: Option<f64>,
    },
    /// A point explosion.
    Sedov {
        /// The energy.
        #[serde(default = "one")]
        energy: f64,
        /// Where (default: the origin).
        centre: Option<Vec<f64>>,
        /// The ambient density.
        #[serde(default = "one")]
        density: f64,
        /// The ambient pressure.
        #[serde(default = "default_sedov_pressure")]
        pressure: f64,
    },
    /// Noh's implosion.
    Noh {
        /// The density.
        #[serde(default = "one")]
        density: f64,
        /// The infall speed.
        #[serde(default = "one")]
        speed: f64,
        /// `p/ρ`.
        #[serde(default = "default_noh_pressure")]
        pressure_ratio: f64,
    },
    /// The Gresho–Chan vortex.
    Gresho {},
    /// Evrard's (1988) collapse of a cold gas sphere.
    Evrard {
        /// The mass `M`.
        #[serde(default = "one")]
        mass: f64,
        /// The radius `R`.
        #[serde(default = "one")]
        radius: f64,
        /// The specific internal energy in units of `G M/R`.
        #[serde(default = "default_evrard_energy")]
        energy: f64,
    },
    /// The `n = 1` polytrope in hydrostatic equilibrium.
    Polytrope {
        /// The mass `M`.
        #[serde(default = "one")]
        mass: f64,
        /// The radius `R`.
        #[serde(default = "one")]
        radius: f64,
        /// How long, in dynamical times, the star relaxes onto SPH's own
        /// equilibrium by damped motion before t = 0 (0: no motion; the star is
        /// only put on its adiabat at its SPH densities).
        #[serde(default = "default_relaxation")]
        relaxation: f64,
    },
    /// McNally et al.'s shear layer.
    KelvinHelmholtz {
        /// `ρ₁`.
        #[serde(default = "one")]
        outer_density: f64,
        /// `ρ₂`.
        #[serde(default = "two")]
        inner_density: f64,
        /// `U₁`.
        #[serde(default = "half")]
        outer_velocity: f64,
        /// `U₂`.
        #[serde(default = "minus_half")]
        inner_velocity: f64,
        /// `L`.
        #[serde(default = "default_width")]
        width: f64,
        /// `P`.
        #[serde(default = "default_kh_pressure")]
        pressure: f64,
        /// The seed's amplitude.
        #[serde(default = "default_seed")]
        seed: f64,
    },
}

fn default_relaxation() -> f64 {
    3.0
}
/// The longest relaxation of a polytrope, in dynamical times.
pub const MAX_RELAXATION: f64 = 20.0;
fn default_evrard_energy() -> f64 {
    0.05
}
fn default_sedov_pressure() -> f64 {
    1e-6
}
fn default_noh_pressure() -> f64 {
    1e-12
}
fn two() -> f64 {
    2.0
}
fn half() -> f64 {
    0.5
}
fn minus_half() -> f64 {
    -0.5
}
fn default_width() -> f64 {
    0.025
}
fn default_kh_pressure() -> f64 {
    2.5
}
fn default_seed() -> f64 {
    0.01
}

/// The parameters of a Kelvin–Helmholtz shear layer (`gas::problems::kelvin_helmholtz`
/// builds it and measures its growth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearLayer {
    /// The outer layers' density `ρ₁`.
    pub outer_density: f64,
    /// The inner layer's density `ρ₂`.
    pub inner_density: f64,
    /// The outer layers' velocity `U₁`.
    pub outer_velocity: f64,
    /// The inner layer's velocity `U₂`.
    pub inner_velocity: f64,
    /// The transition's half-width `L`.
    pub width: f64,
    /// The uniform pressure.
    pub pressure: f64,
    /// The seed's amplitude (of `v_y = A sin(4πx)`).
    pub seed: f64,
}

impl InitialGas {
    /// The shear layer of a `kelvin-helmholtz` initial condition.
    pub fn shear_layer(&self) -> Option<ShearLayer> {
        match *self {
            InitialGas::KelvinHelmholtz {
                outer_density,
                inner_density,
                outer_velocity,
                inner_velocity,
                width,
                pressure,
                seed,
            } => {
                Some(ShearLayer { outer_density, inner_density, outer_velocity, inner_velocity, width, pressure, seed })
            }
            _ => None,
        }
    }

    /// The `type` name.
    pub fn name(&self) -> &'static str {
        match self {
            InitialGas::ShockTube { .. } => "shock-tube",
            InitialGas::Sedov { .. } => "sedov",
            InitialGas::Noh { .. } => "noh",
            InitialGas::Gresho {} => "gresho",
            InitialGas::KelvinHelmholtz { .. } => "kelvin-helmholtz",
            InitialGas::Evrard { .. } => "evrard",
            InitialGas::Polytrope { .. } => "polytrope",
        }
    }
}

/// What PNG frames of a gas show.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GasColour {
    /// Density.
    Density,
    /// Pressure.
    Pressure,
    /// Speed.
    Speed,
    /// No PNG frames.
    None,
}

/// `[output]` of a gas scene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GasOutputConfig {
    /// Time between frames.
    #[serde(default = "default_interval")]
    pub interval: f64,
    /// VTU frames.
    #[serde(default = "yes")]
    pub vtk: bool,
    /// PNG frames.
    #[serde(default = "density")]
    pub png: GasColour,
    /// CSV frames.
    #[serde(default)]
    pub csv: bool,
    /// PLY frames (point clouds).
    #[serde(default)]
    pub ply: bool,
    /// HDF5 frames in SWIFT's layout (feature `hdf5`).
    #[serde(default)]
    pub hdf5: bool,
    /// Steps between checkpoints.
    #[serde(default = "default_checkpoint_every")]
    pub checkpoint_every: u64,
}

impl Default for GasOutputConfig {
    fn default() -> Self {
        Self {
            interval: 0.01,
            vtk: true,
            png: GasColour::Density,
            csv: false,
            ply: false,
            hdf5: false,
            checkpoint_every: 2000,
        }
    }
}

fn default_interval() -> f64 {
    0.01
}
fn yes() -> bool {
    true
}
fn density() -> GasColour {
    GasColour::Density
}
fn default_checkpoint_every() -> u64 {
    2000
}

/// Bytes a gas particle needs, its neighbour lists included (about 60
/// neighbours in 3D at `η = 1.2`), for the memory check.
pub const BYTES_PER_PARTICLE: u64 = 1024;

/// Whether a scene's text is a gas scene's: it has a `[gas]` table.
pub fn is_gas_scene(text: &str) -> bool {
    text.parse::<toml::Table>().is_ok_and(|t| t.get("gas").is_some_and(|g| g.is_table()))
}

impl GasScene {
    /// Parses and validates a gas scene; `source_name` names it in messages.
    pub fn parse(text: &str, source_name: &str) -> Result<Self, SceneError> {
        let scene: GasScene = super::deserialize(text, source_name)?;
        scene.validate().map_err(|(key, message)| SceneError::Invalid {
            source_name: source_name.to_string(),
            key,
            message,
        })?;
        Ok(scene)
    }

    /// A built-in gas scene or gas scene file with `overrides` applied (see
    /// [`load_text_with`](super::load_text_with)); the text returned holds them.
    pub fn load_with(name_or_path: &str, overrides: &[String]) -> Result<(Self, String), SceneError> {
        let (text, source) = super::load_text_with(name_or_path, overrides)?;
        Ok((Self::parse(&text, &source)?, text))
    }

    /// The scene's name: `name`, or the given fallback.
    pub fn name_or<'a>(&'a self, fallback: &'a str) -> &'a str {
        self.name.as_deref().unwrap_or(fallback)
    }

    /// The number of particles the lattice of the densest region would hold
    /// if it filled the box (an upper bound on every set-up's count).
    pub fn particle_bound(&self) -> f64 {
        if matches!(self.initial, InitialGas::Evrard { .. } | InitialGas::Polytrope { .. }) {
            // The lattice of the unit ball, in units of the radius.
            return (4.0 / 3.0 * std::f64::consts::PI / self.particles.spacing.powi(3)).ceil();
        }
        let d = self.dimension;
        (0..d).map(|k| ((self.domain.max[k] - self.domain.min[k]) / self.particles.spacing).round().max(1.0)).product()
    }

    /// Checks every range; returns the key path and message of the first failure.
    fn validate(&self) -> Result<(), (String, String)> {
        let fail = |key: &str, message: String| Err((key.to_string(), message));
        let d = self.dimension;
        if !(1..=3).contains(&d) {
            return fail("dimension", format!("must be 1, 2 or 3, got {d}"));
        }
        positive("end_time", self.end_time)?;
        let p = &self.particles;
        positive("particles.spacing", p.spacing)?;
        if !p.kernel.is_finite_at_origin() {
            return fail(
                "particles.kernel",
                format!("the {} kernel cannot estimate densities; choose one of the others", p.kernel),
            );
        }
        if !(0.8..=4.0).contains(&p.hfact) {
            return fail("particles.hfact", format!("η must be in [0.8, 4], got {}", num(p.hfact)));
        }
        if !(1e-12..=1e-2).contains(&p.tolerance) {
            return fail("particles.tolerance", format!("must be in [1e-12, 1e-2], got {}", num(p.tolerance)));
        }
        vector("domain.min", &self.domain.min, d)?;
        vector("domain.max", &self.domain.max, d)?;
        for k in 0..d {
            let length = self.domain.max[k] - self.domain.min[k];
            if length <= 0.0 {
                return fail(
                    "domain.max",
                    format!(
                        "must exceed domain.min on every axis; axis {k}: {} ≤ {}",
                        self.domain.max[k], self.domain.min[k]
                    ),
                );
            }
            if p.spacing > 0.25 * length {
                return fail(
                    "particles.spacing",
                    format!("{} is more than a quarter of the box ({length} on axis {k})", num(p.spacing)),
                );
            }
        }
        if let Some(periodic) = &self.domain.periodic
            && periodic.len() != d
        {
            return fail("domain.periodic", format!("needs {d} entries, got {}", periodic.len()));
        }
        let bound = self.particle_bound();
        if bound > 1e9 {
            return fail(
                "particles.spacing",
                format!("{} would place about {bound:.2e} particles; at most 1e9", num(p.spacing)),
            );
        }
        if let Err(e) = crate::limits::check_memory(
            format!("{bound:.3e} particles"),
            (bound as u64).saturating_mul(BYTES_PER_PARTICLE),
            "raise `particles.spacing`",
        ) {
            return fail("particles.spacing", e.to_string());
        }
        let g = &self.gas;
        if !(g.gamma > 1.0 && g.gamma <= 10.0) {
            return fail("gas.gamma", format!("must be in (1, 10], got {}", num(g.gamma)));
        }
        for (key, v) in [("gas.cfl", g.cfl), ("gas.force", g.force_factor(self.gravity.is_some()))] {
            if !(super::MIN_STEP_FACTOR..=1.0).contains(&v) {
                return fail(key, format!("must be in [{}, 1], got {}", super::MIN_STEP_FACTOR, num(v)));
            }
        }
        if !(0.0..=10.0).contains(&g.alpha_max) {
            return fail("gas.alpha_max", format!("must be in [0, 10], got {}", num(g.alpha_max)));
        }
        if !(g.alpha_min >= 0.0 && g.alpha_min <= g.alpha_max) {
            return fail(
                "gas.alpha_min",
                format!("must be in [0, alpha_max = {}], got {}", num(g.alpha_max), num(g.alpha_min)),
            );
        }
        if !(0.0..=10.0).contains(&g.conductivity) {
            return fail("gas.conductivity", format!("must be in [0, 10], got {}", num(g.conductivity)));
        }
        if g.entropy && g.formulation == crate::physics::pressure::GasFormulation::PressureEnergy {
            return fail(
                "gas.formulation",
                "\"pressure-energy\" evolves u: it cannot be combined with gas.entropy = true".to_string(),
            );
        }
        let most = crate::integrate::time_bins::MAX_TIME_BINS;
        if !(1..=most).contains(&g.time_bins) {
            return fail("gas.time_bins", format!("must be in [1, {most}], got {}", g.time_bins));
        }
        if g.limiter > most {
            return fail("gas.limiter", format!("must be in [0, {most}], got {}", g.limiter));
        }
        self.validate_initial()?;
        self.validate_gravity()?;
        positive("output.interval", self.output.interval)?;
        super::hdf5_available(self.output.hdf5)?;
        if self.output.interval < self.end_time / super::MAX_FRAMES {
            return fail(
                "output.interval",
                format!(
                    "{} would write more than 10⁶ frames before end_time = {}",
                    num(self.output.interval),
                    num(self.end_time)
                ),
            );
        }
        Ok(())
    }

    /// `[gravity]`'s ranges, and what self-gravity needs of the scene.
    fn validate_gravity(&self) -> Result<(), (String, String)> {
        let fail = |key: &str, message: String| Err((key.to_string(), message));
        let self_gravitating = matches!(self.initial, InitialGas::Evrard { .. } | InitialGas::Polytrope { .. });
        let Some(g) = &self.gravity else {
            if self_gravitating {
                return fail(
                    "gravity",
                    format!(
                        "the {} initial condition is held together by its own gravity: add a [gravity] table",
                        self.initial.name()
                    ),
                );
            }
            return Ok(());
        };
        if self.dimension != 3 {
            return fail("gravity", format!("self-gravity is 3D; the scene is {}D", self.dimension));
        }
        if (0..3).any(|k| self.domain.is_periodic(k)) {
            return fail(
                "domain.periodic",
                "self-gravity needs open boundaries (periodic gravity, Ewald sums, is not built): periodic = [false, false, false]".into(),
            );
        }
        match (g.units, g.constant) {
            (GravityUnits::Si, Some(c)) => {
                return fail(
                    "gravity.constant",
                    format!("{} given with units = \"si\", which fixes G = {G_SI:e}; give one of them", num(c)),
                );
            }
            (GravityUnits::Code, Some(c)) if !(c > 0.0 && c.is_finite()) => {
                return fail("gravity.constant", format!("G must be > 0 and finite, got {}", num(c)));
            }
            (GravityUnits::Code, Some(c)) => bounded("gravity.constant", c)?,
            _ => {}
        }
        if !(0.0..=1.0).contains(&g.theta) {
            return fail("gravity.theta", format!("must be in [0, 1], got {}", num(g.theta)));
        }
        Ok(())
    }

    /// The initial condition's own ranges and what it needs of the box.
    fn validate_initial(&self) -> Result<(), (String, String)> {
        let fail = |key: &str, message: String| Err((key.to_string(), message));
        let d = self.dimension;
        let dom = &self.domain;
        let all_periodic = (0..d).all(|k| dom.is_periodic(k));
        let name = self.initial.name();
        match &self.initial {
            InitialGas::ShockTube { left, right, interface } => self.validate_tube(left, right, *interface)?,
            InitialGas::Sedov { energy, centre, density, pressure } => {
                if d == 1 {
                    return fail("initial.type", "the sedov blast is set up in 2D or 3D".into());
                }
                positive("initial.energy", *energy)?;
                positive("initial.density", *density)?;
                positive("initial.pressure", *pressure)?;
                for (key, v) in
                    [("initial.energy", *energy), ("initial.density", *density), ("initial.pressure", *pressure)]
                {
                    bounded(key, v)?;
                }
                if let Some(c) = centre {
                    vector("initial.centre", c, d)?;
                    if (0..d).any(|k| c[k] < dom.min[k] || c[k] > dom.max[k]) {
                        return fail("initial.centre", format!("{c:?} is outside the box"));
                    }
                } else if (0..d).any(|k| dom.min[k] >= 0.0 || dom.max[k] <= 0.0) {
                    return fail("initial.centre", "the box does not hold the origin: give a centre inside it".into());
                }
            }
            InitialGas::Noh { density, speed, pressure_ratio } => {
                if d == 1 {
                    return fail("initial.type", "the noh implosion is set up in 2D or 3D".into());
                }
                positive("initial.density", *density)?;
                positive("initial.speed", *speed)?;
                positive("initial.pressure_ratio", *pressure_ratio)?;
                for (key, v) in [
                    ("initial.density", *density),
                    ("initial.speed", *speed),
                    ("initial.pressure_ratio", *pressure_ratio),
                ] {
                    bounded(key, v)?;
                }
                if all_periodic {
                    return fail("domain.periodic", "the noh implosion needs open boundaries".into());
                }
            }
            InitialGas::Gresho {} => {
                let square = d == 2 && (dom.max[0] - dom.min[0] - (dom.max[1] - dom.min[1])).abs() < 1e-12;
                if !(square && all_periodic && (dom.max[0] - dom.min[0] - 1.0).abs() < 1e-12) {
                    return fail(
                        "initial.type",
                        format!("the {name} vortex needs a 2D periodic unit square (side 1, periodic = [true, true])"),
                    );
                }
            }
            InitialGas::KelvinHelmholtz { .. } => self.validate_shear_layer()?,
            InitialGas::Evrard { mass, radius, energy } => {
                self.validate_sphere(*mass, *radius)?;
                positive("initial.energy", *energy)?;
                bounded("initial.energy", *energy)?;
            }
            InitialGas::Polytrope { mass, radius, relaxation } => {
                self.validate_sphere(*mass, *radius)?;
                if !(relaxation.is_finite() && (0.0..=MAX_RELAXATION).contains(relaxation)) {
                    return fail(
                        "initial.relaxation",
                        format!("must be in [0, {MAX_RELAXATION}] dynamical times, got {}", num(*relaxation)),
                    );
                }
                if self.gas.gamma != 2.0 {
                    return fail(
                        "gas.gamma",
                        format!("the n = 1 polytrope has P = Kρ², so γ = 2; got {}", num(self.gas.gamma)),
                    );
                }
            }
        }
        Ok(())
    }

    /// A shock tube: 1D between walls, two positive states, the interface inside.
    fn validate_tube(
        &self,
        left: &GasStateConfig,
        right: &GasStateConfig,
        interface: Option<f64>,
    ) -> Result<(), (String, String)> {
        let fail = |key: &str, message: String| Err((key.to_string(), message));
        let (d, dom) = (self.dimension, &self.domain);
        if d != 1 {
            return fail("initial.type", format!("a shock tube is 1D; the scene is {d}D"));
        }
        if dom.is_periodic(0) {
            return fail("domain.periodic", "a shock tube has walls at its ends: periodic = [false]".into());
        }
        for (side, s) in [("left", left), ("right", right)] {
            positive(&format!("initial.{side}.density"), s.density)?;
            positive(&format!("initial.{side}.pressure"), s.pressure)?;
            super::finite(&format!("initial.{side}.velocity"), s.velocity)?;
            for (what, v) in [("density", s.density), ("pressure", s.pressure), ("velocity", s.velocity)] {
                bounded(&format!("initial.{side}.{what}"), v)?;
            }
        }
        if let Some(x) = interface
            && !(x > dom.min[0] && x < dom.max[0])
        {
            return fail(
                "initial.interface",
                format!("{} is not inside the tube ({}, {})", num(x), dom.min[0], dom.max[0]),
            );
        }
        Ok(())
    }

    /// McNally et al.'s shear layer: the 2D periodic unit box, positive densities and pressure.
    fn validate_shear_layer(&self) -> Result<(), (String, String)> {
        let fail = |key: &str, message: String| Err((key.to_string(), message));
        let (d, dom) = (self.dimension, &self.domain);
        let all_periodic = (0..d).all(|k| dom.is_periodic(k));
        let unit = d == 2 && (0..2).all(|k| dom.min[k] == 0.0 && dom.max[k] == 1.0);
        if !(unit && all_periodic) {
            return fail(
                "initial.type",
                "the kelvin-helmholtz layer needs the 2D periodic unit box: min = [0, 0], max = [1, 1], periodic = [true, true]".into(),
            );
        }
        let layer = self.initial.shear_layer().ok_or(("initial".to_string(), "a shear layer".to_string()))?;
        positive("initial.outer_density", layer.outer_density)?;
        positive("initial.inner_density", layer.inner_density)?;
        positive("initial.pressure", layer.pressure)?;
        super::finite("initial.outer_velocity", layer.outer_velocity)?;
        super::finite("initial.inner_velocity", layer.inner_velocity)?;
        super::finite("initial.seed", layer.seed)?;
        for (key, v) in [
            ("initial.outer_density", layer.outer_density),
            ("initial.inner_density", layer.inner_density),
            ("initial.pressure", layer.pressure),
            ("initial.outer_velocity", layer.outer_velocity),
            ("initial.inner_velocity", layer.inner_velocity),
        ] {
            bounded(key, v)?;
        }
        let width = layer.width;
        if !(width > 0.0 && width <= 0.1) {
            return fail("initial.width", format!("must be in (0, 0.1], got {}", num(width)));
        }
        Ok(())
    }

    /// What a gas sphere about the origin needs: 3D, a positive mass and
    /// radius, a box that holds it, and at least a few hundred particles.
    fn validate_sphere(&self, mass: f64, radius: f64) -> Result<(), (String, String)> {
        let fail = |key: &str, message: String| Err((key.to_string(), message));
        let name = self.initial.name();
        if self.dimension != 3 {
            return fail("initial.type", format!("the {name} sphere is 3D; the scene is {}D", self.dimension));
        }
        positive("initial.mass", mass)?;
        positive("initial.radius", radius)?;
        bounded("initial.mass", mass)?;
        bounded("initial.radius", radius)?;
        if (0..3).any(|k| self.domain.min[k] > -radius || self.domain.max[k] < radius) {
            return fail("domain", format!("the box must hold the sphere of radius {} about the origin", num(radius)));
        }
        let spacing = self.particles.spacing;
        if spacing > 0.2 {
            return fail(
                "particles.spacing",
                format!("{} (in units of the radius) would give fewer than 500 particles; at most 0.2", num(spacing)),
            );
        }
        Ok(())
    }
}

/// The largest magnitude of an initial value: beyond it the energies and
/// forces overflow (as the liquids' speeds, at most 1e150).
const MAX_INITIAL: f64 = 1e150;

/// Refuses a value whose magnitude is beyond [`MAX_INITIAL`].
fn bounded(key: &str, v: f64) -> Result<(), (String, String)> {
    if v.abs() > MAX_INITIAL {
        return Err((key.to_string(), format!("{} is too large: at most {MAX_INITIAL:e} in magnitude", num(v))));
    }
    Ok(())
}
