//! Scenes: the TOML description of a simulation, its validation, and the
//! built-in scenes.
//!
//! Every key, its unit and its valid range (SI units throughout):
//!
//! ```toml
//! name = "dam-break-2d"        # optional label
//! dimension = 2                # 1, 2 or 3
//! end_time = 0.35              # s, > 0
//!
//! [particles]
//! spacing = 0.004              # m, > 0: the lattice spacing dx of fluid and walls
//! support_ratio = 2.0          # H/dx in [√dimension, 16] (H the kernel's support radius)
//! kernel = "wendland-c2"       # any density kernel (not "viscosity")
//! rest_density = 1000.0        # kg/m³, > 0
//!
//! [domain]                     # the region particles may occupy
//! min = [-0.1, -0.1]           # m
//! max = [0.7, 0.6]             # m, > min
//! periodic = [false, false]    # per axis (default: none); H must stay < L/2
//!
//! gravity = [0.0, -9.81]       # m/s², a body acceleration (default 0)
//!
//! [[fluid]]                    # blocks of fluid on the lattice, any number ≥ 1
//! min = [0.0, 0.0]             # m
//! max = [0.146, 0.292]         # m
//! mesh = { points = [[0.0, 0.0], [0.1, 0.0], [0.0, 0.1]] }   # or the inside of a closed mesh (see below),
//!                              # on the domain's lattice (min + dx/2), cut by min/max when given too
//! below = { point = [0.0, 0.2], normal = [0.0, 1.0] }        # optional: only the fluid below this plane
//! hydrostatic = true           # start at hydrostatic pressure below the block top (needs gravity)
//! [fluid.velocity]             # optional initial velocity
//! type = "uniform"             # "uniform" (value, m/s) or "taylor-green" (amplitude, m/s; 2D)
//! value = [0.0, 0.0]
//!
//! [[wall]]                     # solid boxes, or the solid side of closed meshes, filled with wall particles
//! name = "piston"              # optional label (letters, digits, - and _)
//! min = [-0.012, -0.012]       # a box ...
//! max = [0.596, 0.0]
//! mesh = { file = "meshes/cylinder-tank.obj", scale = 1.0, rotate = { axis = [0.0, 0.0, 1.0], degrees = 0.0 }, translate = [0.0, 0.0, 0.0] }
//!                              # ... or a closed mesh: `file` an .obj or .stl (3D, relative to the scene file;
//!                              # the names of scenes/meshes/ are built in), `points` a polygon (2D); scale (one
//!                              # factor or one per axis), then rotate (degrees; no axis in 2D), then translate.
//!                              # Walls are ⌈H/dx⌉ spacings deep, with normals and depths from the surface;
//!                              # fluid in the solid, or within dx/2 of the surface and closer than dx to a wall
//!                              # particle, is left out (and counted); meshes use the first fluid box's lattice
//! solid = "inside"             # "inside" (an obstacle) | "outside" (a tank's cavity)
//! [wall.motion]                # optional prescribed motion (2D, 3D), its velocity in the wall conditions
//! type = "piston"              # "translation" (velocity) | "piston" (direction, stroke m, period s)
//!                              # | "flap" (hinge, axis, amplitude in degrees, period) | "rotation" (centre, axis,
//!                              # omega rad/s) | "series" (file: CSV `t, x, y[, z], angle` in degrees; pivot, axis)
//! floating = { density = 500.0, fixed = ["x", "rz"] }
//!                              # or a floating rigid body (not with motion): `density` (kg/m³) or `mass` (kg;
//!                              # per metre in 2D), mass properties from its box or closed mesh; `fixed` holds
//!                              # translations x, y, z and rotations rx, ry, rz (2D: rz) at rest. Every named,
//!                              # moving or floating wall is a body with its force and torque in bodies.csv
//!
//! [[container]]                # walls around a box, `thickness` thick (default: ⌈H/dx⌉ layers)
//! inner_min = [0.0, 0.0]
//! inner_max = [0.584, 0.4]
//! open_top = true              # no wall above (along the last axis)
//!
//! [[damping]]                  # a sponge layer: velocities × exp(−rate f² dt), f from 0 at start to 1 at end
//! start = [2.5, 0.0]           # m
//! end = [4.0, 0.0]             # m, ≠ start
//! rate = 10.0                  # 1/s, ≥ 0
//!
//! [[inlet]]                    # a velocity inlet (every solver): buffer particles on the lattice in this box move at
//! min = [-0.002, 0.0]          # `velocity` and become fluid through its downstream face, each replaced a
//! max = [0.0, 0.01]            # buffer length behind; the length along the flow a whole number of spacings ≥ H
//! velocity = [1e-3, 0.0]       # m/s, along one axis
//! ramp = 0.0                   # s: the inflow rises as (1 − cos πt/ramp)/2 (default 0: at once)
//!
//! [[outlet]]                   # where fluid leaves, counted in diagnostics.csv
//! min = [0.08, 0.0]
//! max = [0.082, 0.01]
//! type = "outflow"             # "outflow" (the pressure held, the velocity that of the fluid at the zone's
//!                              # entry, removed where it leaves the zone) | "deletion" (removed at once)
//! pressure = 0.0               # Pa, outflow only (default: the equation of state's at the rest density)
//!
//! [[probe]]                    # sampled into probes.csv (and probes.png) every output.probe_interval
//! name = "gauge"               # its columns: NAME_p, NAME_vx, … (point) or NAME_elevation
//! type = "elevation"           # "point" (pressure, velocity: Shepard-normalised SPH sums of the fluid)
//!                              # | "elevation" (the free surface on the vertical line through `at`)
//! at = [1.5, 0.0]              # m
//!
//! [boundary]
//! no_slip = true               # no-slip walls, or free slip (false), for viscous terms; default: no-slip
//!                              # for morris-1997 and muller-2003, free slip for artificial viscosity
//!
//! [equation_of_state]
//! type = "tait"                # "linear" | "tait" | "ideal-gas"
//! sound_speed = 25.0           # m/s, > 0 (tait; default 10 × max_speed)
//! max_speed = 2.5              # m/s, > 0: expected largest flow speed (tait without sound_speed)
//! gamma = 7.0                  # > 1 (tait: default 7; ideal-gas: default 1.4)
//! stiffness = 400.0            # Pa·m³/kg, > 0 (linear)
//! internal_energy = 1.0        # J/kg, > 0 (ideal-gas)
//! background_pressure = 0.0    # Pa, ≥ 0 (linear, tait): added to p, against tensile instability
//!
//! [density]
//! method = "continuity"        # "continuity" | "summation"
//! diffusion = 0.1              # δ of δ-SPH in [0, 1] (continuity only; 0 = off)
//!
//! [pressure]
//! type = "monaghan-1992"       # "monaghan-1992" | "muller-2003"
//!
//! [viscosity]
//! type = "artificial"          # "none" | "artificial" | "morris-1997" | "muller-2003"
//! alpha = 0.02                 # ≥ 0 (artificial)
//! beta = 0.0                   # ≥ 0 (artificial)
//! dynamic_viscosity = 1e-3     # Pa·s, > 0 (morris-1997, muller-2003)
//!
//! [xsph]
//! epsilon = 0.0                # in [0, 1]; 0 = off
//!
//! [shifting]                   # particle shifting (Lind et al. 2012), flows without free surface
//! factor = 0.0                 # A in [0, 100]; 0 = off
//!
//! [remeshing]                  # remeshed SPH (Chaniotis et al. 2002): fully periodic boxes of fluid only
//! every = 0                    # steps between remeshings onto the initial lattice; 0 = off
//!
//! [integrator]
//! type = "leapfrog"            # "leapfrog" (kick-drift-kick) | "symplectic-euler"
//! cfl = 0.25                   # in [0.001, 1]: dt ≤ cfl·dx/(c₀ + v_max)
//! force = 0.25                 # in [0.001, 1]: dt ≤ force·√(dx/a_max)
//! viscous = 0.125              # in [0.001, 1]: dt ≤ viscous·dx²/ν
//! max_dt = 1e-3                # s, ≥ end_time/10⁹ (optional)
//!
//! [output]
//! interval = 0.01              # s of simulated time between frames, ≥ end_time/10⁶
//! vtk = true                   # VTK files and a .pvd series (ParaView)
//! png = "speed"                # "speed" | "pressure" | "none"
//! csv = false                  # CSV snapshots
//! text = false                 # text snapshots (the report's layout)
//! ply = false                  # PLY point clouds, binary (Blender, Houdini, MeshLab)
//! hdf5 = false                 # HDF5 snapshots, SWIFT's layout (h5py, swiftsimio; feature `hdf5`)
//! checkpoint_every = 2000      # steps between checkpoints (0: only at the end and on Ctrl-C)
//! probe_interval = 0.01        # s between probe samples (default: interval)
//! max_density_error = 0.2      # stop when max |ρ/ρ₀ − 1| exceeds this, in (0, 10]
//! reorder_every = 20           # steps between z-order reorderings of the particles (0: never)
//!
//! [solver]                     # the pressure solver (see `simulation::incompressible`)
//! method = "wcsph"             # "wcsph" (equation of state) | "dfsph" | "iisph" | "pcisph"
//! max_density_error = 0.05     # percent, in (0, 10]: the mean compression max(ρ/ρ₀ − 1, 0) a density solve leaves
//! max_divergence_error = 0.1   # percent per step, in (0, 100]: the mean dt·Dρ/Dt/ρ₀ the divergence solve leaves (dfsph)
//! min_iterations = 2           # density-solve iterations at least (the divergence solve: 1)
//! max_iterations = 100         # iterations of each solve at most, in [1, 100000]; beyond, the step is taken and counted
//! cfl = 0.4                    # in [0.001, 1]: dt ≤ cfl·dx/v_max
//! force = 0.03                 # in [0.001, 1]: dt ≤ force·√(dx/|g|)
//! max_dt = 1e-3                # s, ≥ end_time/10⁹ (optional)
//!                              # The incompressible solvers do not use [density], [pressure], nor
//!                              # [equation_of_state] (except its sound speed for artificial viscosity): a scene
//!                              # that sets them gets a warning. They refuse XSPH, shifting, remeshing and
//!                              # muller-2003 viscosity; viscous terms take ρ = ρ₀. [integrator] gives the viscous
//!                              # limit; they are symplectic Euler by construction.
//!
//! [analysis]                   # optional, printed in the run's summary
//! dam_break_column_width = 0.146   # m: track the surge front and compare with Koshizuka & Oka (1996)
//! hydrostatic = false          # the final pressure against ρ₀ g d in depth bins
//! taylor_green = false         # the kinetic energy against exp(−16π²νt/L²) (periodic square, laminar viscosity)
//! poiseuille = false           # the viscosity fitted to the final profile (flow along x between walls, laminar viscosity)
//! channel_section = 0.03       # m along the first inlet's flow: the final profile across its channel against
//!                              # Poiseuille flow of the inlet's speed, and the fluid mass's spread over the last second
//! wave_maker = false           # the waves at the first elevation probe over the run's second half against piston
//!                              # wave-maker theory (needs a piston wall, an elevation probe and a box of still water)
//! ```
//!
//! Unknown keys and out-of-range values are refused with the key's path;
//! walls and fluid blocks must lie inside the domain. A scene that needs more
//! memory than the machine has is refused when it is built (see
//! [`Simulation::from_scene`](crate::simulation::Simulation::from_scene)).
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod gas;
pub mod mesh;
mod schema;
mod validate;
use validate::{finite, non_negative, positive, vector};

