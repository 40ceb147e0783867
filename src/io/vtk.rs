//! VTK XML files for ParaView: one `.vtu` (unstructured grid of vertices,
//! binary, appended) per frame, `.vtp` triangle meshes (surfaces), and a
//! `.pvd` collection of a series.
//!
//! Points always have three coordinates (zero-padded in 1D and 2D), as VTK
//! requires; vector fields likewise.

use super::{NonFinite, finite_values};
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

/// A VTK XML file being built: its header, and the arrays appended raw
/// after it, each behind its length (`header_type="UInt64"`).
struct Appended {
    header: String,
    blocks: Vec<Vec<u8>>,
    offset: usize,
}

impl Appended {
    /// The header of a `kind` file (`UnstructuredGrid`, `PolyData`) up to its piece.
    fn new(kind: &str, piece: &str) -> Self {
        let mut header = format!(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <{kind}>\n"
        );
        let _ = writeln!(header, "    <Piece {piece}>");
        Self { header, blocks: Vec::new(), offset: 0 }
    }

    /// Declares an array and appends its bytes.
    fn array(&mut self, kind: &str, name: &str, components: usize, bytes: Vec<u8>) {
        let _ = writeln!(
            self.header,
            "        <DataArray type=\"{kind}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"appended\" offset=\"{}\"/>",
            self.offset
        );
        self.offset += 8 + bytes.len();
        self.blocks.push(bytes);
    }

    /// The point fields, and the points (three coordinates each).
    fn points(&mut self, points: &[f64], dim: usize, fields: &[Field]) {
        self.header.push_str("      <PointData>\n");
        for field in fields {
            match field {
                Field::Scalar(name, v) => self.array("Float64", name, 1, f64_bytes(v.iter().copied())),
                Field::Vector(name, v, c) => self.array("Float64", name, 3, f64_bytes(padded(v, *c))),
                Field::Integer(name, v) => {
                    self.array("Int64", name, 1, v.iter().flat_map(|x| x.to_le_bytes()).collect())
                }
            }
        }
        self.header.push_str("      </PointData>\n      <Points>\n");
        self.array("Float64", "Points", 3, f64_bytes(padded(points, dim)));
        self.header.push_str("      </Points>\n");
    }

    /// The file: the piece and the `kind` element closed, then the appended data.
    fn finish(mut self, kind: &str) -> Vec<u8> {
        let _ = write!(self.header, "    </Piece>\n  </{kind}>\n  <AppendedData encoding=\"raw\">\n   _");
        let mut out = self.header.into_bytes();
        for block in self.blocks {
            out.extend_from_slice(&(block.len() as u64).to_le_bytes());
            out.extend_from_slice(&block);
        }
        out.extend_from_slice(b"\n  </AppendedData>\n</VTKFile>\n");
        out
    }

    /// A cell section `section` of connectivity and offsets (and, for
    /// unstructured grids, `types`).
    fn cells(&mut self, section: &str, connectivity: Vec<u8>, offsets: Vec<u8>, types: Option<Vec<u8>>) {
        let _ = writeln!(self.header, "      <{section}>");
        self.array("Int64", "connectivity", 1, connectivity);
        self.array("Int64", "offsets", 1, offsets);
        if let Some(types) = types {
            self.array("UInt8", "types", 1, types);
        }
        let _ = writeln!(self.header, "      </{section}>");
    }
}

/// Little-endian bytes of integers.
fn i64_bytes(values: impl Iterator<Item = i64>) -> Vec<u8> {
    values.flat_map(|x| x.to_le_bytes()).collect()
}

/// Refuses non-finite points or field values.
fn finite(points: &[f64], dim: usize, fields: &[Field]) -> Result<(), NonFinite> {
    finite_values("position", points, dim)?;
    for field in fields {
        match field {
            Field::Scalar(name, v) => finite_values(name, v, 1)?,
            Field::Vector(name, v, c) => finite_values(name, v, *c)?,
            Field::Integer(..) => {}
        }
    }
    Ok(())
}

/// The bytes of a `.vtu` file: `points` holds `dim` coordinates per point;
/// a non-finite value is refused.
pub fn unstructured_grid(points: &[f64], dim: usize, fields: &[Field]) -> Result<Vec<u8>, NonFinite> {
    finite(points, dim, fields)?;
    let n = points.len() / dim.max(1);
    let mut file = Appended::new("UnstructuredGrid", &format!("NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\""));
    file.points(points, dim, fields);
    // One VTK_VERTEX (type 1) per point.
    file.cells("Cells", i64_bytes(0..n as i64), i64_bytes(1..n as i64 + 1), Some(vec![1u8; n]));
    Ok(file.finish("UnstructuredGrid"))
}

/// The bytes of a `.vtp` file of a triangle mesh: `points` holds three
/// coordinates per vertex, `fields` one value (or vector) per vertex; a
/// non-finite value is refused.
pub fn triangle_mesh(points: &[f64], triangles: &[[usize; 3]], fields: &[Field]) -> Result<Vec<u8>, NonFinite> {
    finite(points, 3, fields)?;
    let (n, t) = (points.len() / 3, triangles.len());
    let mut file = Appended::new("PolyData", &format!("NumberOfPoints=\"{n}\" NumberOfPolys=\"{t}\""));
    file.points(points, 3, fields);
    let corners = triangles.iter().flatten().map(|&v| v as i64);
    file.cells("Polys", i64_bytes(corners), i64_bytes((1..=t as i64).map(|k| 3 * k)), None);
    Ok(file.finish("PolyData"))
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
/// by [`unstructured_grid`] or [`triangle_mesh`] (for tests and tools).
pub fn read_arrays(path: &Path) -> std::io::Result<(usize, Arrays)> {
    let bytes = super::input::read_bytes(path, "the VTU file", super::input::DATA_LIMIT).map_err(|e| e.into_io())?;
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
        let at = marker.saturating_add(offset);
        let head = bytes.get(at..at.saturating_add(8)).ok_or_else(|| bad("the file ends inside an array"))?;
        let len = u64::from_le_bytes(head.try_into().map_err(|_| bad("short"))?) as usize;
        let body =
            bytes.get(at + 8..(at + 8).saturating_add(len)).ok_or_else(|| bad("the file ends inside an array"))?;
        arrays.push((name, body.to_vec()));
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
        )
        .unwrap();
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
        // A triangle mesh: two triangles on four vertices.
        let square = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0];
        let path = dir.path().join("s.vtp");
        std::fs::write(&path, triangle_mesh(&square, &[[0, 1, 2], [0, 2, 3]], &[]).unwrap()).unwrap();
        let (n, arrays) = read_arrays(&path).unwrap();
        let as_i64 =
            |b: &[u8]| b.chunks_exact(8).map(|c| i64::from_le_bytes(c.try_into().unwrap())).collect::<Vec<_>>();
        let get = |name: &str| arrays.iter().find(|a| a.0 == name).unwrap().1.clone();
        assert_eq!(n, 4);
        assert_eq!(as_i64(&get("connectivity")), vec![0, 1, 2, 0, 2, 3]);
        assert_eq!(as_i64(&get("offsets")), vec![3, 6]);
        assert!(String::from_utf8_lossy(&std::fs::read(&path).unwrap()).contains("NumberOfPolys=\"2\""));
        assert!(pvd.contains("timestep=\"0.5\" part=\"0\" file=\"frames/b.vtu\""));
    }
}
