//! The robot profile: everything that differs between ROSI versions and setups, in TOML.
//!
//! A profile names the ROS 2 topics, the DDS domain, the QoS of sensor data and commands, the
//! ROS 2 distribution, the per-joint sign and offset that map raw joints into the project's
//! conventions, the speed and angle limits and the watchdog timeout. `profiles/rosi.toml`
//! (shipped, [`Profile::rosi`]) documents every key.
//!
//! Parsing is strict: an unknown key, a missing limit or a missing joint is an error naming
//! the key ([`ProfileError`]). Topic names, QoS, domain and distribution have defaults (the
//! ROSI topics, best-effort sensors, reliable commands, domain 0, Jazzy).
//!
//! # Distributions
//!
//! `jazzy` (default) and `humble`. For this driver the two differ only in the ROS 2 graph
//! bookkeeping of ros2-client: Humble's `ros_discovery_info` carries 24-byte GIDs, Jazzy's
//! 16-byte GIDs. The message types, their CDR bytes, DDS type names and topic names are the
//! same. ros2-client selects the layout at build time, so the profile's distribution must
//! match the build: the default build is Jazzy, `--no-default-features --features humble`
//! builds Humble, and [`Bridge::start`](crate::Bridge::start) refuses a mismatch.

use crate::safety::Limits;
use crate::stamp::StampPolicy;
use rosi_kinematics::{ModuleId, RobotGeometry};
use serde::Deserialize;
use std::path::Path;
use std::time::Duration;
use thiserror::Error;

/// The shipped profile, `profiles/rosi.toml`.
pub const ROSI_PROFILE_TOML: &str = include_str!("../profiles/rosi.toml");

/// A profile that could not be read or is not valid.
#[derive(Debug, Error)]
pub enum ProfileError {
    /// The file could not be read.
    #[error("cannot read profile {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The failure.
        source: std::io::Error,
    },
    /// Not valid TOML, an unknown key, a missing key or a value of the wrong type (the
    /// message names the key and its position).
    #[error("profile {origin}: {message}")]
    Parse {
        /// The file, or `<string>`.
        origin: String,
        /// The TOML parser's message.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("profile {origin}: `{key}` {reason}")]
    Invalid {
        /// The file, or `<string>`.
        origin: String,
        /// The offending key, for example `limits.flipper_upper_deg`.
        key: String,
        /// Why.
        reason: String,
    },
}

/// The ROS 2 distribution of the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// ROS 2 Jazzy (16-byte GIDs), the default.
    #[default]
    Jazzy,
    /// ROS 2 Humble (24-byte GIDs).
    Humble,
}

impl Distribution {
    /// The distribution this crate was built for (its `jazzy` / `humble` feature).
    pub fn compiled() -> Option<Distribution> {
        match ros2_client::COMPILED_ROS_DISTRO {
            ros2_client::RosDistro::Humble => Some(Distribution::Humble),
            ros2_client::RosDistro::Jazzy => Some(Distribution::Jazzy),
            _ => None,
        }
    }
}

/// The DDS participant and the ROS 2 node.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RosSettings {
    /// DDS domain id, 0 to 232.
    pub domain_id: u16,
    /// ROS 2 distribution of the robot.
    pub distribution: Distribution,
    /// Name of the driver's ROS 2 node.
    pub node_name: String,
    /// Namespace of the node, for example `/`.
    pub namespace: String,
}

impl Default for RosSettings {
    fn default() -> Self {
        Self {
            domain_id: 0,
            distribution: Distribution::Jazzy,
            node_name: "rosi_driver".into(),
            namespace: "/".into(),
        }
    }
}

