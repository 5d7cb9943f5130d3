//! Raw robot data <-> the project's conventions: the pure core of the bridge.
//!
//! Joint topics carry one value per module, keyed by the robot's node id; the profile's
//! [`JointMap`]s say which module a node id is and how its sign and zero differ from the
//! project's ([`crate::profile`]). Sensor messages become bus messages stamped with the bus
//! clock. Every check that can fail on bad input returns a [`MappingError`]; nothing panics.

use crate::msg::geometry_msgs::{Quaternion, Vector3};
use crate::msg::rosi_interfaces::{RosiJoint, RosiJointArray};
use crate::msg::sensor_msgs::{Imu, LaserScan, PointCloud2, PointField};
use crate::msg::std_msgs::Header;
use crate::profile::JointMap;
use rosi_bus::{CapacityError, CloudPoint, LASER_SCAN_CAPACITY, POINT_CLOUD_CAPACITY};
use thiserror::Error;

/// A message that does not fit the profile or is inconsistent in itself.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MappingError {
    /// A joint array with another number of joints than the profile's four.
    #[error("{got} joints, expected {expected}")]
    JointCount {
        /// Joints the profile maps.
        expected: usize,
        /// Joints in the message.
        got: usize,
    },
    /// A node id the profile does not know.
    #[error("unknown node id {0}")]
    UnknownNode(i64),
    /// A node id listed twice.
    #[error("node id {0} appears twice")]
    DuplicateNode(i64),
    /// A NaN or infinite value.
    #[error("non-finite value for node id {0}")]
    NonFinite(i64),
    /// A point cloud without a field it must have, or with a field of an unusable type.
    #[error("point field {name:?}: {reason}")]
    Field {
        /// The field.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// Sizes that do not agree (data length, steps, counts).
    #[error("inconsistent sizes: {0}")]
    Size(String),
    /// A laser scan's beam angles or range limits that no beam could be read with.
    #[error("unusable scan geometry: {0}")]
    ScanGeometry(String),
    /// More points or ranges than a bus message holds.
    #[error(transparent)]
    Capacity(#[from] CapacityError),
    /// An IMU message without an orientation estimate.
    #[error(
        "the IMU reports no orientation (orientation_covariance[0] = -1), and the controller \
         reads the body pitch from it"
    )]
    NoOrientation,
}

/// The raw values of a joint array in module order, keyed by the node ids of `maps`; the
/// array must hold each mapped node exactly once and only those, with finite values.
pub fn raw_by_module(msg: &RosiJointArray, maps: &[JointMap; 4]) -> Result<[f64; 4], MappingError> {
    if msg.joint_array.len() != maps.len() {
        return Err(MappingError::JointCount {
            expected: maps.len(),
            got: msg.joint_array.len(),
        });
    }
    let mut values = [None; 4];
    for joint in &msg.joint_array {
        let module = maps
            .iter()
            .position(|m| m.node_id == joint.node_id)
            .ok_or(MappingError::UnknownNode(joint.node_id))?;
        if !joint.joint_var.is_finite() {
            return Err(MappingError::NonFinite(joint.node_id));
        }
        if values[module].replace(joint.joint_var).is_some() {
            return Err(MappingError::DuplicateNode(joint.node_id));
        }
    }
    // Four distinct known ids in four entries: every module is set.
    Ok(values.map(|v| v.unwrap_or(f64::NAN)))
}

/// Project flipper angles (rad) from raw positions: `sign * raw + offset`.
pub fn angles_from_raw(
    msg: &RosiJointArray,
    maps: &[JointMap; 4],
) -> Result<[f64; 4], MappingError> {
    let raw = raw_by_module(msg, maps)?;
    Ok(std::array::from_fn(|i| {
        maps[i].sign * raw[i] + maps[i].offset
    }))
}

/// Project speeds (rad/s) from raw speeds: `sign * raw`.
pub fn speeds_from_raw(
    msg: &RosiJointArray,
    maps: &[JointMap; 4],
) -> Result<[f64; 4], MappingError> {
    let raw = raw_by_module(msg, maps)?;
    Ok(std::array::from_fn(|i| maps[i].sign * raw[i]))
}

