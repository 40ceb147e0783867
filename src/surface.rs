//! Free-surface meshes of fluid particles, with `splashsurf_lib`
//! (Löschner et al. 2023): marching cubes on the level set of a
//! kernel-smoothed particle density, the mesh cleaned of marching cubes'
//! slivers and smoothed by weighted Laplacian smoothing, as the `splashsurf`
//! command does.
//!
//! Lengths follow a lattice of spacing `dx`: the particles are taken as
//! cubes of side `dx` (splashsurf's particle radius `r = dx/2`), the kernel's
//! support is `2 l r` and the marching-cubes cell `c r`, with `l` and `c` the
//! splashsurf's `--smoothing-length` and `--cube-size` (defaults 2 and 0.5, so a
//! support of 2 dx and cells of dx/4), and the surface is where the normalised
//! density is `iso_threshold` (0.6). The mesh is closed: it wraps the fluid on
//! every side, along walls too.
//!
//! Writers: OBJ, legacy VTK and binary PLY ([`TriangleMesh::to_obj`],
//! [`to_vtk`](TriangleMesh::to_vtk), [`to_ply`](TriangleMesh::to_ply)), and
//! VTK XML for ParaView series ([`crate::io::vtk::triangle_mesh`]).
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

use splashsurf_lib::nalgebra::Vector3;
use splashsurf_lib::{Parameters, postprocessing, reconstruct_surface};
use std::fmt::Write as _;
use thiserror::Error;

/// How to build a surface, in units of the particle radius `r = dx/2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceSettings {
    /// The kernel's smoothing length `l`: the support is `2 l r`.
    pub smoothing_length: f64,
    /// The marching-cubes cell `c r`.
    pub cube_size: f64,
    /// The level of the normalised density that is the surface, in (0, 1).
    pub iso_threshold: f64,
    /// Iterations of weighted Laplacian smoothing (0: none).
    pub smoothing_iterations: usize,
}

impl Default for SurfaceSettings {
    /// splashsurf's recommended settings: `l = 2`, `c = 0.5`, threshold 0.6,
    /// 25 smoothing iterations weighted by the neighbour count.
    fn default() -> Self {
        Self { smoothing_length: 2.0, cube_size: 0.5, iso_threshold: 0.6, smoothing_iterations: 25 }
    }
}

impl SurfaceSettings {
    /// Checks the settings, naming the one out of range.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        let bad = |name: &str, value: f64, allowed: &str| {
            Err(SurfaceError::Invalid(format!("{name} = {value}: expected {allowed}")))
        };
        if !(self.smoothing_length.is_finite() && self.smoothing_length >= 1.0 && self.smoothing_length <= 8.0) {
            return bad("smoothing length", self.smoothing_length, "1 to 8 particle radii");
        }
        if !(self.cube_size.is_finite() && self.cube_size >= 0.1 && self.cube_size <= 2.0 * self.smoothing_length) {
            return bad("cube size", self.cube_size, "0.1 particle radii up to twice the smoothing length");
        }
        if !(self.iso_threshold > 0.0 && self.iso_threshold < 1.0) {
            return bad("iso threshold", self.iso_threshold, "a number in (0, 1)");
        }
        if self.smoothing_iterations > 1000 {
            return bad("smoothing iterations", self.smoothing_iterations as f64, "0 to 1000");
        }
        Ok(())
    }
}

/// A surface that cannot be built.
#[derive(Debug, Error)]
pub enum SurfaceError {
    /// A setting or input out of range.
    #[error("{0}")]
    Invalid(String),
    /// splashsurf refused the particles.
    #[error("surface reconstruction failed: {0}")]
    Reconstruction(String),
}

/// A triangle mesh with a normal per vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// The vertices.
    pub vertices: Vec<[f64; 3]>,
    /// Each triangle's vertices, counter-clockwise seen from outside.
    pub triangles: Vec<[usize; 3]>,
    /// A unit normal per vertex, pointing out.
    pub normals: Vec<[f64; 3]>,
}

