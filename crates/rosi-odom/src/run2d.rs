//! Offline 2D odometry on a Carmen log: the library side of `rosi-cli odom --input <clf> --out DIR`.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix2, Point2, Vector2};
use rosi_kinematics::{Pose2, rotation_angle};

use crate::clf::{ClfLog, LaserScan2, read_clf};
use crate::config::Parameters;
use crate::error::OdomError;
use crate::icp2d::{LineMap2, Match2, PosePrior2, match_scan};
use crate::noise_split::{NoiseSplit, three_cornered_hat};
use crate::odom2d::{MotionPrior2, Odometry2d, Odometry2dConfig, scan_to_points};
use crate::relations::{
    Relation, RelationsReport, evaluate_relations, read_relations, triangle_inconsistency,
};
use crate::se2;
use crate::trajectory::Trajectory;
use crate::tum::write_tum;

/// Relations shorter than this are the "short" set of the summary, s.
pub const SHORT_RELATION_S: f64 = 5.0;

/// Time from the acquisition of a Carmen `FLASER` scan to its timestamp, s: Carmen stamps a scan
/// when its telegram has been received, and a SICK LMS 2xx telegram of 180 ranges (370 bytes, 10
/// bits each on the serial line) takes 96 ms at the 38.4 kbaud of these logs (the only rate
/// that fits the 6-8 scans per second of `aces`; 9.6 kbaud allows 2.6, 500 kbaud 75), plus a
/// few ms of the mirror's sweep. The `aces` example checks it without ground truth: heading
/// increments of scan matching alone agree best with the odometry 0.08-0.10 s before the stamps.
pub const LASER_LATENCY_S: f64 = 0.1;

/// The trajectories of a log: scan matching and the log's wheel odometry, both at the scan
/// times and both starting at the identity (poses of the robot in its first pose).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LogOdometry {
    /// Scan-matching trajectory (scans with an estimate only).
    pub scan_matching: Trajectory,
    /// Wheel odometry at the scan times, as logged in the `FLASER` lines (the latest `ODOM`
    /// record at the scan's stamp); the matcher's motion prior only where the `ODOM` stamps are
    /// out of order ([`Self::synchronised_prior`]).
    pub wheel_odometry: Trajectory,
    /// Scans in the log.
    pub scans: usize,
    /// Scans that gave no estimate.
    pub no_estimate: usize,
    /// Scans without estimate per reason ([`crate::odom2d::NoEstimate2::kind`]).
    pub no_estimate_reasons: BTreeMap<&'static str, usize>,
    /// The match of every scan registered to the local map, in scan order (not the first
    /// scan, which starts the map, nor those without estimate): how each went (iteration,
    /// correspondences, residual).
    pub matches: Vec<Match2>,
    /// Non-finite ranges dropped.
    pub dropped_non_finite: usize,
    /// Whether the wheel-odometry prior was the odometry at the scans' acquisition times
    /// (`false`: the poses logged in the `FLASER` lines, the `ODOM` records being absent or
    /// their stamps out of order).
    pub synchronised_prior: bool,
}

/// The wheel-odometry pose at each scan's acquisition time, its stamp minus `laser_latency`
/// (s), interpolated between the `ODOM` records ([`ClfLog::odometry_at`]; the logged pose where
/// the records do not cover that time), and whether it is that: where there are no records or
/// their stamps do not increase ([`ClfLog::odometry_in_time_order`]) the poses logged in the
/// `FLASER` lines are returned, with `false`.
pub fn acquisition_odometry(log: &ClfLog, laser_latency: f64) -> (Vec<Pose2>, bool) {
    let in_order = !log.odometry.is_empty() && log.odometry_in_time_order();
    let poses = log
        .scans
        .iter()
        .map(|s| {
            in_order
                .then(|| log.odometry_at(s.time - laser_latency))
                .flatten()
                .unwrap_or(s.odom)
        })
        .collect();
    (poses, in_order)
}

