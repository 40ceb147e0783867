//! A simulation as a [`RunState`] for checkpoints, and back.

use super::{BuildError, Simulation};
use crate::io::checkpoint::RunState;
use crate::math::Vector;
use crate::scene::Scene;

fn flatten<const D: usize>(v: &[Vector<D>]) -> Vec<f64> {
    v.iter().flat_map(|x| x.0).collect()
}

fn unflatten<const D: usize>(v: &[f64]) -> Vec<Vector<D>> {
    v.chunks_exact(D).map(|c| Vector::from_fn(|k| c[k])).collect()
}

impl<const D: usize> Simulation<D> {
    /// The complete state, with the scene's text and the next frame number.
    pub fn to_state(&self, scene: &str, next_frame: u64) -> RunState {
        let p = &self.particles;
        RunState {
            dimension: D,
            scene: scene.to_string(),
            time: self.time,
            step: self.step,
            dt: self.dt,
            rates_current: self.rates_current,
            next_frame,
            removed: self.removed.clone(),
            id: p.id.clone(),
            wall: self.wall.clone(),
            vectors: [
                flatten(&p.position),
                flatten(&p.velocity),
                flatten(&self.acceleration),
                flatten(&self.xsph),
                flatten(&self.concentration_gradient),
                flatten(&self.wall_velocity),
            ],
            scalars: [p.mass.clone(), p.density.clone(), p.pressure.clone(), self.density_rate.clone()],
        }
    }

    /// The simulation of a checkpoint: the scene's model and domain, the
    /// checkpoint's particles and rates. It continues exactly as the run that
    /// wrote it would have.
    pub fn from_state(state: &RunState, scene: &Scene) -> Result<Self, BuildError> {
        if state.dimension != D {
            return Err(BuildError::Dimension { scene: state.dimension, asked: D });
        }
        let mut sim = Self::from_scene(scene)?;
        let p = &mut sim.particles;
        p.id = state.id.clone();
        p.position = unflatten(&state.vectors[0]);
        p.velocity = unflatten(&state.vectors[1]);
        p.mass = state.scalars[0].clone();
        p.density = state.scalars[1].clone();
        p.pressure = state.scalars[2].clone();
        sim.acceleration = unflatten(&state.vectors[2]);
        sim.xsph = unflatten(&state.vectors[3]);
        sim.concentration_gradient = unflatten(&state.vectors[4]);
        sim.wall_velocity = unflatten(&state.vectors[5]);
        sim.density_rate = state.scalars[3].clone();
        sim.wall = state.wall.clone();
        sim.removed = state.removed.clone();
        sim.time = state.time;
        sim.step = state.step;
        sim.dt = state.dt;
        sim.rates_current = state.rates_current;
        if sim.rates_current {
            // The lists of the state: a pure function of the positions.
            sim.refresh_lists().map_err(|e| BuildError::Placement(e.to_string()))?;
        }
        Ok(sim)
    }
}
