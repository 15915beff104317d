//! Skipped GPU tests say so, for every test binary of the workspace (loam-core's and
//! loam-bench's tests through `common`, loam-app's command tests and its sandbox tests by path).
//!
//! `LOAM_SKIP_GPU_TESTS=1` skips every GPU test without looking for an adapter. Without it a
//! GPU test that finds no adapter is skipped as well, never passed in silence: each skip writes
//! `SKIPPED <test name>: <why>` to stderr (past the test harness's capture) and, when
//! `LOAM_SKIP_LOG` names a file, appends the same line to it, so a run can count its skips
//! (`.ci/run` fails when any GPU test skipped).
#![allow(dead_code)]

use std::io::Write;
use std::sync::OnceLock;

/// Why GPU tests are skipped on purpose: `Some` when `LOAM_SKIP_GPU_TESTS=1`.
pub fn skip_requested() -> Option<String> {
    (std::env::var("LOAM_SKIP_GPU_TESTS").as_deref() == Ok("1")).then(|| "LOAM_SKIP_GPU_TESTS=1".to_string())
}

/// Reports the running test (the harness names its thread after it) as skipped because of `why`.
pub fn skipped(why: &str) {
    let thread = std::thread::current();
    let line = format!("SKIPPED {}: {why}\n", thread.name().unwrap_or("<unnamed test>"));
    // Straight to the process's stderr (the harness captures only `eprintln!`), and in one
    // write each, so that lines of tests running at once do not mix.
    let _ = std::io::stderr().write_all(line.as_bytes());
    if let Some(path) = std::env::var_os("LOAM_SKIP_LOG") {
        let appended = std::fs::OpenOptions::new().create(true).append(true).open(&path).and_then(|mut log| log.write_all(line.as_bytes()));
        if let Err(e) = appended {
            panic!("LOAM_SKIP_LOG={}: {e}", path.to_string_lossy());
        }
    }
}

/// Why this process has no GPU for its tests (`LOAM_SKIP_GPU_TESTS=1`, or no adapter opens),
/// or `None` when it has one. The adapter is looked for once per test binary.
pub fn gpu_missing() -> Option<String> {
    if let Some(why) = skip_requested() {
        return Some(why);
    }
    static MISSING: OnceLock<Option<String>> = OnceLock::new();
    MISSING
        .get_or_init(|| match loam_core::create_device_from_env() {
            Ok(_) => None,
            Err(e) => Some(e.to_string()),
        })
        .clone()
}

/// For a test that needs a GPU: `true` when this process has one; otherwise reports the test
/// skipped and returns `false`. `part` names what is skipped when the test goes on without
/// its GPU part (`None`: all of it); a partial skip counts as a skip.
pub fn gpu_or_skip(part: Option<&str>) -> bool {
    match gpu_missing() {
        None => true,
        Some(why) => {
            skipped(&match part {
                Some(part) => format!("{why}: skipped {part}"),
                None => why,
            });
            false
        }
    }
}
