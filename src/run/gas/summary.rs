//! The summary of a gas run: the conserved totals, and the scene's check
//! against its exact answer (Riemann problem, Sedov–Taylor, Noh, Gresho–Chan,
//! McNally et al.'s Kelvin–Helmholtz reference, Evrard's energies, the
//! Lane–Emden star).

use super::{Output, profile};
use crate::engine::Finished;
use crate::exact::{RiemannProblem, SedovTaylor};
use crate::gas::GasSimulation;
use crate::gas::problems::{evrard1988, gresho_chan1990, kelvin_helmholtz, lane_emden, noh, sedov_taylor, shock_tube};
use crate::io::run_folder::Status;
use crate::kernels::Kernel;
use crate::math::Vector;
use crate::plot::{LineChart, Series, SeriesStyle};
use crate::run::figures::{SharedFigures, percentages, seconds_by_part};
use crate::scene::gas::{GasScene, InitialGas};
use anyhow::Context;
use std::path::Path;

/// The exact answer a scene's summary compares with, where there is one.
pub(super) enum Reference {
    Tube {
        exact: RiemannProblem,
        interface: f64,
        half_width: f64,
    },
    Sedov {
        solution: SedovTaylor,
        centre: Vec<f64>,
        energy: f64,
        density: f64,
    },
    Noh {
        density: f64,
    },
    Gresho,
    KelvinHelmholtz,
    /// The exact potential energy at the start.
    Evrard {
        potential_energy: f64,
    },
    Polytrope {
        star: lane_emden::Polytrope,
    },
}

impl Reference {
    pub(super) fn of(scene: &GasScene) -> anyhow::Result<Self> {
        let d = scene.dimension;
        Ok(match &scene.initial {
            InitialGas::ShockTube { left, right, interface } => {
                let state = |s: &crate::scene::gas::GasStateConfig| crate::exact::GasState {
                    density: s.density,
                    velocity: s.velocity,
                    pressure: s.pressure,
                };
                let (lo, hi) = (scene.domain.min[0], scene.domain.max[0]);
                let exact = RiemannProblem::solve(state(left), state(right), scene.gas.gamma)
                    .context("the shock tube's exact solution")?;
                let x0 = interface.unwrap_or(0.5 * (lo + hi));
                // PySPH's window for Sod: 0.45 of the half-length 0.5.
                Reference::Tube { exact, interface: x0, half_width: 0.9 * (x0 - lo).min(hi - x0) }
            }
            InitialGas::Sedov { energy, centre, density, .. } => Reference::Sedov {
                solution: SedovTaylor::new(d, scene.gas.gamma).map_err(anyhow::Error::msg)?,
                centre: centre.clone().unwrap_or(vec![0.0; d]),
                energy: *energy,
                density: *density,
            },
            InitialGas::Noh { density, .. } => {
                Reference::Noh { density: noh::post_shock_density(*density, scene.gas.gamma, d) }
            }
            InitialGas::Gresho {} => Reference::Gresho,
            InitialGas::KelvinHelmholtz { .. } => Reference::KelvinHelmholtz,
            InitialGas::Evrard { mass, radius, energy } => {
                let constant = scene.gravity.as_ref().map_or(1.0, |g| g.constant());
                let sphere = evrard1988::Sphere { mass: *mass, radius: *radius, energy: *energy, constant };
                Reference::Evrard { potential_energy: sphere.potential_energy() }
            }
            InitialGas::Polytrope { mass, radius, .. } => {
                let constant = scene.gravity.as_ref().map_or(1.0, |g| g.constant());
                Reference::Polytrope { star: lane_emden::Polytrope { mass: *mass, radius: *radius, constant } }
            }
        })
    }
}

/// The conserved totals a run is measured against: the scene's initial
/// state's, before any restart.
pub(super) struct Conserved<const D: usize> {
    pub(super) energy: f64,
    pub(super) momentum: Vector<D>,
}

