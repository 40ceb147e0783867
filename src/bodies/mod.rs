//! Bodies in the fluid: walls that move by a prescribed motion ([`motion`]).
//! Floating bodies, their forces and their place in scenes are to come.

pub mod motion;
