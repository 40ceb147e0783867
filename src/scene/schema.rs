//! The scene schema as serde types. Every table refuses unknown keys; the
//! ranges are checked by [`Scene::parse`](super::Scene::parse).
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

use crate::kernels::KernelKind;
use crate::physics::pressure::Pressure;
use serde::{Deserialize, Serialize};

/// A whole scene. See the [module documentation](super) for every key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// A label for messages and outputs.
    pub name: Option<String>,
    /// 1, 2 or 3.
    pub dimension: usize,
    /// Simulated time to reach (s).
    pub end_time: f64,
    /// Particle spacing, kernel and rest density.
    pub particles: ParticlesConfig,
    /// The region particles may occupy.
    pub domain: DomainConfig,
    /// Body acceleration (m/s²).
    pub gravity: Option<Vec<f64>>,
    /// Blocks of fluid.
    #[serde(default)]
    pub fluid: Vec<FluidBlock>,
    /// Solid boxes of wall particles.
    #[serde(default)]
    pub wall: Vec<WallBox>,
    /// Walls around a box.
    #[serde(default)]
    pub container: Vec<Container>,
    /// Damping zones (sponge layers).
    #[serde(default)]
    pub damping: Vec<DampingConfig>,
    /// Velocity inlets: buffers of particles that feed the fluid.
    #[serde(default)]
    pub inlet: Vec<InletConfig>,
    /// Outflow and deletion zones.
    #[serde(default)]
    pub outlet: Vec<OutletConfig>,
    /// Probes: points and elevation gauges.
    #[serde(default)]
    pub probe: Vec<ProbeConfig>,
    /// Wall conditions.
    #[serde(default)]
    pub boundary: BoundaryConfig,
    /// The equation of state.
    #[serde(default)]
    pub equation_of_state: EquationOfStateConfig,
    /// How density is found.
    #[serde(default)]
    pub density: DensityConfig,
    /// The pressure force.
    #[serde(default)]
    pub pressure: PressureConfig,
    /// The viscous force.
    #[serde(default)]
    pub viscosity: ViscosityConfig,
    /// XSPH velocity smoothing.
    #[serde(default)]
    pub xsph: XsphConfig,
    /// Particle shifting.
    #[serde(default)]
    pub shifting: ShiftingConfig,
    /// Remeshing.
    #[serde(default)]
    pub remeshing: RemeshingConfig,
    /// Time integration.
    #[serde(default)]
    pub integrator: IntegratorConfig,
    /// What to write and when.
    #[serde(default)]
    pub output: OutputConfig,
    /// Scene-specific measurements.
    #[serde(default)]
    pub analysis: AnalysisConfig,
    /// The pressure solver.
    #[serde(default)]
    pub solver: SolverConfig,
    /// Notes on keys the scene sets that its solver does not use (not part of
    /// the file: filled by [`Scene::parse`](super::Scene::parse)).
    #[serde(skip)]
    pub warnings: Vec<String>,
}

/// `[particles]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticlesConfig {
    /// Lattice spacing `dx` (m).
    pub spacing: f64,
    /// `H / dx`.
    #[serde(default = "default_support_ratio")]
    pub support_ratio: f64,
    /// The smoothing kernel.
    #[serde(default = "default_kernel")]
    pub kernel: KernelKind,
    /// Rest density `ρ₀` (kg/m³).
    #[serde(default = "default_rest_density")]
    pub rest_density: f64,
}

fn default_support_ratio() -> f64 {
    2.0
}
fn default_kernel() -> KernelKind {
    KernelKind::WendlandC2
}
fn default_rest_density() -> f64 {
    1000.0
}

/// `[domain]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainConfig {
    /// Lower corner (m).
    pub min: Vec<f64>,
    /// Upper corner (m).
    pub max: Vec<f64>,
    /// Periodic axes.
    pub periodic: Option<Vec<bool>>,
}

/// `[[fluid]]`: a box (`min`, `max`), the inside of a closed mesh (`mesh`),
/// or the part of a mesh's inside within a box; optionally cut by a plane.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidBlock {
    /// Lower corner (m); empty if not given.
    #[serde(default)]
    pub min: Vec<f64>,
    /// Upper corner (m); empty if not given.
    #[serde(default)]
    pub max: Vec<f64>,
    /// A closed surface whose inside the fluid fills.
    pub mesh: Option<MeshConfig>,
    /// Only the fluid below this plane (on the side its normal points away from).
    pub below: Option<PlaneConfig>,
    /// Start at the hydrostatic pressure below the block's top.
    #[serde(default)]
    pub hydrostatic: bool,
    /// The initial velocity.
    pub velocity: Option<InitialVelocity>,
}

