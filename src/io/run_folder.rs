//! Run folders that are safe: a folder the program did not make is never
//! emptied, deleted or written into, and a folder it made is written by one
//! process at a time.
//!
//! Every command that writes results claims its folder with [`RunFolder::claim`]:
//!
//! - the folder is marked by a small manifest, [`MANIFEST`] (`sph-manifest.json`):
//!   the program and version, the command, the scene, when it started, the
//!   process id, the status (`running`, `finished`, `interrupted`, `failed`) and
//!   every file the command wrote, by relative path;
//! - an advisory lock on [`LOCK`] (`.sph-lock`) is held while the command runs,
//!   so a second process claiming the same folder is refused at once;
//! - a new folder, or an existing empty one, is taken as it is; a folder holding
//!   an earlier result of the same command is refused unless the caller asks to
//!   [continue](Claim::Continue) it or to [overwrite](Claim::Overwrite) it, and
//!   overwriting deletes only the files the earlier manifest lists (never the
//!   folder, never a file sph did not write); a folder holding anything else is
//!   refused whatever the caller asks, with the way out named.
//!
//! Files are added to the manifest *before* they are written, so after a crash
//! every file sph wrote is listed. Temporaries a killed process left behind
//! (`.NAME.tmp-…`, `.sph.partial-…`) are removed when the folder is claimed
//! again, and only in a folder sph marked.

use super::atomic::{is_temporary, sync_directory, temporary_sibling, write_file};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::fs;
use std::io;
use std::path::{Component, Path, PathBuf};
use thiserror::Error;

/// The manifest's file name.
pub const MANIFEST: &str = "sph-manifest.json";
/// The lock file's name.
pub const LOCK: &str = ".sph-lock";

/// How a command wants its folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Claim {
    /// A new or empty folder.
    New,
    /// A new or empty folder, or one holding an earlier result of the same
    /// command, whose files are replaced (see [`RunFolder::discard_previous`]).
    Overwrite,
    /// A folder holding an earlier result of the same command, continued
    /// (restarts); a new or empty folder is also taken.
    Continue,
}

/// The state of the command that wrote a folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Still running, or killed without a chance to say so.
    Running,
    /// Finished.
    Finished,
    /// Stopped by a signal, with a checkpoint where the command writes one.
    Interrupted,
    /// Stopped by an error.
    Failed,
}

impl Status {
    fn describe(self) -> &'static str {
        match self {
            Status::Running => "running, or killed",
            Status::Finished => "finished",
            Status::Interrupted => "interrupted",
            Status::Failed => "failed",
        }
    }
}

/// The manifest of a folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Always `sph`.
    pub program: String,
    /// The version of sph that wrote it.
    pub version: String,
    /// The command, e.g. `run`, `density`.
    pub command: String,
    /// The scene or input, when the command has one.
    pub scene: Option<String>,
    /// When the command started (UTC, ISO 8601).
    pub started: String,
    /// The process id.
    pub pid: u32,
    /// How the command ended, or `running`.
    pub status: Status,
    /// Every file written, relative to the folder.
    pub files: BTreeSet<String>,
}

