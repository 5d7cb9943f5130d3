//! Reader of Carmen `.clf` logs (plain text or bzip2-compressed): `FLASER` and
//! `ROBOTLASER1` scans and `ODOM` wheel odometry. Other messages (`PARAM`, `SYNC`, `RLASER`,
//! ...) and `#` comments are skipped.
//!
//! Line formats (Carmen):
//! - `FLASER n r1..rn x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname logger_timestamp`
//! - `ROBOTLASER1 laser_type start_angle field_of_view angular_resolution maximum_range
//!   accuracy remission_mode n r1..rn m e1..em laser_x laser_y laser_theta robot_x robot_y
//!   robot_theta laser_tv laser_rv forward_safety_dist side_safety_dist turn_axis
//!   ipc_timestamp ipc_hostname logger_timestamp` (Carmen 0.7's, of the logs of many later
//!   data sets: the beams from `start_angle` every `angular_resolution`, rad, the scan's
//!   wheel-odometry pose the robot's)
//! - `ODOM x y theta tv rv accel ipc_timestamp ipc_hostname logger_timestamp`
//!
//! Times are the `ipc_timestamp` in seconds (the clock of the ground-truth relations).

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use rosi_kinematics::{Pose2, wrap_angle};

use crate::error::OdomError;
use crate::se2;

/// One planar laser scan of a Carmen log.
#[derive(Debug, Clone, PartialEq)]
pub struct LaserScan2 {
    /// Time of the scan, s (ipc timestamp).
    pub time: f64,
    /// Ranges, m, beam `i` at angle `angle_min + i * angle_increment`.
    pub ranges: Vec<f64>,
    /// Angle of the first beam in the laser frame, rad (0 = forward, counter-clockwise).
    pub angle_min: f64,
    /// Angle between consecutive beams, rad.
    pub angle_increment: f64,
    /// Wheel-odometry pose of the robot when the scan was taken (odometry frame, m, rad).
    pub odom: Pose2,
}

impl LaserScan2 {
    /// Angle of beam `i` in the laser frame, rad.
    pub fn beam_angle(&self, i: usize) -> f64 {
        self.angle_min + i as f64 * self.angle_increment
    }
}

/// One `ODOM` record: the wheel-odometry pose and velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdomRecord {
    /// Time, s (ipc timestamp).
    pub time: f64,
    /// Pose in the odometry frame (m, rad).
    pub pose: Pose2,
    /// Forward speed, m/s.
    pub tv: f64,
    /// Turn rate, rad/s.
    pub rv: f64,
}

/// The scans and odometry of a Carmen log, in file order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClfLog {
    /// `FLASER` scans.
    pub scans: Vec<LaserScan2>,
    /// `ODOM` records.
    pub odometry: Vec<OdomRecord>,
}

impl ClfLog {
    /// The wheel-odometry pose at `time` (s), interpolated between the `ODOM` records around it
    /// (the increment between them scaled linearly in x, y and heading, in the frame of the
    /// earlier record); `None` before the first record and from the last one on. Meaningful
    /// only where the records' stamps do not decrease ([`Self::odometry_in_time_order`]): `intel`'s
    /// step back by about 0.26 s once a second.
    ///
    /// The pose in a `FLASER` line is not this: Carmen's logger attaches the latest `ODOM`
    /// record received, on average 0.12 s older than the scan in `aces`.
    pub fn odometry_at(&self, time: f64) -> Option<Pose2> {
        let k = self.odometry.partition_point(|o| o.time <= time);
        let (a, b) = (self.odometry.get(k.checked_sub(1)?)?, self.odometry.get(k)?);
        let f = (time - a.time) / (b.time - a.time);
        let d = se2::between(&a.pose, &b.pose);
        Some(se2::compose(
            &a.pose,
            &Pose2::new(f * d.x, f * d.y, wrap_angle(f * d.yaw)),
        ))
    }

    /// Whether the log carries wheel odometry: `ODOM` records, or scans whose logged poses
    /// change. A laser-only log (no records, every scan logged at the same pose, often zero)
    /// gives a wheel-odometry prior that says the robot stands still however it moves.
    pub fn has_wheel_odometry(&self) -> bool {
        !self.odometry.is_empty()
            || self
                .scans
                .first()
                .is_some_and(|first| self.scans.iter().any(|s| s.odom != first.odom))
    }

