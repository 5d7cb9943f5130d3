//! Each bus topic as a ROS 2 message: standard types for standard data, the robot's own
//! `rosi_interfaces` for the commands, `rosi_msgs` for what ROS has no type for.
//!
//! | bus topic | bag topic | ROS 2 type |
//! |---|---|---|
//! | `clock` | `/clock` | `rosgraph_msgs/msg/Clock` |
//! | `joint_state` | `/joint_states` | `sensor_msgs/msg/JointState` |
//! | `imu` | `/rosi/sensors/imu` | `sensor_msgs/msg/Imu` |
//! | `point_cloud` | `/velodyne_points` | `sensor_msgs/msg/PointCloud2` |
//! | `laser_scan` | `/scan` | `sensor_msgs/msg/LaserScan` |
//! | `ground_truth` | `/rosi/ground_truth` | `rosi_msgs/msg/GroundTruth` |
//! | `odometry` | `/odom` | `nav_msgs/msg/Odometry` |
//! | `flipper_command` | `/rosi/actuation/rotationalArms_speed` | `rosi_interfaces/msg/RosiJointArray` |
//! | `traction_command` | `/rosi/actuation/traction_speed` | `rosi_interfaces/msg/RosiJointArray` |
//! | `controller_status` | `/rosi/controller_status` | `rosi_msgs/msg/ControllerStatus` |
//!
//! The IMU, cloud, scan and actuation topics are those of the shipped ROSI profile
//! (`rosi-driver/profiles/rosi.toml`), so a bag of the robot and a bag of the simulator look
//! alike.
//!
//! # What is carried how
//!
//! - Stamps: the bus `header.stamp_ns` is `header.stamp` (`sec`, `nanosec`), exact; the bus
//!   `header.seq` is the MCAP message `sequence` (its low 32 bits). Every `float64` stays a
//!   `float64`, so joints, IMU, poses, twists, commands and the controller status round-trip
//!   bit for bit.
//! - Joints: one `JointState` with the eight URDF joints `wheel_joint_1..4`,
//!   `flipper_joint_1..4` (module order), in the project's conventions (flipper angle below
//!   the outward horizontal; positive speeds push the tips down or drive forward). Read back by
//!   name, in any order; empty velocity or effort arrays read as zeros.
//! - Commands: a `RosiJointArray` with `node_id` = module number and `joint_var` the speed,
//!   rad/s, in the project's convention; for the shipped ROSI profile (node id = module,
//!   sign +1) that is exactly what the driver sends the robot.
//! - Point clouds: fields `x`, `y`, `z`, `intensity` (`float32`), `t` (`uint32`, ns after the
//!   stamp, as the Ouster driver writes it) and `ring` (`uint16`), 22 bytes a point, exact.
//!   Clouds of other layouts (the Velodyne driver's `time` in s, no ring, ...) are read by the
//!   driver's mapping.
//! - Laser scans: ROS has `float32` angles where the bus has `float64`; the exact `float64`
//!   `angle_min` and `angle_increment` of the first scan go in the channel metadata
//!   (`rosi.angle_min`, `rosi.angle_increment`) and are used for every scan whose `float32`
//!   angles are their rounding.
//! - Clock: `rosgraph_msgs/Clock` has only the time; the tick number and step are implied (a
//!   replay numbers the ticks and takes the steps from the times), so they read as 0.
//! - Ground truth: frame `world`; odometry: frames `odom` / `base_link`, covariances 0.

use rosi_bus::{
    Clock, CloudPoint, ControllerStatus, FlipperCommand, GroundTruth, Header, Imu, JointArray,
    JointState, LaserScan, Odometry, PointCloud, PoseMsg, TractionCommand, TwistMsg,
};
use rosi_driver::mapping::{self, MappingError};
use rosi_driver::msg::RosMessage;
use rosi_driver::msg::builtin_interfaces::Time;
use rosi_driver::msg::geometry_msgs as geo;
use rosi_driver::msg::nav_msgs;
use rosi_driver::msg::rosi_interfaces::{RosiJoint, RosiJointArray};
use rosi_driver::msg::sensor_msgs::{self, PointField};
use rosi_driver::msg::std_msgs;
use std::collections::BTreeMap;
use thiserror::Error;

