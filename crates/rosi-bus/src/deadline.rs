//! The deadline of a wait for a peer, which a stall of the whole process does not trip.
//!
//! A lock-step run waits on its peers with a timeout, to notice one that hung. If the whole
//! process stops (the virtual machine is paused, the process gets SIGSTOP or Ctrl-Z), every
//! wait's clock runs on while no peer can act, and the first thread to resume would time out
//! on a peer that had no chance to answer. So a wait expires only when `timeout` has passed
//! *and* a further [`GRACE`] of waiting, counted from when that was first seen, brought
//! nothing: a peer that is alive answers within it once the process runs again.

use std::time::{Duration, Instant};

/// How long a wait goes on after its timeout was first seen to have passed.
pub const GRACE: Duration = Duration::from_secs(1);

/// The deadline of a wait: `timeout` since the start or the last progress, then [`GRACE`].
#[derive(Debug, Clone, Copy)]
pub struct Deadline {
    timeout: Duration,
    since: Instant,
    overdue: Option<Instant>,
}

impl Deadline {
    /// A deadline `timeout` from now.
    pub fn new(timeout: Duration) -> Self {
        Self {
            timeout,
            since: Instant::now(),
            overdue: None,
        }
    }

    /// Something arrived: the deadline starts again.
    pub fn progress(&mut self) {
        *self = Self::new(self.timeout);
    }

    /// Whether the wait has run out: `timeout` passed without progress, and so did [`GRACE`]
    /// since the first call that saw it. Call it between waits.
    pub fn expired(&mut self) -> bool {
        if self.since.elapsed() <= self.timeout {
            return false;
        }
        self.overdue.get_or_insert_with(Instant::now).elapsed() > GRACE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_deadline_expires_a_grace_after_its_timeout_was_first_seen() {
        let mut deadline = Deadline::new(Duration::from_millis(20));
        assert!(!deadline.expired());
        // Long past the timeout (as after a stall): not yet, the grace starts now.
        std::thread::sleep(Duration::from_millis(60));
        assert!(!deadline.expired());
        std::thread::sleep(GRACE / 2);
        assert!(!deadline.expired());
        std::thread::sleep(GRACE / 2 + Duration::from_millis(20));
        assert!(deadline.expired());
        // Progress starts it again.
        deadline.progress();
        assert!(!deadline.expired());
    }
}
