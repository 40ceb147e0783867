//! The surge front of a collapsing water column against the experiment of
//! Koshizuka & Oka (1996).
//!
//! A column of width `a` and height `2a` stands against the left wall of a dry
//! tank. The front is the farthest fluid particle near the floor, measured from
//! the left wall, plus half a spacing (the particle's own extent), so that
//! `Z = x_front/a` is 1 at the start. Time is `T = t √(2g/a)`.
//!
//! The measurements are in `data/dam_break_front_koshizuka_oka_1996.csv`
//! (Koshizuka, S. & Oka, Y. (1996), Nucl. Sci. Eng. 123, 421–434).

use crate::plot::{LineChart, Series, SeriesStyle, line_chart};
use std::path::Path;

/// The experimental points `(T, Z)`.
pub fn experiment() -> Vec<(f64, f64)> {
    include_str!("../../data/dam_break_front_koshizuka_oka_1996.csv")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('T'))
        .filter_map(|l| {
            let (t, z) = l.split_once(',')?;
            Some((t.trim().parse().ok()?, z.trim().parse().ok()?))
        })
        .collect()
}

/// Tracks the front of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct FrontTracker {
    /// Column width `a` (m).
    pub column_width: f64,
    /// `|g|` (m/s²).
    pub gravity: f64,
    /// Particle spacing (m).
    pub spacing: f64,
    /// The left wall's position along the flow (x) (m).
    pub wall: f64,
    /// The floor's height (m), along the last axis.
    pub floor: f64,
    /// `(T, Z)` so far.
    pub front: Vec<(f64, f64)>,
}

impl FrontTracker {
    /// A tracker for fluid initially at `positions` (each `[x, …, height]`).
    pub fn new(column_width: f64, gravity: f64, spacing: f64, positions: impl Iterator<Item = (f64, f64)>) -> Self {
        let (mut left, mut floor) = (f64::INFINITY, f64::INFINITY);
        for (x, z) in positions {
            left = left.min(x);
            floor = floor.min(z);
        }
        Self {
            column_width,
            gravity,
            spacing,
            wall: left - 0.5 * spacing,
            floor: floor - 0.5 * spacing,
            front: Vec::new(),
        }
    }

    /// Records the front at time `t` from the fluid's `(x, height)` positions.
    pub fn record(&mut self, t: f64, positions: impl Iterator<Item = (f64, f64)>) -> (f64, f64) {
        let band = 2.0 * self.spacing;
        let front = positions.filter(|&(_, z)| z - self.floor < band).map(|(x, _)| x).fold(f64::NEG_INFINITY, f64::max);
        let point = (
            t * (2.0 * self.gravity / self.column_width).sqrt(),
            (front + 0.5 * self.spacing - self.wall) / self.column_width,
        );
        self.front.push(point);
        point
    }

    /// The computed front at the experiment's times up to `t_max`: `(T, Z_exp,
    /// Z_sph, relative deviation)`, by linear interpolation of the recorded front.
    pub fn comparison(&self, t_max: f64) -> Vec<(f64, f64, f64, f64)> {
        experiment()
            .into_iter()
            .filter(|&(t, _)| t <= t_max)
            .filter_map(|(t, z)| {
                let k = self.front.windows(2).position(|w| w[0].0 <= t && t <= w[1].0)?;
                let (a, b) = (self.front[k], self.front[k + 1]);
                let s = if b.0 > a.0 { (t - a.0) / (b.0 - a.0) } else { 0.0 };
                let zs = a.1 + s * (b.1 - a.1);
                Some((t, z, zs, (zs - z) / z))
            })
            .collect()
    }

    /// `front.csv`: header `T,Z`, one row per recorded frame.
    pub fn csv(&self) -> String {
        let mut s = String::from("T,Z\n");
        for &(t, z) in &self.front {
            crate::io::push_f64(&mut s, t);
            s.push(',');
            crate::io::push_f64(&mut s, z);
            s.push('\n');
        }
        s
    }

    /// A PNG of the computed front against the experiment.
    pub fn plot(&self, path: &Path, label: &str) -> Result<(), crate::plot::PlotError> {
        let chart = LineChart {
            title: format!("Dam break: surge front, {label}"),
            x_label: "T = t·√(2g/a) (dimensionless)".into(),
            y_label: "Z = x_front / a (dimensionless)".into(),
            log_x: false,
            log_y: false,
            series: vec![
                Series { label: "sph".into(), points: self.front.clone(), style: SeriesStyle::Line },
                Series { label: "Koshizuka & Oka (1996)".into(), points: experiment(), style: SeriesStyle::Markers },
            ],
        };
        line_chart(path, &chart)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn experiment_loads_and_front_is_measured() {
        let e = experiment();
        assert_eq!(e.len(), 9);
        assert_eq!(e[0], (0.0, 1.0));
        let dx = 0.01;
        let column: Vec<(f64, f64)> =
            (0..10).flat_map(|i| (0..20).map(move |j| ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx))).collect();
        let mut tracker = FrontTracker::new(0.1, 9.81, dx, column.iter().copied());
        assert!((tracker.record(0.0, column.iter().copied()).1 - 1.0).abs() < 1e-12);
        // A front moving at constant speed; a droplet high above is ignored.
        let moved = column.iter().map(|&(x, z)| (x * 2.0, z)).chain([(5.0, 0.15)]);
        let (t, z) = tracker.record(0.1, moved);
        assert!((z - (0.19 + 0.005) / 0.1).abs() < 1e-9, "{z}");
        assert!((t - 0.1 * (2.0 * 9.81 / 0.1f64).sqrt()).abs() < 1e-12);
        assert!(tracker.csv().starts_with("T,Z\n0,1\n"));
    }
}
