//! VTK XML files for ParaView: one `.vtu` (unstructured grid of vertices,
//! binary, appended) per frame, and a `.pvd` collection of the series.
//!
//! Points always have three coordinates (zero-padded in 1D and 2D), as VTK
//! requires; vector fields likewise.

use std::fmt::Write as _;
use std::path::Path;

/// One field of a frame.
pub enum Field<'a> {
    /// A scalar per point.
    Scalar(&'a str, &'a [f64]),
    /// A vector per point, `components` values each.
    Vector(&'a str, &'a [f64], usize),
    /// An integer per point.
    Integer(&'a str, &'a [i64]),
}

/// The bytes of a `.vtu` file: `points` holds `dim` coordinates per point.
pub fn unstructured_grid(points: &[f64], dim: usize, fields: &[Field]) -> Vec<u8> {
    let n = points.len() / dim.max(1);
    let mut header = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n",
    );
    let _ = writeln!(header, "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">");
    let mut blocks: Vec<Vec<u8>> = Vec::new();
    let mut offset = 0usize;
    let mut array = |header: &mut String, kind: &str, name: &str, components: usize, bytes: Vec<u8>| {
        let _ = writeln!(
            header,
            "        <DataArray type=\"{kind}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"appended\" offset=\"{offset}\"/>"
        );
        offset += 8 + bytes.len();
        blocks.push(bytes);
    };
    header.push_str("      <PointData>\n");
    for field in fields {
        match field {
            Field::Scalar(name, v) => array(&mut header, "Float64", name, 1, f64_bytes(v.iter().copied())),
            Field::Vector(name, v, c) => array(&mut header, "Float64", name, 3, f64_bytes(padded(v, *c))),
            Field::Integer(name, v) => {
                array(&mut header, "Int64", name, 1, v.iter().flat_map(|x| x.to_le_bytes()).collect())
            }
        }
    }
    header.push_str("      </PointData>\n      <Points>\n");
    array(&mut header, "Float64", "Points", 3, f64_bytes(padded(points, dim)));
    header.push_str("      </Points>\n      <Cells>\n");
    let ids = |f: &dyn Fn(usize) -> i64| (0..n).flat_map(|i| f(i).to_le_bytes()).collect::<Vec<u8>>();
    array(&mut header, "Int64", "connectivity", 1, ids(&|i| i as i64));
    array(&mut header, "Int64", "offsets", 1, ids(&|i| i as i64 + 1));
    // VTK_VERTEX = 1.
    array(&mut header, "UInt8", "types", 1, vec![1u8; n]);
    header.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding=\"raw\">\n   _");
    let mut out = header.into_bytes();
    for block in blocks {
        out.extend_from_slice(&(block.len() as u64).to_le_bytes());
        out.extend_from_slice(&block);
    }
    out.extend_from_slice(b"\n  </AppendedData>\n</VTKFile>\n");
    out
}

fn f64_bytes(values: impl Iterator<Item = f64>) -> Vec<u8> {
    values.flat_map(|x| x.to_le_bytes()).collect()
}

/// Vectors of `c` components as three-component vectors.
fn padded(v: &[f64], c: usize) -> impl Iterator<Item = f64> + '_ {
    v.chunks_exact(c.max(1)).flat_map(move |p| (0..3).map(move |k| if k < c { p[k] } else { 0.0 }))
}

/// The text of a `.pvd` collection: (time, file relative to the .pvd) pairs.
pub fn collection(frames: &[(f64, String)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, file) in frames {
        let _ = writeln!(s, "    <DataSet timestep=\"{}\" part=\"0\" file=\"{file}\"/>", crate::io::format_f64(*t));
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}

/// Named raw arrays of a `.vtu` file.
pub type Arrays = Vec<(String, Vec<u8>)>;

/// Reads back the point count and the raw appended arrays of a file written
/// by [`unstructured_grid`] (for tests and tools).
pub fn read_arrays(path: &Path) -> std::io::Result<(usize, Arrays)> {
    let bytes = std::fs::read(path)?;
    let bad = |m: &str| std::io::Error::new(std::io::ErrorKind::InvalidData, m.to_string());
    let marker = bytes.windows(4).position(|w| w == b"   _").ok_or_else(|| bad("no appended data"))? + 4;
    let text = String::from_utf8_lossy(&bytes[..marker]);
    let n: usize = text
        .split("NumberOfPoints=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| bad("no NumberOfPoints"))?;
    let mut arrays = Vec::new();
    for decl in text.split("<DataArray").skip(1) {
        let attr =
            |key: &str| decl.split(&format!("{key}=\"")).nth(1).and_then(|s| s.split('"').next()).map(str::to_string);
        let name = attr("Name").ok_or_else(|| bad("unnamed array"))?;
        let offset: usize = attr("offset").and_then(|s| s.parse().ok()).ok_or_else(|| bad("no offset"))?;
        let at = marker + offset;
        let len = u64::from_le_bytes(bytes[at..at + 8].try_into().map_err(|_| bad("short"))?) as usize;
        arrays.push((name, bytes[at + 8..at + 8 + len].to_vec()));
    }
    Ok((n, arrays))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_and_collections_are_well_formed() {
        let points = [0.0, 1.0, 2.0, 3.0];
        let density = [1000.0, 1001.0];
        let velocity = [0.5, -0.5, 1.0, 2.0];
        let ids = [7, 9];
        let bytes = unstructured_grid(
            &points,
            2,
            &[Field::Scalar("density", &density), Field::Vector("velocity", &velocity, 2), Field::Integer("id", &ids)],
        );
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.vtu");
        std::fs::write(&path, &bytes).unwrap();
        let (n, arrays) = read_arrays(&path).unwrap();
        assert_eq!(n, 2);
        let get = |name: &str| arrays.iter().find(|a| a.0 == name).unwrap().1.clone();
        let as_f64 =
            |b: Vec<u8>| b.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect::<Vec<_>>();
        assert_eq!(as_f64(get("density")), density);
        assert_eq!(as_f64(get("velocity")), vec![0.5, -0.5, 0.0, 1.0, 2.0, 0.0]);
        assert_eq!(as_f64(get("Points")), vec![0.0, 1.0, 0.0, 2.0, 3.0, 0.0]);
        assert_eq!(get("types"), vec![1, 1]);
        let pvd = collection(&[(0.0, "frames/a.vtu".into()), (0.5, "frames/b.vtu".into())]);
        assert!(pvd.contains("timestep=\"0.5\" part=\"0\" file=\"frames/b.vtu\""));
    }
}
