//! `rosi_interfaces`: the joint arrays of ROSI's ROS 2 simulation scripts.

use super::std_msgs::Header;
use super::{MsgDefinition, RosMessage};
use serde::{Deserialize, Serialize};

/// `rosi_interfaces/msg/RosiJoint`: one joint value, in the robot's raw convention.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RosiJoint {
    /// The module's node id on the robot (1 front-right, 2 rear-right, 3 front-left,
    /// 4 rear-left on ROSI).
    pub node_id: i64,
    /// The value: an angle (rad) or a speed (rad/s), by topic, in the robot's sign and zero.
    pub joint_var: f64,
}

/// `rosi_interfaces/msg/RosiJointArray`: a value per joint, of one kind (positions of the
/// flipper arms, speeds of the tracks, ...).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RosiJointArray {
    /// Stamp and frame (the frame is unused by ROSI).
    pub header: Header,
    /// The joints, in any order.
    pub joint_array: Vec<RosiJoint>,
}

impl RosMessage for RosiJoint {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "rosi_interfaces",
        name: "RosiJoint",
        text: "int64 node_id\nfloat64 joint_var\n",
        dependencies: &[],
    };
}

impl RosMessage for RosiJointArray {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "rosi_interfaces",
        name: "RosiJointArray",
        text: "std_msgs/Header header\nRosiJoint[] joint_array\n",
        dependencies: &[Header::DEFINITION, RosiJoint::DEFINITION],
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::builtin_interfaces::Time;
    use crate::msg::{decode, encode};

    #[test]
    fn joint_array_layout_aligns_int64_to_eight() {
        let msg = RosiJointArray {
            header: Header {
                stamp: Time { sec: 1, nanosec: 0 },
                frame_id: String::new(),
            },
            joint_array: vec![
                RosiJoint {
                    node_id: 3,
                    joint_var: -0.5,
                },
                RosiJoint {
                    node_id: 1,
                    joint_var: 2.0,
                },
            ],
        };
        let bytes = encode(&msg).unwrap();
        let mut expected = vec![0, 1, 0, 0];
        expected.extend([1, 0, 0, 0, 0, 0, 0, 0]); // stamp
        expected.extend([1, 0, 0, 0, 0]); // "" = length 1, NUL
        expected.extend([0, 0, 0]); // pad to 16
        expected.extend(2u32.to_le_bytes()); // sequence length, at 16
        expected.extend([0; 4]); // pad to 24 for int64
        expected.extend(3i64.to_le_bytes());
        expected.extend((-0.5f64).to_le_bytes());
        expected.extend(1i64.to_le_bytes());
        expected.extend(2.0f64.to_le_bytes());
        assert_eq!(bytes, expected);
        assert_eq!(decode::<RosiJointArray>(&bytes).unwrap(), msg);
    }

    #[test]
    fn a_sequence_longer_than_the_payload_is_an_error() {
        let mut bytes = encode(&RosiJointArray::default()).unwrap();
        bytes.truncate(4 + 20);
        bytes[4 + 16..4 + 20].copy_from_slice(&1000u32.to_le_bytes());
        assert!(decode::<RosiJointArray>(&bytes).is_err());
    }
}
