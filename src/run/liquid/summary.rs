//! The summary of a liquid run: the figures, the dam break's front against
//! Koshizuka & Oka (1996), the scene's `[analysis]` checks and the channel's
//! profile against plane Poiseuille flow.

use super::Output;
use crate::engine::Finished;
use crate::engine::folder::significant;
use crate::io::run_folder::Status;
use crate::run::figures::{RunFigures, time_split};
use crate::scene::Scene;
use crate::simulation::Simulation;
use crate::studies::dam_break::clinging;
use crate::studies::{channel, hydrostatic, poiseuille, taylor_green};

/// Prints and writes the summary of the finished run, with its state `sim`
/// gathered, and closes the run directory.
pub(super) fn finish<const D: usize>(mut output: Output<D>, sim: &Simulation<D>, run: &Finished) -> anyhow::Result<()> {
    let &Finished { steps, start_time, wall_s: wall_time, setup_s, removed, ranks } = run;
    let (scene, label) = (output.scene, output.label);
    let dir = output.folder.path().to_path_buf();
    let d = sim.diagnostics();
    let incompressible = sim.model.solver.is_incompressible();
    let figures = RunFigures::of(label, sim, steps, sim.time - start_time, (wall_time, setup_s), ranks);
    let on_ranks =
        if ranks > 1 { format!(" on {ranks} ranks (the time split is the first rank's)") } else { String::new() };
    let open = if sim.model.open.is_empty() {
        String::new()
    } else {
        format!("; since t = 0, {} came in through the inlets and {} were removed in all", d.inflow, d.removed)
    };
    let mut summary = format!(
        "finished {label}: t = {:.6} s in {steps} steps, {wall_time:.1} s wall time{on_ranks}, {:.3} µs per fluid particle-step\n\
         time: {}\n\
         kinetic energy {:.6e} J, {} = {:.4}, {} fluid particles ({removed} left the domain{open}), frames in {}\n",
        sim.time,
        figures.shared.us_per_particle_step,
        time_split(&sim.timings, incompressible),
        d.kinetic_energy,
        if incompressible { "max compression max(ρ/ρ₀ − 1, 0)" } else { "max |ρ/ρ₀ − 1|" },
        d.max_density_error,
        d.fluid_particles,
        dir.join("frames").display(),
    );
    if incompressible {
        summary.push_str(&format!(
            "{} solver: {:.2} density-solve and {:.2} divergence-solve iterations per step, {} solves stopped at max_iterations, mean compression {:.2e}\n",
            sim.model.solver,
            figures.mean_pressure_iterations,
            figures.mean_divergence_iterations,
            sim.solve_stats.unconverged,
            d.mean_density_error
        ));
    }
    if let Some(tracker) = &output.front {
        let png = output.folder.record(&["front.png"])?;
        tracker.plot(&png, label)?;
        if tracker.has_experiment() {
            let rows = tracker.comparison(2.5);
            summary.push_str(
                "surge front against Koshizuka & Oka (1996), T = t√(2g/a) ≤ 2.5:\n      T   Z exp   Z sph   deviation\n",
            );
            for (t, ze, zs, dev) in &rows {
                summary.push_str(&format!("  {t:5.3}  {ze:6.3}  {zs:6.3}  {:+8.1}%\n", 100.0 * dev));
            }
            let worst = rows.iter().map(|r| r.3.abs()).fold(0.0, f64::max);
            summary.push_str(&format!("largest deviation {:.1}% (front.csv, front.png)\n", 100.0 * worst));
        } else {
            summary.push_str(&format!(
                "surge front in front.csv, front.png: no experimental data for a column of aspect {:.3} (Koshizuka & Oka measured aspect 2)\n",
                tracker.aspect
            ));
        }
        if let Some((t, layer)) = output.layer {
            summary.push_str(&format!(
                "slowed layer at the floor at T = {t:.2}: {} rows below 90% of the stream's {:.3} m/s, the bottom row at {:.0}% (walls: {})\n",
                layer.rows,
                layer.speed,
                100.0 * layer.bottom_fraction,
                if sim.model.no_slip { "no-slip" } else { "free slip" }
            ));
        }
        let glued = clinging(&sim.domain, &sim.particles.position, &sim.wall, sim.model.support_radius);
        summary.push_str(&format!("fluid particles clinging to a wall away from the fluid: {}\n", glued.len()));
    }
    summary.push_str(&analyses(scene, sim, &output.energies));
    if let Some((text, charts)) = channel_report(scene, sim, &output.diagnostics) {
        summary.push_str(&text);
        let png = output.folder.record(&["channel.png"])?;
        crate::plot::line_charts(&png, &charts, 2)?;
    }
    summary.push_str(&output.notes);
    print!("{summary}");
    output.folder.write("summary.txt", &summary)?;
    output.folder.write("summary.json", format!("{}\n", figures.json()))?;
    output.folder.finish(Status::Finished)?;
    Ok(())
}