pub use gas::{GasScene, is_gas_scene};
pub use schema::*;

use crate::kernels::Kernel;
use thiserror::Error;

/// A scene that cannot be used, with the key's path and what is allowed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SceneError {
    /// The text is not valid TOML or does not fit the schema.
    #[error("{source_name}: {message}")]
    Parse {
        /// The file or scene name.
        source_name: String,
        /// What is wrong, with the key path.
        message: String,
    },
    /// A value out of its range.
    #[error("{source_name}: `{key}`: {message}")]
    Invalid {
        /// The file or scene name.
        source_name: String,
        /// The key's path.
        key: String,
        /// The value and what is allowed.
        message: String,
    },
    /// No built-in scene of that name and no such file.
    #[error("no scene `{0}`: not a file, and not one of the built-in scenes: {names}", names = BUILT_IN.iter().map(|b| b.0).collect::<Vec<_>>().join(", "))]
    Unknown(String),
}

/// The built-in scenes: name, description, TOML.
pub const BUILT_IN: &[(&str, &str, &str)] = &[
    (
        "dam-break-2d",
        "collapse of a water column 0.146 m × 0.292 m (Koshizuka & Oka 1996), 2D",
        include_str!("../../scenes/dam-break-2d.toml"),
    ),
    ("dam-break-3d", "the same column across a 3D tank, 0.146 m deep", include_str!("../../scenes/dam-break-3d.toml")),
    (
        "hydrostatic-2d",
        "water at rest in a tank: pressure against ρ₀ g depth",
        include_str!("../../scenes/hydrostatic-2d.toml"),
    ),
    (
        "hydrostatic-3d",
        "water at rest in a 3D tank at H = 2 dx: pressure against ρ₀ g depth",
        include_str!("../../scenes/hydrostatic-3d.toml"),
    ),
    (
        "taylor-green-2d",
        "the decaying Taylor–Green vortex in a periodic box",
        include_str!("../../scenes/taylor-green-2d.toml"),
    ),
    ("poiseuille-2d", "flow between plates driven by a body force", include_str!("../../scenes/poiseuille-2d.toml")),
    (
        "wave-tank-2d",
        "a piston wave maker in a 4 m tank with a damping zone, against first-order theory",
        include_str!("../../scenes/wave-tank-2d.toml"),
    ),
    (
        "channel-2d",
        "flow between plates from a velocity inlet to an outflow zone, developing into Poiseuille flow",
        include_str!("../../scenes/channel-2d.toml"),
    ),
    (
        "floating-box-2d",
        "a box of half the water's density floating in a tank, against Archimedes",
        include_str!("../../scenes/floating-box-2d.toml"),
    ),
    (
        "mesh-tank-3d",
        "water sloshing in a cylindrical tank given as a mesh, released tilted",
        include_str!("../../scenes/mesh-tank-3d.toml"),
    ),
    (
        "obstacle-3d",
        "SPHERIC benchmark 2: a dam break against a box obstacle given as a mesh",
        include_str!("../../scenes/obstacle-3d.toml"),
    ),
    ("sod-1d", "gas: Sod's shock tube against the exact Riemann solution", include_str!("../../scenes/sod-1d.toml")),
    (
        "sedov-2d",
        "gas: the Sedov–Taylor blast in 2D against the similarity solution",
        include_str!("../../scenes/sedov-2d.toml"),
    ),
    (
        "sedov-3d",
        "gas: the Sedov–Taylor blast on a 64³ lattice in a periodic box",
        include_str!("../../scenes/sedov-3d.toml"),
    ),
    ("noh-2d", "gas: Noh's implosion, post-shock density 16", include_str!("../../scenes/noh-2d.toml")),
    ("gresho-2d", "gas: the Gresho–Chan vortex, a steady rotation", include_str!("../../scenes/gresho-2d.toml")),
    (
        "kh-2d",
        "gas: the Kelvin–Helmholtz instability of McNally et al. (2012)",
        include_str!("../../scenes/kh-2d.toml"),
    ),
    (
        "evrard-3d",
        "gas with self-gravity: Evrard's (1988) collapse of a cold sphere, energies to t = 3",
        include_str!("../../scenes/evrard-3d.toml"),
    ),
    (
        "polytrope-3d",
        "gas with self-gravity: the n = 1 polytrope held in equilibrium for ten dynamical times",
        include_str!("../../scenes/polytrope-3d.toml"),
    ),
];

