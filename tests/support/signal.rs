//! Signals to child processes of the end-to-end tests, through the system's `kill` (the tests
//! depend on no libc crate). Included with `#[path]` by the test files of several crates.

use std::process::Command;

/// Sends `signal` (a `kill` name: `INT`, `STOP`, `CONT`, ...) to the process `pid`; fails the
/// test when `kill` cannot run or refuses.
pub fn send(pid: u32, signal: &str) {
    let status = Command::new("kill")
        .args([format!("-{signal}"), pid.to_string()])
        .status()
        .expect("run kill");
    assert!(status.success(), "kill -{signal} {pid} failed");
}
