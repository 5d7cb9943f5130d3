//! Real peers of the end-to-end tests (python packages from PyPI, network namespaces): found,
//! or skipped with a reason, or a failure under `ROSI_REQUIRE_PEERS=1` (as `.ci/run` sets).
//! Included with `#[path]` by the test files of several crates.

use std::path::PathBuf;
use std::process::{Command, Stdio};

/// The peer python: `$ROSI_PEER_PYTHON`, else `bin/python` of `$ROSI_PEER_VENV` (default
/// `/tmp/rosi-peers-venv`), if it can `import` every module of `imports` (comma-separated);
/// otherwise why not, naming the `installer` script that sets it up.
pub fn peer_python(imports: &str, installer: &str) -> Result<PathBuf, String> {
    let python = match std::env::var_os("ROSI_PEER_PYTHON") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(
            std::env::var_os("ROSI_PEER_VENV").unwrap_or_else(|| "/tmp/rosi-peers-venv".into()),
        )
        .join("bin/python"),
    };
    let ok = Command::new(&python)
        .args(["-c", &format!("import {imports}")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if ok {
        Ok(python)
    } else {
        Err(format!(
            "no python with {imports} at {} (run {installer})",
            python.display()
        ))
    }
}

/// Skips (returns `None`) with a one-line reason, or fails under `ROSI_REQUIRE_PEERS=1`.
pub fn require<T>(peer: Result<T, String>) -> Option<T> {
    match peer {
        Ok(v) => Some(v),
        Err(reason) => {
            let required = std::env::var("ROSI_REQUIRE_PEERS").as_deref() == Ok("1");
            assert!(
                !required,
                "peer required (ROSI_REQUIRE_PEERS=1) but missing: {reason}"
            );
            eprintln!("skipped: {reason}");
            None
        }
    }
}