use crate::custom_msgs::{RosClock, RosControllerStatus, RosGroundTruth};

/// Channel metadata of a topic: its key/value pairs besides the QoS.
pub type ChannelMetadata = BTreeMap<String, String>;

/// A ROS message that does not convert into its bus message.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConvertError {
    /// A stamp before the epoch or with a nanosecond field of a second or more.
    #[error("invalid stamp {sec} s {nanosec} ns")]
    Stamp {
        /// Seconds.
        sec: i32,
        /// Nanoseconds.
        nanosec: u32,
    },
    /// A joint the bus message needs is not in the JointState.
    #[error("joint {0:?} is missing")]
    MissingJoint(String),
    /// Arrays whose lengths disagree.
    #[error("inconsistent sizes: {0}")]
    Size(String),
    /// The driver's mapping refused the message (joint arrays, clouds, scans).
    #[error(transparent)]
    Mapping(#[from] MappingError),
}

/// The QoS a topic is offered with (as rosbag2 records it in `offered_qos_profiles`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Qos {
    /// Sensor data: best effort, keep last 5 (the ROSI profile's sensor QoS).
    Sensor,
    /// Commands and estimates: reliable, keep last 10 (the profile's command QoS).
    Reliable,
    /// The clock: reliable, keep last 1, as ROS 2 publishes `/clock`.
    Clock,
}

impl Qos {
    /// The `offered_qos_profiles` YAML of rosbag2 (numeric enums: history 1 keep last,
    /// reliability 1 reliable / 2 best effort, durability 2 volatile, liveliness 1 automatic;
    /// durations "infinite").
    pub fn offered_qos_profiles(self) -> String {
        let (reliability, depth) = match self {
            Qos::Sensor => (2, 5),
            Qos::Reliable => (1, 10),
            Qos::Clock => (1, 1),
        };
        let infinite = "\n    sec: 2147483647\n    nsec: 4294967295";
        format!(
            "- history: 1\n  depth: {depth}\n  reliability: {reliability}\n  durability: 2\n  \
deadline:{infinite}\n  lifespan:{infinite}\n  liveliness: 1\n  liveliness_lease_duration:{infinite}\n  \
avoid_ros_namespace_conventions: false"
        )
    }
}

/// A bus message type as a ROS 2 message of the bag.
pub trait BagTopic: rosi_bus::Message {
    /// The bag topic.
    const ROS_TOPIC: &'static str;
    /// The QoS it is offered with.
    const QOS: Qos;
    /// The ROS 2 message.
    type Ros: RosMessage;

    /// The ROS 2 message of `self`.
    fn to_ros(&self) -> Self::Ros;

    /// Channel metadata the first message of a topic adds (besides the QoS).
    fn channel_metadata(&self) -> ChannelMetadata {
        ChannelMetadata::new()
    }

    /// Writes the bus message of `ros` into `out` (for example a loaned sample; every field is
    /// written), with the channel's `metadata`. `header.seq` is set to 0: the bus publisher
    /// numbers what it sends.
    fn fill_from_ros(
        ros: &Self::Ros,
        metadata: &ChannelMetadata,
        out: &mut Self,
    ) -> Result<(), ConvertError>;
}

/// The ROS header of a bus header in `frame`.
fn ros_header(header: &Header, frame: &str) -> std_msgs::Header {
    std_msgs::Header {
        stamp: Time::from_nanos(header.stamp_ns),
        frame_id: frame.to_owned(),
    }
}

/// The bus header of a ROS stamp (sequence 0).
fn bus_header(stamp: Time) -> Result<Header, ConvertError> {
    stamp.to_nanos().map(Header::at).ok_or(ConvertError::Stamp {
        sec: stamp.sec,
        nanosec: stamp.nanosec,
    })
}

