//! Bags recorded from a robot's own topics (`ros2 bag record` of its telemetry and sensors
//! on the robot), read through its profile as the bridge reads them live.
//!
//! A bag is a robot's when it holds the profile's flipper-position topic (as
//! `rosi_interfaces/msg/RosiJointArray`) and no bus `/joint_states`. Each message on the
//! profile's telemetry and sensor topics then goes through the bridge's own core,
//! [`Telemetry`], as if received at its log time (rosbag2 logs a message when it receives it,
//! on the wall clock, the headers' clock): the flipper positions become joint states with
//! the wheel angles integrated from the track speeds, the IMU, clouds and scans their bus
//! messages, each stamped by its header where that is on the wall clock
//! ([`rosi_driver::stamp`]). A message that the bridge would drop (it does not decode, or
//! does not fit the profile) is dropped and counted, the reason of the first one kept for the
//! report. The bag's bus topics that are not the profile's (the ground truth) are replayed
//! as in any bag.

use super::{Inputs, ReplayError};
use rosi_bag::{BagMessage, BagTopic, ChannelInfo, check_channel};
use rosi_bus::{BusError, JointState, LaserScan, PointCloud};
use rosi_driver::MappingError;
use rosi_driver::msg::rosi_interfaces::RosiJointArray;
use rosi_driver::msg::{self, CdrError, RosMessage, sensor_msgs};
use rosi_driver::profile::Profile;
use rosi_driver::stamp::Reception;
use rosi_driver::telemetry::Telemetry;
use serde::de::DeserializeOwned;
use std::collections::BTreeMap;

/// A telemetry or sensor topic of the robot's profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(super) enum RobotTopic {
    /// The flipper positions.
    Arms,
    /// The track speeds.
    Traction,
    /// The IMU.
    Imu,
    /// The VLP-16's point clouds.
    PointCloud,
    /// The 2D laser's scans.
    LaserScan,
}

impl RobotTopic {
    /// Every topic, in this order.
    const ALL: [Self; 5] = [
        Self::Arms,
        Self::Traction,
        Self::Imu,
        Self::PointCloud,
        Self::LaserScan,
    ];

    /// The bus input (its bag topic) that this topic's messages become; the track speeds go
    /// into the joint states.
    pub(super) fn bus_topic(self) -> &'static str {
        match self {
            Self::Arms | Self::Traction => JointState::ROS_TOPIC,
            Self::Imu => rosi_bus::Imu::ROS_TOPIC,
            Self::PointCloud => PointCloud::ROS_TOPIC,
            Self::LaserScan => LaserScan::ROS_TOPIC,
        }
    }

    /// Whether `channel` carries this topic's ROS 2 type.
    fn carries(self, channel: &ChannelInfo) -> bool {
        match self {
            Self::Arms | Self::Traction => check_channel::<RosiJointArray>(channel),
            Self::Imu => check_channel::<sensor_msgs::Imu>(channel),
            Self::PointCloud => check_channel::<sensor_msgs::PointCloud2>(channel),
            Self::LaserScan => check_channel::<sensor_msgs::LaserScan>(channel),
        }
        .is_ok()
    }
}

/// The topics of a robot's profile.
#[derive(Debug, Clone)]
pub(super) struct RobotTopics {
    profile: Profile,
}

impl RobotTopics {
    /// The topics of `profile`.
    pub(super) fn of(profile: Profile) -> Self {
        Self { profile }
    }

    /// The profile's name of `topic`.
    pub(super) fn name(&self, topic: RobotTopic) -> &str {
        let t = &self.profile.topics;
        match topic {
            RobotTopic::Arms => &t.arms_joints_position,
            RobotTopic::Traction => &t.traction_joints_velocity,
            RobotTopic::Imu => &t.imu,
            RobotTopic::PointCloud => &t.point_cloud,
            RobotTopic::LaserScan => &t.laser_scan,
        }
    }

    /// The profile's topic that `channel` is, if it carries that topic's type.
    pub(super) fn topic(&self, channel: &ChannelInfo) -> Option<RobotTopic> {
        RobotTopic::ALL
            .into_iter()
            .find(|&topic| self.name(topic) == channel.topic)
            .filter(|topic| topic.carries(channel))
    }