/// The channel of `analysis.channel_section`: the final profile across the
/// first inlet's channel against plane Poiseuille flow, and the fluid's mass
/// over the run, as summary lines and two charts.
fn channel_report<const D: usize>(
    scene: &Scene,
    sim: &Simulation<D>,
    diagnostics: &str,
) -> Option<(String, [crate::plot::LineChart; 2])> {
    let (section, inlet) = (scene.analysis.channel_section?, sim.model.open.inlets.first()?);
    let (m, p) = (&sim.model, &sim.particles);
    // Across the plates: the inlet's narrowest transverse extent.
    let axis = inlet.axis;
    let across = (0..D)
        .filter(|&k| k != axis)
        .min_by(|&a, &b| (inlet.max[a] - inlet.min[a]).total_cmp(&(inlet.max[b] - inlet.min[b])))
        .unwrap_or(0);
    let (low, width) = (inlet.min[across], inlet.max[across] - inlet.min[across]);
    let speed = inlet.velocity[axis].abs();
    let rows = (width / m.spacing).round().max(1.0) as usize;
    let samples = (0..p.len())
        .filter(|&i| !sim.wall[i] && (p.position[i][axis] - section).abs() <= m.support_radius)
        .map(|i| ((p.position[i][across] - low) / width, p.velocity[i][axis] * inlet.velocity[axis].signum()));
    let c = channel::compare_with_poiseuille(samples, rows, speed)?;
    let (name, across_name) = (crate::io::AXES[axis], crate::io::AXES[across]);
    let mut out = format!(
        "profile at {name} = {} m against Poiseuille flow 6U s(1 − s), U = {} m/s: fitted mean speed {} m/s ({:+.2}%), rows off the parabola by {:.2}% of 1.5U at most, {:.2}% rms ({} rows)\n",
        significant(section),
        significant(speed),
        significant(c.mean_speed),
        100.0 * (c.mean_speed / speed - 1.0),
        100.0 * c.largest_deviation,
        100.0 * c.rms_deviation,
        c.rows
    );
    let mut lines = diagnostics.lines();
    let column = lines.next().and_then(|h| h.split(',').position(|c| c == "fluid_mass"));
    let series: Vec<(f64, f64)> = lines
        .filter_map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            Some((cells.first()?.parse().ok()?, cells.get(column?)?.parse().ok()?))
        })
        .collect();
    let end = series.last().map_or(0.0, |r| r.0);
    let last_second = series.iter().filter(|r| r.0 >= end - 1.0 - 1e-9).map(|r| r.1);
    if let Some(spread) = channel::spread(last_second) {
        out.push_str(&format!(
            "fluid mass over the last second (t ≥ {}): spread (max − min)/mean = {:.3}%\n",
            significant(end - 1.0),
            100.0 * spread
        ));
    }
    use crate::plot::{LineChart, Series, SeriesStyle};
    let theory = (0..=40).map(|k| k as f64 / 40.0).map(|s| (s, 6.0 * s * (1.0 - s))).collect();
    let profile = LineChart {
        title: format!("profile at {name} = {} m", significant(section)),
        x_label: format!("{across_name} / D"),
        y_label: "u / U".into(),
        log_x: false,
        log_y: false,
        series: vec![
            Series { label: "Poiseuille 6 s (1 − s)".into(), points: theory, style: SeriesStyle::Line },
            Series {
                label: "sph (row means)".into(),
                points: c.row_means.iter().map(|&(s, u)| (s, u / speed)).collect(),
                style: SeriesStyle::Markers,
            },
        ],
    };
    let mass = LineChart {
        title: "fluid between the open boundaries".into(),
        x_label: "t (s)".into(),
        y_label: if D == 2 { "mass (kg/m)".into() } else { "mass (kg)".into() },
        log_x: false,
        log_y: false,
        series: vec![Series { label: "mass".into(), points: series, style: SeriesStyle::Line }],
    };
    Some((out, [profile, mass]))
}