fn vector3([x, y, z]: [f64; 3]) -> geo::Vector3 {
    geo::Vector3 { x, y, z }
}

fn from_vector3(v: &geo::Vector3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn quaternion([x, y, z, w]: [f64; 4]) -> geo::Quaternion {
    geo::Quaternion { x, y, z, w }
}

fn from_quaternion(q: &geo::Quaternion) -> [f64; 4] {
    [q.x, q.y, q.z, q.w]
}

fn pose(p: &PoseMsg) -> geo::Pose {
    let [x, y, z] = p.position;
    geo::Pose {
        position: geo::Point { x, y, z },
        orientation: quaternion(p.orientation),
    }
}

fn from_pose(p: &geo::Pose) -> PoseMsg {
    PoseMsg {
        position: [p.position.x, p.position.y, p.position.z],
        orientation: from_quaternion(&p.orientation),
    }
}

fn twist(t: &TwistMsg) -> geo::Twist {
    geo::Twist {
        linear: vector3(t.linear),
        angular: vector3(t.angular),
    }
}

fn from_twist(t: &geo::Twist) -> TwistMsg {
    TwistMsg {
        linear: from_vector3(&t.linear),
        angular: from_vector3(&t.angular),
    }
}

impl BagTopic for Clock {
    const ROS_TOPIC: &'static str = "/clock";
    const QOS: Qos = Qos::Clock;
    type Ros = RosClock;

    fn to_ros(&self) -> RosClock {
        RosClock {
            clock: Time::from_nanos(self.header.stamp_ns),
        }
    }

    fn fill_from_ros(
        ros: &RosClock,
        _: &ChannelMetadata,
        out: &mut Self,
    ) -> Result<(), ConvertError> {
        *out = Clock {
            header: bus_header(ros.clock)?,
            tick: 0,
            step_ns: 0,
        };
        Ok(())
    }
}

/// The URDF names of the wheel joints, module order.
pub const WHEEL_JOINTS: [&str; 4] = [
    "wheel_joint_1",
    "wheel_joint_2",
    "wheel_joint_3",
    "wheel_joint_4",
];
/// The URDF names of the flipper joints, module order.
pub const FLIPPER_JOINTS: [&str; 4] = [
    "flipper_joint_1",
    "flipper_joint_2",
    "flipper_joint_3",
    "flipper_joint_4",
];

impl BagTopic for JointState {
    const ROS_TOPIC: &'static str = "/joint_states";
    const QOS: Qos = Qos::Sensor;
    type Ros = sensor_msgs::JointState;

    fn to_ros(&self) -> sensor_msgs::JointState {
        let both = |f: fn(&JointArray) -> [f64; 4]| {
            let mut v = f(&self.wheels).to_vec();
            v.extend(f(&self.flippers));
            v
        };
        sensor_msgs::JointState {
            header: ros_header(&self.header, "base_link"),
            name: WHEEL_JOINTS
                .iter()
                .chain(&FLIPPER_JOINTS)
                .map(|&n| n.to_owned())
                .collect(),
            position: both(|a| a.position),
            velocity: both(|a| a.velocity),
            effort: both(|a| a.effort),
        }
    }

    fn fill_from_ros(
        ros: &sensor_msgs::JointState,
        _: &ChannelMetadata,
        out: &mut Self,
    ) -> Result<(), ConvertError> {
        let n = ros.name.len();
        for (what, len) in [
            ("position", ros.position.len()),
            ("velocity", ros.velocity.len()),
            ("effort", ros.effort.len()),
        ] {
            if len != n && !(len == 0 && what != "position") {
                return Err(ConvertError::Size(format!(
                    "{len} {what} values for {n} joints"
                )));
            }
        }
        let array = |names: &[&str; 4]| -> Result<JointArray, ConvertError> {
            let mut joints = JointArray::default();
            for (module, name) in names.iter().enumerate() {
                let i = ros
                    .name
                    .iter()
                    .position(|j| j == name)
                    .ok_or_else(|| ConvertError::MissingJoint((*name).to_owned()))?;
                joints.position[module] = ros.position[i];
                joints.velocity[module] = ros.velocity.get(i).copied().unwrap_or(0.0);
                joints.effort[module] = ros.effort.get(i).copied().unwrap_or(0.0);
            }
            Ok(joints)
        };
        *out = JointState {
            header: bus_header(ros.header.stamp)?,
            wheels: array(&WHEEL_JOINTS)?,
            flippers: array(&FLIPPER_JOINTS)?,
        };
        Ok(())
    }
}

impl BagTopic for Imu {
    const ROS_TOPIC: &'static str = "/rosi/sensors/imu";
    const QOS: Qos = Qos::Sensor;
    type Ros = sensor_msgs::Imu;

    fn to_ros(&self) -> sensor_msgs::Imu {
        sensor_msgs::Imu {
            header: ros_header(&self.header, "imu_link"),
            orientation: quaternion(self.orientation),
            angular_velocity: vector3(self.angular_velocity),
            linear_acceleration: vector3(self.linear_acceleration),
            ..sensor_msgs::Imu::default()
        }
    }

    fn fill_from_ros(
        ros: &sensor_msgs::Imu,
        _: &ChannelMetadata,
        out: &mut Self,
    ) -> Result<(), ConvertError> {
        *out = mapping::imu_to_bus(ros, bus_header(ros.header.stamp)?.stamp_ns)?;
        Ok(())
    }
}

/// The point layout of the clouds this crate writes: name, offset, datatype.
const CLOUD_FIELDS: [(&str, u32, u8); 6] = [
    ("x", 0, PointField::FLOAT32),
    ("y", 4, PointField::FLOAT32),
    ("z", 8, PointField::FLOAT32),
    ("intensity", 12, PointField::FLOAT32),
    ("t", 16, PointField::UINT32),
    ("ring", 20, PointField::UINT16),
];
/// Bytes a point of [`CLOUD_FIELDS`].
const CLOUD_POINT_STEP: usize = 22;

impl BagTopic for PointCloud {
    const ROS_TOPIC: &'static str = "/velodyne_points";
    const QOS: Qos = Qos::Sensor;
    type Ros = sensor_msgs::PointCloud2;

    fn to_ros(&self) -> sensor_msgs::PointCloud2 {
        let points = self.points();
        let mut data = Vec::with_capacity(points.len() * CLOUD_POINT_STEP);
        for p in points {
            for c in p.position {
                data.extend(c.to_le_bytes());
            }
            data.extend(p.intensity.to_le_bytes());
            data.extend(p.time_offset_ns.to_le_bytes());
            data.extend(p.ring.to_le_bytes());
        }
        sensor_msgs::PointCloud2 {
            header: ros_header(&self.header, "velodyne"),
            height: 1,
            width: points.len() as u32,
            fields: CLOUD_FIELDS
                .iter()
                .map(|&(name, offset, datatype)| PointField {
                    name: name.to_owned(),
                    offset,
                    datatype,
                    count: 1,
                })
                .collect(),
            is_bigendian: false,
            point_step: CLOUD_POINT_STEP as u32,
            row_step: data.len() as u32,
            data,
            is_dense: true,
        }
    }

    fn fill_from_ros(
        ros: &sensor_msgs::PointCloud2,
        _: &ChannelMetadata,
        out: &mut Self,
    ) -> Result<(), ConvertError> {
        let stamp_ns = bus_header(ros.header.stamp)?.stamp_ns;
        let ours = !ros.is_bigendian
            && ros.height == 1
            && ros.point_step as usize == CLOUD_POINT_STEP
            && ros.data.len() == ros.width as usize * CLOUD_POINT_STEP
            && ros.fields.len() == CLOUD_FIELDS.len()
            && ros
                .fields
                .iter()
                .zip(&CLOUD_FIELDS)
                .all(|(f, &(name, offset, datatype))| {
                    f.name == name && f.offset == offset && f.datatype == datatype && f.count == 1
                });
        if !ours {
            // Another layout: the driver's general reader (which thins a cloud larger than a
            // bus cloud to fit, as on the robot).
            mapping::fill_point_cloud(ros, stamp_ns, out)?;
            return Ok(());
        }
        let f32_at =
            |p: &[u8], at: usize| f32::from_le_bytes([p[at], p[at + 1], p[at + 2], p[at + 3]]);
        out.clear();
        out.header = Header::at(stamp_ns);
        out.set_len(ros.width as usize)
            .map_err(MappingError::from)?;
        for (dst, p) in out
            .points_mut()
            .iter_mut()
            .zip(ros.data.chunks_exact(CLOUD_POINT_STEP))
        {
            *dst = CloudPoint {
                position: [f32_at(p, 0), f32_at(p, 4), f32_at(p, 8)],
                intensity: f32_at(p, 12),
                time_offset_ns: u32::from_le_bytes([p[16], p[17], p[18], p[19]]),
                ring: u16::from_le_bytes([p[20], p[21]]),
            };
        }
        Ok(())
    }
}

/// Channel metadata keys of the exact laser scan angles.
const ANGLE_MIN_KEY: &str = "rosi.angle_min";
const ANGLE_INCREMENT_KEY: &str = "rosi.angle_increment";

/// The exact `float64` angle in `metadata[key]` if `rounded` is its `float32` rounding, else
/// `rounded` widened.
fn exact_angle(metadata: &ChannelMetadata, key: &str, rounded: f32) -> f64 {
    metadata
        .get(key)
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|&exact| exact as f32 == rounded)
        .unwrap_or(f64::from(rounded))
}