/// The text of a built-in scene or scene file, and the name to give it in
/// messages.
pub fn load_text(name_or_path: &str) -> Result<(String, String), SceneError> {
    if let Some((name, _, text)) = BUILT_IN.iter().find(|b| b.0 == name_or_path) {
        return Ok((text.to_string(), name.to_string()));
    }
    let path = std::path::Path::new(name_or_path);
    if path.exists() {
        let text = crate::io::input::read_text(path, "the scene file").map_err(|e| SceneError::Parse {
            source_name: name_or_path.to_string(),
            message: format!("cannot read: {}", e.into_io()),
        })?;
        let directory = path.parent().unwrap_or(std::path::Path::new(""));
        return Ok((mesh::absolute_files(&text, directory), name_or_path.to_string()));
    }
    Err(SceneError::Unknown(name_or_path.to_string()))
}

/// [`load_text`] with `overrides` applied, each `KEY=VALUE` with `KEY` a
/// dotted TOML path (`solver.method`, `particles.spacing`, and
/// `wall[0].floating.density` for an entry of an array of tables) and
/// `VALUE` a TOML value (a bare word is taken as a string).
pub fn load_text_with(name_or_path: &str, overrides: &[String]) -> Result<(String, String), SceneError> {
    let (text, source) = load_text(name_or_path)?;
    if overrides.is_empty() {
        return Ok((text, source));
    }
    let invalid = |key: &str, message: String| SceneError::Invalid {
        source_name: format!("--set {key}"),
        key: key.to_string(),
        message,
    };
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| SceneError::Parse {
        source_name: name_or_path.to_string(),
        message: one_line(&e.to_string()),
    })?;
    for item in overrides {
        let Some((key, value)) = item.split_once('=') else {
            return Err(invalid(item, "expected KEY=VALUE, e.g. --set solver.method=dfsph".into()));
        };
        let (key, value) = (key.trim(), value.trim());
        let path: Vec<&str> = key.split('.').collect();
        if key.is_empty() || path.iter().any(|p| p.is_empty()) {
            return Err(invalid(key, "expected a dotted key such as `solver.method`".into()));
        }
        let parsed = match format!("v = {value}").parse::<toml::Table>().ok().and_then(|mut t| t.remove("v")) {
            Some(v) => v,
            // A number TOML cannot hold is a number out of range, not a string.
            None if value.parse::<f64>().is_ok_and(|v| v.is_infinite())
                && !value.trim_start_matches(['+', '-']).starts_with(['i', 'I']) =>
            {
                return Err(invalid(key, format!("`{value}` is too large: numbers are at most ±1.8e308")));
            }
            None => toml::Value::String(value.to_string()),
        };
        let (last, tables) = path.split_last().ok_or_else(|| invalid(key, "empty key".into()))?;
        let mut at = &mut table;
        for (depth, name) in tables.iter().enumerate() {
            let here = || tables[..=depth].join(".");
            // `wall[0]`: an entry of an array of tables the scene has.
            let entry = match name.strip_suffix(']').and_then(|n| n.split_once('[')) {
                Some((array, index)) => {
                    let index: usize = index
                        .parse()
                        .map_err(|_| invalid(key, format!("`{}`: the index must be a whole number", here())))?;
                    let Some(toml::Value::Array(items)) = at.get_mut(array) else {
                        return Err(invalid(key, format!("`{}`: the scene has no `[[{array}]]` tables", here())));
                    };
                    let count = items.len();
                    items.get_mut(index).ok_or_else(|| {
                        invalid(
                            key,
                            format!("`{}`: the scene has {count} `[[{array}]]` tables, numbered from 0", here()),
                        )
                    })?
                }
                None => at.entry(name.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new())),
            };
            at = match entry {
                toml::Value::Table(t) => t,
                _ => return Err(invalid(key, format!("`{}` is a value, not a table", here()))),
            };
        }
        // A file named on the command line is found from the working directory.
        let parsed = match parsed {
            toml::Value::String(name) if *last == "file" => toml::Value::String(mesh::from_working_directory(&name)),
            other => other,
        };
        at.insert(last.to_string(), parsed);
    }
    let text = toml::to_string(&table).map_err(|e| invalid("--set", e.to_string()))?;
    Ok((text, format!("{name_or_path} with --set")))
}

