//! Reading and writing particles and results.
//!
//! - [`text`]: the human-readable snapshot of the report, a block per particle;
//! - [`csv`]: one particle per row, with a header;
//! - [`ply`]: binary PLY point clouds, for Blender, Houdini and MeshLab;
//! - `hdf5` (feature `hdf5`): HDF5 snapshots in the layout of SWIFT and
//!   GADGET, for h5py and swiftsimio;
//! - [`vtk`]: VTK XML files and `.pvd` series for ParaView;
//! - [`checkpoint`]: the whole state of a run, for restarts;
//! - [`input`]: input files read safely (regular files only, with a size limit);
//! - [`atomic`]: files that appear whole or not at all (a temporary, flushed
//!   to the disk, then a rename);
//! - [`run_folder`]: the folders commands write into, marked, locked and
//!   never taken from the user.
//!
//! Numbers are written in the shortest form that reads back to the same `f64`,
//! so a round trip loses nothing.

pub mod atomic;
pub mod checkpoint;
pub mod csv;
#[cfg(feature = "hdf5")]
pub mod hdf5;
pub mod input;
pub mod ply;
pub mod run_folder;
pub mod text;
pub mod vtk;

use crate::math::Vector;
use crate::particles::Particles;
use std::fmt::Write as _;
use std::path::Path;
use thiserror::Error;

/// A value that is not finite: every writer refuses it, so that no file of
/// sph holds a NaN or an infinity.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("particle {particle} has a non-finite {field} ({value}); sph writes finite values only")]
pub struct NonFinite {
    /// The field.
    pub field: String,
    /// The particle's index (its row).
    pub particle: usize,
    /// The value.
    pub value: f64,
}

/// Refuses a non-finite value of `values`, a field of `components` values
/// per particle.
pub fn finite_values(field: &str, values: &[f64], components: usize) -> Result<(), NonFinite> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => Err(NonFinite { field: field.to_string(), particle: k / components.max(1), value: values[k] }),
    }
}

/// Refuses particles with a non-finite mass, position, velocity, density,
/// pressure or `extra` value.
pub fn finite_particles<const D: usize>(p: &Particles<D>, extra: &[(&str, &[f64])]) -> Result<(), NonFinite> {
    finite_values("mass", &p.mass, 1)?;
    finite_values("density", &p.density, 1)?;
    finite_values("pressure", &p.pressure, 1)?;
    for (name, v) in [("position", &p.position), ("velocity", &p.velocity)] {
        if let Some(k) = v.iter().position(|x| !x.0.iter().all(|c| c.is_finite())) {
            let value = v[k].0.iter().copied().find(|c| !c.is_finite()).unwrap_or(f64::NAN);
            return Err(NonFinite { field: name.to_string(), particle: k, value });
        }
    }
    for (name, values) in extra {
        finite_values(name, values, 1)?;
    }
    Ok(())
}

/// A snapshot that cannot be read, with the place and what was expected.
#[derive(Debug, Error)]
pub enum SnapshotError {
    /// The file cannot be opened or read.
    #[error("cannot read {path}: {error}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        error: std::io::Error,
    },
    /// The content is malformed.
    #[error("{path}, line {line}: {message}")]
    Malformed {
        /// The file.
        path: String,
        /// The 1-based line number.
        line: usize,
        /// What was expected and what was found.
        message: String,
    },
    /// A binary file (HDF5) whose content is malformed.
    #[error("{path}: {message}")]
    Binary {
        /// The file.
        path: String,
        /// What was expected and what was found.
        message: String,
    },
    /// The content is well formed but does not fit the request.
    #[error("{path}: {message}")]
    Mismatch {
        /// The file.
        path: String,
        /// What does not fit.
        message: String,
    },
}

/// One particle as read from a file, before its dimension is checked.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Record {
    /// The stable id, if the file gives one.
    pub id: Option<u64>,
    /// The mass, if given.
    pub mass: Option<f64>,
    /// The position (1 to 3 components).
    pub position: Vec<f64>,
    /// The velocity, if given.
    pub velocity: Option<Vec<f64>>,
    /// The density, if given.
    pub density: Option<f64>,
    /// The pressure, if given.
    pub pressure: Option<f64>,
}

/// Particles read from a file, of a dimension known only at run time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Snapshot {
    /// The dimension: the number of position components.
    pub dimension: usize,
    /// The particles, in file order.
    pub records: Vec<Record>,
    /// Where they came from, for messages.
    pub source: String,
}

