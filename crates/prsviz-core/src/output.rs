//! Writing output files whole or not at all, and writing to whatever else an output path names.
//!
//! - `-` is standard output.
//! - A path that names something other than a regular file (a device such as `/dev/null`, a
//!   named pipe, a terminal) is written straight through, and its errors (such as `/dev/full`'s
//!   "no space left") are reported: it is never replaced by a regular file.
//! - A symbolic link is followed, and its final target is written (atomically, if it is, or will
//!   be, a regular file); the link stays.
//! - Anything else is written through a temporary file in the same folder, renamed into place
//!   only when everything was written: an error, a full disk or an interruption leaves no partial
//!   file and the old file intact.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::interrupt;

/// Whether `path` is the `-` that means standard output.
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// An output path as messages name it: `standard output` for `-`.
pub fn describe(path: &Path) -> String {
    if is_stdout(path) {
        "standard output".into()
    } else {
        path.display().to_string()
    }
}

/// How an output path is written.
enum Target {
    Stdout,
    /// An existing file that is not a regular one: written in place.
    Special(PathBuf),
    /// A regular file (existing or not), replaced atomically.
    Regular(PathBuf),
}

/// What writing `path` means: the final target of any chain of symbolic links, and whether it
/// is a regular file.
fn resolve(path: &Path) -> Result<Target> {
    if is_stdout(path) {
        return Ok(Target::Stdout);
    }
    // `metadata` follows links, including the kernel's own (`/dev/stdout` → a pipe).
    match std::fs::metadata(path) {
        Ok(meta) if meta.is_dir() => anyhow::bail!("{} is a folder, not a file", path.display()),
        Ok(meta) if meta.is_file() => Ok(Target::Regular(
            std::fs::canonicalize(path)
                .with_context(|| format!("cannot resolve {}", path.display()))?,
        )),
        Ok(_) => Ok(Target::Special(path.to_path_buf())),
        // Not there yet: a new file, or a link whose target is still to be made.
        Err(_) => Ok(Target::Regular(dangling_target(path)?)),
    }
}

/// The path a chain of links ends at when its last target does not exist yet.
fn dangling_target(path: &Path) -> Result<PathBuf> {
    let mut current = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&current) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let link = std::fs::read_link(&current)
                    .with_context(|| format!("cannot read the link {}", current.display()))?;
                current = match current.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                };
            }
            _ => return Ok(current),
        }
    }
    anyhow::bail!("{}: too many levels of symbolic links", path.display())
}

/// Writes `path` as the module documentation says: `write` produces the bytes, and the file
/// appears whole or not at all. A signal stops the write at its next buffer (see
/// [`crate::interrupt`]) and leaves nothing.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<()> {
    write_output(path, true, write)
}

/// As [`write_atomically`], but a signal does not stop it: for small files (the frames of a
/// sequence) that are finished before the command stops.
pub fn write_whole(path: &Path, write: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    write_output(path, false, write)
}

fn write_output(
    path: &Path,
    interruptible: bool,
    write: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<()> {
    let shown = path.display();
    match resolve(path)? {
        Target::Stdout => {
            let stdout = std::io::stdout();
            let mut out = Interruptible {
                inner: BufWriter::with_capacity(1 << 16, stdout.lock()),
                interruptible,
            };
            write(&mut out).context("while writing to standard output")?;
            out.inner
                .flush()
                .context("while writing to standard output")?;
            Ok(())
        }
        Target::Special(target) => {
            let file = std::fs::OpenOptions::new()
                .write(true)
                .open(&target)
                .with_context(|| format!("cannot open {shown} for writing"))?;
            let mut out = Interruptible {
                inner: BufWriter::with_capacity(1 << 16, file),
                interruptible,
            };
            write(&mut out).with_context(|| format!("while writing {shown}"))?;
            out.inner
                .flush()
                .with_context(|| format!("while writing {shown}"))?;
            Ok(())
        }
        Target::Regular(target) => replace(&target, interruptible, write)
            .with_context(|| format!("nothing was written to {shown}")),
    }
}

fn replace(
    path: &Path,
    interruptible: bool,
    write: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".prsviz-").suffix(".tmp");
    // A temporary file is private (0600); the result is an ordinary file (0644 less the umask).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let tmp = builder
        .tempfile_in(dir)
        .with_context(|| format!("cannot create a file in {}", dir.display()))?;
    let _registered = interrupt::TemporaryFile::register(tmp.path());
    let mut out = Interruptible {
        inner: BufWriter::with_capacity(1 << 20, tmp),
        interruptible,
    };
    write(&mut out).with_context(|| format!("while writing {}", path.display()))?;
    let tmp = out
        .inner
        .into_inner()
        .map_err(|e| e.into_error())
        .with_context(|| format!("while writing {}", path.display()))?;
    if interruptible {
        interrupt::check(String::new)?;
    }
    tmp.persist(path)
        .map_err(|e| e.error)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// A writer that, when `interruptible`, fails once a signal has asked the command to stop, so a
/// long write ends at the next buffer and its temporary file is removed.
struct Interruptible<W: Write> {
    inner: W,
    interruptible: bool,
}

impl<W: Write> Write for Interruptible<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.interruptible && interrupt::requested() {
            return Err(std::io::Error::other(interrupt::Interrupted::new("")));
        }
        self.inner.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Whether an error chain holds an [`interrupt::Interrupted`], directly or inside an I/O error.
pub fn is_interrupted(error: &anyhow::Error) -> bool {
    error.chain().any(|e| {
        e.is::<interrupt::Interrupted>()
            || e.downcast_ref::<std::io::Error>()
                .and_then(|io| io.get_ref())
                .is_some_and(|inner| inner.is::<interrupt::Interrupted>())
    })
}