/// Runs 2D odometry over every scan of `log` (no I/O). Ranges equal to the log's maximum are
/// treated as "no return". Scans stamped out of the log's order are set aside, the fewest
/// that leave the stamps increasing ([`ClfLog::scans_in_time_order`], [`STAMP_OUT_OF_ORDER`]).
/// The wheel-odometry prior is the odometry at each scan's acquisition time
/// ([`acquisition_odometry`] with [`LASER_LATENCY_S`]), not the older pose logged in the
/// `FLASER` line, unless the log's `ODOM` stamps are out of order.
pub fn odometry_from_log(log: &ClfLog, config: &Odometry2dConfig) -> LogOdometry {
    let mut config = config.clone();
    config.max_range = config.max_range.min(log.max_range());
    let mut odom = Odometry2d::new(config);
    let mut out = LogOdometry {
        scans: log.scans.len(),
        ..LogOdometry::default()
    };
    let Some(first) = log.scans.first() else {
        return out;
    };
    let origin = se2::inverse(&first.odom);
    let (prior, synchronised) = acquisition_odometry(log, LASER_LATENCY_S);
    out.synchronised_prior = synchronised;
    let in_order = log.scans_in_time_order();
    for ((scan, prior), in_order) in log.scans.iter().zip(prior).zip(in_order) {
        if !in_order {
            out.no_estimate += 1;
            *out.no_estimate_reasons
                .entry(STAMP_OUT_OF_ORDER)
                .or_default() += 1;
            continue;
        }
        out.wheel_odometry
            .push(scan.time, se2::to_pose(&se2::compose(&origin, &scan.odom)));
        match odom.process(
            scan.time,
            &scan.ranges,
            scan.angle_min,
            scan.angle_increment,
            Some(prior),
        ) {
            Ok(e) => {
                out.dropped_non_finite += e.dropped_non_finite;
                out.scan_matching.push(scan.time, se2::to_pose(&e.pose));
                out.matches.extend(e.matched);
            }
            Err(e) => {
                out.no_estimate += 1;
                *out.no_estimate_reasons.entry(e.kind()).or_default() += 1;
            }
        }
    }
    out
}

/// The reason counted for a scan that [`odometry_from_log`] sets aside because its stamp is
/// out of the log's order ([`ClfLog::scans_in_time_order`]).
pub const STAMP_OUT_OF_ORDER: &str = "stamp out of order";

/// The relations metric of [`odometry_from_log`] on `log` started `skip` scans later (its
/// `ODOM` records all kept). Such a run differs from the full one in little more than the
/// rounding of its poses, so the spread of a figure over a few starts shows how much of it is
/// chance.
pub fn relations_started_later(
    log: &ClfLog,
    config: &Odometry2dConfig,
    relations: &[Relation],
    skip: usize,
) -> RelationsSummary {
    let later = ClfLog {
        scans: log.scans.get(skip..).unwrap_or_default().to_vec(),
        odometry: log.odometry.clone(),
    };
    RelationsSummary::evaluate(&odometry_from_log(&later, config).scan_matching, relations)
}

/// The log's wheel odometry at the acquisition time of each scan ([`acquisition_odometry`]),
/// starting at the identity: the wheel odometry synchronised with the scans, a baseline beside
/// [`LogOdometry::wheel_odometry`].
pub fn synchronised_wheel_odometry(log: &ClfLog, laser_latency: f64) -> Trajectory {
    let (poses, _) = acquisition_odometry(log, laser_latency);
    let mut out = Trajectory::new();
    let Some(first) = poses.first() else {
        return out;
    };
    let origin = se2::inverse(first);
    for (scan, pose) in log.scans.iter().zip(&poses) {
        out.push(scan.time, se2::to_pose(&se2::compose(&origin, pose)));
    }
    out
}

/// The valid points of a scan of `log` in the laser frame, m: [`scan_to_points`] with the
/// range limits of `config`, its maximum capped at the log's own (Carmen logs mark "no return"
/// with the sensor's maximum range).
pub fn laser_points<'a>(
    log: &ClfLog,
    config: &'a Odometry2dConfig,
) -> impl Fn(&LaserScan2) -> Vec<Point2<f64>> + 'a {
    let max_range = config.max_range.min(log.max_range());
    move |s| {
        scan_to_points(
            &s.ranges,
            s.angle_min,
            s.angle_increment,
            config.min_range,
            max_range,
        )
        .0
    }
}

