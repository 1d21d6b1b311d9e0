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
        Target::Regular(target) => {
            let (tmp, _registered) = stage(&target, interruptible, write)
                .with_context(|| format!("nothing was written to {shown}"))?;
            persist(tmp, &target).with_context(|| format!("nothing was written to {shown}"))
        }
    }
}

/// Writes what will become `path` into a temporary file beside it (registered for removal on
/// a signal while the guard lives).
fn stage(
    path: &Path,
    interruptible: bool,
    write: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<(tempfile::NamedTempFile, interrupt::TemporaryFile)> {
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
    let registered = interrupt::TemporaryFile::register(tmp.path());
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
    Ok((tmp, registered))
}

/// Moves a staged file into place.
fn persist(tmp: tempfile::NamedTempFile, path: &Path) -> Result<()> {
    tmp.persist(path)
        .map_err(|e| e.error)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// What one output of a command writes: its bytes, into the writer given.
pub type Writer<'a> = Box<dyn FnOnce(&mut dyn Write) -> Result<()> + 'a>;

/// The outputs of a command that writes several files, written together whole or not at all:
/// each is written in full first (a regular file to its temporary file beside it; standard
/// output or a device into memory), and only when every one is written are they moved into
/// place, in the order added. An error, a full disk or a signal while any is written leaves
/// none of them, and every old file intact.
#[derive(Default)]
pub struct Outputs<'a> {
    files: Vec<(PathBuf, Writer<'a>)>,
}

impl<'a> Outputs<'a> {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds an output: `write` produces its bytes.
    pub fn add(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> Result<()> + 'a,
    ) -> &mut Self {
        self.files.push((path.to_path_buf(), Box::new(write)));
        self
    }

    /// Writes every output, or none.
    pub fn write(self) -> Result<()> {
        enum Staged {
            File(tempfile::NamedTempFile, interrupt::TemporaryFile, PathBuf),
            Bytes(Vec<u8>, PathBuf),
        }
        let mut staged = Vec::with_capacity(self.files.len());
        for (path, write) in self.files {
            let shown = path.display().to_string();
            match resolve(&path)? {
                Target::Regular(target) => {
                    let (tmp, guard) = stage(&target, true, write)
                        .with_context(|| format!("nothing was written to {shown}"))?;
                    staged.push(Staged::File(tmp, guard, target));
                }
                Target::Stdout | Target::Special(_) => {
                    let mut bytes = Vec::new();
                    write(&mut bytes).with_context(|| format!("while writing {shown}"))?;
                    staged.push(Staged::Bytes(bytes, path));
                }
            }
        }
        interrupt::check(String::new)?;
        for s in staged {
            match s {
                Staged::File(tmp, _guard, target) => persist(tmp, &target)?,
                Staged::Bytes(bytes, path) => {
                    write_whole(&path, |w| Ok(w.write_all(&bytes)?))?;
                }
            }
        }
        Ok(())
    }
}

/// Refuses a command whose outputs alias: an output that is the same file as one of its
/// inputs, or as another of its outputs, compared by the file's identity (links followed, hard
/// links seen through), not by the path's spelling; or two outputs to standard output (`-`),
/// which would interleave. Each pair is `(what, path)`, `what` the option that names it
/// (`--out`, `--log`, `the trajectory`); an input `-` (standard input) aliases nothing.
/// Called before anything is written.
pub fn check_distinct(inputs: &[(&str, &Path)], outputs: &[(&str, &Path)]) -> Result<()> {
    for (k, (what, out)) in outputs.iter().enumerate() {
        if is_stdout(out) {
            if let Some((other_what, _)) = outputs[..k].iter().find(|(_, o)| is_stdout(o)) {
                anyhow::bail!(
                    "{other_what} - and {what} - would both write to standard output: name a \
                     file for one of them; nothing was written"
                );
            }
            continue;
        }
        for (other_what, other) in inputs.iter().chain(&outputs[..k]) {
            if !is_stdout(other) && same_file(out, other) {
                anyhow::bail!(
                    "{what} {} is the same file as {other_what} {}: nothing was written",
                    out.display(),
                    other.display()
                );
            }
        }
    }
    Ok(())
}

/// Whether two paths name one file: by identity where both exist, else by where writing them
/// would land (the final target of any links, in its folder's canonical path).
fn same_file(a: &Path, b: &Path) -> bool {
    match same_file::is_same_file(a, b) {
        Ok(same) => same,
        Err(_) => match (landing(a), landing(b)) {
            (Some(x), Some(y)) => x == y,
            _ => false,
        },
    }
}

/// Where a write to `path` lands: links followed, the folder made canonical.
fn landing(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = std::fs::canonicalize(path) {
        return Some(p);
    }
    let target = dangling_target(path).ok()?;
    let name = target.file_name()?;
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    Some(std::fs::canonicalize(dir).ok()?.join(name))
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
            // The libraries' own stops: an excitation's search, a simulation (and so a
            // crosstalk step or map, whose errors carry it as their source).
            || matches!(
                e.downcast_ref::<crate::measured::excite::ExciteError>(),
                Some(crate::measured::excite::ExciteError::Interrupted)
            )
            || matches!(
                e.downcast_ref::<crate::simulate::SimulationError>(),
                Some(crate::simulate::SimulationError::Interrupted { .. })
            )
            || matches!(
                e.downcast_ref::<crate::crosstalk::CrosstalkError>(),
                Some(crate::crosstalk::CrosstalkError::Interrupted)
            )
    })
}
