//! The robot's telemetry in the bus conventions: what the bridge publishes for each message
//! the robot sends, without DDS or the bus. The bridge runs it on the messages it receives,
//! `rosi-cli replay` on those of a bag recorded from the robot's own topics.
//!
//! - flipper positions: a [`JointState`] with the latest track speeds and the wheel angles
//!   integrated from them ([`crate::wheel_angles`]); the flipper speeds, which ROSI does not
//!   report, stay zero;
//! - track speeds: kept for the next joint state, nothing published;
//! - IMU, point cloud, laser scan: their bus messages ([`crate::mapping`]).
//!
//! Each topic is stamped by its own [`Stamper`] ([`crate::stamp`]).

use crate::mapping::{self, MappingError};
use crate::msg::builtin_interfaces::Time;
use crate::msg::rosi_interfaces::RosiJointArray;
use crate::msg::sensor_msgs::{Imu, LaserScan, PointCloud2};
use crate::profile::JointMaps;
use crate::stamp::{Reception, StampPolicy, Stamped, Stamper};
use crate::wheel_angles::WheelAngles;
use rosi_bus::JointState;

/// The telemetry state of one robot ([module docs](self)).
#[derive(Debug, Clone)]
pub struct Telemetry {
    joints: JointMaps,
    state: JointState,
    wheel_angles: WheelAngles,
    arms: Stamper,
    traction: Stamper,
    imu: Stamper,
    cloud: Stamper,
    scan: Stamper,
}

impl Telemetry {
    /// No telemetry yet, for a robot with the profile's `joints`, stamped under `stamps`.
    pub fn new(joints: JointMaps, stamps: StampPolicy) -> Self {
        Self {
            joints,
            state: JointState::default(),
            wheel_angles: WheelAngles::default(),
            arms: Stamper::new(stamps),
            traction: Stamper::new(stamps),
            imu: Stamper::new(stamps),
            cloud: Stamper::new(stamps),
            scan: Stamper::new(stamps),
        }
    }

    /// Takes the track speeds of `msg`, received `at`, for the next joint state.
    pub fn traction(
        &mut self,
        msg: &RosiJointArray,
        at: Reception,
    ) -> Result<Stamped, MappingError> {
        let (speeds, stamped) = stamp_if(&mut self.traction, msg.header.stamp, at, |_| {
            mapping::speeds_from_raw(msg, &self.joints.wheels)
        })?;
        self.state.wheels.position = self.wheel_angles.update(stamped.stamp_ns, speeds);
        self.state.wheels.velocity = speeds;
        Ok(stamped)
    }

    /// The joint state of the flipper positions of `msg`, received `at`.
    pub fn arms(
        &mut self,
        msg: &RosiJointArray,
        at: Reception,
    ) -> Result<(JointState, Stamped), MappingError> {
        let (angles, stamped) = stamp_if(&mut self.arms, msg.header.stamp, at, |_| {
            mapping::angles_from_raw(msg, &self.joints.flippers)
        })?;
        self.state.flippers.position = angles;
        self.state.header = rosi_bus::Header::at(stamped.stamp_ns);
        Ok((self.state, stamped))
    }

    /// The bus IMU message of `msg`, received `at`.
    pub fn imu(
        &mut self,
        msg: &Imu,
        at: Reception,
    ) -> Result<(rosi_bus::Imu, Stamped), MappingError> {
        stamp_if(&mut self.imu, msg.header.stamp, at, |stamp| {
            mapping::imu_to_bus(msg, stamp)
        })
    }

    /// Writes the cloud of `msg`, received `at`, into `out`; returns the thinning
    /// ([`mapping::fill_point_cloud`]: one point in k kept).
    pub fn point_cloud(
        &mut self,
        msg: &PointCloud2,
        at: Reception,
        out: &mut rosi_bus::PointCloud,
    ) -> Result<(usize, Stamped), MappingError> {
        stamp_if(&mut self.cloud, msg.header.stamp, at, |stamp| {
            mapping::fill_point_cloud(msg, stamp, out)
        })
    }

    /// Writes the scan of `msg`, received `at`, into `out`; returns the thinning
    /// ([`mapping::fill_laser_scan`]: one beam in k kept).
    pub fn laser_scan(
        &mut self,
        msg: &LaserScan,
        at: Reception,
        out: &mut rosi_bus::LaserScan,
    ) -> Result<(usize, Stamped), MappingError> {
        stamp_if(&mut self.scan, msg.header.stamp, at, |stamp| {
            mapping::fill_laser_scan(msg, stamp, out)
        })
    }
}

