//! Particles as CSV: a header, then one particle per row.
//!
//! ```text
//! id,mass,x,y,vx,vy,density,pressure
//! 0,0.0009765625,0.015625,0.015625,0,0,1.0000000000000002,0
//! ```
//!
//! On reading, columns are found by name in any order; `x` (and `y`, `z` for
//! 2D, 3D) are required, the others optional. Lines starting with `#` are comments.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

use super::{
    AXES, NonFinite, Record, Snapshot, SnapshotError, excerpt, finite_particles, parse_f64, parse_id, push_f64,
};
use crate::particles::Particles;

/// The header of a particle CSV in `D` dimensions.
pub fn header<const D: usize>() -> String {
    header_with::<D>(&[])
}

/// [`header`] with `extra` columns after the others.
fn header_with<const D: usize>(extra: &[&str]) -> String {
    let mut columns = vec!["id".to_string(), "mass".to_string()];
    columns.extend(AXES[..D].iter().map(|a| a.to_string()));
    columns.extend(AXES[..D].iter().map(|a| format!("v{a}")));
    columns.extend(["density".to_string(), "pressure".to_string()]);
    columns.extend(extra.iter().map(|c| c.to_string()));
    columns.join(",")
}

/// The particles as CSV text, with [`header`].
pub fn to_string<const D: usize>(particles: &Particles<D>) -> Result<String, NonFinite> {
    to_string_with(particles, &[])
}

/// The particles as CSV text with `extra` named columns of per-particle
/// values after the others (a gas's `internal_energy`, `smoothing_length`);
/// a non-finite value is refused.
pub fn to_string_with<const D: usize>(particles: &Particles<D>, extra: &[(&str, &[f64])]) -> Result<String, NonFinite> {
    finite_particles(particles, extra)?;
    let names: Vec<&str> = extra.iter().map(|e| e.0).collect();
    let mut out = header_with::<D>(&names);
    out.push('\n');
    for i in 0..particles.len() {
        out.push_str(&particles.id[i].to_string());
        let values = std::iter::once(particles.mass[i])
            .chain(particles.position[i].0)
            .chain(particles.velocity[i].0)
            .chain([particles.density[i], particles.pressure[i]])
            .chain(extra.iter().map(|e| e.1[i]));
        for v in values {
            out.push(',');
            push_f64(&mut out, v);
        }
        out.push('\n');
    }
    Ok(out)
}

/// The columns a CSV snapshot may have: those sph writes (a run's frames add
/// the other arrays its registry shows: a liquid's `wall` flag, a gas's
/// `internal_energy`, `smoothing_length`, `alpha` and `fixed` flag, which are
/// read past).
pub const COLUMNS: [&str; 15] = [
    "id",
    "mass",
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "density",
    "pressure",
    "internal_energy",
    "smoothing_length",
    "alpha",
    "wall",
    "fixed",
];

