//! The run folder of a run, for every scheme: the job, the claim and
//! restart rules, the frames series, the diagnostics rows and what an
//! interrupted run keeps.

use crate::io::run_folder::{Claim, RunFolder};
use crate::io::vtk;
use crate::scene::is_gas_scene;
use anyhow::{Context, bail};
use std::path::Path;

/// What to run and where.
#[derive(Clone, Copy)]
pub struct Job<'a> {
    /// The scene's text (for the checkpoints and `scene.toml`).
    pub text: &'a str,
    /// The run's name.
    pub label: &'a str,
    /// The run directory.
    pub dir: &'a Path,
    /// The time to reach.
    pub end_time: f64,
    /// How the directory is claimed.
    pub claim: Claim,
    /// The checkpoint continued, if any.
    pub restart: Option<&'a Path>,
}

/// Appends `row` to the CSV text `table` (whose first line is the header)
/// unless a value of it is not finite: then the error names the column.
pub fn append_finite_row(table: &mut String, row: &str) -> anyhow::Result<()> {
    let header = table.lines().next().unwrap_or("");
    let bad =
        row.trim_end().split(',').zip(header.split(',')).find(|(v, _)| v.parse::<f64>().is_ok_and(|x| !x.is_finite()));
    if let Some((value, column)) = bad {
        bail!("the run's {column} is {value}: the state is no longer finite, and sph writes finite values only");
    }
    table.push_str(row);
    Ok(())
}

/// The diagnostics file of a run.
pub const DIAGNOSTICS: &str = "diagnostics.csv";
/// The ParaView series of a run's frames.
pub const SERIES: &str = "frames.pvd";
/// The checkpoint of a run.
pub const CHECKPOINT: &str = "checkpoint.bin";

/// Writes the VTU frame `stem.vtu` of time `t` and the series that lists it.
pub fn write_vtu_frame(
    folder: &mut RunFolder,
    frames: &mut Vec<(f64, String)>,
    stem: &str,
    t: f64,
    bytes: Vec<u8>,
) -> anyhow::Result<()> {
    let file = format!("{stem}.vtu");
    folder.write(&file, bytes)?;
    frames.push((t, file));
    folder.write(SERIES, vtk::collection(frames))?;
    Ok(())
}

/// Writes `frame` as `{stem}.hdf5` into the run folder, atomically.
#[cfg(feature = "hdf5")]
pub fn write_hdf5_frame<const D: usize>(
    folder: &mut RunFolder,
    stem: &str,
    frame: &crate::io::hdf5::Frame<D>,
) -> anyhow::Result<()> {
    let path = folder.record(&[&format!("{stem}.hdf5")])?;
    crate::io::hdf5::write(&path, frame).with_context(|| "cannot write the HDF5 frame")
}

/// What an interrupted run in `dir` wrote up to the checkpoint's time `t0`:
/// its diagnostics rows (appended to `diagnostics`) and its frames.
pub fn keep_written(dir: &Path, t0: f64, diagnostics: &mut String, frames: &mut Vec<(f64, String)>) {
    let keep = |t: f64| t <= t0 * (1.0 + 1e-12);
    if let Ok(old) = std::fs::read_to_string(dir.join(DIAGNOSTICS)) {
        for line in old.lines().skip(1) {
            if line.split(',').next().and_then(|t| t.parse::<f64>().ok()).is_some_and(keep) {
                diagnostics.push_str(line);
                diagnostics.push('\n');
            }
        }
    }
    if let Ok(old) = std::fs::read_to_string(dir.join(SERIES)) {
        for line in old.lines().filter(|l| l.contains("<DataSet")) {
            let attr = |k: &str| line.split(&format!("{k}=\"")).nth(1).and_then(|s| s.split('"').next());
            if let (Some(t), Some(f)) = (attr("timestep").and_then(|t| t.parse::<f64>().ok()), attr("file"))
                && keep(t)
            {
                frames.push((t, f.to_string()));
            }
        }
    }
}

/// Claims the run directory `dir` of a run labelled `label` whose scene is
/// `text` (a directory holding a checkpoint is refused with the restart
/// command as the way on), and empties it of an earlier run's files when
/// overwriting. A run continued in its folder must be that folder's run: the
/// same scene (its `scene.toml`), checked before anything there changes.
pub fn claim_run_folder(dir: &Path, label: &str, claim: Claim, text: &str) -> anyhow::Result<RunFolder> {
    let checkpoint = dir.join(CHECKPOINT);
    if claim == Claim::Continue {
        same_run(dir, label, text)?;
    }
    let hint = format!("sph run --restart {}", checkpoint.display());
    let mut folder = RunFolder::claim(dir, "run", Some(label), claim, checkpoint.exists().then_some(hint))
        .with_context(|| format!("run directory {}", dir.display()))?;
    if claim == Claim::Overwrite {
        folder.discard_previous()?;
    }
    Ok(folder)
}

/// Refuses to continue, in the run folder `dir`, a checkpoint that is not of
/// its run: another scene (`label`, `text`) or another kind (a gas checkpoint
/// copied into a liquid run's folder, or the reverse).
fn same_run(dir: &Path, label: &str, text: &str) -> anyhow::Result<()> {
    let Some(manifest) = crate::io::run_folder::read_manifest(dir)? else { return Ok(()) };
    let refuse = |what: String| {
        anyhow::anyhow!(
            "run directory {}: the checkpoint is of {what}; sph continues a checkpoint only in its own run's folder: give another --out",
            dir.display()
        )
    };
    if manifest.command == "run" && manifest.scene.as_deref().is_some_and(|s| s != label) {
        return Err(refuse(format!(
            "scene `{label}`, the folder holds a run of `{}`",
            manifest.scene.unwrap_or_default()
        )));
    }
    if manifest.files.contains("scene.toml")
        && let Ok(kept) = crate::io::input::read_text(&dir.join("scene.toml"), "the run's scene.toml")
        && kept != text
    {
        let kind = |t: &str| if is_gas_scene(t) { "gas" } else { "liquid" };
        let what = if kind(&kept) != kind(text) {
            format!("a {} scene, the folder holds a {} run", kind(text), kind(&kept))
        } else {
            format!("another scene than the folder's scene.toml (`{label}` with other settings)")
        };
        return Err(refuse(what));
    }
    Ok(())
}

/// A number with four significant digits, in plain or scientific notation.
pub fn significant(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e5).contains(&x.abs()) {
        format!("{x:.3e}")
    } else {
        format!("{}", (x * 1e4).round() / 1e4)
    }
}
