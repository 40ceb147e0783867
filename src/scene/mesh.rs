//! A scene's meshes and motion tables: the shipped meshes, the files a scene
//! names (relative to the scene file), and the checks of their keys.
//!
//! A scene loaded from a file has its relative `file` keys made absolute
//! when it is loaded, so that the text a run keeps (in
//! its folder and its checkpoints) finds them from anywhere. A relative name
//! that is one of the shipped meshes ([`SHIPPED`]) is that mesh, so the
//! built-in scenes need no files.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

use super::{FloatingConfig, MeshConfig, MotionConfig, PlaneConfig, RotateConfig, Scale};
use crate::bodies::motion::{Motion, Series};
use crate::geometry::{Mesh, MeshError, Transform, parse_mesh};
use crate::math::Vector;
use std::path::Path;

/// The meshes in the repository's `scenes/meshes/`, by the name a scene
/// gives them.
pub const SHIPPED: &[(&str, &[u8])] = &[
    ("meshes/cylinder-tank.obj", include_bytes!("../../scenes/meshes/cylinder-tank.obj")),
    ("meshes/spheric-obstacle.obj", include_bytes!("../../scenes/meshes/spheric-obstacle.obj")),
];

/// The bytes of a scene's file: a shipped mesh by its relative name, or the
/// file (relative names from the working directory).
fn read_file(name: &str) -> Result<Vec<u8>, String> {
    if let Some((_, bytes)) = SHIPPED.iter().find(|s| s.0 == name) {
        return Ok(bytes.to_vec());
    }
    crate::io::input::read_bytes(Path::new(name), "the file", crate::io::input::DATA_LIMIT)
        .map_err(|e| format!("cannot read {name}: {}", e.into_io()))
}

fn vector<const D: usize>(v: &[f64]) -> Vector<D> {
    Vector::from_fn(|k| v.get(k).copied().unwrap_or(0.0))
}

fn axis3(axis: &Option<Vec<f64>>) -> [f64; 3] {
    match axis.as_deref() {
        Some([x, y, z]) => [*x, *y, *z],
        _ => [0.0, 0.0, 1.0],
    }
}

impl MeshConfig {
    /// The closed mesh, read and placed. Errors name the file (or `points`)
    /// and the reason.
    pub fn load<const D: usize>(&self, key: &str) -> Result<Mesh<D>, MeshError> {
        let raw = match (&self.file, &self.points) {
            (Some(file), _) => {
                let bytes = read_file(file).map_err(|why| MeshError::Read { source_name: file.clone(), why })?;
                let mesh = parse_mesh(file, &bytes)?;
                if D != 3 {
                    return Err(MeshError::Read {
                        source_name: file.clone(),
                        why: format!("a triangle mesh is a 3D boundary; in {D}D give `{key}.points`"),
                    });
                }
                let vertices = mesh.vertices.iter().map(|v| vector::<D>(&v.0)).collect();
                let faces = mesh.faces.iter().map(|f| std::array::from_fn(|k| f[k])).collect();
                Mesh::new(file, vertices, faces)?
            }
            (None, Some(points)) => {
                Mesh::polygon(&format!("{key}.points"), points.iter().map(|p| vector(p)).collect())?
            }
            (None, None) => return Err(MeshError::Empty(key.to_string())),
        };
        let scale = match &self.scale {
            None => Vector::splat(1.0),
            Some(Scale::Uniform(s)) => Vector::splat(*s),
            Some(Scale::PerAxis(s)) => vector(s),
        };
        let (axis, degrees) = match &self.rotate {
            Some(RotateConfig { axis, degrees }) => (axis3(axis), *degrees),
            None => ([0.0, 0.0, 1.0], 0.0),
        };
        let translate = self.translate.as_deref().map(vector).unwrap_or_default();
        raw.transformed(&Transform { scale, axis, degrees, translate })
    }

