//! `sph._sph`: the extension module behind the Python package `sph`.
//!
//! Scenes, simulations (the engine of `sph run`, stepped from Python with
//! the GIL released), density estimation, the neighbour search and snapshot
//! reading, with numpy arrays in and out. Errors are `sph.SphError` with the
//! command line's messages; bad arrays are `ValueError`.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use sph::comm::Serial;
use sph::domain::Domain;
use sph::gas::GasDistributed;
use sph::kernels::{Kernel, KernelKind};
use sph::math::Vector;
use sph::neighbours::{Method, NeighbourLists, NeighbourSearch};
use sph::scene::{GasScene, Scene, is_gas_scene, load_text_with};
use sph::simulation::Distributed;

create_exception!(sph, SphError, PyException, "An error of sph: a bad scene, value or file, or a run that stopped.");

/// The error as `sph.SphError`, with its message.
fn error(e: impl std::fmt::Display) -> PyErr {
    SphError::new_err(e.to_string())
}

/// The one-rank communicator the simulations run on, as `sph run` does.
static SERIAL: Serial = Serial;

/// The names of the built-in scenes.
#[pyfunction]
fn scenes() -> Vec<&'static str> {
    sph::scene::BUILT_IN.iter().map(|b| b.0).collect()
}

/// A scene: a built-in one or a file, with `--set` overrides, validated.
#[pyclass(module = "sph", name = "Scene", skip_from_py_object)]
#[derive(Clone)]
struct PyScene {
    source: String,
    overrides: Vec<String>,
    text: String,
    label: String,
    gas: bool,
    dimension: usize,
    end_time: f64,
}

impl PyScene {
    fn parse(source: &str, overrides: Vec<String>) -> PyResult<Self> {
        let (text, label) = load_text_with(source, &overrides).map_err(error)?;
        let gas = is_gas_scene(&text);
        let (dimension, end_time) = if gas {
            let s = GasScene::parse(&text, &label).map_err(error)?;
            (s.dimension, s.end_time)
        } else {
            let s = Scene::parse(&text, &label).map_err(error)?;
            (s.dimension, s.end_time)
        };
        Ok(Self { source: source.to_string(), overrides, text, label, gas, dimension, end_time })
    }
}

/// A Python value as a TOML value, for `Scene.set`.
fn toml_value(value: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(b) = value.cast::<PyBool>() {
        return Ok(b.is_true().to_string());
    }
    if value.cast::<PyInt>().is_ok() {
        return Ok(value.extract::<i64>()?.to_string());
    }
    if value.cast::<PyFloat>().is_ok() {
        let x: f64 = value.extract()?;
        return Ok(match x {
            x if x.is_nan() => "nan".into(),
            x if x.is_infinite() => if x > 0.0 { "inf" } else { "-inf" }.into(),
            x => format!("{x:?}"),
        });
    }
    if value.cast::<PyString>().is_ok() {
        let s: String = value.extract()?;
        if s.chars().any(|c| c.is_control()) {
            return Err(PyValueError::new_err(format!("{s:?}: a scene value cannot hold control characters")));
        }
        return Ok(format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\"")));
    }
    if value.cast::<PyList>().is_ok() || value.cast::<PyTuple>().is_ok() {
        let items: PyResult<Vec<String>> = value.try_iter()?.map(|item| toml_value(&item?)).collect();
        return Ok(format!("[{}]", items?.join(", ")));
    }
    Err(PyTypeError::new_err(format!(
        "a scene value is a bool, int, float, str or a list of them, not {}",
        value.get_type().name()?
    )))
}

#[pymethods]
impl PyScene {
    /// A built-in scene by name (see `sph.scenes()`) or a scene file by path.
    #[staticmethod]
    fn load(name_or_path: &str) -> PyResult<Self> {
        Self::parse(name_or_path, Vec::new())
    }

