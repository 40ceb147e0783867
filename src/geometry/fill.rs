//! Particles from meshes, on a scene's lattice: the points inside a closed
//! volume (fluid), and the points within a depth of a surface on its solid
//! side (the layers of a wall), with the normal towards the fluid and the
//! depth below the surface that wall models use.

use super::{FaceBins, Mesh};
use crate::interrupt::Interrupted;
use crate::math::Vector;
use rayon::prelude::*;

/// The lattice particles sit on: `origin + k·spacing` for integer `k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lattice<const D: usize> {
    /// A lattice point.
    pub origin: Vector<D>,
    /// The spacing (positive).
    pub spacing: f64,
}

impl<const D: usize> Lattice<D> {
    /// The lattice points in the box `[lo, hi]`, in lexicographic order (the
    /// last axis fastest).
    pub fn points_in(&self, lo: Vector<D>, hi: Vector<D>) -> Vec<Vector<D>> {
        let dx = self.spacing;
        let first: [i64; D] = std::array::from_fn(|k| ((lo[k] - self.origin[k]) / dx).ceil() as i64);
        let last: [i64; D] = std::array::from_fn(|k| ((hi[k] - self.origin[k]) / dx).floor() as i64);
        if (0..D).any(|k| last[k] < first[k]) {
            return Vec::new();
        }
        let mut out = Vec::new();
        let mut k = first;
        loop {
            out.push(Vector::from_fn(|a| self.origin[a] + k[a] as f64 * dx));
            let mut axis = D;
            loop {
                if axis == 0 {
                    return out;
                }
                axis -= 1;
                if k[axis] < last[axis] {
                    k[axis] += 1;
                    break;
                }
                k[axis] = first[axis];
            }
        }
    }
}

/// The lattice points inside the closed `mesh`.
///
/// The winding number is evaluated exactly only at the points within a
/// spacing of the surface (found through [`FaceBins`]) and at one point of
/// each connected set of the others: two neighbouring lattice points both
/// farther than a spacing from the surface have no surface between them
/// (it would pass within half a spacing of one), so a connected set of such
/// points is all inside or all outside.
pub fn volume_points<const D: usize>(mesh: &Mesh<D>, lattice: &Lattice<D>) -> Result<Vec<Vector<D>>, Interrupted> {
    let (lo, hi) = mesh.bounds();
    let dx = lattice.spacing;
    let first: [i64; D] = std::array::from_fn(|k| ((lo[k] - lattice.origin[k]) / dx).ceil() as i64);
    let last: [i64; D] = std::array::from_fn(|k| ((hi[k] - lattice.origin[k]) / dx).floor() as i64);
    if (0..D).any(|k| last[k] < first[k]) {
        return Ok(Vec::new());
    }
    let dims: [usize; D] = std::array::from_fn(|k| (last[k] - first[k] + 1) as usize);
    let points = lattice.points_in(lo, hi);
    debug_assert_eq!(points.len(), dims.iter().product::<usize>());
    let bins = FaceBins::new(mesh, dx);
    let near: Vec<bool> = points.par_iter().with_min_len(256).map(|&p| bins.closest_within(p, dx).is_some()).collect();
    let close: Vec<Vector<D>> = points.iter().zip(&near).filter(|(_, n)| **n).map(|(p, _)| *p).collect();
    let mut winding = mesh.winding_numbers(&close, "filling a mesh with lattice points")?.into_iter();
    let mut inside: Vec<Option<bool>> =
        near.iter().map(|&n| if n { winding.next().map(|w| w > 0.5) } else { None }).collect();
    // Strides of the lexicographic order (the last axis fastest).
    let mut stride = [1usize; D];
    for k in (0..D.saturating_sub(1)).rev() {
        stride[k] = stride[k + 1] * dims[k + 1];
    }
    let mut queue = Vec::new();
    for seed in 0..points.len() {
        if inside[seed].is_some() {
            continue;
        }
        let value = mesh.winding_number(points[seed]) > 0.5;
        inside[seed] = Some(value);
        queue.push(seed);
        while let Some(i) = queue.pop() {
            for k in 0..D {
                let c = (i / stride[k]) % dims[k];
                let mut visit = |j: usize| {
                    if inside[j].is_none() {
                        inside[j] = Some(value);
                        queue.push(j);
                    }
                };
                if c > 0 {
                    visit(i - stride[k]);
                }
                if c + 1 < dims[k] {
                    visit(i + stride[k]);
                }
            }
        }
    }
    Ok(points.into_iter().zip(inside).filter_map(|(p, keep)| (keep == Some(true)).then_some(p)).collect())
}

