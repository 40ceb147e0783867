//! HDF5 snapshots in the layout of SWIFT and GADGET (feature `hdf5`), for
//! h5py, swiftsimio and the tools of astrophysical SPH.
//!
//! ```text
//! /Header        BoxSize [3], Time [1], Dimension [1], NumPart_ThisFile [7],
//!                NumPart_Total [7], NumPart_Total_HighWord [7], MassTable [7],
//!                Flag_Entropy_ICs [7], NumFilesPerSnapshot [1], Redshift [1],
//!                Scale-factor [1], CanHaveTypes [7], Code, RunName, OutputType
//! /Units         "Unit mass in cgs (U_M)", "Unit length in cgs (U_L)",
//!                "Unit time in cgs (U_t)", "Unit current in cgs (U_I)",
//!                "Unit temperature in cgs (U_T)"      (each [1])
//! /PartType0     Coordinates (n, 3), Velocities (n, 3), Masses, Density,
//!                Pressure, ParticleIDs, and SmoothingLengths and
//!                InternalEnergies where the run has them; Densities and
//!                Pressures are SWIFT's names for the same data (hard links)
//! /WallParticles the same fields of the wall (or fixed) particles, if any
//! ```
//!
//! As SWIFT writes them, numeric attributes are arrays (a "scalar" has shape
//! `[1]`), and every dataset carries the exponents of its units
//! (`"U_M exponent"` … `"U_T exponent"`, `"h-scale exponent"`,
//! `"a-scale exponent"`), its conversion factors to CGS and a
//! `"Description"`. Every value is an `f64` (ids `u64`), so nothing is lost;
//! 1D and 2D runs pad the vectors with zeros, as SWIFT does. The fluid is
//! particle type 0 (gas); walls (a gas's fixed particles) are not a SWIFT
//! particle type and go to their own group, which SWIFT's tools pass over.
//!
//! Liquid runs are in SI units (`U_M` = 1000 g, `U_L` = 100 cm, `U_t` = 1 s);
//! gas scenes are in code units, written as 1.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

use super::{Record, Snapshot, SnapshotError};
use crate::particles::Particles;
use ::hdf5 as h5;
use h5::types::VarLenUnicode;
use std::path::Path;

/// The units of a snapshot, as CGS factors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Units {
    /// Grams per unit of mass.
    pub mass: f64,
    /// Centimetres per unit of length.
    pub length: f64,
    /// Seconds per unit of time.
    pub time: f64,
}

impl Units {
    /// SI units (kg, m, s), those of liquid scenes.
    pub const SI: Units = Units { mass: 1e3, length: 1e2, time: 1.0 };
    /// Code units (G, ρ and lengths of order one), those of gas scenes.
    pub const CODE: Units = Units { mass: 1.0, length: 1.0, time: 1.0 };
}

/// A per-particle quantity: its dataset name, the exponents of mass, length
/// and time in its unit, and a description.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantity {
    /// The dataset's name (GADGET's, where SWIFT and GADGET differ).
    pub name: &'static str,
    /// SWIFT's name for the same data, written as a hard link, if it differs.
    pub swift_name: Option<&'static str>,
    /// Exponents of mass, length and time.
    pub exponents: [f32; 3],
    /// The exponent of the scale factor in the comoving value (1 for positions).
    pub scale_factor_exponent: f32,
    /// What it is, for the `Description` attribute.
    pub description: &'static str,
}

impl Quantity {
    /// Positions.
    pub const COORDINATES: Quantity = Quantity {
        name: "Coordinates",
        swift_name: None,
        exponents: [0.0, 1.0, 0.0],
        scale_factor_exponent: 1.0,
        description: "Co-moving position of the particles",
    };
    /// Velocities.
    pub const VELOCITIES: Quantity = Quantity {
        name: "Velocities",
        swift_name: None,
        exponents: [0.0, 1.0, -1.0],
        scale_factor_exponent: 0.0,
        description: "Peculiar velocities of the particles",
    };
    /// Masses.
    pub const MASSES: Quantity = Quantity {
        name: "Masses",
        swift_name: None,
        exponents: [1.0, 0.0, 0.0],
        scale_factor_exponent: 0.0,
        description: "Masses of the particles",
    };
    /// SPH densities.
    pub const DENSITY: Quantity = Quantity {
        name: "Density",
        swift_name: Some("Densities"),
        exponents: [1.0, -3.0, 0.0],
        scale_factor_exponent: 0.0,
        description: "SPH density of the particles",
    };
    /// Pressures.
    pub const PRESSURE: Quantity = Quantity {
        name: "Pressure",
        swift_name: Some("Pressures"),
        exponents: [1.0, -1.0, -2.0],
        scale_factor_exponent: 0.0,
        description: "Pressure of the particles",
    };
    /// Smoothing lengths.
    pub const SMOOTHING_LENGTHS: Quantity = Quantity {
        name: "SmoothingLengths",
        swift_name: None,
        exponents: [0.0, 1.0, 0.0],
        scale_factor_exponent: 0.0,
        description: "Smoothing lengths h of the particles (the kernel's support is 2h)",
    };
    /// Specific internal energies.
    pub const INTERNAL_ENERGIES: Quantity = Quantity {
        name: "InternalEnergies",
        swift_name: None,
        exponents: [0.0, 2.0, -2.0],
        scale_factor_exponent: 0.0,
        description: "Specific internal energies of the particles",
    };
}

