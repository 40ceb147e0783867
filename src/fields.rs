//! The registry of per-particle fields: one list of a particle set's named
//! arrays that permuting, packing for another rank (migration and ghosts),
//! unpacking, checkpoints and frames walk, so a field added to a solver is
//! one entry and travels everywhere its roles say.
//!
//! A particle set implements [`PerParticle`] by listing its arrays, each an
//! [`Entry`]: a name, its [`Roles`] and the array. Every entry is reordered
//! with its particles ([`select`]) and travels with them to other ranks, as
//! an owned particle or a ghost ([`pack`], [`unpack`]); an entry with
//! [`Roles::checkpoint`] is written to checkpoints under its name
//! ([`checkpoint_fields`]) and read back from them ([`restore_fields`]), and
//! one with [`Roles::frames`] is written to every frame under its name.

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

/// What a registered array is written to, beyond travelling with its
/// particle (which every registered array does).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Roles {
    /// Written to checkpoints (a restart reads it back).
    pub checkpoint: bool,
    /// Written to the frames.
    pub frames: bool,
}

impl Roles {
    /// Travels with its particle only: per-step values a step rebuilds.
    pub const TRAVELS: Roles = Roles { checkpoint: false, frames: false };
    /// Checkpointed: the state a restart continues from.
    pub const STATE: Roles = Roles { checkpoint: true, frames: false };
    /// Checkpointed and written to the frames.
    pub const SHOWN: Roles = Roles { checkpoint: true, frames: true };
    /// Written to the frames, not checkpointed (rebuilt by a restart).
    pub const FRAMES: Roles = Roles { checkpoint: false, frames: true };
}

/// One registered array: its name in checkpoints and frames, its roles, and
/// the array.
pub struct Entry<F> {
    /// The name (checkpoint field, frame array, CSV column).
    pub name: &'static str,
    /// What it is written to.
    pub roles: Roles,
    /// The array.
    pub field: F,
}

/// An entry of the registry.
pub fn entry<F>(name: &'static str, roles: Roles, field: F) -> Entry<F> {
    Entry { name, roles, field }
}

/// A particle set as a list of equally long named arrays.
pub trait PerParticle<const D: usize> {
    /// Every per-particle array, in a fixed order.
    fn registry(&self) -> Vec<Entry<Field<'_, D>>>;
    /// The same arrays, to change, in the same order.
    fn registry_mut(&mut self) -> Vec<Entry<FieldMut<'_, D>>>;
    /// The arrays of the registry, in its order.
    fn fields(&self) -> Vec<Field<'_, D>> {
        self.registry().into_iter().map(|e| e.field).collect()
    }
    /// The arrays of the registry, to change, in its order.
    fn fields_mut(&mut self) -> Vec<FieldMut<'_, D>> {
        self.registry_mut().into_iter().map(|e| e.field).collect()
    }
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

/// The checkpointed vector and scalar arrays of `set`, by name, in the
/// registry's order (vectors flattened, `D` values a particle); ids and flags
/// are the checkpoint's own columns.
pub fn checkpoint_fields<const D: usize>(set: &impl PerParticle<D>) -> Vec<(String, Vec<f64>)> {
    set.registry()
        .into_iter()
        .filter(|e| e.roles.checkpoint)
        .filter_map(|e| match e.field {
            Field::Vector(v) => Some((e.name.to_string(), v.iter().flat_map(|x| x.0).collect())),
            Field::Scalar(v) => Some((e.name.to_string(), v.clone())),
            Field::Integer(_) | Field::Flag(_) => None,
        })
        .collect()
}

/// The names of the checkpointed vector and scalar arrays of `set`, each
/// with its values per particle (`D` or 1).
pub fn checkpoint_names<const D: usize>(set: &impl PerParticle<D>) -> Vec<(&'static str, usize)> {
    set.registry()
        .into_iter()
        .filter(|e| e.roles.checkpoint)
        .filter_map(|e| match e.field {
            Field::Vector(_) => Some((e.name, D)),
            Field::Scalar(_) => Some((e.name, 1)),
            Field::Integer(_) | Field::Flag(_) => None,
        })
        .collect()
}

/// Sets every checkpointed vector and scalar array of `set` from `stored`,
/// the values a checkpoint holds under the array's name (`None`: left as
/// it is); the caller has checked the lengths.
pub fn restore_fields<'s, const D: usize>(set: &mut impl PerParticle<D>, stored: impl Fn(&str) -> Option<&'s [f64]>) {
    for e in set.registry_mut().into_iter().filter(|e| e.roles.checkpoint) {
        let Some(values) = stored(e.name) else { continue };
        match e.field {
            FieldMut::Vector(v) => *v = values.chunks_exact(D).map(|c| Vector::from_fn(|k| c[k])).collect(),
            FieldMut::Scalar(v) => *v = values.to_vec(),
            FieldMut::Integer(_) | FieldMut::Flag(_) => {}
        }
    }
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
        fn registry(&self) -> Vec<Entry<Field<'_, D>>> {
            vec![
                entry("position", Roles::SHOWN, Field::Vector(&self.position)),
                entry("id", Roles::SHOWN, Field::Integer(&self.id)),
                entry("value", Roles::SHOWN, Field::Scalar(&self.value)),
                entry("flag", Roles::TRAVELS, Field::Flag(&self.flag)),
            ]
        }
        fn registry_mut(&mut self) -> Vec<Entry<FieldMut<'_, D>>> {
            vec![
                entry("position", Roles::SHOWN, FieldMut::Vector(&mut self.position)),
                entry("id", Roles::SHOWN, FieldMut::Integer(&mut self.id)),
                entry("value", Roles::SHOWN, FieldMut::Scalar(&mut self.value)),
                entry("flag", Roles::TRAVELS, FieldMut::Flag(&mut self.flag)),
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
    fn checkpointed_fields_come_back_by_name() {
        let a = Points::<2>::new(vec![Vector([0.5, 1.5]), Vector([2.5, 3.5])]);
        let stored = checkpoint_fields(&a);
        // Ids are the checkpoint's own column; the flag only travels.
        let names: Vec<&str> = stored.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["position", "value"]);
        assert_eq!(stored[0].1, [0.5, 1.5, 2.5, 3.5]);
        assert_eq!(checkpoint_names(&a), [("position", 2), ("value", 1)]);
        let mut b = Points::<2>::new(vec![Vector::zeros(); 2]);
        b.value = vec![9.0; 2];
        b.flag = vec![true; 2];
        restore_fields(&mut b, |name| stored.iter().find(|(n, _)| n == name).map(|(_, v)| v.as_slice()));
        assert_eq!((&b.position, &b.value), (&a.position, &a.value));
        assert_eq!(b.flag, [true; 2], "a field without the checkpoint role is left as it is");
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
