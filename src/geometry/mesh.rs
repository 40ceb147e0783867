//! The boundary mesh: vertices, oriented faces, their checks and transforms,
//! and the bins that find the faces near a point.

use super::MeshError;
use super::ericson2005::closest_on_face;
use super::jacobson2013::face_winding;
use crate::interrupt::Interrupted;
use crate::math::Vector;
use rayon::prelude::*;
use std::collections::HashMap;

/// A closed boundary in `D` dimensions: triangles in 3D, segments in 2D,
/// oriented so that the winding number is +1 inside.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh<const D: usize> {
    /// Where it came from (a file name, or `points`), for messages.
    pub source_name: String,
    /// The vertices.
    pub vertices: Vec<Vector<D>>,
    /// The faces, `D` vertex indices each.
    pub faces: Vec<[u32; D]>,
}

/// How a mesh is placed in a scene: scaled about the origin, then rotated
/// about the origin, then translated.
#[derive(Clone, Debug, PartialEq)]
pub struct Transform<const D: usize> {
    /// Scale factors per axis (positive).
    pub scale: Vector<D>,
    /// The rotation axis (3D; ignored in 2D, where rotations are about z).
    pub axis: [f64; 3],
    /// The rotation angle in degrees, counter-clockwise about the axis.
    pub degrees: f64,
    /// The translation after scaling and rotating.
    pub translate: Vector<D>,
}

impl<const D: usize> Default for Transform<D> {
    fn default() -> Self {
        Self { scale: Vector::splat(1.0), axis: [0.0, 0.0, 1.0], degrees: 0.0, translate: Vector::zeros() }
    }
}

impl<const D: usize> Mesh<D> {
    /// A mesh of `vertices` and `faces`, checked: faces exist, every vertex
    /// is finite, every face names distinct existing vertices, and the surface
    /// is closed (every ridge — edge in 3D, point in 2D — shared by exactly
    /// two faces in opposite directions). Turned outward if given inside out.
    pub fn new(source_name: &str, vertices: Vec<Vector<D>>, faces: Vec<[u32; D]>) -> Result<Self, MeshError> {
        assert!(D == 2 || D == 3, "meshes are 2D polylines or 3D triangle meshes");
        let name = source_name.to_string();
        if faces.is_empty() {
            return Err(MeshError::Empty(name));
        }
        if let Some(k) = vertices.iter().position(|v| !v.is_finite()) {
            return Err(MeshError::NotFinite { source_name: name, vertex: k, value: vertices[k].0.to_vec() });
        }
        for (k, face) in faces.iter().enumerate() {
            let bad = |why: String| MeshError::BadFace { source_name: name.clone(), face: k, why };
            if let Some(&v) = face.iter().find(|&&v| v as usize >= vertices.len()) {
                return Err(bad(format!("names vertex {v}, of {} vertices", vertices.len())));
            }
            if (0..D).any(|a| (a + 1..D).any(|b| face[a] == face[b])) {
                return Err(bad(format!("repeats a vertex: {face:?}")));
            }
        }
        let mut mesh = Self { source_name: name, vertices, faces };
        mesh.check_closed()?;
        if mesh.signed_volume() < 0.0 {
            for face in &mut mesh.faces {
                face.swap(0, 1);
            }
        }
        Ok(mesh)
    }

    /// A closed polygon through `points` (2D), in either direction.
    pub fn polygon(source_name: &str, points: Vec<Vector<D>>) -> Result<Self, MeshError> {
        let n = points.len() as u32;
        if n < 3 {
            return Err(MeshError::Empty(format!("{source_name} ({n} points; a polygon needs 3 or more)")));
        }
        let faces = (0..n).map(|k| std::array::from_fn(|c| (k + c as u32) % n)).collect();
        Self::new(source_name, points, faces)
    }

    /// Every ridge shared by exactly two faces in opposite directions.
    fn check_closed(&self) -> Result<(), MeshError> {
        // Each face's ridges, directed: (from, to) edges in 3D; in 2D a
        // segment's start (a ridge leaving) and end (a ridge arriving).
        let mut count: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
        for face in &self.faces {
            if D == 2 {
                count.entry((face[0], face[0])).or_default().0 += 1;
                count.entry((face[1], face[1])).or_default().1 += 1;
            } else {
                for k in 0..3 {
                    let (a, b) = (face[k], face[(k + 1) % 3]);
                    let entry = count.entry((a.min(b), a.max(b))).or_default();
                    if a < b {
                        entry.0 += 1;
                    } else {
                        entry.1 += 1;
                    }
                }
            }
        }
        let (mut open, mut misfit, mut example) = (0, 0, None);
        let mut ridges: Vec<_> = count.into_iter().collect();
        ridges.sort_unstable();
        for ((a, b), (forward, backward)) in ridges {
            let fault = if forward + backward == 1 {
                open += 1;
                true
            } else if forward != 1 || backward != 1 {
                misfit += 1;
                true
            } else {
                false
            };
            if fault && example.is_none() {
                example = Some(if D == 2 {
                    format!(" (first at vertex {a})")
                } else {
                    format!(" (first the edge {a}–{b})")
                });
            }
        }
        if open + misfit == 0 {
            return Ok(());
        }
        Err(MeshError::Open {
            source_name: self.source_name.clone(),
            ridge: if D == 2 { "points" } else { "edges" },
            open,
            misfit,
            example: example.unwrap_or_default(),
        })
    }