    /// Sets `key` (a dotted path such as `solver.method` or
    /// `wall[0].floating.density`) to `value`, checked as `sph run --set` checks it.
    fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut overrides = self.overrides.clone();
        overrides.push(format!("{key}={}", toml_value(value)?));
        *self = Self::parse(&self.source, overrides)?;
        Ok(())
    }

    /// The scene's TOML text, overrides applied.
    #[getter]
    fn text(&self) -> &str {
        &self.text
    }

    /// The name messages give the scene.
    #[getter]
    fn name(&self) -> &str {
        &self.label
    }

    /// The overrides set so far, as `KEY=VALUE`.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.overrides.clone()
    }

    /// 1, 2 or 3.
    #[getter]
    fn dimension(&self) -> usize {
        self.dimension
    }

    /// Whether this is a gas scene (a `[gas]` table).
    #[getter]
    fn is_gas(&self) -> bool {
        self.gas
    }

    /// The simulated time the scene runs to (s for liquids, code units for gas).
    #[getter]
    fn end_time(&self) -> f64 {
        self.end_time
    }

    fn __repr__(&self) -> String {
        format!("Scene({:?}, {}D{})", self.label, self.dimension, if self.gas { ", gas" } else { "" })
    }
}

/// The engine of one simulation: a liquid or a gas, in 1, 2 or 3 dimensions.
enum Engine {
    Liquid1(Distributed<'static, Serial, 1>),
    Liquid2(Distributed<'static, Serial, 2>),
    Liquid3(Distributed<'static, Serial, 3>),
    Gas1(GasDistributed<'static, Serial, KernelKind, 1>),
    Gas2(GasDistributed<'static, Serial, KernelKind, 2>),
    Gas3(GasDistributed<'static, Serial, KernelKind, 3>),
}

/// Runs `$body` with `$s` the liquid (`Distributed`) or gas engine.
macro_rules! on_engine {
    ($engine:expr, liquid $l:ident => $lb:expr, gas $g:ident => $gb:expr) => {
        match $engine {
            Engine::Liquid1($l) => $lb,
            Engine::Liquid2($l) => $lb,
            Engine::Liquid3($l) => $lb,
            Engine::Gas1($g) => $gb,
            Engine::Gas2($g) => $gb,
            Engine::Gas3($g) => $gb,
        }
    };
}

/// The fields of a simulation, each in id order.
struct Fields {
    dimension: usize,
    rows: Vec<usize>,
}

impl Fields {
    fn vectors<const D: usize>(&self, v: &[Vector<D>]) -> Vec<f64> {
        self.rows.iter().flat_map(|&i| v[i].0).collect()
    }
    fn scalars<T: Copy>(&self, v: &[T]) -> Vec<T> {
        self.rows.iter().map(|&i| v[i]).collect()
    }
}

/// The rows of the particles in the order of their ids.
fn id_order(ids: &[u64]) -> Vec<usize> {
    let mut rows: Vec<usize> = (0..ids.len()).collect();
    rows.sort_unstable_by_key(|&i| ids[i]);
    rows
}

/// A simulation of a scene, the engine `sph run` uses, on one rank: the same
/// steps, so a run driven from Python has the bits of `sph run`.
#[pyclass(module = "sph", name = "Simulation")]
struct PySimulation {
    engine: Engine,
    scene: PyScene,
    dt: f64,
}

/// A 2-D numpy array of `n` rows of `d` values.
fn matrix<'py>(py: Python<'py>, values: Vec<f64>, d: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = values.len() / d.max(1);
    let a = Array2::from_shape_vec((n, d), values).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

impl PySimulation {
    fn fields(&self) -> Fields {
        let ids = on_engine!(&self.engine, liquid s => &s.sim.particles.id, gas g => &g.gas.particles.id);
        Fields { dimension: self.scene.dimension, rows: id_order(ids) }
    }

    fn time_now(&self) -> f64 {
        on_engine!(&self.engine, liquid s => s.sim.time, gas g => g.gas.time)
    }

    /// One step towards `until`, with the GIL released.
    fn advance(&mut self, py: Python<'_>, until: f64) -> PyResult<()> {
        let engine = &mut self.engine;
        let dt = py.detach(|| -> Result<f64, String> {
            on_engine!(engine,
                liquid s => s.step(until).map(|_| s.sim.dt).map_err(|e| format!("the run stopped: {e}")),
                gas g => g.step(until).map_err(|e| format!("the run stopped: {e}")))
        });
        self.dt = dt.map_err(error)?;
        Ok(())
    }
}

#[pymethods]
impl PySimulation {
    /// Builds the scene's initial state, as `sph run` does.
    #[new]
    fn new(py: Python<'_>, scene: &PyScene) -> PyResult<Self> {
        let (text, label) = (scene.text.clone(), scene.label.clone());
        let built = py.detach(move || -> Result<Engine, String> {
            let e = |e: &dyn std::fmt::Display| e.to_string();
            if is_gas_scene(&text) {
                let s = GasScene::parse(&text, &label).map_err(|x| e(&x))?;
                let k = s.particles.kernel;
                Ok(match s.dimension {
                    1 => Engine::Gas1(GasDistributed::from_scene(&SERIAL, &s, k).map_err(|x| e(&x))?),
                    2 => Engine::Gas2(GasDistributed::from_scene(&SERIAL, &s, k).map_err(|x| e(&x))?),
                    _ => Engine::Gas3(GasDistributed::from_scene(&SERIAL, &s, k).map_err(|x| e(&x))?),
                })
            } else {
                let s = Scene::parse(&text, &label).map_err(|x| e(&x))?;
                Ok(match s.dimension {
                    1 => Engine::Liquid1(Distributed::from_scene(&SERIAL, &s).map_err(|x| e(&x))?),
                    2 => Engine::Liquid2(Distributed::from_scene(&SERIAL, &s).map_err(|x| e(&x))?),
                    _ => Engine::Liquid3(Distributed::from_scene(&SERIAL, &s).map_err(|x| e(&x))?),
                })
            }
        });
        Ok(Self { engine: built.map_err(error)?, scene: scene.clone(), dt: 0.0 })
    }

    /// Takes one step towards `until` (default: the scene's end time); the
    /// step is shortened to land on `until`.
    #[pyo3(signature = (until=None))]
    fn step(&mut self, py: Python<'_>, until: Option<f64>) -> PyResult<()> {
        let until = until.unwrap_or(self.scene.end_time);
        if !until.is_finite() || self.time_now() >= until * (1.0 - 1e-12) {
            return Err(error(format!(
                "the simulation is at t = {} s, at or past until = {until}; pass a later `until`",
                self.time_now()
            )));
        }
        self.advance(py, until)
    }

    /// Steps until `until` (default: the scene's end time), as `sph run`
    /// does, calling `callback(sim)` after every `every` steps. Ctrl-C stops
    /// it between steps (`KeyboardInterrupt`).
    #[pyo3(signature = (until=None, callback=None, every=1))]
    fn run(slf: &Bound<'_, Self>, until: Option<f64>, callback: Option<Bound<'_, PyAny>>, every: u64) -> PyResult<()> {
        let py = slf.py();
        let until = until.unwrap_or(slf.borrow().scene.end_time);
        if !until.is_finite() {
            return Err(PyValueError::new_err(format!("until = {until}: expected a finite time")));
        }
        if every == 0 {
            return Err(PyValueError::new_err("every = 0: expected a whole number of steps ≥ 1"));
        }
        let mut taken = 0u64;
        loop {
            {
                let mut this = slf.borrow_mut();
                if this.time_now() >= until * (1.0 - 1e-12) {
                    return Ok(());
                }
                this.advance(py, until)?;
            }
            taken += 1;
            py.check_signals()?;
            if let Some(callback) = &callback
                && taken.is_multiple_of(every)
            {
                callback.call1((slf,))?;
            }
        }
    }

    /// The simulated time.
    #[getter]
    fn time(&self) -> f64 {
        self.time_now()
    }

    /// The last step taken (0 before the first).
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    /// The number of steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        on_engine!(&self.engine, liquid s => s.sim.step, gas g => g.gas.steps)
    }

    /// 1, 2 or 3.
    #[getter]
    fn dimension(&self) -> usize {
        self.scene.dimension
    }

    /// The scene it runs.
    #[getter]
    fn scene(&self) -> PyScene {
        self.scene.clone()
    }

    /// The number of particles (fluid and walls).
    fn __len__(&self) -> usize {
        on_engine!(&self.engine, liquid s => s.sim.particles.len(), gas g => g.gas.particles.len())
    }

    /// Positions, `(n, dimension)`, in id order.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let f = self.fields();
        let v = on_engine!(&self.engine, liquid s => f.vectors(&s.sim.particles.position), gas g => f.vectors(&g.gas.particles.position));
        matrix(py, v, f.dimension)
    }

    /// Velocities, `(n, dimension)`, in id order. Settable between steps for
    /// the fluid; the walls' velocities are their motions' and must not change.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let f = self.fields();
        let v = on_engine!(&self.engine, liquid s => f.vectors(&s.sim.particles.velocity), gas g => f.vectors(&g.gas.particles.velocity));
        matrix(py, v, f.dimension)
    }

    #[setter]
    fn set_velocities(&mut self, values: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        let f = self.fields();
        let (n, d) = (values.shape()[0], values.shape()[1]);
        if n != f.rows.len() || d != f.dimension {
            return Err(PyValueError::new_err(format!(
                "velocities of shape ({n}, {d}); expected ({}, {})",
                f.rows.len(),
                f.dimension
            )));
        }
        let values = values.as_array();
        if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!("a velocity of {bad}: expected finite values")));
        }
        fn assign<const D: usize>(
            velocity: &mut [Vector<D>],
            held: &[bool],
            rows: &[usize],
            values: &numpy::ndarray::ArrayView2<'_, f64>,
        ) -> PyResult<()> {
            for (k, &i) in rows.iter().enumerate() {
                let new = Vector::<D>::from_fn(|c| values[[k, c]]);
                if held[i] && new.0 != velocity[i].0 {
                    return Err(PyValueError::new_err(format!(
                        "row {k} is a wall (or fixed) particle: its velocity is its motion's and cannot be set"
                    )));
                }
            }
            for (k, &i) in rows.iter().enumerate() {
                velocity[i] = Vector::<D>::from_fn(|c| values[[k, c]]);
            }
            Ok(())
        }
        let rows = &f.rows;
        on_engine!(&mut self.engine,
            liquid s => assign(&mut s.sim.particles.velocity, &s.sim.wall, rows, &values),
            gas g => assign(&mut g.gas.particles.velocity, &g.gas.particles.fixed, rows, &values))
    }

