//! The 3D odometry node: [`Odometry3d`] on the bus.
//!
//! It subscribes to `PointCloud` (one VLP-16 revolution per message, points in the sensor
//! frame at their own firing time, `time_offset_ns` after the stamp), `Imu` and `JointState`,
//! and publishes one `rosi_bus::Odometry` per revolution it could register.
//!
//! Frames: the output pose is `base_link` in the `odom` frame, which is `base_link` at the
//! middle of the first revolution; the twist is `base_link`'s (linear m/s of its origin and
//! angular rad/s, both in `base_link`). The stamp is the middle of the revolution, ns. The IMU's
//! orientation, interpolated at the middle of each revolution, gives the rotation prior of the
//! registration (the constant-velocity prior is used when the IMU does not cover that time).
//! The wheels' forward speed (the skid-steer model), integrated between the middles of two
//! revolutions along `base_link`'s x axis turned by half the IMU's rotation, gives the
//! translation prior; directions the scene leaves free (along a rail, over a bare floor) are
//! kept at these measurements (see [`crate::icp3d`]).
//!
//! Two layers:
//! - [`OdometryCore`] converts messages and frames around [`Odometry3d`]; no bus, no I/O.
//! - [`OdometryNode`] owns the bus ports. [`OdometryNode::step`] handles whatever is queued
//!   (for any loop); [`OdometryNode::run_lock_step`] takes part in the simulation clock as
//!   [`ODOMETRY_NODE`]; [`OdometryNode::run_free`] runs against the wall clock (the robot, a
//!   bag) until asked to stop.
//!
//! ```no_run
//! use rosi_bus::{Bus, unique_prefix};
//! use rosi_kinematics::RobotGeometry;
//! use rosi_odom::node::{OdometryNode, OdometryNodeConfig};
//! use std::time::Duration;
//!
//! let bus = Bus::open(&unique_prefix("doc"), "odometry")?;
//! let config = OdometryNodeConfig::for_geometry(&RobotGeometry::rosi());
//! let node = OdometryNode::new(&bus, config)?;
//! let stop = std::sync::atomic::AtomicBool::new(false);
//! let log = node.run_free(&stop, Duration::from_millis(100))?;
//! println!("{} revolutions, {} estimates", log.revolutions, log.estimates);
//! # Ok::<(), rosi_bus::BusError>(())
//! ```

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use nalgebra::{Point3, Rotation3, UnitQuaternion, Vector3};
use rosi_bus::{
    Bus, BusError, Clock, ClockParticipant, Header, Imu, JointState, PointCloud, PoseMsg,
    Publisher, Subscriber, TwistMsg, Waitable, Waiter,
};
use rosi_kinematics::{Pose, RobotGeometry, SideSpeeds, SkidSteer, Twist};

use crate::history::History;
use crate::odom3d::{
    LidarPoint, MeasuredMotion, NoEstimate3, Odometry3d, Odometry3dConfig, ScanStats,
};
use crate::trajectory::Trajectory;
use crate::wheel::ForwardSpeeds;

/// The lock-step participant name of the odometry node.
pub const ODOMETRY_NODE: &str = "odometry";

/// IMU orientations older than this before the newest are forgotten, ns.
const IMU_HISTORY_NS: u64 = 2_000_000_000;
/// A revolution's middle at most this after the newest IMU reading (or before the oldest)
/// still takes that reading's orientation (the IMU and the LiDAR are not sampled together), ns.
const IMU_HOLD_NS: u64 = 50_000_000;
/// The same for the wheel speeds, ns: the encoders publish at 20 Hz.
const WHEEL_HOLD_NS: u64 = 100_000_000;

/// What the node needs to know about the robot, and the odometry's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct OdometryNodeConfig {
    /// Pose of the LiDAR frame in `base_link`.
    pub lidar_mount: Pose,
    /// Pose of the IMU frame in `base_link` (only its rotation is used).
    pub imu_mount: Pose,
    /// Use the IMU's rotation as the registration prior.
    pub use_imu: bool,
    /// The wheels' model; `None` leaves the wheel speeds out of the prior (scan matching
    /// alone, a degenerate scene then gives no estimate).
    pub wheels: Option<SkidSteer>,
    /// The odometry's parameters.
    pub odometry: Odometry3dConfig,
}

