//! The physics of SPH: density estimates, equations of state and forces, one
//! method per file.

pub mod density;
