//! `geometry_msgs`: points, vectors, rotations, poses and twists (REP 103 frames, SI units).

use super::{MsgDefinition, RosMessage, fixed};
use serde::{Deserialize, Serialize};

/// `geometry_msgs/msg/Vector3`: a free vector (a velocity, an acceleration, ...).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    /// x component, in the unit of the field that holds it.
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}

/// `geometry_msgs/msg/Point`: a position, m.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// z, m.
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`: a rotation, `(x, y, z, w)`; the default is the identity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// Vector part, x.
    pub x: f64,
    /// Vector part, y.
    pub y: f64,
    /// Vector part, z.
    pub z: f64,
    /// Scalar part.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/msg/Pose`: position and orientation of a frame in its parent.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Position of the origin, m.
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/PoseWithCovariance`: a pose and its uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Row-major 6x6 covariance of (x, y, z, rotation about x, y, z), m^2, m rad, rad^2.
    #[serde(with = "fixed")]
    pub covariance: [f64; 36],
}

/// `geometry_msgs/msg/Twist`: linear and angular velocity.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub linear: Vector3,
    /// Angular velocity, rad/s.
    pub angular: Vector3,
}

/// `geometry_msgs/msg/TwistWithCovariance`: a twist and its uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The twist.
    pub twist: Twist,
    /// Row-major 6x6 covariance of (vx, vy, vz, wx, wy, wz), SI units squared.
    #[serde(with = "fixed")]
    pub covariance: [f64; 36],
}

impl Default for PoseWithCovariance {
    fn default() -> Self {
        Self {
            pose: Pose::default(),
            covariance: [0.0; 36],
        }
    }
}

impl Default for TwistWithCovariance {
    fn default() -> Self {
        Self {
            twist: Twist::default(),
            covariance: [0.0; 36],
        }
    }
}

impl RosMessage for Vector3 {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "geometry_msgs",
        name: "Vector3",
        text: "float64 x\nfloat64 y\nfloat64 z\n",
        dependencies: &[],
    };
}

impl RosMessage for Point {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "geometry_msgs",
        name: "Point",
        text: "float64 x\nfloat64 y\nfloat64 z\n",
        dependencies: &[],
    };
}

impl RosMessage for Quaternion {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "geometry_msgs",
        name: "Quaternion",
        text: "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
        dependencies: &[],
    };
}

impl RosMessage for Pose {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "geometry_msgs",
        name: "Pose",
        text: "Point position\nQuaternion orientation\n",
        dependencies: &[Point::DEFINITION, Quaternion::DEFINITION],
    };
}

impl RosMessage for PoseWithCovariance {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "geometry_msgs",
        name: "PoseWithCovariance",
        text: "Pose pose\nfloat64[36] covariance\n",
        dependencies: &[Pose::DEFINITION],
    };
}

impl RosMessage for Twist {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "geometry_msgs",
        name: "Twist",
        text: "Vector3 linear\nVector3 angular\n",
        dependencies: &[Vector3::DEFINITION],
    };
}

impl RosMessage for TwistWithCovariance {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "geometry_msgs",
        name: "TwistWithCovariance",
        text: "Twist twist\nfloat64[36] covariance\n",
        dependencies: &[Twist::DEFINITION],
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::{decode, encode};

    fn f64s(values: &[f64]) -> Vec<u8> {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    #[test]
    fn twist_is_six_doubles() {
        let twist = Twist {
            linear: Vector3 {
                x: 1.0,
                y: 2.0,
                z: 3.0,
            },
            angular: Vector3 {
                x: -1.0,
                y: -2.0,
                z: -3.0,
            },
        };
        let bytes = encode(&twist).unwrap();
        let mut expected = vec![0, 1, 0, 0];
        expected.extend(f64s(&[1.0, 2.0, 3.0, -1.0, -2.0, -3.0]));
        assert_eq!(bytes, expected);
        assert_eq!(decode::<Twist>(&bytes).unwrap(), twist);
    }

    #[test]
    fn covariance_is_a_fixed_array_without_length() {
        let mut msg = PoseWithCovariance::default();
        msg.covariance[35] = 9.0;
        let bytes = encode(&msg).unwrap();
        assert_eq!(bytes.len(), 4 + 8 * (7 + 36));
        assert_eq!(&bytes[4 + 48..4 + 56], &1.0f64.to_le_bytes());
        assert_eq!(&bytes[bytes.len() - 8..], &9.0f64.to_le_bytes());
        assert_eq!(decode::<PoseWithCovariance>(&bytes).unwrap(), msg);
        assert!(decode::<PoseWithCovariance>(&bytes[..bytes.len() - 8]).is_err());
    }
}