/// Turns of the odometry between two consecutive scans below this are left out of
/// [`calibrate_laser_offset`], rad (3 degrees): the offset's effect, `turn * offset`, is then
/// under 3 mm for an offset of 6 cm, below the increments' noise.
const MIN_CALIBRATION_TURN: f64 = 0.05;

/// The position of the laser in the frame of the wheel odometry (its turning centre), m,
/// measured from `log` without ground truth: each scan is matched to the one before it alone
/// (no map, no prior, so that neither a map's drift nor the odometry pulls the result), from the
/// odometry's increment, and the increments `S` are fitted by least squares to the odometry's
/// `O` (at the scans' acquisition times, [`acquisition_odometry`]) conjugated by the offset `l`:
/// `S_t = O_t + (R(O_yaw) - I) l`. Pairs turning less than 3 degrees carry no information on
/// `l` and are left out, and a second fit drops the pairs whose residual exceeds three times
/// the first fit's median (failed matches). `None` with fewer than 20 turning pairs.
pub fn calibrate_laser_offset(log: &ClfLog, config: &Odometry2dConfig) -> Option<Vector2<f64>> {
    let points = laser_points(log, config);
    let (odometry, _) = acquisition_odometry(log, LASER_LATENCY_S);
    let pairs: Vec<(Matrix2<f64>, Vector2<f64>)> = log
        .scans
        .windows(2)
        .zip(odometry.windows(2))
        .filter_map(|(w, o)| {
            let odom = se2::between(&o[0], &o[1]);
            if odom.yaw.abs() < MIN_CALIBRATION_TURN {
                return None;
            }
            let map = LineMap2::new(
                points(&w[0]),
                config.normal_neighbours,
                config.normal_radius,
            )?;
            let scan = match_scan(
                &map,
                &points(&w[1]),
                &PosePrior2::initial_guess(odom),
                &config.icp,
            )
            .ok()?
            .pose;
            let (s, c) = odom.yaw.sin_cos();
            let a = Matrix2::new(c - 1.0, -s, s, c - 1.0);
            Some((a, Vector2::new(scan.x - odom.x, scan.y - odom.y)))
        })
        .collect();
    let fit = |pairs: &[&(Matrix2<f64>, Vector2<f64>)]| -> Option<Vector2<f64>> {
        if pairs.len() < 20 {
            return None;
        }
        let (ata, atr) = pairs.iter().fold(
            (Matrix2::zeros(), Vector2::zeros()),
            |(ata, atr), (a, r)| (ata + a.transpose() * a, atr + a.transpose() * r),
        );
        ata.cholesky().map(|c| c.solve(&atr))
    };
    let first = fit(&pairs.iter().collect::<Vec<_>>())?;
    let residuals: Vec<f64> = pairs.iter().map(|(a, r)| (r - a * first).norm()).collect();
    let mut sorted = residuals.clone();
    sorted.sort_by(f64::total_cmp);
    let limit = 3.0 * sorted[sorted.len() / 2];
    let kept: Vec<_> = pairs
        .iter()
        .zip(&residuals)
        .filter_map(|(pair, &residual)| (residual <= limit).then_some(pair))
        .collect();
    fit(&kept)
}

