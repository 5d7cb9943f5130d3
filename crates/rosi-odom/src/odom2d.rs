//! Planar scan-matching odometry: each scan is matched (point-to-line ICP) against a local map
//! made of the last few keyframe scans, from a motion prior.
//!
//! Frames: the output pose is the pose of the laser (scan) frame in the odometry frame, which
//! is the pose of the first scan. Units m, rad, s.

use std::collections::VecDeque;

use nalgebra::Point2;
use rosi_kinematics::{Pose2, wrap_angle};

use crate::icp2d::{Icp2dConfig, LineMap2, Match2, MatchError2, PosePrior2, match_scan};
use crate::se2;

/// Where the initial guess of each match comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionPrior2 {
    /// Scan matching alone: the last estimated velocity, held constant.
    ConstantVelocity,
    /// The wheel-odometry increment between the two scans.
    WheelOdometry,
}

/// Parameters of [`Odometry2d`].
#[derive(Debug, Clone, PartialEq)]
pub struct Odometry2dConfig {
    /// ICP parameters.
    pub icp: Icp2dConfig,
    /// Source of the initial guess and prior (default: the wheel odometry).
    pub prior: MotionPrior2,
    /// Standard deviation of the predicted position per scan (m) and heading (rad) for the
    /// constant-velocity prior.
    pub constant_velocity_sigma: (f64, f64),
    /// The same for the wheel-odometry prior.
    pub wheel_odometry_sigma: (f64, f64),
    /// Standard deviation of a range reading, m (weighs the prior against the points).
    pub range_sigma: f64,
    /// Ranges below this are dropped, m.
    pub min_range: f64,
    /// Ranges at or above this are dropped (no return), m.
    pub max_range: f64,
    /// A new keyframe is taken after this much travel since the last one, m.
    pub keyframe_distance: f64,
    /// ... or after this much turning, rad.
    pub keyframe_angle: f64,
    /// Keyframes kept in the local map.
    pub keyframes: usize,
    /// Map points closer than this to an already kept map point are dropped, m.
    pub map_resolution: f64,
    /// Neighbours used for a map normal.
    pub normal_neighbours: usize,
    /// Radius of the neighbourhood of a map normal, m.
    pub normal_radius: f64,
}

impl Default for Odometry2dConfig {
    fn default() -> Self {
        Self {
            icp: Icp2dConfig::default(),
            prior: MotionPrior2::WheelOdometry,
            constant_velocity_sigma: (0.2, 0.2),
            wheel_odometry_sigma: (0.02, 0.02),
            range_sigma: 0.015,
            min_range: 0.05,
            max_range: 40.0,
            keyframe_distance: 0.3,
            keyframe_angle: 0.2,
            keyframes: 5,
            map_resolution: 0.03,
            normal_neighbours: 6,
            normal_radius: 0.4,
        }
    }
}

/// Why a scan gave no pose.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NoEstimate2 {
    /// Too few valid ranges to match.
    #[error("only {valid} valid ranges in the scan")]
    TooFewPoints {
        /// Valid ranges.
        valid: usize,
    },
    /// The scan time does not increase.
    #[error("scan time {time} s is not after the previous scan's {previous} s")]
    TimeNotIncreasing {
        /// Time of this scan, s.
        time: f64,
        /// Time of the previous scan, s.
        previous: f64,
    },
    /// The matcher failed.
    #[error("scan matching failed: {0}")]
    Match(#[from] MatchError2),
}

/// A scan accepted by [`Odometry2d`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate2 {
    /// Pose of the scan frame in the odometry frame.
    pub pose: Pose2,
    /// The matcher's result (`None` for the first scan, which starts the map).
    pub matched: Option<Match2>,
    /// Non-finite ranges dropped from the scan.
    pub dropped_non_finite: usize,
}

/// Converts ranges to points in the laser frame (m); returns the points and the number of
/// non-finite ranges. Ranges outside `[min_range, max_range)` are "no return" and dropped.
pub fn scan_to_points(
    ranges: &[f64],
    angle_min: f64,
    angle_increment: f64,
    min_range: f64,
    max_range: f64,
) -> (Vec<Point2<f64>>, usize) {
    let mut non_finite = 0;
    let points = ranges
        .iter()
        .enumerate()
        .filter_map(|(i, &r)| {
            if !r.is_finite() {
                non_finite += 1;
                return None;
            }
            (r >= min_range && r < max_range).then(|| {
                let a = angle_min + i as f64 * angle_increment;
                Point2::new(r * a.cos(), r * a.sin())
            })
        })
        .collect();
    (points, non_finite)
}

/// The planar odometry state: pose, velocity and local keyframe map.
pub struct Odometry2d {
    config: Odometry2dConfig,
    pose: Pose2,
    /// Last increment (in the previous scan frame) and its duration, s.
    velocity: Option<(Pose2, f64)>,
    last: Option<(f64, Option<Pose2>)>,
    keyframes: VecDeque<(Pose2, Vec<Point2<f64>>)>,
    map: Option<LineMap2>,
}

