use iceoryx2::prelude::ZeroCopySend;
use nalgebra::{Quaternion, Rotation3, UnitQuaternion, Vector3};
use rosi_kinematics::{Pose, Twist};

/// A rigid pose: the position of a frame's origin and its orientation in a parent frame.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("rosi::PoseMsg")]
#[repr(C)]
pub struct PoseMsg {
    /// Position `[x, y, z]`, m.
    pub position: [f64; 3],
    /// Orientation quaternion `[x, y, z, w]` (unit norm).
    pub orientation: [f64; 4],
}

impl Default for PoseMsg {
    fn default() -> Self {
        Self {
            position: [0.0; 3],
            orientation: [0.0, 0.0, 0.0, 1.0],
        }
    }
}

impl From<&Pose> for PoseMsg {
    fn from(pose: &Pose) -> Self {
        let q = UnitQuaternion::from_rotation_matrix(&pose.rotation);
        Self {
            position: pose.translation.into(),
            orientation: [q.i, q.j, q.k, q.w],
        }
    }
}

impl From<&PoseMsg> for Pose {
    /// The pose; the quaternion is normalised first (a zero quaternion gives the identity).
    fn from(msg: &PoseMsg) -> Self {
        let [x, y, z, w] = msg.orientation;
        let q = Quaternion::new(w, x, y, z);
        let rotation = UnitQuaternion::try_new(q, f64::EPSILON)
            .map(|q| q.to_rotation_matrix())
            .unwrap_or_else(Rotation3::identity);
        Pose {
            translation: Vector3::from(msg.position),
            rotation,
        }
    }
}

/// A velocity screw: linear velocity of a frame's origin and angular velocity.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("rosi::TwistMsg")]
#[repr(C)]
pub struct TwistMsg {
    /// Linear velocity `[x, y, z]`, m/s.
    pub linear: [f64; 3],
    /// Angular velocity `[x, y, z]`, rad/s.
    pub angular: [f64; 3],
}

impl From<&Twist> for TwistMsg {
    fn from(twist: &Twist) -> Self {
        Self {
            linear: twist.linear.into(),
            angular: twist.angular.into(),
        }
    }
}

impl From<&TwistMsg> for Twist {
    fn from(msg: &TwistMsg) -> Self {
        Twist::new(Vector3::from(msg.linear), Vector3::from(msg.angular))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_round_trips_through_the_message() {
        let pose = Pose {
            translation: Vector3::new(1.0, -2.0, 0.5),
            rotation: Rotation3::from_euler_angles(0.1, -0.2, 0.3),
        };
        let back = Pose::from(&PoseMsg::from(&pose));
        assert!((back.translation - pose.translation).norm() < 1e-12);
        assert!((back.rotation.matrix() - pose.rotation.matrix()).norm() < 1e-12);
    }

    #[test]
    fn quaternion_order_is_xyzw() {
        let pose = Pose {
            translation: Vector3::zeros(),
            rotation: Rotation3::from_axis_angle(&Vector3::z_axis(), core::f64::consts::FRAC_PI_2),
        };
        let h = core::f64::consts::FRAC_1_SQRT_2;
        let q = PoseMsg::from(&pose).orientation;
        assert!(
            q.iter()
                .zip([0.0, 0.0, h, h])
                .all(|(a, b)| (a - b).abs() < 1e-12)
        );
    }

    #[test]
    fn a_zero_quaternion_reads_as_identity() {
        let msg = PoseMsg {
            orientation: [0.0; 4],
            ..PoseMsg::default()
        };
        assert_eq!(Pose::from(&msg).rotation, Rotation3::identity());
    }
}