impl FluidBlock {
    /// Whether the block is given by its corners.
    pub fn has_box(&self) -> bool {
        !self.min.is_empty() || !self.max.is_empty()
    }
}

/// A closed boundary: a triangle mesh file (3D) or a polygon's corners (2D),
/// placed by `scale`, then `rotate`, then `translate`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshConfig {
    /// An `.obj` or `.stl` file, relative to the scene file (3D).
    pub file: Option<String>,
    /// The corners of a closed polygon, in order (2D).
    pub points: Option<Vec<Vec<f64>>>,
    /// A factor, the same on every axis or one per axis.
    pub scale: Option<Scale>,
    /// A rotation about an axis through the origin.
    pub rotate: Option<RotateConfig>,
    /// A translation (m).
    pub translate: Option<Vec<f64>>,
}

/// A scale factor: one number, or one per axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Scale {
    /// The same on every axis.
    Uniform(f64),
    /// One per axis.
    PerAxis(Vec<f64>),
}

/// `rotate = { axis = [x, y, z], degrees = θ }` (2D: about z, no axis).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotateConfig {
    /// The axis (3D).
    pub axis: Option<Vec<f64>>,
    /// The angle, counter-clockwise about the axis (degrees).
    pub degrees: f64,
}

/// A plane through `point` with normal `normal`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneConfig {
    /// A point of the plane (m).
    pub point: Vec<f64>,
    /// The normal (any length > 0).
    pub normal: Vec<f64>,
}

/// Which side of a wall's mesh is solid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolidSide {
    /// The mesh encloses the solid (an obstacle): the fluid is outside.
    #[default]
    Inside,
    /// The mesh encloses the fluid (a tank): the solid is outside.
    Outside,
}

/// A wall's prescribed motion (`[wall.motion]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MotionConfig {
    /// `d(t) = u t`.
    Translation {
        /// The velocity `u` (m/s).
        velocity: Vec<f64>,
    },
    /// `d(t) = ½ S sin(2πt/T) ê`.
    Piston {
        /// The direction `ê` (any length > 0).
        direction: Vec<f64>,
        /// The full excursion `S` (m).
        stroke: f64,
        /// The period `T` (s).
        period: f64,
    },
    /// `θ(t) = θ₀ sin(2πt/T)` about a hinge.
    Flap {
        /// A point of the hinge (m).
        hinge: Vec<f64>,
        /// The hinge's axis (3D; z in 2D).
        axis: Option<Vec<f64>>,
        /// `θ₀` (degrees).
        amplitude: f64,
        /// The period `T` (s).
        period: f64,
    },
    /// `θ(t) = ω t` about an axis.
    Rotation {
        /// A point of the axis (m).
        centre: Vec<f64>,
        /// The axis (3D; z in 2D).
        axis: Option<Vec<f64>>,
        /// `ω` (rad/s).
        omega: f64,
    },
    /// A table of displacements and angles.
    Series {
        /// A CSV file `t, x, y[, z], angle` (degrees), relative to the scene file.
        file: String,
        /// The point the angles turn about at `t = 0` (m; default the origin).
        pivot: Option<Vec<f64>>,
        /// The rotation axis (3D; z in 2D).
        axis: Option<Vec<f64>>,
    },
}

/// `[fluid.velocity]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum InitialVelocity {
    /// The same velocity everywhere (m/s).
    Uniform {
        /// The velocity (m/s).
        value: Vec<f64>,
    },
    /// `u = U sin(2πx/L) cos(2πy/L)`, `v = −U cos(2πx/L) sin(2πy/L)` over the block.
    TaylorGreen {
        /// `U` (m/s).
        amplitude: f64,
    },
}

/// `[[wall]]`: a solid box (`min`, `max`) or the solid side of a closed
/// mesh, filled with wall particles; still, or moved by a prescribed motion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallBox {
    /// A label for outputs (default `wall[i]`).
    pub name: Option<String>,
    /// Lower corner (m); empty if not given.
    #[serde(default)]
    pub min: Vec<f64>,
    /// Upper corner (m); empty if not given.
    #[serde(default)]
    pub max: Vec<f64>,
    /// A closed surface, the wall's boundary.
    pub mesh: Option<MeshConfig>,
    /// Which side of the mesh is solid.
    #[serde(default)]
    pub solid: SolidSide,
    /// A prescribed motion (default: still).
    pub motion: Option<MotionConfig>,
    /// A floating body, moved by the fluid and gravity (not with `motion`).
    pub floating: Option<FloatingConfig>,
}