/// A scene's text as the serde type `T`, with the key path of what does not fit.
fn deserialize<T: serde::de::DeserializeOwned>(text: &str, source_name: &str) -> Result<T, SceneError> {
    let parse_error = |message: String| SceneError::Parse { source_name: source_name.to_string(), message };
    let deserializer = toml::de::Deserializer::parse(text).map_err(|e| parse_error(toml_error(&e, text)))?;
    serde_path_to_error::deserialize(deserializer).map_err(|e| {
        let path = e.path().to_string();
        // The message alone: the error's place is the key path, never a line and
        // column of a text the user may not have written (`--set` rewrites the scene).
        let inner = excerpt(&one_line(e.into_inner().message()), 200);
        parse_error(if path == "." { inner } else { format!("`{path}`: {inner}") })
    })
}

/// Refuses `output.hdf5 = true` in a build without the `hdf5` feature.
fn hdf5_available(asked: bool) -> Result<(), (String, String)> {
    if asked && !cfg!(feature = "hdf5") {
        return Err((
            "output.hdf5".into(),
            "this sph was built without HDF5 snapshots; build it with `cargo install --features hdf5` (needs libhdf5, e.g. Debian's libhdf5-dev), or set output.hdf5 = false".into(),
        ));
    }
    Ok(())
}

