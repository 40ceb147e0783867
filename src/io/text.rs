//! The report's human-readable snapshot: one block per particle, one value per
//! line, vector components indented on lines of their own.
//!
//! ```text
//! # sph text snapshot: 2D, 1024 particles
//! Particle #: 1
//! id: 0
//! mass: 0.0009765625
//! position:
//!     x: 0.015625
//!     y: 0.015625
//! velocity:
//!     x: 0
//!     y: 0
//! density: 1
//! pressure: 0
//! ```
//!
//! The blocks keep the report's order (index, mass, position, velocity,
//! density); `id` and `pressure` are added so that a round trip loses nothing,
//! and are optional on reading (the id then is the block's index − 1). Blocks are
//! numbered from 1 in order. Lines starting with `#` are comments; white space
//! around keys and values is ignored.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

use super::{
    AXES, NonFinite, Record, Snapshot, SnapshotError, excerpt, finite_particles, parse_f64, parse_id, push_f64,
};
use crate::particles::Particles;

/// The particles as a text snapshot; a non-finite value is refused.
pub fn to_string<const D: usize>(particles: &Particles<D>) -> Result<String, NonFinite> {
    finite_particles(particles, &[])?;
    let mut out = format!("# sph text snapshot: {D}D, {} particles\n", particles.len());
    let line = |out: &mut String, indent: &str, key: &str, value: f64| {
        out.push_str(indent);
        out.push_str(key);
        out.push_str(": ");
        push_f64(out, value);
        out.push('\n');
    };
    for i in 0..particles.len() {
        out.push_str(&format!("Particle #: {}\nid: {}\n", i + 1, particles.id[i]));
        line(&mut out, "", "mass", particles.mass[i]);
        for (name, v) in [("position", particles.position[i]), ("velocity", particles.velocity[i])] {
            out.push_str(name);
            out.push_str(":\n");
            for (k, axis) in AXES[..D].iter().enumerate() {
                line(&mut out, "    ", axis, v[k]);
            }
        }
        line(&mut out, "", "density", particles.density[i]);
        line(&mut out, "", "pressure", particles.pressure[i]);
    }
    Ok(out)
}