/// `floating = { density | mass, fixed }`: a rigid body in the fluid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloatingConfig {
    /// Its uniform density (kg/m³); or give `mass`.
    pub density: Option<f64>,
    /// Its mass (kg; per metre of depth in 2D); or give `density`.
    pub mass: Option<f64>,
    /// Degrees of freedom held at rest: `x`, `y`, `z` (translations) and
    /// `rx`, `ry`, `rz` (rotations about the world axes; only `rz` in 2D).
    #[serde(default)]
    pub fixed: Vec<String>,
}

/// `[[damping]]`: a sponge layer from `start` to full strength at `end`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingConfig {
    /// Where the zone begins (m).
    pub start: Vec<f64>,
    /// Where it reaches full strength (m); the zone lies beyond `start` towards it.
    pub end: Vec<f64>,
    /// The damping rate at full strength (1/s).
    #[serde(default = "default_damping_rate")]
    pub rate: f64,
}

fn default_damping_rate() -> f64 {
    10.0
}

/// `[[inlet]]`: a velocity inlet, a box of buffer particles on the fluid's
/// lattice moving at `velocity` through the box's downstream face, where each
/// becomes fluid and a new one enters at the upstream face.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InletConfig {
    /// The buffer's lower corner (m).
    pub min: Vec<f64>,
    /// Its upper corner (m).
    pub max: Vec<f64>,
    /// The inflow velocity (m/s), along one axis.
    pub velocity: Vec<f64>,
    /// The time over which the inflow rises from rest to `velocity`, as
    /// `(1 − cos πt/ramp)/2` (s; default 0, at once).
    #[serde(default)]
    pub ramp: f64,
}

/// `[[outlet]]`: where fluid leaves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutletConfig {
    /// The zone's lower corner (m).
    pub min: Vec<f64>,
    /// Its upper corner (m).
    pub max: Vec<f64>,
    /// What the zone does.
    #[serde(rename = "type", default)]
    pub kind: OutletKind,
    /// The pressure held in an outflow zone (Pa); default: the equation of
    /// state's pressure at the rest density.
    pub pressure: Option<f64>,
}

/// What an outlet zone does to the fluid in it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OutletKind {
    /// A buffer: the fluid in it takes the zone's pressure and the mean
    /// velocity of the fluid around it, and is removed where it leaves the zone.
    #[default]
    Outflow,
    /// The fluid in it is removed at once.
    Deletion,
}

/// `[[probe]]`: a point or an elevation gauge.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeConfig {
    /// Its name, the prefix of its columns in `probes.csv`.
    pub name: String,
    /// What it measures.
    #[serde(rename = "type")]
    pub kind: ProbeKind,
    /// Where (m): the point, or a point of the gauge's vertical line.
    pub at: Vec<f64>,
}

/// What a probe measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProbeKind {
    /// Pressure and velocity at a point (`NAME_p`, `NAME_vx`, …).
    Point,
    /// The free-surface elevation on a vertical line (`NAME_elevation`).
    Elevation,
}

/// `[[container]]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Container {
    /// Inner lower corner (m).
    pub inner_min: Vec<f64>,
    /// Inner upper corner (m).
    pub inner_max: Vec<f64>,
    /// Wall thickness (m); default ⌈H/dx⌉ layers.
    pub thickness: Option<f64>,
    /// No wall above (along the last axis).
    #[serde(default = "yes")]
    pub open_top: bool,
}

fn yes() -> bool {
    true
}

/// `[boundary]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundaryConfig {
    /// No-slip walls (else free slip); `None` takes the viscosity model's
    /// default ([`Viscosity::default_no_slip`](crate::physics::viscosity::Viscosity::default_no_slip)).
    pub no_slip: Option<bool>,
}

/// `[equation_of_state]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum EquationOfStateConfig {
    /// `p = k (ρ − ρ₀)`.
    Linear {
        /// `k` (Pa·m³/kg).
        stiffness: f64,
        /// `p_b` (Pa).
        #[serde(default)]
        background_pressure: f64,
    },
    /// `p = B((ρ/ρ₀)^γ − 1)`.
    Tait {
        /// `c₀` (m/s).
        sound_speed: Option<f64>,
        /// Expected largest speed (m/s), for `c₀ = 10 v_max`.
        max_speed: Option<f64>,
        /// `γ`.
        #[serde(default = "seven")]
        gamma: f64,
        /// `p_b` (Pa).
        #[serde(default)]
        background_pressure: f64,
    },
    /// `p = (γ − 1) ρ u`.
    IdealGas {
        /// `γ`.
        #[serde(default = "one_point_four")]
        gamma: f64,
        /// `u` (J/kg).
        internal_energy: f64,
    },
}