/// A folder that cannot be claimed, with what it holds and the way out.
#[derive(Debug, Error)]
pub enum FolderError {
    /// A file, not a folder, is in the way.
    #[error("`{0}` exists and is not a directory; choose another --out")]
    NotADirectory(String),
    /// The folder holds files sph did not write.
    #[error(
        "`{path}` already holds files that sph did not write (such as `{example}`); sph writes only into a new or empty folder, or one it made: choose another --out"
    )]
    Foreign {
        /// The folder.
        path: String,
        /// One of the files.
        example: String,
    },
    /// The folder holds the output of another command.
    #[error("`{path}` holds the output of `sph {command}`{scene}; choose another --out")]
    OtherCommand {
        /// The folder.
        path: String,
        /// The other command.
        command: String,
        /// ` of scene …`, or nothing.
        scene: String,
    },
    /// The folder holds an earlier result of the same command.
    #[error(
        "`{path}` holds an earlier {earlier}; {way_out}write elsewhere with --out DIR, or replace the files sph wrote there with --overwrite"
    )]
    Earlier {
        /// The folder.
        path: String,
        /// The command, scene, start and status of the earlier result.
        earlier: String,
        /// `continue it with …; `, or nothing.
        way_out: String,
    },
    /// A symbolic link where the folder or a file of it goes.
    #[error(
        "`{path}` is a symbolic link{target}; sph does not write or delete through links in its folders: {way_out}"
    )]
    Link {
        /// The link.
        path: String,
        /// ` to …, which does not exist`, or nothing.
        target: String,
        /// What to do.
        way_out: String,
    },
    /// Another process holds the folder's lock.
    #[error("another sph process{pid} is writing into `{path}`; wait for it to finish or choose another --out")]
    Busy {
        /// The folder.
        path: String,
        /// ` (pid N)`, or nothing.
        pid: String,
    },
    /// The manifest cannot be read.
    #[error("`{path}`: its {MANIFEST} is damaged ({message}); sph will not write into it: choose another --out")]
    BadManifest {
        /// The folder.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// An I/O error.
    #[error("`{path}`: {error}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        error: io::Error,
    },
}

/// A claimed folder: the manifest is written, the lock held until drop.
#[derive(Debug)]
pub struct RunFolder {
    path: PathBuf,
    manifest: Manifest,
    /// The files of the earlier result, for [`Claim::Overwrite`].
    previous: BTreeSet<String>,
    /// The files recorded by this process.
    touched: BTreeSet<String>,
    /// Whether this process created the folder itself.
    created: bool,
    /// Whether the command has ended ([`RunFolder::finish`]).
    ended: bool,
    /// The folder as it was found, for a command that ends having written
    /// nothing: the earlier manifest's text, and whether the lock file existed.
    found: (Option<Vec<u8>>, bool),
    _lock: fs::File,
}

/// A path with `.` components and trailing separators removed, `..` resolved
/// where a named component precedes it (lexically: symbolic links are not
/// followed), so that `dir/`, `dir/.` and `dir` name one folder.
pub fn clean_path(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if matches!(out.components().next_back(), Some(Component::Normal(_))) {
                    out.pop();
                } else if !matches!(out.components().next_back(), Some(Component::RootDir)) {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    if out.as_os_str().is_empty() { PathBuf::from(".") } else { out }
}

/// Where `path` leads on this machine: absolute, with every symbolic link of
/// the part that exists resolved, and the rest (folders not made yet) cleaned
/// lexically; so that `run`, `./run/`, `/abs/run` and a link to it compare
/// equal. Falls back to the cleaned path where the current folder is unknown.
pub fn resolved_path(path: &Path) -> PathBuf {
    let absolute = if path.is_absolute() {
        path.to_path_buf()
    } else {
        match std::env::current_dir() {
            Ok(here) => here.join(path),
            Err(_) => return clean_path(path),
        }
    };
    let absolute = clean_path(&absolute);
    // The longest prefix that exists, resolved; the rest appended.
    let mut rest = Vec::new();
    let mut head = absolute.as_path();
    loop {
        if let Ok(real) = fs::canonicalize(head) {
            let mut out = real;
            out.extend(rest.iter().rev());
            return clean_path(&out);
        }
        match (head.parent(), head.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                head = parent;
            }
            _ => return absolute,
        }
    }
}

/// A scene name made safe as one folder name: path separators and other
/// characters outside `A–Z a–z 0–9 . _ -` become `_` (separators between
/// parts `-`), `.` and `..` parts are dropped, leading dots removed; an empty
/// result gives `fallback`.
pub fn safe_folder_name(name: &str, fallback: &str) -> String {
    let parts: Vec<String> = name
        .split(['/', '\\'])
        .filter(|p| !p.is_empty() && *p != "." && *p != "..")
        .map(|p| {
            p.chars().map(|c| if c.is_ascii_alphanumeric() || "._-".contains(c) { c } else { '_' }).collect::<String>()
        })
        .collect();
    let joined = parts.join("-");
    let trimmed = joined.trim_start_matches('.');
    let short: String = trimmed.chars().take(100).collect();
    if short.is_empty() { fallback.to_string() } else { short }
}

