//! A simulation as a [`RunState`] for checkpoints, and back, with the
//! checkpoint's contents checked like a scene: the per-particle fields are
//! the registry's checkpointed ones (`fields::Roles::checkpoint`), by name.

use super::{BuildError, Simulation};
use crate::fields::{checkpoint_fields, checkpoint_names, restore_fields};
use crate::io::checkpoint::RunState;
use crate::math::Vector;
use crate::scene::Scene;

/// The floating bodies' states, `2D + 7` values each (centre, quaternion,
/// velocity, angular velocity), in the order of the scene's walls.
const FLOATING: &str = "floating_bodies";
/// The fluid's force and torque on each body at the state (`D + 3` values each).
const LOADS: &str = "body_loads";

impl<const D: usize> Simulation<D> {
    /// The complete state, with the scene's text, the next frame number and
    /// the end time the run was asked to reach.
    pub fn to_state(&self, scene: &str, next_frame: u64, end_time: f64) -> RunState {
        let p = &self.particles;
        let mut fields = checkpoint_fields(self);
        let floating: Vec<f64> = self.floating().flat_map(floating_state).collect();
        if !floating.is_empty() {
            fields.push((FLOATING.to_string(), floating));
        }
        if !self.bodies.is_empty() {
            let loads = self.bodies.iter().flat_map(|b| b.load.force.0.into_iter().chain(b.load.torque)).collect();
            fields.push((LOADS.to_string(), loads));
        }
        RunState {
            dimension: D,
            scene: scene.to_string(),
            time: self.time,
            step: self.step,
            dt: self.dt,
            end_time,
            rates_current: self.rates_current,
            next_frame,
            removed: self.removed.clone(),
            id: p.id.clone(),
            wall: self.wall.clone(),
            fields,
        }
    }

    /// The simulation of a checkpoint: the scene's model and domain, the
    /// checkpoint's particles and rates. It continues exactly as the run that
    /// wrote it would have. The contents are checked first: finite values,
    /// masses and densities > 0, every particle inside the domain, the fields
    /// and the particle counts those of the scene.
    pub fn from_state(state: &RunState, scene: &Scene) -> Result<Self, BuildError> {
        if state.dimension != D {
            return Err(BuildError::Dimension { scene: state.dimension, asked: D });
        }
        let mut sim = Self::from_scene(scene)?;
        check_state::<D>(state, &sim)?;
        // The walls' geometry is the scene's: carried over by id.
        let by_id: std::collections::HashMap<u64, usize> =
            sim.particles.id.iter().enumerate().map(|(k, &id)| (id, k)).collect();
        let (normal, depth) = (sim.wall_normal.clone(), sim.wall_depth.clone());
        // Buffer particles born since face along their inlet; fluid has none.
        let open = &sim.model.open;
        let geometry = |(id, &wall): (&u64, &bool)| match (wall, by_id.get(id)) {
            (false, _) => (Vector::zeros(), 0.0),
            (true, Some(&k)) => (normal[k], depth[k]),
            (true, None) => (open.inlet_of(*id, true).map_or(Vector::zeros(), |n| n.direction()), 0.0),
        };
        (sim.wall_normal, sim.wall_depth) = state.id.iter().zip(&state.wall).map(geometry).unzip();
        sim.particles.id = state.id.clone();
        restore_fields(&mut sim, |name| state.field(name));
        // A WCSPH checkpoint holds no warm starts: the incompressible ones start from zero.
        let n = state.id.len();
        let warm = |name: &str| state.field(name).map_or_else(|| vec![0.0; n], <[f64]>::to_vec);
        sim.pressure_stiffness = warm("pressure_stiffness");
        sim.divergence_stiffness = warm("divergence_stiffness");
        sim.wall = state.wall.clone();
        sim.removed = state.removed.clone();
        sim.time = state.time;
        sim.step = state.step;
        sim.dt = state.dt;
        sim.rates_current = state.rates_current;
        let floating = state.field(FLOATING).unwrap_or_default();
        let width = 3 * D + 10;
        let count = sim.floating().count();
        if floating.len() != count * width || floating.iter().any(|v| !v.is_finite()) {
            return Err(BuildError::Checkpoint(format!(
                "its floating bodies' state has {} finite values of {}, the scene's {count} floating bodies {}",
                floating.iter().filter(|v| v.is_finite()).count(),
                floating.len(),
                count * width
            )));
        }
        for (rigid, values) in sim.floating_mut().zip(floating.chunks_exact(width)) {
            rigid.centre = Vector::from_fn(|k| values[k]);
            rigid.orientation = crate::bodies::quaternion::Quaternion(std::array::from_fn(|k| values[D + k]));
            rigid.velocity = Vector::from_fn(|k| values[D + 4 + k]);
            rigid.angular_velocity = std::array::from_fn(|k| values[2 * D + 4 + k]);
            rigid.acceleration = Vector::from_fn(|k| values[2 * D + 7 + k]);
            rigid.angular_acceleration = std::array::from_fn(|k| values[3 * D + 7 + k]);
        }
        let loads = state.field(LOADS).unwrap_or_default();
        let width = D + 3;
        if !loads.is_empty() || state.rates_current {
            if loads.len() != sim.bodies.len() * width || loads.iter().any(|v| !v.is_finite()) {
                return Err(BuildError::Checkpoint(format!(
                    "its bodies' loads are {} values, {} finite, for the scene's {} bodies ({} values)",
                    loads.len(),
                    loads.iter().filter(|v| v.is_finite()).count(),
                    sim.bodies.len(),
                    sim.bodies.len() * width
                )));
            }
            for (body, values) in sim.bodies.iter_mut().zip(loads.chunks_exact(width)) {
                body.load.force = Vector::from_fn(|k| values[k]);
                body.load.torque = std::array::from_fn(|k| values[D + k]);
            }
        }
        // The moving walls at the state's time (the places it holds) with their normals.
        sim.place_bodies(sim.time).map_err(|e| BuildError::Checkpoint(e.to_string()))?;
        sim.rates_of_state(&mut super::OneRank).map_err(|e| BuildError::Checkpoint(e.to_string()))?;
        Ok(sim)
    }