    /// Densities, in id order.
    #[getter]
    fn densities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let f = self.fields();
        on_engine!(&self.engine, liquid s => f.scalars(&s.sim.particles.density), gas g => f.scalars(&g.gas.density))
            .into_pyarray(py)
    }

    /// Pressures, in id order.
    #[getter]
    fn pressures<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let f = self.fields();
        on_engine!(&self.engine, liquid s => f.scalars(&s.sim.particles.pressure), gas g => f.scalars(&g.gas.pressure))
            .into_pyarray(py)
    }

    /// Masses, in id order.
    #[getter]
    fn masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let f = self.fields();
        on_engine!(&self.engine, liquid s => f.scalars(&s.sim.particles.mass), gas g => f.scalars(&g.gas.particles.mass))
            .into_pyarray(py)
    }

    /// Ids, ascending.
    #[getter]
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        let f = self.fields();
        on_engine!(&self.engine, liquid s => f.scalars(&s.sim.particles.id), gas g => f.scalars(&g.gas.particles.id))
            .into_pyarray(py)
    }

    /// Whether each particle is a wall (a liquid) or held fixed (a gas), in id order.
    #[getter]
    fn walls<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let f = self.fields();
        on_engine!(&self.engine, liquid s => f.scalars(&s.sim.wall), gas g => f.scalars(&g.gas.particles.fixed))
            .into_pyarray(py)
    }

    /// Accelerations of the last step, `(n, dimension)` (liquids).
    #[getter]
    fn accelerations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let f = self.fields();
        let v = on_engine!(&self.engine, liquid s => Some(f.vectors(&s.sim.acceleration)), gas _g => None);
        matrix(py, v.ok_or_else(|| PyValueError::new_err("accelerations are a liquid's field"))?, f.dimension)
    }

    /// Specific internal energies (gas).
    #[getter]
    fn internal_energies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.gas_field(py, GasScalar::InternalEnergy, "internal_energies")
    }

    /// Smoothing lengths `h` (gas; the support is 2h).
    #[getter]
    fn smoothing_lengths<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.gas_field(py, GasScalar::SmoothingLength, "smoothing_lengths")
    }

    /// Artificial viscosity coefficients α (gas).
    #[getter]
    fn alphas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.gas_field(py, GasScalar::Alpha, "alphas")
    }

    /// Sound speeds (gas).
    #[getter]
    fn sound_speeds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.gas_field(py, GasScalar::SoundSpeed, "sound_speeds")
    }

    /// The diagnostics, as the row `sph run` writes to `diagnostics.csv`: a
    /// liquid's, or a gas's energies (the potential energy is self-gravity's,
    /// zero without it), momentum and particle count.
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        fn fill<const D: usize>(dict: &Bound<'_, PyDict>, d: sph::simulation::Diagnostics<D>) -> PyResult<()> {
            dict.set_item("t", d.time)?;
            dict.set_item("dt", d.dt)?;
            dict.set_item("kinetic_energy", d.kinetic_energy)?;
            dict.set_item("potential_energy", d.potential_energy)?;
            for (k, axis) in sph::io::AXES[..D].iter().enumerate() {
                dict.set_item(format!("momentum_{axis}"), d.momentum[k])?;
            }
            dict.set_item("max_density_error", d.max_density_error)?;
            dict.set_item("mean_density_error", d.mean_density_error)?;
            dict.set_item("pressure_iterations", d.pressure_iterations)?;
            dict.set_item("divergence_iterations", d.divergence_iterations)?;
            dict.set_item("particles", d.fluid_particles)?;
            dict.set_item("fluid_mass", d.fluid_mass)?;
            dict.set_item("inflow", d.inflow)?;
            Ok(())
        }
        fn fill_gas<K: sph::kernels::Kernel, const D: usize>(
            dict: &Bound<'_, PyDict>,
            g: &sph::gas::GasSimulation<K, D>,
            dt: f64,
        ) -> PyResult<()> {
            let (kinetic, thermal) = g.energies();
            dict.set_item("t", g.time)?;
            dict.set_item("dt", dt)?;
            dict.set_item("kinetic_energy", kinetic)?;
            dict.set_item("thermal_energy", thermal)?;
            dict.set_item("potential_energy", g.potential_energy())?;
            dict.set_item("total_energy", g.total_energy())?;
            let momentum = g.momentum();
            for (k, axis) in sph::io::AXES[..D].iter().enumerate() {
                dict.set_item(format!("momentum_{axis}"), momentum[k])?;
            }
            dict.set_item("particles", g.particles.fixed.iter().filter(|f| !**f).count())?;
            Ok(())
        }
        match &self.engine {
            Engine::Liquid1(s) => fill(&dict, s.sim.diagnostics())?,
            Engine::Liquid2(s) => fill(&dict, s.sim.diagnostics())?,
            Engine::Liquid3(s) => fill(&dict, s.sim.diagnostics())?,
            Engine::Gas1(g) => fill_gas(&dict, &g.gas, self.dt)?,
            Engine::Gas2(g) => fill_gas(&dict, &g.gas, self.dt)?,
            Engine::Gas3(g) => fill_gas(&dict, &g.gas, self.dt)?,
        }
        Ok(dict)
    }

    fn __repr__(&self) -> String {
        format!("Simulation({}, t = {}, {} particles)", self.scene.__repr__(), self.time_now(), self.__len__())
    }
}

