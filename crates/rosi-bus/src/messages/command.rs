use super::{Header, impl_message};
use iceoryx2::prelude::ZeroCopySend;
use rosi_kinematics::SkidSteer;

/// Commanded angular speeds of the four flipper arms.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("rosi::FlipperCommand")]
#[repr(C)]
pub struct FlipperCommand {
    /// Stamp and sequence number.
    pub header: Header,
    /// Flipper speeds in module order, rad/s; positive pushes the tip toward the ground.
    pub speed: [f64; 4],
}
impl_message!(FlipperCommand, "flipper_command");

/// Commanded angular speeds of the four wheels (track drives).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("rosi::TractionCommand")]
#[repr(C)]
pub struct TractionCommand {
    /// Stamp and sequence number.
    pub header: Header,
    /// Wheel speeds in module order, rad/s; positive drives the robot forward.
    pub speed: [f64; 4],
}
impl_message!(TractionCommand, "traction_command");

impl TractionCommand {
    /// The wheel speeds that drive the body at `v` (m/s, forward) and `omega` (rad/s, about z)
    /// with the skid-steer model `drive` (`SkidSteer::from_geometry(&RobotGeometry::rosi())`).
    pub fn from_body_velocity(drive: &SkidSteer, v: f64, omega: f64, stamp_ns: u64) -> Self {
        Self {
            header: Header::at(stamp_ns),
            speed: drive.wheel_speeds(v, omega).per_module(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rosi_kinematics::{RobotGeometry, SideSpeeds};

    #[test]
    fn body_velocity_helper_inverts_the_skid_steer_model() {
        let drive = SkidSteer::from_geometry(&RobotGeometry::rosi());
        let cmd = TractionCommand::from_body_velocity(&drive, 0.4, -0.3, 7);
        assert_eq!(cmd.header.stamp_ns, 7);
        // Modules 1, 2 are on the right, 3, 4 on the left.
        assert_eq!(cmd.speed[0], cmd.speed[1]);
        assert_eq!(cmd.speed[2], cmd.speed[3]);
        let sides = SideSpeeds {
            right: cmd.speed[0],
            left: cmd.speed[2],
        };
        let (v, omega) = drive.body_velocity(sides);
        assert!((v - 0.4).abs() < 1e-12 && (omega + 0.3).abs() < 1e-12);
    }
}
