//! `bodies.csv` and `bodies.png` of a run: every body's place, orientation,
//! velocities and the fluid's force and torque on it, sampled with the
//! probes (every `output.probe_interval` of simulated time).
//!
//! Columns (SI): `t, body, x, y[, z]`, then `angle` (2D, rad) or
//! `qw, qx, qy, qz` (3D, the orientation relative to `t = 0`), `vx, vy[, vz]`,
//! `omega` (2D) or `wx, wy, wz`, `fx, fy[, fz]` (from the fluid; per metre
//! of depth in 2D), `torque` (2D) or `tx, ty, tz` (about the body's centre:
//! its centre of mass if it floats, the centroid of its particles otherwise).

use super::probe_log::sample_interval;
use super::time_series::TimeSeries;
use crate::io::run_folder::RunFolder;
use crate::scene::Scene;
use crate::simulation::Simulation;
use std::path::Path;

/// The body file of a run.
pub const BODIES: &str = "bodies.csv";

/// The header of `bodies.csv` in `D` dimensions.
pub fn header(d: usize) -> String {
    let axes = &["x", "y", "z"][..d];
    let prefixed = |p: &str| axes.iter().map(|a| format!("{p}{a}")).collect::<Vec<_>>();
    let mut columns: Vec<String> = vec!["t".into(), "body".into()];
    columns.extend(axes.iter().map(|a| a.to_string()));
    if d == 2 {
        columns.push("angle".into());
    } else {
        columns.extend(["qw", "qx", "qy", "qz"].map(String::from));
    }
    columns.extend(prefixed("v"));
    if d == 2 {
        columns.push("omega".into());
    } else {
        columns.extend(["wx", "wy", "wz"].map(String::from));
    }
    columns.extend(prefixed("f"));
    if d == 2 {
        columns.push("torque".into());
    } else {
        columns.extend(["tx", "ty", "tz"].map(String::from));
    }
    columns.join(",")
}

/// The bodies' record of a run.
pub struct BodyLog {
    series: TimeSeries,
    any: bool,
}

impl BodyLog {
    /// The record of the scene's bodies from `restart` on, with the rows up
    /// to then that `kept` holds.
    pub fn new<const D: usize>(sim: &Simulation<D>, scene: &Scene, restart: Option<f64>, kept: Option<&Path>) -> Self {
        let series = TimeSeries::new(BODIES, &header(D), sample_interval(scene), restart, kept);
        Self { series, any: !sim.bodies.is_empty() }
    }

    /// Whether there are bodies and a sample is due at `t`.
    pub fn due(&self, t: f64) -> bool {
        self.any && self.series.due(t)
    }

    /// Marks the samples due up to `t` as taken.
    pub fn advance(&mut self, t: f64) {
        self.series.advance(t);
    }

    /// A row per body of `sim` (any rank's: every rank holds the same
    /// bodies), into the file.
    pub fn record<const D: usize>(&mut self, sim: &Simulation<D>, folder: &mut RunFolder) -> anyhow::Result<()> {
        for body in &sim.bodies {
            let frame = body.frame();
            let mut values: Vec<f64> = frame.centre.0.to_vec();
            if D == 2 {
                values.push(frame.orientation.angle_about_z());
            } else {
                values.extend(frame.orientation.0);
            }
            values.extend(frame.velocity.0);
            if D == 2 {
                values.push(frame.angular_velocity[2]);
            } else {
                values.extend(frame.angular_velocity);
            }
            values.extend(body.load.force.0);
            if D == 2 {
                values.push(body.load.torque[2]);
            } else {
                values.extend(body.load.torque);
            }
            self.series.push(sim.time, Some(&body.name), values);
        }
        self.series.write(folder)
    }

    /// `bodies.png`: each column against time, a line per body.
    pub fn plot(&self, folder: &mut RunFolder, label: &str) -> anyhow::Result<()> {
        if !self.any {
            return Ok(());
        }
        let unit = |name: &str| match name {
            "angle" => "rad",
            "omega" | "wx" | "wy" | "wz" => "rad/s",
            "qw" | "qx" | "qy" | "qz" => "1",
            "torque" | "tx" | "ty" | "tz" => "N m",
            n if n.starts_with('v') => "m/s",
            n if n.starts_with('f') => "N",
            _ => "m",
        };
        self.series.plot(folder, "bodies.png", label, Some(1), unit)
    }
}