/// Maps a message stamped `header`, received `at`, with `map` (given its bus stamp, ns), on
/// `stamper`'s stamps; a message `map` refuses leaves `stamper` as it was, so that it does
/// not count toward the decision of its topic's stamps.
fn stamp_if<T>(
    stamper: &mut Stamper,
    header: Time,
    at: Reception,
    map: impl FnOnce(u64) -> Result<T, MappingError>,
) -> Result<(T, Stamped), MappingError> {
    let mut trial = *stamper;
    let stamped = trial.stamp(header, at);
    let value = map(stamped.stamp_ns)?;
    *stamper = trial;
    Ok((value, stamped))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::std_msgs::Header;
    use crate::profile::Profile;
    use crate::stamp::StampSource;

    const MS: u64 = 1_000_000;
    /// The wall clock at monotonic 0, ns.
    const WALL: u64 = 1_798_156_800_000 * MS;

    fn at(monotonic_ms: u64) -> Reception {
        Reception {
            monotonic_ns: monotonic_ms * MS,
            wall_ns: WALL + monotonic_ms * MS,
        }
    }

    /// A header stamped at `monotonic_ms` on the wall clock.
    fn header(monotonic_ms: u64) -> Header {
        Header {
            stamp: Time::from_nanos(WALL + monotonic_ms * MS),
            frame_id: String::new(),
        }
    }

    #[test]
    fn joint_states_carry_the_flippers_and_the_wheels_integrated_at_their_stamps() {
        let profile = Profile::rosi().expect("shipped profile");
        let maps = profile.joints;
        let mut telemetry = Telemetry::new(profile.joints, StampPolicy::Auto);
        let flippers = [0.1, 0.2, 0.3, 0.4];
        // 40 Hz track speeds of 2 rad/s, each received 5 ms after its sample.
        for k in 0..=40 {
            let msg = mapping::speeds_to_raw([2.0; 4], &maps.wheels, header(k * 25));
            telemetry.traction(&msg, at(k * 25 + 5)).expect("speeds");
        }
        let msg = mapping::angles_to_raw(flippers, &maps.flippers, header(1_000));
        let (state, stamped) = telemetry.arms(&msg, at(1_003)).expect("angles");
        assert_eq!(state.header.stamp_ns, 1_000 * MS);
        assert_eq!(stamped.stamp_ns, 1_000 * MS);
        for (got, want) in state.flippers.position.iter().zip(flippers) {
            assert!((got - want).abs() < 1e-12, "{state:?}");
        }
        // One second at 2 rad/s, between the first and the last sample's stamps.
        for angle in state.wheels.position {
            assert!((angle - 2.0).abs() < 1e-9, "{state:?}");
        }
        assert_eq!(state.wheels.velocity, [2.0; 4]);
    }

    #[test]
    fn a_refused_message_does_not_decide_its_topics_stamps() {
        let mut telemetry =
            Telemetry::new(Profile::rosi().expect("profile").joints, StampPolicy::Auto);
        let good = rosi_bus::Imu {
            orientation: [0.0, 0.0, 0.0, 1.0],
            ..Default::default()
        };
        let mut msg = mapping::imu_from_bus(&good, header(100));
        msg.orientation_covariance[0] = -1.0;
        assert!(telemetry.imu(&msg, at(104)).is_err());
        assert_eq!(telemetry.imu.source(), StampSource::Undecided);
        msg.orientation_covariance[0] = 0.0;
        let (imu, stamped) = telemetry.imu(&msg, at(104)).expect("imu");
        assert_eq!(imu.header.stamp_ns, 100 * MS);
        assert!(stamped.decision.is_some());
        // A scan whose beams cannot be placed is refused the same way.
        let scan = LaserScan {
            header: header(200),
            angle_increment: f32::NAN,
            ranges: vec![1.0; 3],
            range_max: 10.0,
            ..Default::default()
        };
        let mut out = rosi_bus::LaserScan::default();
        assert!(telemetry.laser_scan(&scan, at(210), &mut out).is_err());
        assert_eq!(telemetry.scan.source(), StampSource::Undecided);
    }
}
