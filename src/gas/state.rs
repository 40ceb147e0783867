//! A gas simulation as a [`RunState`] for checkpoints, and back: every field
//! the next step reads (the registry's checkpointed ones, by name), so that a
//! restart continues with the same bits.

use super::{GasError, GasSimulation};
use crate::fields::{checkpoint_fields, checkpoint_names, restore_fields};
use crate::io::checkpoint::RunState;
use crate::kernels::Kernel;
use crate::scene::GasScene;

impl<K: Kernel, const D: usize> GasSimulation<K, D> {
    /// The complete state, with the scene's text, the next frame number and
    /// the end time the run was asked to reach.
    pub fn to_state(&self, scene: &str, next_frame: u64, end_time: f64, dt: f64) -> RunState {
        let p = &self.particles;
        let fields = checkpoint_fields(self);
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
        let stored = checkpoint_names(&sim);
        let known = |name: &str| stored.iter().any(|(k, _)| *k == name);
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
        // Every checkpointed array of the registry, one finite value per particle and component.
        for &(name, components) in &stored {
            field(name, components)?;
        }
        for name in ["mass", "density", "smoothing_length", "omega"] {
            if let Some(k) = field(name, 1)?.iter().position(|&v| v <= 0.0) {
                return Err(bad(format!("`{name}` of particle {k} is not positive")));
            }
        }
        if !(state.time.is_finite() && state.time >= 0.0) {
            return Err(bad(format!("the time {}", state.time)));
        }
        restore_fields(&mut sim, |name| state.field(name));
        sim.particles.fixed = state.wall.clone();
        // A run's particles may leave the box along open axes (an expanding
        // envelope); along periodic ones they are always inside it.
        let p = &sim.particles;
        let outside = p.position.iter().enumerate().find_map(|(k, &x)| Some((k, sim.domain.periodic_axis_outside(x)?)));
        if let Some((k, axis)) = outside {
            let (x, min, max) = (p.position[k][axis], sim.domain.min()[axis], sim.domain.max()[axis]);
            return Err(bad(format!(
                "particle {k} is outside the periodic box along axis {axis}: {x} not in [{min}, {max})"
            )));
        }
        sim.time = state.time;
        sim.steps = state.step;
        Ok(sim)
    }
}
