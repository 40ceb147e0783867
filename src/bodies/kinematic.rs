//! A wall body moved by a prescribed motion: its particles' places at
//! `t = 0` (by id) and the pose the motion gives now.

use super::motion::{Motion, Pose};
use crate::math::Vector;

/// A wall body whose particles follow a [`Motion`]: the particles with ids
/// `first_id..first_id + reference.len()`.
#[derive(Clone, Debug, PartialEq)]
pub struct Kinematic<const D: usize> {
    /// The body's name in outputs.
    pub name: String,
    /// How it moves.
    pub motion: Motion<D>,
    /// The id of its first particle.
    pub first_id: u64,
    /// Its particles' positions at `t = 0`, by `id − first_id`.
    pub reference: Vec<Vector<D>>,
    /// Their wall normals at `t = 0`.
    pub reference_normal: Vec<Vector<D>>,
    /// The pose at the time of the state.
    pub pose: Pose<D>,
}

impl<const D: usize> Kinematic<D> {
    /// A body at its pose at `t = 0`.
    pub fn new(
        name: String,
        motion: Motion<D>,
        first_id: u64,
        reference: Vec<Vector<D>>,
        reference_normal: Vec<Vector<D>>,
    ) -> Self {
        let pose = motion.pose(0.0);
        Self { name, motion, first_id, reference, reference_normal, pose }
    }

    /// The index of particle `id` in the body, if it is one of its particles.
    pub fn index_of(&self, id: u64) -> Option<usize> {
        let k = id.checked_sub(self.first_id)?;
        (k < self.reference.len() as u64).then_some(k as usize)
    }

    /// Moves the body to its pose at `t`.
    pub fn move_to(&mut self, t: f64) {
        self.pose = self.motion.pose(t);
    }

    /// The place, velocity and normal of the body's particle `k` now.
    pub fn particle(&self, k: usize) -> (Vector<D>, Vector<D>, Vector<D>) {
        let x = self.pose.place(self.reference[k]);
        (x, self.pose.velocity_at(x), self.pose.turn(self.reference_normal[k]))
    }
}

/// The body that owns particle `id`, and the particle's index in it.
pub fn owner_of<const D: usize>(bodies: &[Kinematic<D>], id: u64) -> Option<(&Kinematic<D>, usize)> {
    bodies.iter().find_map(|b| b.index_of(id).map(|k| (b, k)))
}