/// The ROS 2 topics (absolute names).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Topics {
    /// Subscribed: flipper arm positions (`RosiJointArray`, rad, raw).
    pub arms_joints_position: String,
    /// Subscribed: track speeds (`RosiJointArray`, rad/s, raw).
    pub traction_joints_velocity: String,
    /// Subscribed: the body IMU (`sensor_msgs/Imu`).
    pub imu: String,
    /// Subscribed: the 3D LiDAR (`sensor_msgs/PointCloud2`).
    pub point_cloud: String,
    /// Subscribed: the 2D laser (`sensor_msgs/LaserScan`).
    pub laser_scan: String,
    /// Published: track speeds (`RosiJointArray`, rad/s, raw).
    pub traction_speed: String,
    /// Published: flipper arm speeds (`RosiJointArray`, rad/s, raw).
    pub arms_speed: String,
}

impl Default for Topics {
    fn default() -> Self {
        Self {
            arms_joints_position: "/rosi/telemetry/arms_joints_position".into(),
            traction_joints_velocity: "/rosi/telemetry/traction_joints_velocity".into(),
            imu: "/rosi/sensors/imu".into(),
            point_cloud: "/velodyne_points".into(),
            laser_scan: "/scan".into(),
            traction_speed: "/rosi/actuation/traction_speed".into(),
            arms_speed: "/rosi/actuation/rotationalArms_speed".into(),
        }
    }
}

/// Delivery of a topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reliability {
    /// Samples may be lost, never retransmitted (sensor data).
    BestEffort,
    /// Lost samples are retransmitted (commands).
    Reliable,
}

/// QoS of one kind of topic (always volatile, keep-last).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopicQos {
    /// Delivery.
    pub reliability: Reliability,
    /// History depth, samples.
    pub depth: usize,
}

/// QoS of the subscribed sensor topics and of the published commands. A peer's QoS must be
/// compatible (a reliable reader does not match a best-effort writer) or nothing flows, and
/// DDS says nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QosSettings {
    /// Telemetry and sensors; default best effort, depth 5.
    pub sensor: TopicQos,
    /// Commands; default reliable, depth 10.
    pub command: TopicQos,
}

impl Default for QosSettings {
    fn default() -> Self {
        Self {
            sensor: TopicQos {
                reliability: Reliability::BestEffort,
                depth: 5,
            },
            command: TopicQos {
                reliability: Reliability::Reliable,
                depth: 10,
            },
        }
    }
}

/// The message layout of the robot's joint topics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointLayout {
    /// `rosi_interfaces/msg/RosiJointArray`, one `RosiJoint { node_id, joint_var }` a module.
    RosiJointArray,
}

/// How one raw joint maps into the project's conventions:
/// `project = sign * raw + offset` for angles, `project = sign * raw` for speeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMap {
    /// The robot's id of the joint (`RosiJoint::node_id`).
    pub node_id: i64,
    /// +1 or -1.
    pub sign: f64,
    /// Project angle at raw angle 0, rad (0 for wheels).
    pub offset: f64,
}

/// The joint mapping of the four flippers and the four wheels, indexed by module (0 is
/// module 1, front-right, and so on).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMaps {
    /// Message layout of the joint topics.
    pub layout: JointLayout,
    /// The flipper arms.
    pub flippers: [JointMap; 4],
    /// The wheels (tracks).
    pub wheels: [JointMap; 4],
}

/// A validated robot profile, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// DDS domain, node name, distribution.
    pub ros: RosSettings,
    /// The topics.
    pub topics: Topics,
    /// The QoS.
    pub qos: QosSettings,
    /// Raw joint <-> project convention.
    pub joints: JointMaps,
    /// Limits every outgoing command respects (project convention).
    pub limits: Limits,
    /// Age of telemetry or commands beyond which the driver sends zero speeds.
    pub watchdog_timeout: Duration,
    /// Where the bus stamps of the robot's messages come from (`[stamps] source`, default
    /// `auto`).
    pub stamps: StampPolicy,
}

