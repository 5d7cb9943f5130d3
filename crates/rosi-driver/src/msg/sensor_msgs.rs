//! `sensor_msgs`: IMU, joint states, point clouds and laser scans.

use super::geometry_msgs::{Quaternion, Vector3};
use super::std_msgs::Header;
use super::{MsgDefinition, RosMessage};
use serde::{Deserialize, Serialize};

/// `sensor_msgs/msg/Imu`: orientation, angular velocity and linear acceleration of the IMU
/// frame `header.frame_id`. A covariance whose first element is -1 marks a missing estimate.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Imu {
    /// Stamp and IMU frame.
    pub header: Header,
    /// Orientation of the IMU frame in a fixed frame (z up).
    pub orientation: Quaternion,
    /// Row-major 3x3 covariance about x, y, z, rad^2.
    pub orientation_covariance: [f64; 9],
    /// Angular velocity, rad/s, in the IMU frame.
    pub angular_velocity: Vector3,
    /// Row-major 3x3 covariance, (rad/s)^2.
    pub angular_velocity_covariance: [f64; 9],
    /// Linear acceleration (specific force: +9.81 on z at rest), m/s^2, in the IMU frame.
    pub linear_acceleration: Vector3,
    /// Row-major 3x3 covariance, (m/s^2)^2.
    pub linear_acceleration_covariance: [f64; 9],
}

/// `sensor_msgs/msg/JointState`: named joints with position (rad or m), velocity (rad/s or
/// m/s) and effort (N m or N); the arrays are either empty or as long as `name`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    /// Stamp.
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions.
    pub position: Vec<f64>,
    /// Velocities.
    pub velocity: Vec<f64>,
    /// Efforts.
    pub effort: Vec<f64>,
}

/// `sensor_msgs/msg/PointField`: one field of the points of a [`PointCloud2`].
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct PointField {
    /// Field name, for example `x`, `intensity`, `ring`.
    pub name: String,
    /// Byte offset of the field within a point.
    pub offset: u32,
    /// Element type, one of the `PointField::INT8` .. `PointField::FLOAT64` constants.
    pub datatype: u8,
    /// Number of elements in the field.
    pub count: u32,
}

impl PointField {
    /// `datatype` of a signed 8-bit integer.
    pub const INT8: u8 = 1;
    /// `datatype` of an unsigned 8-bit integer.
    pub const UINT8: u8 = 2;
    /// `datatype` of a signed 16-bit integer.
    pub const INT16: u8 = 3;
    /// `datatype` of an unsigned 16-bit integer.
    pub const UINT16: u8 = 4;
    /// `datatype` of a signed 32-bit integer.
    pub const INT32: u8 = 5;
    /// `datatype` of an unsigned 32-bit integer.
    pub const UINT32: u8 = 6;
    /// `datatype` of a 32-bit float.
    pub const FLOAT32: u8 = 7;
    /// `datatype` of a 64-bit float.
    pub const FLOAT64: u8 = 8;
}

/// `sensor_msgs/msg/PointCloud2`: a cloud of points stored as packed bytes, described by
/// `fields`; coordinates in `header.frame_id`, m.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct PointCloud2 {
    /// Stamp and sensor frame.
    pub header: Header,
    /// Rows (1 for an unordered cloud).
    pub height: u32,
    /// Points per row.
    pub width: u32,
    /// The layout of one point.
    pub fields: Vec<PointField>,
    /// Whether the point data is big endian.
    pub is_bigendian: bool,
    /// Bytes per point.
    pub point_step: u32,
    /// Bytes per row.
    pub row_step: u32,
    /// The points, `row_step * height` bytes (CDR `sequence<uint8>`, read and written as one
    /// block rather than byte by byte).
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
    /// Whether no point is invalid (NaN).
    pub is_dense: bool,
}

/// `sensor_msgs/msg/LaserScan`: one sweep of a planar laser scanner, angles about z of
/// `header.frame_id`, counter-clockwise from x.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LaserScan {
    /// Stamp (first beam) and scanner frame.
    pub header: Header,
    /// Angle of the first beam, rad.
    pub angle_min: f32,
    /// Angle of the last beam, rad.
    pub angle_max: f32,
    /// Angle between beams, rad.
    pub angle_increment: f32,
    /// Time between beams, s.
    pub time_increment: f32,
    /// Time between scans, s.
    pub scan_time: f32,
    /// Smallest valid range, m.
    pub range_min: f32,
    /// Largest valid range, m.
    pub range_max: f32,
    /// Ranges, m (outside `[range_min, range_max]`: no return).
    pub ranges: Vec<f32>,
    /// Intensities, device units; empty or as long as `ranges`.
    pub intensities: Vec<f32>,
}

impl RosMessage for Imu {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "sensor_msgs",
        name: "Imu",
        text: "std_msgs/Header header\n\
geometry_msgs/Quaternion orientation\n\
float64[9] orientation_covariance\n\
geometry_msgs/Vector3 angular_velocity\n\
float64[9] angular_velocity_covariance\n\
geometry_msgs/Vector3 linear_acceleration\n\
float64[9] linear_acceleration_covariance\n",
        dependencies: &[
            Header::DEFINITION,
            Quaternion::DEFINITION,
            Vector3::DEFINITION,
        ],
    };
}

impl RosMessage for JointState {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "sensor_msgs",
        name: "JointState",
        text: "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        dependencies: &[Header::DEFINITION],
    };
}

