//! `sph`: Smoothed Particle Hydrodynamics in 1, 2 and 3 dimensions.
//!
//! # A tour
//!
//! The pieces follow the data flow of an SPH computation:
//!
//! - [`math::Vector`] — the `D`-component vector everything is written in; the
//!   dimension is a const generic, chosen once at the top of a program.
//! - [`domain::Domain`] — the box, open or periodic per axis, with wrapping and
//!   the minimum-image separation.
//! - [`particles::Particles`] — the particle set as a struct of arrays, with
//!   stable ids.
//! - [`setup`] — lattices, perturbed lattices and random positions, seeded.
//! - [`kernels`] — nine smoothing kernels with exact normalisation in every
//!   dimension (B-splines, Wendland, Müller et al. 2003); `H` is always the
//!   compact support radius.
//! - [`neighbours`] — fixed-radius neighbour search, exact to the last bit
//!   against brute force, parallel; lists with a radius per particle
//!   ([`neighbours::adaptive`]).
//! - [`physics`] — density summation and the continuity equation, equations
//!   of state, pressure, viscosity and gravity, δ-SPH, XSPH, shifting and the
//!   wall boundary, adaptive smoothing lengths with grad-h terms, one file
//!   per paper.
//! - [`exact`] — exact solutions the gas-dynamics tests compare against: the
//!   Riemann problem of an ideal gas (Toro 2009).
//! - [`integrate`] — leapfrog and symplectic Euler, and the adaptive step.
//! - [`scene`] — the TOML description of a simulation, validated key by key,
//!   and the built-in scenes.
//! - [`gas`] — compressible SPH for astrophysical gas dynamics: adaptive
//!   smoothing lengths with grad-h terms, the energy equation, viscosity with
//!   switches and conductivity, kick–drift–kick leapfrog.
//! - [`simulation`] — the weakly compressible SPH solver that moves a scene in
//!   time, with diagnostics and checkpoints.
//! - [`studies`] — experiments: the report's kernel-accuracy study, the dam
//!   break's surge front against experiment.
//! - [`io`] and [`plot`] — snapshots (text, CSV, VTK), checkpoints, atomic
//!   files and safe run folders, PNG figures; [`limits`] the machine's memory
//!   and the bounds checked up front; [`simd`] the vector instructions the fast
//!   paths use.
//!
//! # Example: the density of a lattice
//!
//! ```
//! use sph::kernels::{Kernel, KernelKind, ScaledKernel};
//! use sph::neighbours::{Method, NeighbourSearch};
//! use sph::setup::BoxSetup;
//!
//! // 32 × 32 particles at cell centres of the periodic unit square, ρ₀ = 1.
//! let (domain, particles) = BoxSetup::new(32, 1.0).build::<2>().unwrap();
//! let h = 0.1; // support radius: 3.2 lattice spacings
//! let mut search = NeighbourSearch::new(Method::FASTEST, domain, h).unwrap();
//! search.update(&particles.position).unwrap();
//!
//! // ρ_i = Σ_j m_j W(|x_i − x_j|, H), the particle itself included.
//! let w = ScaledKernel::<_, 2>::new(KernelKind::WendlandC6, h);
//! let mut rho = particles.mass[0] * w.w(0.0);
//! search.for_each_neighbour(0, |j, _r_ij, r| rho += particles.mass[j] * w.w(r));
//! assert!((rho - 1.0).abs() < 5e-3);
//! ```
//!
//! The same sum over every particle, in parallel, is
//! [`physics::density::summation`]; the command-line tool `sph density` runs it
//! over kernels and radii and writes tables and plots.
//!
//! # Example: a simulation
//!
//! ```
//! use sph::scene::Scene;
//! use sph::simulation::Simulation;
//!
//! // Water at rest in a tank, one of the built-in scenes, for 10 ms.
//! let (scene, _text) = Scene::load("hydrostatic-2d").unwrap();
//! let mut sim = Simulation::<2>::from_scene(&scene).unwrap();
//! while sim.time < 0.01 {
//!     sim.step(0.01).unwrap();
//! }
//! // The weakly compressible fluid stays within 1% of its rest density.
//! assert!(sim.diagnostics().max_density_error < 0.01);
//! ```
//!
//! `sph run` does the same with frames, diagnostics and checkpoints.
#![warn(missing_docs)]

pub mod bodies;
pub mod comm;
pub mod decomposition;
pub mod domain;
pub mod engine;
pub mod exact;
pub mod fields;
pub mod gas;
pub mod geometry;
pub mod gravity;
pub mod integrate;
pub mod interrupt;
pub mod io;
pub mod kernels;
pub mod limits;
pub mod math;
pub mod neighbours;
pub mod particles;
pub mod physics;
pub mod plot;
pub mod run;
pub mod scene;
pub mod setup;
pub mod simd;
pub mod simulation;
pub mod studies;
pub mod surface;