/// The summary lines of the scene's `[analysis]` checks other than the dam break's.
fn analyses<const D: usize>(scene: &Scene, sim: &Simulation<D>, energies: &[(f64, f64)]) -> String {
    let mut out = String::new();
    let a = &scene.analysis;
    let m = &sim.model;
    let p = &sim.particles;
    let fluid = || (0..p.len()).filter(|&i| !sim.wall[i]);
    if a.hydrostatic {
        let positions: Vec<_> = fluid().map(|i| p.position[i]).collect();
        let pressures: Vec<_> = fluid().map(|i| p.pressure[i]).collect();
        let margin = 2.0 * m.support_radius;
        let bins = hydrostatic::pressure_bins(
            &positions,
            &pressures,
            m.eos.pressure(m.rest_density),
            m.gravity,
            m.rest_density,
            m.spacing,
            margin,
            6,
        );
        let ratios: Vec<String> = bins.iter().map(|b| format!("{:.4}", b.ratio)).collect();
        let worst = bins.iter().map(|b| (b.ratio - 1.0).abs()).fold(0.0, f64::max);
        let d = sim.diagnostics();
        let depth = positions.iter().map(|x| x[D - 1]).fold(f64::NEG_INFINITY, f64::max)
            - positions.iter().map(|x| x[D - 1]).fold(f64::INFINITY, f64::min)
            + m.spacing;
        let speed = fluid().map(|i| p.velocity[i].norm()).fold(0.0, f64::max);
        out.push_str(&format!(
            "pressure against ρ₀ g d in depth bins {margin:.3} m from walls and surface: {} (largest deviation {:.2}%)\n\
             at rest: largest speed {speed:.3e} m/s = {:.2e} √(g D), kinetic energy {:.3e} J\n",
            ratios.join(", "),
            100.0 * worst,
            speed / (m.gravity.norm() * depth).sqrt(),
            d.kinetic_energy
        ));
    }
    if a.taylor_green {
        let nu = m.viscosity.kinematic(m.rest_density).unwrap_or(0.0);
        let side = sim.domain.length()[0];
        if let Some((dev, t)) = taylor_green::largest_deviation(energies, nu, side) {
            out.push_str(&format!(
                "kinetic energy against exp(−16π²νt/L²), ν = {} m²/s: largest deviation {:+.2}% (t = {t:.3} s)\n",
                significant(nu),
                100.0 * dev
            ));
        }
    }
    if a.poiseuille {
        let nu = m.viscosity.kinematic(m.rest_density).unwrap_or(0.0);
        let boxes = || scene.fluid.iter().filter(|f| f.has_box());
        let low = boxes().map(|f| f.min[1]).fold(f64::INFINITY, f64::min);
        let high = boxes().map(|f| f.max[1]).fold(f64::NEG_INFINITY, f64::max);
        let samples = fluid().map(|i| (p.position[i][1] - low, p.velocity[i][0]));
        if let Some(fit) = poiseuille::fitted_viscosity(samples, m.gravity[0], high - low) {
            out.push_str(&format!(
                "viscosity fitted to the profile: {} m²/s against ν = {} m²/s ({:+.2}%)\n",
                significant(fit),
                significant(nu),
                100.0 * (fit / nu - 1.0)
            ));
        }
    }
    out
}
