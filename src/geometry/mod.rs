//! Geometry beyond boxes: closed boundary meshes, triangles in 3D and
//! polylines (segments) in 2D, read from OBJ and STL files or given as
//! points, with the queries a scene needs to fill a volume with fluid or
//! sample a wall into particles.
//!
//! A [`Mesh<D>`] is a list of vertices and of faces of `D` vertices each: a
//! triangle in 3D, a segment in 2D. Its faces are oriented (counter-clockwise
//! seen from outside in 3D, counter-clockwise around the inside in 2D; a mesh
//! given inside out is turned). The queries:
//! - **inside or out**: the generalised winding number ([`jacobson2013`]),
//!   the sum of the solid angles (3D) or angles (2D) the faces subtend, over
//!   the full angle: 1 inside a closed surface, 0 outside, ½ on it, and a
//!   smooth, still usable answer near small cracks;
//! - **distance and normal**: the closest point on the nearest face
//!   ([`ericson2005`]), found among the faces binned near the point
//!   ([`FaceBins`]), with the face's outward normal.
//!
//! [`fill`] turns these into particles: lattice points inside a volume (the
//! fluid), or within a depth of a surface on its solid side (wall layers, with
//! normals and depths). [`MassProperties`] gives a closed mesh's volume,
//! centre of mass and inertia, for floating bodies.

pub mod ericson2005;
pub mod fill;
pub mod jacobson2013;
mod mass_properties;
mod mesh;
mod read;

pub use mass_properties::MassProperties;
pub use mesh::{Closest, FaceBins, Mesh, Transform};
pub use read::{parse_mesh, read_mesh};

use thiserror::Error;

/// Why a mesh cannot be used, naming the file (or `points`) and the reason.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MeshError {
    /// The file cannot be read or parsed.
    #[error("mesh {source_name}: {why}")]
    Read {
        /// The file.
        source_name: String,
        /// What went wrong.
        why: String,
    },
    /// The mesh has no faces.
    #[error("mesh {0}: it has no faces")]
    Empty(String),
    /// A vertex is NaN or infinite.
    #[error("mesh {source_name}: vertex {vertex} is not finite ({value:?})")]
    NotFinite {
        /// The file.
        source_name: String,
        /// The vertex index.
        vertex: usize,
        /// Its coordinates.
        value: Vec<f64>,
    },
    /// A face names a vertex that does not exist, or repeats one.
    #[error("mesh {source_name}: face {face} {why}")]
    BadFace {
        /// The file.
        source_name: String,
        /// The face index.
        face: usize,
        /// What is wrong with it.
        why: String,
    },
    /// The surface is not closed, or not consistently oriented.
    #[error(
        "mesh {source_name}: it is not closed: {open} {ridge} on one face only and {misfit} shared by other than two faces in opposite directions{example}; a volume or a wall needs a closed, consistently oriented surface"
    )]
    Open {
        /// The file.
        source_name: String,
        /// What a ridge is in this dimension: "edges" (3D) or "points" (2D).
        ridge: &'static str,
        /// Ridges on one face only (holes).
        open: usize,
        /// Ridges shared by more than two faces, or twice in the same direction.
        misfit: usize,
        /// The first such ridge, as text.
        example: String,
    },
    /// A transform's value is not allowed.
    #[error("mesh {source_name}: {why}")]
    Transform {
        /// The file.
        source_name: String,
        /// What is wrong.
        why: String,
    },
}