/// The current time, UTC, as `YYYY-MM-DDTHH:MM:SSZ`.
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let (days, rest) = ((secs / 86_400) as i64, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z", rest / 3600, rest / 60 % 60, rest % 60)
}

fn io_error(path: &Path) -> impl Fn(io::Error) -> FolderError + '_ {
    move |error| FolderError::Io { path: path.display().to_string(), error }
}

/// The entries of `dir` other than the lock and leftover temporaries.
fn contents(dir: &Path) -> Result<Vec<String>, FolderError> {
    let mut names = Vec::new();
    for entry in fs::read_dir(dir).map_err(io_error(dir))? {
        let name = entry.map_err(io_error(dir))?.file_name().to_string_lossy().to_string();
        if name != LOCK {
            names.push(name);
        }
    }
    names.sort();
    Ok(names)
}

/// Reads the manifest of `dir`, if it has one.
pub fn read_manifest(dir: &Path) -> Result<Option<Manifest>, FolderError> {
    let path = dir.join(MANIFEST);
    let text = match fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
        Err(error) => return Err(FolderError::Io { path: path.display().to_string(), error }),
    };
    let manifest: Manifest = serde_json::from_str(&text)
        .map_err(|e| FolderError::BadManifest { path: dir.display().to_string(), message: e.to_string() })?;
    if manifest.program != "sph" {
        return Err(FolderError::BadManifest {
            path: dir.display().to_string(),
            message: format!("written by `{}`, not sph", manifest.program),
        });
    }
    Ok(Some(manifest))
}

/// Whether `name` is a safe relative path inside a folder (no `..`, not absolute).
fn is_inside(name: &str) -> bool {
    let p = Path::new(name);
    !name.is_empty() && p.components().all(|c| matches!(c, Component::Normal(_)))
}

impl RunFolder {
    /// Claims `path` for `command` (e.g. `run`) on `scene`, as `claim` asks;
    /// `continue_hint` names how to continue an earlier result, for the message
    /// that refuses it (e.g. `sph run --restart DIR/checkpoint.bin`).
    pub fn claim(
        path: &Path,
        command: &str,
        scene: Option<&str>,
        claim: Claim,
        continue_hint: Option<String>,
    ) -> Result<Self, FolderError> {
        let path = clean_path(path);
        let shown = path.display().to_string();
        let existed = match fs::metadata(&path) {
            Ok(m) if m.is_dir() => true,
            Ok(_) => return Err(FolderError::NotADirectory(shown)),
            Err(e) if matches!(e.kind(), io::ErrorKind::NotFound | io::ErrorKind::NotADirectory) => {
                if let Ok(target) = fs::read_link(&path) {
                    return Err(FolderError::Link {
                        path: shown,
                        target: format!(" to `{}`, which does not exist", target.display()),
                        way_out: "make the folder it points to, or choose another --out".into(),
                    });
                }
                // A file on the way: `file/sub`.
                if let Some(file) = path.ancestors().skip(1).find(|a| fs::metadata(a).is_ok_and(|m| !m.is_dir())) {
                    return Err(FolderError::NotADirectory(file.display().to_string()));
                }
                false
            }
            Err(error) => return Err(FolderError::Io { path: shown, error }),
        };
        // Refuse a folder that is not ours before touching it. Temporaries of
        // ours are not counted: another sph may be claiming the folder right
        // now, and the lock below tells.
        if existed
            && read_manifest(&path)?.is_none()
            && let Some(example) = contents(&path)?.into_iter().find(|name| !is_temporary(name))
        {
            return Err(FolderError::Foreign { path: shown, example });
        }
        if !existed {
            fs::create_dir_all(&path).map_err(io_error(&path))?;
        }
        let lock_path = path.join(LOCK);
        if fs::symlink_metadata(&lock_path).is_ok_and(|m| m.file_type().is_symlink()) {
            return Err(FolderError::Link {
                path: lock_path.display().to_string(),
                target: String::new(),
                way_out: "remove it, or choose another --out".into(),
            });
        }
        let found = (fs::read(path.join(MANIFEST)).ok(), lock_path.exists());
        let lock = fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .map_err(io_error(&lock_path))?;
        let mut folder = Self {
            path: path.clone(),
            manifest: Manifest {
                program: "sph".into(),
                version: env!("CARGO_PKG_VERSION").into(),
                command: command.into(),
                scene: scene.map(str::to_string),
                started: utc_now(),
                pid: std::process::id(),
                status: Status::Running,
                files: BTreeSet::new(),
            },
            previous: BTreeSet::new(),
            touched: BTreeSet::new(),
            created: !existed,
            ended: true,
            found,
            _lock: lock,
        };
        match folder._lock.try_lock() {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                let pid = read_manifest(&path).ok().flatten().map(|m| format!(" (pid {})", m.pid)).unwrap_or_default();
                return Err(FolderError::Busy { path: shown, pid });
            }
            Err(fs::TryLockError::Error(error)) => {
                return Err(FolderError::Io { path: lock_path.display().to_string(), error });
            }
        }
        // Under the lock: decide from what the folder holds now.
        let of_scene = |s: &Option<String>| s.as_ref().map(|s| format!(" of `{s}`")).unwrap_or_default();
        match read_manifest(&path)? {
            None => {
                if let Some(example) = contents(&path)?.into_iter().next() {
                    return Err(FolderError::Foreign { path: shown, example });
                }
            }
            Some(old) if old.command != command => {
                return Err(FolderError::OtherCommand {
                    path: shown,
                    command: old.command.clone(),
                    scene: of_scene(&old.scene),
                });
            }
            Some(old) => match claim {
                Claim::New => {
                    return Err(FolderError::Earlier {
                        path: shown,
                        earlier: format!(
                            "`sph {}`{} (started {}, {})",
                            old.command,
                            of_scene(&old.scene),
                            old.started,
                            old.status.describe()
                        ),
                        way_out: continue_hint.map(|h| format!("continue it with `{h}`, ")).unwrap_or_default(),
                    });
                }
                Claim::Overwrite => {
                    folder.manifest.files = old.files.clone();
                    folder.previous = old.files;
                }
                Claim::Continue => {
                    folder.manifest.files = old.files;
                    folder.manifest.started = old.started;
                }
            },
        }
        folder.remove_leftovers()?;
        folder.ended = false;
        folder.save()?;
        Ok(folder)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The manifest as it stands.
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// Whether this process created the folder.
    pub fn created(&self) -> bool {
        self.created
    }

