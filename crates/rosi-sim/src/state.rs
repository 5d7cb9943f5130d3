//! The robot's true state after a physics step, as the sensors read it.

use nalgebra::Vector3;
use rosi_kinematics::Pose;

/// True state of the robot at `time_ns`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RobotState {
    /// Simulated time, ns.
    pub time_ns: u64,
    /// Pose of base_link in the world.
    pub base: Pose,
    /// Velocity of base_link's origin in the world frame, m/s.
    pub linvel: Vector3<f64>,
    /// Angular velocity of the chassis in the world frame, rad/s.
    pub angvel: Vector3<f64>,
    /// Flipper angles, rad (project convention).
    pub flipper_angles: [f64; 4],
    /// Flipper speeds relative to the chassis, rad/s.
    pub flipper_speeds: [f64; 4],
    /// Wheel angles (integral of the wheel speeds), rad.
    pub wheel_angles: [f64; 4],
    /// Wheel speeds, rad/s.
    pub wheel_speeds: [f64; 4],
}
