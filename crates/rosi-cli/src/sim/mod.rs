//! `rosi-cli sim`: the simulator node and the controller node over rosi-bus in lock-step, the
//! success evaluation of a run and its report.
//!
//! A run wires two components that talk only through the bus, under a prefix of their own:
//!
//! - the **sim node** ([`nodes`]) owns the rapier world of `rosi-sim` and the lock-step clock;
//!   every control period it publishes `JointState`, `Imu` and `GroundTruth` (and the 2D
//!   laser's `LaserScan` when the controller chooses its table from it), ticks the clock,
//!   applies the `FlipperCommand` and `TractionCommand` the controller answered with, and
//!   advances the physics to the next tick, evaluating the success criteria at every physics
//!   step ([`report`]);
//! - the **controller node** ([`controller`]) runs on its own thread: the obstacle sequence and
//!   PFC or the constrained controller of `rosi-pfc`, and the forward drive or, in the
//!   inspection scenario, the waypoint follower of `rosi-kinematics`; with `--preset auto`
//!   it chooses the sequence table from the laser profile of the obstacle ahead
//!   ([`table_choice`]);
//! - with `--odom`, the **odometry node** of `rosi-odom` ([`odometry`]) on the VLP-16
//!   revolutions the sim node then publishes, as a third lock-step participant.
//!
//! Nothing depends on timing, so the same configuration and seed give the identical report.

pub mod controller;
pub mod mission;
pub mod nodes;
pub mod odometry;
pub mod plots;
pub mod report;
pub mod ros2;
pub mod run;
pub mod sweep;
pub mod table_choice;
pub mod trace;

pub use controller::{ControllerCore, ControllerKind};
pub use mission::Mission;
pub use report::Report;
pub use run::{RunConfig, RunError, RunOutcome, run};
