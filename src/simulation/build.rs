//! Building a simulation from a validated scene: the model's numbers, the
//! fluid blocks and walls on the lattice, the initial state.

use super::open_boundaries::OpenBoundaries;
use super::{Model, Simulation, SolveSettings, Timings, damping};
use crate::bodies::{Body, BodyKind, Rigid};
use crate::domain::{Domain, DomainError};
use crate::geometry::MassProperties;
use crate::geometry::fill::{Lattice, Solid, clear_of, near_any, volume_points, wall_layers};
use crate::geometry::{Mesh, MeshError};
use crate::integrate::TimeStep;
use crate::kernels::{Kernel, lattice_gradient_moment, lattice_sum};
use crate::limits::{TooLarge, check_memory};
use crate::math::Vector;
use crate::neighbours::{Method, NeighbourLists, NeighbourSearch, SearchError};
use crate::particles::{Particle, Particles};
use crate::physics::eos::{EquationOfState, sound_speed_for};
use crate::physics::viscosity::Viscosity;
use crate::scene::{EquationOfStateConfig, FluidBlock, InitialVelocity, Scene, SolidSide, ViscosityConfig};
use crate::setup::{fill_box, lattice_count};
use std::f64::consts::PI;
use thiserror::Error;

/// A scene that validates but cannot be set up.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BuildError {
    /// The scene's dimension is not the one asked for.
    #[error("the scene is {scene}D, the simulation was built for {asked}D")]
    Dimension {
        /// The scene's.
        scene: usize,
        /// The one asked for.
        asked: usize,
    },
    /// A bad domain.
    #[error(transparent)]
    Domain(#[from] DomainError),
    /// The radius and box do not fit.
    #[error(transparent)]
    Search(#[from] SearchError),
    /// Particles outside the domain.
    #[error("{0}")]
    Placement(String),
    /// What a distributed run cannot do (yet).
    #[error("{0}")]
    NotDistributed(String),
    /// The decomposition cannot be made.
    #[error(transparent)]
    Decomposition(#[from] crate::decomposition::DecompositionError),
    /// A stop was requested while the scene was set up.
    #[error(transparent)]
    Interrupted(#[from] crate::interrupt::Interrupted),
    /// The scene needs more memory than the machine has.
    #[error(transparent)]
    TooLarge(#[from] TooLarge),
    /// More particles than the neighbour search can index.
    #[error("the scene has {what}, more than the 4294967295 the neighbour search can index; {advice}")]
    TooManyParticles {
        /// The count.
        what: String,
        /// What to change.
        advice: String,
    },
    /// A checkpoint whose contents do not fit its scene.
    #[error("the checkpoint does not fit its scene: {0}")]
    Checkpoint(String),
    /// A mesh of the scene cannot be used.
    #[error("`{key}`: {error}")]
    Mesh {
        /// The scene key that names it.
        key: String,
        /// Why.
        error: MeshError,
    },
    /// A wall's motion cannot be used.
    #[error("`{key}`: {why}")]
    Motion {
        /// The scene key.
        key: String,
        /// Why.
        why: String,
    },
}

/// The vector of a validated key (zero where a key is not given).
fn vector<const D: usize>(v: &[f64]) -> Vector<D> {
    Vector::from_fn(|k| v.get(k).copied().unwrap_or(0.0))
}

impl<const D: usize> Model<D> {
    /// The model of a validated scene.
    pub fn from_scene(scene: &Scene) -> Self {
        let p = &scene.particles;
        let rest_density = p.rest_density;
        let eos = match scene.equation_of_state {
            EquationOfStateConfig::Linear { stiffness, background_pressure } => {
                EquationOfState::Linear { stiffness, rest_density, background: background_pressure }
            }
            EquationOfStateConfig::Tait { sound_speed, max_speed, gamma, background_pressure } => {
                EquationOfState::Tait {
                    rest_density,
                    sound_speed: sound_speed.unwrap_or_else(|| sound_speed_for(max_speed.unwrap_or(1.0))),
                    gamma,
                    background: background_pressure,
                }
            }
            EquationOfStateConfig::IdealGas { gamma, internal_energy } => {
                EquationOfState::IdealGas { gamma, internal_energy }
            }
        };
        let viscosity = match scene.viscosity {
            ViscosityConfig::None => Viscosity::None,
            ViscosityConfig::Artificial { alpha, beta } => Viscosity::Artificial { alpha, beta },
            ViscosityConfig::Morris1997 { dynamic_viscosity } => Viscosity::Morris { dynamic_viscosity },
            ViscosityConfig::Muller2003 { dynamic_viscosity } => Viscosity::Muller { dynamic_viscosity },
        };
        let support_radius = scene.support_radius();
        let int = &scene.integrator;
        let lattice_normalisation = (
            1.0 / lattice_sum::<D>(p.kernel, p.support_ratio),
            1.0 / lattice_gradient_moment::<D>(p.kernel, p.support_ratio),
        );
        Model {
            kernel: p.kernel,
            support_radius,
            smoothing_length: support_radius / p.kernel.smoothing_length_ratio(),
            spacing: p.spacing,
            lattice_normalisation,
            rest_density,
            gravity: scene.gravity.as_deref().map(vector).unwrap_or_default(),
            eos,
            density: scene.density.method,
            diffusion: scene.density.diffusion,
            pressure: scene.pressure.kind,
            viscosity,
            no_slip: scene.boundary.no_slip.unwrap_or(viscosity.default_no_slip()),
            xsph: scene.xsph.epsilon,
            shifting: scene.shifting.factor,
            remesh_every: scene.remeshing.every,
            integrator: int.kind,
            time_step: if scene.solver.method.is_incompressible() {
                // No sound speed: the CFL condition is on the flow speed alone.
                TimeStep {
                    cfl: scene.solver.cfl,
                    force: scene.solver.force,
                    viscous: int.viscous,
                    max_dt: scene.solver.max_dt.unwrap_or(f64::INFINITY),
                    spacing: p.spacing,
                    sound_speed: 0.0,
                    kinematic_viscosity: viscosity.kinematic(rest_density),
                    viscous_signal: 0.0,
                }
            } else {
                TimeStep {
                    cfl: int.cfl,
                    force: int.force,
                    viscous: int.viscous,
                    max_dt: int.max_dt.unwrap_or(f64::INFINITY),
                    spacing: p.spacing,
                    sound_speed: eos.reference_sound_speed(),
                    kinematic_viscosity: viscosity.kinematic(rest_density),
                    viscous_signal: match viscosity {
                        Viscosity::Artificial { alpha, .. } => 0.6 * alpha * eos.reference_sound_speed(),
                        _ => 0.0,
                    },
                }
            },
            max_density_error: scene.output.max_density_error,
            reorder_every: scene.output.reorder_every,
            solver: scene.solver.method,
            solve: SolveSettings {
                density_tolerance: scene.solver.max_density_error / 100.0,
                divergence_tolerance: scene.solver.max_divergence_error / 100.0,
                min_iterations: scene.solver.min_iterations,
                max_iterations: scene.solver.max_iterations,
                lattice_eigenvalue: if scene.solver.method.is_incompressible() {
                    super::incompressible::lattice_eigenvalue::<D>(p.kernel, p.support_ratio)
                } else {
                    0.0
                },
            },
            damping: (scene.damping.iter())
                .map(|z| damping::Damping::new(vector(&z.start), vector(&z.end), z.rate))
                .collect(),
            open: OpenBoundaries::from_scene(scene, eos.pressure(rest_density)),
        }
    }
}

/// Bytes per particle of a simulation whose particles have `neighbours`
/// neighbours: the state, the scratch of the pair loops, the search, the
/// neighbour lists, and the two copies a checkpoint makes.
pub fn bytes_per_particle(dimension: usize, neighbours: f64) -> f64 {
    let d = dimension as f64;
    let state = 8.0 * (8.0 * d + 9.0) + 9.0;
    let search = 8.0 * d + 16.0;
    let checkpoint = 2.0 * 8.0 * (6.0 * d + 6.0);
    state + search + checkpoint + 4.0 * neighbours
}

/// The expected neighbours of a particle on a lattice with `H = ratio · dx`:
/// the lattice sites in the ball of radius `ratio`.
pub fn lattice_neighbours(dimension: usize, ratio: f64) -> f64 {
    match dimension {
        1 => 2.0 * ratio,
        2 => PI * ratio * ratio,
        _ => 4.0 / 3.0 * PI * ratio.powi(3),
    }
}

/// The number of particles (fluid and walls) of the boxes of a validated
/// scene in `D` dimensions (not its meshes), counted with checked arithmetic
/// without placing any: `None` if it overflows 64 bits.
pub fn count_particles<const D: usize>(scene: &Scene) -> Option<u64> {
    let dx = scene.particles.spacing;
    let vector = |v: &[f64]| Vector::<D>::from_fn(|k| v.get(k).copied().unwrap_or(0.0));
    let walls = scene.wall_regions();
    let boxes = scene
        .fluid
        .iter()
        .filter(|f| f.mesh.is_none())
        .map(|f| (&f.min, &f.max))
        .chain(walls.iter().map(|w| (&w.min, &w.max)));
    let mut count: u64 = 0;
    for (lo, hi) in boxes {
        count = count.checked_add(lattice_count(vector(lo), vector(hi), dx)?)?;
    }
    Some(count)
}

/// Counts the scene's particles with checked arithmetic (a mesh's as the
/// lattice points of its bounds, widened by the wall layers) and refuses a
/// scene that needs more memory than the machine has, before anything is
/// allocated.
fn check_size<const D: usize>(scene: &Scene, meshes: &SceneMeshes<D>) -> Result<(), BuildError> {
    let dx = scene.particles.spacing;
    let margin = Vector::<D>::splat(wall_depth(scene) + dx);
    let count = count_particles::<D>(scene).and_then(|boxes| {
        meshes.fluid.iter().chain(&meshes.wall).flatten().try_fold(boxes, |n, m| {
            let (lo, hi) = m.bounds();
            n.checked_add(lattice_count(lo - margin, hi + margin, dx)?)
        })
    });
    let bytes_each = bytes_per_particle(D, lattice_neighbours(D, scene.particles.support_ratio));
    let (what, bytes) = match count {
        Some(n) => (format!("{n} particles"), (n as f64 * bytes_each).min(u64::MAX as f64) as u64),
        None => ("more than 1.8e19 particles".to_string(), u64::MAX),
    };
    let advice = format!(
        "raise `particles.spacing` (now {} m) or lower `particles.support_ratio` (now {})",
        crate::io::format_f64(dx),
        crate::io::format_f64(scene.particles.support_ratio)
    );
    check_memory(what.clone(), bytes, advice.clone())?;
    if count.is_none_or(|n| n > u32::MAX as u64) {
        return Err(BuildError::TooManyParticles { what, advice });
    }
    Ok(())
}

impl<const D: usize> Simulation<D> {
    /// The initial state of a validated scene.
    pub fn from_scene(scene: &Scene) -> Result<Self, BuildError> {
        if scene.dimension != D {
            return Err(BuildError::Dimension { scene: scene.dimension, asked: D });
        }
        let model = Model::<D>::from_scene(scene);
        let periodic: [bool; D] = match &scene.domain.periodic {
            Some(p) => std::array::from_fn(|k| p[k]),
            None => [false; D],
        };
        let domain = Domain::new(vector(&scene.domain.min), vector(&scene.domain.max), periodic)?;
        let dx = model.spacing;
        let meshes = SceneMeshes::<D>::read(scene)?;
        check_size::<D>(scene, &meshes)?;
        let volume = model.particle_volume();
        let wall_mass = model.rest_density * volume;
        let mut particles = Particles::new();
        let mut wall = Vec::new();
        let g = model.gravity;
        let g_norm = g.norm();
        // Meshes are filled on the lattice of the first fluid box (boxes place
        // their particles from their lower corner), so that mesh walls and the
        // fluid beside them keep one spacing apart; else on the domain's.
        let corner = scene.fluid.iter().find(|f| f.mesh.is_none()).map_or(domain.min(), |f| vector(&f.min));
        let lattice = Lattice { origin: corner + Vector::splat(0.5 * dx), spacing: dx };
        let mut cleared = 0;
        for (b, block) in scene.fluid.iter().enumerate() {
            let (points, left_out) = fluid_points(scene, block, meshes.fluid[b].as_ref(), &meshes, &lattice)?;
            cleared += left_out;
            if points.is_empty() {
                return Err(BuildError::Placement(format!(
                    "fluid[{b}] places no particles: its volume holds no lattice point at spacing {} m clear of the walls",
                    crate::io::format_f64(dx)
                )));
            }
            let (lo, hi) = (vector::<D>(&block.min), vector::<D>(&block.max));
            // The top of the block along −g: the highest corner of a box, else half
            // a spacing above the highest particle.
            let up = if g_norm > 0.0 { -g / g_norm } else { Vector::zeros() };
            let top = if block.mesh.is_none() && block.below.is_none() {
                (0..1usize << D)
                    .map(|corner| up.dot(Vector::from_fn(|k| if corner >> k & 1 == 1 { hi[k] } else { lo[k] })))
                    .fold(f64::NEG_INFINITY, f64::max)
            } else {
                points.iter().map(|x| up.dot(*x)).fold(f64::NEG_INFINITY, f64::max) + 0.5 * dx
            };
            for x in points {
                let x = domain.wrap(x);
                let velocity = match &block.velocity {
                    Some(InitialVelocity::Uniform { value }) => vector(value),
                    Some(InitialVelocity::TaylorGreen { amplitude }) => {
                        let (lx, ly) = (hi[0] - lo[0], hi[1] - lo[1]);
                        let (a, b) = (2.0 * PI * (x[0] - lo[0]) / lx, 2.0 * PI * (x[1] - lo[1]) / ly);
                        Vector::from_fn(|k| match k {
                            0 => amplitude * a.sin() * b.cos(),
                            _ => -amplitude * a.cos() * b.sin(),
                        })
                    }
                    None => Vector::zeros(),
                };
                let (density, pressure) = if let Some(InitialVelocity::TaylorGreen { amplitude }) = &block.velocity {
                    // The vortex's own pressure field, p = ¼ρU²(cos 4πx/L + cos 4πy/L) above the
                    // rest pressure, so that it starts in balance.
                    let (lx, ly) = (hi[0] - lo[0], hi[1] - lo[1]);
                    let (a, b) = (4.0 * PI * (x[0] - lo[0]) / lx, 4.0 * PI * (x[1] - lo[1]) / ly);
                    let p = model.eos.pressure(model.rest_density)
                        + 0.25 * model.rest_density * amplitude * amplitude * (a.cos() + b.cos());
                    (model.eos.density(p), p)
                } else if model.solver.is_incompressible() {
                    // Incompressible: the rest density everywhere, the hydrostatic pressure as
                    // the solver's first guess.
                    let depth = if block.hydrostatic { (top - up.dot(x)).max(0.0) } else { 0.0 };
                    (model.rest_density, model.rest_density * g_norm * depth)
                } else if block.hydrostatic {
                    let depth = (top - up.dot(x)).max(0.0);
                    let rho = model.eos.hydrostatic_density(model.rest_density, g_norm * depth);
                    (rho, model.eos.pressure(rho))
                } else {
                    (model.rest_density, model.eos.pressure(model.rest_density))
                };
                // Each lattice particle fills the volume dx^D: its mass is that of its
                // density, so summation and continuity densities start where the set-up put them.
                let mass = density * volume;
                let id = particles.len() as u64;
                particles.push(Particle { id, mass, position: x, velocity, density, pressure });
                wall.push(false);
            }
        }
        let mut wall_normal = vec![Vector::zeros(); particles.len()];
        let mut wall_depth = vec![0.0; particles.len()];
        let mut bodies = Vec::new();
        for piece in wall_pieces(scene, &meshes, &lattice) {
            if let Some(i) = piece.wall
                && piece.position.is_empty()
            {
                return Err(BuildError::Placement(format!(
                    "wall[{i}] places no particles: its volume holds no lattice point at spacing {} m; make it thicker or lower particles.spacing",
                    crate::io::format_f64(dx)
                )));
            }
            let first_id = particles.len() as u64;
            if let Some(i) = piece.wall
                && let Some(kind) = body_kind(scene, i, &meshes)?
            {
                let name = scene.wall[i].name.clone().unwrap_or_else(|| format!("wall-{i}"));
                bodies.push(Body::new(name, kind, first_id, piece.position.clone(), piece.normal.clone()));
            }
            for ((x, normal), depth) in piece.position.into_iter().zip(piece.normal).zip(piece.depth) {
                wall_normal.push(normal);
                wall_depth.push(depth);
                let id = particles.len() as u64;
                particles.push(Particle {
                    id,
                    mass: wall_mass,
                    position: domain.wrap(x),
                    velocity: Vector::zeros(),
                    density: model.rest_density,
                    pressure: 0.0,
                });
                wall.push(true);
            }
        }
        // The inlets' buffers, after every other particle (see `open_boundaries`).
        let mut model = model;
        model.open.first_id = particles.len() as u64;
        for inlet in &mut model.open.inlets {
            inlet.first = particles.len() as u64 - model.open.first_id;
            for x in fill_box(inlet.min, inlet.max, dx) {
                let id = particles.len() as u64;
                let (density, velocity) = (model.rest_density, inlet.velocity_at(0.0));
                particles.push(Particle {
                    id,
                    mass: wall_mass,
                    position: domain.wrap(x),
                    velocity,
                    density,
                    pressure: 0.0,
                });
                wall.push(true);
                wall_normal.push(inlet.direction());
                wall_depth.push(0.0);
            }
            inlet.count = particles.len() as u64 - model.open.first_id - inlet.first;
        }
        model.open.buffer = particles.len() as u64 - model.open.first_id;
        if let Some(i) = (0..particles.len()).find(|&i| !domain.contains(particles.position[i])) {
            let what = if wall[i] { "a wall particle" } else { "a fluid particle" };
            return Err(BuildError::Placement(format!(
                "{what} at {:?} lies outside the domain [{:?}, {:?}]; enlarge `domain`",
                particles.position[i].0,
                domain.min().0,
                domain.max().0
            )));
        }
        let search = NeighbourSearch::new(Method::FASTEST, domain, model.support_radius)?;
        let n = particles.len();
        // k = ρ₀p/ρ² = p/ρ₀ at the rest density.
        let incompressible = model.solver.is_incompressible();
        let pressure_stiffness = (0..n)
            .map(|i| if wall[i] || !incompressible { 0.0 } else { particles.pressure[i] / model.rest_density })
            .collect();
        let mut sim = Simulation {
            model,
            domain,
            particles,
            wall,
            acceleration: vec![Vector::zeros(); n],
            density_rate: vec![0.0; n],
            xsph: vec![Vector::zeros(); n],
            concentration_gradient: vec![Vector::zeros(); n],
            wall_normal,
            wall_depth,
            pressure_stiffness,
            divergence_stiffness: vec![0.0; n],
            solve_stats: Default::default(),
            time: 0.0,
            step: 0,
            dt: 0.0,
            removed: Vec::new(),
            bodies,
            cleared,
            rates_current: false,
            reference_loops: false,
            timings: Timings::default(),
            search,
            lists: NeighbourLists::new(),
            sound_speed: Vec::new(),
            scratch: Default::default(),
            incompressible: Default::default(),
            lattice: Vec::new(),
            ghosts: 0,
            whole: None,
            skip: Vec::new(),
        };
        if sim.model.remesh_every > 0 {
            sim.lattice = sim.particles.position.clone();
        }
        // Moving walls start with their velocities at t = 0.
        sim.place_bodies(0.0).map_err(|e| BuildError::Placement(e.to_string()))?;
        // Start in the search's order.
        sim.update_search()?;
        sim.reorder();
        Ok(sim)
    }
}

/// The depth of wall layers: whole spacings covering the support radius.
fn wall_depth(scene: &Scene) -> f64 {
    let dx = scene.particles.spacing;
    (scene.support_radius() / dx - 1e-9).ceil() * dx
}

/// What body wall `i` is: floating, moving, or still and named (for its
/// load); `None` for an unnamed still wall.
fn body_kind<const D: usize>(
    scene: &Scene,
    i: usize,
    meshes: &SceneMeshes<D>,
) -> Result<Option<BodyKind<D>>, BuildError> {
    let w = &scene.wall[i];
    if let Some(floating) = &w.floating {
        let key = format!("wall[{i}].floating");
        let props = match &meshes.wall[i] {
            Some(mesh) => MassProperties::of_mesh(mesh),
            None => MassProperties::of_box(vector(&w.min), vector(&w.max)),
        };
        if !(props.volume.is_finite() && props.volume > 0.0) {
            let what = if meshes.wall[i].is_some() { "mesh" } else { "box" };
            return Err(BuildError::Placement(format!(
                "wall[{i}] floats but its {what} has no volume ({}); give it a closed {what} of positive size (wall[{i}].{})",
                props.volume,
                if what == "mesh" { "mesh.scale" } else { "min, max" }
            )));
        }
        let density = floating.density.unwrap_or_else(|| floating.mass.unwrap_or(0.0) / props.volume);
        if !(density.is_finite() && density > 0.0) {
            return Err(BuildError::Placement(format!(
                "{key}: its density {density} (its mass over its volume {}) is not a finite number > 0; give floating.density or floating.mass",
                props.volume
            )));
        }
        let fixed = floating.fixed_axes(D).map_err(|why| BuildError::Motion { key, why })?;
        let inertia = props.inertia_per_density.map(|row| row.map(|x| x * density));
        let mut rigid = Rigid::at_rest(density * props.volume, inertia, props.centre, fixed);
        rigid.relaxation = scene.particles.rest_density / density;
        return Ok(Some(BodyKind::Floating(rigid)));
    }
    if let Some(motion) = &w.motion {
        let key = format!("wall[{i}].motion");
        let motion = motion.load::<D>().map_err(|why| BuildError::Motion { key, why })?;
        let pose = motion.pose(0.0);
        return Ok(Some(BodyKind::Moving { motion, pose }));
    }
    Ok(w.name.as_ref().map(|_| BodyKind::Still))
}

/// The scene's meshes, read and placed: one per fluid block and per wall
/// that gives one.
struct SceneMeshes<const D: usize> {
    fluid: Vec<Option<Mesh<D>>>,
    wall: Vec<Option<Mesh<D>>>,
}

impl<const D: usize> SceneMeshes<D> {
    fn read(scene: &Scene) -> Result<Self, BuildError> {
        let load = |key: String, mesh: Option<&crate::scene::MeshConfig>| {
            mesh.map(|m| m.load::<D>(&key).map_err(|error| BuildError::Mesh { key, error })).transpose()
        };
        Ok(Self {
            fluid: (scene.fluid.iter().enumerate())
                .map(|(i, f)| load(format!("fluid[{i}].mesh"), f.mesh.as_ref()))
                .collect::<Result<_, _>>()?,
            wall: (scene.wall.iter().enumerate())
                .map(|(i, w)| load(format!("wall[{i}].mesh"), w.mesh.as_ref()))
                .collect::<Result<_, _>>()?,
        })
    }

    /// The mesh walls with their solid sides.
    fn walls<'a>(&'a self, scene: &'a Scene) -> impl Iterator<Item = (&'a Mesh<D>, Solid)> + 'a {
        self.wall.iter().zip(&scene.wall).filter_map(|(m, w)| m.as_ref().map(|m| (m, solid(w.solid))))
    }
}

fn solid(side: SolidSide) -> Solid {
    match side {
        SolidSide::Inside => Solid::Inside,
        SolidSide::Outside => Solid::Outside,
    }
}

/// The lattice points of a fluid block (its box, or its mesh's inside cut by
/// its box if it has one; below its plane if it has one) and how many of
/// those were left out: in a mesh wall's solid or within half a spacing of
/// its surface (a wall particle closer than a spacing), or closer than three
/// quarters of a spacing to a box wall's or a container's particle.
fn fluid_points<const D: usize>(
    scene: &Scene,
    block: &FluidBlock,
    mesh: Option<&Mesh<D>>,
    meshes: &SceneMeshes<D>,
    lattice: &Lattice<D>,
) -> Result<(Vec<Vector<D>>, usize), crate::interrupt::Interrupted> {
    let dx = lattice.spacing;
    let (lo, hi) = (vector::<D>(&block.min), vector::<D>(&block.max));
    let mut points = match mesh {
        None => fill_box(lo, hi, dx),
        Some(mesh) => {
            let mut points = volume_points(mesh, lattice)?;
            if block.has_box() {
                points.retain(|x| (0..D).all(|k| lo[k] <= x[k] && x[k] <= hi[k]));
            }
            points
        }
    };
    if let Some(plane) = &block.below {
        points.retain(|x| plane.below(*x));
    }
    let before = points.len();
    for (wall, side) in meshes.walls(scene) {
        // Fluid on the solid side is left out, and fluid within half a spacing
        // of the surface (a point just half a spacing off is kept) where a wall
        // particle is closer than a spacing: lattice fluid beside lattice walls
        // keeps its place one spacing from them, whatever the surface's offset
        // from the lattice (leaving out all fluid within half a spacing of the
        // surface would open a gap of up to two spacings there).
        let layers = wall_layers(wall, lattice, wall_depth(scene), side);
        let close = near_any(&points, &layers.position, dx * (1.0 - 1e-9));
        let clear = clear_of(wall, &points, 0.5 * dx * (1.0 - 1e-9));
        let inside = wall.contains_all(&points)?;
        let keep: Vec<bool> =
            (0..points.len()).map(|k| (clear[k] || !close[k]) && inside[k] == (side == Solid::Outside)).collect();
        let mut flags = keep.into_iter();
        points.retain(|_| flags.next().unwrap_or(false));
    }
    // Box walls and containers sit on their own lattice, which need not be
    // the fluid's: fluid within three quarters of a spacing of one of their
    // particles overlaps the wall (the fluid's top row and a box's bottom
    // row at a spacing that divides neither's height) and is left out; on
    // one lattice the nearest are a spacing apart.
    for region in scene.wall_regions() {
        let (lo, hi) = (vector::<D>(&region.min), vector::<D>(&region.max));
        let close = near_any(&points, &fill_box(lo, hi, dx), 0.75 * dx);
        let mut flags = close.into_iter();
        points.retain(|_| !flags.next().unwrap_or(false));
    }
    let left_out = before - points.len();
    Ok((points, left_out))
}

/// The particles of one wall: their places, normals and depths, and the
/// `[[wall]]` they belong to (`None` for a container's).
struct WallPiece<const D: usize> {
    wall: Option<usize>,
    position: Vec<Vector<D>>,
    normal: Vec<Vector<D>>,
    depth: Vec<f64>,
}

/// Every wall's particles, in the scene's order: the `[[wall]]` boxes and
/// meshes, then the containers' slabs.
fn wall_pieces<const D: usize>(scene: &Scene, meshes: &SceneMeshes<D>, lattice: &Lattice<D>) -> Vec<WallPiece<D>> {
    let dx = lattice.spacing;
    let regions = scene.wall_regions();
    let from_box = |w: &crate::scene::WallRegion| {
        let position = fill_box(vector::<D>(&w.min), vector::<D>(&w.max), dx);
        let (normal, depth) = position
            .iter()
            .map(|x| match w.face_at(&x.0, &scene.domain) {
                Some(f) => (
                    Vector::from_fn(|k| if k == f.axis { f.sign } else { 0.0 }),
                    (f.sign * (f.at - x[f.axis])).max(0.0),
                ),
                None => (Vector::zeros(), 0.0),
            })
            .unzip();
        WallPiece { wall: w.wall, position, normal, depth }
    };
    let mut pieces = Vec::new();
    for (i, w) in scene.wall.iter().enumerate() {
        match &meshes.wall[i] {
            Some(mesh) => {
                let layers = wall_layers(mesh, lattice, wall_depth(scene), solid(w.solid));
                pieces.push(WallPiece {
                    wall: Some(i),
                    position: layers.position,
                    normal: layers.normal,
                    depth: layers.depth,
                });
            }
            None => pieces.extend(regions.iter().filter(|r| r.wall == Some(i)).map(from_box)),
        }
    }
    pieces.extend(regions.iter().filter(|r| r.wall.is_none()).map(from_box));
    pieces
}