/// The largest `particles.support_ratio` accepted.
pub const MAX_SUPPORT_RATIO: f64 = 16.0;
/// The smallest CFL, force and viscous factor accepted: below it a run only takes longer.
pub const MIN_STEP_FACTOR: f64 = 1e-3;
pub use crate::limits::MAX_FRAMES;

impl Scene {
    /// Parses and validates a scene; `source_name` names it in messages.
    pub fn parse(text: &str, source_name: &str) -> Result<Self, SceneError> {
        let mut scene: Scene = deserialize(text, source_name)?;
        scene.validate().map_err(|(key, message)| SceneError::Invalid {
            source_name: source_name.to_string(),
            key,
            message,
        })?;
        // The text parsed above as a scene is valid TOML.
        let table: toml::Table = text.parse().unwrap_or_default();
        scene.warnings = scene.unused_tables(&table);
        Ok(scene)
    }

    /// A built-in scene or scene file with `overrides` applied, each
    /// `KEY=VALUE` with `KEY` a dotted TOML path (`solver.method`,
    /// `particles.spacing`) and `VALUE` a TOML value (a bare word is taken as
    /// a string). The result is checked like a file; its text (returned) holds
    /// the overrides.
    pub fn load_with(name_or_path: &str, overrides: &[String]) -> Result<(Self, String), SceneError> {
        let (text, source) = load_text_with(name_or_path, overrides)?;
        Ok((Self::parse_liquid(&text, &source)?, text))
    }

