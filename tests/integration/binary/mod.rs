//! Running the built `prsviz` binary from integration tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs prsviz in a fresh empty working folder of its own, so that a relative output path
/// (`--out x.csv`) can never land in the repository, and returns its output and that folder.
pub fn prsviz_in_scratch(args: &[&str]) -> (Output, tempfile::TempDir) {
    let scratch = tempfile::tempdir().expect("a scratch folder");
    let out = Command::new(env!("CARGO_BIN_EXE_prsviz"))
        .args(args)
        .current_dir(scratch.path())
        .output()
        .expect("run prsviz");
    (out, scratch)
}

/// Runs prsviz (in a scratch folder, [`prsviz_in_scratch`]).
pub fn prsviz(args: &[&str]) -> Output {
    prsviz_in_scratch(args).0
}

/// Runs prsviz, which must succeed; returns its standard output.
pub fn ok(args: &[&str]) -> String {
    let out = prsviz(args);
    assert!(
        out.status.success(),
        "prsviz {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Runs prsviz, which must fail cleanly: no panic, and nothing left in its working folder (a
/// relative output it was refused). Returns its standard error.
pub fn fails(args: &[&str]) -> String {
    let (out, scratch) = prsviz_in_scratch(args);
    assert!(!out.status.success(), "prsviz {args:?} should fail");
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(!err.contains("panicked"), "{err}");
    let left: Vec<_> = std::fs::read_dir(scratch.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "prsviz {args:?} failed but wrote {left:?}");
    err
}

/// A trajectory file whose α = −8t² degrees leaves the workspace (past −51°) at t ≈ 2.52 s.
pub fn unreachable_trajectory(dir: &Path) -> PathBuf {
    let path = dir.join("bad.toml");
    std::fs::write(
        &path,
        "duration = 3\nalpha = \"-deg(8*t^2)\"\nbeta = 0\nz = 0.084846\n",
    )
    .unwrap();
    path
}

/// Whether the tests that need a graphics adapter are skipped: `PRSVIZ_SKIP_GPU_TESTS=1`, for a
/// machine with none at all. Every such test asks this one function, and says when it skips.
/// Without the variable those tests run, and a missing adapter fails them.
pub fn gpu_tests_skipped() -> bool {
    let skip = std::env::var("PRSVIZ_SKIP_GPU_TESTS").is_ok_and(|v| v == "1");
    if skip {
        eprintln!("skipped (PRSVIZ_SKIP_GPU_TESTS=1)");
    }
    skip
}
