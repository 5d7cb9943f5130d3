//! `nav_msgs`: odometry.

use super::geometry_msgs::{PoseWithCovariance, TwistWithCovariance};
use super::std_msgs::Header;
use super::{MsgDefinition, RosMessage};
use serde::{Deserialize, Serialize};

/// `nav_msgs/msg/Odometry`: estimated pose (in `header.frame_id`, for example `odom`) and
/// velocity (in `child_frame_id`, for example `base_link`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp and the frame of the pose.
    pub header: Header,
    /// The frame of the twist, the body.
    pub child_frame_id: String,
    /// Pose of the body in `header.frame_id`.
    pub pose: PoseWithCovariance,
    /// Velocity of the body in `child_frame_id`.
    pub twist: TwistWithCovariance,
}

impl RosMessage for Odometry {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "nav_msgs",
        name: "Odometry",
        text: "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
        dependencies: &[
            Header::DEFINITION,
            PoseWithCovariance::DEFINITION,
            TwistWithCovariance::DEFINITION,
        ],
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::builtin_interfaces::Time;
    use crate::msg::{decode, encode};

    #[test]
    fn odometry_aligns_the_pose_to_eight_bytes_after_the_strings() {
        let mut odom = Odometry {
            header: Header {
                stamp: Time { sec: 5, nanosec: 0 },
                frame_id: "odom".into(),
            },
            child_frame_id: "base_link".into(),
            ..Odometry::default()
        };
        odom.pose.pose.position.x = 2.5;
        odom.twist.twist.angular.z = -0.5;
        let bytes = encode(&odom).unwrap();
        // Body: stamp 8, "odom\0" 4+5 = 17, pad to 20, "base_link\0" 4+10 = 34, pad to 40.
        let body = &bytes[4..];
        assert_eq!(&body[8..12], &5u32.to_le_bytes());
        assert_eq!(&body[20..24], &10u32.to_le_bytes());
        assert_eq!(&body[40..48], &2.5f64.to_le_bytes());
        assert_eq!(body.len(), 40 + 8 * (7 + 36 + 6 + 36));
        assert_eq!(decode::<Odometry>(&bytes).unwrap(), odom);
    }
}