    /// Notes on the tables of `table` (the scene's text) that its solver does not use.
    fn unused_tables(&self, table: &toml::Table) -> Vec<String> {
        let method = self.solver.method;
        let set = |name: &str| table.contains_key(name);
        if method.is_incompressible() {
            let artificial = matches!(self.viscosity, ViscosityConfig::Artificial { .. });
            let unused: Vec<&str> = [("equation_of_state", !artificial), ("density", true), ("pressure", true)]
                .into_iter()
                .filter(|(name, unused)| *unused && set(name))
                .map(|(name, _)| name)
                .collect();
            if unused.is_empty() {
                return Vec::new();
            }
            let names = unused.iter().map(|n| format!("[{n}]")).collect::<Vec<_>>().join(", ");
            return vec![format!(
                "the {method} solver holds the density by its pressure solve: the scene's {names} {} not used",
                if unused.len() == 1 { "is" } else { "are" }
            )];
        }
        let solver_keys: Vec<String> = table
            .get("solver")
            .and_then(|s| s.as_table())
            .map(|t| t.keys().filter(|k| *k != "method").map(|k| format!("solver.{k}")).collect())
            .unwrap_or_default();
        if solver_keys.is_empty() {
            return Vec::new();
        }
        vec![format!(
            "{} {} for the incompressible solvers, not used by wcsph",
            solver_keys.join(", "),
            if solver_keys.len() == 1 { "is" } else { "are" }
        )]
    }

