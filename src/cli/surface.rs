//! `sph surface`: surface meshes of a 3D run's fluid frames
//! ([`sph::surface`], splashsurf), one file per frame and a `.pvd` series.

use anyhow::{Context, bail};
use sph::engine::progress;
use sph::io::run_folder::{Claim, RunFolder, Status};
use sph::surface::{SurfaceSettings, reconstruct};
use std::path::{Path, PathBuf};

/// The mesh formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Wavefront OBJ (Blender, MeshLab).
    Obj,
    /// Legacy VTK POLYDATA (binary).
    Vtk,
    /// Binary PLY (Blender, Houdini, MeshLab).
    Ply,
}

/// Arguments of `sph surface`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// A run directory of a 3D liquid scene (`sph run --out`), with VTU frames.
    run_dir: PathBuf,
    /// The frames: `all`, `last`, a number, a range `A..B` (both included) or a list `A,B,C`.
    #[arg(long, default_value = "all")]
    frames: String,
    /// The mesh format of `frame_NNNNN.*` (the `.pvd` series lists VTK XML `.vtp` meshes, written too).
    #[arg(long, value_enum, default_value_t = Format::Obj)]
    format: Format,
    /// The output directory (default: RUN_DIR/surface).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace the files of an earlier `sph surface` in the output directory.
    #[arg(long)]
    overwrite: bool,
    /// The kernel's smoothing length in particle radii (dx/2); the support is twice it.
    #[arg(long, default_value_t = 2.0)]
    smoothing_length: f64,
    /// The marching-cubes cell in particle radii.
    #[arg(long, default_value_t = 0.5)]
    cube_size: f64,
    /// The surface's level of the normalised density, in (0, 1).
    #[arg(long, default_value_t = 0.6)]
    threshold: f64,
    /// Iterations of weighted Laplacian smoothing of the mesh (0: none).
    #[arg(long, default_value_t = 25, value_parser = super::whole_in(0, MAX_SMOOTHING_ITERATIONS))]
    smoothing_iterations: u64,
}

/// The most smoothing iterations of a mesh.
const MAX_SMOOTHING_ITERATIONS: u64 = 10_000;

/// A frame of the run: its number, time and VTU file.
struct Frame {
    index: u64,
    time: f64,
    file: PathBuf,
}

/// Runs `sph surface`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let dir = &args.run_dir;
    let scene_file = dir.join("scene.toml");
    let text = sph::io::input::read_text(&scene_file, "the run's scene")
        .with_context(|| format!("{}: not a run directory of `sph run` (no scene.toml)", dir.display()))?;
    if sph::scene::is_gas_scene(&text) {
        bail!("{}: a gas run; surface meshes are of liquids' free surfaces", dir.display());
    }
    let scene = sph::scene::Scene::parse(&text, &scene_file.display().to_string())?;
    if scene.dimension != 3 {
        bail!("{}: a {}D run; surface meshes are of 3D runs", dir.display(), scene.dimension);
    }
    let settings = SurfaceSettings {
        smoothing_length: args.smoothing_length,
        cube_size: args.cube_size,
        iso_threshold: args.threshold,
        smoothing_iterations: args.smoothing_iterations as usize,
    };
    settings.validate()?;
    let all = frames(dir)?;
    let chosen = select(&all, &args.frames)?;
    let out = args.out.clone().unwrap_or_else(|| dir.join("surface"));
    let claim = if args.overwrite { Claim::Overwrite } else { Claim::New };
    let label = scene.name_or("sph run").to_string();
    let mut folder = RunFolder::claim(&out, "surface", Some(&label), claim, None)
        .with_context(|| format!("surface directory {}", out.display()))?;
    if claim == Claim::Overwrite {
        folder.discard_previous()?;
    }
    let extension = match args.format {
        Format::Obj => "obj",
        Format::Vtk => "vtk",
        Format::Ply => "ply",
    };
    let bar = progress::bar(chosen.len() as u64, "frames");
    let mut series = Vec::new();
    let mut table = String::from("frame,t,vertices,triangles,volume,closed\n");
    for frame in chosen {
        if super::signals::stop_requested() {
            bar.finish_and_clear();
            folder.finish(Status::Interrupted)?;
            bail!("interrupted: the surfaces of {} frames are in {}", series.len(), out.display());
        }
        let fluid = fluid_positions(&frame.file)?;
        let mesh = reconstruct(&fluid, scene.particles.spacing, &settings)
            .with_context(|| format!("frame {}", frame.file.display()))?;
        let stem = format!("frame_{:05}", frame.index);
        mesh.finite().with_context(|| format!("the surface of {}", frame.file.display()))?;
        let bytes = match args.format {
            Format::Obj => mesh.to_obj().into_bytes(),
            Format::Vtk => mesh.to_vtk(),
            Format::Ply => mesh.to_ply(),
        };
        folder.write(&format!("{stem}.{extension}"), bytes)?;
        folder.write(&format!("{stem}.vtp"), mesh.to_vtp()?)?;
        series.push((frame.time, format!("{stem}.vtp")));
        folder.write("surface.pvd", sph::io::vtk::collection(&series))?;
        table.push_str(&format!(
            "{},{},{},{},{},{}\n",
            frame.index,
            sph::io::format_f64(frame.time),
            mesh.vertices.len(),
            mesh.triangles.len(),
            sph::io::format_f64(mesh.volume()),
            mesh.is_closed()
        ));
        folder.write("surface.csv", &table)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    folder.finish(Status::Finished)?;
    println!(
        "sph surface {label}: {} frames into {} ({extension} and a .vtp series, surface.pvd; volumes in surface.csv)",
        series.len(),
        out.display()
    );
    Ok(())
}

