//! Prescribed rigid motions of wall bodies: where a point of the body is at
//! time `t`, and how fast it moves there (what the wall's particles carry
//! into the viscosity and the wall pressure).
//!
//! A motion is a rotation by `θ(t)` about an axis through a pivot, then a
//! displacement `d(t)`: a body point `p₀` (its place at `t = 0`, where the
//! motion is the identity) is at
//! ```text
//! p(t) = pivot + d(t) + R(θ(t)) (p₀ − pivot),   v(t) = d′(t) + θ′(t) k × (p(t) − pivot − d(t))
//! ```
//! with `k` the unit axis (z in 2D). The motions:
//! - **translation**: `d(t) = u t`, a constant velocity `u`;
//! - **piston**: `d(t) = ½ S sin(2πt/T) ê`, a stroke `S` (the full
//!   back-and-forth excursion) along `ê`, period `T`;
//! - **flap**: `θ(t) = θ₀ sin(2πt/T)` about a hinge;
//! - **rotation**: `θ(t) = ω t`;
//! - **series**: `d(t)` and `θ(t)` interpolated linearly between the rows of
//!   a table (`t, x, y[, z], angle` in degrees), held at the first and last
//!   rows outside it; the velocity is the slope of the current interval.

use crate::math::Vector;
use std::f64::consts::PI;

/// A prescribed rigid motion.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion<const D: usize> {
    /// A translation at a constant velocity (a towing carriage, a sliding plate).
    Translation {
        /// The velocity (m/s).
        velocity: Vector<D>,
    },
    /// A sinusoidal translation.
    Piston {
        /// The unit direction of the stroke.
        direction: Vector<D>,
        /// The full excursion `S` (m): the body moves ±S/2.
        stroke: f64,
        /// The period `T` (s).
        period: f64,
    },
    /// A sinusoidal rotation about a hinge.
    Flap {
        /// A point of the hinge's axis.
        hinge: Vector<D>,
        /// The hinge's axis (3D; z in 2D).
        axis: [f64; 3],
        /// The largest angle `θ₀` (degrees).
        amplitude_degrees: f64,
        /// The period `T` (s).
        period: f64,
    },
    /// A rotation at a constant rate.
    Rotation {
        /// A point of the axis.
        centre: Vector<D>,
        /// The axis (3D; z in 2D).
        axis: [f64; 3],
        /// The angular velocity `ω` (rad/s), counter-clockwise about the axis.
        omega: f64,
    },
    /// A table of displacements and angles.
    Series(Series<D>),
}

/// A motion's table: times (increasing), displacements and angles.
#[derive(Clone, Debug, PartialEq)]
pub struct Series<const D: usize> {
    /// The pivot the angles turn about.
    pub pivot: Vector<D>,
    /// The rotation axis (3D; z in 2D).
    pub axis: [f64; 3],
    /// Times (s), strictly increasing (an empty table holds the body still).
    pub t: Vec<f64>,
    /// Displacements at those times (m).
    pub displacement: Vec<Vector<D>>,
    /// Angles at those times (rad).
    pub angle: Vec<f64>,
}

/// Where a motion has taken the body at a time, and how fast it goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose<const D: usize> {
    /// The pivot (at `t = 0`).
    pub pivot: Vector<D>,
    /// The unit rotation axis.
    pub axis: [f64; 3],
    /// The displacement `d(t)`.
    pub displacement: Vector<D>,
    /// Its rate `d′(t)`.
    pub velocity: Vector<D>,
    /// Its second rate `d″(t)` (zero within a table's interval).
    pub acceleration: Vector<D>,
    /// The angle `θ(t)` (rad).
    pub angle: f64,
    /// Its rate `θ′(t)` (rad/s).
    pub angular_velocity: f64,
    /// Its second rate `θ″(t)` (rad/s²).
    pub angular_acceleration: f64,
}