impl Odometry2d {
    /// A new odometry with no scan yet; the first scan defines the odometry frame.
    pub fn new(config: Odometry2dConfig) -> Self {
        Self {
            config,
            pose: Pose2::default(),
            velocity: None,
            last: None,
            keyframes: VecDeque::new(),
            map: None,
        }
    }

    /// The current pose estimate.
    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// Processes one scan taken at `time` (s) with ranges `ranges` (m), beams from `angle_min`
    /// every `angle_increment` (rad), and optionally the wheel-odometry pose at that time
    /// (needed by [`MotionPrior2::WheelOdometry`]; without it the constant-velocity prior is
    /// used). On "no estimate" the state moves on by the prior and the caller gets the reason.
    pub fn process(
        &mut self,
        time: f64,
        ranges: &[f64],
        angle_min: f64,
        angle_increment: f64,
        odom: Option<Pose2>,
    ) -> Result<Estimate2, NoEstimate2> {
        let c = &self.config;
        let (points, dropped_non_finite) =
            scan_to_points(ranges, angle_min, angle_increment, c.min_range, c.max_range);
        let Some((last_time, last_odom)) = self.last else {
            if points.len() < c.icp.min_correspondences {
                return Err(NoEstimate2::TooFewPoints {
                    valid: points.len(),
                });
            }
            self.last = Some((time, odom));
            self.add_keyframe(points);
            return Ok(Estimate2 {
                pose: self.pose,
                matched: None,
                dropped_non_finite,
            });
        };
        let dt = time - last_time;
        if dt.is_nan() || dt <= 0.0 {
            return Err(NoEstimate2::TimeNotIncreasing {
                time,
                previous: last_time,
            });
        }
        let (increment, (sigma_t, sigma_r)) = match (c.prior, last_odom, odom) {
            (MotionPrior2::WheelOdometry, Some(a), Some(b)) => {
                (se2::between(&a, &b), c.wheel_odometry_sigma)
            }
            _ => match self.velocity {
                Some((d, d_dt)) => {
                    let s = dt / d_dt;
                    let d = Pose2::new(d.x * s, d.y * s, wrap_angle(d.yaw * s));
                    (d, c.constant_velocity_sigma)
                }
                None => (Pose2::default(), c.constant_velocity_sigma),
            },
        };
        let predicted = se2::compose(&self.pose, &increment);
        let prior = PosePrior2 {
            pose: predicted,
            sigma_translation: sigma_t,
            sigma_rotation: sigma_r,
            sigma_point: c.range_sigma,
        };
        self.last = Some((time, odom));
        let result = if points.len() < c.icp.min_correspondences {
            Err(NoEstimate2::TooFewPoints {
                valid: points.len(),
            })
        } else {
            match &self.map {
                Some(map) => match_scan(map, &points, &prior, &c.icp).map_err(NoEstimate2::from),
                None => Err(NoEstimate2::TooFewPoints { valid: 0 }),
            }
        };
        let new_pose = result.as_ref().map(|m| m.pose).unwrap_or(predicted);
        self.velocity = Some((se2::between(&self.pose, &new_pose), dt));
        self.pose = new_pose;
        let matched = match result {
            Ok(m) => m,
            Err(e) => {
                // Lost: restart the local map from this scan at the predicted pose.
                if points.len() >= self.config.icp.min_correspondences {
                    self.keyframes.clear();
                    self.add_keyframe(points);
                }
                return Err(e);
            }
        };
        let kf_pose = self.keyframes.back().map(|(p, _)| *p).unwrap_or_default();
        let since = se2::between(&kf_pose, &self.pose);
        if since.x.hypot(since.y) > self.config.keyframe_distance
            || since.yaw.abs() > self.config.keyframe_angle
        {
            self.add_keyframe(points);
        }
        Ok(Estimate2 {
            pose: self.pose,
            matched: Some(matched),
            dropped_non_finite,
        })
    }

    fn add_keyframe(&mut self, points: Vec<Point2<f64>>) {
        let world: Vec<Point2<f64>> = points
            .iter()
            .map(|p| se2::transform(&self.pose, p))
            .collect();
        self.keyframes.push_back((self.pose, world));
        while self.keyframes.len() > self.config.keyframes.max(1) {
            self.keyframes.pop_front();
        }
        // Newest keyframe first, so thinning keeps the freshest points.
        let mut kept: Vec<Point2<f64>> = Vec::new();
        let r2 = self.config.map_resolution.powi(2);
        let mut grid = rustc_hash::FxHashMap::<(i64, i64), Vec<usize>>::default();
        let cell = self.config.map_resolution.max(1e-3);
        for (_, pts) in self.keyframes.iter().rev() {
            for p in pts {
                let key = ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
                let close = (-1..=1).any(|dx| {
                    (-1..=1).any(|dy| {
                        grid.get(&(key.0 + dx, key.1 + dy))
                            .is_some_and(|v| v.iter().any(|&i| (kept[i] - p).norm_squared() < r2))
                    })
                });
                if !close {
                    grid.entry(key).or_default().push(kept.len());
                    kept.push(*p);
                }
            }
        }
        self.map = LineMap2::new(
            kept,
            self.config.normal_neighbours,
            self.config.normal_radius,
        );
    }
}
