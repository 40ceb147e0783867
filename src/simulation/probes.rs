//! Probes: the pressure and velocity at a point, interpolated from the fluid
//! with Shepard's normalisation, `f(x) = Σ_j V_j f_j W(x − x_j) / Σ_j V_j W(x − x_j)`
//! (`V_j = m_j/ρ_j`); and the free-surface elevation along a vertical line,
//! where the fluid fraction `φ(x) = Σ_j V_j W(x − x_j)` (1 in the bulk, the
//! kernel being normalised on the lattice) falls through ½.

use super::Simulation;
use crate::kernels::{Kernel, KernelVisitor};
use crate::math::Vector;

/// What a probe measures, and where.
#[derive(Clone, Debug, PartialEq)]
pub enum Probe<const D: usize> {
    /// Pressure and velocity at a point.
    Point {
        /// Its name, the prefix of its columns.
        name: String,
        /// The point (m).
        at: Vector<D>,
    },
    /// The free-surface elevation on the vertical line through a point.
    Elevation {
        /// Its name, the prefix of its column.
        name: String,
        /// A point of the line (m); its height does not matter.
        at: Vector<D>,
    },
}

/// The axis names of velocity columns.
const AXES: [&str; 3] = ["vx", "vy", "vz"];

impl<const D: usize> Probe<D> {
    /// The probe's columns: `NAME_p, NAME_vx, …` for a point, `NAME_elevation`
    /// for a line.
    pub fn columns(&self) -> Vec<String> {
        match self {
            Probe::Point { name, .. } => {
                std::iter::once(format!("{name}_p")).chain(AXES[..D].iter().map(|a| format!("{name}_{a}"))).collect()
            }
            Probe::Elevation { name, .. } => vec![format!("{name}_elevation")],
        }
    }
}

/// Every probe's values in the order of their columns: NaN where a probe
/// has no fluid within the kernel's support (a dry point, a dry line).
pub fn sample<const D: usize>(sim: &Simulation<D>, probes: &[Probe<D>]) -> Vec<f64> {
    sim.model.kernel.visit(Sampler { sim, probes })
}

struct Sampler<'a, const D: usize> {
    sim: &'a Simulation<D>,
    probes: &'a [Probe<D>],
}

impl<const D: usize> KernelVisitor for Sampler<'_, D> {
    type Output = Vec<f64>;
    fn visit<K: Kernel>(self, kernel: K) -> Vec<f64> {
        let sim = self.sim;
        let w = sim.model.scaled_kernel(kernel);
        let support = sim.model.support_radius;
        let p = &sim.particles;
        let fluid = || (0..p.len()).filter(|&i| !sim.wall[i]);
        let volume = |i: usize| p.mass[i] / p.density[i];
        let g = sim.model.gravity;
        let up = if g.norm() > 0.0 { -g / g.norm() } else { Vector::from_fn(|k| if k == D - 1 { 1.0 } else { 0.0 }) };
        let mut out = Vec::new();
        for probe in self.probes {
            match probe {
                Probe::Point { at, .. } => {
                    let (mut weight, mut pressure, mut velocity) = (0.0, 0.0, Vector::<D>::zeros());
                    for i in fluid() {
                        let r = sim.domain.separation(*at, p.position[i]).norm();
                        if r < support {
                            let vw = volume(i) * w.w(r);
                            weight += vw;
                            pressure += vw * p.pressure[i];
                            velocity += p.velocity[i] * vw;
                        }
                    }
                    let shepard = |x: f64| if weight > 0.0 { x / weight } else { f64::NAN };
                    out.push(shepard(pressure));
                    out.extend(velocity.0.iter().map(|&v| shepard(v)));
                }
                Probe::Elevation { at, .. } => {
                    // The fluid within the support of the line, as (height, across², volume).
                    let column: Vec<(f64, f64, f64)> = fluid()
                        .filter_map(|i| {
                            let r = sim.domain.separation(p.position[i], *at);
                            let height = up.dot(r);
                            let across2 = (r - up * height).norm_squared();
                            (across2 < support * support).then(|| (height, across2, volume(i)))
                        })
                        .collect();
                    out.push(surface_height(&column, support, sim.model.spacing, |r| w.w(r)) + up.dot(*at));
                }
            }
        }
        out
    }
}

/// The highest height at which the fluid fraction of `column` crosses ½
/// going up, interpolated between samples an eighth of a spacing apart; NaN
/// for an empty column.
fn surface_height(column: &[(f64, f64, f64)], support: f64, spacing: f64, w: impl Fn(f64) -> f64) -> f64 {
    let Some(top) = column.iter().map(|c| c.0).reduce(f64::max) else { return f64::NAN };
    let bottom = column.iter().map(|c| c.0).fold(f64::INFINITY, f64::min);
    let fraction = |s: f64| -> f64 {
        column.iter().map(|&(h, across2, v)| v * w((across2 + (s - h) * (s - h)).sqrt())).sum::<f64>()
    };
    let step = spacing / 8.0;
    // From above the highest particle down to the first height where the fluid fills half.
    let mut s = top + support;
    let mut above = fraction(s);
    while s > bottom - support {
        let below = fraction(s - step);
        if below >= 0.5 && above < 0.5 {
            return s - step + step * (below - 0.5) / (below - above);
        }
        s -= step;
        above = below;
    }
    f64::NAN
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    /// Still water 0.3 m deep in a tank at rest: the gauge finds the surface
    /// within a tenth of a spacing, the point probe the hydrostatic pressure
    /// of the initial state and no velocity, a dry probe NaN.
    #[test]
    fn probes_in_still_water() {
        let text = r#"
            dimension = 2
            end_time = 0.1
            gravity = [0.0, -9.81]
            [particles]
            spacing = 0.01
            [domain]
            min = [-0.1, -0.1]
            max = [1.1, 0.6]
            [[fluid]]
            min = [0.0, 0.0]
            max = [1.0, 0.3]
            hydrostatic = true
            [[container]]
            inner_min = [0.0, 0.0]
            inner_max = [1.0, 0.5]
            open_top = true
            [equation_of_state]
            type = "tait"
            max_speed = 2.0
        "#;
        let scene = Scene::parse(text, "test").unwrap();
        let sim = Simulation::<2>::from_scene(&scene).unwrap();
        let probes = [
            Probe::Elevation { name: "gauge".into(), at: Vector::new([0.503, 0.0]) },
            Probe::Point { name: "deep".into(), at: Vector::new([0.5, 0.1]) },
            Probe::Point { name: "dry".into(), at: Vector::new([0.5, 0.5]) },
        ];
        assert_eq!(probes[1].columns(), ["deep_p", "deep_vx", "deep_vy"]);
        let values = sample(&sim, &probes);
        assert!((values[0] - 0.3).abs() < 0.1 * 0.01, "surface at {} m", values[0]);
        let rho_g_depth = 1000.0 * 9.81 * 0.2;
        assert!((values[1] / rho_g_depth - 1.0).abs() < 0.01, "pressure {} Pa against {rho_g_depth}", values[1]);
        assert!(values[2].abs() < 1e-12 && values[3].abs() < 1e-12);
        assert!(values[4..].iter().all(|v| v.is_nan()), "{:?}", &values[4..]);
    }
}
