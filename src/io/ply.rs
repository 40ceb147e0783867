//! Particles as PLY point clouds (Turk 1994), for Blender, Houdini and
//! MeshLab: binary little-endian, one `vertex` element per particle.
//!
//! ```text
//! ply
//! format binary_little_endian 1.0
//! comment sph particles, dimension 2
//! element vertex 1024
//! property double x
//! property double y
//! property double z
//! property double vx
//! property double vy
//! property double vz
//! property double density
//! property double pressure
//! property double mass
//! property double id
//! end_header
//! ```
//!
//! Every value is an `f64`, so a round trip loses nothing; the id too (exact
//! below 2⁵³), as PLY has no 64-bit integer type. 2D particles lie at
//! `z = 0` with `vz = 0`, and the `dimension` comment tells the reader so.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

use super::{AXES, NonFinite, Record, Snapshot, SnapshotError, finite_particles};
use crate::particles::Particles;

/// The properties of a vertex, in file order.
const PROPERTIES: [&str; 10] = ["x", "y", "z", "vx", "vy", "vz", "density", "pressure", "mass", "id"];

/// The particles as a binary PLY file.
pub fn to_bytes<const D: usize>(particles: &Particles<D>) -> Result<Vec<u8>, NonFinite> {
    to_bytes_with(particles, &[])
}