impl Snapshot {
    /// Reads a PLY snapshot (`.ply`), an HDF5 snapshot (`.hdf5`, `.h5`;
    /// feature `hdf5`), a CSV snapshot (`.csv`, or a first data line with
    /// commas) or a text snapshot.
    pub fn read(path: &Path) -> Result<Self, SnapshotError> {
        let name = path.display().to_string();
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("hdf5") || e.eq_ignore_ascii_case("h5")) {
            #[cfg(feature = "hdf5")]
            return hdf5::read(path);
            #[cfg(not(feature = "hdf5"))]
            return Err(SnapshotError::Binary {
                path: name,
                message: "an HDF5 snapshot: this sph was built without HDF5; build it with `--features hdf5`".into(),
            });
        }
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("ply")) {
            let bytes = input::read_bytes(path, "the snapshot", input::DATA_LIMIT)
                .map_err(|e| SnapshotError::Io { path: name.clone(), error: e.into_io() })?;
            return ply::parse(&bytes, &name);
        }
        let content = input::read_text_up_to(path, "the snapshot", input::DATA_LIMIT)
            .map_err(|e| SnapshotError::Io { path: name.clone(), error: e.into_io() })?;
        let is_csv = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"))
            || content
                .lines()
                .map(str::trim)
                .find(|l| !l.is_empty() && !l.starts_with('#'))
                .is_some_and(|l| l.contains(','));
        if is_csv { csv::parse(&content, &name) } else { text::parse(&content, &name) }
    }

    /// The particles as a set of dimension `D`; missing fields are zero, except
    /// ids (the file order) and masses (`default_mass`).
    pub fn into_particles<const D: usize>(self, default_mass: f64) -> Result<Particles<D>, SnapshotError> {
        if self.dimension != D {
            return Err(SnapshotError::Mismatch {
                path: self.source,
                message: format!("the file holds {}D positions, but {D}D was asked for", self.dimension),
            });
        }
        let mut particles = Particles::with_capacity(self.records.len());
        for (k, r) in self.records.into_iter().enumerate() {
            let vector = |v: &[f64]| Vector::<D>::from_fn(|c| v[c]);
            particles.push(crate::particles::Particle {
                id: r.id.unwrap_or(k as u64),
                mass: r.mass.unwrap_or(default_mass),
                position: vector(&r.position),
                velocity: r.velocity.as_deref().map(vector).unwrap_or_default(),
                density: r.density.unwrap_or(0.0),
                pressure: r.pressure.unwrap_or(0.0),
            });
        }
        Ok(particles)
    }
}

/// Appends `x` in the shortest form that parses back to the same value:
/// plain decimals for moderate magnitudes, scientific notation otherwise.
pub fn push_f64(out: &mut String, x: f64) {
    let a = x.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) || !x.is_finite() {
        let _ = write!(out, "{x}");
    } else {
        let _ = write!(out, "{x:e}");
    }
}

/// `x` formatted by [`push_f64`].
pub fn format_f64(x: f64) -> String {
    let mut s = String::new();
    push_f64(&mut s, x);
    s
}

/// Parses a finite number, with a message naming what was expected.
pub(crate) fn parse_f64(field: &str, what: &str) -> Result<f64, String> {
    match field.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("{what}: expected a finite number, found `{}`", excerpt(field.trim()))),
    }
}

/// Parses a particle id.
pub(crate) fn parse_id(field: &str, what: &str) -> Result<u64, String> {
    field
        .trim()
        .parse::<u64>()
        .map_err(|_| format!("{what}: expected a non-negative integer, found `{}`", excerpt(field.trim())))
}

/// At most 40 characters of a file's text for a message, control characters
/// replaced: a malformed file may hold very long lines, or secrets.
pub(crate) fn excerpt(text: &str) -> String {
    excerpt_of(text, 40)
}

/// At most `max` characters of `s`, control characters shown as `�`, with `…` if cut.
pub(crate) fn excerpt_of(s: &str, max: usize) -> String {
    let clean: String = s.chars().map(|c| if c.is_control() { '\u{fffd}' } else { c }).collect();
    if clean.chars().count() <= max { clean } else { clean.chars().take(max).collect::<String>() + "…" }
}

/// The coordinate names of the components.
pub const AXES: [&str; 3] = ["x", "y", "z"];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_exactly() {
        for x in
            [0.0, -0.0, 1.0, 0.1, 1.0 / 3.0, 1e-300, 5e-324, 1.7976931348623157e308, -2.5e-7, 123456.789, f64::EPSILON]
        {
            let s = format_f64(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{x} -> {s}");
        }
        assert_eq!(format_f64(0.5), "0.5");
        assert_eq!(format_f64(1e-7), "1e-7");
    }
}