/// The raw command of project speeds (rad/s, module order): `raw = sign * speed`, one joint
/// per module in module order, keyed by node id.
pub fn speeds_to_raw(speed: [f64; 4], maps: &[JointMap; 4], header: Header) -> RosiJointArray {
    RosiJointArray {
        header,
        joint_array: maps
            .iter()
            .zip(speed)
            .map(|(m, v)| RosiJoint {
                node_id: m.node_id,
                joint_var: m.sign * v,
            })
            .collect(),
    }
}

/// The raw positions of project flipper angles (rad, module order), the inverse of
/// [`angles_from_raw`]: `raw = sign * (angle - offset)`, one joint per module in module
/// order, keyed by node id. The robot's side of the interface (the simulator behind ROS 2).
pub fn angles_to_raw(angles: [f64; 4], maps: &[JointMap; 4], header: Header) -> RosiJointArray {
    let raw = std::array::from_fn(|i| angles[i] - maps[i].offset);
    speeds_to_raw(raw, maps, header)
}

/// The bus IMU message of a ROS IMU message (the IMU frame is taken as aligned with
/// `base_link`), stamped `stamp_ns` on the bus clock.
///
/// An IMU without an orientation estimate (raw gyroscope and accelerometer), which ROS marks
/// by -1 in element 0 of the orientation covariance, is [`MappingError::NoOrientation`]: the
/// sequence reads the body pitch from the orientation, and such a driver's zero quaternion
/// faults the controller for a reason it cannot name, its identity one reads a robot that
/// never pitches (the sequence would drive into the obstacle). Dropped, the messages leave
/// the controller without an IMU, which stops the robot as stale data.
pub fn imu_to_bus(msg: &Imu, stamp_ns: u64) -> Result<rosi_bus::Imu, MappingError> {
    if msg.orientation_covariance[0] == -1.0 {
        return Err(MappingError::NoOrientation);
    }
    let q = msg.orientation;
    let (w, a) = (msg.angular_velocity, msg.linear_acceleration);
    Ok(rosi_bus::Imu {
        header: rosi_bus::Header::at(stamp_ns),
        orientation: [q.x, q.y, q.z, q.w],
        angular_velocity: [w.x, w.y, w.z],
        linear_acceleration: [a.x, a.y, a.z],
    })
}

/// The ROS IMU message of a bus IMU message, the inverse of [`imu_to_bus`] (covariances
/// unknown: zero, as ROS allows for "not reported").
pub fn imu_from_bus(imu: &rosi_bus::Imu, header: Header) -> Imu {
    let ([x, y, z, w], [wx, wy, wz], [ax, ay, az]) = (
        imu.orientation,
        imu.angular_velocity,
        imu.linear_acceleration,
    );
    Imu {
        header,
        orientation: Quaternion { x, y, z, w },
        angular_velocity: Vector3 {
            x: wx,
            y: wy,
            z: wz,
        },
        linear_acceleration: Vector3 {
            x: ax,
            y: ay,
            z: az,
        },
        ..Imu::default()
    }
}

/// The LaserScan message of the bus scan `scan`, stamped `header` (what the robot's laser
/// driver publishes: beam angles and range limits in single precision, no intensities).
pub fn laser_scan_from_bus(scan: &rosi_bus::LaserScan, header: Header) -> LaserScan {
    let beams = scan.ranges().len();
    LaserScan {
        header,
        angle_min: scan.angle_min as f32,
        angle_max: scan.angle(beams.saturating_sub(1)) as f32,
        angle_increment: scan.angle_increment as f32,
        range_min: scan.range_min,
        range_max: scan.range_max,
        ranges: scan.ranges().to_vec(),
        ..LaserScan::default()
    }
}