impl BagTopic for LaserScan {
    const ROS_TOPIC: &'static str = "/scan";
    const QOS: Qos = Qos::Sensor;
    type Ros = sensor_msgs::LaserScan;

    fn to_ros(&self) -> sensor_msgs::LaserScan {
        let n = self.ranges().len();
        sensor_msgs::LaserScan {
            header: ros_header(&self.header, "laser_link"),
            angle_min: self.angle_min as f32,
            angle_max: self.angle(n.saturating_sub(1)) as f32,
            angle_increment: self.angle_increment as f32,
            time_increment: 0.0,
            scan_time: 0.0,
            range_min: self.range_min,
            range_max: self.range_max,
            ranges: self.ranges().to_vec(),
            intensities: Vec::new(),
        }
    }

    fn channel_metadata(&self) -> ChannelMetadata {
        // `{:?}` prints the shortest decimal that parses back to the same f64.
        ChannelMetadata::from([
            (ANGLE_MIN_KEY.to_owned(), format!("{:?}", self.angle_min)),
            (
                ANGLE_INCREMENT_KEY.to_owned(),
                format!("{:?}", self.angle_increment),
            ),
        ])
    }

    fn fill_from_ros(
        ros: &sensor_msgs::LaserScan,
        metadata: &ChannelMetadata,
        out: &mut Self,
    ) -> Result<(), ConvertError> {
        // A scan of more beams than a bus scan holds keeps every `every`-th beam.
        let every = mapping::fill_laser_scan(ros, bus_header(ros.header.stamp)?.stamp_ns, out)?;
        out.angle_min = exact_angle(metadata, ANGLE_MIN_KEY, ros.angle_min);
        out.angle_increment =
            exact_angle(metadata, ANGLE_INCREMENT_KEY, ros.angle_increment) * every as f64;
        Ok(())
    }
}