/// [`to_bytes`] with `extra` named properties of per-particle values after
/// the others (`wall`, a gas's `internal_energy`, `smoothing_length`); a
/// non-finite value is refused.
pub fn to_bytes_with<const D: usize>(particles: &Particles<D>, extra: &[(&str, &[f64])]) -> Result<Vec<u8>, NonFinite> {
    finite_particles(particles, extra)?;
    let mut header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment sph particles, dimension {D}\nelement vertex {}\n",
        particles.len()
    );
    for name in PROPERTIES.into_iter().chain(extra.iter().map(|e| e.0)) {
        header.push_str(&format!("property double {name}\n"));
    }
    header.push_str("end_header\n");
    let mut out = header.into_bytes();
    out.reserve(particles.len() * (PROPERTIES.len() + extra.len()) * 8);
    for i in 0..particles.len() {
        let padded = |v: &[f64; D]| -> [f64; 3] { std::array::from_fn(|k| if k < D { v[k] } else { 0.0 }) };
        let named = [particles.density[i], particles.pressure[i], particles.mass[i], particles.id[i] as f64];
        let values = padded(&particles.position[i].0)
            .into_iter()
            .chain(padded(&particles.velocity[i].0))
            .chain(named)
            .chain(extra.iter().map(|e| e.1[i]));
        for v in values {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    Ok(out)
}

/// Parses a PLY file of `vertex` elements with `double` or `float`
/// properties, binary little-endian or ASCII; `source` names it in messages.
/// `x`, `y` and `z` are required; `vx`…, `density`, `pressure`, `mass` and `id`
/// are read where present.
pub fn parse(bytes: &[u8], source: &str) -> Result<Snapshot, SnapshotError> {
    let malformed = |line: usize, message: String| SnapshotError::Malformed { path: source.to_string(), line, message };
    let Some(end) = find(bytes, b"end_header\n") else {
        return Err(malformed(1, "expected a PLY header ending in `end_header`, found none".into()));
    };
    let header = std::str::from_utf8(&bytes[..end]).map_err(|_| malformed(1, "the header is not text".into()))?;
    let body = &bytes[end + b"end_header\n".len()..];
    let mut lines = header.lines().enumerate().map(|(k, l)| (k + 1, l.trim()));
    if lines.next().map(|l| l.1) != Some("ply") {
        return Err(malformed(1, "expected `ply` on the first line".into()));
    }
    let (mut binary, mut count, mut dimension) = (None, None, 3);
    let mut properties: Vec<(String, usize)> = Vec::new();
    for (line, text) in lines {
        let words: Vec<&str> = text.split_whitespace().collect();
        match words.as_slice() {
            ["format", "binary_little_endian", _] => binary = Some(true),
            ["format", "ascii", _] => binary = Some(false),
            ["format", other, _] => {
                return Err(malformed(
                    line,
                    format!("format `{other}` is not read; expected binary_little_endian or ascii"),
                ));
            }
            ["comment", "sph", "particles,", "dimension", d] => {
                dimension = d
                    .parse()
                    .ok()
                    .filter(|d| (1..=3).contains(d))
                    .ok_or_else(|| malformed(line, format!("dimension `{d}`, expected 1, 2 or 3")))?;
            }
            ["comment", ..] | ["obj_info", ..] => {}
            ["element", "vertex", n] => {
                count = Some(
                    n.parse::<usize>()
                        .map_err(|_| malformed(line, format!("vertex count `{n}` is not a whole number")))?,
                );
            }
            ["element", other, _] => return Err(malformed(line, format!("element `{other}`: only vertices are read"))),
            ["property", kind, name] => {
                let size = match *kind {
                    "double" | "float64" => 8,
                    "float" | "float32" => 4,
                    other => {
                        return Err(malformed(
                            line,
                            format!("property `{name}` of type `{other}`; expected double or float"),
                        ));
                    }
                };
                if properties.iter().any(|p| p.0 == *name) {
                    return Err(malformed(line, format!("property `{name}` appears twice")));
                }
                properties.push((name.to_string(), size));
            }
            _ => return Err(malformed(line, format!("unexpected header line `{text}`"))),
        }
    }
    let (Some(binary), Some(count)) = (binary, count) else {
        return Err(malformed(1, "the header names no format or no vertex element".into()));
    };
    let column = |name: &str| properties.iter().position(|p| p.0 == name);
    let axes: Vec<usize> = AXES.iter().filter_map(|a| column(a)).collect();
    if axes.len() != 3 {
        return Err(malformed(1, "expected properties x, y and z".into()));
    }
    // Lines are counted from the header's: `end_header` is on line `end_line`.
    let end_line = header.lines().count() + 1;
    let rows = if binary {
        binary_rows(body, count, &properties).map_err(|message| malformed(end_line, message))?
    } else {
        ascii_rows(body, count, properties.len()).map_err(|(k, message)| malformed(end_line + k, message))?
    };
    if rows.is_empty() {
        return Err(malformed(end_line, "the file holds no vertices".into()));
    }
    if let Some(k) = rows.iter().position(|row| axes[..dimension].iter().any(|&c| !row[c].is_finite())) {
        let line = if binary { end_line } else { end_line + 1 + k };
        return Err(malformed(line, format!("vertex {k} has a position that is not finite")));
    }
    let velocity: Option<Vec<usize>> = ["vx", "vy", "vz"].iter().map(|v| column(v)).collect();
    let records = rows
        .iter()
        .map(|row| Record {
            id: column("id").map(|c| row[c] as u64),
            mass: column("mass").map(|c| row[c]),
            position: axes[..dimension].iter().map(|&c| row[c]).collect(),
            velocity: velocity.as_ref().map(|v| v[..dimension].iter().map(|&c| row[c]).collect()),
            density: column("density").map(|c| row[c]),
            pressure: column("pressure").map(|c| row[c]),
        })
        .collect();
    Ok(Snapshot { dimension, records, source: source.to_string() })
}

/// The first place `needle` starts in `haystack`.
fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

/// `count` rows of little-endian values of the properties' sizes.
fn binary_rows(body: &[u8], count: usize, properties: &[(String, usize)]) -> Result<Vec<Vec<f64>>, String> {
    let width: usize = properties.iter().map(|p| p.1).sum();
    let need = count.checked_mul(width).filter(|&n| n <= body.len());
    let Some(need) = need else {
        return Err(format!("{count} vertices of {width} bytes each, the file holds {} bytes", body.len()));
    };
    if body.len() > need {
        return Err(format!(
            "{} bytes follow the {count} vertices of {width} bytes each that the header announces",
            body.len() - need
        ));
    }
    Ok(body
        .chunks_exact(width)
        .take(count)
        .map(|row| {
            let mut at = 0;
            properties
                .iter()
                .map(|&(_, size)| {
                    let bytes = &row[at..at + size];
                    at += size;
                    match size {
                        8 => f64::from_le_bytes(std::array::from_fn(|k| bytes[k])),
                        _ => f32::from_le_bytes(std::array::from_fn(|k| bytes[k])) as f64,
                    }
                })
                .collect()
        })
        .collect())
}

/// `count` rows of `columns` numbers in text; an error with the line of it
/// counted from `end_header` (1 for the first line after it).
fn ascii_rows(body: &[u8], count: usize, columns: usize) -> Result<Vec<Vec<f64>>, (usize, String)> {
    let text = std::str::from_utf8(body).map_err(|_| (1, "the ASCII body is not text".to_string()))?;
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(count.min(1 << 20));
    for (line, l) in text.lines().enumerate().map(|(k, l)| (k + 1, l)).filter(|(_, l)| !l.trim().is_empty()) {
        if rows.len() == count {
            return Err((
                line,
                format!("data follows the {count} vertices the header announces: `{}`", super::excerpt(l)),
            ));
        }
        let row: Result<Vec<f64>, _> = l.split_whitespace().map(str::parse::<f64>).collect();
        match row {
            Ok(row) if row.len() == columns => rows.push(row),
            _ => {
                let k = rows.len();
                return Err((line, format!("vertex {k}: expected {columns} numbers, found `{}`", super::excerpt(l))));
            }
        }
    }
    if rows.len() < count {
        return Err((text.lines().count().max(1), format!("{count} vertices announced, {} found", rows.len())));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vector;
    use crate::particles::Particle;

    fn particles<const D: usize>() -> Particles<D> {
        let mut p = Particles::with_capacity(3);
        for k in 0..3u64 {
            let x = k as f64 * 0.1 + 1.0 / 3.0;
            p.push(Particle {
                id: 1000 + k,
                mass: 1e-3 * (k + 1) as f64,
                position: Vector::from_fn(|c| x + c as f64 * 1e-17),
                velocity: Vector::from_fn(|c| -x * (c + 1) as f64),
                density: 1000.0 + x,
                pressure: -2.5e-7 * x,
            });
        }
        p
    }

    /// What is written reads back to the same bits, in 2D and 3D, with an
    /// extra property after the others.
    #[test]
    fn particles_read_back_exactly() {
        fn check<const D: usize>() {
            let p = particles::<D>();
            let bytes = to_bytes_with(&p, &[("wall", &[0.0, 1.0, 0.0])]).unwrap();
            let back = parse(&bytes, "test.ply").unwrap().into_particles::<D>(0.0).unwrap();
            assert!(back == p, "{D}D: {back:?}");
        }
        check::<2>();
        check::<3>();
    }

    /// The header is what Blender's and MeshLab's readers expect, and 2D
    /// particles lie at z = 0.
    #[test]
    fn the_header_announces_every_vertex_and_property() {
        let bytes = to_bytes(&particles::<2>()).unwrap();
        let end = find(&bytes, b"end_header\n").unwrap() + "end_header\n".len();
        let header = std::str::from_utf8(&bytes[..end]).unwrap();
        assert!(header.starts_with("ply\nformat binary_little_endian 1.0\n"), "{header}");
        assert!(header.contains("element vertex 3\n"));
        assert_eq!(header.matches("property double ").count(), 10);
        assert_eq!(bytes.len() - end, 3 * 10 * 8);
        let z = f64::from_le_bytes(std::array::from_fn(|k| bytes[end + 16 + k]));
        assert_eq!(z, 0.0);
    }

    /// An ASCII file with float properties and no velocities is read.
    #[test]
    fn ascii_files_with_fewer_properties_are_read() {
        let text = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 1 2\n3 4 5\n";
        let s = parse(text.as_bytes(), "a.ply").unwrap();
        assert_eq!(s.dimension, 3);
        assert_eq!(s.records[1].position, vec![3.0, 4.0, 5.0]);
        assert_eq!(s.records[0].velocity, None);
    }

    /// Malformed files are refused with the reason.
    #[test]
    fn malformed_files_are_refused_with_the_reason() {
        let refused = |bytes: &[u8], why: &str| {
            let error = parse(bytes, "bad.ply").unwrap_err().to_string();
            assert!(error.contains("bad.ply") && error.contains(why), "{error}");
        };
        refused(b"ply\nformat ascii 1.0\n", "end_header");
        refused(b"obj\nend_header\n", "`ply`");
        refused(b"ply\nformat binary_big_endian 1.0\nelement vertex 0\nend_header\n", "binary_big_endian");
        refused(b"ply\nformat ascii 1.0\nelement face 1\nend_header\n", "only vertices");
        refused(
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 1\n",
            "x, y and z",
        );
        let mut short = to_bytes(&particles::<3>()).unwrap();
        short.truncate(short.len() - 1);
        refused(&short, "bytes");
        refused(b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 1 2\n", "2 vertices announced");
        let xyz = "ply\nformat ascii 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
        refused(xyz.replace("{n}", "0").as_bytes(), "no vertices");
        refused((xyz.replace("{n}", "1") + "0 nan 2\n").as_bytes(), "vertex 0 has a position that is not finite");
        let huge = "ply\nformat binary_little_endian 1.0\nelement vertex 18446744073709551615\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
        refused(huge.as_bytes(), "18446744073709551615 vertices of 24 bytes");
    }
}