/// The VTU frames of a run directory, by number, with their times from `frames.pvd`.
fn frames(dir: &Path) -> anyhow::Result<Vec<Frame>> {
    let pvd = dir.join("frames.pvd");
    let text = sph::io::input::read_text(&pvd, "the frame series").with_context(|| {
        format!(
            "{}: no VTU frames (sph surface reads them, with their wall flag; run with output.vtk = true)",
            dir.display()
        )
    })?;
    let mut frames = Vec::new();
    for line in text.lines().filter(|l| l.contains("<DataSet")) {
        let attribute = |key: &str| line.split(&format!("{key}=\"")).nth(1).and_then(|s| s.split('"').next());
        let (Some(time), Some(file)) = (attribute("timestep"), attribute("file")) else { continue };
        let index = file.trim_end_matches(".vtu").rsplit('_').next().and_then(|k| k.parse::<u64>().ok());
        let (Ok(time), Some(index)) = (time.parse::<f64>(), index) else {
            bail!("{}: a data set `{}` that is not a frame of sph run", pvd.display(), line.trim());
        };
        // Frames are files of the run: `frames/frame_NNNNN.vtu`, nothing outside it.
        let inside = std::path::Path::new(file).components().all(|c| matches!(c, std::path::Component::Normal(_)));
        if !inside {
            bail!(
                "{}: the data set `{file}` lies outside the run directory; sph reads only the run's own frames",
                pvd.display()
            );
        }
        if frames.iter().any(|f: &Frame| f.index == index) {
            bail!("{}: frame {index} is listed twice", pvd.display());
        }
        frames.push(Frame { index, time, file: dir.join(file) });
    }
    if frames.is_empty() {
        bail!("{}: lists no frames", pvd.display());
    }
    Ok(frames)
}

/// The frames `spec` names: `all`, `last`, `K`, `A..B` or `A,B,C`.
fn select<'a>(all: &'a [Frame], spec: &str) -> anyhow::Result<Vec<&'a Frame>> {
    let (first, last) = (all[0].index, all[all.len() - 1].index);
    let range = format!("the run has frames {first} to {last}");
    let number = |s: &str| -> anyhow::Result<u64> {
        s.trim().parse().map_err(|_| anyhow::anyhow!("--frames `{spec}`: `{s}` is not a frame number; {range}"))
    };
    let wanted: Vec<u64> = match spec.trim() {
        "all" => return Ok(all.iter().collect()),
        "last" => vec![last],
        s if s.contains("..") => {
            let (a, b) = s.split_once("..").unwrap_or((s, s));
            let (a, b) = (number(a)?, number(b)?);
            if a > b {
                bail!("--frames `{spec}`: the range ends before it starts");
            }
            (a..=b).collect()
        }
        s => s.split(',').map(number).collect::<anyhow::Result<_>>()?,
    };
    if let Some((_, twice)) = wanted.iter().enumerate().find(|(k, f)| wanted[..*k].contains(f)) {
        bail!("--frames `{spec}`: frame {twice} is named twice; name each frame once");
    }
    wanted
        .iter()
        .map(|k| {
            all.iter()
                .find(|f| f.index == *k)
                .ok_or_else(|| anyhow::anyhow!("--frames `{spec}`: no frame {k}; {range}"))
        })
        .collect()
}

/// The fluid particles' positions of a VTU frame (its `wall` flag 0).
fn fluid_positions(file: &Path) -> anyhow::Result<Vec<[f64; 3]>> {
    let (n, arrays) = sph::io::vtk::read_arrays(file).with_context(|| format!("cannot read {}", file.display()))?;
    let array = |name: &str| {
        arrays
            .iter()
            .find(|a| a.0 == name)
            .map(|a| &a.1)
            .with_context(|| format!("{}: no `{name}` array", file.display()))
    };
    let (points, walls) = (array("Points")?, array("wall")?);
    if points.len() != 24 * n || walls.len() != 8 * n {
        bail!("{}: the arrays do not hold {n} points", file.display());
    }
    let f64_at = |b: &[u8], k: usize| f64::from_le_bytes(std::array::from_fn(|i| b[8 * k + i]));
    let wall = |i: usize| walls[8 * i..8 * i + 8].iter().any(|&b| b != 0);
    Ok((0..n).filter(|&i| !wall(i)).map(|i| std::array::from_fn(|c| f64_at(points, 3 * i + c))).collect())
}