impl OdometryNodeConfig {
    /// The sensor mounts of `geometry` (its URDF), the IMU and wheel priors on, default
    /// parameters.
    pub fn for_geometry(geometry: &RobotGeometry) -> Self {
        Self {
            lidar_mount: geometry.sensors.lidar,
            imu_mount: geometry.sensors.imu,
            use_imu: true,
            wheels: Some(SkidSteer::from_geometry(geometry)),
            odometry: Odometry3dConfig::default(),
        }
    }
}

/// One revolution's estimate, for `base_link`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseEstimate {
    /// Middle of the revolution, ns.
    pub stamp_ns: u64,
    /// `base_link` in the `odom` frame.
    pub pose: Pose,
    /// `base_link`'s twist, in `base_link` (m/s, rad/s).
    pub twist: Twist,
    /// The factor the odometry applied to the wheel translation ([`crate::wheel_scale`]; 1
    /// without calibration).
    pub wheel_scale: f64,
    /// What the odometry did with the revolution.
    pub stats: ScanStats,
}

impl BaseEstimate {
    /// The bus message (its `seq` is set by the publisher).
    pub fn to_message(&self) -> rosi_bus::Odometry {
        rosi_bus::Odometry {
            header: Header::at(self.stamp_ns),
            pose: PoseMsg::from(&self.pose),
            twist: TwistMsg::from(&self.twist),
        }
    }
}

/// [`Odometry3d`] between bus messages and `base_link`: no bus, no I/O.
#[derive(Debug, Clone)]
pub struct OdometryCore {
    odometry: Odometry3d,
    lidar_mount: Pose,
    /// Rotation of the LiDAR frame in the IMU frame.
    imu_to_lidar: Rotation3<f64>,
    use_imu: bool,
    /// (stamp ns, orientation of the IMU frame in the world), oldest first.
    imu: History<UnitQuaternion<f64>>,
    /// The LiDAR's world orientation (from the IMU) at the middle of the last revolution.
    last_lidar_attitude: Option<Rotation3<f64>>,
    wheels: Option<SkidSteer>,
    forward_speeds: ForwardSpeeds,
    /// Middle of the last accepted revolution, ns.
    last_mid_ns: Option<u64>,
    points: Vec<LidarPoint>,
}

impl OdometryCore {
    /// A core with `config`.
    pub fn new(config: OdometryNodeConfig) -> Self {
        Self {
            odometry: Odometry3d::new(config.odometry),
            lidar_mount: config.lidar_mount,
            imu_to_lidar: config.imu_mount.rotation.inverse() * config.lidar_mount.rotation,
            use_imu: config.use_imu,
            imu: History::new(IMU_HISTORY_NS),
            last_lidar_attitude: None,
            wheels: config.wheels,
            forward_speeds: ForwardSpeeds::new(WHEEL_HOLD_NS),
            last_mid_ns: None,
            points: Vec::new(),
        }
    }

    /// Records the wheels' forward speed of a joint state (ignored without a wheel model, when
    /// never received, `seq == 0`, or not later than the previous one).
    pub fn add_joint_state(&mut self, joints: &JointState) {
        let Some(drive) = self.wheels else { return };
        if joints.header.seq == 0 {
            return;
        }
        let sides = SideSpeeds::from_modules(joints.wheels.velocity);
        let (speed, _) = drive.body_velocity(sides);
        self.forward_speeds.push(joints.header.stamp_ns, speed);
    }

    /// The LiDAR's motion from the middle of the last accepted revolution to `mid_ns` as the
    /// IMU (`rotation`, LiDAR frame) and the wheels measured it.
    fn measured_motion(&self, mid_ns: u64, rotation: Option<Rotation3<f64>>) -> MeasuredMotion {
        let distance = self
            .last_mid_ns
            .and_then(|from| self.forward_speeds.distance(from, mid_ns));
        let translation = distance.map(|d| {
            // The base moves along its x axis turned by half its rotation (a chord of the arc);
            // the LiDAR's step is the base's step seen through the mount.
            let m = &self.lidar_mount;
            let base_rotation = rotation
                .map(|r| m.rotation * r * m.rotation.inverse())
                .unwrap_or_else(Rotation3::identity);
            let half = base_rotation.powf(0.5);
            let base_step = Pose::new(half * Vector3::new(d, 0.0, 0.0), base_rotation);
            m.inverse().compose(&base_step).compose(m).translation
        });
        MeasuredMotion {
            rotation,
            translation,
        }
    }