/// Parses CSV text; `source` names it in messages.
pub fn parse(content: &str, source: &str) -> Result<Snapshot, SnapshotError> {
    let malformed = |line: usize, message: String| SnapshotError::Malformed { path: source.to_string(), line, message };
    // A byte-order mark (spreadsheets write one) is not part of the first column's name.
    let content = content.strip_prefix('\u{feff}').unwrap_or(content);
    let mut lines = content
        .lines()
        .enumerate()
        .map(|(k, l)| (k + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err(malformed(1, "expected a header line such as `x,y`, found an empty file".into()));
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    for (k, name) in names.iter().enumerate() {
        if names[..k].contains(name) {
            return Err(malformed(header_line, format!("column `{}` appears twice in the header", excerpt(name))));
        }
        if !COLUMNS.contains(name) {
            return Err(malformed(
                header_line,
                format!("unknown column `{}`; the columns are {}", excerpt(name), COLUMNS.join(", ")),
            ));
        }
    }
    let column = |name: &str| names.iter().position(|&n| n == name);
    let dimension = AXES.iter().take_while(|a| column(a).is_some()).count();
    if dimension == 0 {
        return Err(malformed(
            header_line,
            format!("expected a header with an `x` column, found `{}`", excerpt(header)),
        ));
    }
    if let Some(extra) = AXES[dimension..].iter().find(|a| column(a).is_some()) {
        return Err(malformed(header_line, format!("column `{extra}` without the axes before it")));
    }
    let position: Vec<usize> = AXES[..dimension].iter().filter_map(|a| column(a)).collect();
    let velocity: Option<Vec<usize>> =
        AXES[..dimension].iter().map(|a| column(&format!("v{a}"))).collect::<Option<Vec<_>>>();
    let (id, mass, density, pressure) = (column("id"), column("mass"), column("density"), column("pressure"));
    let mut records = Vec::new();
    for (line, text) in lines {
        let fields: Vec<&str> = text.split(',').collect();
        if fields.len() != names.len() {
            return Err(malformed(
                line,
                format!("expected {} fields as in the header, found {}", names.len(), fields.len()),
            ));
        }
        let number = |c: usize| parse_f64(fields[c], &format!("column `{}`", names[c])).map_err(|m| malformed(line, m));
        let optional = |c: Option<usize>| c.map(number).transpose();
        records.push(Record {
            id: id.map(|c| parse_id(fields[c], "column `id`").map_err(|m| malformed(line, m))).transpose()?,
            mass: optional(mass)?,
            position: position.iter().map(|&c| number(c)).collect::<Result<_, _>>()?,
            velocity: velocity.as_ref().map(|v| v.iter().map(|&c| number(c)).collect::<Result<_, _>>()).transpose()?,
            density: optional(density)?,
            pressure: optional(pressure)?,
        });
    }
    if records.is_empty() {
        return Err(SnapshotError::Mismatch {
            path: source.to_string(),
            message: "holds no particles (a header and no rows)".into(),
        });
    }
    Ok(Snapshot { dimension, records, source: source.to_string() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vector;

    #[test]
    fn round_trip_loses_nothing() {
        let mut p = Particles::<3>::from_positions(vec![Vector::new([0.1, 1.0 / 3.0, 2e-9]); 3], 1.0 / 7.0);
        p.velocity[1] = Vector::new([-1e300, 5e-324, 0.3]);
        p.density[2] = std::f64::consts::PI;
        p.pressure[0] = -2.5;
        p.id = vec![10, 4, 99];
        let text = to_string(&p).unwrap();
        assert!(text.starts_with("id,mass,x,y,z,vx,vy,vz,density,pressure\n"));
        let back = parse(&text, "test").unwrap().into_particles::<3>(0.0).unwrap();
        assert_eq!(back, p);
    }

    #[test]
    fn columns_are_found_by_name() {
        let s = parse("# comment\ny, x\n1,2\n3,4\n", "t").unwrap();
        assert_eq!(s.dimension, 2);
        assert_eq!(s.records[1].position, vec![4.0, 3.0]);
        assert_eq!(s.records[0].mass, None);
    }

    #[test]
    fn malformed_files_name_the_line() {
        let err = parse("x,y\n1,2\n1,oops\n", "f.csv").unwrap_err().to_string();
        assert_eq!(err, "f.csv, line 3: column `y`: expected a finite number, found `oops`");
        let err = parse("x,y\n1,2,3\n", "f.csv").unwrap_err().to_string();
        assert!(err.contains("line 2") && err.contains("expected 2 fields"), "{err}");
        let err = parse("a,b\n1,2\n", "f.csv").unwrap_err().to_string();
        assert!(err.contains("line 1") && err.contains("unknown column `a`"), "{err}");
        let err = parse("y,mass\n1,2\n", "f.csv").unwrap_err().to_string();
        assert!(err.contains("line 1") && err.contains("`x` column"), "{err}");
        let err = parse("x,z\n1,2\n", "f.csv").unwrap_err().to_string();
        assert!(err.contains("`z` without"), "{err}");
        assert!(parse("", "f.csv").unwrap_err().to_string().contains("empty"));
        assert!(parse("x,y\n", "f.csv").unwrap_err().to_string().contains("no particles"));
        let err = parse("x,y\n1,inf\n", "f.csv").unwrap_err().to_string();
        assert!(err.contains("line 2") && err.contains("finite"), "{err}");
        let long = format!("{},b\n1,2\n", "a".repeat(5000));
        let err = parse(&long, "f.csv").unwrap_err().to_string();
        assert!(err.len() < 200, "a long line is not echoed whole: {} bytes", err.len());
        let err = parse("x,y\n1,2\n", "f.csv").unwrap().into_particles::<3>(1.0).unwrap_err().to_string();
        assert!(err.contains("2D") && err.contains("3D"), "{err}");
    }
}
