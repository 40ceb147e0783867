//! Generalised winding numbers (Jacobson, Kavan & Sorkine-Hornung 2013,
//! "Robust inside-outside segmentation using generalized winding numbers",
//! ACM Trans. Graph. 32, 33): the winding number of a closed surface about a
//! point is the sum over its faces of the solid angle each subtends, over
//! 4π (in 2D the angle each segment subtends, over 2π). It is 1 inside, 0
//! outside and ½ on the surface, exactly for a closed surface and smoothly
//! where a surface has small holes, so `|w| > ½` is a robust inside test with
//! no rays, no degenerate cases at edges or vertices.
//!
//! The solid angle of a triangle `(a, b, c)` seen from `p` (van Oosterom &
//! Strackee 1983, IEEE Trans. Biomed. Eng. 30, 125), with `A = a − p` etc.:
//! ```text
//! tan(Ω/2) = A·(B×C) / (|A||B||C| + (A·B)|C| + (B·C)|A| + (C·A)|B|)
//! ```
//! taken with `atan2` so that `Ω ∈ (−2π, 2π]`; a segment's angle is
//! `atan2(A×B, A·B)`. A face seen edge-on (`p` in its plane or on its line)
//! counts zero, so that a point on a face of a closed surface gets ½ from
//! the others.

use crate::math::Vector;
use std::f64::consts::PI;

/// The signed solid angle (3D) of triangle `face`, or the signed angle (2D)
/// of segment `face`, seen from `p`, over the full angle (4π, 2π): the
/// face's share of the winding number at `p`.
pub fn face_winding<const D: usize>(p: Vector<D>, face: &[Vector<D>; D]) -> f64 {
    match D {
        2 => {
            let (a, b) = (face[0] - p, face[1] - p);
            let cross = a[0] * b[1] - a[1] * b[0];
            // Seen edge-on (on the segment's line) a segment subtends nothing.
            if cross == 0.0 { 0.0 } else { cross.atan2(a.dot(b)) / (2.0 * PI) }
        }
        3 => {
            let (a, b, c) = (face[0] - p, face[1] - p, face[2] - p);
            let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
            let det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0]);
            let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
            // Seen edge-on (in the triangle's plane) a triangle subtends nothing.
            if det == 0.0 { 0.0 } else { 2.0 * det.atan2(den) / (4.0 * PI) }
        }
        _ => panic!("faces are segments (2D) or triangles (3D), not {D}D"),
    }
}

/// The winding number at `p` of the surface whose faces are `faces`.
pub fn winding_number<const D: usize>(p: Vector<D>, faces: impl Iterator<Item = [Vector<D>; D]>) -> f64 {
    faces.map(|face| face_winding(p, &face)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v3(x: f64, y: f64, z: f64) -> Vector<3> {
        Vector::new([x, y, z])
    }

    /// The unit cube's 12 triangles, counter-clockwise seen from outside.
    fn cube() -> Vec<[Vector<3>; 3]> {
        let c = |i: usize| v3((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64);
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        quads.iter().flat_map(|q| [[c(q[0]), c(q[1]), c(q[2])], [c(q[0]), c(q[2]), c(q[3])]]).collect()
    }

    #[test]
    fn one_inside_a_cube_zero_outside_a_half_on_a_face() {
        let faces = cube();
        let w = |p: Vector<3>| winding_number(p, faces.iter().copied());
        for p in [v3(0.5, 0.5, 0.5), v3(0.01, 0.99, 0.5), v3(0.999, 0.001, 0.999)] {
            assert!((w(p) - 1.0).abs() < 1e-12, "inside {p:?}: {}", w(p));
        }
        for p in [v3(1.5, 0.5, 0.5), v3(-0.01, 0.5, 0.5), v3(10.0, -3.0, 7.0)] {
            assert!(w(p).abs() < 1e-12, "outside {p:?}: {}", w(p));
        }
        assert!((w(v3(0.5, 0.5, 0.0)) - 0.5).abs() < 1e-12, "on a face: {}", w(v3(0.5, 0.5, 0.0)));
        // Turned inside out, the cube winds −1 about its inside.
        let turned: Vec<[Vector<3>; 3]> = faces.iter().map(|f| [f[0], f[2], f[1]]).collect();
        assert!((winding_number(v3(0.5, 0.5, 0.5), turned.into_iter()) + 1.0).abs() < 1e-12);
    }

    #[test]
    fn an_octant_of_a_triangle_is_an_eighth_of_the_sphere() {
        // The triangle of the three unit axes seen from the origin subtends π/2 sr.
        let face = [v3(1.0, 0.0, 0.0), v3(0.0, 1.0, 0.0), v3(0.0, 0.0, 1.0)];
        assert!((face_winding(Vector::zeros(), &face) - 0.125).abs() < 1e-15);
    }

    #[test]
    fn a_square_winds_once_about_its_inside() {
        let c = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]].map(Vector::<2>::new);
        let faces = || (0..4).map(|k| [c[k], c[(k + 1) % 4]]);
        assert!((winding_number(Vector::new([0.3, 0.9]), faces()) - 1.0).abs() < 1e-12);
        assert!(winding_number(Vector::new([1.3, 0.9]), faces()).abs() < 1e-12);
        assert!((winding_number(Vector::new([0.5, 0.0]), faces()) - 0.5).abs() < 1e-12);
    }
}