    /// Whether `name` is one of the profile's topics (whatever the type).
    pub(super) fn is_profile_topic(&self, name: &str) -> bool {
        RobotTopic::ALL
            .into_iter()
            .any(|topic| self.name(topic) == name)
    }
}

/// The messages of one topic that were dropped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Dropped {
    /// How many.
    pub count: u64,
    /// Why the first was.
    pub first_reason: String,
}

/// Why a robot message is not published.
enum NotPublished {
    /// The bridge would drop it.
    Dropped(String),
    /// The replay failed.
    Failed(ReplayError),
}

impl From<MappingError> for NotPublished {
    fn from(e: MappingError) -> Self {
        Self::Dropped(e.to_string())
    }
}

impl From<CdrError> for NotPublished {
    fn from(e: CdrError) -> Self {
        Self::Dropped(format!("does not decode: {e}"))
    }
}

impl From<BusError> for NotPublished {
    fn from(e: BusError) -> Self {
        Self::Failed(ReplayError::Bus(e))
    }
}

/// The robot's messages of a bag on their way to the bus.
pub(super) struct RobotInputs {
    telemetry: Telemetry,
    /// The messages dropped, per profile topic.
    pub(super) dropped: BTreeMap<String, Dropped>,
}

impl RobotInputs {
    /// No message yet, for the robot of `topics`.
    pub(super) fn new(topics: &RobotTopics) -> Self {
        Self {
            telemetry: Telemetry::new(topics.profile.joints, topics.profile.stamps),
            dropped: BTreeMap::new(),
        }
    }

    /// Publishes what the robot's message `msg` on `topic` becomes (nothing for track
    /// speeds), its stamp rebased by `offset` ns, with `inputs`; counts it as dropped where the
    /// bridge would drop it.
    pub(super) fn publish(
        &mut self,
        topic: RobotTopic,
        msg: &BagMessage,
        offset: u64,
        inputs: &mut Inputs,
    ) -> Result<(), ReplayError> {
        let at = Reception {
            monotonic_ns: msg.log_time,
            wall_ns: msg.log_time,
        };
        let rebase = |stamp: &mut u64| *stamp = stamp.saturating_sub(offset);
        let telemetry = &mut self.telemetry;
        let result = (|| -> Result<(), NotPublished> {
            match topic {
                RobotTopic::Traction => {
                    telemetry.traction(&decode(msg)?, at)?;
                    return Ok(());
                }
                RobotTopic::Arms => {
                    let (mut state, _) = telemetry.arms(&decode(msg)?, at)?;
                    rebase(&mut state.header.stamp_ns);
                    inputs.joints.publish(&state)?;
                }
                RobotTopic::Imu => {
                    let (mut imu, _) = telemetry.imu(&decode(msg)?, at)?;
                    rebase(&mut imu.header.stamp_ns);
                    inputs.imu.publish(&imu)?;
                }
                RobotTopic::PointCloud => {
                    let cloud: sensor_msgs::PointCloud2 = decode(msg)?;
                    let mut loan = inputs.cloud.loan()?;
                    telemetry.point_cloud(&cloud, at, &mut loan)?;
                    rebase(&mut loan.header.stamp_ns);
                    loan.send()?;
                }
                RobotTopic::LaserScan => {
                    let scan: sensor_msgs::LaserScan = decode(msg)?;
                    let mut loan = inputs.scan.loan()?;
                    telemetry.laser_scan(&scan, at, &mut loan)?;
                    rebase(&mut loan.header.stamp_ns);
                    loan.send()?;
                }
            }
            *inputs.published.entry(topic.bus_topic()).or_default() += 1;
            Ok(())
        })();
        match result {
            Ok(()) => Ok(()),
            Err(NotPublished::Failed(e)) => Err(e),
            Err(NotPublished::Dropped(reason)) => {
                self.dropped
                    .entry(msg.channel.topic.clone())
                    .and_modify(|d| d.count += 1)
                    .or_insert(Dropped {
                        count: 1,
                        first_reason: format!("message {}: {reason}", msg.sequence),
                    });
                Ok(())
            }
        }
    }
}

/// The ROS 2 message of `msg`.
fn decode<T: RosMessage + DeserializeOwned>(msg: &BagMessage) -> Result<T, CdrError> {
    msg::decode(&msg.data)
}
