//! Shared by the command tests: the binary, a scratch folder, the one-line error check, and
//! the report of tests skipped for want of a GPU ([`skip`]).
#![allow(dead_code)]

/// What a skipped GPU test reports, shared with every test binary of the workspace.
#[path = "../../../loam-core/tests/common/skip.rs"]
pub mod skip;

use std::path::PathBuf;
use std::process::{Command, Output};

/// The `loam` binary under test.
pub fn loam() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_loam"));
    c.env("XDG_RUNTIME_DIR", "/tmp");
    c
}

/// A fresh scratch folder, unique to this test process, `test` and `name`.
pub fn dir(test: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("loam-{test}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Bad input: exit code 2 and exactly one `error: ...` line mentioning `expect`, no panic.
pub fn one_line_error(out: &Output, expect: &str) {
    assert_eq!(out.status.code(), Some(2), "exit code; stderr: {}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| !l.contains("XDG_RUNTIME_DIR") && !l.contains("wgpu_hal")).collect();
    assert_eq!(lines.len(), 1, "one line: {err}");
    assert!(lines[0].starts_with("error: ") && lines[0].contains(expect), "'{}' should mention '{expect}'", lines[0]);
    assert!(!err.contains("panicked"), "{err}");
}
