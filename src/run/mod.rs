//! `sph run` in the library: a scene (built-in, a file, or a checkpoint's)
//! resolved with its overrides into a run folder, and run by the engine
//! with the records of its family: [`liquid`] (WCSPH and the incompressible
//! solvers) or [`gas`].

pub mod bench;
pub mod body_log;
pub mod decompose;
pub mod figures;
mod frame_fields;
pub mod gas;
pub mod liquid;
pub mod probe_log;
pub mod time_series;

use crate::comm::Communicator;
use crate::engine::folder::{Job, significant};
use crate::engine::link::together;
use crate::io::checkpoint::RunState;
use crate::io::format_f64 as num;
use crate::io::run_folder::{Claim, clean_path, resolved_path, safe_folder_name};
use crate::scene::{GasScene, Scene, SceneError, is_gas_scene, load_text, load_text_with};
use anyhow::bail;
use std::path::{Path, PathBuf};

/// What `sph run` is asked to do.
#[derive(Clone, Debug, Default)]
pub struct Request {
    /// A built-in scene or a scene file; with a restart, only to check it is the checkpoint's.
    pub scene: Option<String>,
    /// The run directory (default: `out/NAME`; with a restart, the checkpoint's directory).
    pub out: Option<PathBuf>,
    /// The simulated time to reach instead of the scene's (or the checkpoint's) end time.
    pub end_time: Option<f64>,
    /// The checkpoint to continue.
    pub restart: Option<PathBuf>,
    /// Whether to replace the files an earlier run wrote into the run directory.
    pub overwrite: bool,
    /// Scene keys overridden by their TOML paths (`KEY=VALUE`).
    pub set: Vec<String>,
}

/// Runs `request` on one rank of `comm` (every rank of the run calls it;
/// the first writes the files and prints). Generic over the communicator
/// so that the solvers are compiled where a program calls it, not in the
/// library itself (the Python package and the unit tests need none of it).
pub fn run_scene<C: Communicator + ?Sized>(request: &Request, comm: &C) -> anyhow::Result<()> {
    let comm = &comm as &dyn Communicator;
    let read = match &request.restart {
        Some(path) => RunState::read(path).map(Some).map_err(anyhow::Error::from),
        None => Ok(None),
    };
    let state = together(comm, read)?;
    let resolved = together(comm, prepare(request, &state))?;
    fn job<'a>(text: &'a str, label: &'a str, plan: &'a Plan, restart: Option<&'a Path>) -> Job<'a> {
        Job { text, label, dir: &plan.out, end_time: plan.end_time, claim: plan.claim, restart }
    }
    let restart = request.restart.as_deref();
    match &resolved {
        Resolved::Gas(scene, text, label, plan) => gas::run(scene, job(text, label, plan, restart), state, comm),
        Resolved::Liquid(scene, text, label, plan) => {
            if comm.rank() == 0 {
                for w in &scene.warnings {
                    eprintln!("warning: {w}");
                }
            }
            liquid::run(scene, job(text, label, plan, restart), state, comm)
        }
    }
}

/// A run resolved from its flags: the scene, its text and label, where it goes.
enum Resolved {
    Gas(Box<GasScene>, String, String, Plan),
    Liquid(Box<Scene>, String, String, Plan),
}

/// The scene, checkpoint and run directory of the flags.
fn prepare(args: &Request, state: &Option<RunState>) -> anyhow::Result<Resolved> {
    let gas = match (state, &args.scene) {
        (Some(s), _) => is_gas_scene(&s.scene),
        (None, Some(name)) => load_text(name).is_ok_and(|(text, _)| is_gas_scene(&text)),
        (None, None) => false,
    };
    if gas {
        let (scene, text, label) = resolve(args, state, GasScene::parse, |s, f| s.name_or(f).to_string())?;
        let plan = plan(args, state, scene.end_time, scene.output.interval, &label)?;
        return Ok(Resolved::Gas(Box::new(scene), text, label, plan));
    }
    let (scene, text, label) = resolve(args, state, Scene::parse, |s, f| s.name_or(f).to_string())?;
    let plan = plan(args, state, scene.end_time, scene.output.interval, &label)?;
    Ok(Resolved::Liquid(Box::new(scene), text, label, plan))
}

