//! Output that appears whole or not at all.
//!
//! A result directory is written as a hidden temporary sibling and renamed into
//! place by [`OutputDir::commit`]; if anything fails first, the temporary
//! directory is removed and an earlier result at the same path is untouched.
//! Single files go through [`write_file`]: a temporary file, then a rename.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// A hidden sibling name for `path`, unique to this process and moment.
fn temporary_sibling(path: &Path, tag: &str) -> io::Result<PathBuf> {
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, format!("`{}` has no file name", path.display())))?;
    let nanos = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
    Ok(path.with_file_name(format!(".{}.{tag}-{}-{nanos}", name.to_string_lossy(), std::process::id())))
}

/// Writes `contents` to `path` atomically: readers see the old file or the new
/// one, never a part.
pub fn write_file(path: &Path, contents: impl AsRef<[u8]>) -> io::Result<()> {
    let temporary = temporary_sibling(path, "tmp")?;
    let result = fs::write(&temporary, contents).and_then(|()| fs::rename(&temporary, path));
    if result.is_err() {
        let _ = fs::remove_file(&temporary);
    }
    result
}

/// A result directory being written; it replaces `target` on [`commit`].
///
/// [`commit`]: Self::commit
#[derive(Debug)]
pub struct OutputDir {
    target: PathBuf,
    temporary: PathBuf,
    committed: bool,
}

impl OutputDir {
    /// Starts a result directory for `target`, creating its parents. Fails (and
    /// creates nothing but the parents) if the place cannot be written.
    pub fn create(target: &Path) -> io::Result<Self> {
        if target.exists() && !target.is_dir() {
            return Err(io::Error::new(
                io::ErrorKind::AlreadyExists,
                format!("`{}` exists and is not a directory", target.display()),
            ));
        }
        if let Some(parent) = target.parent().filter(|p| !p.as_os_str().is_empty()) {
            fs::create_dir_all(parent)?;
        }
        let temporary = temporary_sibling(target, "partial")?;
        fs::create_dir(&temporary)?;
        Ok(Self { target: target.to_path_buf(), temporary, committed: false })
    }

    /// Where to write the files now.
    pub fn path(&self) -> &Path {
        &self.temporary
    }

    /// The path the directory will have once committed.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves the finished directory into place, replacing an earlier one.
    pub fn commit(mut self) -> io::Result<()> {
        let old = if self.target.exists() {
            let old = temporary_sibling(&self.target, "old")?;
            fs::rename(&self.target, &old)?;
            Some(old)
        } else {
            None
        };
        if let Err(e) = fs::rename(&self.temporary, &self.target) {
            if let Some(old) = &old {
                let _ = fs::rename(old, &self.target);
            }
            return Err(e);
        }
        self.committed = true;
        if let Some(old) = old {
            fs::remove_dir_all(old)?;
        }
        Ok(())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.temporary);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directory_appears_only_on_commit_and_replaces_the_old_one() {
        let base = tempfile::tempdir().unwrap();
        let target = base.path().join("deep/result");
        let out = OutputDir::create(&target).unwrap();
        fs::write(out.path().join("a.txt"), "one").unwrap();
        assert!(!target.exists());
        out.commit().unwrap();
        assert_eq!(fs::read_to_string(target.join("a.txt")).unwrap(), "one");

        // A failed second run leaves the first result as it was.
        let out = OutputDir::create(&target).unwrap();
        fs::write(out.path().join("a.txt"), "two").unwrap();
        drop(out);
        assert_eq!(fs::read_to_string(target.join("a.txt")).unwrap(), "one");
        assert_eq!(fs::read_dir(target.parent().unwrap()).unwrap().count(), 1, "no temporary left behind");

        let out = OutputDir::create(&target).unwrap();
        fs::write(out.path().join("b.txt"), "three").unwrap();
        out.commit().unwrap();
        assert!(!target.join("a.txt").exists());
        assert_eq!(fs::read_dir(target.parent().unwrap()).unwrap().count(), 1);
    }

    #[test]
    fn unwritable_places_are_refused() {
        let base = tempfile::tempdir().unwrap();
        let file = base.path().join("plain");
        fs::write(&file, "x").unwrap();
        assert!(OutputDir::create(&file).is_err());
        assert!(OutputDir::create(&file.join("below")).is_err());
    }

    #[test]
    fn files_are_replaced_whole() {
        let base = tempfile::tempdir().unwrap();
        let path = base.path().join("f.txt");
        write_file(&path, "old").unwrap();
        write_file(&path, "new").unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "new");
        assert_eq!(fs::read_dir(base.path()).unwrap().count(), 1);
        assert!(write_file(&base.path().join("missing/f.txt"), "x").is_err());
    }
}