/// The surface of fluid particles at `positions` on a lattice of spacing `spacing`.
pub fn reconstruct(
    positions: &[[f64; 3]],
    spacing: f64,
    settings: &SurfaceSettings,
) -> Result<TriangleMesh, SurfaceError> {
    settings.validate()?;
    if !(spacing.is_finite() && spacing > 0.0) {
        return Err(SurfaceError::Invalid(format!("spacing = {spacing}: expected a positive length")));
    }
    if positions.iter().flatten().any(|x| !x.is_finite()) {
        return Err(SurfaceError::Invalid("a particle position is not finite".into()));
    }
    if positions.is_empty() {
        return Ok(TriangleMesh::default());
    }
    let radius = 0.5 * spacing;
    let points: Vec<Vector3<f64>> = positions.iter().map(|p| Vector3::new(p[0], p[1], p[2])).collect();
    let mut parameters =
        Parameters::<f64>::new(radius, 2.0 * settings.smoothing_length * radius, settings.cube_size * radius);
    parameters.iso_surface_threshold = settings.iso_threshold;
    parameters.global_neighborhood_list = settings.smoothing_iterations > 0;
    let reconstruction = reconstruct_surface::<i64, f64>(&points, &parameters)
        .map_err(|e| SurfaceError::Reconstruction(e.to_string()))?;
    let mut mesh = reconstruction.mesh;
    if settings.smoothing_iterations > 0 && !mesh.vertices.is_empty() {
        let connectivity = postprocessing::marching_cubes_cleanup(&mut mesh, &reconstruction.grid, None, 5, false);
        let weights = smoothing_weights(
            &points,
            reconstruction.particle_neighbors.as_deref(),
            reconstruction.particle_densities.as_deref(),
            &parameters,
            &mesh.vertices,
        );
        postprocessing::par_laplacian_smoothing_inplace(
            &mut mesh,
            &connectivity,
            settings.smoothing_iterations,
            1.0,
            &weights,
        );
    }
    let normals = mesh.par_vertex_normals().into_iter().map(|n| [n.x, n.y, n.z]).collect();
    Ok(TriangleMesh {
        vertices: mesh.vertices.iter().map(|v| [v.x, v.y, v.z]).collect(),
        triangles: mesh.triangles,
        normals,
    })
}

/// splashsurf's smoothing weights: the neighbour count `Σ (1 − r²/H²)` of the
/// particles, interpolated to the vertices, over 13 (its normalisation for a
/// support of four radii) and through a smooth step, so that thin sheets and
/// drops, with few neighbours, keep their shape.
fn smoothing_weights(
    points: &[Vector3<f64>],
    neighbours: Option<&[Vec<usize>]>,
    densities: Option<&[f64]>,
    parameters: &Parameters<f64>,
    vertices: &[Vector3<f64>],
) -> Vec<f64> {
    let (Some(neighbours), Some(densities)) = (neighbours, densities) else {
        return vec![1.0; vertices.len()];
    };
    let support2 = parameters.compact_support_radius.powi(2);
    let counts: Vec<f64> = neighbours
        .iter()
        .enumerate()
        .map(|(i, list)| list.iter().map(|&j| 1.0 - ((points[i] - points[j]).norm_squared() / support2).min(1.0)).sum())
        .collect();
    let mass = (2.0 * parameters.particle_radius).powi(3) * parameters.rest_density;
    let interpolator = splashsurf_lib::sph_interpolation::SphInterpolator::new(
        points,
        densities,
        mass,
        parameters.compact_support_radius,
    );
    interpolator
        .interpolate_scalar_quantity(&counts, vertices, true)
        .into_iter()
        .map(|n| {
            let x = (n.max(0.0) / 13.0).min(1.0);
            x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)
        })
        .collect()
}

