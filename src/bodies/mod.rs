//! Bodies in the fluid: walls that move by a prescribed motion ([`motion`],
//! [`Kinematic`]). Floating bodies are to come.

mod kinematic;
pub mod motion;

pub use kinematic::{Kinematic, owner_of};