/// The per-particle scalars of a gas.
#[derive(Clone, Copy)]
enum GasScalar {
    InternalEnergy,
    SmoothingLength,
    Alpha,
    SoundSpeed,
}

impl PySimulation {
    fn gas_field<'py>(&self, py: Python<'py>, which: GasScalar, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let f = self.fields();
        let values = on_engine!(&self.engine, liquid _s => None, gas g => Some(f.scalars(match which {
            GasScalar::InternalEnergy => &g.gas.particles.internal_energy,
            GasScalar::SmoothingLength => &g.gas.particles.smoothing_length,
            GasScalar::Alpha => &g.gas.alpha,
            GasScalar::SoundSpeed => &g.gas.sound_speed,
        })));
        Ok(values.ok_or_else(|| PyValueError::new_err(format!("{name} are a gas's field")))?.into_pyarray(py))
    }
}

/// A domain for `points`: periodic `[0, L)` along each axis with `box`,
/// or their bounding box (open) without.
fn domain_for<const D: usize>(points: &[Vector<D>], box_size: Option<&[f64]>, reach: f64) -> PyResult<Domain<D>> {
    match box_size {
        Some(l) => {
            if l.len() != D || l.iter().any(|&x| !(x.is_finite() && x > 0.0)) {
                return Err(PyValueError::new_err(format!("box = {l:?}: expected {D} positive side lengths")));
            }
            Domain::new(Vector::from_fn(|_| 0.0), Vector::from_fn(|k| l[k]), [true; D]).map_err(error)
        }
        None => {
            let lo = Vector::<D>::from_fn(|k| points.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min) - reach);
            let hi = Vector::<D>::from_fn(|k| points.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max) + reach);
            Domain::new(lo, hi, [false; D]).map_err(error)
        }
    }
}

