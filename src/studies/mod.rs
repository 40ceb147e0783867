//! Experiments built on the library.
//!
//! - [`kernel_accuracy`]: the report's study of summation-density accuracy
//!   against kernel and support radius;
//! - [`biesel1951`]: the waves of a piston wave maker, and a gauge record's
//!   height and period;
//! - [`dam_break`]: the surge front of a collapsing column against experiment,
//!   the layer walls slow, and fluid clinging to walls;
//! - [`hydrostatic`]: the pressure of water at rest against `ρ₀ g d`;
//! - [`taylor_green`]: the decay of the Taylor–Green vortex;
//! - [`poiseuille`]: the viscosity fitted to a Poiseuille profile;
//! - [`channel`]: a channel's profile from an inlet against Poiseuille flow.
//!
//! The gas problems (their initial conditions and measures against the
//! exact answer) live with the gas scheme, in [`crate::gas::problems`].

pub mod biesel1951;
pub mod channel;
pub mod dam_break;
pub mod hydrostatic;
pub mod kernel_accuracy;
pub mod poiseuille;
pub mod taylor_green;