fn seven() -> f64 {
    7.0
}
fn one_point_four() -> f64 {
    1.4
}

impl Default for EquationOfStateConfig {
    fn default() -> Self {
        Self::Tait { sound_speed: None, max_speed: None, gamma: 7.0, background_pressure: 0.0 }
    }
}

pub use crate::physics::density::DensityMethod;

/// `[density]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DensityConfig {
    /// The method.
    #[serde(default = "continuity")]
    pub method: DensityMethod,
    /// `δ` of δ-SPH.
    #[serde(default)]
    pub diffusion: f64,
}

fn continuity() -> DensityMethod {
    DensityMethod::Continuity
}

impl Default for DensityConfig {
    fn default() -> Self {
        Self { method: DensityMethod::Continuity, diffusion: 0.0 }
    }
}

/// `[pressure]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressureConfig {
    /// The formulation.
    #[serde(rename = "type", default = "monaghan")]
    pub kind: Pressure,
}

fn monaghan() -> Pressure {
    Pressure::Monaghan1992
}

impl Default for PressureConfig {
    fn default() -> Self {
        Self { kind: Pressure::Monaghan1992 }
    }
}

/// `[viscosity]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ViscosityConfig {
    /// No viscosity.
    None,
    /// Monaghan (1992) artificial viscosity.
    Artificial {
        /// `α`.
        #[serde(default = "default_alpha")]
        alpha: f64,
        /// `β`.
        #[serde(default)]
        beta: f64,
    },
    /// Morris et al. (1997), dynamic viscosity (Pa·s).
    #[serde(rename = "morris-1997")]
    Morris1997 {
        /// `μ` (Pa·s).
        dynamic_viscosity: f64,
    },
    /// Müller et al. (2003), dynamic viscosity (Pa·s).
    #[serde(rename = "muller-2003")]
    Muller2003 {
        /// `μ` (Pa·s).
        dynamic_viscosity: f64,
    },
}

fn default_alpha() -> f64 {
    0.02
}

impl Default for ViscosityConfig {
    fn default() -> Self {
        Self::Artificial { alpha: 0.02, beta: 0.0 }
    }
}

/// `[xsph]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct XsphConfig {
    /// `ε`.
    #[serde(default)]
    pub epsilon: f64,
}

/// `[shifting]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShiftingConfig {
    /// `A` of Lind et al. (2012).
    #[serde(default)]
    pub factor: f64,
}

/// `[remeshing]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RemeshingConfig {
    /// Steps between remeshings (0: never).
    #[serde(default)]
    pub every: u64,
}

pub use crate::integrate::IntegratorKind;

/// `[integrator]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorConfig {
    /// The scheme.
    #[serde(rename = "type", default = "leapfrog")]
    pub kind: IntegratorKind,
    /// CFL factor.
    #[serde(default = "quarter")]
    pub cfl: f64,
    /// Force factor.
    #[serde(default = "quarter")]
    pub force: f64,
    /// Viscous factor.
    #[serde(default = "eighth")]
    pub viscous: f64,
    /// Upper bound of the step (s).
    pub max_dt: Option<f64>,
}

fn leapfrog() -> IntegratorKind {
    IntegratorKind::Leapfrog
}
fn quarter() -> f64 {
    0.25
}
fn eighth() -> f64 {
    0.125
}

impl Default for IntegratorConfig {
    fn default() -> Self {
        Self { kind: IntegratorKind::Leapfrog, cfl: 0.25, force: 0.25, viscous: 0.125, max_dt: None }
    }
}

/// What PNG frames show.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrameColour {
    /// Colour by speed.
    Speed,
    /// Colour by pressure.
    Pressure,
    /// No PNG frames.
    None,
}