/// The longest watchdog timeout a profile may set.
pub const MAX_WATCHDOG_TIMEOUT: Duration = Duration::from_millis(100);

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileFile {
    #[serde(default)]
    ros: RosSettings,
    #[serde(default)]
    topics: Topics,
    #[serde(default)]
    qos: QosSettings,
    joints: JointsFile,
    limits: LimitsFile,
    watchdog: WatchdogFile,
    #[serde(default)]
    stamps: StampsFile,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct StampsFile {
    #[serde(default)]
    source: StampPolicy,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JointsFile {
    layout: JointLayout,
    flipper: Vec<FlipperFile>,
    wheel: Vec<WheelFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FlipperFile {
    module: u8,
    node_id: i64,
    sign: i8,
    offset_deg: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WheelFile {
    module: u8,
    node_id: i64,
    sign: i8,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitsFile {
    flipper_lower_deg: f64,
    flipper_upper_deg: f64,
    flipper_speed_deg_s: f64,
    wheel_speed_rad_s: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WatchdogFile {
    timeout_ms: u64,
}

/// Rounding slack when comparing degree values with the model's radians.
const ANGLE_SLACK: f64 = 1e-9;

impl Profile {
    /// The shipped ROSI profile (`profiles/rosi.toml`).
    pub fn rosi() -> Result<Profile, ProfileError> {
        Self::from_toml_str(ROSI_PROFILE_TOML, "profiles/rosi.toml")
    }

    /// Reads and validates the profile file `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Profile, ProfileError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ProfileError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses and validates a profile; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Profile, ProfileError> {
        let file: ProfileFile = toml::from_str(text).map_err(|e| ProfileError::Parse {
            origin: origin.to_owned(),
            message: e.to_string(),
        })?;
        let invalid = |key: &str, reason: String| ProfileError::Invalid {
            origin: origin.to_owned(),
            key: key.to_owned(),
            reason,
        };
        validate_ros(&file, &invalid)?;
        let flippers = joint_maps(
            "joints.flipper",
            file.joints
                .flipper
                .iter()
                .map(|f| (f.module, f.node_id, f.sign, f.offset_deg)),
            &invalid,
        )?;
        let wheels = joint_maps(
            "joints.wheel",
            file.joints
                .wheel
                .iter()
                .map(|w| (w.module, w.node_id, w.sign, 0.0)),
            &invalid,
        )?;
        let limits = limits(&file.limits, &invalid)?;
        let timeout = Duration::from_millis(file.watchdog.timeout_ms);
        if timeout.is_zero() || timeout > MAX_WATCHDOG_TIMEOUT {
            return Err(invalid(
                "watchdog.timeout_ms",
                format!("must be 1 to {} ms", MAX_WATCHDOG_TIMEOUT.as_millis()),
            ));
        }
        Ok(Profile {
            ros: file.ros,
            topics: file.topics,
            qos: file.qos,
            joints: JointMaps {
                layout: file.joints.layout,
                flippers,
                wheels,
            },
            limits,
            watchdog_timeout: timeout,
            stamps: file.stamps.source,
        })
    }
}

fn validate_ros(
    file: &ProfileFile,
    invalid: &impl Fn(&str, String) -> ProfileError,
) -> Result<(), ProfileError> {
    // DDS maps domains to UDP ports; 232 is the largest id that fits.
    if file.ros.domain_id > 232 {
        return Err(invalid("ros.domain_id", "must be 0 to 232".into()));
    }
    if ros2_client::NodeName::new(&file.ros.namespace, &file.ros.node_name).is_err() {
        return Err(invalid(
            "ros.node_name",
            format!(
                "{:?} in namespace {:?} is not a valid ROS 2 node name",
                file.ros.node_name, file.ros.namespace
            ),
        ));
    }
    let t = &file.topics;
    for (key, name) in [
        ("topics.arms_joints_position", &t.arms_joints_position),
        (
            "topics.traction_joints_velocity",
            &t.traction_joints_velocity,
        ),
        ("topics.imu", &t.imu),
        ("topics.point_cloud", &t.point_cloud),
        ("topics.laser_scan", &t.laser_scan),
        ("topics.traction_speed", &t.traction_speed),
        ("topics.arms_speed", &t.arms_speed),
    ] {
        let valid = name.starts_with('/') && ros2_client::Name::parse(name).is_ok();
        if !valid {
            return Err(invalid(
                key,
                format!("{name:?} is not an absolute ROS 2 topic name"),
            ));
        }
    }
    for (key, qos) in [
        ("qos.sensor.depth", file.qos.sensor),
        ("qos.command.depth", file.qos.command),
    ] {
        if qos.depth == 0 {
            return Err(invalid(key, "must be at least 1".into()));
        }
    }
    Ok(())
}

/// The four joint maps of `key`, indexed by module; each module exactly once, distinct node
/// ids, sign +-1, offsets within a turn.
fn joint_maps(
    key: &str,
    entries: impl Iterator<Item = (u8, i64, i8, f64)>,
    invalid: &impl Fn(&str, String) -> ProfileError,
) -> Result<[JointMap; 4], ProfileError> {
    let mut maps: [Option<JointMap>; 4] = [None; 4];
    for (i, (module, node_id, sign, offset_deg)) in entries.enumerate() {
        let entry = format!("{key}[{i}]");
        let id = ModuleId::from_number(module).ok_or_else(|| {
            invalid(
                &format!("{entry}.module"),
                format!("{module} is not 1 to 4"),
            )
        })?;
        if sign != 1 && sign != -1 {
            return Err(invalid(
                &format!("{entry}.sign"),
                format!("{sign} is not 1 or -1"),
            ));
        }
        // A joint's zero lies within a turn of the project's; more is a unit or sign slip,
        // which would have put every reading outside the joint limits.
        if !(offset_deg.is_finite() && offset_deg.abs() <= 360.0) {
            return Err(invalid(
                &format!("{entry}.offset_deg"),
                format!("{offset_deg} is not within -360 to 360 deg"),
            ));
        }
        if maps.iter().flatten().any(|m| m.node_id == node_id) {
            return Err(invalid(
                &format!("{entry}.node_id"),
                format!("{node_id} is used twice"),
            ));
        }
        let slot = &mut maps[id.index()];
        if slot.is_some() {
            return Err(invalid(
                &format!("{entry}.module"),
                format!("module {module} is listed twice"),
            ));
        }
        *slot = Some(JointMap {
            node_id,
            sign: f64::from(sign),
            offset: offset_deg.to_radians(),
        });
    }
    let mut out = [JointMap {
        node_id: 0,
        sign: 1.0,
        offset: 0.0,
    }; 4];
    for (module, (slot, map)) in out.iter_mut().zip(maps).enumerate() {
        *slot =
            map.ok_or_else(|| invalid(key, format!("has no entry for module {}", module + 1)))?;
    }
    Ok(out)
}

/// The limits, checked to be ordered, positive and within the robot model.
fn limits(
    file: &LimitsFile,
    invalid: &impl Fn(&str, String) -> ProfileError,
) -> Result<Limits, ProfileError> {
    let model = RobotGeometry::rosi();
    let flipper = model.flipper_limits();
    let wheel_max = model
        .modules
        .iter()
        .map(|m| m.wheel_velocity_limit)
        .fold(f64::INFINITY, f64::min);
    let lower = file.flipper_lower_deg.to_radians();
    let upper = file.flipper_upper_deg.to_radians();
    let speed = file.flipper_speed_deg_s.to_radians();
    let wheel = file.wheel_speed_rad_s;
    let checks = [
        (
            "limits.flipper_lower_deg",
            lower,
            flipper.lower,
            flipper.upper,
            "deg",
        ),
        (
            "limits.flipper_upper_deg",
            upper,
            flipper.lower,
            flipper.upper,
            "deg",
        ),
        (
            "limits.flipper_speed_deg_s",
            speed,
            0.0,
            flipper.velocity,
            "deg/s",
        ),
        ("limits.wheel_speed_rad_s", wheel, 0.0, wheel_max, "rad/s"),
    ];
    for (key, value, min, max, unit) in checks {
        let (shown_min, shown_max) = match unit {
            "rad/s" => (min, max),
            _ => (min.to_degrees(), max.to_degrees()),
        };
        if !(value.is_finite() && value >= min - ANGLE_SLACK && value <= max + ANGLE_SLACK) {
            return Err(invalid(
                key,
                format!(
                    "must lie within the robot model's {shown_min:.4} .. {shown_max:.4} {unit}"
                ),
            ));
        }
    }
    if lower >= upper {
        return Err(invalid(
            "limits.flipper_lower_deg",
            "must be below limits.flipper_upper_deg".into(),
        ));
    }
    for (key, value) in [
        ("limits.flipper_speed_deg_s", speed),
        ("limits.wheel_speed_rad_s", wheel),
    ] {
        if value <= 0.0 {
            return Err(invalid(key, "must be positive".into()));
        }
    }
    Ok(Limits {
        flipper_lower: lower.max(flipper.lower),
        flipper_upper: upper.min(flipper.upper),
        flipper_speed: speed.min(flipper.velocity),
        wheel_speed: wheel.min(wheel_max),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(replace: &str, by: &str) -> Result<Profile, ProfileError> {
        assert!(ROSI_PROFILE_TOML.contains(replace), "{replace}");
        Profile::from_toml_str(&ROSI_PROFILE_TOML.replacen(replace, by, 1), "test")
    }

    fn error_text(result: Result<Profile, ProfileError>) -> String {
        result
            .expect_err("the profile should be rejected")
            .to_string()
    }

    #[test]
    fn the_shipped_profile_is_valid_and_matches_the_model() {
        let p = Profile::rosi().unwrap();
        let model = RobotGeometry::rosi().flipper_limits();
        assert!((p.limits.flipper_lower - model.lower).abs() < 1e-12);
        assert!((p.limits.flipper_upper - model.upper).abs() < 1e-12);
        assert!((p.limits.flipper_speed - model.velocity).abs() < 1e-12);
        assert_eq!(p.topics, Topics::default());
        assert_eq!(p.qos, QosSettings::default());
        assert_eq!(p.ros.distribution, Distribution::Jazzy);
        assert_eq!(p.watchdog_timeout, Duration::from_millis(100));
        for (i, map) in p.joints.flippers.iter().enumerate() {
            assert_eq!((map.node_id, map.sign), (i as i64 + 1, 1.0));
            // ROSI's raw 20 .. 160 deg are the model's -70 .. 70 deg.
            assert!((map.offset + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
            assert!((map.sign * 20f64.to_radians() + map.offset - model.lower).abs() < 1e-12);
        }
    }

    #[test]
    fn topics_qos_and_ros_settings_default() {
        let minimal: String = ROSI_PROFILE_TOML
            .split("[joints]")
            .nth(1)
            .map(|rest| format!("[joints]{rest}"))
            .unwrap();
        let p = Profile::from_toml_str(&minimal, "minimal").unwrap();
        assert_eq!(p.topics.arms_speed, "/rosi/actuation/rotationalArms_speed");
        assert_eq!(p.topics.point_cloud, "/velodyne_points");
        assert_eq!(p.qos.sensor.reliability, Reliability::BestEffort);
        assert_eq!(p.qos.command.reliability, Reliability::Reliable);
        assert_eq!(p.ros, RosSettings::default());
    }

    #[test]
    fn the_stamps_come_from_the_headers_unless_the_profile_says_reception() {
        assert_eq!(Profile::rosi().unwrap().stamps, StampPolicy::Auto);
        let p = with("source = \"auto\"", "source = \"reception\"").unwrap();
        assert_eq!(p.stamps, StampPolicy::Reception);
        // Without the section: the default.
        let no_section = ROSI_PROFILE_TOML.split("\n[stamps]").next().unwrap();
        let p = Profile::from_toml_str(no_section, "test").unwrap();
        assert_eq!(p.stamps, StampPolicy::Auto);
        let text = error_text(with("source = \"auto\"", "source = \"header\""));
        assert!(text.contains("unknown variant `header`"), "{text}");
    }

    #[test]
    fn signs_and_offsets_are_read_per_joint() {
        let p = with(
            "module = 3\nnode_id = 3\nsign = 1\noffset_deg = -90.0",
            "module = 3\nnode_id = 7\nsign = -1\noffset_deg = 90.0",
        )
        .unwrap();
        let m = p.joints.flippers[2];
        assert_eq!((m.node_id, m.sign), (7, -1.0));
        assert!((m.offset - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn unknown_keys_are_rejected_naming_the_key() {
        let text = error_text(with("[limits]\n", "[limits]\nflipper_sped_deg_s = 3.0\n"));
        assert!(text.contains("flipper_sped_deg_s"), "{text}");
        let text = error_text(with("[topics]\n", "[topics]\ncmd_vel = \"/cmd_vel\"\n"));
        assert!(text.contains("cmd_vel"), "{text}");
        let text = error_text(with("[ros]\n", "[ros]\ndomain = 3\n"));
        assert!(text.contains("domain"), "{text}");
    }

    #[test]
    fn missing_limits_are_rejected_naming_the_key() {
        let text = error_text(with("flipper_upper_deg = 70.0\n", ""));
        assert!(text.contains("flipper_upper_deg"), "{text}");
        let text = error_text(with("timeout_ms = 100\n", ""));
        assert!(text.contains("timeout_ms"), "{text}");
    }

    #[test]
    fn bad_values_are_rejected_naming_the_key() {
        let cases = [
            (
                "flipper_upper_deg = 70.0",
                "flipper_upper_deg = 75.0",
                "limits.flipper_upper_deg",
            ),
            (
                "flipper_lower_deg = -70.0",
                "flipper_lower_deg = -71.0",
                "limits.flipper_lower_deg",
            ),
            (
                "flipper_speed_deg_s = 30.0",
                "flipper_speed_deg_s = 0.0",
                "limits.flipper_speed_deg_s",
            ),
            (
                "wheel_speed_rad_s = 7.5529",
                "wheel_speed_rad_s = 20.0",
                "limits.wheel_speed_rad_s",
            ),
            (
                "timeout_ms = 100",
                "timeout_ms = 250",
                "watchdog.timeout_ms",
            ),
            ("domain_id = 0", "domain_id = 300", "ros.domain_id"),
            (
                "imu = \"/rosi/sensors/imu\"",
                "imu = \"rosi sensors\"",
                "topics.imu",
            ),
            (
                "module = 2\nnode_id = 2\nsign = 1\noffset",
                "module = 2\nnode_id = 2\nsign = 2\noffset",
                "joints.flipper[1].sign",
            ),
            (
                "module = 2\nnode_id = 2\nsign = 1\noffset",
                "module = 1\nnode_id = 2\nsign = 1\noffset",
                "joints.flipper[1].module",
            ),
            (
                "module = 4\nnode_id = 4\nsign = 1\n\n",
                "module = 4\nnode_id = 1\nsign = 1\n\n",
                "joints.wheel[3].node_id",
            ),
            (
                "module = 3\nnode_id = 3\nsign = 1\noffset_deg = -90.0",
                "module = 3\nnode_id = 3\nsign = 1\noffset_deg = -5156.6",
                "joints.flipper[2].offset_deg",
            ),
        ];
        for (from, to, key) in cases {
            let text = error_text(with(from, to));
            assert!(text.contains(&format!("`{key}`")), "{key}: {text}");
        }
    }

    #[test]
    fn a_missing_joint_is_rejected() {
        let text = error_text(with(
            "[[joints.wheel]]\nmodule = 4\nnode_id = 4\nsign = 1\n",
            "",
        ));
        assert!(
            text.contains("joints.wheel") && text.contains("module 4"),
            "{text}"
        );
    }

    #[test]
    fn the_build_knows_its_distribution() {
        let expected = if cfg!(feature = "jazzy") {
            Distribution::Jazzy
        } else {
            Distribution::Humble
        };
        assert_eq!(Distribution::compiled(), Some(expected));
    }
}