/// Mean disagreement of the heading increments between consecutive poses of `trajectory` (a
/// scan-matching run without wheel odometry) and those of the log's wheel odometry at the
/// poses' times minus `lag` (s), rad: a check of the laser latency that needs no ground truth
/// (smallest at the lag of the laser's stamps behind the odometry's). `None` without any pair
/// of poses inside the odometry's span, or where the `ODOM` stamps are out of order.
pub fn heading_disagreement(log: &ClfLog, trajectory: &Trajectory, lag: f64) -> Option<f64> {
    if !log.odometry_in_time_order() {
        return None;
    }
    let errors: Vec<f64> = trajectory
        .poses()
        .windows(2)
        .filter_map(|w| {
            let a = log.odometry_at(w[0].time - lag)?;
            let b = log.odometry_at(w[1].time - lag)?;
            let wheel = se2::to_pose(&se2::between(&a, &b));
            let scan = w[0].pose.inverse().compose(&w[1].pose);
            Some(rotation_angle(&(scan.rotation.inverse() * wheel.rotation)))
        })
        .collect();
    (!errors.is_empty()).then(|| errors.iter().sum::<f64>() / errors.len() as f64)
}

/// Options of [`run_clf_odometry`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ClfOdometryOptions {
    /// Odometry parameters.
    pub config: Odometry2dConfig,
    /// Ground-truth relations; `None` uses `<log stem>.relations` beside the log if it exists.
    pub relations: Option<PathBuf>,
    /// Use `config.laser_offset` as given; by default (false) the wheel-odometry prior's laser
    /// offset is measured from the log first ([`calibrate_laser_offset`]).
    pub keep_laser_offset: bool,
}

/// The relations metric over the short relations and over all of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelationsSummary {
    /// Relations less than [`SHORT_RELATION_S`] apart.
    pub short: RelationsReport,
    /// All relations.
    pub all: RelationsReport,
}

impl RelationsSummary {
    /// Evaluates `trajectory` on `relations`, the short ones and all.
    pub fn evaluate(trajectory: &Trajectory, relations: &[Relation]) -> Self {
        Self {
            short: evaluate_relations(trajectory, relations, SHORT_RELATION_S),
            all: evaluate_relations(trajectory, relations, f64::INFINITY),
        }
    }

    /// Writes two lines labelled `name` (the short set, then all): count, mean +- standard
    /// deviation of the translational error (m) and of the rotational error (degrees).
    pub fn write(&self, f: &mut impl fmt::Write, name: &str) -> fmt::Result {
        let short = format!("< {SHORT_RELATION_S} s");
        for (set, r) in [(short.as_str(), &self.short), ("all", &self.all)] {
            writeln!(f, "{name:<15} {set:<6} n={:<5} {r}", r.translation.count)?;
        }
        Ok(())
    }
}

/// What [`run_clf_odometry`] did and measured.
#[derive(Debug, Clone, PartialEq)]
pub struct ClfOdometryReport {
    /// The log read.
    pub input: PathBuf,
    /// The motion prior used.
    pub prior: MotionPrior2,
    /// Where it came from.
    pub prior_source: PriorSource,
    /// The laser offset used by the wheel-odometry prior (calibrated unless kept), m; not
    /// printed without that prior.
    pub laser_offset: Vector2<f64>,
    /// Scans in the log.
    pub scans: usize,
    /// Scans that gave no estimate.
    pub no_estimate: usize,
    /// Scans without estimate per reason.
    pub no_estimate_reasons: BTreeMap<&'static str, usize>,
    /// Non-finite ranges dropped.
    pub dropped_non_finite: usize,
    /// Path length of the scan-matching trajectory, m.
    pub path_length: f64,
    /// The written scan-matching trajectory (TUM).
    pub trajectory: PathBuf,
    /// The written wheel-odometry trajectory (TUM).
    pub wheel_trajectory: PathBuf,
    /// The parameters the run used, written as TOML ([`crate::config2d`]): its prior and laser
    /// offset after the fallback and the calibration, so that `rosi-cli odom --config FILE
    /// --keep-laser-offset` runs it again.
    pub parameters: PathBuf,
    /// The scores against the log's relations, if it has any.
    pub scores: Option<ClfScores>,
}

