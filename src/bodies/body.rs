//! A body of wall particles: still, moved by a prescribed motion, or
//! floating; its particles by id, their places at `t = 0`, and the load the
//! fluid puts on it.

use super::motion::{Motion, Pose};
use super::quaternion::Quaternion;
use super::rigid::{Load, Rigid};
use crate::math::Vector;

/// How a body moves.
#[derive(Clone, Debug, PartialEq)]
pub enum BodyKind<const D: usize> {
    /// It stays where it was built (a named wall, for its load).
    Still,
    /// It follows a prescribed motion; `pose` is where the motion has it now.
    Moving {
        /// The motion.
        motion: Motion<D>,
        /// Its pose at the time of the state.
        pose: Pose<D>,
    },
    /// It moves under the fluid's load and gravity.
    Floating(Rigid<D>),
}

/// A body: the wall particles with ids `first_id..first_id + reference.len()`.
#[derive(Clone, Debug, PartialEq)]
pub struct Body<const D: usize> {
    /// The body's name in outputs.
    pub name: String,
    /// How it moves.
    pub kind: BodyKind<D>,
    /// The id of its first particle.
    pub first_id: u64,
    /// Its particles' positions at `t = 0`, by `id − first_id`.
    pub reference: Vec<Vector<D>>,
    /// Their wall normals at `t = 0`.
    pub reference_normal: Vec<Vector<D>>,
    /// The point its torque is taken about at `t = 0`: the centre of mass of
    /// a floating body, the centroid of its particles otherwise.
    pub reference_centre: Vector<D>,
    /// The fluid's force and torque on it, from the last rates.
    pub load: Load<D>,
}

/// Where a body is and how it moves, in the columns of `bodies.csv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame<const D: usize> {
    /// The centre (of mass, for a floating body).
    pub centre: Vector<D>,
    /// The orientation relative to `t = 0`.
    pub orientation: Quaternion,
    /// The centre's velocity.
    pub velocity: Vector<D>,
    /// The angular velocity (rad/s; z in 2D).
    pub angular_velocity: [f64; 3],
}

impl<const D: usize> Body<D> {
    /// A body at its place at `t = 0`, with no load yet.
    pub fn new(
        name: String,
        kind: BodyKind<D>,
        first_id: u64,
        reference: Vec<Vector<D>>,
        reference_normal: Vec<Vector<D>>,
    ) -> Self {
        let centre = match &kind {
            BodyKind::Floating(rigid) => rigid.initial_centre,
            _ if reference.is_empty() => Vector::zeros(),
            _ => reference.iter().copied().sum::<Vector<D>>() * (1.0 / reference.len() as f64),
        };
        let mut body =
            Self { name, kind, first_id, reference, reference_normal, reference_centre: centre, load: Load::default() };
        body.move_to(0.0);
        body
    }

    /// Whether its particles move (a floating or a moving body).
    pub fn moves(&self) -> bool {
        !matches!(self.kind, BodyKind::Still)
    }

    /// The index of particle `id` in the body, if it is one of its particles.
    pub fn index_of(&self, id: u64) -> Option<usize> {
        let k = id.checked_sub(self.first_id)?;
        (k < self.reference.len() as u64).then_some(k as usize)
    }

    /// Moves a body with a prescribed motion to its pose at `t` (a floating
    /// body moves by its own drift).
    pub fn move_to(&mut self, t: f64) {
        if let BodyKind::Moving { motion, pose } = &mut self.kind {
            *pose = motion.pose(t);
        }
    }

    /// Where the body point `p0` (its place at `t = 0`) is now.
    pub fn place(&self, p0: Vector<D>) -> Vector<D> {
        match &self.kind {
            BodyKind::Still => p0,
            BodyKind::Moving { pose, .. } => pose.place(p0),
            BodyKind::Floating(rigid) => rigid.place(p0),
        }
    }

    /// The place, velocity and normal of the body's particle `k` now.
    pub fn particle(&self, k: usize) -> (Vector<D>, Vector<D>, Vector<D>) {
        let (p0, n0) = (self.reference[k], self.reference_normal[k]);
        match &self.kind {
            BodyKind::Still => (p0, Vector::zeros(), n0),
            BodyKind::Moving { pose, .. } => {
                let x = pose.place(p0);
                (x, pose.velocity_at(x), pose.turn(n0))
            }
            BodyKind::Floating(rigid) => {
                let x = rigid.place(p0);
                (x, rigid.velocity_at(x), rigid.orientation.rotate(n0))
            }
        }
    }

    /// The acceleration of the body point now at `x` that the wall pressure
    /// takes (Adami et al. 2012, eq. 27): a prescribed motion's, or a floating
    /// body's from the loads it has taken ([`Rigid::take_load`], relaxed so
    /// that the loop through its own wall pressure converges).
    pub fn wall_acceleration_at(&self, x: Vector<D>) -> Vector<D> {
        match &self.kind {
            BodyKind::Moving { pose, .. } => pose.acceleration_at(x),
            BodyKind::Floating(rigid) => rigid.point_acceleration(x),
            BodyKind::Still => Vector::zeros(),
        }
    }

    /// The centre its torque is taken about, now.
    pub fn centre(&self) -> Vector<D> {
        self.place(self.reference_centre)
    }

    /// Where it is and how it moves now.
    pub fn frame(&self) -> Frame<D> {
        let centre = self.centre();
        match &self.kind {
            BodyKind::Still => Frame {
                centre,
                orientation: Quaternion::IDENTITY,
                velocity: Vector::zeros(),
                angular_velocity: [0.0; 3],
            },
            BodyKind::Moving { pose, .. } => Frame {
                centre,
                orientation: Quaternion::from_axis_angle(pose.axis, pose.angle),
                velocity: pose.velocity_at(centre),
                angular_velocity: pose.axis.map(|k| k * pose.angular_velocity),
            },
            BodyKind::Floating(rigid) => Frame {
                centre,
                orientation: rigid.orientation,
                velocity: rigid.velocity,
                angular_velocity: rigid.angular_velocity,
            },
        }
    }
}

/// The body that owns particle `id`, its index among the bodies, and the
/// particle's index in it.
pub fn owner_of<const D: usize>(bodies: &[Body<D>], id: u64) -> Option<(usize, usize)> {
    bodies.iter().enumerate().find_map(|(b, body)| body.index_of(id).map(|k| (b, k)))
}