/// Points of an `(n, d)` array as vectors, wrapped into a periodic box.
fn points<const D: usize>(
    values: &numpy::ndarray::ArrayView2<'_, f64>,
    box_size: Option<&[f64]>,
) -> PyResult<Vec<Vector<D>>> {
    if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!("a coordinate of {bad}: expected finite values")));
    }
    Ok((0..values.shape()[0])
        .map(|i| {
            Vector::from_fn(|c| {
                let x = values[[i, c]];
                box_size.map_or(x, |l| x.rem_euclid(l[c]) % l[c])
            })
        })
        .collect())
}

/// The neighbour search over `xs` with radius `radius`.
fn search<const D: usize>(
    xs: &[Vector<D>],
    radius: f64,
    box_size: Option<&[f64]>,
    method: Method,
) -> PyResult<NeighbourSearch<D>> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(PyValueError::new_err(format!("radius {radius}: expected a positive length")));
    }
    let domain = domain_for(xs, box_size, radius)?;
    let mut search = NeighbourSearch::new(method, domain, radius).map_err(error)?;
    search.update(xs).map_err(error)?;
    Ok(search)
}

/// The shape `(n, d)` of a points array, with `d` in 1..=3.
fn shape(values: &PyReadonlyArray2<'_, f64>) -> PyResult<(usize, usize)> {
    let (n, d) = (values.shape()[0], values.shape()[1]);
    if !(1..=3).contains(&d) || n == 0 {
        return Err(PyValueError::new_err(format!(
            "points of shape ({n}, {d}); expected (n, 1), (n, 2) or (n, 3), n ≥ 1"
        )));
    }
    Ok((n, d))
}