    /// Whether the `ODOM` records' stamps never decrease, so that [`Self::odometry_at`] can
    /// interpolate between them (`aces` repeats one stamp; the interpolation never takes a pair
    /// of equal stamps, as it needs `a.time <= time < b.time`).
    pub fn odometry_in_time_order(&self) -> bool {
        self.odometry.windows(2).all(|w| w[0].time <= w[1].time)
    }

    /// Which scans to keep so that the stamps increase: those of the longest strictly
    /// increasing run of stamps in file order, i.e. the fewest set aside. A log's order is the
    /// order in which its logger received the scans; a stamp out of it is the odd one. `intel`
    /// stamps one scan in about twenty up to a second late, after which the next 1-4 scans,
    /// in their regular 0.2 s cadence, come before it: keeping whatever increases from the
    /// first scan on set aside 1612 scans there, this 787.
    pub fn scans_in_time_order(&self) -> Vec<bool> {
        // Patience sorting: `tails[k]` is the scan ending the best increasing run of length
        // k + 1 found so far (the one with the smallest stamp), `before[i]` the scan before
        // scan `i` in its run.
        let times: Vec<f64> = self.scans.iter().map(|s| s.time).collect();
        let mut tails: Vec<usize> = Vec::new();
        let mut before: Vec<Option<usize>> = vec![None; times.len()];
        for (i, &t) in times.iter().enumerate() {
            let k = tails.partition_point(|&j| times[j] < t);
            before[i] = k.checked_sub(1).map(|k| tails[k]);
            if k == tails.len() {
                tails.push(i);
            } else {
                tails[k] = i;
            }
        }
        let mut keep = vec![false; times.len()];
        let mut at = tails.last().copied();
        while let Some(i) = at {
            keep[i] = true;
            at = before[i];
        }
        keep
    }

    /// The largest range in the log, m: Carmen logs mark "no return" with the sensor's maximum.
    pub fn max_range(&self) -> f64 {
        self.scans
            .iter()
            .flat_map(|s| s.ranges.iter().copied())
            .fold(0.0, f64::max)
    }
}

/// Reads a Carmen log from a file; a name ending in `.bz2` is decompressed.
pub fn read_clf(path: &Path) -> Result<ClfLog, OdomError> {
    let file = File::open(path).map_err(|e| OdomError::io(path, e))?;
    let reader: Box<dyn Read> = if path.extension().is_some_and(|e| e == "bz2") {
        Box::new(bzip2::read::MultiBzDecoder::new(file))
    } else {
        Box::new(file)
    };
    parse_clf(BufReader::new(reader)).map_err(|e| e.in_file(path))
}

/// Parses a Carmen log from text. A malformed `FLASER`, `ROBOTLASER1` or `ODOM` line is an
/// error that names its 1-based line number.
pub fn parse_clf(reader: impl BufRead) -> Result<ClfLog, OdomError> {
    let mut log = ClfLog::default();
    for (index, line) in reader.lines().enumerate() {
        let line_no = index + 1;
        let line = line.map_err(|e| OdomError::io("<clf>", e))?;
        let mut fields = line.split_ascii_whitespace();
        let parse = |reason: String| OdomError::Parse {
            path: "<clf>".into(),
            line: line_no,
            reason,
        };
        match fields.next() {
            Some("FLASER") => {
                let values: Vec<&str> = fields.collect();
                log.scans.push(parse_flaser(&values).map_err(parse)?);
            }
            Some("ROBOTLASER1") => {
                let values: Vec<&str> = fields.collect();
                log.scans.push(parse_robotlaser1(&values).map_err(parse)?);
            }
            Some("ODOM") => {
                let values: Vec<&str> = fields.collect();
                log.odometry.push(parse_odom(&values).map_err(parse)?);
            }
            _ => {}
        }
    }
    Ok(log)
}

fn number(field: &str, what: &str) -> Result<f64, String> {
    let v: f64 = field
        .parse()
        .map_err(|_| format!("{what}: '{field}' is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{what}: '{field}' is not finite"))
    }
}