    /// Writes the manifest.
    fn save(&self) -> Result<(), FolderError> {
        let text = serde_json::to_string_pretty(&self.manifest).map_err(|e| FolderError::Io {
            path: self.path.join(MANIFEST).display().to_string(),
            error: io::Error::other(e),
        })?;
        write_file(&self.path.join(MANIFEST), text + "\n").map_err(io_error(&self.path))
    }

    /// Removes temporaries a killed process left in the folder (ours by name).
    fn remove_leftovers(&self) -> Result<(), FolderError> {
        let mut dirs = vec![self.path.clone()];
        while let Some(dir) = dirs.pop() {
            let Ok(entries) = fs::read_dir(&dir) else { continue };
            for entry in entries.flatten() {
                let name = entry.file_name().to_string_lossy().to_string();
                let Ok(kind) = entry.file_type() else { continue };
                let full = entry.path();
                if is_temporary(&name) {
                    if kind.is_dir() {
                        fs::remove_dir_all(&full).map_err(io_error(&full))?;
                    } else {
                        fs::remove_file(&full).map_err(io_error(&full))?;
                    }
                } else if kind.is_dir() && self.owns_directory(&full) {
                    dirs.push(full);
                }
            }
        }
        Ok(())
    }

    /// Whether `dir` (inside the folder) holds files of the manifest.
    fn owns_directory(&self, dir: &Path) -> bool {
        let Ok(relative) = dir.strip_prefix(&self.path) else { return false };
        let prefix = format!("{}/", relative.display());
        self.manifest.files.iter().chain(&self.previous).any(|f| f.starts_with(&prefix))
    }

