//! Triangle meshes from files: Wavefront OBJ (`tobj`, polygons triangulated,
//! every object of the file together) and STL, ASCII or binary (`stl_io`);
//! vertices are merged where their coordinates agree to the bit, so that
//! objects or faces written with their own copies of shared corners still
//! form one closed surface.

use super::{Mesh, MeshError};
use crate::math::Vector;
use std::path::Path;

/// The closed triangle mesh of an `.obj` or `.stl` file.
pub fn read_mesh(path: &Path) -> Result<Mesh<3>, MeshError> {
    let name = path.display().to_string();
    let bytes = crate::io::input::read_bytes(path, "the mesh", crate::io::input::DATA_LIMIT)
        .map_err(|e| MeshError::Read { source_name: name.clone(), why: e.into_io().to_string() })?;
    parse_mesh(&name, &bytes)
}

/// The closed triangle mesh of the contents of an `.obj` or `.stl` file
/// named `source_name` (whose extension says the format).
pub fn parse_mesh(source_name: &str, bytes: &[u8]) -> Result<Mesh<3>, MeshError> {
    let fail = |why: String| MeshError::Read { source_name: source_name.to_string(), why };
    let extension = Path::new(source_name).extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    let (vertices, faces) = match extension.as_deref() {
        Some("obj") => {
            let options = tobj::LoadOptions { triangulate: true, single_index: false, ..Default::default() };
            let mut reader = std::io::BufReader::new(bytes);
            // Materials do not matter to a boundary: none are loaded.
            let (models, _) = tobj::load_obj_buf(&mut reader, &options, |_| Err(tobj::LoadError::OpenFileFailed))
                .map_err(|e| fail(e.to_string()))?;
            let mut vertices = Vec::new();
            let mut faces = Vec::new();
            for model in models {
                let m = model.mesh;
                let offset = (vertices.len() / 3) as u32;
                vertices.extend(m.positions.iter().map(|&x| f64::from(x)));
                faces.extend(m.indices.chunks_exact(3).map(|t| [t[0] + offset, t[1] + offset, t[2] + offset]));
            }
            let vertices = vertices.chunks_exact(3).map(|v| Vector::new([v[0], v[1], v[2]])).collect();
            merged(vertices, faces)
        }
        Some("stl") => {
            let mut cursor = std::io::Cursor::new(bytes);
            let mesh = stl_io::read_stl(&mut cursor).map_err(|e| fail(format!("not a readable STL file: {e}")))?;
            let vertices = mesh.vertices.iter().map(|v| Vector::new(v.0.map(f64::from))).collect();
            let faces = mesh.faces.iter().map(|f| f.vertices.map(|v| v as u32)).collect();
            (vertices, faces)
        }
        _ => return Err(fail("the file name must end in .obj or .stl".into())),
    };
    Mesh::new(source_name, vertices, faces)
}

/// The mesh with every set of bit-identical vertices made one (the first).
fn merged(vertices: Vec<Vector<3>>, faces: Vec<[u32; 3]>) -> (Vec<Vector<3>>, Vec<[u32; 3]>) {
    let mut first = std::collections::HashMap::new();
    let mut kept = Vec::with_capacity(vertices.len());
    let new_index: Vec<u32> = vertices
        .iter()
        .map(|v| {
            *first.entry(v.0.map(f64::to_bits)).or_insert_with(|| {
                kept.push(*v);
                (kept.len() - 1) as u32
            })
        })
        .collect();
    let faces = faces.iter().map(|f| f.map(|v| new_index.get(v as usize).copied().unwrap_or(u32::MAX))).collect();
    (kept, faces)
}
