//! A frame's arrays from the particle set's registry: every entry with the
//! frames role (`fields::Roles::frames`) under its name, so a field that
//! should be seen is one entry in its family's registry, not an edit per
//! format.

use crate::fields::{Field, PerParticle};
use crate::io::vtk;

/// The columns of the particle table every tabular format writes (the
/// positions and these), which the extra columns leave out.
const TABLE: [&str; 5] = ["velocity", "mass", "density", "pressure", "id"];

/// A frame array in the form the writers take.
enum Array<'a> {
    Vector(&'static str, Vec<f64>),
    Scalar(&'static str, &'a [f64]),
    Integer(&'static str, Vec<i64>),
}

/// The frames-role arrays of `set`, in the registry's order.
fn arrays<const D: usize>(set: &impl PerParticle<D>) -> Vec<Array<'_>> {
    set.registry()
        .into_iter()
        .filter(|e| e.roles.frames)
        .map(|e| match e.field {
            Field::Vector(v) => Array::Vector(e.name, v.iter().flat_map(|x| x.0).collect()),
            Field::Scalar(v) => Array::Scalar(e.name, v),
            Field::Integer(v) => Array::Integer(e.name, v.iter().map(|&i| i as i64).collect()),
            Field::Flag(v) => Array::Integer(e.name, v.iter().map(|&f| f as i64).collect()),
        })
        .collect()
}

/// The VTU file of `set`: its positions as the points, every frames-role
/// array as a point array.
pub(super) fn vtu<const D: usize>(set: &impl PerParticle<D>) -> Result<Vec<u8>, crate::io::NonFinite> {
    let position: Vec<f64> = set.positions().iter().flat_map(|x| x.0).collect();
    let arrays = arrays(set);
    let fields: Vec<vtk::Field> = arrays
        .iter()
        .map(|a| match a {
            Array::Vector(name, v) => vtk::Field::Vector(name, v, D),
            Array::Scalar(name, v) => vtk::Field::Scalar(name, v),
            Array::Integer(name, v) => vtk::Field::Integer(name, v),
        })
        .collect();
    vtk::unstructured_grid(&position, D, &fields)
}

/// The frames-role scalars and flags (as 0 and 1) of `set` beyond the
/// particle table's columns: the extra columns of CSV and PLY frames.
pub(super) fn extra_columns<const D: usize>(set: &impl PerParticle<D>) -> Vec<(&'static str, Vec<f64>)> {
    set.registry()
        .into_iter()
        .filter(|e| e.roles.frames && !TABLE.contains(&e.name))
        .filter_map(|e| match e.field {
            Field::Scalar(v) => Some((e.name, v.clone())),
            Field::Flag(v) => Some((e.name, v.iter().map(|&f| if f { 1.0 } else { 0.0 }).collect())),
            Field::Vector(_) | Field::Integer(_) => None,
        })
        .collect()
}

/// The extra columns as the tabular writers take them.
pub(super) fn borrowed<'a>(columns: &'a [(&'static str, Vec<f64>)]) -> Vec<(&'static str, &'a [f64])> {
    columns.iter().map(|(name, v)| (*name, v.as_slice())).collect()
}