    /// Adds files (relative paths) to the manifest before they are written;
    /// returns the full path of the first. Subfolders on the way are created.
    pub fn record(&mut self, names: &[&str]) -> Result<PathBuf, FolderError> {
        let mut changed = false;
        for name in names {
            if !is_inside(name) {
                return Err(FolderError::Io {
                    path: name.to_string(),
                    error: io::Error::new(io::ErrorKind::InvalidInput, "not a path inside the run folder"),
                });
            }
            if let Some(link) = self.link_on_the_way(name) {
                return Err(FolderError::Link {
                    path: link.display().to_string(),
                    target: String::new(),
                    way_out: "replace it by a folder (or remove it), or choose another --out".into(),
                });
            }
            if let Some(parent) = Path::new(name).parent().filter(|p| !p.as_os_str().is_empty()) {
                let dir = self.path.join(parent);
                fs::create_dir_all(&dir).map_err(io_error(&dir))?;
            }
            self.touched.insert(name.to_string());
            changed |= self.manifest.files.insert(name.to_string());
        }
        if changed {
            self.save()?;
        }
        Ok(self.path.join(names.first().copied().unwrap_or("")))
    }

    /// The first folder on the way to `name` (inside the folder) that is a
    /// symbolic link, if any.
    fn link_on_the_way(&self, name: &str) -> Option<PathBuf> {
        let mut at = self.path.clone();
        let parent = Path::new(name).parent()?;
        for part in parent.components() {
            at.push(part);
            match fs::symlink_metadata(&at) {
                Ok(m) if m.file_type().is_symlink() => return Some(at),
                Ok(_) => {}
                Err(_) => return None,
            }
        }
        None
    }

    /// Records `name` and writes it atomically.
    pub fn write(&mut self, name: &str, contents: impl AsRef<[u8]>) -> Result<(), FolderError> {
        let path = self.record(&[name])?;
        write_file(&path, contents).map_err(io_error(&path))
    }

    /// Deletes the files the earlier result listed that this command has not
    /// written (or recorded) since: with [`Claim::Overwrite`], what replaces
    /// the earlier result. Only regular files inside the folder are removed,
    /// and the subfolders that become empty; nothing else.
    pub fn discard_previous(&mut self) -> Result<(), FolderError> {
        let previous = std::mem::take(&mut self.previous);
        let mut parents = BTreeSet::new();
        for name in previous.iter().filter(|f| !self.touched.contains(*f)) {
            self.manifest.files.remove(name);
            if name == MANIFEST || name == LOCK || !is_inside(name) {
                continue;
            }
            let full = self.path.join(name);
            if self.link_on_the_way(name).is_some() {
                continue;
            }
            match fs::symlink_metadata(&full) {
                Ok(m) if m.is_file() => fs::remove_file(&full).map_err(io_error(&full))?,
                _ => continue,
            }
            let mut parent = Path::new(name).parent();
            while let Some(p) = parent.filter(|p| !p.as_os_str().is_empty()) {
                parents.insert(p.to_path_buf());
                parent = p.parent();
            }
        }
        // Deepest first; a folder that still holds anything stays, and a link is no folder of ours.
        for dir in parents.iter().rev() {
            let full = self.path.join(dir);
            if fs::symlink_metadata(&full).is_ok_and(|m| m.is_dir()) {
                let _ = fs::remove_dir(full);
            }
        }
        self.save()?;
        sync_directory(&self.path).map_err(io_error(&self.path))
    }

    /// A staging folder inside the run folder, for results that must appear
    /// together ([`Staging::commit`]); removed on drop if not committed.
    pub fn staging(&self) -> Result<Staging, FolderError> {
        let dir = temporary_sibling(&self.path.join("sph"), "partial").map_err(io_error(&self.path))?;
        fs::create_dir(&dir).map_err(io_error(&dir))?;
        Ok(Staging { dir, committed: false })
    }

    /// Ends the command with `status`, written to the manifest.
    pub fn finish(mut self, status: Status) -> Result<(), FolderError> {
        self.manifest.status = status;
        self.ended = true;
        self.save()
    }
}

