//! Running the built `prsviz` binary from integration tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn prsviz(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_prsviz"))
        .args(args)
        .output()
        .expect("run prsviz")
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

/// Runs prsviz, which must fail cleanly (no panic); returns its standard error.
pub fn fails(args: &[&str]) -> String {
    let out = prsviz(args);
    assert!(!out.status.success(), "prsviz {args:?} should fail");
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(!err.contains("panicked"), "{err}");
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
