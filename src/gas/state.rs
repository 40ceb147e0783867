//! A gas simulation as a [`RunState`] for checkpoints, and back: every field
//! the next step reads, so that a restart continues with the same bits.

use super::{GasError, GasSimulation, Rates};
use crate::io::checkpoint::RunState;
use crate::kernels::Kernel;
use crate::math::Vector;
use crate::scene::GasScene;

fn flatten<const D: usize>(v: impl Iterator<Item = Vector<D>>) -> Vec<f64> {
    v.flat_map(|x| x.0).collect()
}

fn unflatten<const D: usize>(v: &[f64]) -> Vec<Vector<D>> {
    v.chunks_exact(D).map(|c| Vector::from_fn(|k| c[k])).collect()
}

/// The vector fields of a gas checkpoint.
const VECTORS: [&str; 3] = ["position", "velocity", "acceleration"];
/// The scalar fields of a gas checkpoint.
const SCALARS: [&str; 13] = [
    "mass",
    "internal_energy",
    "smoothing_length",
    "alpha",
    "density",
    "omega",
    "pressure",
    "sound_speed",
    "divergence",
    "energy_rate",
    "heating_rate",
    "alpha_rate",
    "signal_speed",
];

impl<K: Kernel, const D: usize> GasSimulation<K, D> {
    /// The complete state, with the scene's text, the next frame number and
    /// the end time the run was asked to reach.
    pub fn to_state(&self, scene: &str, next_frame: u64, end_time: f64, dt: f64) -> RunState {
        let p = &self.particles;
        let r = &self.rates;
        let vectors = [
            flatten(p.position.iter().copied()),
            flatten(p.velocity.iter().copied()),
            flatten(r.acceleration.iter().copied()),
        ];
        let scalars = [
            p.mass.clone(),
            p.internal_energy.clone(),
            p.smoothing_length.clone(),
            self.alpha.clone(),
            self.density.clone(),
            self.omega.clone(),
            self.pressure.clone(),
            self.sound_speed.clone(),
            self.divergence.clone(),
            r.energy.clone(),
            r.heating.clone(),
            r.alpha.clone(),
            r.signal.clone(),
        ];
        let mut fields: Vec<(String, Vec<f64>)> =
            VECTORS.iter().zip(vectors).map(|(name, v)| (name.to_string(), v)).collect();
        fields.extend(SCALARS.iter().zip(scalars).map(|(name, v)| (name.to_string(), v)));
        if self.settings.entropy {
            fields.push(("entropy".to_string(), self.entropy.clone()));
        }
        RunState {
            dimension: D,
            scene: scene.to_string(),
            time: self.time,
            step: self.steps,
            dt,
            end_time,
            rates_current: true,
            next_frame,
            removed: Vec::new(),
            id: p.id.clone(),
            wall: p.fixed.clone(),
            fields,
        }
    }

    /// The simulation of a checkpoint of `scene`: it continues exactly as the
    /// run that wrote it would have. Refused unless every field is there, with
    /// one finite value per particle (per component), masses, densities and
    /// smoothing lengths positive, and the scene's particle count.
    pub fn from_state(state: &RunState, scene: &GasScene, kernel: K) -> Result<Self, GasError> {
        let bad = |what: String| GasError::Invalid(format!("the checkpoint does not fit its scene: {what}"));
        if state.dimension != D {
            return Err(bad(format!("it is {}D, the scene {D}D", state.dimension)));
        }
        let mut sim = Self::from_scene(scene, kernel)?;
        let n = sim.particles.len();
        let entropy = sim.settings.entropy.then_some("entropy");
        let known = |name: &str| VECTORS.iter().chain(SCALARS.iter()).chain(entropy.iter()).any(|k| *k == name);
        if let Some((name, _)) = state.fields.iter().find(|(name, _)| !known(name)) {
            return Err(bad(format!("it has a field `{name}` that a run of this scene does not write")));
        }
        if state.wall.len() != n {
            return Err(bad(format!("{} particles, the scene has {n}", state.wall.len())));
        }
        // The scene's particles, in the order of their ids.
        if state.id.iter().zip(0..).any(|(&id, k)| id != k) || state.id.len() != n {
            return Err(bad("the particle ids are not 0, 1, … in order".into()));
        }
        let field = |name: &str, components: usize| -> Result<&[f64], GasError> {
            let values = state.field(name).ok_or_else(|| bad(format!("no `{name}` field")))?;
            if values.len() != n * components {
                return Err(bad(format!("`{name}` has {} values for {n} particles", values.len())));
            }
            if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                return Err(bad(format!("`{name}` value {k} is {}", values[k])));
            }
            Ok(values)
        };
        for name in ["mass", "density", "smoothing_length", "omega"] {
            if let Some(k) = field(name, 1)?.iter().position(|&v| v <= 0.0) {
                return Err(bad(format!("`{name}` of particle {k} is not positive")));
            }
        }
        if !(state.time.is_finite() && state.time >= 0.0) {
            return Err(bad(format!("the time {}", state.time)));
        }
        let p = &mut sim.particles;
        p.position = unflatten(field("position", D)?);
        // A run's particles may leave the box along open axes (an expanding
        // envelope); along periodic ones they are always inside it.
        let outside = p.position.iter().enumerate().find_map(|(k, &x)| Some((k, sim.domain.periodic_axis_outside(x)?)));
        if let Some((k, axis)) = outside {
            let (x, min, max) = (p.position[k][axis], sim.domain.min()[axis], sim.domain.max()[axis]);
            return Err(bad(format!(
                "particle {k} is outside the periodic box along axis {axis}: {x} not in [{min}, {max})"
            )));
        }
        p.velocity = unflatten(field("velocity", D)?);
        p.mass = field("mass", 1)?.to_vec();
        p.internal_energy = field("internal_energy", 1)?.to_vec();
        p.smoothing_length = field("smoothing_length", 1)?.to_vec();
        p.fixed = state.wall.clone();
        sim.alpha = field("alpha", 1)?.to_vec();
        sim.density = field("density", 1)?.to_vec();
        sim.omega = field("omega", 1)?.to_vec();
        sim.pressure = field("pressure", 1)?.to_vec();
        sim.sound_speed = field("sound_speed", 1)?.to_vec();
        sim.divergence = field("divergence", 1)?.to_vec();
        let acceleration: Vec<Vector<D>> = unflatten(field("acceleration", D)?);
        let (energy, heating) = (field("energy_rate", 1)?, field("heating_rate", 1)?);
        let (alpha, signal) = (field("alpha_rate", 1)?, field("signal_speed", 1)?);
        sim.rates = Rates {
            acceleration,
            energy: energy.to_vec(),
            heating: heating.to_vec(),
            alpha: alpha.to_vec(),
            signal: signal.to_vec(),
        };
        if sim.settings.entropy {
            sim.entropy = field("entropy", 1)?.to_vec();
        }
        sim.time = state.time;
        sim.steps = state.step;
        Ok(sim)
    }
}
