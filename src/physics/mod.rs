//! The physics of SPH: density estimates, equations of state and forces, one
//! method per file named after its paper.
//!
//! - [`density`]: summation density (the report's);
//! - [`continuity`]: the continuity equation;
//! - [`eos`]: equations of state;
//! - [`pressure`], [`viscosity`]: pair forces, chosen by name;
//! - [`gravity`]: the body force;
//! - [`molteni_colagrossi2009`]: δ-SPH density diffusion;
//! - [`xsph`]: XSPH velocity smoothing;
//! - [`lind2012`]: particle shifting;
//! - [`adami2012`]: the wall boundary condition;
//! - [`springel_hernquist2002`]: adaptive smoothing lengths with grad-h terms;
//! - [`pair`]: the pair quantities the terms share.

pub mod adami2012;
pub mod continuity;
pub mod density;
pub mod eos;
pub mod gravity;
pub mod lind2012;
pub mod molteni_colagrossi2009;
pub mod pair;
pub mod pressure;
pub mod springel_hernquist2002;
pub mod viscosity;
pub mod xsph;

#[cfg(test)]
pub(crate) mod test_support;
