//! `probes.csv` and `probes.png` of a run: the scene's probes sampled every
//! `output.probe_interval` of simulated time.

use super::time_series::TimeSeries;
use crate::io::run_folder::RunFolder;
use crate::scene::{ProbeKind, Scene};
use crate::simulation::Simulation;
use crate::simulation::probes::{Probe, sample};
use std::path::Path;

/// The probe file of a run.
pub const PROBES: &str = "probes.csv";

/// The simulated time between samples of probes and bodies:
/// `output.probe_interval`, else the frame interval.
pub fn sample_interval(scene: &Scene) -> f64 {
    scene.output.probe_interval.unwrap_or(scene.output.interval)
}

/// The probes of a run and what they have recorded.
pub struct ProbeLog<const D: usize> {
    probes: Vec<Probe<D>>,
    series: TimeSeries,
}

impl<const D: usize> ProbeLog<D> {
    /// The scene's probes, their samples due from `restart` on (the start if
    /// `None`), with the rows up to then that `kept` (the folder of the run
    /// continued) holds.
    pub fn new(scene: &Scene, restart: Option<f64>, kept: Option<&Path>) -> Self {
        let vector = |v: &[f64]| crate::math::Vector::<D>::from_fn(|k| v.get(k).copied().unwrap_or(0.0));
        let probes: Vec<Probe<D>> = (scene.probe.iter())
            .map(|p| match p.kind {
                ProbeKind::Point => Probe::Point { name: p.name.clone(), at: vector(&p.at) },
                ProbeKind::Elevation => Probe::Elevation { name: p.name.clone(), at: vector(&p.at) },
            })
            .collect();
        let columns: Vec<String> = probes.iter().flat_map(Probe::columns).collect();
        let header = format!("t,{}", columns.join(","));
        let series = TimeSeries::new(PROBES, &header, sample_interval(scene), restart, kept);
        Self { probes, series }
    }

    /// Marks the samples due up to `t` as taken.
    pub fn advance(&mut self, t: f64) {
        self.series.advance(t);
    }

    /// Whether there are probes and a sample is due at `t`.
    pub fn due(&self, t: f64) -> bool {
        !self.probes.is_empty() && self.series.due(t)
    }

    /// Samples `sim` and writes the file (then [`advance`](Self::advance)).
    pub fn record(&mut self, sim: &Simulation<D>, folder: &mut RunFolder) -> anyhow::Result<()> {
        self.series.push(sim.time, None, sample(sim, &self.probes));
        self.series.write(folder)
    }

    /// The record of column `name`: `(t, value)` rows.
    fn column(&self, name: &str) -> Vec<(f64, f64)> {
        self.series.column(name)
    }

    /// The summary's lines for `analysis.wave_maker`: the first elevation
    /// probe's waves over the second half of the run to `end_time` against
    /// the first piston's waves of theory, in the still water of the fluid
    /// boxes (from their lowest floor to the gauge's first sample).
    pub fn wave_maker(&self, scene: &Scene, end_time: f64) -> Option<String> {
        use crate::scene::MotionConfig;
        use crate::studies::biesel1951;
        if !scene.analysis.wave_maker {
            return None;
        }
        let (stroke, period) = scene.wall.iter().find_map(|w| match w.motion {
            Some(MotionConfig::Piston { stroke, period, .. }) => Some((stroke, period)),
            _ => None,
        })?;
        let gauge = scene.probe.iter().find(|p| p.kind == ProbeKind::Elevation)?;
        let record = self.column(&format!("{}_elevation", gauge.name));
        let up = D - 1;
        let boxes = || scene.fluid.iter().filter(|f| f.has_box());
        let floor = boxes().map(|f| f.min[up]).fold(f64::INFINITY, f64::min);
        // The still level is the gauge's first sample: the lattice rounds a box's
        // height to whole spacings.
        let depth = record.first()?.1 - floor;
        let gravity = scene.gravity.as_ref().map_or(0.0, |g| g.iter().map(|x| x * x).sum::<f64>().sqrt());
        let height = biesel1951::wave_height(stroke, period, depth, gravity);
        let (from, to) = (0.5 * end_time, end_time);
        let Some(waves) = biesel1951::waves(&record, from, to) else {
            return Some(format!(
                "wave maker: no whole wave at `{}` over {from} ≤ t ≤ {to} s (theory: H = {height:.4} m)\n",
                gauge.name
            ));
        };
        Some(format!(
            "wave maker (Biésel 1951), stroke {stroke} m, period {period} s, depth {depth:.4} m: at `{}` over {from} ≤ t ≤ {to} s, {} waves of height {:.4} m against {height:.4} m ({:+.1}%), period {:.4} s ({:+.2}%)\n",
            gauge.name,
            waves.count,
            waves.height,
            100.0 * (waves.height / height - 1.0),
            waves.period,
            100.0 * (waves.period / period - 1.0),
        ))
    }

    /// `probes.png`: each column against time, one chart per column.
    pub fn plot(&self, folder: &mut RunFolder, label: &str) -> anyhow::Result<()> {
        if self.probes.is_empty() {
            return Ok(());
        }
        let unit = |name: &str| {
            if name.ends_with("_p") {
                "Pa"
            } else if name.ends_with("_elevation") {
                "m"
            } else {
                "m/s"
            }
        };
        self.series.plot(folder, "probes.png", label, None, unit)
    }
}