fn parse_flaser(values: &[&str]) -> Result<LaserScan2, String> {
    let n: usize = values
        .first()
        .ok_or("FLASER without a beam count")?
        .parse()
        .map_err(|_| "FLASER beam count is not an integer".to_string())?;
    // n ranges, 6 pose values, ipc timestamp, hostname, logger timestamp (a count too large
    // for any line, near usize::MAX, must not wrap around to a short one).
    let expected = n.checked_add(1 + 6 + 3);
    scan_shape("FLASER", n, &format!("{n} beams"), expected, values.len())?;
    let ranges = values[1..=n]
        .iter()
        .map(|f| number(f, "range"))
        .collect::<Result<Vec<_>, _>>()?;
    let p = |k: usize, what: &str| number(values[1 + n + k], what);
    let odom = Pose2::new(p(3, "odom_x")?, p(4, "odom_y")?, p(5, "odom_theta")?);
    let time = p(6, "ipc_timestamp")?;
    // Carmen's 180-beam front laser spans -90 deg .. +89 deg, 1 deg apart (n beams over 180 deg).
    let angle_increment = std::f64::consts::PI / n as f64;
    Ok(LaserScan2 {
        time,
        ranges,
        angle_min: -std::f64::consts::FRAC_PI_2,
        angle_increment,
        odom,
    })
}

/// `Ok` if a `tag` scan line of `n` beams (its `counts` as said in an error) has the `expected`
/// number of fields after the tag (`None`: more than any line holds) and at least two beams.
fn scan_shape(
    tag: &str,
    n: usize,
    counts: &str,
    expected: Option<usize>,
    found: usize,
) -> Result<(), String> {
    if expected != Some(found) {
        return Err(format!(
            "{tag} with {counts} needs {} fields after the tag, found {found}",
            expected.map_or_else(|| "more".to_owned(), |e| e.to_string()),
        ));
    }
    if n < 2 {
        return Err(format!("{tag} with {n} beams"));
    }
    Ok(())
}

/// A count field of a line: a non-negative integer.
fn count(field: Option<&&str>, what: &str) -> Result<usize, String> {
    field
        .ok_or(format!("ROBOTLASER1 without {what}"))?
        .parse()
        .map_err(|_| format!("ROBOTLASER1 {what} is not an integer"))
}

fn parse_robotlaser1(values: &[&str]) -> Result<LaserScan2, String> {
    // laser_type start_angle fov resolution max_range accuracy remission_mode n.
    let n = count(values.get(7), "beam count")?;
    let m = n
        .checked_add(8)
        .map_or(Ok(0), |k| count(values.get(k), "remission count"))?;
    // The counts, the n ranges and m remissions, 6 poses, 5 velocities and distances, ipc
    // timestamp, hostname, logger timestamp (counts near usize::MAX must not wrap around).
    let expected = n
        .checked_add(m)
        .and_then(|nm| nm.checked_add(8 + 1 + 6 + 5 + 3));
    let counts = format!("{n} beams and {m} remissions");
    scan_shape("ROBOTLASER1", n, &counts, expected, values.len())?;
    let angle_min = number(values[1], "start_angle")?;
    let angle_increment = number(values[3], "angular_resolution")?;
    if angle_increment == 0.0 {
        return Err("ROBOTLASER1 angular_resolution is 0".into());
    }
    let ranges = values[8..8 + n]
        .iter()
        .map(|f| number(f, "range"))
        .collect::<Result<Vec<_>, _>>()?;
    // After the remissions: laser x y theta, robot x y theta, ..., ipc_timestamp.
    let after = 9 + n + m;
    let p = |k: usize, what: &str| number(values[after + k], what);
    let odom = Pose2::new(p(3, "robot_x")?, p(4, "robot_y")?, p(5, "robot_theta")?);
    Ok(LaserScan2 {
        time: p(11, "ipc_timestamp")?,
        ranges,
        angle_min,
        angle_increment,
        odom,
    })
}