/// Summation densities `ρ_i = Σ_j m_j W(|x_i − x_j|, h)` of `positions`
/// `(n, d)`, the particle itself included; `h` is the kernel's support
/// radius (W vanishes beyond it), `kernel` one of `sph.kernels()`, `box` the
/// side lengths of a periodic box `[0, L)` (None: open space), `masses` one per
/// particle (default 1: number densities).
#[pyfunction]
#[pyo3(signature = (positions, h, kernel="cubic", r#box=None, masses=None, method="grid"))]
fn density<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    h: f64,
    kernel: &str,
    r#box: Option<Vec<f64>>,
    masses: Option<PyReadonlyArray1<'py, f64>>,
    method: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (n, d) = shape(&positions)?;
    let kernel: KernelKind = kernel.parse().map_err(error)?;
    if !kernel.is_finite_at_origin() {
        return Err(error(format!("the {kernel} kernel cannot estimate densities; choose one of the others")));
    }
    let method: Method = method.parse().map_err(error)?;
    let mass: Vec<f64> = match masses {
        Some(m) if m.len() != n => return Err(PyValueError::new_err(format!("{} masses for {n} positions", m.len()))),
        Some(m) => m.as_array().to_vec(),
        None => vec![1.0; n],
    };
    let view = positions.as_array();
    fn go<const D: usize>(
        py: Python<'_>,
        view: &numpy::ndarray::ArrayView2<'_, f64>,
        h: f64,
        kernel: KernelKind,
        box_size: Option<&[f64]>,
        mass: &[f64],
        method: Method,
    ) -> PyResult<Vec<f64>> {
        let xs = points::<D>(view, box_size)?;
        let s = search(&xs, h, box_size, method)?;
        Ok(py.detach(|| {
            let mut rho = vec![0.0; xs.len()];
            sph::physics::density::summation(kernel, h, &s, mass, &mut rho);
            rho
        }))
    }
    let b = r#box.as_deref();
    let rho = match d {
        1 => go::<1>(py, &view, h, kernel, b, &mass, method)?,
        2 => go::<2>(py, &view, h, kernel, b, &mass, method)?,
        _ => go::<3>(py, &view, h, kernel, b, &mass, method)?,
    };
    Ok(rho.into_pyarray(py))
}