    /// Checks the keys' shapes for a `d`-dimensional scene.
    pub(super) fn validate(&self, key: &str, d: usize) -> Result<(), (String, String)> {
        let fail = |k: &str, m: String| Err((format!("{key}.{k}"), m));
        match (&self.file, &self.points) {
            (Some(_), Some(_)) => return fail("points", "give `file` or `points`, not both".into()),
            (None, None) => {
                return fail("file", "a mesh needs `file` (an .obj or .stl, 3D) or `points` (a polygon, 2D)".into());
            }
            (Some(_), None) if d != 3 => {
                return fail("file", format!("mesh files are 3D boundaries; in {d}D give `points`, a polygon"));
            }
            (None, Some(_)) if d != 2 => {
                return fail("points", format!("`points` is a 2D polygon; in {d}D give `file`, a triangle mesh"));
            }
            (None, Some(points)) => {
                if points.len() < 3 {
                    return fail("points", format!("a polygon needs 3 corners at least, got {}", points.len()));
                }
                for (i, p) in points.iter().enumerate() {
                    super::vector(&format!("{key}.points[{i}]"), p, d)?;
                }
            }
            (Some(_), None) => {}
        }
        match &self.scale {
            Some(Scale::PerAxis(s)) => {
                super::vector(&format!("{key}.scale"), s, d)?;
                if let Some(k) = s.iter().position(|&x| x <= 0.0) {
                    return fail("scale", format!("must be > 0 on every axis; axis {k}: {}", s[k]));
                }
            }
            Some(Scale::Uniform(s)) => super::positive(&format!("{key}.scale"), *s)?,
            None => {}
        }
        if let Some(r) = &self.rotate {
            super::finite(&format!("{key}.rotate.degrees"), r.degrees)?;
            axis_key(&format!("{key}.rotate.axis"), &r.axis, d)?;
        }
        if let Some(t) = &self.translate {
            super::vector(&format!("{key}.translate"), t, d)?;
        }
        Ok(())
    }
}

/// An axis key: three finite components, not all zero, in 3D; absent in 2D.
fn axis_key(key: &str, axis: &Option<Vec<f64>>, d: usize) -> Result<(), (String, String)> {
    match (axis, d) {
        (None, 2) => Ok(()),
        (Some(_), 2) => Err((key.into(), "in 2D rotations are about z: leave the axis out".into())),
        (None, _) => Err((key.into(), "a 3D rotation needs an axis, e.g. [0.0, 0.0, 1.0]".into())),
        (Some(a), _) => {
            super::vector(key, a, 3)?;
            if a.iter().all(|&x| x == 0.0) {
                return Err((key.into(), "the axis must not be zero".into()));
            }
            Ok(())
        }
    }
}

impl PlaneConfig {
    /// Checks the keys' shapes.
    pub(super) fn validate(&self, key: &str, d: usize) -> Result<(), (String, String)> {
        super::vector(&format!("{key}.point"), &self.point, d)?;
        super::vector(&format!("{key}.normal"), &self.normal, d)?;
        if self.normal.iter().all(|&x| x == 0.0) {
            return Err((format!("{key}.normal"), "the normal must not be zero".into()));
        }
        Ok(())
    }

    /// Whether `x` is on the side the normal points away from (or on the plane).
    pub fn below<const D: usize>(&self, x: Vector<D>) -> bool {
        (x - vector(&self.point)).dot(vector(&self.normal)) <= 0.0
    }
}

impl MotionConfig {
    /// Checks the keys' shapes and ranges.
    pub(super) fn validate(&self, key: &str, d: usize) -> Result<(), (String, String)> {
        let k = |name: &str| format!("{key}.{name}");
        if d == 1 {
            return Err((key.into(), "moving walls need 2 or 3 dimensions".into()));
        }
        match self {
            MotionConfig::Translation { velocity } => super::vector(&k("velocity"), velocity, d),
            MotionConfig::Piston { direction, stroke, period } => {
                super::vector(&k("direction"), direction, d)?;
                if direction.iter().all(|&x| x == 0.0) {
                    return Err((k("direction"), "the direction must not be zero".into()));
                }
                super::non_negative(&k("stroke"), *stroke)?;
                super::positive(&k("period"), *period)
            }
            MotionConfig::Flap { hinge, axis, amplitude, period } => {
                super::vector(&k("hinge"), hinge, d)?;
                axis_key(&k("axis"), axis, d)?;
                super::finite(&k("amplitude"), *amplitude)?;
                super::positive(&k("period"), *period)
            }
            MotionConfig::Rotation { centre, axis, omega } => {
                super::vector(&k("centre"), centre, d)?;
                axis_key(&k("axis"), axis, d)?;
                super::finite(&k("omega"), *omega)
            }
            MotionConfig::Series { pivot, axis, .. } => {
                if let Some(p) = pivot {
                    super::vector(&k("pivot"), p, d)?;
                }
                axis_key(&k("axis"), axis, d)
            }
        }
    }

