//! The second process of the tests.

use std::io::{BufRead, BufReader, Read};
use std::process::{Child, ChildStdout, Command, Stdio};

/// A running `rosi-bus-peer` process; killed when dropped.
pub struct Peer {
    child: Child,
    stdout: BufReader<ChildStdout>,
}

impl Peer {
    /// Starts the peer with `args` and waits for its `ready` line.
    pub fn start(args: &[&str]) -> Peer {
        let mut child = Command::new(env!("CARGO_BIN_EXE_rosi-bus-peer"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn rosi-bus-peer");
        let stdout = BufReader::new(child.stdout.take().expect("piped stdout"));
        let mut peer = Peer { child, stdout };
        peer.expect_line("ready");
        peer
    }

    /// Waits for the next stdout line and checks it is `line`.
    pub fn expect_line(&mut self, line: &str) {
        let mut got = String::new();
        self.stdout.read_line(&mut got).expect("read peer stdout");
        if got.trim() != line {
            let _ = self.child.kill();
            let mut err = String::new();
            if let Some(stderr) = self.child.stderr.as_mut() {
                let _ = stderr.read_to_string(&mut err);
            }
            panic!("peer printed {got:?} instead of {line:?}; stderr: {err}");
        }
    }

    /// Waits for the peer to exit and returns whether it succeeded, with its stderr.
    pub fn finish(mut self) -> (bool, String) {
        let status = self.child.wait().expect("wait for peer");
        let mut err = String::new();
        if let Some(stderr) = self.child.stderr.as_mut() {
            let _ = stderr.read_to_string(&mut err);
        }
        (status.success(), err)
    }

    /// Sends the peer `signal` (a `kill` name: `STOP`, `CONT`, ...).
    pub fn signal(&self, signal: &str) {
        crate::signal::send(self.child.id(), signal);
    }

    /// Kills the peer with SIGKILL (no clean-up runs) and reaps it.
    pub fn kill_9(mut self) {
        self.child.kill().expect("kill -9 the peer");
        self.child.wait().expect("reap the peer");
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}