impl<const D: usize> Motion<D> {
    /// The pose at time `t`.
    pub fn pose(&self, t: f64) -> Pose<D> {
        let still = |pivot: Vector<D>, axis: [f64; 3]| Pose {
            pivot,
            axis: unit(axis),
            displacement: Vector::zeros(),
            velocity: Vector::zeros(),
            acceleration: Vector::zeros(),
            angle: 0.0,
            angular_velocity: 0.0,
            angular_acceleration: 0.0,
        };
        match self {
            Motion::Translation { velocity } => {
                Pose { displacement: *velocity * t, velocity: *velocity, ..still(Vector::zeros(), [0.0, 0.0, 1.0]) }
            }
            Motion::Piston { direction, stroke, period } => {
                let w = 2.0 * PI / period;
                Pose {
                    displacement: *direction * (0.5 * stroke * (w * t).sin()),
                    velocity: *direction * (0.5 * stroke * w * (w * t).cos()),
                    acceleration: *direction * (-0.5 * stroke * w * w * (w * t).sin()),
                    ..still(Vector::zeros(), [0.0, 0.0, 1.0])
                }
            }
            Motion::Flap { hinge, axis, amplitude_degrees, period } => {
                let (w, a) = (2.0 * PI / period, amplitude_degrees.to_radians());
                Pose {
                    angle: a * (w * t).sin(),
                    angular_velocity: a * w * (w * t).cos(),
                    angular_acceleration: -a * w * w * (w * t).sin(),
                    ..still(*hinge, *axis)
                }
            }
            Motion::Rotation { centre, axis, omega } => {
                Pose { angle: omega * t, angular_velocity: *omega, ..still(*centre, *axis) }
            }
            Motion::Series(s) => {
                let n = s.t.len();
                let base = still(s.pivot, s.axis);
                if n == 0 {
                    return base;
                }
                if t <= s.t[0] || n == 1 {
                    return Pose { displacement: s.displacement[0], angle: s.angle[0], ..base };
                }
                if t >= s.t[n - 1] {
                    return Pose { displacement: s.displacement[n - 1], angle: s.angle[n - 1], ..base };
                }
                // The interval [t_k, t_k+1) holding t.
                let k = s.t.partition_point(|&tk| tk <= t) - 1;
                let span = s.t[k + 1] - s.t[k];
                let f = (t - s.t[k]) / span;
                let (d0, d1) = (s.displacement[k], s.displacement[k + 1]);
                let (a0, a1) = (s.angle[k], s.angle[k + 1]);
                Pose {
                    displacement: d0 + (d1 - d0) * f,
                    velocity: (d1 - d0) * (1.0 / span),
                    angle: a0 + (a1 - a0) * f,
                    angular_velocity: (a1 - a0) / span,
                    ..base
                }
            }
        }
    }
}

impl<const D: usize> Pose<D> {
    /// Where the body point `p0` (its place at `t = 0`) is.
    pub fn place(&self, p0: Vector<D>) -> Vector<D> {
        self.pivot + self.displacement + rotate(self.axis, self.angle, p0 - self.pivot)
    }

    /// A body direction `n0` (at `t = 0`) as it is turned now.
    pub fn turn(&self, n0: Vector<D>) -> Vector<D> {
        rotate(self.axis, self.angle, n0)
    }

    /// The velocity of the body point that is now at `p`:
    /// `d′ + θ′ k × r`, `r` from the moved pivot.
    pub fn velocity_at(&self, p: Vector<D>) -> Vector<D> {
        self.velocity + self.spin(p) * self.angular_velocity
    }

    /// The acceleration of the body point that is now at `p`:
    /// `d″ + θ″ k × r − θ′² r⊥`, with `r⊥` the part of `r` across the axis.
    pub fn acceleration_at(&self, p: Vector<D>) -> Vector<D> {
        let r = p - self.pivot - self.displacement;
        let k = Vector::<D>::from_fn(|c| if D == 2 { 0.0 } else { self.axis[c] });
        let across = r - k * k.dot(r);
        let w = self.angular_velocity;
        self.acceleration + self.spin(p) * self.angular_acceleration - across * (w * w)
    }

    /// `k × r` for the body point now at `p`.
    fn spin(&self, p: Vector<D>) -> Vector<D> {
        let r = p - self.pivot - self.displacement;
        let k = self.axis;
        Vector::<D>::from_fn(|c| match (D, c) {
            (2, 0) => -k[2] * r[1],
            (2, 1) => k[2] * r[0],
            (3, _) => k[(c + 1) % 3] * r[(c + 2) % 3] - k[(c + 2) % 3] * r[(c + 1) % 3],
            _ => 0.0,
        })
    }
}

fn unit(axis: [f64; 3]) -> [f64; 3] {
    let length = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if length > 0.0 { axis.map(|a| a / length) } else { [0.0, 0.0, 1.0] }
}