    /// The vertices of face `k`.
    pub fn face(&self, k: usize) -> [Vector<D>; D] {
        self.faces[k].map(|v| self.vertices[v as usize])
    }

    /// The faces' vertices, in order.
    pub fn face_points(&self) -> impl Iterator<Item = [Vector<D>; D]> + '_ {
        (0..self.faces.len()).map(|k| self.face(k))
    }

    /// The enclosed volume (3D) or area (2D), positive for an outward mesh.
    pub fn signed_volume(&self) -> f64 {
        self.face_points()
            .map(|f| match D {
                2 => 0.5 * (f[0][0] * f[1][1] - f[0][1] * f[1][0]),
                _ => {
                    let (a, b, c) = (f[0], f[1], f[2]);
                    (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                        + a[2] * (b[0] * c[1] - b[1] * c[0]))
                        / 6.0
                }
            })
            .sum()
    }

    /// The outward unit normal of face `k`.
    pub fn normal(&self, k: usize) -> Vector<D> {
        let f = self.face(k);
        let n = match D {
            2 => Vector::from_fn(|c| if c == 0 { f[1][1] - f[0][1] } else { f[0][0] - f[1][0] }),
            _ => {
                let (u, v) = (f[1] - f[0], f[2] - f[0]);
                Vector::from_fn(|c| u[(c + 1) % 3] * v[(c + 2) % 3] - u[(c + 2) % 3] * v[(c + 1) % 3])
            }
        };
        let length = n.norm();
        if length > 0.0 { n * (1.0 / length) } else { n }
    }

    /// The component-wise bounding box of the vertices.
    pub fn bounds(&self) -> (Vector<D>, Vector<D>) {
        let mut lo = Vector::splat(f64::INFINITY);
        let mut hi = Vector::splat(f64::NEG_INFINITY);
        for v in &self.vertices {
            lo = Vector::from_fn(|k| lo[k].min(v[k]));
            hi = Vector::from_fn(|k| hi[k].max(v[k]));
        }
        (lo, hi)
    }

    /// The winding number at `p`: 1 inside, 0 outside, ½ on the surface.
    pub fn winding_number(&self, p: Vector<D>) -> f64 {
        self.face_points().map(|f| face_winding(p, &f)).sum()
    }

    /// Whether each point is inside (winding number above ½), in parallel;
    /// long work (many points against many faces) reports its progress and
    /// stops on request ([`crate::interrupt`]).
    pub fn contains_all(&self, points: &[Vector<D>]) -> Result<Vec<bool>, Interrupted> {
        self.winding_numbers(points, "testing which points lie inside a mesh")
            .map(|w| w.into_iter().map(|w| w > 0.5).collect())
    }

    /// The winding number at each point, in parallel, in pieces (see
    /// [`contains_all`](Self::contains_all)); `what` names the work.
    pub fn winding_numbers(&self, points: &[Vector<D>], what: &'static str) -> Result<Vec<f64>, Interrupted> {
        // Reported when the work is long: beyond ~10⁹ face evaluations (seconds).
        let report_above = if points.len().saturating_mul(self.faces.len()) > 1_000_000_000 { 0 } else { usize::MAX };
        let piece = (50_000_000 / self.faces.len().max(1)).clamp(64, 1 << 16);
        crate::interrupt::in_pieces(what, points, piece, report_above, |chunk| {
            chunk.par_iter().with_min_len(16).map(|&p| self.winding_number(p)).collect()
        })
    }

    /// The mesh placed by `transform` (the faces turned if the scale mirrors it).
    pub fn transformed(&self, transform: &Transform<D>) -> Result<Self, MeshError> {
        let t = transform;
        let bad = |why: String| MeshError::Transform { source_name: self.source_name.clone(), why };
        if let Some(k) = (0..D).find(|&k| !(t.scale[k] > 0.0 && t.scale[k].is_finite())) {
            return Err(bad(format!("scale {} on axis {k}; allowed > 0 and finite", t.scale[k])));
        }
        if !(t.degrees.is_finite() && t.translate.is_finite()) {
            return Err(bad(format!(
                "rotation {} degrees, translation {:?}; they must be finite",
                t.degrees, t.translate
            )));
        }
        let rotate = rotation::<D>(t.axis, t.degrees).map_err(bad)?;
        let vertices = self.vertices.iter().map(|&v| rotate(v.component_mul(t.scale)) + t.translate).collect();
        Self::new(&self.source_name, vertices, self.faces.clone())
    }
}

