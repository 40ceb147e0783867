//! The particle set, stored as a struct of arrays.
//!
//! Index `i` names particle `i` in every field for as long as the set is not
//! reordered; [`Particles::id`] is the stable name that survives reordering and is
//! written to every output.

use crate::math::Vector;

/// A set of SPH particles in `D` dimensions, one `Vec` per field.
///
/// All fields always have the same length. Use [`Particles::push`] or
/// [`Particles::from_positions`] to build one.
///
/// ```
/// use sph::{math::Vector, particles::Particles};
/// let p = Particles::<2>::from_positions(vec![Vector::new([0.25, 0.5]), Vector::new([0.75, 0.5])], 0.5);
/// assert_eq!(p.len(), 2);
/// assert_eq!(p.id, vec![0, 1]);
/// assert_eq!(p.mass, vec![0.5, 0.5]);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles<const D: usize> {
    /// Positions.
    pub position: Vec<Vector<D>>,
    /// Velocities.
    pub velocity: Vec<Vector<D>>,
    /// Masses.
    pub mass: Vec<f64>,
    /// Mass densities.
    pub density: Vec<f64>,
    /// Pressures.
    pub pressure: Vec<f64>,
    /// Stable identifiers, kept through reordering.
    pub id: Vec<u64>,
}

impl<const D: usize> Particles<D> {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty set with room for `n` particles.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            position: Vec::with_capacity(n),
            velocity: Vec::with_capacity(n),
            mass: Vec::with_capacity(n),
            density: Vec::with_capacity(n),
            pressure: Vec::with_capacity(n),
            id: Vec::with_capacity(n),
        }
    }

    /// Particles at rest at `positions`, each of mass `mass`, with ids `0..n`
    /// and zero density and pressure.
    pub fn from_positions(positions: Vec<Vector<D>>, mass: f64) -> Self {
        let n = positions.len();
        Self {
            position: positions,
            velocity: vec![Vector::zeros(); n],
            mass: vec![mass; n],
            density: vec![0.0; n],
            pressure: vec![0.0; n],
            id: (0..n as u64).collect(),
        }
    }

    /// Appends one particle.
    pub fn push(&mut self, particle: Particle<D>) {
        self.position.push(particle.position);
        self.velocity.push(particle.velocity);
        self.mass.push(particle.mass);
        self.density.push(particle.density);
        self.pressure.push(particle.pressure);
        self.id.push(particle.id);
    }

    /// The number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Particle `i` as a value.
    pub fn get(&self, i: usize) -> Particle<D> {
        Particle {
            id: self.id[i],
            mass: self.mass[i],
            position: self.position[i],
            velocity: self.velocity[i],
            density: self.density[i],
            pressure: self.pressure[i],
        }
    }

    /// The total mass.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// Reorders every field so that new particle `k` is old particle `order[k]`.
    ///
    /// `order` must be a permutation of `0..len()`; this is checked.
    pub fn permute(&mut self, order: &[usize]) {
        assert!(is_permutation(order, self.len()), "Particles::permute needs a permutation of 0..{}", self.len());
        self.select(order);
    }

    /// Keeps only the particles for which `keep(i)` is true, in their order.
    pub fn retain(&mut self, keep: impl Fn(usize) -> bool) {
        let order: Vec<usize> = (0..self.len()).filter(|&i| keep(i)).collect();
        self.select(&order);
    }

    /// Replaces the set by particles `order[0], order[1], ...` of the old set.
    fn select(&mut self, order: &[usize]) {
        permute_field(&mut self.position, order);
        permute_field(&mut self.velocity, order);
        permute_field(&mut self.mass, order);
        permute_field(&mut self.density, order);
        permute_field(&mut self.pressure, order);
        permute_field(&mut self.id, order);
    }
}

/// One particle's fields, for building a set or reading one entry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Particle<const D: usize> {
    /// Stable identifier.
    pub id: u64,
    /// Mass.
    pub mass: f64,
    /// Position.
    pub position: Vector<D>,
    /// Velocity.
    pub velocity: Vector<D>,
    /// Mass density.
    pub density: f64,
    /// Pressure.
    pub pressure: f64,
}

/// Replaces `field` by `field[order[0]], field[order[1]], ...`.
pub fn permute_field<T: Copy>(field: &mut Vec<T>, order: &[usize]) {
    let reordered: Vec<T> = order.iter().map(|&k| field[k]).collect();
    *field = reordered;
}

/// Whether `order` holds every index of `0..n` exactly once.
pub fn is_permutation(order: &[usize], n: usize) -> bool {
    if order.len() != n {
        return false;
    }
    let mut seen = vec![false; n];
    order.iter().all(|&k| k < n && !std::mem::replace(&mut seen[k], true))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn three() -> Particles<2> {
        let mut p = Particles::from_positions(
            vec![Vector::new([0.0, 0.0]), Vector::new([1.0, 0.0]), Vector::new([2.0, 0.0])],
            1.0,
        );
        p.density = vec![10.0, 11.0, 12.0];
        p.mass = vec![1.0, 2.0, 3.0];
        p
    }

    #[test]
    fn permute_moves_every_field_and_keeps_ids() {
        let mut p = three();
        p.permute(&[2, 0, 1]);
        assert_eq!(p.id, vec![2, 0, 1]);
        assert_eq!(p.density, vec![12.0, 10.0, 11.0]);
        assert_eq!(p.mass, vec![3.0, 1.0, 2.0]);
        assert_eq!(p.position[0], Vector::new([2.0, 0.0]));
        assert_eq!(p.total_mass(), 6.0);
    }

    #[test]
    #[should_panic(expected = "permutation")]
    fn permute_refuses_a_non_permutation() {
        three().permute(&[0, 0, 1]);
    }

    #[test]
    fn retain_and_push() {
        let mut p = three();
        p.retain(|i| i != 1);
        assert_eq!(p.id, vec![0, 2]);
        let q = p.get(1);
        p.push(Particle { id: 7, ..q });
        assert_eq!(p.len(), 3);
        assert_eq!(p.get(2).density, 12.0);
        assert!(is_permutation(&[1, 0], 2));
        assert!(!is_permutation(&[1, 2], 2));
    }
}
