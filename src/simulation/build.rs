//! Building a simulation from a validated scene: the model's numbers, the
//! fluid blocks and walls on the lattice, the initial state.

use super::{Model, Simulation, Timings};
use crate::domain::{Domain, DomainError};
use crate::integrate::TimeStep;
use crate::math::Vector;
use crate::neighbours::{Method, NeighbourLists, NeighbourSearch, SearchError};
use crate::particles::{Particle, Particles};
use crate::physics::eos::{EquationOfState, sound_speed_for};
use crate::physics::viscosity::Viscosity;
use crate::scene::{EquationOfStateConfig, InitialVelocity, Scene, ViscosityConfig};
use crate::setup::fill_box;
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
}

fn vector<const D: usize>(v: &[f64]) -> Vector<D> {
    Vector::from_fn(|k| v[k])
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
        Model {
            kernel: p.kernel,
            support_radius,
            smoothing_length: 0.5 * support_radius,
            spacing: p.spacing,
            rest_density,
            gravity: scene.gravity.as_deref().map(vector).unwrap_or_default(),
            eos,
            density: scene.density.method,
            diffusion: scene.density.diffusion,
            pressure: scene.pressure.kind,
            viscosity,
            no_slip: scene.boundary.no_slip,
            xsph: scene.xsph.epsilon,
            shifting: scene.shifting.factor,
            remesh_every: scene.remeshing.every,
            integrator: int.kind,
            time_step: TimeStep {
                cfl: int.cfl,
                force: int.force,
                viscous: int.viscous,
                max_dt: int.max_dt.unwrap_or(f64::INFINITY),
                spacing: p.spacing,
                sound_speed: eos.reference_sound_speed(),
                kinematic_viscosity: viscosity.kinematic(rest_density),
            },
            max_density_error: scene.output.max_density_error,
            reorder_every: scene.output.reorder_every,
        }
    }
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
        let mass = model.rest_density * dx.powi(D as i32);
        let mut particles = Particles::new();
        let mut wall = Vec::new();
        let g = model.gravity;
        let g_norm = g.norm();
        for block in &scene.fluid {
            let (lo, hi) = (vector::<D>(&block.min), vector::<D>(&block.max));
            // The top of the block along −g: the highest corner.
            let up = if g_norm > 0.0 { -g / g_norm } else { Vector::zeros() };
            let top = (0..1usize << D)
                .map(|corner| up.dot(Vector::from_fn(|k| if corner >> k & 1 == 1 { hi[k] } else { lo[k] })))
                .fold(f64::NEG_INFINITY, f64::max);
            for x in fill_box(lo, hi, dx) {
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
                    // The vortex's own pressure field, so that it starts in balance.
                    let (lx, ly) = (hi[0] - lo[0], hi[1] - lo[1]);
                    let (a, b) = (4.0 * PI * (x[0] - lo[0]) / lx, 4.0 * PI * (x[1] - lo[1]) / ly);
                    let p = model.eos.pressure(model.rest_density)
                        - 0.25 * model.rest_density * amplitude * amplitude * (a.cos() + b.cos());
                    (model.eos.density(p), p)
                } else if block.hydrostatic {
                    let depth = (top - up.dot(x)).max(0.0);
                    let p = model.eos.pressure(model.rest_density) + model.rest_density * g_norm * depth;
                    (model.eos.density(p), p)
                } else {
                    (model.rest_density, model.eos.pressure(model.rest_density))
                };
                let id = particles.len() as u64;
                particles.push(Particle { id, mass, position: x, velocity, density, pressure });
                wall.push(false);
            }
        }
        for (_, w) in scene.wall_boxes() {
            for x in fill_box(vector::<D>(&w.min), vector::<D>(&w.max), dx) {
                let id = particles.len() as u64;
                particles.push(Particle {
                    id,
                    mass,
                    position: domain.wrap(x),
                    velocity: Vector::zeros(),
                    density: model.rest_density,
                    pressure: 0.0,
                });
                wall.push(true);
            }
        }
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
        let mut sim = Simulation {
            model,
            domain,
            particles,
            wall,
            acceleration: vec![Vector::zeros(); n],
            density_rate: vec![0.0; n],
            xsph: vec![Vector::zeros(); n],
            concentration_gradient: vec![Vector::zeros(); n],
            wall_velocity: vec![Vector::zeros(); n],
            time: 0.0,
            step: 0,
            dt: 0.0,
            removed: Vec::new(),
            rates_current: false,
            timings: Timings::default(),
            search,
            lists: NeighbourLists::new(),
            sound_speed: Vec::new(),
            scratch: Default::default(),
            lattice: Vec::new(),
        };
        if sim.model.remesh_every > 0 {
            sim.lattice = sim.particles.position.clone();
        }
        // Start in the search's order.
        sim.search.update(&sim.particles.position)?;
        sim.reorder();
        Ok(sim)
    }
}