impl BagTopic for GroundTruth {
    const ROS_TOPIC: &'static str = "/rosi/ground_truth";
    const QOS: Qos = Qos::Reliable;
    type Ros = RosGroundTruth;

    fn to_ros(&self) -> RosGroundTruth {
        RosGroundTruth {
            header: ros_header(&self.header, "world"),
            pose: pose(&self.pose),
            twist: twist(&self.twist),
        }
    }

    fn fill_from_ros(
        ros: &RosGroundTruth,
        _: &ChannelMetadata,
        out: &mut Self,
    ) -> Result<(), ConvertError> {
        *out = GroundTruth {
            header: bus_header(ros.header.stamp)?,
            pose: from_pose(&ros.pose),
            twist: from_twist(&ros.twist),
        };
        Ok(())
    }
}

impl BagTopic for Odometry {
    const ROS_TOPIC: &'static str = "/odom";
    const QOS: Qos = Qos::Reliable;
    type Ros = nav_msgs::Odometry;

    fn to_ros(&self) -> nav_msgs::Odometry {
        nav_msgs::Odometry {
            header: ros_header(&self.header, "odom"),
            child_frame_id: "base_link".to_owned(),
            pose: geo::PoseWithCovariance {
                pose: pose(&self.pose),
                covariance: [0.0; 36],
            },
            twist: geo::TwistWithCovariance {
                twist: twist(&self.twist),
                covariance: [0.0; 36],
            },
        }
    }