/// Writes the LaserScan `msg` into the bus scan `out`, stamped `stamp_ns`. Intensities must
/// be absent or one per range. A scan of more beams than a bus scan holds
/// ([`LASER_SCAN_CAPACITY`]; a SICK microScan3 gives 2751, 0.1 deg apart) keeps every k-th
/// beam from the first, the least k that fits, its increment k times the scan's; it had been
/// refused whole. Returns k: 1 where every beam is kept.
pub fn fill_laser_scan(
    msg: &LaserScan,
    stamp_ns: u64,
    out: &mut rosi_bus::LaserScan,
) -> Result<usize, MappingError> {
    if !msg.intensities.is_empty() && msg.intensities.len() != msg.ranges.len() {
        return Err(MappingError::Size(format!(
            "{} intensities for {} ranges",
            msg.intensities.len(),
            msg.ranges.len()
        )));
    }
    if !(msg.angle_min.is_finite() && msg.angle_increment.is_finite()) {
        return Err(MappingError::ScanGeometry("non-finite beam angles".into()));
    }
    // Every range is compared with them: a NaN limit would make every beam "no return".
    if !(msg.range_min >= 0.0 && msg.range_min <= msg.range_max) {
        return Err(MappingError::ScanGeometry(format!(
            "range limits {} .. {} m (need 0 <= min <= max)",
            msg.range_min, msg.range_max
        )));
    }
    let every = msg.ranges.len().div_ceil(LASER_SCAN_CAPACITY).max(1);
    if every == 1 {
        out.set_ranges(&msg.ranges)?;
    } else {
        let kept: Vec<f32> = msg.ranges.iter().copied().step_by(every).collect();
        out.set_ranges(&kept)?;
    }
    out.header = rosi_bus::Header::at(stamp_ns);
    out.angle_min = f64::from(msg.angle_min);
    out.angle_increment = f64::from(msg.angle_increment) * every as f64;
    out.range_min = msg.range_min;
    out.range_max = msg.range_max;
    Ok(every)
}

/// One field of a point: where it is and how to read it.
#[derive(Debug, Clone, Copy)]
struct FieldReader {
    offset: usize,
    datatype: u8,
    big_endian: bool,
}

impl FieldReader {
    fn size(datatype: u8) -> Option<usize> {
        match datatype {
            PointField::INT8 | PointField::UINT8 => Some(1),
            PointField::INT16 | PointField::UINT16 => Some(2),
            PointField::INT32 | PointField::UINT32 | PointField::FLOAT32 => Some(4),
            PointField::FLOAT64 => Some(8),
            _ => None,
        }
    }

    /// The field of `cloud` named `name`, if it is there; it must be a single known numeric
    /// element inside the point.
    fn find(cloud: &PointCloud2, name: &str) -> Result<Option<Self>, MappingError> {
        let Some(field) = cloud.fields.iter().find(|f| f.name == name) else {
            return Ok(None);
        };
        let bad = |reason: String| MappingError::Field {
            name: name.to_owned(),
            reason,
        };
        let size = Self::size(field.datatype)
            .ok_or_else(|| bad(format!("unknown datatype {}", field.datatype)))?;
        if field.count != 1 {
            return Err(bad(format!("count {} (expected 1)", field.count)));
        }
        let offset = field.offset as usize;
        if offset + size > cloud.point_step as usize {
            return Err(bad(format!(
                "offset {offset} + {size} bytes exceeds the point step {}",
                cloud.point_step
            )));
        }
        Ok(Some(Self {
            offset,
            datatype: field.datatype,
            big_endian: cloud.is_bigendian,
        }))
    }

    fn required(cloud: &PointCloud2, name: &str) -> Result<Self, MappingError> {
        Self::find(cloud, name)?.ok_or_else(|| MappingError::Field {
            name: name.to_owned(),
            reason: "missing".into(),
        })
    }

    /// The value in `point` (whose length is the point step, checked by the caller).
    fn read(&self, point: &[u8]) -> f64 {
        let at = &point[self.offset..];
        macro_rules! num {
            ($t:ty, $n:literal) => {{
                let mut b = [0u8; $n];
                b.copy_from_slice(&at[..$n]);
                if self.big_endian {
                    <$t>::from_be_bytes(b) as f64
                } else {
                    <$t>::from_le_bytes(b) as f64
                }
            }};
        }
        match self.datatype {
            PointField::INT8 => num!(i8, 1),
            PointField::UINT8 => num!(u8, 1),
            PointField::INT16 => num!(i16, 2),
            PointField::UINT16 => num!(u16, 2),
            PointField::INT32 => num!(i32, 4),
            PointField::UINT32 => num!(u32, 4),
            PointField::FLOAT32 => num!(f32, 4),
            _ => num!(f64, 8),
        }
    }
}

/// The farthest a point's time may lie from its cloud's stamp, s. A VLP-16 revolution lasts
/// 0.05-0.2 s; a point timed further off is damaged, and deskewing by it would throw it (and
/// the revolution's time) far.
pub const MAX_POINT_TIME_S: f64 = 1.0;