    /// A built-in scene by name, or a scene file by path.
    pub fn load(name_or_path: &str) -> Result<(Self, String), SceneError> {
        let (text, source) = load_text(name_or_path)?;
        Ok((Self::parse_liquid(&text, &source)?, text))
    }

    /// [`Scene::parse`], refusing a gas scene with what to do instead.
    fn parse_liquid(text: &str, source: &str) -> Result<Self, SceneError> {
        if gas::is_gas_scene(text) {
            return Err(SceneError::Parse {
                source_name: source.to_string(),
                message: "a gas scene (it has a [gas] table): run it with `sph run`; `sph bench step` and `sph bench run` take gas scenes too".into(),
            });
        }
        Self::parse(text, source)
    }

    /// The same scene with another particle spacing (m), validated again.
    pub fn with_spacing(mut self, spacing: f64, source_name: &str) -> Result<Self, SceneError> {
        self.particles.spacing = spacing;
        self.validate().map_err(|(key, message)| SceneError::Invalid {
            source_name: source_name.to_string(),
            key,
            message,
        })?;
        Ok(self)
    }

    /// The scene's name: `name`, or the given fallback.
    pub fn name_or<'a>(&'a self, fallback: &'a str) -> &'a str {
        self.name.as_deref().unwrap_or(fallback)
    }

    /// The kernel's support radius `H = support_ratio · spacing` (m).
    pub fn support_radius(&self) -> f64 {
        self.particles.support_ratio * self.particles.spacing
    }

    /// Every box of wall particles: the `[[wall]]` boxes (not the meshes) and
    /// the slabs of each container, each container slab with the face it lines.
    pub fn wall_regions(&self) -> Vec<WallRegion> {
        let d = self.dimension;
        let mut regions: Vec<WallRegion> = self
            .wall
            .iter()
            .enumerate()
            .filter(|(_, w)| w.mesh.is_none())
            .map(|(i, w)| WallRegion {
                name: format!("wall[{i}]"),
                min: w.min.clone(),
                max: w.max.clone(),
                face: None,
                wall: Some(i),
            })
            .collect();
        for (i, c) in self.container.iter().enumerate() {
            let layers = (self.support_radius() / self.particles.spacing - 1e-9).ceil();
            let t = c.thickness.unwrap_or(layers * self.particles.spacing);
            for k in 0..d {
                for side in [0, 1] {
                    if side == 1 && k == d - 1 && c.open_top {
                        continue;
                    }
                    // The slab beyond face `side` of axis k, spanning the thickened box on other axes.
                    let mut lo: Vec<f64> = c.inner_min.iter().map(|x| x - t).collect();
                    let mut hi: Vec<f64> = c.inner_max.iter().map(|x| x + t).collect();
                    if c.open_top && d > 1 {
                        hi[d - 1] = c.inner_max[d - 1];
                    }
                    let face = if side == 0 {
                        hi[k] = c.inner_min[k];
                        Face { axis: k, at: c.inner_min[k], sign: 1.0 }
                    } else {
                        lo[k] = c.inner_max[k];
                        Face { axis: k, at: c.inner_max[k], sign: -1.0 }
                    };
                    // Slabs of lower axes already hold the edges: trim them off.
                    for j in 0..k {
                        lo[j] = lo[j].max(c.inner_min[j]);
                        hi[j] = hi[j].min(c.inner_max[j]);
                    }
                    regions.push(WallRegion {
                        name: format!("container[{i}]"),
                        min: lo,
                        max: hi,
                        face: Some(face),
                        wall: None,
                    });
                }
            }
        }
        regions
    }
}

