//! Unit quaternions for the orientation of rigid bodies (Hamilton's
//! convention, `q = w + x i + y j + z k`); in 2D a rotation about z.

use crate::math::Vector;

/// A rotation as a unit quaternion `[w, x, y, z]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quaternion(pub [f64; 4]);

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Self = Self([1.0, 0.0, 0.0, 0.0]);

    /// The rotation by `angle` (rad) about the unit `axis`.
    pub fn from_axis_angle(axis: [f64; 3], angle: f64) -> Self {
        let (s, c) = (0.5 * angle).sin_cos();
        Self([c, s * axis[0], s * axis[1], s * axis[2]])
    }

    /// The rotation by the rotation vector `w` (axis `w/|w|`, angle `|w|`),
    /// the exponential map: what a constant angular velocity `ω` turns in
    /// `dt` with `w = ω dt`.
    pub fn from_rotation_vector(w: [f64; 3]) -> Self {
        let angle = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        if angle == 0.0 {
            return Self::IDENTITY;
        }
        Self::from_axis_angle(w.map(|c| c / angle), angle)
    }

    /// `self ⊗ other`: `other`'s rotation, then `self`'s.
    pub fn then_after(self, other: Self) -> Self {
        let [a0, a1, a2, a3] = self.0;
        let [b0, b1, b2, b3] = other.0;
        Self([
            a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
        ])
    }

    /// The same rotation scaled back to unit length (against drift over many steps).
    pub fn normalised(self) -> Self {
        let n = self.0.iter().map(|c| c * c).sum::<f64>().sqrt();
        Self(self.0.map(|c| c / n))
    }

    /// The rotation matrix `R`, rows.
    pub fn matrix(self) -> [[f64; 3]; 3] {
        let [w, x, y, z] = self.0;
        [
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
            [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
            [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
        ]
    }

    /// `R v` for a vector of `D ≤ 3` components (in 2D the plane's part).
    pub fn rotate<const D: usize>(self, v: Vector<D>) -> Vector<D> {
        let r = self.matrix();
        let v3 = to3(v);
        Vector::from_fn(|i| r[i][0] * v3[0] + r[i][1] * v3[1] + r[i][2] * v3[2])
    }

    /// The angle about z (rad, in (−π, π]): a 2D body's orientation.
    pub fn angle_about_z(self) -> f64 {
        let [w, _, _, z] = self.0;
        2.0 * z.atan2(w)
    }
}

/// `v` with zeros for the components beyond `D`.
pub fn to3<const D: usize>(v: Vector<D>) -> [f64; 3] {
    std::array::from_fn(|k| if k < D { v[k] } else { 0.0 })
}

/// The first `D` components of `v`.
pub fn from3<const D: usize>(v: [f64; 3]) -> Vector<D> {
    Vector::from_fn(|k| v[k])
}

/// `a × b`.
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// `M v`.
pub fn apply(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

/// `Mᵀ v`.
pub fn apply_transposed(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-14)
    }

    #[test]
    fn a_quarter_turn_about_z_takes_x_to_y() {
        let q = Quaternion::from_axis_angle([0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2);
        let v = q.rotate(Vector::new([1.0, 0.0, 0.0]));
        assert!(close(v.0, [0.0, 1.0, 0.0]), "{v:?}");
        let v2 = q.rotate(Vector::new([1.0, 0.0]));
        assert!((v2[0]).abs() < 1e-15 && (v2[1] - 1.0).abs() < 1e-15);
        assert!((q.angle_about_z() - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    #[test]
    fn products_compose_rotations_and_the_matrix_is_orthogonal() {
        let a = Quaternion::from_axis_angle([0.0, 1.0, 0.0], 0.7);
        let b = Quaternion::from_rotation_vector([0.3, -0.2, 0.5]);
        let v = Vector::new([0.4, -1.3, 2.2]);
        let composed = a.then_after(b).rotate(v);
        let stepwise = a.rotate(b.rotate(v));
        assert!(close(composed.0, stepwise.0), "{composed:?} vs {stepwise:?}");
        let r = a.then_after(b).matrix();
        for i in 0..3 {
            for j in 0..3 {
                let dot: f64 = (0..3).map(|k| r[i][k] * r[j][k]).sum();
                assert!((dot - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
        // The transpose undoes the rotation.
        let back = apply_transposed(&r, apply(&r, v.0));
        assert!(close(back, v.0));
        // Rodrigues' rotation of v about w by |w| is the quaternion's.
        let w = [0.3, -0.2, 0.5];
        let angle = (0.38f64).sqrt();
        let k = w.map(|c| c / angle);
        let (s, c) = angle.sin_cos();
        let kv = cross(k, v.0);
        let kdv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
        let rodrigues: [f64; 3] = std::array::from_fn(|i| c * v[i] + s * kv[i] + (1.0 - c) * kdv * k[i]);
        assert!(close(b.rotate(v).0, rodrigues));
    }
}