    /// What a state's next step begins from besides its fields, a pure
    /// function of them: the incompressible solvers' lists, densities and
    /// factors; the lists of WCSPH rates carried by the checkpoint.
    pub(crate) fn rates_of_state(&mut self, ranks: &mut dyn super::Ranks<D>) -> Result<(), super::SimulationError> {
        if self.model.solver.is_incompressible() {
            self.incompressible_rates_with(ranks)
        } else if self.rates_current {
            self.relist_with(ranks)
        } else {
            Ok(())
        }
    }
}

/// A floating body's state as the checkpoint holds it.
fn floating_state<const D: usize>(rigid: &crate::bodies::Rigid<D>) -> Vec<f64> {
    let mut v = rigid.centre.0.to_vec();
    v.extend(rigid.orientation.0);
    v.extend(rigid.velocity.0);
    v.extend(rigid.angular_velocity);
    v.extend(rigid.acceleration.0);
    v.extend(rigid.angular_acceleration);
    v
}

/// Fields that checkpoints of earlier versions hold and this version no
/// longer keeps (the wall particles' extrapolated velocity, recomputed
/// every step): read past, not refused.
const RETIRED_FIELDS: &[&str] = &["wall_velocity"];

/// Refuses a checkpoint whose contents do not fit `fresh`, the scene's initial state.
fn check_state<const D: usize>(state: &RunState, fresh: &Simulation<D>) -> Result<(), BuildError> {
    let bad = |message: String| Err(BuildError::Checkpoint(message));
    for (what, v) in [("time", state.time), ("dt", state.dt)] {
        if !(v.is_finite() && v >= 0.0) {
            return bad(format!("its {what} is {v}, expected a finite number ≥ 0"));
        }
    }
    if !(state.end_time.is_finite() && state.end_time > 0.0) {
        return bad(format!("its end time is {}, expected a finite number > 0", state.end_time));
    }
    let n = state.id.len();
    // Fields this run would not write are not of this scene: another solver's, another kind's.
    // Fields earlier versions wrote and this one recomputes are read past.
    let known = fresh.to_state("", 0, 1.0).fields;
    if let Some((name, _)) = state
        .fields
        .iter()
        .find(|(name, _)| !RETIRED_FIELDS.contains(&name.as_str()) && known.iter().all(|(k, _)| k != name))
    {
        return bad(format!("it has a field `{name}` that a run of this scene does not write"));
    }
    for (name, components) in checkpoint_names(fresh) {
        let Some(values) = state.field(name) else { return bad(format!("it has no `{name}` field")) };
        if values.len() != n * components {
            return bad(format!("its `{name}` field has {} values for {n} particles", values.len()));
        }
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return bad(format!("particle {} has a non-finite {name} ({})", state.id[k / components], values[k]));
        }
    }
    for (name, lower) in [("mass", "mass"), ("density", "density")] {
        let values = state.field(name).unwrap_or_default();
        if let Some(k) = values.iter().position(|&v| v <= 0.0) {
            return bad(format!("particle {} has {lower} {} ≤ 0", state.id[k], values[k]));
        }
    }
    let positions = state.field("position").unwrap_or_default();
    for (k, x) in positions.chunks_exact(D).enumerate() {
        let x = Vector::<D>::from_fn(|c| x[c]);
        if !fresh.domain.contains(x) {
            return bad(format!(
                "particle {} at {:?} lies outside the scene's domain [{:?}, {:?}]",
                state.id[k],
                x.0,
                fresh.domain.min().0,
                fresh.domain.max().0
            ));
        }
    }
    let walls = state.wall.iter().filter(|&&w| w).count();
    if walls != fresh.wall_count() {
        return bad(format!("it has {walls} wall particles, the scene {}", fresh.wall_count()));
    }
    let fluid = n - walls;
    // Fluid that came in through an inlet: fluid or removed since.
    let open = &fresh.model.open;
    let came_in = (state.id.iter().zip(&state.wall)).filter(|&(&id, &w)| !w && open.came_in(id)).count()
        + state.removed.iter().filter(|&&id| open.came_in(id)).count();
    if fresh.model.remesh_every == 0 && fluid + state.removed.len() != fresh.fluid_count() + came_in {
        return bad(format!(
            "it has {fluid} fluid particles and {} removed, the scene starts with {} and {came_in} came in",
            state.removed.len(),
            fresh.fluid_count()
        ));
    }
    let mut ids = state.id.clone();
    ids.sort_unstable();
    if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
        return bad(format!("the id {} appears twice", w[0]));
    }
    Ok(())
}