    /// Records an IMU reading. Readings never received (`seq == 0`), with a non-finite or zero
    /// quaternion, or not later than the previous one are ignored.
    pub fn add_imu(&mut self, imu: &Imu) {
        let [x, y, z, w] = imu.orientation;
        let stamp = imu.header.stamp_ns;
        if imu.header.seq == 0 {
            return;
        }
        let Some(q) = UnitQuaternion::try_new(nalgebra::Quaternion::new(w, x, y, z), 1e-9) else {
            return;
        };
        if q.coords.iter().all(|c| c.is_finite()) {
            self.imu.push(stamp, q);
        }
    }

    /// The IMU frame's world orientation at `stamp_ns`, slerped between the neighbouring
    /// readings, or the nearest reading up to the hold before the first or after the last;
    /// `None` if the readings do not cover it.
    fn imu_attitude(&self, stamp_ns: u64) -> Option<UnitQuaternion<f64>> {
        let imu = self.imu.samples();
        let k = imu.partition_point(|&(t, _)| t < stamp_ns);
        match (k.checked_sub(1).map(|i| imu[i]), imu.get(k)) {
            (_, Some(&(t, q))) if t == stamp_ns => Some(q),
            (Some((ta, qa)), Some(&(tb, qb))) => {
                let s = (stamp_ns - ta) as f64 / (tb - ta) as f64;
                Some(qa.try_slerp(&qb, s, 1e-12).unwrap_or(qa))
            }
            (Some((ta, qa)), None) if stamp_ns - ta <= IMU_HOLD_NS => Some(qa),
            (None, Some(&(tb, qb))) if tb - stamp_ns <= IMU_HOLD_NS => Some(qb),
            _ => None,
        }
    }

    /// Processes one revolution. The odometry's state is unchanged when it gives no estimate
    /// (too few valid points, a stamp not after the last one, a failed registration).
    pub fn process(&mut self, cloud: &PointCloud) -> Result<BaseEstimate, NoEstimate3> {
        self.points.clear();
        self.points
            .extend(cloud.points().iter().map(|p| LidarPoint {
                position: Point3::from(p.position),
                time: (f64::from(p.time_offset_ns) * 1e-9) as f32,
                ring: p.ring,
            }));
        let stamp_ns = cloud.header.stamp_ns;
        // The middle of the revolution, as the core defines it.
        let (lo, hi) = cloud.points().iter().fold((u32::MAX, 0), |(lo, hi), p| {
            (lo.min(p.time_offset_ns), hi.max(p.time_offset_ns))
        });
        let mid_ns = stamp_ns
            + if lo <= hi {
                u64::from(lo + (hi - lo) / 2)
            } else {
                0
            };
        let attitude = self
            .use_imu
            .then(|| self.imu_attitude(mid_ns))
            .flatten()
            .map(|q| q.to_rotation_matrix() * self.imu_to_lidar);
        let rotation = match (self.last_lidar_attitude, attitude) {
            (Some(a), Some(b)) => Some(a.inverse() * b),
            _ => None,
        };
        let measured = self.measured_motion(mid_ns, rotation);
        let estimate = self
            .odometry
            .process(stamp_ns as f64 * 1e-9, &self.points, measured)?;
        self.last_lidar_attitude = attitude;
        self.last_mid_ns = Some(mid_ns);

        let m = &self.lidar_mount;
        let pose = m.compose(&estimate.pose).compose(&m.inverse());
        let angular = m.rotation * estimate.twist.angular;
        let linear = m.rotation * estimate.twist.linear - angular.cross(&m.translation);
        Ok(BaseEstimate {
            stamp_ns: mid_ns,
            pose,
            twist: Twist::new(linear, angular),
            wheel_scale: estimate.wheel_scale,
            stats: estimate.stats,
        })
    }
}

