//! The 3D odometry in `rosi-cli sim --odom`: the simulated VLP-16 on, the sim node publishing
//! each completed revolution as a `PointCloud`, the odometry node of `rosi-odom`
//! ([`rosi_odom::node`]) as a third lock-step participant, and its evaluation against the
//! simulator's ground truth. `rosi-cli replay` runs the same node and evaluation on a bag's
//! clouds and recorded ground truth.
//!
//! Frames of the evaluation: the estimate is `base_link` in `odom` (`base_link` at the middle
//! of the first revolution); the ground truth, recorded by the odometry thread from the
//! `GroundTruth` messages of each tick (never given to the odometry), is re-expressed in the
//! same frame: `T_world_base(t0)^-1 T_world_base(t)` with `t0` the first estimate's time.

use rosi_bus::{Bus, BusError, GroundTruth, PointCloud, Publisher};
use rosi_kinematics::{Pose, RobotGeometry};
use rosi_odom::metrics::{ape, rpe};
use rosi_odom::node::{OdometryLog, OdometryNode, OdometryNodeConfig};
use rosi_odom::trajectory::Trajectory;
use rosi_odom::tum::write_tum;
use rosi_sim::{LidarConfig, Sim};
use serde::Serialize;
use std::path::Path;
use std::thread::JoinHandle;
use std::time::Duration;

pub use rosi_odom::node::ODOMETRY_NODE;

/// Distance of the relative pose error, m (the RPE per 1 m).
pub const RPE_DELTA_M: f64 = 1.0;

/// Distance of the long relative pose error, m (RPE per 10 m: the drift over a longer stretch).
pub const RPE_LONG_DELTA_M: f64 = 10.0;

/// How the odometry runs in a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct OdometrySetup {
    /// Azimuth step of the simulated VLP-16, degrees (the sensor's own 0.2 at 10 Hz; a
    /// coarser step casts fewer rays, for tests that must stay cheap).
    pub azimuth_resolution_deg: f64,
    /// The odometry node's configuration.
    pub node: OdometryNodeConfig,
}

impl OdometrySetup {
    /// The VLP-16 at its datasheet resolution and the node's defaults for `geometry`.
    pub fn for_geometry(geometry: &RobotGeometry) -> Self {
        Self {
            azimuth_resolution_deg: 0.2,
            node: OdometryNodeConfig::for_geometry(geometry),
        }
    }

    /// The simulated VLP-16, mounted where the node expects it.
    pub fn lidar(&self) -> LidarConfig {
        LidarConfig {
            azimuth_resolution: self.azimuth_resolution_deg.to_radians(),
            ..LidarConfig::mounted(self.node.lidar_mount)
        }
    }
}

/// Why the odometry of a run failed.
#[derive(Debug, thiserror::Error)]
pub enum OdometryError {
    /// The odometry node's bus failed.
    #[error("odometry node: {0}")]
    Bus(#[from] BusError),
    /// The odometry thread panicked.
    #[error("the odometry node panicked")]
    Panic,
}

/// The odometry node of a run, on its own thread.
#[derive(Debug)]
pub struct OdometryThread(JoinHandle<Result<(OdometryLog, Trajectory), BusError>>);

/// Starts the odometry node of `config` as a lock-step participant on its own bus under
/// `prefix` (in `sim`, or in a replay on the recorded clouds); it also records the ground
/// truth of each tick for the evaluation (none if nobody publishes it).
pub fn spawn(prefix: &str, config: OdometryNodeConfig, timeout: Duration) -> OdometryThread {
    let prefix = prefix.to_owned();
    OdometryThread(std::thread::spawn(move || {
        let bus = Bus::open(&prefix, ODOMETRY_NODE)?;
        let node = OdometryNode::new(&bus, config)?;
        let mut truth_in = bus.subscriber::<GroundTruth>()?;
        let mut truth = Trajectory::new();
        let log = node.run_lock_step(&bus, timeout, |_| {
            while let Some(m) = truth_in.receive()? {
                if m.header.seq > 0 {
                    truth.push(m.header.stamp_ns as f64 * 1e-9, Pose::from(&m.pose));
                }
            }
            Ok(())
        })?;
        Ok((log, truth))
    }))
}

impl OdometryThread {
    /// Waits for the node to end (after the clock owner closed its bus) and evaluates it.
    pub fn join(self) -> Result<OdometryResult, OdometryError> {
        let (log, truth) = self.0.join().map_err(|_| OdometryError::Panic)??;
        Ok(OdometryResult::evaluate(&log, &truth))
    }
}

/// The sim node's publisher of completed VLP-16 revolutions.
#[derive(Debug)]
pub struct CloudPublisher {
    out: Option<Publisher<PointCloud>>,
    due: bool,
}

impl CloudPublisher {
    /// A publisher on `bus` if `sim` has a VLP-16 (otherwise it does nothing).
    pub fn new(bus: &Bus, sim: &Sim) -> Result<Self, BusError> {
        Ok(Self {
            out: sim.point_cloud().map(|_| bus.publisher()).transpose()?,
            due: false,
        })
    }