    /// The motion, its table read for a series.
    pub fn load<const D: usize>(&self) -> Result<Motion<D>, String> {
        Ok(match self {
            MotionConfig::Translation { velocity } => Motion::Translation { velocity: vector(velocity) },
            MotionConfig::Piston { direction, stroke, period } => {
                let e = vector::<D>(direction);
                Motion::Piston { direction: e / e.norm(), stroke: *stroke, period: *period }
            }
            MotionConfig::Flap { hinge, axis, amplitude, period } => {
                Motion::Flap { hinge: vector(hinge), axis: axis3(axis), amplitude_degrees: *amplitude, period: *period }
            }
            MotionConfig::Rotation { centre, axis, omega } => {
                Motion::Rotation { centre: vector(centre), axis: axis3(axis), omega: *omega }
            }
            MotionConfig::Series { file, pivot, axis } => {
                let bytes = read_file(file)?;
                let text = String::from_utf8(bytes).map_err(|_| format!("motion table {file}: not UTF-8 text"))?;
                let pivot = pivot.as_deref().map(vector).unwrap_or_default();
                Motion::Series(Series::parse(&text, file, pivot, axis3(axis)).map_err(|e| e.to_string())?)
            }
        })
    }
}

impl FloatingConfig {
    /// Checks the mass (one of `density`, `mass`, > 0) and the fixed axes.
    pub(super) fn validate(&self, key: &str, d: usize) -> Result<(), (String, String)> {
        let k = |name: &str| format!("{key}.{name}");
        if d == 1 {
            return Err((key.into(), "floating bodies need 2 or 3 dimensions".into()));
        }
        match (self.density, self.mass) {
            (Some(rho), None) => super::positive(&k("density"), rho)?,
            (None, Some(m)) => super::positive(&k("mass"), m)?,
            _ => return Err((key.into(), "give its `density` (kg/m³) or its `mass` (kg), one of them".into())),
        }
        self.fixed_axes(d).map(|_| ()).map_err(|why| (k("fixed"), why))
    }

    /// The fixed degrees of freedom, from the names `x`, `y`, `z`, `rx`,
    /// `ry`, `rz` (in 2D `x`, `y`, `rz`).
    pub fn fixed_axes(&self, d: usize) -> Result<crate::bodies::Fixed, String> {
        let mut fixed = crate::bodies::Fixed::default();
        let allowed: &[&str] = if d == 2 { &["x", "y", "rz"] } else { &["x", "y", "z", "rx", "ry", "rz"] };
        for name in &self.fixed {
            let slot = match name.as_str() {
                n if !allowed.contains(&n) => None,
                "x" => Some(&mut fixed.translation[0]),
                "y" => Some(&mut fixed.translation[1]),
                "z" => Some(&mut fixed.translation[2]),
                "rx" => Some(&mut fixed.rotation[0]),
                "ry" => Some(&mut fixed.rotation[1]),
                _ => Some(&mut fixed.rotation[2]),
            };
            match slot {
                Some(s) => *s = true,
                None => return Err(format!("`{name}` is no axis of a {d}D body; expected {}", allowed.join(", "))),
            }
        }
        Ok(fixed)
    }
}

/// A file name from the command line (`--set …file=NAME`): absolute from the
/// working directory, unless it is absolute or a shipped mesh not found there.
pub(super) fn from_working_directory(name: &str) -> String {
    let path = Path::new(name);
    let here = std::env::current_dir().map(|c| c.join(path)).unwrap_or_else(|_| path.to_path_buf());
    let shipped = SHIPPED.iter().any(|s| s.0 == name) && !here.is_file();
    if path.is_absolute() || shipped { name.to_string() } else { here.display().to_string() }
}

/// The scene text with every relative `file` of `[[fluid]]`, `[[wall]]`
/// meshes and wall motions made absolute from `directory` (the scene file's
/// folder; the name of a shipped mesh not beside the scene is kept). The text is returned
/// unchanged when it names no such file.
pub(super) fn absolute_files(text: &str, directory: &Path) -> String {
    let Ok(mut table) = text.parse::<toml::Table>() else { return text.to_string() };
    let base = if directory.is_absolute() {
        directory.to_path_buf()
    } else {
        std::env::current_dir().map(|c| c.join(directory)).unwrap_or_else(|_| directory.to_path_buf())
    };
    let mut changed = false;
    let mut fix = |value: &mut toml::Value| {
        if let toml::Value::String(name) = value {
            let path = base.join(name.as_str());
            let shipped = SHIPPED.iter().any(|s| s.0 == name) && !path.is_file();
            if !(Path::new(name.as_str()).is_absolute() || shipped) {
                *name = path.display().to_string();
                changed = true;
            }
        }
    };
    for list in ["fluid", "wall"] {
        let Some(toml::Value::Array(items)) = table.get_mut(list) else { continue };
        for item in items.iter_mut() {
            for sub in ["mesh", "motion"] {
                if let Some(file) = item.get_mut(sub).and_then(|m| m.get_mut("file")) {
                    fix(file);
                }
            }
        }
    }
    if !changed {
        return text.to_string();
    }
    toml::to_string(&table).unwrap_or_else(|_| text.to_string())
}