impl Drop for RunFolder {
    fn drop(&mut self) {
        if self.ended {
            return;
        }
        // A command that wrote nothing leaves the folder as it found it: one
        // it made goes again, one it found gets its earlier manifest back.
        if self.touched.is_empty() {
            let (manifest, lock) = &self.found;
            let _ = match manifest {
                Some(text) => write_file(&self.path.join(MANIFEST), text),
                None => fs::remove_file(self.path.join(MANIFEST)),
            };
            if !lock {
                let _ = fs::remove_file(self.path.join(LOCK));
            }
            if self.created {
                let _ = fs::remove_dir(&self.path);
            }
            return;
        }
        self.manifest.status = Status::Failed;
        let _ = self.save();
    }
}

/// Results written aside, moved into the run folder together.
#[derive(Debug)]
pub struct Staging {
    dir: PathBuf,
    committed: bool,
}

impl Staging {
    /// Where to write.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Moves every file of the staging folder into `folder` (recorded first),
    /// replacing earlier files of the same names, then removes the staging folder.
    pub fn commit(mut self, folder: &mut RunFolder) -> Result<(), FolderError> {
        let mut names: Vec<String> = Vec::new();
        for entry in fs::read_dir(&self.dir).map_err(io_error(&self.dir))? {
            names.push(entry.map_err(io_error(&self.dir))?.file_name().to_string_lossy().to_string());
        }
        names.sort();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        folder.record(&refs)?;
        for name in &names {
            let (from, to) = (self.dir.join(name), folder.path.join(name));
            if let Ok(f) = fs::File::open(&from) {
                f.sync_all().map_err(io_error(&from))?;
            }
            fs::rename(&from, &to).map_err(io_error(&to))?;
        }
        sync_directory(&folder.path).map_err(io_error(&folder.path))?;
        fs::remove_dir(&self.dir).map_err(io_error(&self.dir))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.dir);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn claim(path: &Path, how: Claim) -> Result<RunFolder, FolderError> {
        RunFolder::claim(path, "run", Some("scene"), how, Some("sph run --restart X".into()))
    }

    #[test]
    fn a_new_folder_is_marked_and_locked() {
        let base = tempfile::tempdir().unwrap();
        let dir = base.path().join("a/b");
        let mut folder = claim(&dir, Claim::New).unwrap();
        folder.write("frames/f.txt", "x").unwrap();
        let m = read_manifest(&dir).unwrap().unwrap();
        assert_eq!((m.command.as_str(), m.status), ("run", Status::Running));
        assert!(m.files.contains("frames/f.txt"));
        // A second claim while the first holds the lock is refused.
        let busy = claim(&dir, Claim::Overwrite).unwrap_err().to_string();
        assert!(busy.contains("another sph process") && busy.contains(&std::process::id().to_string()), "{busy}");
        folder.finish(Status::Finished).unwrap();
        assert_eq!(read_manifest(&dir).unwrap().unwrap().status, Status::Finished);
    }