    /// Notes that a physics step completed a revolution (`Readings::point_cloud`).
    pub fn completed(&mut self, completed: bool) {
        self.due |= completed;
    }

    /// Publishes the last completed revolution of `sim`, if one completed since the last call
    /// (loaned in shared memory, not copied twice).
    pub fn publish(&mut self, sim: &Sim) -> Result<(), BusError> {
        let Some(out) = self.out.as_mut().filter(|_| self.due) else {
            return Ok(());
        };
        self.due = false;
        let mut cloud = out.loan()?;
        sim.copy_point_cloud_into(&mut cloud);
        cloud.send()
    }
}

/// The odometry's figures of a run (in the report), with the trajectories (not in the JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OdometryResult {
    /// Revolutions the node received.
    pub revolutions: u64,
    /// Revolutions that gave an estimate.
    pub estimates: u64,
    /// Non-finite points dropped.
    pub non_finite_points: u64,
    /// Why the first revolution without an estimate had none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_failure: Option<String>,
    /// The wheel odometry's scale at the last estimate ([`rosi_odom::wheel_scale`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wheel_scale: Option<f64>,
    /// Path length of the ground truth over the estimated span, m.
    pub path_m: f64,
    /// Straight-line distance from the first to the last estimate, m.
    pub distance_m: f64,
    /// The same distance of the ground truth, m.
    pub true_distance_m: f64,
    /// RPE over [`RPE_DELTA_M`] of travel.
    pub rpe_1m: RpeFigures,
    /// RPE over [`RPE_LONG_DELTA_M`] of travel (the drift over a longer stretch).
    pub rpe_10m: RpeFigures,
    /// Final position error, % of `path_m`.
    pub final_error_percent: f64,
    /// Final position error, m.
    pub final_error_m: f64,
    /// APE after a rigid alignment, RMSE, m.
    pub ape_rmse_m: f64,
    /// APE, largest, m.
    pub ape_max_m: f64,
    /// The estimate: `base_link` in `odom`.
    #[serde(skip)]
    pub estimate: Trajectory,
    /// The ground truth in the same frame, at the estimate's span.
    #[serde(skip)]
    pub truth: Trajectory,
}

/// The relative pose error over one distance of travel, in the report's units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RpeFigures {
    /// The distance of travel of each pair, m.
    pub over_m: f64,
    /// Mean translational error, % of `over_m`; none without pairs (a shorter path).
    pub percent: Option<f64>,
    /// Mean rotational error, degrees; none without pairs.
    pub deg: Option<f64>,
    /// Pairs of poses `over_m` apart along the ground truth.
    pub pairs: usize,
}

impl RpeFigures {
    /// The RPE of `estimate` against `truth` over `over_m` of travel.
    fn of(estimate: &Trajectory, truth: &Trajectory, over_m: f64) -> Self {
        let report = rpe(estimate, truth, over_m);
        let pairs = report.translation.count;
        let scored = (pairs > 0).then_some(report);
        Self {
            over_m,
            percent: scored.map(|r| 100.0 * r.translation_ratio()),
            deg: scored.map(|r| r.rotation.mean.to_degrees()),
            pairs,
        }
    }

    /// One line of the summary: `RPE/1 m 0.48 % and 0.09 deg (2064 pairs)`.
    fn line(&self) -> String {
        match (self.percent, self.deg) {
            (Some(percent), Some(deg)) => format!(
                "  odometry: RPE/{} m {percent:.2} % and {deg:.2} deg ({} pairs)\n",
                self.over_m, self.pairs
            ),
            _ => format!(
                "  odometry: RPE/{0} m none (a path under {0} m)\n",
                self.over_m
            ),
        }
    }
}

impl OdometryResult {
    /// Evaluates `log` against `truth` (`base_link` in the world).
    pub fn evaluate(log: &OdometryLog, truth: &Trajectory) -> Self {
        let span = log
            .trajectory
            .poses()
            .first()
            .zip(log.trajectory.poses().last())
            .map(|(a, b)| (a.time, b.time));
        // From the first time both trajectories cover, each relative to its pose then.
        let start = span
            .zip(truth.poses().first())
            .map(|((t0, t1), g)| (t0.max(g.time), t1));
        let rebase = |t: &Trajectory, (t0, t1): (f64, f64)| {
            let mut out = Trajectory::new();
            if let Some(origin) = t.at(t0).map(|p| p.inverse()) {
                out.push(t0, Pose::identity());
                for p in t.poses().iter().filter(|p| p.time > t0 && p.time <= t1) {
                    out.push(p.time, origin.compose(&p.pose));
                }
            }
            out
        };
        let (estimate, relative) = start.map_or_else(Default::default, |s| {
            (rebase(&log.trajectory, s), rebase(truth, s))
        });
        let path = relative.path_length();
        let rpe_1m = RpeFigures::of(&estimate, &relative, RPE_DELTA_M);
        let rpe_10m = RpeFigures::of(&estimate, &relative, RPE_LONG_DELTA_M);
        let ape = ape(&estimate, &relative);
        let endpoint = |t: &Trajectory| {
            t.poses()
                .first()
                .zip(t.poses().last())
                .map_or(0.0, |(a, b)| {
                    (b.pose.translation - a.pose.translation).norm()
                })
        };
        let final_error = relative
            .poses()
            .last()
            .and_then(|g| Some((estimate.at(g.time)?.translation - g.pose.translation).norm()))
            .unwrap_or(f64::NAN);
        let percent = |e: f64, of: f64| if of > 0.0 { 100.0 * e / of } else { f64::NAN };
        Self {
            revolutions: log.revolutions,
            estimates: log.estimates,
            non_finite_points: log.non_finite_points,
            first_failure: log
                .failures
                .first()
                .map(|(stamp, why)| format!("at {:.2} s: {why}", *stamp as f64 * 1e-9)),
            wheel_scale: log.wheel_scale,
            path_m: path,
            distance_m: endpoint(&estimate),
            true_distance_m: endpoint(&relative),
            rpe_1m,
            rpe_10m,
            final_error_percent: percent(final_error, path),
            final_error_m: final_error,
            ape_rmse_m: ape.rmse,
            ape_max_m: ape.max,
            estimate,
            truth: relative,
        }
    }

