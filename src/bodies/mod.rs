//! Bodies in the fluid: walls that stay, move by a prescribed motion
//! ([`motion`]) or float ([`rigid`]), each with the load the fluid puts on it
//! ([`Body`]).

mod body;
pub mod motion;
pub mod quaternion;
pub mod rigid;

pub use body::{Body, BodyKind, Frame, owner_of};
pub use rigid::{Fixed, Load, Rigid};