/// Where the motion prior of [`run_clf_odometry`] came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PriorSource {
    /// The `ODOM` records, interpolated at the scans' acquisition times.
    AcquisitionTimes,
    /// The poses logged in the `FLASER` lines: the log has no `ODOM` records.
    LoggedWithoutRecords,
    /// The poses logged in the `FLASER` lines: the `ODOM` stamps are out of order.
    LoggedStampsOutOfOrder,
    /// None, scan matching alone, as asked.
    ScanMatchingAlone,
    /// None, scan matching alone, though wheel odometry was asked for: the log has none
    /// ([`ClfLog::has_wheel_odometry`]), and a prior of no motion would hold every match back.
    NoWheelOdometry,
}

impl fmt::Display for PriorSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            PriorSource::AcquisitionTimes => "wheel odometry at the scans' acquisition times",
            PriorSource::LoggedWithoutRecords => {
                "wheel odometry as logged with the scans: no ODOM records"
            }
            PriorSource::LoggedStampsOutOfOrder => {
                "wheel odometry as logged with the scans: ODOM stamps out of order"
            }
            PriorSource::ScanMatchingAlone => "scan matching alone, as asked",
            PriorSource::NoWheelOdometry => {
                "scan matching alone: the log has no wheel odometry, no ODOM records and the \
                 scans' logged poses never change"
            }
        })
    }
}

/// A run of [`run_clf_odometry`] scored against ground-truth relations.
#[derive(Debug, Clone, PartialEq)]
pub struct ClfScores {
    /// The relations file.
    pub relations: PathBuf,
    /// Relations metric of scan matching.
    pub scan_matching: RelationsSummary,
    /// Relations metric of the wheel odometry.
    pub wheel_odometry: RelationsSummary,
    /// The ground truth's own inconsistency over its triangles of relations
    /// ([`triangle_inconsistency`]): noise that is in any score on it.
    pub ground_truth_triangles: RelationsReport,
    /// The spreads of the ground truth, scan matching and the wheel odometry over the relations
    /// under [`SHORT_RELATION_S`] ([`three_cornered_hat`]); `None` with the wheel-odometry prior
    /// (scan matching then leans on the wheel odometry, and the split needs independent
    /// measurements), without wheel odometry in the log, or with fewer than 3 such relations.
    pub noise_split: Option<NoiseSplit>,
}

fn default_relations(input: &Path) -> Option<PathBuf> {
    let name = input.file_name()?.to_str()?;
    let stem = name
        .strip_suffix(".bz2")
        .unwrap_or(name)
        .strip_suffix(".clf")
        .unwrap_or(name);
    let path = input.with_file_name(format!("{stem}.relations"));
    path.exists().then_some(path)
}

