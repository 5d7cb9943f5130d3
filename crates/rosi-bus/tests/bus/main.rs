//! Integration tests of rosi-bus: two processes over shared memory (the second one is the
//! `rosi-bus-peer` binary), lock-step determinism and recovery. Every test uses its own prefix,
//! so they run in parallel without seeing each other.

// Test helpers fail loudly; the workspace lints aim at library code.
#![allow(clippy::unwrap_used, clippy::panic)]

mod liveness;
mod lockstep;
mod peer;
mod queue;
#[path = "../../src/bin/rosi-bus-peer/scenario.rs"]
mod scenario;
#[path = "../../../../tests/support/signal.rs"]
mod signal;
mod two_process;
