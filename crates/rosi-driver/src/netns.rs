//! Network namespaces for tests and benches that speak DDS.
//!
//! DDS discovers peers by multicast on every interface, so nothing of this crate speaks DDS on
//! the machine's network: a test or bench creates a namespace with only a loopback interface
//! (up, multicast on, a route for 224.0.0.0/4), runs its DDS processes inside it with
//! `ip netns exec`, and the [`NetNs`] guard deletes the namespace when dropped, also when the
//! test fails. Creating one needs root (or CAP_SYS_ADMIN) and `ip` from iproute2.

use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use thiserror::Error;

/// A namespace could not be set up.
#[derive(Debug, Error)]
#[error("network namespace {name}: `{command}` failed: {reason}")]
pub struct NetNsError {
    /// The namespace.
    pub name: String,
    /// The command that failed.
    pub command: String,
    /// Its error output or the spawn error.
    pub reason: String,
}

/// A network namespace with only a multicast-capable loopback; deleted on drop.
#[derive(Debug)]
pub struct NetNs {
    name: String,
}

fn ip(name: &str, args: &[&str]) -> Result<(), NetNsError> {
    let fail = |reason: String| NetNsError {
        name: name.to_owned(),
        command: format!("ip {}", args.join(" ")),
        reason,
    };
    let out = Command::new("ip")
        .args(args)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| fail(e.to_string()))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(fail(String::from_utf8_lossy(&out.stderr).trim().to_owned()))
    }
}

impl NetNs {
    /// Creates `rosi-<label>-<pid>-<n>` and sets up its loopback for multicast.
    pub fn create(label: &str) -> Result<NetNs, NetNsError> {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let name = format!("rosi-{label}-{}-{n}", std::process::id());
        ip(&name, &["netns", "add", &name])?;
        // From here on the guard exists, so a failure below still deletes the namespace.
        let ns = NetNs { name };
        let name = ns.name.as_str();
        ip(name, &["-n", name, "link", "set", "lo", "up"])?;
        ip(name, &["-n", name, "link", "set", "lo", "multicast", "on"])?;
        ip(
            name,
            &["-n", name, "route", "add", "224.0.0.0/4", "dev", "lo"],
        )?;
        Ok(ns)
    }

    /// The namespace's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// A command that runs `program` inside the namespace (`ip netns exec NAME program`).
    pub fn command(&self, program: impl AsRef<std::ffi::OsStr>) -> Command {
        let mut command = Command::new("ip");
        command.args(["netns", "exec", &self.name]).arg(program);
        command
    }
}

impl Drop for NetNs {
    fn drop(&mut self) {
        if let Err(e) = ip(&self.name, &["netns", "delete", &self.name]) {
            eprintln!("{e}");
        }
    }
}