/// The scene of a run, its text and its label: the checkpoint's (checked
/// against SCENE if one is given) or SCENE with the `--set` overrides.
fn resolve<S: PartialEq>(
    args: &Request,
    state: &Option<RunState>,
    parse: impl Fn(&str, &str) -> Result<S, SceneError>,
    name_or: impl Fn(&S, &str) -> String,
) -> anyhow::Result<(S, String, String)> {
    match (state, &args.scene) {
        (Some(_), _) if !args.set.is_empty() => {
            bail!("--set changes a scene, and a restart continues the checkpoint's own: leave --set out with --restart")
        }
        (Some(s), given) => {
            let name = args.restart.as_ref().map(|p| p.display().to_string()).unwrap_or_default();
            let scene = parse(&s.scene, &format!("the scene of {name}"))?;
            let label = name_or(&scene, "restart");
            if let Some(given) = given {
                let (text, source) = load_text(given)?;
                if parse(&text, &source).ok().is_none_or(|other| other != scene) {
                    bail!(
                        "{given} is not the scene of the checkpoint {name} (`{label}`); leave SCENE out to continue the checkpoint, or run {given} afresh without --restart"
                    );
                }
            }
            Ok((scene, s.scene.clone(), label))
        }
        (None, Some(name)) => {
            let (text, source) = load_text_with(name, &args.set)?;
            let scene = parse(&text, &source)?;
            let fallback = Path::new(name).file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or(name.clone());
            let label = name_or(&scene, &fallback);
            Ok((scene, text, label))
        }
        (None, None) => bail!("give a scene, or --restart FILE"),
    }
}

/// Where a run goes and how far.
struct Plan {
    end_time: f64,
    out: PathBuf,
    claim: Claim,
}

/// The end time, the run directory and how to claim it, from the flags, the
/// checkpoint and the scene's `end_time` and frame `interval`.
fn plan(args: &Request, state: &Option<RunState>, scene_end: f64, interval: f64, label: &str) -> anyhow::Result<Plan> {
    let end_time = match (args.end_time, state) {
        (Some(t), Some(s)) if t <= s.time => {
            bail!(
                "--end-time {} is not after the checkpoint's time t = {} s; give a later end time",
                num(t),
                significant(s.time)
            )
        }
        (Some(t), _) => t,
        (None, Some(s)) if s.end_time <= s.time * (1.0 + 1e-12) => bail!(
            "the checkpoint is at t = {} s, the end time {} s it was run to: the run is complete; give a later --end-time to continue it",
            significant(s.time),
            significant(s.end_time)
        ),
        (None, Some(s)) => s.end_time,
        (None, None) => scene_end,
    };
    if end_time / interval > crate::scene::MAX_FRAMES {
        bail!(
            "--end-time {} with output.interval = {} s would write more than 10⁶ frames; give an earlier end time",
            num(end_time),
            num(interval)
        );
    }
    let checkpoint_dir = args.restart.as_deref().map(|c| clean_path(c.parent().unwrap_or(Path::new("."))));
    let out = clean_path(&match (&args.out, &checkpoint_dir) {
        (Some(dir), _) => dir.clone(),
        (None, Some(dir)) => dir.clone(),
        (None, None) => PathBuf::from("out").join(safe_folder_name(label, "run")),
    });
    // Continue only the checkpoint's own folder, however it is spelled (folders
    // compare as resolved paths); anything else is a new (or overwritten) one.
    let here = resolved_path(&out);
    let claim = if checkpoint_dir.as_deref().map(resolved_path).as_ref() == Some(&here) {
        Claim::Continue
    } else if args.overwrite {
        if let Some(restart) = &args.restart
            && resolved_path(restart).starts_with(&here)
        {
            bail!(
                "the checkpoint {} lies inside --out {}, which --overwrite would replace; continue it in its own folder (leave --out out) or copy it elsewhere first",
                restart.display(),
                out.display()
            );
        }
        Claim::Overwrite
    } else {
        Claim::New
    };
    Ok(Plan { end_time, out, claim })
}
