use super::{Header, impl_message};
use iceoryx2::prelude::ZeroCopySend;

/// Position, velocity and effort of one joint on each of the four modules, in module order
/// (1 front-right, 2 rear-right, 3 front-left, 4 rear-left).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("rosi::JointArray")]
#[repr(C)]
pub struct JointArray {
    /// Joint angle, rad (flippers: the `rosi-kinematics` flipper-angle convention).
    pub position: [f64; 4],
    /// Joint speed, rad/s.
    pub velocity: [f64; 4],
    /// Joint torque, N m.
    pub effort: [f64; 4],
}

/// Measured state of the eight joints: four wheels (or track drives) and four flippers.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("rosi::JointState")]
#[repr(C)]
pub struct JointState {
    /// Stamp and sequence number.
    pub header: Header,
    /// The wheels; a positive velocity drives the robot forward.
    pub wheels: JointArray,
    /// The flipper arms; a positive velocity pushes the tip toward the ground.
    pub flippers: JointArray,
}
impl_message!(JointState, "joint_state");

/// Inertial measurement of the body, in the IMU frame (aligned with `base_link`, REP 103).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("rosi::Imu")]
#[repr(C)]
pub struct Imu {
    /// Stamp and sequence number.
    pub header: Header,
    /// Orientation of the IMU frame in the world frame (z up), quaternion `[x, y, z, w]`.
    pub orientation: [f64; 4],
    /// Angular velocity `[x, y, z]`, rad/s.
    pub angular_velocity: [f64; 3],
    /// Specific force `[x, y, z]` (acceleration minus gravity; +9.81 on z at rest), m/s^2.
    pub linear_acceleration: [f64; 3],
}
impl_message!(Imu, "imu");

impl Default for Imu {
    fn default() -> Self {
        Self {
            header: Header::default(),
            orientation: [0.0, 0.0, 0.0, 1.0],
            angular_velocity: [0.0; 3],
            linear_acceleration: [0.0; 3],
        }
    }
}
