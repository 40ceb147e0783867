//! The figures of a finished run, as `sph bench run --json` prints them and
//! `sph run` writes them into `summary.json`, and the split of the step time.

use crate::simulation::{Simulation, Timings};
use serde::Serialize;

/// The figures every run's `summary.json` holds, liquid or gas, under the
/// same keys; each family adds its own.
#[derive(Clone, Debug, Serialize)]
pub struct SharedFigures {
    /// The scene's name.
    pub scene: String,
    /// The scheme: the liquid's pressure solver (`wcsph`, `dfsph`, …) or `gas`.
    pub solver: String,
    /// The dimension.
    pub dim: usize,
    /// Particles at the end, moving and boundary.
    pub particles: usize,
    /// The particles that move (fluid, or gas but its fixed boundary).
    pub moving_particles: usize,
    /// The boundary particles (walls, or the gas's fixed ones).
    pub boundary_particles: usize,
    /// Ranks the run was split over.
    pub ranks: usize,
    /// Worker threads.
    pub threads: usize,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time covered (s).
    pub sim_time: f64,
    /// Wall-clock seconds of the stepping alone.
    pub wall_s: f64,
    /// Wall-clock seconds of the set-up before it.
    pub setup_s: f64,
    /// `sim_time / steps` (s).
    pub mean_dt: f64,
    /// `wall_s` per moving particle and step (µs).
    pub us_per_particle_step: f64,
}

impl SharedFigures {
    /// The figures of a run of `moving` moving and `boundary` boundary
    /// particles that took `steps` steps over `sim_time` seconds.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        scene: &str,
        solver: &str,
        dim: usize,
        (moving, boundary): (usize, usize),
        ranks: usize,
        steps: u64,
        sim_time: f64,
        (wall_s, setup_s): (f64, f64),
    ) -> Self {
        Self {
            scene: scene.to_string(),
            solver: solver.to_string(),
            dim,
            particles: moving + boundary,
            moving_particles: moving,
            boundary_particles: boundary,
            ranks,
            threads: rayon::current_num_threads(),
            steps,
            sim_time,
            wall_s,
            setup_s,
            mean_dt: if steps > 0 { sim_time / steps as f64 } else { 0.0 },
            us_per_particle_step: wall_s * 1e6 / (steps.max(1) as f64 * moving.max(1) as f64),
        }
    }
}

/// One liquid run's figures; the keys of `summary.json` and `sph bench run --json`.
#[derive(Clone, Debug, Serialize)]
pub struct RunFigures {
    /// The figures every run has.
    #[serde(flatten)]
    pub shared: SharedFigures,
    /// Fluid particles at the end (`moving_particles`, by its liquid name).
    pub fluid_particles: usize,
    /// Density-solve iterations per step (0 for WCSPH).
    pub mean_pressure_iterations: f64,
    /// Divergence-solve iterations per step (0 but for DFSPH).
    pub mean_divergence_iterations: f64,
    /// The largest density error over the fluid at the end, a fraction:
    /// `|ρ/ρ₀ − 1|` for WCSPH, the compression `max(ρ/ρ₀ − 1, 0)` for the
    /// incompressible solvers.
    pub max_density_error: f64,
    /// The mean of the same.
    pub mean_density_error: f64,
}

impl RunFigures {
    /// The figures of `sim` after `steps` steps over `sim_time` seconds, on `ranks` ranks.
    pub fn of<const D: usize>(
        scene: &str,
        sim: &Simulation<D>,
        steps: u64,
        sim_time: f64,
        (wall_s, setup_s): (f64, f64),
        ranks: usize,
    ) -> Self {
        let d = sim.diagnostics();
        let s = sim.solve_stats;
        let per_step = |total: u64| if s.steps > 0 { total as f64 / s.steps as f64 } else { 0.0 };
        let counts = (d.fluid_particles, sim.wall_count());
        Self {
            shared: SharedFigures::new(
                scene,
                sim.model.solver.name(),
                D,
                counts,
                ranks,
                steps,
                sim_time,
                (wall_s, setup_s),
            ),
            fluid_particles: d.fluid_particles,
            mean_pressure_iterations: per_step(s.total_pressure_iterations),
            mean_divergence_iterations: per_step(s.total_divergence_iterations),
            max_density_error: d.max_density_error,
            mean_density_error: d.mean_density_error,
        }
    }

    /// The figures as one line of JSON.
    pub fn json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// The parts of the step time, in percent, with their names.
pub fn time_split(t: &Timings, incompressible: bool) -> String {
    let parts = if incompressible {
        vec![
            ("search", t.search),
            ("densities, αᵢ and non-pressure forces", t.density),
            ("divergence solve", t.divergence_solve),
            ("density solve", t.pressure_solve),
            ("integration", t.integrate),
        ]
    } else {
        vec![("search", t.search), ("density", t.density), ("forces", t.forces), ("integration", t.integrate)]
    };
    percentages(&parts)
}

/// Named parts of a time as a JSON object of seconds: `{"name": s, …}`.
pub fn seconds_by_part(parts: &[(&str, f64)]) -> serde_json::Value {
    parts.iter().map(|&(name, s)| (name.to_string(), serde_json::json!(s))).collect()
}

/// Named parts of a time as percentages of their sum: `"name 12%, …"`.
pub fn percentages(parts: &[(&str, f64)]) -> String {
    let total = parts.iter().map(|p| p.1).sum::<f64>().max(1e-12);
    parts.iter().map(|(name, v)| format!("{name} {:.0}%", 100.0 * v / total)).collect::<Vec<_>>().join(", ")
}