impl TriangleMesh {
    /// The enclosed volume, `Σ (a · (b × c)) / 6` over the triangles (exact for a
    /// closed, consistently oriented mesh).
    pub fn volume(&self) -> f64 {
        let v = &self.vertices;
        self.triangles
            .iter()
            .map(|&[a, b, c]| {
                let (a, b, c) = (v[a], v[b], v[c]);
                a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0])
            })
            .sum::<f64>()
            / 6.0
    }

    /// Whether every edge is shared by exactly two triangles, in opposite directions.
    pub fn is_closed(&self) -> bool {
        // Per undirected edge: the directions' balance and the uses.
        let mut edges = std::collections::HashMap::<(usize, usize), (i32, u32)>::new();
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let edge = edges.entry((a.min(b), a.max(b))).or_default();
                edge.0 += if a < b { 1 } else { -1 };
                edge.1 += 1;
            }
        }
        !self.triangles.is_empty() && edges.values().all(|&(balance, uses)| balance == 0 && uses == 2)
    }

    /// Wavefront OBJ: `v`, `vn` and `f v//vn` lines (1-based).
    pub fn to_obj(&self) -> String {
        let mut s = String::with_capacity(64 * (self.vertices.len() + self.triangles.len()));
        s.push_str("# sph surface\n");
        for v in &self.vertices {
            let _ = writeln!(s, "v {} {} {}", v[0], v[1], v[2]);
        }
        for n in &self.normals {
            let _ = writeln!(s, "vn {} {} {}", n[0], n[1], n[2]);
        }
        for t in &self.triangles {
            let _ = writeln!(s, "f {a}//{a} {b}//{b} {c}//{c}", a = t[0] + 1, b = t[1] + 1, c = t[2] + 1);
        }
        s
    }

    /// Legacy VTK (binary, big-endian, as the format requires): POLYDATA with
    /// the triangles and the normals.
    pub fn to_vtk(&self) -> Vec<u8> {
        let mut out = format!(
            "# vtk DataFile Version 3.0\nsph surface\nBINARY\nDATASET POLYDATA\nPOINTS {} double\n",
            self.vertices.len()
        )
        .into_bytes();
        for x in self.vertices.iter().flatten() {
            out.extend_from_slice(&x.to_be_bytes());
        }
        out.extend_from_slice(format!("\nPOLYGONS {} {}\n", self.triangles.len(), 4 * self.triangles.len()).as_bytes());
        for t in &self.triangles {
            for k in [3, t[0], t[1], t[2]] {
                out.extend_from_slice(&(k as i32).to_be_bytes());
            }
        }
        out.extend_from_slice(format!("\nPOINT_DATA {}\nNORMALS normals double\n", self.vertices.len()).as_bytes());
        for x in self.normals.iter().flatten() {
            out.extend_from_slice(&x.to_be_bytes());
        }
        out.push(b'\n');
        out
    }

    /// Binary little-endian PLY: double `x y z nx ny nz` per vertex, faces as
    /// lists of three `int` indices.
    pub fn to_ply(&self) -> Vec<u8> {
        let mut out = format!(
            "ply\nformat binary_little_endian 1.0\ncomment sph surface\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\nproperty double nx\nproperty double ny\nproperty double nz\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
            self.vertices.len(),
            self.triangles.len()
        )
        .into_bytes();
        for (v, n) in self.vertices.iter().zip(&self.normals) {
            for x in v.iter().chain(n) {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        for t in &self.triangles {
            out.push(3);
            for &k in t {
                out.extend_from_slice(&(k as i32).to_le_bytes());
            }
        }
        out
    }

    /// Refuses a mesh with a non-finite vertex or normal: what every writer
    /// of a mesh checks first.
    pub fn finite(&self) -> Result<(), crate::io::NonFinite> {
        let points: Vec<f64> = self.vertices.iter().flatten().copied().collect();
        let normals: Vec<f64> = self.normals.iter().flatten().copied().collect();
        crate::io::finite_values("vertex", &points, 3)?;
        crate::io::finite_values("normal", &normals, 3)
    }

    /// The mesh as a VTK XML PolyData file (`.vtp`), for ParaView series; a
    /// non-finite vertex is refused.
    pub fn to_vtp(&self) -> Result<Vec<u8>, crate::io::NonFinite> {
        let points: Vec<f64> = self.vertices.iter().flatten().copied().collect();
        let normals: Vec<f64> = self.normals.iter().flatten().copied().collect();
        crate::io::vtk::triangle_mesh(
            &points,
            &self.triangles,
            &[crate::io::vtk::Field::Vector("normals", &normals, 3)],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A block of `nx × ny × nz` lattice points of spacing `dx` from the origin
    /// (the first at `dx/2`), as fluid in a tank's corner.
    fn block(nx: usize, ny: usize, nz: usize, dx: f64) -> Vec<[f64; 3]> {
        let mut p = Vec::new();
        for i in 0..nx {
            for j in 0..ny {
                for k in 0..nz {
                    p.push([(i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx, (k as f64 + 0.5) * dx]);
                }
            }
        }
        p
    }

    /// The surface of still water is flat to half a spacing and encloses the
    /// water's volume within 2%; the mesh is closed and its normals point out.
    #[test]
    fn a_block_of_still_water_has_a_flat_closed_surface_of_its_volume() {
        let dx = 0.01;
        // 24 000 particles: the smoothing rounds the edges, and the volume it
        // takes there is 0.8% of this block's (2.3% of a 24 × 16 × 10 block's).
        let (nx, ny, nz) = (40, 30, 20);
        let p = block(nx, ny, nz, dx);
        let mesh = reconstruct(&p, dx, &SurfaceSettings::default()).unwrap();
        assert!(mesh.is_closed(), "the surface is not closed");
        let volume = (nx * ny * nz) as f64 * dx.powi(3);
        let error = mesh.volume() / volume - 1.0;
        assert!(error.abs() < 0.02, "volume {:.4e} against {volume:.4e} ({:+.2}%)", mesh.volume(), 100.0 * error);
        // The top, away from the edges the smoothing rounds: within dx/2 of the water's height.
        let top = nz as f64 * dx;
        let (lx, ly) = (nx as f64 * dx, ny as f64 * dx);
        let interior =
            |v: &[f64; 3]| v[0] > 3.0 * dx && v[0] < lx - 3.0 * dx && v[1] > 3.0 * dx && v[1] < ly - 3.0 * dx;
        let heights: Vec<f64> =
            mesh.vertices.iter().filter(|v| interior(v) && v[2] > 0.5 * top).map(|v| v[2]).collect();
        assert!(heights.len() > 100);
        let worst = heights.iter().map(|z| (z - top).abs()).fold(0.0, f64::max);
        assert!(worst < 0.5 * dx, "the top is off by {:.3} dx", worst / dx);
        // Outward normals: up on the top.
        let up = mesh.vertices.iter().zip(&mesh.normals).filter(|(v, _)| interior(v) && v[2] > 0.5 * top);
        assert!(up.clone().all(|(_, n)| n[2] > 0.9), "a top normal does not point up");
        // Without smoothing the corners stay sharp, and the volume is as close.
        let raw = reconstruct(&p, dx, &SurfaceSettings { smoothing_iterations: 0, ..Default::default() }).unwrap();
        assert!((raw.volume() / volume - 1.0).abs() < 0.02 && raw.is_closed());
    }

    /// The writers give what their formats say.
    #[test]
    fn the_writers_hold_every_vertex_and_triangle() {
        let mesh = TriangleMesh {
            vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
            normals: vec![[0.0, 0.0, 1.0]; 4],
        };
        assert!(mesh.is_closed());
        assert!((mesh.volume() - 1.0 / 6.0).abs() < 1e-15, "{}", mesh.volume());
        let obj = mesh.to_obj();
        assert_eq!(obj.lines().filter(|l| l.starts_with("v ")).count(), 4);
        assert!(obj.contains("f 1//1 3//3 2//2"));
        let ply = mesh.to_ply();
        let header_end = ply.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
        assert_eq!(ply.len() - header_end, 4 * 6 * 8 + 4 * (1 + 3 * 4));
        let vtk = mesh.to_vtk();
        assert!(vtk.starts_with(b"# vtk DataFile Version 3.0\n"));
        assert_eq!(&vtk[vtk.len() - 9..vtk.len() - 1], &1.0f64.to_be_bytes(), "the last normal's z");
        let mut open = mesh.clone();
        open.triangles.pop();
        assert!(!open.is_closed());
        let mut flipped = mesh.clone();
        flipped.triangles[0] = [0, 1, 2];
        assert!(!flipped.is_closed(), "an inconsistent orientation is not closed");
    }

    /// Bad settings are refused by name.
    #[test]
    fn bad_settings_are_refused() {
        let p = block(2, 2, 2, 0.1);
        let bad = SurfaceSettings { iso_threshold: 1.5, ..Default::default() };
        assert!(reconstruct(&p, 0.1, &bad).unwrap_err().to_string().contains("iso threshold = 1.5"));
        assert!(reconstruct(&p, -1.0, &SurfaceSettings::default()).unwrap_err().to_string().contains("spacing"));
        assert!(reconstruct(&[[f64::NAN, 0.0, 0.0]], 0.1, &SurfaceSettings::default()).is_err());
    }
}