/// Parses a text snapshot; `source` names it in messages.
pub fn parse(content: &str, source: &str) -> Result<Snapshot, SnapshotError> {
    let malformed = |line: usize, message: String| SnapshotError::Malformed { path: source.to_string(), line, message };
    let mut lines = content
        .lines()
        .enumerate()
        .map(|(k, l)| (k + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
        .peekable();
    let mut records: Vec<Record> = Vec::new();
    // The line each block starts on, and the keys it has.
    let mut blocks: Vec<(usize, Vec<&str>)> = Vec::new();
    let mut dimension: Option<usize> = None;
    let mut last_line = 0;
    while let Some((line, text)) = lines.next() {
        last_line = line;
        let (key, value) = split_key(text)
            .ok_or_else(|| malformed(line, format!("expected `key: value`, found `{}`", excerpt(text))))?;
        if key == "Particle #" {
            let index = parse_id(value, "particle index").map_err(|m| malformed(line, m))?;
            if index != records.len() as u64 + 1 {
                return Err(malformed(line, format!("expected particle #{}, found #{index}", records.len() + 1)));
            }
            records.push(Record::default());
            blocks.push((line, Vec::new()));
            continue;
        }
        let (Some(record), Some((_, keys))) = (records.last_mut(), blocks.last_mut()) else {
            return Err(malformed(line, format!("expected `Particle #: 1`, found `{}`", excerpt(text))));
        };
        if keys.contains(&key) {
            return Err(malformed(line, format!("particle #{} has `{key}` twice", records.len())));
        }
        keys.push(key);
        let number = |what: &str| parse_f64(value, what).map_err(|m| malformed(line, m));
        match key {
            "id" => record.id = Some(parse_id(value, "id").map_err(|m| malformed(line, m))?),
            "mass" => record.mass = Some(number("mass")?),
            "density" => record.density = Some(number("density")?),
            "pressure" => record.pressure = Some(number("pressure")?),
            "position" | "velocity" => {
                if !value.is_empty() {
                    return Err(malformed(line, format!("expected `{key}:` alone, its components on the lines below")));
                }
                let mut components = Vec::new();
                while let Some(&(cline, ctext)) = lines.peek() {
                    let Some((axis, v)) = split_key(ctext) else { break };
                    if components.len() >= 3 || axis != AXES[components.len()] {
                        break;
                    }
                    components.push(parse_f64(v, &format!("{key} {axis}")).map_err(|m| malformed(cline, m))?);
                    lines.next();
                    last_line = cline;
                }
                let expected = *dimension.get_or_insert(components.len());
                if components.is_empty() || components.len() != expected {
                    let want = if components.is_empty() { "1 to 3".to_string() } else { expected.to_string() };
                    return Err(malformed(
                        line,
                        format!("expected {want} components (x, y, z) under `{key}:`, found {}", components.len()),
                    ));
                }
                if key == "position" {
                    record.position = components;
                } else {
                    record.velocity = Some(components);
                }
            }
            other => {
                return Err(malformed(
                    line,
                    format!(
                        "unknown key `{}`; expected id, mass, position, velocity, density or pressure",
                        excerpt(other)
                    ),
                ));
            }
        }
    }
    if let Some((k, _)) = records.iter().enumerate().find(|(_, r)| r.position.is_empty()) {
        return Err(malformed(last_line, format!("particle #{} has no position", k + 1)));
    }
    // Every block has the fields of the first: a block missing one is a damaged file.
    if let Some((first, rest)) = blocks.split_first() {
        for (k, (line, keys)) in rest.iter().enumerate() {
            if let Some(missing) = first.1.iter().find(|key| !keys.contains(key)) {
                return Err(malformed(
                    *line,
                    format!(
                        "particle #{} has no `{missing}`, which particle #1 has (every block has the same fields)",
                        k + 2
                    ),
                ));
            }
            if let Some(extra) = keys.iter().find(|key| !first.1.contains(key)) {
                return Err(malformed(
                    *line,
                    format!(
                        "particle #{} has `{extra}`, which particle #1 has not (every block has the same fields)",
                        k + 2
                    ),
                ));
            }
        }
    }
    if records.is_empty() {
        return Err(SnapshotError::Mismatch {
            path: source.to_string(),
            message: "holds no particles (expected blocks starting `Particle #: 1`)".into(),
        });
    }
    Ok(Snapshot { dimension: dimension.unwrap_or(0), records, source: source.to_string() })
}

/// `key: value` split at the first colon, both trimmed.
fn split_key(text: &str) -> Option<(&str, &str)> {
    let (key, value) = text.split_once(':')?;
    Some((key.trim(), value.trim()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vector;

    #[test]
    fn round_trip_loses_nothing_in_every_dimension() {
        fn check<const D: usize>() {
            let mut p = Particles::<D>::from_positions(vec![Vector::splat(0.1); 4], 1.0 / 3.0);
            p.velocity[2] = Vector::splat(-7e-12);
            p.density[1] = 1.0000000000000002;
            p.pressure[3] = 1e22;
            p.id = vec![3, 2, 1, 0];
            let text = to_string(&p).unwrap();
            let back = parse(&text, "t").unwrap();
            assert_eq!(back.dimension, D);
            assert_eq!(back.into_particles::<D>(0.0).unwrap(), p);
        }
        check::<1>();
        check::<2>();
        check::<3>();
    }

    #[test]
    fn minimal_blocks_in_the_report_layout_are_read() {
        let text = "Particle #: 1\nmass: 0.5\nposition:\n\tx: 0.25\n\ty: 0.75\n\
                    Particle #: 2\nmass: 0.5\nposition:\n\tx: 0.5\n\ty: 0.5\n";
        let s = parse(text, "t").unwrap();
        assert_eq!(s.dimension, 2);
        let p = s.into_particles::<2>(1.0).unwrap();
        assert_eq!(p.id, vec![0, 1]);
        assert_eq!(p.position[1], Vector::new([0.5, 0.5]));
    }

    #[test]
    fn a_block_missing_or_adding_a_field_is_refused() {
        let full = "Particle #: 1\nmass: 0.5\nposition:\n\tx: 0.25\n\ty: 0.75\nvelocity:\n\tx: 0\n\ty: 0\n";
        let minimal = "Particle #: 2\nmass: 0.5\nposition:\n\tx: 0.5\n\ty: 0.5\n";
        let err = parse(&format!("{full}{minimal}"), "t").unwrap_err().to_string();
        assert!(err.contains("particle #2 has no `velocity`"), "{err}");
        let swapped = format!("{}{}", minimal.replace("#: 2", "#: 1"), full.replace("#: 1", "#: 2"));
        let err = parse(&swapped, "t").unwrap_err().to_string();
        assert!(err.contains("has `velocity`, which particle #1 has not"), "{err}");
    }

    #[test]
    fn malformed_files_name_the_line() {
        let cases = [
            ("mass: 1\n", "line 1: expected `Particle #: 1`"),
            ("Particle #: 2\n", "line 1: expected particle #1, found #2"),
            ("Particle #: 1\nmass: heavy\n", "line 2: mass: expected a finite number, found `heavy`"),
            (
                "Particle #: 1\nposition:\n  x: 1\n  y: 2\nParticle #: 2\nposition:\n  x: 1\n",
                "line 6: expected 2 components",
            ),
            ("Particle #: 1\nposition:\n  x: 1\n  y: two\n", "line 4: position y: expected a finite number"),
            ("Particle #: 1\ncolour: red\n", "line 2: unknown key `colour`"),
            ("Particle #: 1\nmass: 1\n", "particle #1 has no position"),
            ("Particle #: 1\njust words\n", "line 2: expected `key: value`"),
            ("", "holds no particles"),
            ("# only a comment\n\n", "holds no particles"),
            ("Particle #: 1\nposition:\n  x: NaN\n", "line 3: position x: expected a finite number, found `NaN`"),
        ];
        for (text, expect) in cases {
            let err = parse(text, "s.txt").unwrap_err().to_string();
            assert!(err.contains(expect), "{text:?}: {err}");
        }
    }
}