/// Runs 2D odometry on the Carmen log `input` and writes into `out_dir` (created if needed):
/// `trajectory.tum` (scan matching), `wheel_odometry.tum`, `parameters.toml` (the parameters
/// used) and `metrics.txt` (this report).
pub fn run_clf_odometry(
    input: &Path,
    out_dir: &Path,
    options: &ClfOdometryOptions,
) -> Result<ClfOdometryReport, OdomError> {
    if out_dir.is_file() {
        let source = std::io::Error::new(std::io::ErrorKind::AlreadyExists, "a file, not a folder");
        return Err(OdomError::io(out_dir, source));
    }
    let log = read_clf(input)?;
    if log.scans.is_empty() {
        return Err(OdomError::NoScans {
            path: input.to_path_buf(),
        });
    }
    let relations_path = options
        .relations
        .clone()
        .or_else(|| default_relations(input));
    let relations = relations_path.as_deref().map(read_relations).transpose()?;
    // Once the inputs are read and before the run (the laser offset's calibration
    // included), so that a run is not lost to an output folder it cannot write.
    std::fs::create_dir_all(out_dir).map_err(|e| OdomError::io(out_dir, e))?;
    let mut config = options.config.clone();
    let no_wheels = config.prior == MotionPrior2::WheelOdometry && !log.has_wheel_odometry();
    if no_wheels {
        config.prior = MotionPrior2::ConstantVelocity;
    }
    if config.prior == MotionPrior2::WheelOdometry
        && !options.keep_laser_offset
        && let Some(offset) = calibrate_laser_offset(&log, &config)
    {
        config.laser_offset = offset;
    }
    let result = odometry_from_log(&log, &config);
    let write = |name: &str, t: &Trajectory| -> Result<PathBuf, OdomError> {
        let path = out_dir.join(name);
        let file = std::fs::File::create(&path).map_err(|e| OdomError::io(&path, e))?;
        write_tum(std::io::BufWriter::new(file), t).map_err(|e| OdomError::io(&path, e))?;
        Ok(path)
    };
    let parameters = out_dir.join("parameters.toml");
    let text = config
        .to_toml()
        .map_err(|e| OdomError::io(&parameters, std::io::Error::other(e)))?;
    std::fs::write(&parameters, text).map_err(|e| OdomError::io(&parameters, e))?;
    let report = ClfOdometryReport {
        input: input.to_path_buf(),
        prior: config.prior,
        prior_source: match config.prior {
            MotionPrior2::ConstantVelocity if no_wheels => PriorSource::NoWheelOdometry,
            MotionPrior2::ConstantVelocity => PriorSource::ScanMatchingAlone,
            MotionPrior2::WheelOdometry if result.synchronised_prior => {
                PriorSource::AcquisitionTimes
            }
            MotionPrior2::WheelOdometry if log.odometry.is_empty() => {
                PriorSource::LoggedWithoutRecords
            }
            MotionPrior2::WheelOdometry => PriorSource::LoggedStampsOutOfOrder,
        },
        laser_offset: config.laser_offset,
        scans: result.scans,
        no_estimate: result.no_estimate,
        no_estimate_reasons: result.no_estimate_reasons.clone(),
        dropped_non_finite: result.dropped_non_finite,
        path_length: result.scan_matching.path_length(),
        trajectory: write("trajectory.tum", &result.scan_matching)?,
        wheel_trajectory: write("wheel_odometry.tum", &result.wheel_odometry)?,
        parameters,
        scores: relations_path.zip(relations).map(|(path, r)| ClfScores {
            relations: path,
            scan_matching: RelationsSummary::evaluate(&result.scan_matching, &r),
            wheel_odometry: RelationsSummary::evaluate(&result.wheel_odometry, &r),
            ground_truth_triangles: triangle_inconsistency(&r),
            noise_split: if config.prior == MotionPrior2::ConstantVelocity && !no_wheels {
                three_cornered_hat(
                    &result.scan_matching,
                    &result.wheel_odometry,
                    &r,
                    SHORT_RELATION_S,
                )
            } else {
                None
            },
        }),
    };
    let metrics = out_dir.join("metrics.txt");
    std::fs::write(&metrics, report.to_string()).map_err(|e| OdomError::io(&metrics, e))?;
    Ok(report)
}

impl fmt::Display for ClfOdometryReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "log            {}", self.input.display())?;
        writeln!(f, "motion prior   {} ({})", self.prior, self.prior_source)?;
        if self.prior == MotionPrior2::WheelOdometry {
            writeln!(
                f,
                "laser offset   ({:.4}, {:.4}) m in the odometry frame",
                self.laser_offset.x, self.laser_offset.y
            )?;
        }
        writeln!(
            f,
            "scans          {} ({} without estimate {:?}, {} non-finite ranges dropped)",
            self.scans, self.no_estimate, self.no_estimate_reasons, self.dropped_non_finite
        )?;
        writeln!(f, "path length    {:.2} m", self.path_length)?;
        writeln!(f, "trajectory     {}", self.trajectory.display())?;
        writeln!(f, "wheel odometry {}", self.wheel_trajectory.display())?;
        writeln!(f, "parameters     {}", self.parameters.display())?;
        match &self.scores {
            Some(scores) => {
                writeln!(
                    f,
                    "relations      {} (Kuemmerle et al. 2009 metric)",
                    scores.relations.display()
                )?;
                scores.scan_matching.write(f, "scan matching")?;
                scores.wheel_odometry.write(f, "wheel odometry")?;
                let gt = &scores.ground_truth_triangles;
                writeln!(
                    f,
                    "ground truth    triangles n={:<3} {gt} (a->b then b->c against a->c: its \
                     own inconsistency)",
                    gt.translation.count,
                )?;
                match &scores.noise_split {
                    Some(split) => {
                        split.write(f, ["ground truth", "scan matching", "wheel odometry"])
                    }
                    None => writeln!(
                        f,
                        "noise split    none: it needs scan matching alone (with the wheel \
                         prior it leans on the wheels), wheel odometry and 3 short relations"
                    ),
                }
            }
            None => writeln!(f, "relations      none"),
        }
    }
}