/// Which side of a closed surface is solid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solid {
    /// The mesh encloses the solid (an obstacle, a body): fluid outside.
    Inside,
    /// The mesh encloses the fluid (a tank's cavity): solid outside.
    Outside,
}

/// The particles of a wall: positions, the unit normal pointing into the
/// fluid, and the depth below the surface.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WallLayers<const D: usize> {
    /// Positions.
    pub position: Vec<Vector<D>>,
    /// Unit normals towards the fluid: towards the nearest point of the
    /// surface (on it, the face's normal).
    pub normal: Vec<Vector<D>>,
    /// Distances from the surface (≥ 0).
    pub depth: Vec<f64>,
}

/// The lattice points on the `solid` side of `mesh` within `depth` of its
/// surface (a point on the surface counts as solid): the layers a wall
/// needs for the kernel's support to be full.
pub fn wall_layers<const D: usize>(mesh: &Mesh<D>, lattice: &Lattice<D>, depth: f64, solid: Solid) -> WallLayers<D> {
    let (lo, hi) = mesh.bounds();
    let margin = if solid == Solid::Outside { depth } else { 0.0 };
    let candidates = lattice.points_in(lo - Vector::splat(margin), hi + Vector::splat(margin));
    let bins = FaceBins::new(mesh, depth.max(lattice.spacing));
    let kept: Vec<Option<(Vector<D>, Vector<D>, f64)>> = candidates
        .par_iter()
        .with_min_len(64)
        .map(|&p| {
            let near = bins.closest_within(p, depth)?;
            let w = mesh.winding_number(p);
            let on_solid_side = match solid {
                Solid::Inside => w >= 0.5 || near.distance == 0.0,
                Solid::Outside => w <= 0.5 || near.distance == 0.0,
            };
            if !on_solid_side {
                return None;
            }
            // Towards the nearest point of the surface, which is towards the
            // fluid (the distance's gradient); on the surface, the face's normal.
            let normal = if near.distance > 1e-9 * lattice.spacing {
                (near.point - p) * (1.0 / near.distance)
            } else if solid == Solid::Inside {
                mesh.normal(near.face)
            } else {
                mesh.normal(near.face) * -1.0
            };
            Some((p, normal, near.distance))
        })
        .collect();
    let mut out = WallLayers::default();
    for (p, n, d) in kept.into_iter().flatten() {
        out.position.push(p);
        out.normal.push(n);
        out.depth.push(d);
    }
    out
}

/// Whether each point is farther than `clearance` from the surface of `mesh`.
pub fn clear_of<const D: usize>(mesh: &Mesh<D>, points: &[Vector<D>], clearance: f64) -> Vec<bool> {
    let bins = FaceBins::new(mesh, clearance.max(1e-12));
    points.par_iter().with_min_len(64).map(|&p| bins.closest_within(p, clearance).is_none()).collect()
}

/// Whether each of `points` lies within `radius` of one of `centres`
/// (binned on a grid of cells `radius` wide).
pub fn near_any<const D: usize>(points: &[Vector<D>], centres: &[Vector<D>], radius: f64) -> Vec<bool> {
    use std::collections::HashMap;
    let cell = |x: Vector<D>| -> [i64; D] { std::array::from_fn(|k| (x[k] / radius).floor() as i64) };
    let mut bins: HashMap<[i64; D], Vec<Vector<D>>> = HashMap::new();
    for &c in centres {
        bins.entry(cell(c)).or_default().push(c);
    }
    let r2 = radius * radius;
    points
        .par_iter()
        .with_min_len(64)
        .map(|&p| {
            let home = cell(p);
            (0..3usize.pow(D as u32)).any(|code| {
                let key: [i64; D] = std::array::from_fn(|k| home[k] + (code / 3usize.pow(k as u32) % 3) as i64 - 1);
                bins.get(&key).is_some_and(|cs| cs.iter().any(|&c| (c - p).norm_squared() < r2))
            })
        })
        .collect()
}