    /// The figures for a person, a few lines.
    pub fn summary(&self) -> String {
        let mut out = format!(
            "  odometry: {} of {} revolutions registered; path {:.2} m, distance {:.3} m (true {:.3} m)\n",
            self.estimates, self.revolutions, self.path_m, self.distance_m, self.true_distance_m
        );
        out += &self.rpe_1m.line();
        out += &format!(
            "  odometry: final error {:.3} m = {:.2} % of the path, APE RMSE {:.3} m (max {:.3} m)\n",
            self.final_error_m, self.final_error_percent, self.ape_rmse_m, self.ape_max_m
        );
        out += &self.rpe_10m.line();
        if let Some(scale) = self.wheel_scale {
            out += &format!("  odometry: wheel scale {scale:.4} at the end\n");
        }
        if let Some(f) = &self.first_failure {
            out += &format!("  odometry: first revolution without an estimate {f}\n");
        }
        out
    }

    /// Writes `odometry.tum` (the estimate) and `ground_truth.tum` (the truth in the same
    /// frame) into `dir`; returns the path that failed with its error.
    pub fn write_tum(&self, dir: &Path) -> Result<(), (std::path::PathBuf, std::io::Error)> {
        for (name, t) in [
            ("odometry.tum", &self.estimate),
            ("ground_truth.tum", &self.truth),
        ] {
            let path = dir.join(name);
            let write = std::fs::File::create(&path)
                .map(std::io::BufWriter::new)
                .and_then(|mut f| {
                    write_tum(&mut f, t)?;
                    std::io::Write::flush(&mut f)
                });
            write.map_err(|e| (path, e))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_perfect_estimate_has_zero_errors_in_the_first_pose_frame() {
        // The truth starts away from the world origin, turned; the estimate starts at identity.
        let start = Pose::from_xyz_rpy([2.0, 1.0, 0.3], [0.0, 0.05, 0.7]);
        let mut truth = Trajectory::new();
        let mut log = OdometryLog::default();
        for k in 0..=40 {
            let t = 0.05 * k as f64;
            let step = Pose::from_xyz_rpy([t, 0.0, 0.0], [0.0; 3]);
            truth.push(t, start.compose(&step));
            if k % 2 == 1 {
                let moved = Pose::from_xyz_rpy([t - 0.05, 0.0, 0.0], [0.0; 3]);
                log.trajectory.push(t, moved);
            }
        }
        log.revolutions = 20;
        log.estimates = 20;
        let r = OdometryResult::evaluate(&log, &truth);
        assert!(r.final_error_m.abs() < 1e-9, "{r:?}");
        assert!(r.ape_rmse_m < 1e-9, "{r:?}");
        // 1.9 m of path: RPE pairs 1 m apart, none 10 m apart.
        assert!(r.rpe_1m.pairs > 0, "{r:?}");
        assert!(r.rpe_1m.percent.is_some_and(|p| p.abs() < 1e-9), "{r:?}");
        assert!(r.rpe_1m.deg.is_some_and(|d| d.abs() < 1e-9), "{r:?}");
        assert_eq!((r.rpe_10m.pairs, r.rpe_10m.percent), (0, None), "{r:?}");
        assert!(r.summary().contains("RPE/10 m none"), "{}", r.summary());
        assert!((r.distance_m - 1.9).abs() < 1e-9 && (r.true_distance_m - 1.9).abs() < 1e-9);
        // Scaled by 2 % the estimate reports it.
        let mut scaled = OdometryLog::default();
        for p in log.trajectory.poses() {
            let mut q = p.pose;
            q.translation *= 1.02;
            scaled.trajectory.push(p.time, q);
        }
        let r = OdometryResult::evaluate(&scaled, &truth);
        assert!((r.final_error_percent - 2.0).abs() < 1e-6, "{r:?}");
        // Each pair's error is 2 % of its distance, 1.0-1.1 m (poses 0.1 s apart at 1 m/s).
        let rpe = r.rpe_1m.percent.expect("pairs");
        assert!((2.0..2.2).contains(&rpe), "{r:?}");
    }
}
