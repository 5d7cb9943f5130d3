//! ROS 2 message definitions, field for field as their `.msg` files, with serde and the CDR
//! encoding that ros2-client (RustDDS) and every other ROS 2 middleware put on the wire.
//!
//! Each type implements [`RosMessage`]: its [`MsgDefinition`] carries the package, the type
//! name, the `.msg` text and the definitions it depends on, from which come the DDS type name
//! ([`MsgDefinition::dds_type_name`], for example `sensor_msgs::msg::dds_::Imu_`) and the
//! `ros2msg` schema text of an MCAP channel ([`MsgDefinition::schema_text`]).
//!
//! Field names and units are those of ROS (REP 103 frames, SI units); the mapping into the
//! project's conventions is [`crate::mapping`]'s job.

mod cdr;
mod fixed;

pub mod builtin_interfaces;
pub mod geometry_msgs;
pub mod nav_msgs;
pub mod rosi_interfaces;
pub mod sensor_msgs;
pub mod std_msgs;

pub use cdr::{CdrError, decode, encode};

use serde::{Serialize, de::DeserializeOwned};

/// The definition of a ROS 2 message type: its name, `.msg` text and dependencies.
#[derive(Debug)]
pub struct MsgDefinition {
    /// The ROS package, for example `sensor_msgs`.
    pub package: &'static str,
    /// The type name, for example `Imu`.
    pub name: &'static str,
    /// The `.msg` text: one field or constant a line.
    pub text: &'static str,
    /// The message types its fields use directly.
    pub dependencies: &'static [&'static MsgDefinition],
}

impl MsgDefinition {
    /// The full ROS 2 name, for example `sensor_msgs/msg/Imu`.
    pub fn full_name(&self) -> String {
        format!("{}/msg/{}", self.package, self.name)
    }

    /// The name DDS sees, for example `sensor_msgs::msg::dds_::Imu_` (the rosidl mapping).
    pub fn dds_type_name(&self) -> String {
        format!("{}::msg::dds_::{}_", self.package, self.name)
    }

    /// The `ros2msg` schema of an MCAP channel: this type's text followed, for each type it
    /// depends on (directly or not, each once), by a line of 80 `=`, a line
    /// `MSG: pkg/msg/Type` and that type's text.
    pub fn schema_text(&self) -> String {
        let mut order: Vec<&MsgDefinition> = Vec::new();
        self.collect_dependencies(&mut order);
        let mut text = self.text.to_owned();
        for dep in order {
            text.push_str(&"=".repeat(80));
            text.push_str(&format!("\nMSG: {}\n", dep.full_name()));
            text.push_str(dep.text);
        }
        text
    }

    /// Appends the transitive dependencies, depth first, skipping those already listed.
    fn collect_dependencies<'a>(&'a self, order: &mut Vec<&'a MsgDefinition>) {
        for &dep in self.dependencies {
            if !order
                .iter()
                .any(|d| d.package == dep.package && d.name == dep.name)
            {
                order.push(dep);
                dep.collect_dependencies(order);
            }
        }
    }
}

/// A ROS 2 message type.
pub trait RosMessage: Serialize + DeserializeOwned {
    /// Its definition.
    const DEFINITION: &'static MsgDefinition;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::nav_msgs::Odometry;
    use crate::msg::rosi_interfaces::RosiJointArray;

    #[test]
    fn dds_type_names_follow_rosidl() {
        assert_eq!(
            RosiJointArray::DEFINITION.dds_type_name(),
            "rosi_interfaces::msg::dds_::RosiJointArray_"
        );
        assert_eq!(
            RosiJointArray::DEFINITION.full_name(),
            "rosi_interfaces/msg/RosiJointArray"
        );
    }

    #[test]
    fn schema_lists_each_transitive_dependency_once() {
        let text = Odometry::DEFINITION.schema_text();
        assert!(text.starts_with(Odometry::DEFINITION.text));
        for dep in [
            "std_msgs/msg/Header",
            "builtin_interfaces/msg/Time",
            "geometry_msgs/msg/PoseWithCovariance",
            "geometry_msgs/msg/Pose",
            "geometry_msgs/msg/Point",
            "geometry_msgs/msg/Quaternion",
            "geometry_msgs/msg/TwistWithCovariance",
            "geometry_msgs/msg/Twist",
            "geometry_msgs/msg/Vector3",
        ] {
            let line = format!("\nMSG: {dep}\n");
            assert_eq!(text.matches(&line).count(), 1, "{dep}");
        }
        let separator = format!("{}\nMSG: ", "=".repeat(80));
        assert_eq!(text.matches(&separator).count(), 9);
    }
}
