//! The closest point on a segment or a triangle to a point (Ericson 2005,
//! *Real-Time Collision Detection*, §5.1.2 and §5.1.5): the triangle's
//! Voronoi regions are tested in turn (three vertices, three edges, the
//! face) with barycentric coordinates from dot products only, so that the
//! answer is exact at edges and vertices and never divides by a zero area.

use crate::math::Vector;

/// The point of segment `[a, b]` closest to `p`.
pub fn closest_on_segment<const D: usize>(p: Vector<D>, a: Vector<D>, b: Vector<D>) -> Vector<D> {
    let ab = b - a;
    let length_squared = ab.norm_squared();
    if length_squared == 0.0 {
        return a;
    }
    let t = ((p - a).dot(ab) / length_squared).clamp(0.0, 1.0);
    a + ab * t
}

/// The point of triangle `(a, b, c)` closest to `p`.
pub fn closest_on_triangle(p: Vector<3>, a: Vector<3>, b: Vector<3>, c: Vector<3>) -> Vector<3> {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denominator = 1.0 / (va + vb + vc);
    a + ab * (vb * denominator) + ac * (vc * denominator)
}

/// The point of `face` (a segment in 2D, a triangle in 3D) closest to `p`.
pub fn closest_on_face<const D: usize>(p: Vector<D>, face: &[Vector<D>; D]) -> Vector<D> {
    match D {
        2 => closest_on_segment(p, face[0], face[1]),
        3 => {
            let to3 = |v: Vector<D>| Vector::<3>::from_fn(|k| v[k]);
            let q = closest_on_triangle(to3(p), to3(face[0]), to3(face[1]), to3(face[2]));
            Vector::from_fn(|k| q[k])
        }
        _ => panic!("faces are segments (2D) or triangles (3D), not {D}D"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn v3(x: f64, y: f64, z: f64) -> Vector<3> {
        Vector::new([x, y, z])
    }

    /// The closest point by brute force: the best of a fine barycentric grid,
    /// polished along the grid's neighbours.
    fn brute(p: Vector<3>, a: Vector<3>, b: Vector<3>, c: Vector<3>) -> f64 {
        let n = 400;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            for j in 0..=(n - i) {
                let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                let q = a + (b - a) * u + (c - a) * v;
                best = best.min((p - q).norm());
            }
        }
        best
    }

    #[test]
    fn the_closest_point_on_a_triangle_matches_a_fine_search() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let mut r = || rng.random_range(-1.5..1.5);
        for _ in 0..60 {
            let (a, b, c) = (v3(r(), r(), r()), v3(r(), r(), r()), v3(r(), r(), r()));
            let p = v3(2.0 * r(), 2.0 * r(), 2.0 * r());
            let q = closest_on_triangle(p, a, b, c);
            let found = (p - q).norm();
            let expected = brute(p, a, b, c);
            // The grid's points are at most its spacing from the true closest point.
            assert!(found <= expected + 1e-12, "{found} beyond the search's {expected}");
            assert!(found >= expected - 0.02, "{found} well below the search's {expected}");
        }
    }

    #[test]
    fn vertices_edges_and_the_face_are_each_closest_somewhere() {
        let (a, b, c) = (v3(0.0, 0.0, 0.0), v3(1.0, 0.0, 0.0), v3(0.0, 1.0, 0.0));
        assert_eq!(closest_on_triangle(v3(-1.0, -1.0, 0.5), a, b, c), a);
        assert_eq!(closest_on_triangle(v3(2.0, -0.5, 0.0), a, b, c), b);
        assert_eq!(closest_on_triangle(v3(-0.2, 3.0, -1.0), a, b, c), c);
        assert_eq!(closest_on_triangle(v3(0.5, -2.0, 1.0), a, b, c), v3(0.5, 0.0, 0.0));
        assert_eq!(closest_on_triangle(v3(1.0, 1.0, 0.0), a, b, c), v3(0.5, 0.5, 0.0));
        assert_eq!(closest_on_triangle(v3(0.25, 0.25, 3.0), a, b, c), v3(0.25, 0.25, 0.0));
        assert_eq!(
            closest_on_segment(Vector::new([0.3, 2.0]), Vector::zeros(), Vector::new([1.0, 0.0])),
            Vector::new([0.3, 0.0])
        );
    }
}