/// Prints and writes the summary of the finished run, with its gas `sim`
/// gathered, and closes the run directory.
pub(super) fn finish<K: Kernel, const D: usize>(
    mut output: Output<D>,
    sim: &GasSimulation<K, D>,
    run: &Finished,
) -> anyhow::Result<()> {
    let &Finished { steps, start_time, wall_s, setup_s, ranks, .. } = run;
    let (label, dir) = (output.label, output.folder.path().to_path_buf());
    let conserved = &output.conserved;
    let moving = sim.particles.fixed.iter().filter(|&&f| !f).count();
    let updates = sim.updates;
    let us = wall_s * 1e6 / updates.max(1) as f64;
    let (kinetic, thermal) = sim.energies();
    let potential = sim.potential_energy();
    // Relative to |E|: a bound system's total is negative.
    let energy_change = (sim.total_energy() - conserved.energy) / conserved.energy.abs();
    let momentum_change = (sim.momentum() - conserved.momentum).norm();
    let on_ranks = if ranks > 1 { format!(" on {ranks} ranks") } else { String::new() };
    let mut summary = format!(
        "finished {label}: t = {:.6} in {steps} steps ({} substeps, {updates} particle updates), {wall_s:.1} s wall time{on_ranks} ({setup_s:.1} s set-up), {us:.3} µs per particle update\n\
         time: {}\n\
         energy: kinetic {kinetic:.6e}, thermal {thermal:.6e}{}, total changed by {energy_change:+.2e} (relative); momentum changed by {momentum_change:.2e}; frames in {}\n",
        sim.time,
        sim.substeps,
        percentages(&sim.timings.parts(sim.settings().gravity.is_some())),
        if sim.settings().gravity.is_some() { format!(", potential {potential:.6e}") } else { String::new() },
        dir.join("frames").display(),
    );
    let counts = (moving, sim.particles.len() - moving);
    let shared = SharedFigures::new(label, "gas", D, counts, ranks, steps, sim.time - start_time, (wall_s, setup_s));
    let mut figures = serde_json::to_value(shared)?;
    figures["total_energy_change"] = serde_json::json!(energy_change);
    figures["momentum_change"] = serde_json::json!(momentum_change);
    figures["substeps"] = serde_json::json!(sim.substeps);
    figures["particle_updates"] = serde_json::json!(updates);
    // Wall seconds per part of the steps (this rank's), as the summary's split.
    figures["time_s"] = seconds_by_part(&sim.timings.parts(sim.settings().gravity.is_some()));
    check(sim, &mut output, &mut summary, &mut figures)?;
    print!("{summary}");
    output.folder.write("summary.txt", &summary)?;
    output.folder.write("summary.json", format!("{figures}\n"))?;
    output.folder.finish(Status::Finished)?;
    Ok(())
}

