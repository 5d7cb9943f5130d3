//! The robot's side of the profile's ROS 2 interface: what ROSI publishes and what it
//! listens to, for a robot that is not ROSI itself (the simulator behind ROS 2, `rosi-cli sim
//! --ros2`, and the latency bench).
//!
//! [`RobotEndpoint`] is the mirror of the [`Bridge`](crate::Bridge): it publishes flipper
//! positions, track speeds, the IMU and the 2D laser's scans on the profile's telemetry
//! topics and subscribes to its command topics, with the same QoS and ROS 2 type names. It
//! takes and gives values in the project's conventions and goes through the inverse of the
//! profile's mapping ([`mapping::angles_to_raw`], [`mapping::speeds_to_raw`],
//! [`mapping::imu_from_bus`], [`mapping::laser_scan_from_bus`]; commands back with
//! [`mapping::speeds_from_raw`]), so what is on the wire is the raw robot convention the
//! driver expects.

use crate::bridge::{BridgeError, TopicStats, drain, publisher, qos, ros_node, subscription};
use crate::mapping;
use crate::msg::rosi_interfaces::RosiJointArray;
use crate::msg::sensor_msgs::{Imu, LaserScan};
use crate::msg::std_msgs::Header;
use crate::profile::Profile;
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::{Node, Publisher, Subscription};
use std::thread::JoinHandle;
use std::time::Duration;

/// The latest command of each stream taken by [`RobotEndpoint::take_commands`], in the
/// project's conventions (rad/s, module order); `None` where none arrived.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Commands {
    /// Flipper speeds, rad/s (positive pushes the tip toward the ground).
    pub flipper: Option<[f64; 4]>,
    /// Wheel speeds, rad/s (positive drives forward).
    pub traction: Option<[f64; 4]>,
}

/// Counters of the two command topics (malformed commands are dropped and counted).
#[derive(Debug, Default)]
pub struct CommandStats {
    /// `topics.arms_speed`.
    pub arms_speed: TopicStats,
    /// `topics.traction_speed`.
    pub traction_speed: TopicStats,
}

/// A ROS 2 node playing the robot of a profile; dropping it leaves the DDS domain.
pub struct RobotEndpoint {
    arms_out: Publisher<RosiJointArray>,
    traction_out: Publisher<RosiJointArray>,
    imu_out: Publisher<Imu>,
    scan_out: Publisher<LaserScan>,
    arms_in: Subscription<RosiJointArray>,
    traction_in: Subscription<RosiJointArray>,
    poll: Poll,
    events: Events,
    profile: Profile,
    stats: CommandStats,
    // Dropped in this order: the endpoints above, the node (which stops its spinner), then
    // the spinner's thread is joined.
    _node: Node,
    _spinner: Spinner,
}

/// Joins the spinner thread when dropped (after the node, which stops it).
struct Spinner(Option<JoinHandle<()>>);

impl Drop for Spinner {
    fn drop(&mut self) {
        if let Some(thread) = self.0.take() {
            let _ = thread.join();
        }
    }
}

impl std::fmt::Debug for RobotEndpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotEndpoint")
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

fn io_error(what: &str, e: std::io::Error) -> BridgeError {
    BridgeError::Thread(format!("{what}: {e}"))
}