/// A box of wall particles.
#[derive(Clone, Debug, PartialEq)]
pub struct WallRegion {
    /// Where it comes from in the scene, e.g. `container[0]`.
    pub name: String,
    /// Lower corner (m).
    pub min: Vec<f64>,
    /// Upper corner (m).
    pub max: Vec<f64>,
    /// The face the region lines (container walls); `None` for a `[[wall]]`
    /// box, whose particles take the box's nearest face.
    pub face: Option<Face>,
    /// The index of its `[[wall]]` (`None` for a container's slab).
    pub wall: Option<usize>,
}

/// A wall face: the plane `x[axis] = at`, the fluid on the side of `sign · e_axis`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    /// The axis normal to the face.
    pub axis: usize,
    /// The face's coordinate on that axis (m).
    pub at: f64,
    /// +1 if the fluid lies above the face on the axis, −1 below.
    pub sign: f64,
}

impl WallRegion {
    /// The face of the wall a wall particle at `x` lines: its own face for a
    /// container slab; for a `[[wall]]` box, the nearest of the box's faces
    /// that can meet fluid (not on a periodic axis, not on the domain's edge).
    pub fn face_at(&self, x: &[f64], domain: &DomainConfig) -> Option<Face> {
        if self.face.is_some() {
            return self.face;
        }
        let periodic = |k: usize| domain.periodic.as_ref().is_some_and(|p| p.get(k).copied().unwrap_or(false));
        let mut best: Option<(f64, Face)> = None;
        for k in (0..x.len()).filter(|&k| !periodic(k)) {
            for (at, sign) in [(self.min[k], -1.0), (self.max[k], 1.0)] {
                if (at - domain.min[k]).abs() < 1e-12 || (at - domain.max[k]).abs() < 1e-12 {
                    continue;
                }
                let distance = (x[k] - at).abs();
                if best.is_none_or(|(b, _)| distance < b) {
                    best = Some((distance, Face { axis: k, at, sign }));
                }
            }
        }
        best.map(|(_, f)| f)
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A TOML syntax error as `line L, column C: message`, with at most a short
/// excerpt of the line (a file that is not TOML may have very long lines).
fn toml_error(e: &toml::de::Error, text: &str) -> String {
    let message = excerpt(&one_line(e.message()), 120);
    let Some(span) = e.span() else { return message };
    let before = text.get(..span.start.min(text.len())).unwrap_or("");
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    let source_line = text.lines().nth(line - 1).unwrap_or("");
    format!("line {line}, column {column}: {message} (at `{}`)", excerpt(source_line.trim(), 40))
}

pub(crate) use crate::io::excerpt_of as excerpt;

/// A derived bound with four significant digits.
fn short(x: f64) -> String {
    format!("{x:.3e}")
}

/// A number in the shortest form that reads back the same (scientific for extremes).
fn num(x: f64) -> String {
    crate::io::format_f64(x)
}

#[cfg(test)]
mod tests;