impl RosMessage for PointField {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "sensor_msgs",
        name: "PointField",
        text: "uint8 INT8    = 1\nuint8 UINT8   = 2\nuint8 INT16   = 3\nuint8 UINT16  = 4\n\
uint8 INT32   = 5\nuint8 UINT32  = 6\nuint8 FLOAT32 = 7\nuint8 FLOAT64 = 8\n\
string name\nuint32 offset\nuint8  datatype\nuint32 count\n",
        dependencies: &[],
    };
}

impl RosMessage for PointCloud2 {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "sensor_msgs",
        name: "PointCloud2",
        text: "std_msgs/Header header\nuint32 height\nuint32 width\nPointField[] fields\n\
bool    is_bigendian\nuint32  point_step\nuint32  row_step\nuint8[] data\nbool is_dense\n",
        dependencies: &[Header::DEFINITION, PointField::DEFINITION],
    };
}

impl RosMessage for LaserScan {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "sensor_msgs",
        name: "LaserScan",
        text: "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\n\
float32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\n\
float32[] ranges\nfloat32[] intensities\n",
        dependencies: &[Header::DEFINITION],
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::builtin_interfaces::Time;
    use crate::msg::{decode, encode};

    fn header() -> Header {
        Header {
            stamp: Time { sec: 2, nanosec: 9 },
            frame_id: "imu".into(),
        }
    }

    #[test]
    fn imu_layout() {
        let mut imu = Imu {
            header: header(),
            ..Imu::default()
        };
        imu.angular_velocity.z = 0.25;
        imu.linear_acceleration_covariance[8] = -1.0;
        let bytes = encode(&imu).unwrap();
        let body = &bytes[4..];
        // stamp 8, "imu\0" 4+4 = 16: the doubles start aligned at 16.
        assert_eq!(&body[12..16], b"imu\0");
        assert_eq!(&body[16 + 24..16 + 32], &1.0f64.to_le_bytes()); // orientation.w
        let angular_z = 16 + 8 * (4 + 9 + 2);
        assert_eq!(&body[angular_z..angular_z + 8], &0.25f64.to_le_bytes());
        assert_eq!(body.len(), 16 + 8 * (4 + 9 + 3 + 9 + 3 + 9));
        assert_eq!(&body[body.len() - 8..], &(-1.0f64).to_le_bytes());
        assert_eq!(decode::<Imu>(&bytes).unwrap(), imu);
    }

    #[test]
    fn joint_state_round_trips() {
        let js = JointState {
            header: header(),
            name: vec!["a".into(), "bc".into()],
            position: vec![1.0, 2.0],
            velocity: vec![],
            effort: vec![0.5, -0.5],
        };
        let bytes = encode(&js).unwrap();
        let body = &bytes[4..];
        // names at 16: count 2 -> 20, "a\0" (4+2) -> 26, pad 28, "bc\0" (4+3) -> 35, pad 36,
        // position count at 36, doubles aligned to 8 at 40.
        assert_eq!(&body[16..20], &2u32.to_le_bytes());
        assert_eq!(&body[28..32], &3u32.to_le_bytes());
        assert_eq!(&body[36..40], &2u32.to_le_bytes());
        assert_eq!(&body[40..48], &1.0f64.to_le_bytes());
        assert_eq!(decode::<JointState>(&bytes).unwrap(), js);
    }

    #[test]
    fn point_cloud_layout() {
        let cloud = PointCloud2 {
            header: header(),
            height: 1,
            width: 1,
            fields: vec![PointField {
                name: "x".into(),
                offset: 0,
                datatype: PointField::FLOAT32,
                count: 1,
            }],
            is_bigendian: false,
            point_step: 4,
            row_step: 4,
            data: 1.5f32.to_le_bytes().to_vec(),
            is_dense: true,
        };
        let bytes = encode(&cloud).unwrap();
        let body = &bytes[4..];
        let mut expected = body[..16].to_vec();
        expected.extend(1u32.to_le_bytes()); // height
        expected.extend(1u32.to_le_bytes()); // width
        expected.extend(1u32.to_le_bytes()); // one field
        expected.extend([2, 0, 0, 0, b'x', 0, 0, 0]); // "x", padded
        expected.extend(0u32.to_le_bytes()); // offset
        expected.extend([7, 0, 0, 0]); // datatype, padded
        expected.extend(1u32.to_le_bytes()); // count
        expected.extend([0, 0, 0, 0]); // is_bigendian, padded
        expected.extend(4u32.to_le_bytes());
        expected.extend(4u32.to_le_bytes());
        expected.extend(4u32.to_le_bytes()); // data length
        expected.extend(1.5f32.to_le_bytes());
        expected.push(1); // is_dense
        assert_eq!(body, expected.as_slice());
        assert_eq!(decode::<PointCloud2>(&bytes).unwrap(), cloud);
    }

    #[test]
    fn laser_scan_round_trips() {
        let scan = LaserScan {
            header: header(),
            angle_min: -1.0,
            angle_max: 1.0,
            angle_increment: 1.0,
            range_min: 0.1,
            range_max: 30.0,
            ranges: vec![1.0, 2.0, 3.0],
            ..LaserScan::default()
        };
        let bytes = encode(&scan).unwrap();
        assert_eq!(bytes.len(), 4 + 16 + 7 * 4 + 4 + 12 + 4);
        assert_eq!(decode::<LaserScan>(&bytes).unwrap(), scan);
    }
}