/// `[output]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Simulated time between frames (s).
    #[serde(default = "default_interval")]
    pub interval: f64,
    /// VTK files and a .pvd series.
    #[serde(default = "yes")]
    pub vtk: bool,
    /// PNG frames.
    #[serde(default = "speed")]
    pub png: FrameColour,
    /// CSV snapshots.
    #[serde(default)]
    pub csv: bool,
    /// Text snapshots.
    #[serde(default)]
    pub text: bool,
    /// PLY point clouds (Blender, Houdini, MeshLab).
    #[serde(default)]
    pub ply: bool,
    /// HDF5 snapshots in SWIFT's layout (feature `hdf5`).
    #[serde(default)]
    pub hdf5: bool,
    /// Steps between checkpoints (0: only at the end and on Ctrl-C).
    #[serde(default = "default_checkpoint_every")]
    pub checkpoint_every: u64,
    /// Simulated time between probe samples (s; default `interval`).
    pub probe_interval: Option<f64>,
    /// Stop when max |ρ/ρ₀ − 1| exceeds this.
    #[serde(default = "default_max_density_error")]
    pub max_density_error: f64,
    /// Steps between z-order reorderings (0: never).
    #[serde(default = "default_reorder_every")]
    pub reorder_every: u64,
}

fn default_interval() -> f64 {
    0.01
}
fn speed() -> FrameColour {
    FrameColour::Speed
}
fn default_checkpoint_every() -> u64 {
    2000
}
fn default_max_density_error() -> f64 {
    0.2
}
fn default_reorder_every() -> u64 {
    20
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self {
            interval: default_interval(),
            vtk: true,
            png: FrameColour::Speed,
            csv: false,
            text: false,
            ply: false,
            hdf5: false,
            checkpoint_every: default_checkpoint_every(),
            probe_interval: None,
            max_density_error: default_max_density_error(),
            reorder_every: default_reorder_every(),
        }
    }
}

/// `[analysis]`: measurements against theory or experiment, printed in the
/// run's summary.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisConfig {
    /// Track a dam-break surge front for a column of this width (m).
    pub dam_break_column_width: Option<f64>,
    /// Compare the final pressure with `ρ₀ g d` in depth bins.
    #[serde(default)]
    pub hydrostatic: bool,
    /// Compare the kinetic energy with the Taylor–Green decay.
    #[serde(default)]
    pub taylor_green: bool,
    /// Fit the viscosity of the final Poiseuille profile.
    #[serde(default)]
    pub poiseuille: bool,
    /// Compare the final profile across the first inlet's channel, in the
    /// slab within a support radius of this coordinate along its flow (m), with plane Poiseuille flow of the inlet's
    /// speed, and report the fluid mass's spread over the last second.
    pub channel_section: Option<f64>,
    /// Compare the waves at the first elevation probe over the run's second
    /// half with the piston wave maker of theory (the first piston wall).
    #[serde(default)]
    pub wave_maker: bool,
}

pub use crate::physics::pressure::SolverMethod;

/// `[solver]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverConfig {
    /// The method.
    #[serde(default = "wcsph")]
    pub method: SolverMethod,
    /// The mean compression the density solve leaves (percent).
    #[serde(default = "default_density_tolerance")]
    pub max_density_error: f64,
    /// The mean density change per step the divergence solve leaves (percent).
    #[serde(default = "default_divergence_tolerance")]
    pub max_divergence_error: f64,
    /// Iterations the density solve takes at least.
    #[serde(default = "two")]
    pub min_iterations: u32,
    /// Iterations each solve takes at most.
    #[serde(default = "hundred")]
    pub max_iterations: u32,
    /// `dt ≤ cfl · dx / v_max`.
    #[serde(default = "default_solver_cfl")]
    pub cfl: f64,
    /// `dt ≤ force · √(dx / |g|)`, `g` the body acceleration.
    #[serde(default = "default_solver_force")]
    pub force: f64,
    /// Upper bound of the step (s).
    pub max_dt: Option<f64>,
}

fn wcsph() -> SolverMethod {
    SolverMethod::Wcsph
}
fn default_density_tolerance() -> f64 {
    0.05
}
fn default_divergence_tolerance() -> f64 {
    0.1
}
fn two() -> u32 {
    2
}
fn hundred() -> u32 {
    100
}
fn default_solver_cfl() -> f64 {
    0.4
}
fn default_solver_force() -> f64 {
    0.03
}

impl Default for SolverConfig {
    fn default() -> Self {
        Self {
            method: SolverMethod::Wcsph,
            max_density_error: default_density_tolerance(),
            max_divergence_error: default_divergence_tolerance(),
            min_iterations: 2,
            max_iterations: 100,
            cfl: default_solver_cfl(),
            force: default_solver_force(),
            max_dt: None,
        }
    }
}