impl RobotEndpoint {
    /// Joins the profile's DDS domain as the ROS 2 node `node_name` playing the robot.
    pub fn start(profile: &Profile, node_name: &str) -> Result<RobotEndpoint, BridgeError> {
        let (mut node, spinner) = ros_node(profile, node_name)?;
        let t = &profile.topics;
        let sensor = qos(profile.qos.sensor);
        let command = qos(profile.qos.command);
        let mut arms_in = subscription(&mut node, &t.arms_speed, &command)?;
        let mut traction_in = subscription(&mut node, &t.traction_speed, &command)?;
        let poll = Poll::new().map_err(|e| io_error("poll", e))?;
        poll.registry()
            .register(&mut arms_in, Token(0), Interest::READABLE)
            .map_err(|e| io_error("register", e))?;
        poll.registry()
            .register(&mut traction_in, Token(1), Interest::READABLE)
            .map_err(|e| io_error("register", e))?;
        Ok(RobotEndpoint {
            arms_out: publisher(&mut node, &t.arms_joints_position, &sensor)?,
            traction_out: publisher(&mut node, &t.traction_joints_velocity, &sensor)?,
            imu_out: publisher(&mut node, &t.imu, &sensor)?,
            scan_out: publisher(&mut node, &t.laser_scan, &sensor)?,
            arms_in,
            traction_in,
            poll,
            events: Events::with_capacity(8),
            profile: profile.clone(),
            stats: CommandStats::default(),
            _node: node,
            _spinner: Spinner(Some(spinner)),
        })
    }

    /// Publishes the flipper positions and the wheel speeds of `joints` (project convention)
    /// as the robot's raw joint arrays, stamped now.
    pub fn publish_joints(&self, joints: &rosi_bus::JointState) -> Result<(), BridgeError> {
        let maps = &self.profile.joints;
        let header = Header::now("");
        let arms = mapping::angles_to_raw(joints.flippers.position, &maps.flippers, header.clone());
        let wheels = mapping::speeds_to_raw(joints.wheels.velocity, &maps.wheels, header);
        self.arms_out
            .publish(arms)
            .map_err(|e| BridgeError::Ros(format!("publish flipper positions: {e:?}")))?;
        self.traction_out
            .publish(wheels)
            .map_err(|e| BridgeError::Ros(format!("publish track speeds: {e:?}")))
    }

    /// Publishes `imu` (IMU frame taken as base_link) on the IMU topic, stamped now.
    pub fn publish_imu(&self, imu: &rosi_bus::Imu) -> Result<(), BridgeError> {
        self.imu_out
            .publish(mapping::imu_from_bus(imu, Header::now("")))
            .map_err(|e| BridgeError::Ros(format!("publish IMU: {e:?}")))
    }

    /// Publishes the 2D laser's `scan` on the laser topic (frame `laser_link`), stamped now.
    pub fn publish_scan(&self, scan: &rosi_bus::LaserScan) -> Result<(), BridgeError> {
        self.scan_out
            .publish(mapping::laser_scan_from_bus(
                scan,
                Header::now("laser_link"),
            ))
            .map_err(|e| BridgeError::Ros(format!("publish laser scan: {e:?}")))
    }

    /// Takes every command that arrived since the last call and returns the latest of each
    /// stream in the project's conventions. A command that does not decode or does not fit
    /// the profile is counted ([`stats`](Self::stats)) and dropped with a log line naming
    /// the topic.
    pub fn take_commands(&mut self) -> Commands {
        let (t, maps) = (&self.profile.topics, &self.profile.joints);
        let mut latest = Commands::default();
        drain(
            &self.arms_in,
            &t.arms_speed,
            &self.stats.arms_speed,
            |msg| {
                latest.flipper = Some(mapping::speeds_from_raw(&msg, &maps.flippers)?);
                Ok::<(), mapping::MappingError>(())
            },
        );
        drain(
            &self.traction_in,
            &t.traction_speed,
            &self.stats.traction_speed,
            |msg| {
                latest.traction = Some(mapping::speeds_from_raw(&msg, &maps.wheels)?);
                Ok::<(), mapping::MappingError>(())
            },
        );
        latest
    }

    /// Blocks until a command arrives or `timeout` passes (take them with
    /// [`take_commands`](Self::take_commands), which must have drained the topics before:
    /// the wake-ups are edge triggered).
    pub fn wait(&mut self, timeout: Duration) -> Result<(), BridgeError> {
        match self.poll.poll(&mut self.events, Some(timeout)) {
            Err(e) if e.kind() != std::io::ErrorKind::Interrupted => Err(io_error("poll", e)),
            _ => Ok(()),
        }
    }

    /// The counters of the command topics.
    pub fn stats(&self) -> &CommandStats {
        &self.stats
    }
}