/// The scene's check against its exact answer, into the summary and its figures.
fn check<K: Kernel, const D: usize>(
    sim: &GasSimulation<K, D>,
    output: &mut Output<D>,
    summary: &mut String,
    figures: &mut serde_json::Value,
) -> anyhow::Result<()> {
    let t = sim.time;
    let reference = &output.reference;
    let mut set = |key: &str, value: f64| figures[key] = serde_json::json!(value);
    match reference {
        Reference::Tube { exact, interface, half_width } => {
            let [rho, v, p, u] = shock_tube::errors(sim, exact, *interface, *half_width);
            let plateau = shock_tube::plateau_pressure(sim, exact, *interface, 0.02 * half_width / 0.45);
            summary.push_str(&format!(
                "L1 errors against the exact solution over |x − {interface}| ≤ {half_width}: density {rho:.3e}, velocity {v:.3e}, pressure {p:.3e}, internal energy {u:.3e}\n\
                 plateau pressure {plateau:.5} against p* = {:.5} ({:+.2}%); profile.png\n",
                exact.star.pressure,
                100.0 * (plateau / exact.star.pressure - 1.0)
            ));
            for (key, value) in [("l1_density", rho), ("l1_velocity", v), ("l1_pressure", p), ("l1_internal_energy", u)]
            {
                set(key, value);
            }
            set("plateau_pressure", plateau);
            let path = output.folder.record(&["profile.png"])?;
            profile(sim, reference, &path, output.scene.name_or("sph run"))?;
        }
        Reference::Sedov { solution, centre, energy, density } => {
            let c = Vector::<D>::from_fn(|k| centre[k]);
            let dx = output.scene.particles.spacing;
            let exact = solution.shock_radius(*energy, *density, t);
            let reach = 1.5 * exact.max(dx);
            let (radius, peak) = sedov_taylor::densest_shell(sim, c, 0.5 * dx, reach);
            let jump = (solution.gamma + 1.0) / (solution.gamma - 1.0) * density;
            summary.push_str(&format!(
                "shock radius (the densest shell) {radius:.4} against the Sedov–Taylor R(t) = {exact:.4} ({:+.2}%; ξ₀ = {:.4})\n\
                 the densest shell's density {peak:.4}: {:.3} of the jump {jump:.4}\n",
                100.0 * (radius / exact - 1.0),
                solution.xi0,
                peak / jump
            ));
            set("shock_radius", radius);
            set("exact_shock_radius", exact);
            set("peak_shell_density", peak);
            set("peak_shell_fraction_of_jump", peak / jump);
        }
        Reference::Noh { density } => {
            let (inside, count) = noh::density_between(sim, 0.0, 0.1);
            summary.push_str(&format!(
                "density within r < 0.1: {inside:.3} over {count} particles, against {density} behind the shock ({:+.1}%)\n",
                100.0 * (inside / density - 1.0)
            ));
            set("central_density", inside);
        }
        Reference::Gresho => {
            let error = gresho_chan1990::velocity_error(sim);
            summary.push_str(&format!(
                "L1 error of v_φ within r < {}: {error:.4e} (v_φ peaks at 1)\n",
                gresho_chan1990::ERROR_RADIUS
            ));
            set("l1_azimuthal_velocity", error);
        }
        Reference::KelvinHelmholtz => {
            let rows: Vec<String> = kelvin_helmholtz::REFERENCE
                .iter()
                .filter_map(|&(tr, mr)| {
                    let &(tm, m) = output.mode.iter().min_by(|a, b| (a.0 - tr).abs().total_cmp(&(b.0 - tr).abs()))?;
                    ((tm - tr).abs() < 1e-6).then(|| format!("t = {tr}: {m:.4} (reference {mr:.4})"))
                })
                .collect();
            summary.push_str(&format!(
                "mode amplitude (McNally et al. 2012) against their converged reference: {}; mode.csv, mode.png\n",
                if rows.is_empty() { "no frames at the reference times".to_string() } else { rows.join(", ") }
            ));
            if let Some(rate) = kelvin_helmholtz::growth_rate(&output.mode) {
                summary.push_str(&format!(
                    "growth rate of ln M over t ∈ [{}, {}]: {rate:.3} against the reference's {} ({:+.1}%)\n",
                    kelvin_helmholtz::GROWTH_WINDOW.0,
                    kelvin_helmholtz::GROWTH_WINDOW.1,
                    kelvin_helmholtz::REFERENCE_GROWTH_RATE,
                    100.0 * (rate / kelvin_helmholtz::REFERENCE_GROWTH_RATE - 1.0)
                ));
                set("growth_rate", rate);
            }
            if let Some(&(_, m)) = output.mode.last() {
                set("mode_amplitude", m);
            }
            let path = output.folder.record(&["mode.png"])?;
            let chart = LineChart {
                title: format!("{}: the Kelvin–Helmholtz mode", output.scene.name_or("sph run")),
                x_label: "t".into(),
                y_label: "mode amplitude M".into(),
                log_x: false,
                log_y: true,
                series: vec![
                    Series { label: "sph".into(), points: output.mode.clone(), style: SeriesStyle::Line },
                    Series {
                        label: "McNally et al. (2012), converged".into(),
                        points: kelvin_helmholtz::REFERENCE.to_vec(),
                        style: SeriesStyle::Markers,
                    },
                ],
            };
            crate::plot::line_chart(&path, &chart)?;
        }
        Reference::Evrard { potential_energy } => {
            let rows = output.diagnostics_columns(&[
                "t",
                "kinetic_energy",
                "thermal_energy",
                "potential_energy",
                "total_energy",
            ]);
            if let Some(first) = rows.first().filter(|r| r[0] == 0.0) {
                let w0 = first[3];
                summary.push_str(&format!(
                    "potential energy at t = 0: {w0:.5} against −2GM²/(3R) = {potential_energy:.5} ({:+.2}%, the softening's and the lattice's share); energies.png\n",
                    100.0 * (w0 / potential_energy - 1.0)
                ));
                set("initial_potential_energy", w0);
                set("exact_potential_energy", *potential_energy);
            }
            let path = output.folder.record(&["energies.png"])?;
            let (mass, radius) = match output.scene.initial {
                InitialGas::Evrard { mass, radius, .. } => (mass, radius),
                _ => (1.0, 1.0),
            };
            // The reference is for M = R = G = 1: scaled by G M²/R and the dynamical time.
            let unit = -1.5 * potential_energy;
            let time = (radius.powi(3) / (unit * radius / mass)).sqrt();
            energy_chart(&rows, &path, output.scene.name_or("sph run"), unit, time)?;
        }
        Reference::Polytrope { star } => {
            let rows = output.diagnostics_columns(&["t", "central_density"]);
            let first = rows.iter().find(|r| r[0] == 0.0).map(|r| r[1]);
            if let Some(rho0) = first {
                let worst = rows.iter().map(|r| (r[1] / rho0 - 1.0).abs()).fold(0.0, f64::max);
                let t_dyn = star.dynamical_time();
                summary.push_str(&format!(
                    "central density: {rho0:.5} at t = 0 (exact ρ_c = {:.5}), {:.5} now; the largest change over the frames {:.2}% in {:.2} dynamical times; central_density.png\n",
                    star.central_density(),
                    lane_emden::central_density(sim),
                    100.0 * worst,
                    (t - rows[0][0]) / t_dyn,
                ));
                set("initial_central_density", rho0);
                set("central_density", lane_emden::central_density(sim));
                set("central_density_change_max", worst);
            }
            let path = output.folder.record(&["central_density.png"])?;
            let chart = LineChart {
                title: format!("{}: central density", output.scene.name_or("sph run")),
                x_label: "t / t_dyn".into(),
                y_label: "ρ(centre) / ρ(centre, t = 0)".into(),
                log_x: false,
                log_y: false,
                series: vec![Series {
                    label: "sph".into(),
                    points: rows.iter().map(|r| (r[0] / star.dynamical_time(), r[1] / first.unwrap_or(1.0))).collect(),
                    style: SeriesStyle::Line,
                }],
            };
            crate::plot::line_chart(&path, &chart)?;
        }
    }
    Ok(())
}