/// `v` turned by `angle` about the unit `axis` (Rodrigues; about z in 2D).
fn rotate<const D: usize>(axis: [f64; 3], angle: f64, v: Vector<D>) -> Vector<D> {
    let (s, c) = angle.sin_cos();
    match D {
        2 => Vector::from_fn(|k| if k == 0 { c * v[0] - s * v[1] } else { s * v[0] + c * v[1] }),
        3 => {
            let k = axis;
            let dot = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
            Vector::from_fn(|i| {
                let cross = k[(i + 1) % 3] * v[(i + 2) % 3] - k[(i + 2) % 3] * v[(i + 1) % 3];
                c * v[i] + s * cross + (1.0 - c) * dot * k[i]
            })
        }
        _ => v,
    }
}

/// Why a motion's table cannot be used.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[error("motion table {source_name}: {why}")]
pub struct SeriesError {
    /// The file.
    pub source_name: String,
    /// What is wrong, with the row.
    pub why: String,
}

impl<const D: usize> Series<D> {
    /// The table of a CSV text: a header `t, x, y[, z], angle` (angle in
    /// degrees; extra columns are refused), then at least one row, times
    /// strictly increasing, every value finite.
    pub fn parse(text: &str, source_name: &str, pivot: Vector<D>, axis: [f64; 3]) -> Result<Self, SeriesError> {
        let fail = |why: String| SeriesError { source_name: source_name.to_string(), why };
        let columns = D + 2;
        let mut lines = text.lines().map(str::trim).enumerate().filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let expected: Vec<&str> = ["t", "x", "y", "z"][..D + 1].iter().copied().chain(["angle"]).collect();
        match lines.next() {
            Some((_, header)) => {
                let names: Vec<&str> = header.split(',').map(str::trim).collect();
                if names != expected {
                    return Err(fail(format!("the header is `{header}`; expected `{}`", expected.join(","))));
                }
            }
            None => return Err(fail("it is empty; expected a header and rows".into())),
        }
        let mut series = Series { pivot, axis, t: Vec::new(), displacement: Vec::new(), angle: Vec::new() };
        for (number, line) in lines {
            let row = number + 1;
            let values: Result<Vec<f64>, _> = line.split(',').map(|v| v.trim().parse::<f64>()).collect();
            let values = values.map_err(|e| fail(format!("line {row}: {e}: `{line}`")))?;
            if values.len() != columns {
                return Err(fail(format!("line {row} has {} values; expected {columns}", values.len())));
            }
            if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                return Err(fail(format!("line {row}: the value {v} is not finite")));
            }
            if series.t.last().is_some_and(|&last| values[0] <= last) {
                return Err(fail(format!(
                    "line {row}: the time {} does not follow {}",
                    values[0],
                    series.t.last().unwrap()
                )));
            }
            series.t.push(values[0]);
            series.displacement.push(Vector::from_fn(|k| values[1 + k]));
            series.angle.push(values[D + 1].to_radians());
        }
        if series.t.is_empty() {
            return Err(fail("it has a header and no rows".into()));
        }
        Ok(series)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The velocity and acceleration of a moving point against the central
    /// differences of its place, and its turned direction against that of
    /// two of its points.
    fn check_velocity<const D: usize>(motion: &Motion<D>, p0: Vector<D>, times: &[f64]) {
        let h = 1e-6;
        for &t in times {
            let pose = motion.pose(t);
            let p = pose.place(p0);
            let at = |t: f64| motion.pose(t).place(p0);
            let numeric = (at(t + h) - at(t - h)) * (0.5 / h);
            let exact = pose.velocity_at(p);
            assert!((numeric - exact).norm() < 1e-6 * (1.0 + exact.norm()), "t = {t}: {exact:?} against {numeric:?}");
            let h2 = 1e-4;
            let numeric = (at(t + h2) - p * 2.0 + at(t - h2)) * (1.0 / (h2 * h2));
            let exact = pose.acceleration_at(p);
            assert!((numeric - exact).norm() < 1e-5 * (1.0 + exact.norm()), "t = {t}: {exact:?} against {numeric:?}");
            let n0 = Vector::<D>::from_fn(|k| 0.3 + k as f64);
            let turned = pose.place(p0 + n0) - p;
            assert!((pose.turn(n0) - turned).norm() < 1e-12, "t = {t}: turned direction");
        }
    }

