//! The ROS 2 side of ROSI: message definitions, the robot profile, the mapping between the
//! robot's raw joints and the project's conventions, the last-line safety and watchdog, and
//! the bridge node that joins a ROS 2 robot (ros2-client over DDS) to the rosi-bus.
//!
//! # Layers
//!
//! - [`msg`]: ROS 2 message types field for field as their `.msg` files, CDR as on the wire.
//! - [`profile`]: the robot profile (TOML): topics, per-joint sign and offset, limits, DDS
//!   domain, QoS, ROS 2 distribution. [`Profile::rosi`] is the shipped `profiles/rosi.toml`.
//! - [`mapping`]: raw robot joints and ROS sensor messages to bus messages and back.
//! - [`safety`]: the speed and angle limits every outgoing command passes through.
//! - [`watchdog`]: zero speeds while telemetry or controller commands are stale.
//! - [`stamp`]: the bus stamps of the robot's messages, from their headers' stamps.
//! - [`telemetry`]: the robot's messages as the bus messages the bridge publishes.
//! - [`bridge`]: the node that runs all of it between DDS and the bus.
//! - [`robot`]: the robot's side of the same interface, for a simulated robot behind ROS 2.
//!
//! The cores (mapping, stamp, telemetry, safety, watchdog) are pure functions and structs;
//! only [`bridge`] and [`robot`] do I/O. The driver holds no control logic: it forwards, maps,
//! limits and stops.
//!
//! # Conventions
//!
//! On the bus everything is in the project's conventions (`rosi-kinematics` docs): module
//! order 1 front-right, 2 rear-right, 3 front-left, 4 rear-left; flipper angle `theta` below
//! the outward horizontal (0 out, pi/2 down), positive flipper speed pushes the tip toward
//! the ground; positive wheel speed drives forward. On the ROS 2 side everything is raw, as
//! the robot publishes it; the profile's per-joint sign and offset relate the two:
//! `project = sign * raw + offset` for angles, `project = sign * raw` for speeds.

pub mod bridge;
pub mod clock;
pub mod logging;
pub mod mapping;
pub mod msg;
pub mod netns;
pub mod profile;
pub mod robot;
pub mod safety;
pub mod stamp;
pub mod telemetry;
pub mod watchdog;
pub mod wheel_angles;

pub use bridge::{Bridge, BridgeError, BridgeStats};
pub use mapping::MappingError;
pub use profile::{Profile, ProfileError};
