//! A private runtime folder for Mesa and the windowing libraries when the environment has none.
//!
//! Mesa prints `error: XDG_RUNTIME_DIR is invalid or not set` on every GPU start without one,
//! which reads like a failure of a run that succeeded.

use std::path::{Path, PathBuf};

/// Sets `XDG_RUNTIME_DIR` to a private (0700) folder of this user's under the temporary folder
/// when it is unset, empty or not a folder. Call it before any GPU instance is created and
/// before other threads start (it changes the process environment).
pub fn ensure() {
    if std::env::var_os("XDG_RUNTIME_DIR")
        .filter(|v| !v.is_empty())
        .is_some_and(|v| Path::new(&v).is_dir())
    {
        return;
    }
    if let Some(dir) = private_dir() {
        // SAFETY: called from `main` before the command starts any thread that reads the
        // environment (the signal handler's thread never does).
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", dir) };
    }
}

#[cfg(unix)]
fn private_dir() -> Option<PathBuf> {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
    let uid = std::fs::metadata("/proc/self").ok()?.uid();
    let dir = std::env::temp_dir().join(format!("prsviz-runtime-{uid}"));
    let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
    // Use it only if it is a real folder (not a link) of ours that nobody else can read.
    let meta = std::fs::symlink_metadata(&dir).ok()?;
    let private = meta.is_dir() && meta.uid() == uid && meta.permissions().mode() & 0o777 == 0o700;
    if private {
        return Some(dir);
    }
    // Someone else's or a loose one: a fresh private folder instead (tempfile makes it 0700).
    tempfile::Builder::new()
        .prefix("prsviz-runtime-")
        .tempdir()
        .ok()
        .map(|d| d.keep())
}

#[cfg(not(unix))]
fn private_dir() -> Option<PathBuf> {
    None
}