/// A snapshot to write: the run's header and its particles.
#[derive(Clone, Debug)]
pub struct Frame<'a, const D: usize> {
    /// The simulated time.
    pub time: f64,
    /// The domain's side lengths.
    pub box_size: [f64; D],
    /// The units of every value.
    pub units: Units,
    /// The run's name, for `RunName`.
    pub run_name: &'a str,
    /// The particles; `fluid` and `walls` select rows of it.
    pub particles: &'a Particles<D>,
    /// Quantities beyond those of `particles`, one value per particle.
    pub extra: &'a [(Quantity, &'a [f64])],
    /// The rows of the fluid (particle type 0).
    pub fluid: &'a [usize],
    /// The rows of the walls or fixed particles (`/WallParticles`), empty for none.
    pub walls: &'a [usize],
}

/// Writes `frame` to `path` atomically (a temporary, flushed, then renamed).
pub fn write<const D: usize>(path: &Path, frame: &Frame<D>) -> std::io::Result<()> {
    let extra: Vec<(&str, &[f64])> = frame.extra.iter().map(|(q, v)| (q.name, *v)).collect();
    super::finite_particles(frame.particles, &extra).map_err(std::io::Error::other)?;
    super::atomic::write_with(path, |temporary| write_file(temporary, frame).map_err(std::io::Error::other))
}

/// Writes `frame` as a new HDF5 file at `path`.
fn write_file<const D: usize>(path: &Path, frame: &Frame<D>) -> h5::Result<()> {
    let file = h5::File::create(path)?;
    let mut count = [0i64; 7];
    count[0] = frame.fluid.len() as i64;
    let header = file.create_group("Header")?;
    let padded: [f64; 3] = std::array::from_fn(|k| if k < D { frame.box_size[k] } else { 0.0 });
    header.new_attr_builder().with_data(&padded).create("BoxSize")?;
    header.new_attr_builder().with_data(&[frame.time]).create("Time")?;
    header.new_attr_builder().with_data(&[D as i32]).create("Dimension")?;
    header.new_attr_builder().with_data(&count).create("NumPart_ThisFile")?;
    let low: [u32; 7] = std::array::from_fn(|k| (count[k] as u64 & 0xffff_ffff) as u32);
    let high: [u32; 7] = std::array::from_fn(|k| (count[k] as u64 >> 32) as u32);
    header.new_attr_builder().with_data(&low).create("NumPart_Total")?;
    header.new_attr_builder().with_data(&high).create("NumPart_Total_HighWord")?;
    header.new_attr_builder().with_data(&count).create("TotalNumberOfParticles")?;
    header.new_attr_builder().with_data(&[0.0f64; 7]).create("MassTable")?;
    header.new_attr_builder().with_data(&[0u32; 7]).create("Flag_Entropy_ICs")?;
    header.new_attr_builder().with_data(&[1i32]).create("NumFilesPerSnapshot")?;
    header.new_attr_builder().with_data(&[0i32]).create("ThisFile")?;
    header.new_attr_builder().with_data(&[7i32]).create("NumPartTypes")?;
    header.new_attr_builder().with_data(&[1i32, 0, 0, 0, 0, 0, 0]).create("CanHaveTypes")?;
    header.new_attr_builder().with_data(&[0.0f64]).create("Redshift")?;
    header.new_attr_builder().with_data(&[1.0f64]).create("Scale-factor")?;
    header.new_attr_builder().with_data(&[0.0f64; 3]).create("Shift")?;
    text_attribute(&header, "Code", "sph")?;
    text_attribute(&header, "RunName", frame.run_name)?;
    text_attribute(&header, "OutputType", "FullVolume")?;
    let units = file.create_group("Units")?;
    let factors = [
        ("Unit mass in cgs (U_M)", frame.units.mass),
        ("Unit length in cgs (U_L)", frame.units.length),
        ("Unit time in cgs (U_t)", frame.units.time),
        ("Unit current in cgs (U_I)", 1.0),
        ("Unit temperature in cgs (U_T)", 1.0),
    ];
    for (name, value) in factors {
        units.new_attr_builder().with_data(&[value]).create(name)?;
    }
    write_particles(&file.create_group("PartType0")?, frame, frame.fluid)?;
    if !frame.walls.is_empty() {
        write_particles(&file.create_group("WallParticles")?, frame, frame.walls)?;
    }
    file.close()
}