/// CSR arrays: `(offsets, indices)`.
type Csr<'py> = (Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i64>>);

/// The neighbours within `radius` of each of `points` `(n, d)` (itself not
/// included), as CSR arrays `(offsets, indices)`: the neighbours of `i` are
/// `indices[offsets[i]:offsets[i + 1]]`. `box`: the side lengths of a
/// periodic box `[0, L)` (None: open space).
#[pyfunction]
#[pyo3(signature = (points, radius, r#box=None, method="grid"))]
fn neighbours<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    radius: f64,
    r#box: Option<Vec<f64>>,
    method: &str,
) -> PyResult<Csr<'py>> {
    let (_, d) = shape(&points)?;
    let method: Method = method.parse().map_err(error)?;
    let view = points.as_array();
    fn go<const D: usize>(
        py: Python<'_>,
        view: &numpy::ndarray::ArrayView2<'_, f64>,
        radius: f64,
        box_size: Option<&[f64]>,
        method: Method,
    ) -> PyResult<(Vec<usize>, Vec<u32>)> {
        let xs = self::points::<D>(view, box_size)?;
        let s = search(&xs, radius, box_size, method)?;
        Ok(py.detach(|| {
            let mut lists = NeighbourLists::new();
            s.fill_lists(&mut lists);
            lists.to_csr()
        }))
    }
    let b = r#box.as_deref();
    let (offsets, indices) = match d {
        1 => go::<1>(py, &view, radius, b, method)?,
        2 => go::<2>(py, &view, radius, b, method)?,
        _ => go::<3>(py, &view, radius, b, method)?,
    };
    let offsets: Vec<i64> = offsets.into_iter().map(|o| o as i64).collect();
    let indices: Vec<i64> = indices.into_iter().map(i64::from).collect();
    Ok((offsets.into_pyarray(py), indices.into_pyarray(py)))
}

/// The names of the kernels.
#[pyfunction]
fn kernels() -> Vec<String> {
    KernelKind::ALL.iter().map(|k| k.to_string()).collect()
}

/// A snapshot the project writes (CSV, text or PLY; HDF5 and VTU are read by
/// the Python side) as a dict of numpy arrays: `dimension`, `positions`, and
/// `velocities`, `masses`, `densities`, `pressures`, `ids` where present.
#[pyfunction]
fn read_particles<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let s = py.detach(|| sph::io::Snapshot::read(&path)).map_err(error)?;
    let d = s.dimension;
    let dict = PyDict::new(py);
    dict.set_item("dimension", d)?;
    let r = &s.records;
    dict.set_item("positions", matrix(py, r.iter().flat_map(|r| r.position.clone()).collect(), d)?)?;
    if r.iter().all(|r| r.velocity.is_some()) {
        let v = r.iter().flat_map(|r| r.velocity.clone().unwrap_or_default()).collect();
        dict.set_item("velocities", matrix(py, v, d)?)?;
    }
    let column = |f: &dyn Fn(&sph::io::Record) -> Option<f64>| -> Option<Vec<f64>> { r.iter().map(f).collect() };
    for (name, values) in
        [("masses", column(&|r| r.mass)), ("densities", column(&|r| r.density)), ("pressures", column(&|r| r.pressure))]
    {
        if let Some(values) = values {
            dict.set_item(name, values.into_pyarray(py))?;
        }
    }
    if let Some(ids) = r.iter().map(|r| r.id).collect::<Option<Vec<u64>>>() {
        dict.set_item("ids", ids.into_pyarray(py))?;
    }
    Ok(dict)
}

/// The extension module.
#[pymodule]
fn _sph(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SphError", m.py().get_type::<SphError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<PyScene>()?;
    m.add_class::<PySimulation>()?;
    m.add_function(wrap_pyfunction!(scenes, m)?)?;
    m.add_function(wrap_pyfunction!(kernels, m)?)?;
    m.add_function(wrap_pyfunction!(density, m)?)?;
    m.add_function(wrap_pyfunction!(neighbours, m)?)?;
    m.add_function(wrap_pyfunction!(read_particles, m)?)?;
    Ok(())
}
