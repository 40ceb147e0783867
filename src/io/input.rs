//! Input files read safely: only regular files, and only up to a size.
//!
//! A FIFO would block the reader until something writes to it, a device such
//! as `/dev/zero` never ends, and a directory cannot be read: each is refused
//! at once with its path, before it is opened. A file larger than the limit of
//! its kind is refused with its size and the limit. Symbolic links are
//! followed, so a link to a regular file reads as that file, and a link to
//! `/dev/zero` is refused as a device.

use std::fs;
use std::io::{self, Read};
use std::path::Path;

/// The largest scene file, motion table or text block read (64 MiB).
pub const TEXT_LIMIT: u64 = 64 << 20;
/// The largest mesh, snapshot or checkpoint read: the machine's memory
/// decides beyond this (a checkpoint of 10⁸ particles is ~10 GB).
pub const DATA_LIMIT: u64 = 64 << 30;

/// Why an input file was refused.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// Not a regular file.
    #[error("{path}: {what} is {kind}, not a regular file; give the path of a file")]
    NotAFile {
        /// The path as given.
        path: String,
        /// What the file was to be (e.g. `the mesh`).
        what: String,
        /// A FIFO, a device, a directory, …
        kind: &'static str,
    },
    /// Larger than the limit.
    #[error("{path}: {what} is {size} bytes, more than the {limit} bytes sph reads for it")]
    TooLarge {
        /// The path as given.
        path: String,
        /// What the file was to be.
        what: String,
        /// Its size.
        size: u64,
        /// The limit.
        limit: u64,
    },
    /// It cannot be read.
    #[error("cannot read {path}: {error}")]
    Io {
        /// The path as given.
        path: String,
        /// The cause.
        error: io::Error,
    },
}

impl InputError {
    /// The underlying I/O error's kind, or `InvalidInput` for a refused file.
    pub fn kind(&self) -> io::ErrorKind {
        match self {
            InputError::Io { error, .. } => error.kind(),
            _ => io::ErrorKind::InvalidInput,
        }
    }

    /// This error as an [`io::Error`], its message kept without the path
    /// (which the callers' messages name).
    pub fn into_io(self) -> io::Error {
        match self {
            InputError::Io { error, .. } => error,
            InputError::NotAFile { ref path, .. } | InputError::TooLarge { ref path, .. } => {
                let message = self.to_string();
                let reason = message.strip_prefix(&format!("{path}: ")).unwrap_or(&message);
                io::Error::new(io::ErrorKind::InvalidInput, reason.to_string())
            }
        }
    }
}

/// What kind of file `t` is, in words, when it is not a regular file.
fn irregular(t: fs::FileType) -> Option<&'static str> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if t.is_char_device() || t.is_block_device() {
            return Some("a device");
        }
        if t.is_socket() {
            return Some("a socket");
        }
    }
    if t.is_dir() {
        Some("a directory")
    } else if t.is_file() {
        None
    } else {
        Some("not a regular file")
    }
}

/// Checks that `path` is a regular file of at most `limit` bytes (without
/// opening it); `what` names it in the messages.
pub fn check(path: &Path, what: &str, limit: u64) -> Result<u64, InputError> {
    let shown = path.display().to_string();
    let meta = fs::metadata(path).map_err(|error| InputError::Io { path: shown.clone(), error })?;
    if let Some(kind) = irregular(meta.file_type()) {
        return Err(InputError::NotAFile { path: shown, what: what.into(), kind });
    }
    if meta.len() > limit {
        return Err(InputError::TooLarge { path: shown, what: what.into(), size: meta.len(), limit });
    }
    Ok(meta.len())
}

/// The bytes of the regular file `path`, at most `limit` of them.
pub fn read_bytes(path: &Path, what: &str, limit: u64) -> Result<Vec<u8>, InputError> {
    let shown = path.display().to_string();
    let size = check(path, what, limit)?;
    let io = |error| InputError::Io { path: shown.clone(), error };
    let file = fs::File::open(path).map_err(io)?;
    // The file opened may not be the one looked at (replaced in between).
    let meta = file.metadata().map_err(io)?;
    if let Some(kind) = irregular(meta.file_type()) {
        return Err(InputError::NotAFile { path: shown, what: what.into(), kind });
    }
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0));
    file.take(limit + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(InputError::TooLarge { path: shown, what: what.into(), size: bytes.len() as u64, limit });
    }
    Ok(bytes)
}

/// The text of the regular file `path` (UTF-8, a leading byte-order mark
/// dropped), at most [`TEXT_LIMIT`] bytes.
pub fn read_text(path: &Path, what: &str) -> Result<String, InputError> {
    read_text_up_to(path, what, TEXT_LIMIT)
}

/// [`read_text`] with another limit.
pub fn read_text_up_to(path: &Path, what: &str, limit: u64) -> Result<String, InputError> {
    let bytes = read_bytes(path, what, limit)?;
    let mut text = String::from_utf8(bytes).map_err(|e| InputError::Io {
        path: path.display().to_string(),
        error: io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{what} is not UTF-8 text (byte {} is not valid)", e.utf8_error().valid_up_to()),
        ),
    })?;
    if text.starts_with('\u{feff}') {
        text.drain(..'\u{feff}'.len_utf8());
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_regular_files_up_to_the_limit_are_read() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a.txt");
        fs::write(&file, "\u{feff}x,y\n").unwrap();
        assert_eq!(read_text(&file, "the table").unwrap(), "x,y\n", "the byte-order mark is dropped");
        let err = read_bytes(&file, "the table", 3).unwrap_err().to_string();
        assert!(err.contains("a.txt") && err.contains("more than the 3 bytes"), "{err}");
        let err = read_text(dir.path(), "the mesh").unwrap_err().to_string();
        assert!(err.contains("a directory"), "{err}");
        #[cfg(unix)]
        {
            let link = dir.path().join("zero");
            std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
            let err = read_text(&link, "the mesh").unwrap_err().to_string();
            assert!(err.contains("zero") && err.contains("a device"), "{err}");
            let fifo = dir.path().join("fifo");
            assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
            let err = read_text(&fifo, "the checkpoint").unwrap_err().to_string();
            assert!(err.contains("FIFO"), "{err}");
        }
        fs::write(&file, [0xff, 0xfe, 0x00]).unwrap();
        assert!(read_text(&file, "the scene").unwrap_err().to_string().contains("not UTF-8"));
    }
}