/// The rotation by `degrees` about `axis` (3D, Rodrigues' formula) or about
/// z (2D), as a function.
fn rotation<const D: usize>(axis: [f64; 3], degrees: f64) -> Result<impl Fn(Vector<D>) -> Vector<D>, String> {
    let (s, c) = degrees.to_radians().sin_cos();
    let length = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if D == 3 && !(length > 0.0 && length.is_finite()) {
        return Err(format!("the rotation axis {axis:?} must be a finite, non-zero vector"));
    }
    let k = if D == 3 { axis.map(|a| a / length) } else { [0.0, 0.0, 1.0] };
    // R = c I + s [k]× + (1 − c) k kᵀ
    let matrix: [[f64; 3]; 3] = std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let cross = match (i, j) {
                (0, 1) => -k[2],
                (0, 2) => k[1],
                (1, 0) => k[2],
                (1, 2) => -k[0],
                (2, 0) => -k[1],
                (2, 1) => k[0],
                _ => 0.0,
            };
            (if i == j { c } else { 0.0 }) + s * cross + (1.0 - c) * k[i] * k[j]
        })
    });
    Ok(move |v: Vector<D>| Vector::from_fn(|i| (0..D).map(|j| matrix[i][j] * v[j]).sum()))
}

/// The faces of a mesh binned on a uniform grid of cells, each face in every
/// cell its bounding box overlaps: the faces within a distance of a point are
/// among those of the cells within that distance.
#[derive(Clone, Debug)]
pub struct FaceBins<'m, const D: usize> {
    mesh: &'m Mesh<D>,
    origin: Vector<D>,
    width: f64,
    dims: [usize; D],
    /// Face indices by cell (row-major).
    cells: Vec<Vec<u32>>,
}

impl<'m, const D: usize> FaceBins<'m, D> {
    /// Bins of `mesh` with cells about `width` wide (positive; widened so that
    /// there are at most some 2²⁴ cells).
    pub fn new(mesh: &'m Mesh<D>, width: f64) -> Self {
        assert!(width > 0.0 && width.is_finite(), "a bin width {width}");
        let (lo, hi) = mesh.bounds();
        let volume: f64 = (0..D).map(|k| (hi[k] - lo[k]) / width + 1.0).product();
        let width = width * (volume / f64::from(1 << 24)).max(1.0).powf(1.0 / D as f64);
        let dims: [usize; D] = std::array::from_fn(|k| ((hi[k] - lo[k]) / width).floor() as usize + 1);
        let mut cells = vec![Vec::new(); dims.iter().product()];
        let cell_of = |x: Vector<D>| -> [usize; D] {
            std::array::from_fn(|k| (((x[k] - lo[k]) / width).floor().max(0.0) as usize).min(dims[k] - 1))
        };
        for (f, face) in mesh.face_points().enumerate() {
            let mut a = face[0];
            let mut b = face[0];
            for v in &face[1..] {
                a = Vector::from_fn(|k| a[k].min(v[k]));
                b = Vector::from_fn(|k| b[k].max(v[k]));
            }
            let (from, to) = (cell_of(a), cell_of(b));
            for_each_cell(from, to, |c| cells[index(c, &dims)].push(f as u32));
        }
        Self { mesh, origin: lo, width, dims, cells }
    }

    /// The closest point of the surface to `p` within `radius`, with the
    /// distance and the outward normal of its face; `None` if no face is that
    /// close. Ties between faces go to the lowest face index.
    pub fn closest_within(&self, p: Vector<D>, radius: f64) -> Option<Closest<D>> {
        let cell = |x: f64, k: usize| ((x - self.origin[k]) / self.width).floor();
        let mut from = [0usize; D];
        let mut to = [0usize; D];
        for k in 0..D {
            let (a, b) = (cell(p[k] - radius, k), cell(p[k] + radius, k));
            if b < 0.0 || a > (self.dims[k] - 1) as f64 {
                return None;
            }
            from[k] = a.max(0.0) as usize;
            to[k] = (b as usize).min(self.dims[k] - 1);
        }
        let mut best: Option<Closest<D>> = None;
        for_each_cell(from, to, |c| {
            for &f in &self.cells[index(c, &self.dims)] {
                let q = closest_on_face(p, &self.mesh.face(f as usize));
                let distance = (p - q).norm();
                let better = match &best {
                    None => distance <= radius,
                    Some(b) => distance < b.distance || (distance == b.distance && (f as usize) < b.face),
                };
                if better {
                    best = Some(Closest { point: q, distance, face: f as usize });
                }
            }
        });
        best
    }
}

/// The nearest point of a surface to a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest<const D: usize> {
    /// The point on the surface.
    pub point: Vector<D>,
    /// Its distance from the query point.
    pub distance: f64,
    /// The face it lies on.
    pub face: usize,
}

fn index<const D: usize>(c: [usize; D], dims: &[usize; D]) -> usize {
    (0..D).rev().fold(0, |at, k| at * dims[k] + c[k])
}

/// Calls `f` for every cell of the box of cells `from..=to`.
fn for_each_cell<const D: usize>(from: [usize; D], to: [usize; D], mut f: impl FnMut([usize; D])) {
    let mut c = from;
    loop {
        f(c);
        let mut k = 0;
        loop {
            if k == D {
                return;
            }
            if c[k] < to[k] {
                c[k] += 1;
                break;
            }
            c[k] = from[k];
            k += 1;
        }
    }
}

#[cfg(test)]
mod tests;