fn parse_odom(values: &[&str]) -> Result<OdomRecord, String> {
    if values.len() != 9 {
        return Err(format!(
            "ODOM needs 9 fields after the tag, found {}",
            values.len()
        ));
    }
    let v = |k: usize, what: &str| number(values[k], what);
    Ok(OdomRecord {
        time: v(6, "ipc_timestamp")?,
        pose: Pose2::new(v(0, "x")?, v(1, "y")?, v(2, "theta")?),
        tv: v(3, "tv")?,
        rv: v(4, "rv")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const LOG: &str = "# comment\nPARAM robot_use_laser on nohost 0\n\
ODOM 1.0 2.0 0.5 0.1 0.0 0.0 70.1 nohost 0.0\n\
FLASER 4 1.0 2.0 3.0 4.0 0 0 0 1.0 2.0 0.5 70.2 nohost 0.1\n";

    #[test]
    fn parses_scans_and_odometry() {
        let log = parse_clf(LOG.as_bytes()).expect("valid log");
        assert_eq!(log.odometry.len(), 1);
        assert_eq!(log.scans.len(), 1);
        let s = &log.scans[0];
        assert_eq!(s.ranges, vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(s.time, 70.2);
        assert_eq!(s.odom, Pose2::new(1.0, 2.0, 0.5));
        assert!((s.beam_angle(2) - 0.0).abs() < 1e-12);
        assert_eq!(log.max_range(), 4.0);
    }

    /// A `ROBOTLASER1` scan of 3 beams from -0.5 rad every 0.25 rad with 2 remissions: the
    /// laser at (1.1, 2.0, 0.5), the robot at (1.0, 2.0, 0.5), at 70.4 s.
    const ROBOTLASER1: &str = "ROBOTLASER1 0 -0.5 0.5 0.25 81.9 0.01 0 3 1.5 2.5 3.5 2 7 8 \
1.1 2.0 0.5 1.0 2.0 0.5 0.3 0.0 0.2 0.1 0.0 70.4 nohost 0.3";

    #[test]
    fn robotlaser1_scans_are_read_with_their_own_angles_and_the_robots_pose() {
        let log = parse_clf(format!("{LOG}{ROBOTLASER1}\n").as_bytes()).expect("valid log");
        let s = &log.scans[1];
        assert_eq!(s.ranges, [1.5, 2.5, 3.5]);
        assert_eq!((s.angle_min, s.angle_increment), (-0.5, 0.25));
        assert!((s.beam_angle(2) - 0.0).abs() < 1e-12);
        assert_eq!(s.odom, Pose2::new(1.0, 2.0, 0.5));
        assert_eq!(s.time, 70.4);
        // One remission fewer than counted, and no beams' resolution.
        for (from, to, says) in [
            (
                " 2 7 8 ",
                " 2 7 ",
                "needs 28 fields after the tag, found 27",
            ),
            (" 0.25 81.9", " 0 81.9", "angular_resolution is 0"),
        ] {
            let text = format!("{LOG}{}\n", ROBOTLASER1.replace(from, to));
            let e = parse_clf(text.as_bytes()).expect_err("malformed");
            let text = e.to_string();
            assert!(text.contains("line 5") && text.contains(says), "{text}");
        }
    }

    #[test]
    fn wheel_odometry_is_records_or_scans_logged_at_changing_poses() {
        let scan = |x: f64| format!("FLASER 2 1.0 2.0 0 0 0 {x} 0.0 0.0 70.2 nohost 0.1\n");
        let log = |text: &str| parse_clf(text.as_bytes()).expect("valid log");
        assert!(log(LOG).has_wheel_odometry());
        assert!(log(&(scan(0.0) + &scan(0.5))).has_wheel_odometry());
        assert!(!log(&(scan(0.0) + &scan(0.0))).has_wheel_odometry());
        assert!(!log("").has_wheel_odometry());
    }

    #[test]
    fn odometry_is_interpolated_between_records() {
        let text = "ODOM 0.0 0.0 0.0 0 0 0 10.0 nohost 0\nODOM 1.0 0.0 0.2 0 0 0 11.0 nohost 0\n";
        let log = parse_clf(text.as_bytes()).expect("valid log");
        let p = log.odometry_at(10.25).expect("inside");
        let d = se2::between(&log.odometry[0].pose, &log.odometry[1].pose);
        let q = Pose2::new(0.25 * d.x, 0.25 * d.y, 0.25 * d.yaw);
        assert!(
            (p.x - q.x).abs() < 1e-12 && (p.y - q.y).abs() < 1e-12,
            "{p:?}"
        );
        assert!((p.yaw - 0.05).abs() < 1e-12, "{p:?}");
        assert_eq!(log.odometry_at(10.0), Some(log.odometry[0].pose));
        assert_eq!(log.odometry_at(9.9), None);
        assert_eq!(log.odometry_at(11.0), None);
        assert!(log.odometry_in_time_order());
    }

    #[test]
    fn a_repeated_stamp_is_in_order_a_step_back_is_not() {
        let record = |t: f64| format!("ODOM 0 0 0 0 0 0 {t} nohost 0\n");
        let parse = |stamps: &[f64]| {
            let text: String = stamps.iter().map(|&t| record(t)).collect();
            parse_clf(text.as_bytes()).expect("valid log")
        };
        assert!(parse(&[1.0, 2.0, 2.0, 3.0]).odometry_in_time_order());
        assert!(!parse(&[1.0, 2.0, 1.74, 3.0]).odometry_in_time_order());
    }

    /// A scan stamped late (the 5) is the one set aside, not the three regular ones after it
    /// that come before it; equal stamps keep one.
    #[test]
    fn the_fewest_scans_are_set_aside_for_increasing_stamps() {
        let log = |times: &[f64]| ClfLog {
            scans: times
                .iter()
                .map(|&time| LaserScan2 {
                    time,
                    ranges: vec![1.0; 2],
                    angle_min: 0.0,
                    angle_increment: 0.1,
                    odom: Pose2::default(),
                })
                .collect(),
            odometry: Vec::new(),
        };
        let keep = log(&[0.0, 1.0, 2.0, 5.0, 3.0, 3.5, 4.0, 6.0]).scans_in_time_order();
        assert_eq!(keep, [true, true, true, false, true, true, true, true]);
        let keep = log(&[0.0, 1.0, 1.0, 2.0]).scans_in_time_order();
        assert_eq!(keep.iter().filter(|&&k| k).count(), 3);
        assert!(log(&[]).scans_in_time_order().is_empty());
        assert_eq!(
            log(&[3.0, 2.0, 1.0])
                .scans_in_time_order()
                .iter()
                .filter(|&&k| k)
                .count(),
            1
        );
    }

    #[test]
    fn malformed_line_reports_its_number() {
        let bad = format!("{LOG}FLASER 3 1.0 2.0 0 0 0 1 2 3 70.3 nohost 0.2\n");
        match parse_clf(bad.as_bytes()) {
            Err(OdomError::Parse { line, .. }) => assert_eq!(line, 5),
            other => panic!("expected a parse error, got {other:?}"),
        }
        let bad = LOG.replace("ODOM 1.0", "ODOM x1.0");
        match parse_clf(bad.as_bytes()) {
            Err(OdomError::Parse { line, reason, .. }) => {
                assert_eq!(line, 3);
                assert!(reason.contains("x1.0"), "{reason}");
            }
            other => panic!("expected a parse error, got {other:?}"),
        }
    }

    /// A beam count too large for any line is refused, not added up past `usize::MAX`: 8 below
    /// it, the count of fields had wrapped around to 1 in release builds (a debug build
    /// panicked), and a line of the count alone then had its ranges sliced out of it.
    #[test]
    fn a_huge_beam_count_is_an_error() {
        for n in [usize::MAX, usize::MAX - 8, usize::MAX - 9] {
            for tail in ["", " 1.0 2.0 0 0 0 1 2 3 70.3 nohost 0.2"] {
                let bad = format!("{LOG}FLASER {n}{tail}\n");
                match parse_clf(bad.as_bytes()) {
                    Err(OdomError::Parse { line, reason, .. }) => {
                        assert_eq!(line, 5);
                        assert!(reason.contains("needs more fields"), "{reason}");
                    }
                    other => panic!("expected a parse error, got {other:?}"),
                }
            }
        }
    }
}
