//! Writing a file so that readers see either the old file or the complete new one.
//!
//! The content goes to a uniquely named temporary sibling (`.NAME.XXXXXX.tmp` in the target's
//! directory, so the final rename never crosses a file system) and is renamed over the target
//! only after every byte was written and flushed. Any error before the rename deletes the
//! temporary file and leaves an existing target untouched.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use thiserror::Error;

/// Size of the write buffer: large enough that the per-call overhead of `write(2)` vanishes
/// next to the encoding work, small enough to stay in cache.
pub(crate) const BUFFER_BYTES: usize = 1 << 20;

/// Which step of an atomic write failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AtomicStep {
    /// Creating the temporary sibling (missing directory, no permission, …).
    CreateTemporary,
    /// Writing or flushing the content.
    Write,
    /// Forcing the content to stable storage.
    Sync,
    /// Renaming the temporary file over the target.
    Rename,
}

impl std::fmt::Display for AtomicStep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            AtomicStep::CreateTemporary => "cannot create a file in its folder",
            AtomicStep::Write => "writing failed",
            AtomicStep::Sync => "flushing to disk failed",
            AtomicStep::Rename => "cannot put the finished file in place",
        })
    }
}

/// The operating system's words for `error`, without the temporary file's path that some
/// errors carry (the user never named that file).
fn os_message(error: &io::Error) -> String {
    match error.raw_os_error() {
        Some(code) => io::Error::from_raw_os_error(code).to_string(),
        None => error.to_string(),
    }
}

/// An atomic write that did not happen. The target is as it was before the call.
#[derive(Debug, Error)]
#[error("{}: {step}: {}", path.display(), os_message(source))]
pub struct AtomicWriteError {
    /// The target path.
    pub path: PathBuf,
    /// The step that failed.
    pub step: AtomicStep,
    /// The underlying error.
    #[source]
    pub source: io::Error,
}

/// Writes `path` atomically: `write` fills a buffered writer on a temporary sibling, which is
/// then flushed, optionally synced to disk (`durable`), and renamed over `path`.
///
/// When `write` returns an error (or any later step fails) the temporary file is removed and an
/// existing file at `path` is left untouched. The new file gets the permissions an ordinary
/// `File::create` would give it (mode 0o666 less the umask on Unix), not the owner-only mode of
/// a temporary file.
pub fn write_atomically<T>(
    path: &Path,
    durable: bool,
    write: impl FnOnce(&mut BufWriter<&File>) -> io::Result<T>,
) -> Result<T, AtomicWriteError> {
    let fail = |step: AtomicStep| {
        move |source: io::Error| AtomicWriteError {
            path: path.to_owned(),
            step,
            source,
        }
    };
    let directory = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    let file_name = path.file_name().ok_or_else(|| {
        fail(AtomicStep::CreateTemporary)(io::Error::new(
            io::ErrorKind::InvalidInput,
            "the path names no file",
        ))
    })?;
    let mut prefix = std::ffi::OsString::from(".");
    prefix.push(file_name);
    prefix.push(".");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        // open(2) applies the umask to this mode, as it does for File::create.
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let temporary = builder
        .tempfile_in(directory)
        .map_err(fail(AtomicStep::CreateTemporary))?;

    let value = {
        let mut writer = BufWriter::with_capacity(BUFFER_BYTES, temporary.as_file());
        let value = write(&mut writer).map_err(fail(AtomicStep::Write))?;
        writer.flush().map_err(fail(AtomicStep::Write))?;
        value
    };
    if durable {
        temporary
            .as_file()
            .sync_all()
            .map_err(fail(AtomicStep::Sync))?;
    }
    temporary
        .persist(path)
        .map_err(|e| fail(AtomicStep::Rename)(e.error))?;
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn siblings(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_successful_write_replaces_the_target_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.bin");
        std::fs::write(&target, b"old").unwrap();
        write_atomically(&target, true, |w| w.write_all(b"new content")).unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new content");
        assert_eq!(siblings(dir.path()), ["out.bin"]);
    }

    #[test]
    fn a_failure_midway_leaves_the_old_target_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.bin");
        std::fs::write(&target, b"old").unwrap();
        let err = write_atomically(&target, false, |w| {
            // More than the buffer, so part of it has reached the temporary file.
            w.write_all(&vec![7u8; 3 * BUFFER_BYTES])?;
            Err::<(), _>(io::Error::other("injected failure"))
        })
        .unwrap_err();
        assert_eq!(err.step, AtomicStep::Write);
        assert_eq!(err.path, target);
        assert!(err.to_string().contains("out.bin"), "{err}");
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        assert_eq!(siblings(dir.path()), ["out.bin"]);
    }

    #[test]
    fn a_missing_directory_is_reported_and_creates_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("gone").join("out.bin");
        let err = write_atomically(&target, false, |w| w.write_all(b"x")).unwrap_err();
        assert_eq!(err.step, AtomicStep::CreateTemporary);
        assert!(!target.exists());
        assert!(siblings(dir.path()).is_empty());
    }

    #[cfg(unix)]
    #[test]
    fn the_new_file_is_not_owner_only() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.bin");
        write_atomically(&target, false, |w| w.write_all(b"x")).unwrap();
        let mode = std::fs::metadata(&target).unwrap().permissions().mode();
        // Whatever the umask, the owner can read and write; tempfile alone would give 0o600.
        assert_eq!(mode & 0o600, 0o600);
        let reference = dir.path().join("reference.bin");
        std::fs::write(&reference, b"x").unwrap();
        let reference_mode = std::fs::metadata(&reference).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, reference_mode & 0o777);
    }
}