#[cfg(test)]
mod tests {
    use rosi_kinematics::{Pose2, wrap_angle};

    use super::*;
    use crate::clf::OdomRecord;

    #[test]
    fn odometry_out_of_order_falls_back_to_the_logged_poses() {
        let record = |time: f64, x: f64| OdomRecord {
            time,
            pose: Pose2::new(x, 0.0, 0.0),
            tv: 0.0,
            rv: 0.0,
        };
        let scan = |time: f64, x: f64| LaserScan2 {
            time,
            ranges: vec![1.0; 4],
            angle_min: 0.0,
            angle_increment: 0.1,
            odom: Pose2::new(x, 0.0, 0.0),
        };
        let mut log = ClfLog {
            scans: vec![scan(1.15, 0.5), scan(1.75, 0.7)],
            odometry: vec![record(1.0, 0.0), record(2.0, 1.0)],
        };
        let (poses, synchronised) = acquisition_odometry(&log, 0.1);
        assert!(synchronised);
        assert!((poses[0].x - 0.05).abs() < 1e-12 && (poses[1].x - 0.65).abs() < 1e-12);
        log.odometry.insert(1, record(0.9, 0.4));
        let (poses, synchronised) = acquisition_odometry(&log, 0.1);
        assert!(!synchronised);
        assert_eq!((poses[0].x, poses[1].x), (0.5, 0.7));
        assert_eq!(heading_disagreement(&log, &Trajectory::new(), 0.1), None);
    }

    /// A log turning ever faster (heading `t^2` rad), odometry every 0.1 s and scans stamped
    /// 0.1 s after they were taken; the scan-matching trajectory is the true motion at the
    /// scans' acquisition times. Linear interpolation of the odometry is off by at most
    /// `2 * 0.1^2 / 8 = 2.5e-3` rad, a lag error of 0.1 s changes a heading increment by
    /// `2 * 0.1 * 0.13 = 0.026` rad.
    #[test]
    fn synchronisation_and_its_check_find_the_latency() {
        let turn = |t: f64| Pose2::new(0.0, 0.0, wrap_angle(t * t));
        let odometry = (0..40)
            .map(|k| {
                let time = 0.1 * f64::from(k);
                OdomRecord {
                    time,
                    pose: turn(time),
                    tv: 0.0,
                    rv: 2.0 * time,
                }
            })
            .collect();
        let scans: Vec<LaserScan2> = (0..20)
            .map(|k| {
                let time = 0.5 + 0.13 * f64::from(k);
                LaserScan2 {
                    time,
                    ranges: vec![1.0; 4],
                    angle_min: 0.0,
                    angle_increment: 0.1,
                    odom: turn(time),
                }
            })
            .collect();
        let mut truth = Trajectory::new();
        for s in &scans {
            truth.push(s.time, se2::to_pose(&turn(s.time - 0.1)));
        }
        let log = ClfLog { scans, odometry };
        let synced = synchronised_wheel_odometry(&log, 0.1);
        let last = synced.poses().last().expect("poses").pose;
        let truth_last = truth.poses()[0]
            .pose
            .inverse()
            .compose(&truth.poses()[19].pose);
        assert!(rotation_angle(&(last.rotation.inverse() * truth_last.rotation)) < 2.5e-3);
        let at = |lag| heading_disagreement(&log, &truth, lag).expect("inside");
        assert!(at(0.1) < 2.5e-3, "{}", at(0.1));
        assert!(at(0.0) > 0.02 && at(0.2) > 0.02, "{} {}", at(0.0), at(0.2));
    }
}
