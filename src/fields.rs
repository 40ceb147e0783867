//! The registry of per-particle fields: one list of a particle set's arrays
//! that permuting, packing for another rank and unpacking walk, so a field
//! added to a solver is added in one place and travels everywhere.
//!
//! A particle set implements [`PerParticle`] by listing its arrays; then
//! [`select`] keeps and reorders particles, [`pack`] writes chosen particles
//! as one message and [`unpack`] appends a message's particles.

use crate::comm::wire::{Wire, decode, encode};
use crate::math::Vector;

/// One per-particle array, to read.
pub enum Field<'a, const D: usize> {
    /// Vectors (positions, velocities, …).
    Vector(&'a Vec<Vector<D>>),
    /// Scalars (mass, density, …).
    Scalar(&'a Vec<f64>),
    /// Integers (ids, keys).
    Integer(&'a Vec<u64>),
    /// Flags (wall or fluid, …).
    Flag(&'a Vec<bool>),
}

/// One per-particle array, to change.
pub enum FieldMut<'a, const D: usize> {
    /// Vectors (positions, velocities, …).
    Vector(&'a mut Vec<Vector<D>>),
    /// Scalars (mass, density, …).
    Scalar(&'a mut Vec<f64>),
    /// Integers (ids, keys).
    Integer(&'a mut Vec<u64>),
    /// Flags (wall or fluid, …).
    Flag(&'a mut Vec<bool>),
}

impl<const D: usize> FieldMut<'_, D> {
    /// The array, to read.
    pub fn as_field(&self) -> Field<'_, D> {
        match self {
            FieldMut::Vector(f) => Field::Vector(f),
            FieldMut::Scalar(f) => Field::Scalar(f),
            FieldMut::Integer(f) => Field::Integer(f),
            FieldMut::Flag(f) => Field::Flag(f),
        }
    }

    /// The array, to change again (a shorter borrow).
    pub fn reborrow(&mut self) -> FieldMut<'_, D> {
        match self {
            FieldMut::Vector(f) => FieldMut::Vector(f),
            FieldMut::Scalar(f) => FieldMut::Scalar(f),
            FieldMut::Integer(f) => FieldMut::Integer(f),
            FieldMut::Flag(f) => FieldMut::Flag(f),
        }
    }
}

/// A particle set as a list of equally long arrays.
pub trait PerParticle<const D: usize> {
    /// Every per-particle array, in a fixed order.
    fn fields(&self) -> Vec<Field<'_, D>>;
    /// The same arrays, to change, in the same order.
    fn fields_mut(&mut self) -> Vec<FieldMut<'_, D>>;
    /// The positions.
    fn positions(&self) -> &[Vector<D>];
    /// The stable ids.
    fn ids(&self) -> &[u64];
    /// The number of particles.
    fn len(&self) -> usize {
        self.ids().len()
    }
    /// Whether there are none.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Keeps particles `order[0], order[1], …` in that order, in every array.
pub fn select<const D: usize>(set: &mut impl PerParticle<D>, order: &[usize]) {
    fn keep<T: Copy + Send + Sync>(field: &mut Vec<T>, order: &[usize]) {
        use rayon::prelude::*;
        *field = order.par_iter().with_min_len(4096).map(|&i| field[i]).collect();
    }
    for field in set.fields_mut() {
        match field {
            FieldMut::Vector(f) => keep(f, order),
            FieldMut::Scalar(f) => keep(f, order),
            FieldMut::Integer(f) => keep(f, order),
            FieldMut::Flag(f) => keep(f, order),
        }
    }
}

/// The bytes one particle of `set` takes in a message (what a ghost costs).
pub fn bytes_per_particle<const D: usize>(set: &impl PerParticle<D>) -> u64 {
    set.fields()
        .iter()
        .map(|field| match field {
            Field::Vector(_) => 8 * D as u64,
            Field::Scalar(_) | Field::Integer(_) => 8,
            Field::Flag(_) => 1,
        })
        .sum()
}

/// The particles `indices` of `set` as one message: the count, then each
/// field's values in the registry's order.
pub fn pack<const D: usize>(set: &impl PerParticle<D>, indices: &[usize]) -> Vec<u8> {
    let mut out = encode(&[indices.len() as u64]);
    for field in set.fields() {
        put_field(&mut out, &field, indices);
    }
    out
}

/// One array's values at `indices` as one message: the count, then the values.
pub fn pack_field<const D: usize>(field: &Field<'_, D>, indices: &[usize]) -> Vec<u8> {
    let mut out = encode(&[indices.len() as u64]);
    put_field(&mut out, field, indices);
    out
}

/// Appends `field`'s values at `indices` to `out`.
fn put_field<const D: usize>(out: &mut Vec<u8>, field: &Field<'_, D>, indices: &[usize]) {
    fn put<T: Wire>(out: &mut Vec<u8>, field: &[T], indices: &[usize]) {
        for &i in indices {
            field[i].put(out);
        }
    }
    match field {
        Field::Vector(f) => put(out, f, indices),
        Field::Scalar(f) => put(out, f, indices),
        Field::Integer(f) => put(out, f, indices),
        Field::Flag(f) => put(out, f, indices),
    }
}

/// Overwrites `field[at..at + n]` with the `n` values at `message[*offset..]`
/// and moves the offset past them.
fn get_field<const D: usize>(field: FieldMut<'_, D>, message: &[u8], offset: &mut usize, at: usize, n: usize) {
    fn get<T: Wire>(field: &mut [T], message: &[u8], offset: &mut usize, at: usize, n: usize) {
        let bytes = &message[*offset..*offset + n * T::SIZE];
        for (slot, chunk) in field[at..at + n].iter_mut().zip(bytes.chunks_exact(T::SIZE)) {
            *slot = T::get(chunk);
        }
        *offset += n * T::SIZE;
    }
    match field {
        FieldMut::Vector(f) => get(f, message, offset, at, n),
        FieldMut::Scalar(f) => get(f, message, offset, at, n),
        FieldMut::Integer(f) => get(f, message, offset, at, n),
        FieldMut::Flag(f) => get(f, message, offset, at, n),
    }
}

/// Overwrites `field[at..]` with the values of a message from
/// [`pack_field`] of an array of the same kind; returns how many.
pub fn unpack_field_at<const D: usize>(field: FieldMut<'_, D>, at: usize, message: &[u8]) -> usize {
    if message.is_empty() {
        return 0;
    }
    let n = decode::<u64>(&message[..8])[0] as usize;
    let mut offset = 8;
    get_field(field, message, &mut offset, at, n);
    assert_eq!(offset, message.len(), "a message of another kind of array");
    n
}

/// Appends the particles of a message from [`pack`] (of a set with the same
/// registry); returns how many.
pub fn unpack<const D: usize>(set: &mut impl PerParticle<D>, message: &[u8]) -> usize {
    if message.is_empty() {
        return 0;
    }
    let (at, n) = (set.len(), decode::<u64>(&message[..8])[0] as usize);
    for field in set.fields_mut() {
        match field {
            FieldMut::Vector(f) => f.resize(at + n, Vector::zeros()),
            FieldMut::Scalar(f) => f.resize(at + n, 0.0),
            FieldMut::Integer(f) => f.resize(at + n, 0),
            FieldMut::Flag(f) => f.resize(at + n, false),
        }
    }
    unpack_at(set, at, message)
}

/// Overwrites particles `at, at + 1, …` with those of a message from
/// [`pack`] (of a set with the same registry); returns how many.
pub fn unpack_at<const D: usize>(set: &mut impl PerParticle<D>, at: usize, message: &[u8]) -> usize {
    if message.is_empty() {
        return 0;
    }
    let n = decode::<u64>(&message[..8])[0] as usize;
    let mut offset = 8;
    for field in set.fields_mut() {
        get_field(field, message, &mut offset, at, n);
    }
    assert_eq!(offset, message.len(), "a message of another registry");
    n
}

/// The bytes one particle takes in a message of `set`'s registry.
pub fn record_bytes<const D: usize>(set: &impl PerParticle<D>) -> usize {
    set.fields()
        .iter()
        .map(|f| match f {
            Field::Vector(_) => Vector::<D>::SIZE,
            Field::Scalar(_) => f64::SIZE,
            Field::Integer(_) => u64::SIZE,
            Field::Flag(_) => bool::SIZE,
        })
        .sum()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A small particle set for tests: positions, ids and one scalar.
    #[derive(Clone, Debug, Default, PartialEq)]
    pub(crate) struct Points<const D: usize> {
        pub position: Vec<Vector<D>>,
        pub id: Vec<u64>,
        pub value: Vec<f64>,
        pub flag: Vec<bool>,
    }

    impl<const D: usize> PerParticle<D> for Points<D> {
        fn fields(&self) -> Vec<Field<'_, D>> {
            vec![
                Field::Vector(&self.position),
                Field::Integer(&self.id),
                Field::Scalar(&self.value),
                Field::Flag(&self.flag),
            ]
        }
        fn fields_mut(&mut self) -> Vec<FieldMut<'_, D>> {
            vec![
                FieldMut::Vector(&mut self.position),
                FieldMut::Integer(&mut self.id),
                FieldMut::Scalar(&mut self.value),
                FieldMut::Flag(&mut self.flag),
            ]
        }
        fn positions(&self) -> &[Vector<D>] {
            &self.position
        }
        fn ids(&self) -> &[u64] {
            &self.id
        }
    }

    impl<const D: usize> Points<D> {
        /// Points with ids `0..n`, values `id / 2`, every third flagged.
        pub fn new(position: Vec<Vector<D>>) -> Self {
            let n = position.len() as u64;
            Self {
                position,
                id: (0..n).collect(),
                value: (0..n).map(|i| i as f64 / 2.0).collect(),
                flag: (0..n).map(|i| i % 3 == 0).collect(),
            }
        }
    }

    #[test]
    fn select_pack_and_unpack_walk_every_field() {
        let set = Points::new(vec![Vector::new([0.0, 1.0]), Vector::new([2.0, 3.0]), Vector::new([4.0, 5.0])]);
        let mut moved = set.clone();
        select(&mut moved, &[2, 0]);
        assert_eq!(moved.id, [2, 0]);
        assert_eq!(moved.value, [1.0, 0.0]);
        assert_eq!(moved.flag, [false, true]);
        assert_eq!(moved.position[0], Vector::new([4.0, 5.0]));
        let message = pack(&set, &[1, 2]);
        assert_eq!(message.len(), 8 + 2 * record_bytes(&set));
        assert_eq!(record_bytes(&set), 16 + 8 + 8 + 1);
        assert_eq!(unpack(&mut moved, &message), 2);
        assert_eq!(moved.id, [2, 0, 1, 2]);
        assert_eq!(moved.value, [1.0, 0.0, 0.5, 1.0]);
        assert_eq!(moved.flag, [false, true, false, false]);
        assert_eq!(moved.position[3], Vector::new([4.0, 5.0]));
        assert_eq!(unpack(&mut moved, &[]), 0);
        assert_eq!(unpack_at(&mut moved, 0, &pack(&set, &[0])), 1);
        assert_eq!((moved.id[0], moved.value[0], moved.flag[0]), (0, 0.0, true));
        assert_eq!(moved.id[1..], [0, 1, 2]);
    }
}