/// What the node did over its run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OdometryLog {
    /// The estimated trajectory: `base_link` in `odom`, time in s.
    pub trajectory: Trajectory,
    /// Revolutions received.
    pub revolutions: u64,
    /// Revolutions that gave an estimate.
    pub estimates: u64,
    /// Non-finite points dropped, over all revolutions.
    pub non_finite_points: u64,
    /// The revolutions without an estimate: (cloud stamp ns, why), oldest first.
    pub failures: Vec<(u64, NoEstimate3)>,
    /// The wheel scale of the last estimate (`None` before the first).
    pub wheel_scale: Option<f64>,
}

/// The odometry node: [`OdometryCore`] with its bus ports.
#[derive(Debug)]
pub struct OdometryNode {
    core: OdometryCore,
    clouds: Subscriber<PointCloud>,
    imu: Subscriber<Imu>,
    joints: Subscriber<JointState>,
    out: Publisher<rosi_bus::Odometry>,
    log: OdometryLog,
}

impl OdometryNode {
    /// Opens the node's ports on `bus`.
    pub fn new(bus: &Bus, config: OdometryNodeConfig) -> Result<Self, BusError> {
        Ok(Self {
            core: OdometryCore::new(config),
            clouds: bus.subscriber()?,
            imu: bus.subscriber()?,
            joints: bus.subscriber()?,
            out: bus.publisher()?,
            log: OdometryLog::default(),
        })
    }

    /// The log so far.
    pub fn log(&self) -> &OdometryLog {
        &self.log
    }

    /// Handles everything queued: first every IMU reading and joint state, then every
    /// revolution in order, publishing an `Odometry` for each estimate. Returns the estimates
    /// published.
    pub fn step(&mut self) -> Result<Vec<BaseEstimate>, BusError> {
        while let Some(imu) = self.imu.receive()? {
            self.core.add_imu(&imu);
        }
        while let Some(joints) = self.joints.receive()? {
            self.core.add_joint_state(&joints);
        }
        let mut published = Vec::new();
        while let Some(cloud) = self.clouds.receive()? {
            self.log.revolutions += 1;
            match self.core.process(&cloud) {
                Ok(e) => {
                    self.log.estimates += 1;
                    self.log.non_finite_points += e.stats.non_finite as u64;
                    self.log.trajectory.push(e.stamp_ns as f64 * 1e-9, e.pose);
                    self.log.wheel_scale = Some(e.wheel_scale);
                    self.out.publish(&e.to_message())?;
                    published.push(e);
                }
                Err(why) => {
                    if let NoEstimate3::TooFewPoints { non_finite, .. } = why {
                        self.log.non_finite_points += non_finite as u64;
                    }
                    self.log.failures.push((cloud.header.stamp_ns, why));
                }
            }
        }
        Ok(published)
    }

    /// Takes part in the lock-step clock of `bus` as [`ODOMETRY_NODE`] until the clock owner
    /// goes away: each tick, [`step`](Self::step), then `each_tick` (for example to record
    /// something else for the same tick), then the acknowledgement. Create the ports
    /// `each_tick` reads before calling this (the first tick's data is sent once every
    /// participant joined). Returns the log.
    pub fn run_lock_step(
        mut self,
        bus: &Bus,
        timeout: Duration,
        mut each_tick: impl FnMut(&Clock) -> Result<(), BusError>,
    ) -> Result<OdometryLog, BusError> {
        let mut clock = ClockParticipant::join(bus, ODOMETRY_NODE, timeout)?;
        loop {
            let tick = match clock.next_tick() {
                Ok(tick) => tick,
                Err(BusError::Gone { .. }) => return Ok(self.log),
                Err(e) => return Err(e),
            };
            self.step()?;
            each_tick(&tick)?;
            clock.ack(&tick)?;
        }
    }