/// A scalar string attribute.
fn text_attribute(location: &h5::Location, name: &str, text: &str) -> h5::Result<()> {
    let value: VarLenUnicode = text.replace('\0', " ").parse().map_err(|e| h5::Error::Internal(format!("{e}")))?;
    location.new_attr::<VarLenUnicode>().create(name)?.write_scalar(&value)
}

/// The datasets of the particles at `rows` into `group`.
fn write_particles<const D: usize>(group: &h5::Group, frame: &Frame<D>, rows: &[usize]) -> h5::Result<()> {
    let p = frame.particles;
    let n = rows.len();
    group.new_attr_builder().with_data(&[n as i64]).create("NumberOfParticles")?;
    let vectors = |v: &[crate::math::Vector<D>]| -> Vec<f64> {
        rows.iter().flat_map(|&i| std::array::from_fn::<f64, 3, _>(|k| if k < D { v[i][k] } else { 0.0 })).collect()
    };
    let scalars = |v: &[f64]| -> Vec<f64> { rows.iter().map(|&i| v[i]).collect() };
    let vector = |q: Quantity, data: Vec<f64>| -> h5::Result<()> {
        let dataset = group.new_dataset::<f64>().shape((n, 3)).create(q.name)?;
        dataset.write_raw(&data)?;
        describe(&dataset, q, frame.units)
    };
    vector(Quantity::COORDINATES, vectors(&p.position))?;
    vector(Quantity::VELOCITIES, vectors(&p.velocity))?;
    let scalar = |q: Quantity, data: Vec<f64>| -> h5::Result<()> {
        let dataset = group.new_dataset_builder().with_data(&data).create(q.name)?;
        describe(&dataset, q, frame.units)?;
        if let Some(swift) = q.swift_name {
            group.link_hard(q.name, swift)?;
        }
        Ok(())
    };
    scalar(Quantity::MASSES, scalars(&p.mass))?;
    scalar(Quantity::DENSITY, scalars(&p.density))?;
    scalar(Quantity::PRESSURE, scalars(&p.pressure))?;
    for &(q, values) in frame.extra {
        scalar(q, scalars(values))?;
    }
    let ids: Vec<u64> = rows.iter().map(|&i| p.id[i]).collect();
    let dataset = group.new_dataset_builder().with_data(&ids).create("ParticleIDs")?;
    let id = Quantity {
        name: "ParticleIDs",
        swift_name: None,
        exponents: [0.0; 3],
        scale_factor_exponent: 0.0,
        description: "Unique IDs",
    };
    describe(&dataset, id, frame.units)
}

/// SWIFT's unit attributes of a dataset.
fn describe(dataset: &h5::Dataset, q: Quantity, units: Units) -> h5::Result<()> {
    let [m, l, t] = q.exponents;
    for (name, e) in [("U_M exponent", m), ("U_L exponent", l), ("U_t exponent", t)] {
        dataset.new_attr_builder().with_data(&[e]).create(name)?;
    }
    for name in ["U_I exponent", "U_T exponent", "h-scale exponent"] {
        dataset.new_attr_builder().with_data(&[0.0f32]).create(name)?;
    }
    dataset.new_attr_builder().with_data(&[q.scale_factor_exponent]).create("a-scale exponent")?;
    let factor = units.mass.powf(m as f64) * units.length.powf(l as f64) * units.time.powf(t as f64);
    for name in [
        "Conversion factor to CGS (not including cosmological corrections)",
        "Conversion factor to physical CGS (including cosmological corrections)",
    ] {
        dataset.new_attr_builder().with_data(&[factor]).create(name)?;
    }
    dataset.new_attr_builder().with_data(&[1u8]).create("Value stored as physical")?;
    dataset.new_attr_builder().with_data(&[0u8]).create("Property can be converted to comoving")?;
    let expression = [("U_M", m), ("U_L", l), ("U_t", t)]
        .iter()
        .filter(|(_, e)| *e != 0.0)
        .map(|(u, e)| if *e == 1.0 { u.to_string() } else { format!("{u}^{e}") })
        .collect::<Vec<_>>()
        .join(" ");
    let cgs = if expression.is_empty() { "[ - ] ".to_string() } else { format!("[ {expression} ] ") };
    text_attribute(dataset, "Expression for physical CGS units", &cgs)?;
    text_attribute(dataset, "Description", q.description)
}

