//! `sph`: Smoothed Particle Hydrodynamics.
#![warn(missing_docs)]

pub mod domain;
pub mod kernels;
pub mod math;
pub mod particles;