    #[test]
    fn a_piston_moves_half_its_stroke_each_way_with_its_period() {
        let motion = Motion::<2>::Piston { direction: Vector::new([1.0, 0.0]), stroke: 0.02, period: 1.0 };
        let p0 = Vector::new([0.0, 0.1]);
        assert!((motion.pose(0.25).place(p0) - Vector::new([0.01, 0.1])).norm() < 1e-15);
        assert!((motion.pose(0.75).place(p0) - Vector::new([-0.01, 0.1])).norm() < 1e-15);
        assert!((motion.pose(1.0).place(p0) - p0).norm() < 1e-15);
        check_velocity(&motion, p0, &[0.0, 0.1, 0.37, 0.9]);
    }

    #[test]
    fn a_flap_and_a_rotation_turn_about_their_axes() {
        let flap = Motion::<2>::Flap {
            hinge: Vector::new([1.0, 0.0]),
            axis: [0.0, 0.0, 1.0],
            amplitude_degrees: 10.0,
            period: 2.0,
        };
        let tip = Vector::new([1.0, 1.0]);
        // At a quarter period the flap leans 10° counter-clockwise about its hinge.
        let leaned = flap.pose(0.5).place(tip);
        let a = 10f64.to_radians();
        assert!((leaned - Vector::new([1.0 - a.sin(), a.cos()])).norm() < 1e-14);
        check_velocity(&flap, tip, &[0.0, 0.3, 1.1]);
        let spin =
            Motion::<3>::Rotation { centre: Vector::new([0.0, 0.0, 1.0]), axis: [0.0, 0.0, 2.0], omega: 0.5 * PI };
        let p0 = Vector::new([1.0, 0.0, 3.0]);
        assert!((spin.pose(1.0).place(p0) - Vector::new([0.0, 1.0, 3.0])).norm() < 1e-14);
        check_velocity(&spin, p0, &[0.0, 0.4, 2.5]);
        let tilted = Motion::<3>::Rotation { centre: Vector::zeros(), axis: [1.0, 1.0, 1.0], omega: 1.3 };
        check_velocity(&tilted, Vector::new([0.2, -0.7, 0.4]), &[0.0, 0.8]);
    }

    #[test]
    fn a_table_is_interpolated_and_held_beyond_its_ends() {
        let text = "t,x,y,angle\n0,0,0,0\n# a comment\n1,0.1,0,90\n3,0.1,0.2,90\n";
        let motion = Motion::Series(Series::<2>::parse(text, "piston.csv", Vector::zeros(), [0.0, 0.0, 1.0]).unwrap());
        let p0 = Vector::new([1.0, 0.0]);
        let half = motion.pose(0.5);
        assert!((half.displacement - Vector::new([0.05, 0.0])).norm() < 1e-15);
        assert!((half.angle - 0.25 * PI).abs() < 1e-15 && (half.angular_velocity - 0.5 * PI).abs() < 1e-15);
        assert!((motion.pose(2.0).place(p0) - Vector::new([0.1, 1.1])).norm() < 1e-14);
        assert_eq!(motion.pose(9.0).place(p0), motion.pose(3.0).place(p0));
        assert_eq!(motion.pose(-1.0).velocity, Vector::zeros());
        check_velocity(&motion, p0, &[0.3, 1.7, 2.2]);
    }

    #[test]
    fn bad_tables_are_refused_with_the_line() {
        let parse =
            |text: &str| Series::<2>::parse(text, "m.csv", Vector::zeros(), [0.0, 0.0, 1.0]).unwrap_err().to_string();
        for (text, says) in [
            ("", "it is empty"),
            ("t,x,angle\n0,0,0\n", "expected `t,x,y,angle`"),
            ("t,x,y,angle\n", "no rows"),
            ("t,x,y,angle\n0,0,0,0\n0,1,0,0\n", "line 3: the time 0 does not follow 0"),
            ("t,x,y,angle\n0,0,0\n", "line 2 has 3 values"),
            ("t,x,y,angle\n0,0,nan,0\n", "not finite"),
            ("t,x,y,angle\n0,0,zero,0\n", "line 2: invalid float literal"),
        ] {
            let e = parse(text);
            assert!(e.starts_with("motion table m.csv: ") && e.contains(says), "{text:?}: {e}");
        }
    }
}