/// Reads the fluid (`/PartType0`) of an HDF5 snapshot in the layout above
/// (SWIFT's, GADGET's or ours): `Coordinates` are required, the other fields
/// read where present.
pub fn read(path: &Path) -> Result<Snapshot, SnapshotError> {
    let source = path.display().to_string();
    let malformed = |message: String| SnapshotError::Binary { path: source.clone(), message };
    super::input::check(path, "the snapshot", super::input::DATA_LIMIT)
        .map_err(|e| SnapshotError::Io { path: source.clone(), error: e.into_io() })?;
    let file = h5::File::open(path).map_err(|e| malformed(format!("not an HDF5 file that can be read: {e}")))?;
    let dimension = match file.group("Header").and_then(|h| h.attr("Dimension")).and_then(|a| a.read_raw::<i32>()) {
        Ok(d) => match d.first() {
            Some(&d @ 1..=3) => d as usize,
            other => return Err(malformed(format!("/Header Dimension {other:?}, expected 1, 2 or 3"))),
        },
        Err(_) => 3,
    };
    let group = file.group("PartType0").map_err(|e| malformed(format!("no /PartType0 group: {e}")))?;
    let n = group
        .dataset("Coordinates")
        .map(|d| d.shape())
        .map_err(|e| malformed(format!("no /PartType0/Coordinates: {e}")))?;
    let [n, 3] = n[..] else {
        return Err(malformed(format!("/PartType0/Coordinates has shape {n:?}, expected (n, 3)")));
    };
    if n == 0 {
        return Err(malformed("/PartType0 holds no particles".into()));
    }
    let read = |names: &[&str], width: usize| -> Result<Option<Vec<f64>>, SnapshotError> {
        let Some(dataset) = names.iter().find_map(|name| group.dataset(name).ok()) else { return Ok(None) };
        let values: Vec<f64> = dataset.read_raw().map_err(|e| malformed(format!("{}: {e}", dataset.name())))?;
        if values.len() != n * width {
            return Err(malformed(format!("{} holds {} values, expected {}", dataset.name(), values.len(), n * width)));
        }
        Ok(Some(values))
    };
    let position = read(&["Coordinates"], 3)?.unwrap_or_default();
    let velocity = read(&["Velocities"], 3)?;
    let mass = read(&["Masses"], 1)?;
    let density = read(&["Density", "Densities"], 1)?;
    let pressure = read(&["Pressure", "Pressures"], 1)?;
    let ids: Option<Vec<u64>> = match group.dataset("ParticleIDs") {
        Ok(d) => Some(d.read_raw().map_err(|e| malformed(format!("ParticleIDs: {e}")))?),
        Err(_) => None,
    };
    if ids.as_ref().is_some_and(|ids| ids.len() != n) {
        return Err(malformed(format!("ParticleIDs does not hold {n} values")));
    }
    let records = (0..n)
        .map(|i| {
            let row = |v: &[f64]| v[3 * i..3 * i + dimension].to_vec();
            let record = Record {
                id: ids.as_ref().map(|ids| ids[i]),
                mass: mass.as_ref().map(|m| m[i]),
                position: row(&position),
                velocity: velocity.as_deref().map(row),
                density: density.as_ref().map(|d| d[i]),
                pressure: pressure.as_ref().map(|p| p[i]),
            };
            match record.position.iter().all(|x| x.is_finite()) {
                true => Ok(record),
                false => Err(malformed(format!("particle {i} has a position that is not finite"))),
            }
        })
        .collect::<Result<_, _>>()?;
    Ok(Snapshot { dimension, records, source })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vector;
    use crate::particles::Particle;

    fn particles() -> Particles<2> {
        let mut p = Particles::with_capacity(4);
        for k in 0..4u64 {
            let x = k as f64;
            p.push(Particle {
                id: 10 + k,
                mass: 0.1 + x,
                position: Vector::from_fn(|c| 0.25 * x + c as f64 + 1e-17),
                velocity: Vector::from_fn(|c| -x / 3.0 + c as f64),
                density: 1000.0 + x / 7.0,
                pressure: 5.0 * x,
            });
        }
        p
    }

    /// A 2D frame reads back exactly (fluid only), and the header and units
    /// hold what SWIFT's readers look for.
    #[test]
    fn a_frame_reads_back_exactly_with_the_header_of_swift() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("frame.hdf5");
        let p = particles();
        let h = [0.5, 0.6, 0.7, 0.8];
        let extra = [(Quantity::SMOOTHING_LENGTHS, &h[..])];
        let frame = Frame {
            time: 0.125,
            box_size: [1.0, 2.0],
            units: Units::SI,
            run_name: "test",
            particles: &p,
            extra: &extra,
            fluid: &[0, 1, 3],
            walls: &[2],
        };
        write(&path, &frame).unwrap();
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary left behind");
        let s = read(&path).unwrap();
        assert_eq!(s.dimension, 2);
        assert_eq!(s.records.len(), 3);
        for (r, i) in s.records.iter().zip([0usize, 1, 3]) {
            assert_eq!(r.id, Some(p.id[i]));
            assert_eq!(r.position, p.position[i].0.to_vec());
            assert_eq!(r.velocity, Some(p.velocity[i].0.to_vec()));
            assert_eq!((r.mass, r.density, r.pressure), (Some(p.mass[i]), Some(p.density[i]), Some(p.pressure[i])));
        }
        let file = h5::File::open(&path).unwrap();
        let header = file.group("Header").unwrap();
        assert_eq!(header.attr("BoxSize").unwrap().read_raw::<f64>().unwrap(), vec![1.0, 2.0, 0.0]);
        assert_eq!(header.attr("Time").unwrap().read_raw::<f64>().unwrap(), vec![0.125]);
        assert_eq!(header.attr("NumPart_ThisFile").unwrap().read_raw::<i64>().unwrap(), vec![3, 0, 0, 0, 0, 0, 0]);
        assert_eq!(header.attr("NumPart_Total").unwrap().read_raw::<u32>().unwrap()[0], 3);
        let units = file.group("Units").unwrap();
        assert_eq!(units.attr("Unit length in cgs (U_L)").unwrap().read_raw::<f64>().unwrap(), vec![100.0]);
        let gas = file.group("PartType0").unwrap();
        let pressure = gas.dataset("Pressure").unwrap();
        assert_eq!(pressure.attr("U_M exponent").unwrap().read_raw::<f32>().unwrap(), vec![1.0]);
        assert_eq!(pressure.attr("U_t exponent").unwrap().read_raw::<f32>().unwrap(), vec![-2.0]);
        let factor: Vec<f64> = pressure
            .attr("Conversion factor to CGS (not including cosmological corrections)")
            .unwrap()
            .read_raw()
            .unwrap();
        assert!((factor[0] - 10.0).abs() < 1e-12, "1 Pa = 10 Ba, not {}", factor[0]);
        assert_eq!(gas.dataset("Pressures").unwrap().read_raw::<f64>().unwrap(), vec![0.0, 5.0, 15.0]);
        assert_eq!(gas.dataset("SmoothingLengths").unwrap().read_raw::<f64>().unwrap(), vec![0.5, 0.6, 0.8]);
        let walls = file.group("WallParticles").unwrap();
        assert_eq!(walls.dataset("ParticleIDs").unwrap().read_raw::<u64>().unwrap(), vec![12]);
    }

    /// Files that are not snapshots are refused with the reason.
    #[test]
    fn files_that_are_not_snapshots_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let text = dir.path().join("text.hdf5");
        std::fs::write(&text, "not hdf5").unwrap();
        let error = read(&text).unwrap_err().to_string();
        assert!(error.contains("text.hdf5") && error.contains("not an HDF5 file"), "{error}");
        let empty = dir.path().join("empty.hdf5");
        h5::File::create(&empty).unwrap().close().unwrap();
        let error = read(&empty).unwrap_err().to_string();
        assert!(error.contains("no /PartType0"), "{error}");
    }
}