/// Writes the points of `msg` into the bus cloud `out`, stamped `stamp_ns` (ns): fields `x`,
/// `y`, `z` (m) required; `intensity`, `ring` and the point's time used when present, `time`
/// (s after the stamp, as the Velodyne driver writes it) or else `t` (ns, as Ouster's does).
/// Points with a non-finite coordinate (the holes of a non-dense cloud), or a time that is
/// not finite or lies beyond [`MAX_POINT_TIME_S`] of the stamp, are left out.
///
/// A bus cloud is stamped at its first firing, its points' offsets from it non-negative.
/// Where points precede the stamp (the ROS velodyne driver stamps a revolution at its last
/// packet unless `timestamp_first_packet`, and its times then run from about -0.1 s to 0),
/// the cloud is stamped at the earliest and the offsets count from it; clamped to 0 instead,
/// every point of such a revolution had the same time, and the odometry deskewed none.
///
/// A cloud of more usable points than a bus cloud holds ([`POINT_CLOUD_CAPACITY`]: a VLP-16
/// at 5 Hz gives 57,600, 0.1 deg apart) keeps every k-th of them, the least k that fits, in
/// their order (a VLP-16 at 5 Hz then has the 10 Hz revolution's 0.2 deg); it had been
/// refused whole. Returns k: 1 where every usable point is kept.
///
/// Sizes must agree: `data` is `row_step * height` bytes and a row holds `width` points of
/// `point_step` bytes.
pub fn fill_point_cloud(
    msg: &PointCloud2,
    stamp_ns: u64,
    out: &mut rosi_bus::PointCloud,
) -> Result<usize, MappingError> {
    let (step, width, height) = (
        msg.point_step as usize,
        msg.width as usize,
        msg.height as usize,
    );
    let row = msg.row_step as usize;
    if step == 0 || width.checked_mul(step).is_none_or(|w| w > row) {
        return Err(MappingError::Size(format!(
            "width {width} x point_step {step} does not fit row_step {row}"
        )));
    }
    if row.checked_mul(height) != Some(msg.data.len()) {
        return Err(MappingError::Size(format!(
            "{} data bytes, expected row_step {row} x height {height}",
            msg.data.len()
        )));
    }
    let [x, y, z] = ["x", "y", "z"].map(|n| FieldReader::required(msg, n));
    let (x, y, z) = (x?, y?, z?);
    let intensity = FieldReader::find(msg, "intensity")?;
    let ring = FieldReader::find(msg, "ring")?;
    let time = match FieldReader::find(msg, "time")? {
        Some(seconds) => Some((seconds, 1.0)),
        None => FieldReader::find(msg, "t")?.map(|nanoseconds| (nanoseconds, 1e-9)),
    };
    let points = || {
        (0..height).flat_map(move |r| msg.data[r * row..r * row + width * step].chunks_exact(step))
    };
    let position = |point: &[u8]| [x.read(point), y.read(point), z.read(point)];
    // A usable point: its coordinates finite and its time (s after the stamp) in range.
    let usable = |point: &[u8]| {
        let time_s = time.map_or(0.0, |(field, unit)| field.read(point) * unit);
        (position(point).iter().all(|c| c.is_finite())
            && time_s.is_finite()
            && time_s.abs() <= MAX_POINT_TIME_S)
            .then_some(time_s)
    };
    let (count, earliest_s) = points()
        .filter_map(usable)
        .fold((0usize, 0.0), |(n, earliest), t| {
            (n + 1, f64::min(earliest, t))
        });
    let every = count.div_ceil(POINT_CLOUD_CAPACITY).max(1);
    out.clear();
    out.header = rosi_bus::Header::at(stamp_ns.saturating_sub((-earliest_s * 1e9).round() as u64));
    let kept = points()
        .filter_map(|point| Some((point, usable(point)?)))
        .step_by(every);
    for (point, time_s) in kept {
        out.push(CloudPoint {
            position: position(point).map(|c| c as f32),
            intensity: intensity.map_or(0.0, |f| f.read(point) as f32),
            // At most 2 s: within u32 nanoseconds.
            time_offset_ns: ((time_s - earliest_s) * 1e9) as u32,
            ring: ring
                .map_or(0.0, |f| f.read(point))
                .clamp(0.0, f64::from(u16::MAX)) as u16,
        })?;
    }
    Ok(every)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn maps() -> [JointMap; 4] {
        [
            JointMap {
                node_id: 1,
                sign: 1.0,
                offset: 0.0,
            },
            JointMap {
                node_id: 2,
                sign: -1.0,
                offset: 0.5,
            },
            JointMap {
                node_id: 13,
                sign: 1.0,
                offset: -0.25,
            },
            JointMap {
                node_id: 4,
                sign: -1.0,
                offset: 0.0,
            },
        ]
    }

    fn joints(pairs: &[(i64, f64)]) -> RosiJointArray {
        RosiJointArray {
            header: Header::default(),
            joint_array: pairs
                .iter()
                .map(|&(node_id, joint_var)| RosiJoint { node_id, joint_var })
                .collect(),
        }
    }

    #[test]
    fn angles_map_by_node_id_with_sign_and_offset() {
        let msg = joints(&[(4, 0.4), (13, 0.3), (1, 0.1), (2, 0.2)]);
        let angles = angles_from_raw(&msg, &maps()).unwrap();
        let expected = [0.1, -0.2 + 0.5, 0.3 - 0.25, -0.4];
        for (a, e) in angles.iter().zip(expected) {
            assert!((a - e).abs() < 1e-12, "{angles:?}");
        }
        assert_eq!(
            speeds_from_raw(&msg, &maps()).unwrap(),
            [0.1, -0.2, 0.3, -0.4]
        );
    }

    #[test]
    fn commands_round_trip_through_the_raw_convention() {
        let cmd = speeds_to_raw([0.1, 0.2, 0.3, 0.4], &maps(), Header::default());
        let ids: Vec<i64> = cmd.joint_array.iter().map(|j| j.node_id).collect();
        assert_eq!(ids, [1, 2, 13, 4]);
        assert_eq!(cmd.joint_array[1].joint_var, -0.2);
        assert_eq!(
            speeds_from_raw(&cmd, &maps()).unwrap(),
            [0.1, 0.2, 0.3, 0.4]
        );
    }

    #[test]
    fn raw_angles_invert_the_mapping() {
        let angles = [0.1, 0.3, 0.05, -0.4];
        let raw = angles_to_raw(angles, &maps(), Header::default());
        let ids: Vec<i64> = raw.joint_array.iter().map(|j| j.node_id).collect();
        assert_eq!(ids, [1, 2, 13, 4]);
        // Node 2: sign -1, offset 0.5: raw = -(0.3 - 0.5).
        assert!(
            (raw.joint_array[1].joint_var - 0.2).abs() < 1e-12,
            "{raw:?}"
        );
        let back = angles_from_raw(&raw, &maps()).unwrap();
        for (b, a) in back.iter().zip(angles) {
            assert!((b - a).abs() < 1e-12, "{back:?}");
        }
    }

    #[test]
    fn malformed_joint_arrays_are_errors() {
        let m = maps();
        assert_eq!(
            raw_by_module(&joints(&[(1, 0.0), (2, 0.0), (13, 0.0)]), &m),
            Err(MappingError::JointCount {
                expected: 4,
                got: 3
            })
        );
        assert_eq!(
            raw_by_module(&joints(&[(1, 0.0), (2, 0.0), (3, 0.0), (4, 0.0)]), &m),
            Err(MappingError::UnknownNode(3))
        );
        assert_eq!(
            raw_by_module(&joints(&[(1, 0.0), (2, 0.0), (2, 0.0), (4, 0.0)]), &m),
            Err(MappingError::DuplicateNode(2))
        );
        assert_eq!(
            raw_by_module(&joints(&[(1, 0.0), (2, f64::NAN), (13, 0.0), (4, 0.0)]), &m),
            Err(MappingError::NonFinite(2))
        );
    }

    #[test]
    fn imu_copies_into_bus_order() {
        let mut msg = Imu::default();
        msg.orientation.z = 0.6;
        msg.orientation.w = 0.8;
        msg.angular_velocity = Vector3 {
            x: 1.0,
            y: 2.0,
            z: 3.0,
        };
        msg.linear_acceleration.z = 9.81;
        let bus = imu_to_bus(&msg, 42).unwrap();
        assert_eq!(bus.header.stamp_ns, 42);
        assert_eq!(bus.orientation, [0.0, 0.0, 0.6, 0.8]);
        assert_eq!(bus.angular_velocity, [1.0, 2.0, 3.0]);
        assert_eq!(bus.linear_acceleration, [0.0, 0.0, 9.81]);
        // An IMU without orientation (ROS: -1 in element 0 of its covariance) is refused.
        msg.orientation_covariance[0] = -1.0;
        assert_eq!(imu_to_bus(&msg, 42), Err(MappingError::NoOrientation));
        assert!(
            MappingError::NoOrientation
                .to_string()
                .contains("body pitch")
        );
    }

    #[test]
    fn imu_round_trips_through_ros() {
        let bus = rosi_bus::Imu {
            header: rosi_bus::Header::at(5),
            orientation: [0.1, 0.2, 0.3, 0.9],
            angular_velocity: [1.0, 2.0, 3.0],
            linear_acceleration: [4.0, 5.0, 6.0],
        };
        let ros = imu_from_bus(&bus, Header::default());
        assert_eq!(ros.orientation.w, 0.9);
        assert_eq!(imu_to_bus(&ros, 5), Ok(bus));
    }

    #[test]
    fn a_bus_scan_published_as_ros_reads_back_to_the_same_beams() {
        let angles = (-2.0944f32, 0.0062832f32);
        let scan = rosi_bus::LaserScan::new(
            rosi_bus::Header::at(3),
            f64::from(angles.0),
            f64::from(angles.1),
            0.02,
            5.6,
            &[1.0, 2.5, 5.6, f32::NAN],
        )
        .unwrap();
        let msg = laser_scan_from_bus(&scan, Header::now("laser_link"));
        assert_eq!(msg.angle_max, (scan.angle(3)) as f32);
        let mut back = rosi_bus::LaserScan::default();
        fill_laser_scan(&msg, 3, &mut back).unwrap();
        assert_eq!(back.header, scan.header);
        assert_eq!(
            (back.angle_min, back.angle_increment),
            (scan.angle_min, scan.angle_increment)
        );
        assert_eq!(
            (back.range_min, back.range_max),
            (scan.range_min, scan.range_max)
        );
        assert_eq!(back.ranges().len(), 4);
        assert_eq!(back.ranges()[..3], scan.ranges()[..3]);
        assert!(back.ranges()[3].is_nan());
    }

    #[test]
    fn laser_scans_are_checked_and_copied() {
        let mut scan = LaserScan {
            angle_min: -1.0,
            angle_increment: 0.5,
            range_min: 0.1,
            range_max: 30.0,
            ranges: vec![1.0, 2.0, 3.0, 4.0, 5.0],
            ..LaserScan::default()
        };
        let mut out = rosi_bus::LaserScan::default();
        fill_laser_scan(&scan, 7, &mut out).unwrap();
        assert_eq!(out.ranges(), &[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!((out.header.stamp_ns, out.angle(2)), (7, 0.0));
        scan.intensities = vec![1.0];
        assert!(matches!(
            fill_laser_scan(&scan, 7, &mut out),
            Err(MappingError::Size(_))
        ));
        scan.intensities.clear();
        // Range limits every beam would fail: NaN, negative, inverted. An unbounded maximum
        // is usable.
        for (min, max) in [(f32::NAN, 30.0), (0.1, f32::NAN), (-0.1, 30.0), (5.0, 1.0)] {
            let bad = LaserScan {
                range_min: min,
                range_max: max,
                ..scan.clone()
            };
            let err = fill_laser_scan(&bad, 7, &mut out).unwrap_err();
            assert!(err.to_string().contains("range limits"), "{err}");
        }
        let unbounded = LaserScan {
            range_max: f32::INFINITY,
            ..scan.clone()
        };
        assert_eq!(fill_laser_scan(&unbounded, 7, &mut out), Ok(1));
        // More beams than a bus scan holds: every k-th from the first, at k times the
        // increment, each at its own angle (one over the capacity, and a SICK microScan3's
        // 2751 at 0.1 deg, both every other one).
        for beams in [LASER_SCAN_CAPACITY + 1, 2751] {
            scan.ranges = (0..beams).map(|i| i as f32).collect();
            assert_eq!(fill_laser_scan(&scan, 7, &mut out).unwrap(), 2);
            assert_eq!(out.ranges().len(), beams.div_ceil(2));
            assert_eq!(out.angle_increment, 1.0);
            for (k, &r) in out.ranges().iter().enumerate() {
                // The range is the beam's index in the scan.
                assert_eq!(r, (2 * k) as f32);
                assert_eq!(out.angle(k), -1.0 + r as f64 * 0.5);
            }
        }
    }

    fn field(name: &str, offset: u32, datatype: u8) -> PointField {
        PointField {
            name: name.into(),
            offset,
            datatype,
            count: 1,
        }
    }

    /// A Velodyne-style cloud: x y z intensity (f32), ring (u16), time (f32), 22 bytes; every
    /// point 1 ms after the stamp.
    fn velodyne(points: &[[f32; 3]]) -> PointCloud2 {
        let timed: Vec<_> = points.iter().map(|&p| (p, 1e-3)).collect();
        velodyne_timed(&timed)
    }

    /// The same with each point's time (s after the stamp).
    fn velodyne_timed(points: &[([f32; 3], f32)]) -> PointCloud2 {
        let mut data = Vec::new();
        for (i, (p, time)) in points.iter().enumerate() {
            for v in p {
                data.extend(v.to_le_bytes());
            }
            data.extend(10.0f32.to_le_bytes());
            data.extend((i as u16).to_le_bytes());
            data.extend(time.to_le_bytes());
        }
        PointCloud2 {
            height: 1,
            width: points.len() as u32,
            fields: vec![
                field("x", 0, PointField::FLOAT32),
                field("y", 4, PointField::FLOAT32),
                field("z", 8, PointField::FLOAT32),
                field("intensity", 12, PointField::FLOAT32),
                field("ring", 16, PointField::UINT16),
                field("time", 18, PointField::FLOAT32),
            ],
            point_step: 22,
            row_step: 22 * points.len() as u32,
            data,
            ..PointCloud2::default()
        }
    }

    #[test]
    fn point_clouds_are_unpacked_by_their_fields() {
        let msg = velodyne(&[[1.0, 2.0, 3.0], [f32::NAN, 0.0, 0.0], [-1.0, 0.5, 0.25]]);
        let mut out = rosi_bus::PointCloud::new_boxed();
        fill_point_cloud(&msg, 9, &mut out).unwrap();
        assert_eq!(out.len(), 2);
        let p = out.points()[1];
        assert_eq!(p.position, [-1.0, 0.5, 0.25]);
        assert_eq!((p.intensity, p.ring), (10.0, 2));
        assert!((i64::from(p.time_offset_ns) - 1_000_000).abs() <= 1);
        assert_eq!(out.header.stamp_ns, 9);
    }

    #[test]
    fn a_revolution_stamped_at_its_last_packet_is_stamped_at_its_first_firing() {
        // The ROS velodyne driver's default: times from -0.1 s to 0 before the stamp.
        let p = [1.0, 0.0, 0.0];
        let msg = velodyne_timed(&[(p, -0.1), (p, -0.05), (p, 0.0)]);
        let mut out = rosi_bus::PointCloud::new_boxed();
        let stamp_ns = 5_000_000_000;
        fill_point_cloud(&msg, stamp_ns, &mut out).unwrap();
        // -0.1 s as f32 is -0.100000001 s: within 2 ns of 0.1 s (f32 rounding, truncation).
        let within = |a: u64, b: u64| a.abs_diff(b) <= 2;
        assert!(
            within(out.header.stamp_ns, stamp_ns - 100_000_000),
            "{}",
            out.header.stamp_ns
        );
        let offsets: Vec<u64> = out
            .points()
            .iter()
            .map(|p| p.time_offset_ns.into())
            .collect();
        for (got, expected) in offsets.iter().zip([0, 50_000_000, 100_000_000]) {
            assert!(within(*got, expected), "{offsets:?}");
        }
        // The same times as seen from the new stamp: each point keeps its absolute time.
        for (got, time) in offsets.iter().zip([-0.1f32, -0.05, 0.0]) {
            let absolute = (out.header.stamp_ns + got) as f64 * 1e-9;
            assert!(
                (absolute - (5.0 + f64::from(time))).abs() < 1e-8,
                "{offsets:?}"
            );
        }
    }

    #[test]
    fn points_timed_out_of_range_are_left_out() {
        let p = [1.0, 0.0, 0.0];
        let msg = velodyne_timed(&[(p, 0.02), (p, f32::NAN), (p, 5.0), (p, -3.0), (p, 0.04)]);
        let mut out = rosi_bus::PointCloud::new_boxed();
        fill_point_cloud(&msg, 7, &mut out).unwrap();
        // The two in range, the stamp kept (no point before it).
        assert_eq!(out.len(), 2);
        assert_eq!(out.header.stamp_ns, 7);
        let rings: Vec<u16> = out.points().iter().map(|p| p.ring).collect();
        assert_eq!(rings, [0, 4]);
    }

    #[test]
    fn a_cloud_larger_than_a_bus_cloud_keeps_every_kth_point() {
        let mut out = rosi_bus::PointCloud::new_boxed();
        // Exactly full: every point. One more, or a VLP-16 at 5 Hz (57,600 points): every
        // other one, in order, with its own time.
        for (points, every) in [
            (POINT_CLOUD_CAPACITY, 1),
            (POINT_CLOUD_CAPACITY + 1, 2),
            (57_600, 2),
        ] {
            let cloud: Vec<_> = (0..points)
                .map(|i| ([1.0, 0.0, 0.0], i as f32 * 1e-6))
                .collect();
            let msg = velodyne_timed(&cloud);
            assert_eq!(fill_point_cloud(&msg, 0, &mut out).unwrap(), every);
            assert_eq!(out.len(), points.div_ceil(every), "{points} points");
            for (k, p) in out.points().iter().enumerate() {
                // The ring is the point's index (mod 2^16), its time 1 us per index.
                let index = k * every;
                assert_eq!(p.ring, index as u16, "{points} points");
                let expected_ns = (index as f32 * 1e-6) as f64 * 1e9;
                assert!((f64::from(p.time_offset_ns) - expected_ns).abs() <= 1.0);
            }
        }
    }

    #[test]
    fn an_ouster_cloud_is_timed_by_its_nanoseconds() {
        // x y z (f32), t (u32 ns).
        let mut data = Vec::new();
        for t in [0u32, 25_000_000] {
            for v in [1.0f32, 2.0, 3.0] {
                data.extend(v.to_le_bytes());
            }
            data.extend(t.to_le_bytes());
        }
        let msg = PointCloud2 {
            height: 1,
            width: 2,
            fields: vec![
                field("x", 0, PointField::FLOAT32),
                field("y", 4, PointField::FLOAT32),
                field("z", 8, PointField::FLOAT32),
                field("t", 12, PointField::UINT32),
            ],
            point_step: 16,
            row_step: 32,
            data,
            ..PointCloud2::default()
        };
        let mut out = rosi_bus::PointCloud::new_boxed();
        fill_point_cloud(&msg, 11, &mut out).unwrap();
        let offsets: Vec<u32> = out.points().iter().map(|p| p.time_offset_ns).collect();
        assert_eq!(offsets, [0, 25_000_000]);
        assert_eq!(out.header.stamp_ns, 11);
    }

    #[test]
    fn wrongly_sized_clouds_are_errors() {
        let mut out = rosi_bus::PointCloud::new_boxed();
        let mut msg = velodyne(&[[1.0, 2.0, 3.0]; 2]);
        msg.data.pop();
        assert!(matches!(
            fill_point_cloud(&msg, 0, &mut out),
            Err(MappingError::Size(_))
        ));
        let mut msg = velodyne(&[[1.0, 2.0, 3.0]; 2]);
        msg.width = 3;
        assert!(matches!(
            fill_point_cloud(&msg, 0, &mut out),
            Err(MappingError::Size(_))
        ));
        let mut msg = velodyne(&[[1.0, 2.0, 3.0]; 2]);
        msg.fields.retain(|f| f.name != "z");
        assert!(matches!(
            fill_point_cloud(&msg, 0, &mut out),
            Err(MappingError::Field { .. })
        ));
        let mut msg = velodyne(&[[1.0, 2.0, 3.0]; 2]);
        msg.fields[5].offset = 20;
        assert!(matches!(
            fill_point_cloud(&msg, 0, &mut out),
            Err(MappingError::Field { .. })
        ));
    }
}