    #[test]
    fn foreign_folders_are_never_touched() {
        let base = tempfile::tempdir().unwrap();
        let dir = base.path().join("mine");
        fs::create_dir(&dir).unwrap();
        fs::write(dir.join("thesis.tex"), "precious").unwrap();
        for how in [Claim::New, Claim::Overwrite, Claim::Continue] {
            let err = claim(&dir, how).unwrap_err().to_string();
            assert!(err.contains("did not write") && err.contains("thesis.tex"), "{err}");
        }
        let names: Vec<_> = fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("thesis.tex")], "nothing was added");
        let file = base.path().join("plain");
        fs::write(&file, "x").unwrap();
        assert!(claim(&file, Claim::New).unwrap_err().to_string().contains("not a directory"));
    }

    #[test]
    fn an_empty_folder_is_taken_and_kept() {
        let base = tempfile::tempdir().unwrap();
        let dir = base.path().join("empty");
        fs::create_dir(&dir).unwrap();
        drop(claim(&dir, Claim::New).unwrap());
        assert!(dir.is_dir(), "a folder sph did not create is not removed");
        // One sph made and left empty is removed again.
        let made = base.path().join("made");
        drop(claim(&made, Claim::New).unwrap());
        assert!(!made.exists());
    }

    #[test]
    fn earlier_results_need_overwrite_which_replaces_only_listed_files() {
        let base = tempfile::tempdir().unwrap();
        let dir = base.path().join("run");
        let mut first = claim(&dir, Claim::New).unwrap();
        first.write("frames/a.vtu", "1").unwrap();
        first.write("old.csv", "1").unwrap();
        first.finish(Status::Finished).unwrap();
        // A user's file added to the folder afterwards.
        fs::write(dir.join("notes.txt"), "mine").unwrap();
        let err = claim(&dir, Claim::New).unwrap_err().to_string();
        assert!(err.contains("earlier `sph run`") && err.contains("--overwrite") && err.contains("--restart"), "{err}");
        let other = RunFolder::claim(&dir, "density", None, Claim::Overwrite, None).unwrap_err().to_string();
        assert!(other.contains("output of `sph run`"), "{other}");
        let mut second = claim(&dir, Claim::Overwrite).unwrap();
        second.write("new.csv", "2").unwrap();
        second.discard_previous().unwrap();
        assert!(!dir.join("old.csv").exists() && !dir.join("frames").exists());
        assert_eq!(fs::read_to_string(dir.join("notes.txt")).unwrap(), "mine");
        second.finish(Status::Finished).unwrap();
        let m = read_manifest(&dir).unwrap().unwrap();
        assert_eq!(m.files.iter().collect::<Vec<_>>(), vec!["new.csv"]);
    }

    #[test]
    fn continuing_keeps_the_files_and_leftovers_are_cleaned() {
        let base = tempfile::tempdir().unwrap();
        let dir = base.path().join("run");
        let mut first = claim(&dir, Claim::New).unwrap();
        first.write("frames/a.vtu", "1").unwrap();
        drop(first); // as if killed: status stays failed
        fs::write(dir.join("frames/.a.vtu.tmp-1-2"), "half").unwrap();
        fs::create_dir(dir.join(".sph.partial-1-2")).unwrap();
        let second = claim(&dir, Claim::Continue).unwrap();
        assert!(second.manifest().files.contains("frames/a.vtu"));
        assert!(dir.join("frames/a.vtu").exists());
        assert!(!dir.join("frames/.a.vtu.tmp-1-2").exists() && !dir.join(".sph.partial-1-2").exists());
    }

    #[test]
    fn staged_results_appear_together() {
        let base = tempfile::tempdir().unwrap();
        let dir = base.path().join("d");
        let mut folder = RunFolder::claim(&dir, "density", None, Claim::New, None).unwrap();
        let staging = folder.staging().unwrap();
        fs::write(staging.path().join("summary.csv"), "s").unwrap();
        drop(staging);
        assert_eq!(contents(&dir).unwrap(), vec![MANIFEST.to_string()], "an abandoned staging folder is removed");
        let staging = folder.staging().unwrap();
        fs::write(staging.path().join("summary.csv"), "s").unwrap();
        staging.commit(&mut folder).unwrap();
        assert_eq!(fs::read_to_string(dir.join("summary.csv")).unwrap(), "s");
        assert!(folder.manifest().files.contains("summary.csv"));
    }

    #[test]
    fn paths_and_names_are_made_safe() {
        assert_eq!(clean_path(Path::new("x/.")), PathBuf::from("x"));
        assert_eq!(clean_path(Path::new("x/")), PathBuf::from("x"));
        assert_eq!(clean_path(Path::new("a/b/../c")), PathBuf::from("a/c"));
        assert_eq!(clean_path(Path::new("../a")), PathBuf::from("../a"));
        assert_eq!(clean_path(Path::new("/..")), PathBuf::from("/"));
        assert_eq!(clean_path(Path::new(".")), PathBuf::from("."));
        assert_eq!(safe_folder_name("../../x", "run"), "x");
        assert_eq!(safe_folder_name("/abs/path", "run"), "abs-path");
        assert_eq!(safe_folder_name("..", "run"), "run");
        assert_eq!(safe_folder_name("dam break \"2d\"", "run"), "dam_break__2d_");
        assert_eq!(safe_folder_name(".hidden", "run"), "hidden");
        assert!(!is_inside("../x") && !is_inside("/x") && is_inside("frames/a.vtu"));
        let t = utc_now();
        assert!(t.len() == 20 && t.ends_with('Z') && t.starts_with("20"), "{t}");
    }
}