    fn fill_from_ros(
        ros: &nav_msgs::Odometry,
        _: &ChannelMetadata,
        out: &mut Self,
    ) -> Result<(), ConvertError> {
        *out = Odometry {
            header: bus_header(ros.header.stamp)?,
            pose: from_pose(&ros.pose.pose),
            twist: from_twist(&ros.twist.twist),
        };
        Ok(())
    }
}

/// The joint array of four speeds, node id = module number.
fn joint_array(header: &Header, speed: [f64; 4]) -> RosiJointArray {
    RosiJointArray {
        header: ros_header(header, ""),
        joint_array: (1..)
            .zip(speed)
            .map(|(node_id, joint_var)| RosiJoint { node_id, joint_var })
            .collect(),
    }
}

/// The four speeds of a joint array keyed by node id = module number, with its header.
fn from_joint_array(ros: &RosiJointArray) -> Result<(Header, [f64; 4]), ConvertError> {
    let maps = [1, 2, 3, 4].map(|node_id| rosi_driver::profile::JointMap {
        node_id,
        sign: 1.0,
        offset: 0.0,
    });
    Ok((
        bus_header(ros.header.stamp)?,
        mapping::raw_by_module(ros, &maps)?,
    ))
}

/// `BagTopic` for a bus command of four joint speeds, a `RosiJointArray` on `$topic`.
macro_rules! joint_array_topic {
    ($command:ident, $topic:literal) => {
        impl BagTopic for $command {
            const ROS_TOPIC: &'static str = $topic;
            const QOS: Qos = Qos::Reliable;
            type Ros = RosiJointArray;

            fn to_ros(&self) -> RosiJointArray {
                joint_array(&self.header, self.speed)
            }

            fn fill_from_ros(
                ros: &RosiJointArray,
                _: &ChannelMetadata,
                out: &mut Self,
            ) -> Result<(), ConvertError> {
                let (header, speed) = from_joint_array(ros)?;
                *out = $command { header, speed };
                Ok(())
            }
        }
    };
}

joint_array_topic!(FlipperCommand, "/rosi/actuation/rotationalArms_speed");
joint_array_topic!(TractionCommand, "/rosi/actuation/traction_speed");

impl BagTopic for ControllerStatus {
    const ROS_TOPIC: &'static str = "/rosi/controller_status";
    const QOS: Qos = Qos::Reliable;
    type Ros = RosControllerStatus;

    fn to_ros(&self) -> RosControllerStatus {
        RosControllerStatus {
            header: ros_header(&self.header, ""),
            state: self.state_code,
            reference: self.reference,
            output: self.output,
            predicted: self.predicted,
            error: self.error,
            command: self.command,
        }
    }

    fn fill_from_ros(
        ros: &RosControllerStatus,
        _: &ChannelMetadata,
        out: &mut Self,
    ) -> Result<(), ConvertError> {
        *out = ControllerStatus {
            header: bus_header(ros.header.stamp)?,
            state_code: ros.state,
            reference: ros.reference,
            output: ros.output,
            predicted: ros.predicted,
            error: ros.error,
            command: ros.command,
        };
        Ok(())
    }
}