/// The kinetic, thermal, potential and total energies against time, with
/// the 1D reference's three (energies in `unit`, times in `time`).
fn energy_chart(rows: &[Vec<f64>], path: &Path, name: &str, unit: f64, time: f64) -> anyhow::Result<()> {
    let mut series: Vec<Series> = ["kinetic", "thermal", "potential", "total"]
        .iter()
        .enumerate()
        .map(|(k, label)| Series {
            label: (*label).into(),
            points: rows.iter().map(|r| (r[0], r[k + 1])).collect(),
            style: SeriesStyle::Line,
        })
        .collect();
    let reference = &evrard1988::REFERENCE_ENERGIES;
    for (k, label) in ["kinetic", "thermal", "potential"].iter().enumerate() {
        let value = |e: &(f64, f64, f64, f64)| [e.1, e.2, e.3][k];
        series.push(Series {
            label: format!("{label}, 1D reference (Shadowfax)"),
            points: reference.iter().map(|e| (e.0 * time, value(e) * unit)).collect(),
            style: SeriesStyle::Markers,
        });
    }
    let chart = LineChart {
        title: format!("{name}: energies"),
        x_label: "t".into(),
        y_label: "energy".into(),
        log_x: false,
        log_y: false,
        series,
    };
    Ok(crate::plot::line_chart(path, &chart)?)
}