    /// Runs against the wall clock: waits for IMU readings, joint states or revolutions (checking `stop` at
    /// least every `poll`) and handles them as they come, until `stop` is set. Returns the log.
    pub fn run_free(mut self, stop: &AtomicBool, poll: Duration) -> Result<OdometryLog, BusError> {
        let waiter = Waiter::new()?;
        while !stop.load(Ordering::Relaxed) {
            let sources: [&dyn Waitable; 3] = [&self.imu, &self.joints, &self.clouds];
            if !waiter.wait(&sources, poll)?.is_empty() {
                self.step()?;
            }
        }
        Ok(self.log)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn imu_at(stamp_ns: u64, seq: u64, yaw: f64) -> Imu {
        let q = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
        Imu {
            header: Header { stamp_ns, seq },
            orientation: [q.i, q.j, q.k, q.w],
            ..Imu::default()
        }
    }

    #[test]
    fn imu_attitude_is_interpolated_and_bad_readings_are_ignored() {
        let mut core = OdometryCore::new(OdometryNodeConfig::for_geometry(&RobotGeometry::rosi()));
        core.add_imu(&imu_at(0, 1, 0.0));
        core.add_imu(&imu_at(100_000_000, 2, 0.2));
        // Not after the last one, never received, or no rotation: ignored.
        core.add_imu(&imu_at(100_000_000, 3, 1.0));
        core.add_imu(&imu_at(200_000_000, 0, 1.0));
        let mut zero = imu_at(300_000_000, 4, 0.0);
        zero.orientation = [0.0; 4];
        core.add_imu(&zero);
        zero.orientation = [f64::NAN, 0.0, 0.0, 1.0];
        core.add_imu(&zero);
        assert_eq!(core.imu.samples().len(), 2);
        let yaw = |t| core.imu_attitude(t).map(|q| q.euler_angles().2);
        assert!((yaw(50_000_000).expect("inside") - 0.1).abs() < 1e-12);
        assert!((yaw(140_000_000).expect("held") - 0.2).abs() < 1e-12);
        assert_eq!(yaw(200_000_000), None);
        assert_eq!(yaw(0), Some(0.0));
    }

    #[test]
    fn an_empty_cloud_gives_no_estimate() {
        let mut core = OdometryCore::new(OdometryNodeConfig::for_geometry(&RobotGeometry::rosi()));
        let cloud = PointCloud::new_boxed();
        assert!(matches!(
            core.process(&cloud),
            Err(NoEstimate3::TooFewPoints { valid: 0, .. })
        ));
    }

    /// The wheels' distance turned into the LiDAR's step through a mount ahead of, above and
    /// turned against `base_link`, checked against the LiDAR's own displacement on the base's
    /// arc (a wrong conjugation is off by the lever arm times the turn, about 2 cm here).
    #[test]
    fn wheel_distance_becomes_the_lidar_step() {
        use rosi_kinematics::Pose2;
        let geometry = RobotGeometry::rosi();
        let mut config = OdometryNodeConfig::for_geometry(&geometry);
        config.lidar_mount = Pose::from_xyz_rpy([0.3, 0.1, 0.5], [0.0, 0.05, 0.4]);
        let mount = config.lidar_mount;
        let mut core = OdometryCore::new(config);
        let (v, yaw_rate, dt) = (0.2, 0.5, 0.1);
        let wheels = SkidSteer::from_geometry(&geometry)
            .wheel_speeds(v, 0.0)
            .per_module();
        for (k, stamp_ns) in [0, 50_000_000, 100_000_000].into_iter().enumerate() {
            let mut joints = JointState {
                header: Header {
                    stamp_ns,
                    seq: k as u64 + 1,
                },
                ..JointState::default()
            };
            joints.wheels.velocity = wheels;
            core.add_joint_state(&joints);
        }
        core.last_mid_ns = Some(0);
        let base_end = Pose2::default().integrate(v, yaw_rate, dt);
        let base = |p: Pose2| Pose::from_xyz_rpy([p.x, p.y, 0.0], [0.0, 0.0, p.yaw]);
        let truth = base(Pose2::default())
            .compose(&mount)
            .inverse()
            .compose(&base(base_end).compose(&mount));
        let measured = core.measured_motion(100_000_000, Some(truth.rotation));
        let step = measured.translation.expect("covered by the wheels");
        assert!(
            (step - truth.translation).norm() < 1e-5,
            "{step:?} vs {truth:?}"
        );
        // Without a wheel model: no translation.
        let mut config = OdometryNodeConfig::for_geometry(&geometry);
        config.wheels = None;
        let mut core = OdometryCore::new(config);
        let mut joints = JointState::default();
        joints.header.seq = 1;
        core.add_joint_state(&joints);
        core.last_mid_ns = Some(0);
        assert_eq!(core.measured_motion(0, None).translation, None);
    }
}
