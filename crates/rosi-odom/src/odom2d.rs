//! Planar scan-matching odometry: each scan is matched (point-to-line ICP) against a local map
//! made of the last few keyframe scans, from a motion prior. Without wheel odometry the match
//! starts from a correlative search around the constant-velocity prediction
//! ([`crate::correlative`]), which misses every turn begun since the last scan. Where the match
//! fails, it is retried over a range of headings (the wheel odometry's heading is the part of
//! the prior that goes wrong in fast turns), keeping the match with the most correspondences,
//! or without wheel odometry the one likeliest on the search's grid if likelier than the
//! search's own pose ([`HeadingChoice`]), which is where the pose goes if none is kept. After a
//! gap in a log without wheel odometry, every pose the robot can have reached is searched too
//! ([`Odometry2dConfig::laser_only_gap`]). A match that moves the scan faster than the
//! robot can is rejected as a false minimum; the local map is restarted only after several
//! failures in a row.
//!
//! Frames: the output pose is the pose of the laser (scan) frame in the odometry frame, which
//! is the pose of the first scan. Units m, rad, s.

use std::collections::VecDeque;

use nalgebra::{Point2, Vector2};
use rosi_kinematics::{Pose2, wrap_angle};

use crate::correlative::{LikelihoodGrid, LikelihoodModel, SearchWindow};
use crate::icp2d::{
    HeadingChoice, Icp2dConfig, LineMap2, Match2, MatchError2, PosePrior2, PriorSigma2, match_scan,
    match_scan_with_heading_search,
};
use crate::se2;

/// Where the initial guess of each match comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MotionPrior2 {
    /// Scan matching alone: the velocity estimated over the last
    /// [`Odometry2dConfig::velocity_baseline`], held constant.
    ConstantVelocity,
    /// The wheel-odometry increment between the two scans.
    WheelOdometry,
}

impl std::fmt::Display for MotionPrior2 {
    /// The name the parameter file gives it (`prior = "..."`).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            MotionPrior2::ConstantVelocity => "constant-velocity",
            MotionPrior2::WheelOdometry => "wheel-odometry",
        })
    }
}

/// Parameters of [`Odometry2d`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Odometry2dConfig {
    /// ICP parameters.
    pub icp: Icp2dConfig,
    /// Source of the initial guess and prior (default: the wheel odometry).
    pub prior: MotionPrior2,
    /// Standard deviations of the constant-velocity prediction per scan.
    pub constant_velocity_sigma: PriorSigma2,
    /// The constant velocity is the motion since the newest pose at least this old, s (0, or
    /// NaN or negative: the last scan's increment). Default [`MIN_BOUND_INTERVAL`], 0.5 s, 2-3
    /// scans: a log's stamps are not exact to a scan period (`intel` stamps some 1-10 ms apart
    /// that are 0.2 s apart), and one scan's increment over its stamps' interval made a
    /// velocity that threw the predictions off. On `intel` laser-only the path went from 1301 m
    /// to 530 m (the wheels' 508 m) and no match was rejected as implausible (297 before); see
    /// rosi-odom's README.
    pub velocity_baseline: f64,
    /// Standard deviations of the wheel-odometry prediction per scan. Isotropic by default:
    /// on `aces` a tighter sideways deviation (2-5 mm) lowered the short-relation error by
    /// 0.5 mm but raised the long-term heading drift.
    pub wheel_odometry_sigma: PriorSigma2,
    /// Position of the laser in the frame whose motion the wheel odometry reports (the robot's
    /// turning centre), m: in a turn the laser, ahead of that centre, also moves sideways. A
    /// Carmen log's `robot_frontlaser_offset` may not be the real one;
    /// [`crate::run2d::calibrate_laser_offset`] measures it from a log.
    pub laser_offset: Vector2<f64>,
    /// Without wheel odometry each scan is first placed by a correlative search of this window
    /// around the constant-velocity prediction, then refined by ICP. Default +-0.25 m (every
    /// 5 cm cell) and +-25 degrees every 0.25 degree: a turn rate that changes by the `aces`
    /// robot's largest 1.7 rad/s within a 0.2 s scan period moves the heading 19 degrees from
    /// the prediction. In a corridor the heading and the placement along it go together (at
    /// 1084.46 s on `aces` the likeliest placement moves 0.22 m along per degree of heading,
    /// from the far end's clutter at 10 m), so a heading step of a degree put the search up to
    /// 0.11 m off along the corridor, where point-to-line ICP, sliding along the walls, does
    /// not bring it back. A quarter degree keeps that within a cell. Over twelve starts a scan
    /// apart all relations went from 0.127-0.363 m (mean 0.186 m) to 0.122-0.199 m (mean
    /// 0.147 m); half a degree gave a mean of 0.173 m, an eighth 0.155 m. It cost time: the
    /// laser-only bench's median went from 0.36 to 0.83 ms per scan, 0.46-0.49 ms since the
    /// search bounds groups of headings (`correlative/search.rs`), 0.35-0.37 ms since ICP
    /// takes most correspondences from the map's neighbourhoods (`icp2d/nearest.rs`; the same
    /// poses).
    pub laser_only_window: SearchWindow,
    /// Without wheel odometry, a scan more than this after the one before it (s) is also
    /// placed by a search of every pose the robot can have reached since: every heading
    /// within [`Self::max_turn_rate`] times the interval (up to a half turn), with no heading
    /// prior, and every translation within [`Self::max_speed`] times it (up to half the
    /// map's grid), refined by ICP; that match is kept where the scan is likelier under it on
    /// the search's grid than under the window's. A constant velocity says little about the
    /// motion over a gap in the log: `intel` has 1409 gaps above 0.5 s among 13631 scans, up
    /// to 3.5 s. Default [`MIN_BOUND_INTERVAL`], 0.5 s, twice a scan period (which the window
    /// is made for); infinite: never. On `intel` laser-only the end went from 26.4 to 0.22 m
    /// from the start (with the wheels: 0.29 m); `aces` has two such gaps and keeps its
    /// figures. Searching headings alone took it to 7.2 m (gaps of 0.3 s: 7.0 m, 1 s:
    /// 14.8 m), and at every scan (0) made 8 false matches on `aces` (all relations 0.127 ->
    /// 0.162 m).
    pub laser_only_gap: f64,
    /// Step between the headings of that search, rad. Default 1 degree, coarser than the
    /// window's: it tries up to a half turn, and ICP refines its pose. At the window's quarter
    /// degree `intel` laser-only took 58 s instead of 25 s (21 s instead of 12 s with the
    /// search of 2026-12-22) and ended 0.44 m from its start (0.41 m at a degree).
    pub laser_only_gap_heading_step: f64,
    /// The map's likelihood grid for that search.
    pub likelihood: LikelihoodModel,
    /// Standard deviation of a range reading, m (weighs the prior against the points).
    pub range_sigma: f64,
    /// A match that moves the scan faster than this since the previous scan is rejected as a
    /// false minimum (in a symmetric scene a fallback heading search can settle a whole room
    /// off), m/s. 2 m/s is above any indoor robot's top speed (`aces`' wheels reach 0.92 m/s).
    pub max_speed: f64,
    /// ... or turns it faster than this, rad/s: 3 rad/s (172 degrees/s; `aces`' wheels reach
    /// 1.67 rad/s). Both bounds are taken over at least [`MIN_BOUND_INTERVAL`], as stamps
    /// are not that exact.
    pub max_turn_rate: f64,
    /// Ranges below this are dropped, m.
    pub min_range: f64,
    /// Ranges at or above this are dropped (no return), m.
    pub max_range: f64,
    /// A new keyframe is taken after this much travel since the last one, m. Each keyframe is
    /// a link whose matching error stays in the trajectory, so fewer links drift less; 1 m
    /// (2-4 s at the 0.25-0.5 m/s of an indoor robot) still leaves an indoor scene of 2-10 m
    /// ranges mostly overlapping its predecessor.
    pub keyframe_distance: f64,
    /// ... or after this much turning, rad: 0.2 rad (11 degrees) keeps about 94 % of a
    /// 180-degree field of view overlapping.
    pub keyframe_angle: f64,
    /// Keyframes kept in the local map: 8 at [`Self::keyframe_distance`] apart span about 7 m
    /// of travel (fewer in turns), so a wall is seen from several viewpoints (denser and less
    /// noisy than one scan at 1 degree beam spacing) and a new keyframe is registered to a map
    /// older than its last few links. On `aces`, 4 keyframes gave 0.15-0.33 m over all
    /// relations in five runs started a scan apart, 8 gave 0.125-0.149 m (short relations
    /// 0.0328 and 0.0333 m).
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
            constant_velocity_sigma: PriorSigma2::isotropic(0.2, 0.2),
            velocity_baseline: MIN_BOUND_INTERVAL,
            wheel_odometry_sigma: PriorSigma2::isotropic(0.01, 0.02),
            laser_offset: Vector2::zeros(),
            laser_only_window: SearchWindow {
                half_translation: 0.25,
                half_heading: 25f64.to_radians(),
                heading_step: 0.25f64.to_radians(),
            },
            laser_only_gap: MIN_BOUND_INTERVAL,
            laser_only_gap_heading_step: 1f64.to_radians(),
            likelihood: LikelihoodModel::default(),
            range_sigma: 0.015,
            max_speed: 2.0,
            max_turn_rate: 3.0,
            min_range: 0.05,
            max_range: 40.0,
            keyframe_distance: 1.0,
            keyframe_angle: 0.2,
            keyframes: 8,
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
    /// The scan time is NaN or infinite (the state is left as it was).
    #[error("scan time {time} s is not finite")]
    NonFiniteTime {
        /// The time given, s.
        time: f64,
    },
    /// The beams' angles are NaN or infinite, so no range has a direction (the state is left
    /// as it was).
    #[error("beam angles not finite: first {angle_min} rad, increment {angle_increment} rad")]
    NonFiniteBeams {
        /// The first beam's angle given, rad.
        angle_min: f64,
        /// The increment given, rad.
        angle_increment: f64,
    },
    /// The wheel odometry pose given with the scan is NaN or infinite (the state is left as
    /// it was: a NaN increment would carry into every later pose).
    #[error("wheel odometry pose ({x}, {y}, {yaw}) not finite")]
    NonFiniteOdometry {
        /// The pose given, m.
        x: f64,
        /// The pose given, m.
        y: f64,
        /// The pose given, rad.
        yaw: f64,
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
    /// The match moves the scan faster than the robot can ([`Odometry2dConfig::max_speed`],
    /// [`Odometry2dConfig::max_turn_rate`]): a false minimum.
    #[error(
        "the match implies {speed:.2} m/s and {turn_rate:.2} rad/s since the previous scan, \
         faster than the robot moves"
    )]
    ImplausibleMotion {
        /// Speed the match implies, m/s.
        speed: f64,
        /// Turn rate the match implies, rad/s.
        turn_rate: f64,
    },
}

impl NoEstimate2 {
    /// The reason without its figures, for counting reasons over a log.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::TooFewPoints { .. } => "too few valid ranges",
            Self::NonFiniteTime { .. } => "time not finite",
            Self::NonFiniteBeams { .. } => "beam angles not finite",
            Self::NonFiniteOdometry { .. } => "wheel odometry not finite",
            Self::TimeNotIncreasing { .. } => "time not increasing",
            Self::Match(MatchError2::TooFewCorrespondences { .. }) => "too few correspondences",
            Self::Match(MatchError2::Degenerate { .. }) => "degenerate geometry",
            Self::ImplausibleMotion { .. } => "implausible motion",
        }
    }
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
    /// The poses of the last scans and their times (s), back to the newest at least
    /// [`Odometry2dConfig::velocity_baseline`] old: the constant velocity's baseline.
    recent: VecDeque<(f64, Pose2)>,
    last: Option<(f64, Option<Pose2>)>,
    keyframes: VecDeque<(Pose2, Vec<Point2<f64>>)>,
    map: Option<LineMap2>,
    /// The likelihood grid of `map` for the correlative search, made when first needed.
    grid: Option<LikelihoodGrid>,
    /// Whether `grid` is of the current `map` (a stale one is kept for its memory).
    grid_is_current: bool,
    /// Scans in a row without estimate.
    failures: usize,
}

/// Scans in a row without estimate after which the local map is restarted. Three scans are
/// 0.4-0.75 s at 4-7 Hz, at most 0.75 m at an indoor robot's 1 m/s: well within the span of
/// the map (about `keyframes * keyframe_distance`), which therefore still overlaps them.
const MAX_FAILURES: usize = 3;

/// Shortest interval over which [`Odometry2dConfig::max_speed`] and
/// [`Odometry2dConfig::max_turn_rate`] bound a match, s, so that by default a scan may move
/// 1 m and 1.5 rad from the one before it however close their stamps. A log's stamps can be
/// off by more than a scan period: `intel` stamps scans 1-10 ms apart between which its wheels
/// moved 0.2-0.3 m, and steps its `ODOM` stamps back by 0.26 s once a second.
pub const MIN_BOUND_INTERVAL: f64 = 0.5;

/// The speed (m/s) and the absolute turn rate (rad/s) of moving by `step` in `interval` (s).
fn rates(step: &Pose2, interval: f64) -> (f64, f64) {
    (step.x.hypot(step.y) / interval, step.yaw.abs() / interval)
}

/// The step over `dt` (s) of a robot that moved by `d` over `d_dt` (s, in the frame of its
/// pose then) and goes on at the same speed and turn rate, each held within `max_speed` (m/s)
/// and `max_turn_rate` (rad/s): a log's stamps can put two scans 1-10 ms apart that are a scan
/// period apart (`intel`), and a velocity over that time, held, would throw every later
/// prediction off. Over a turn the chord of `d` points half its turn ahead of the first pose,
/// and the step's chord half the step's turn ahead of the last: the chord is turned back by the
/// difference.
fn constant_velocity_step(
    d: &Pose2,
    d_dt: f64,
    dt: f64,
    max_speed: f64,
    max_turn_rate: f64,
) -> Pose2 {
    let (speed, turn_rate) = rates(d, d_dt);
    let s = dt / d_dt;
    let (st, sr) = (
        s * (max_speed / speed).min(1.0),
        s * (max_turn_rate / turn_rate).min(1.0),
    );
    let yaw = d.yaw * sr;
    let chord = se2::rotate(
        &Pose2::new(0.0, 0.0, 0.5 * (yaw - d.yaw)),
        &Vector2::new(d.x, d.y),
    );
    Pose2::new(chord.x * st, chord.y * st, wrap_angle(yaw))
}

impl Odometry2d {
    /// A new odometry with no scan yet; the first scan defines the odometry frame.
    pub fn new(config: Odometry2dConfig) -> Self {
        Self {
            config,
            pose: Pose2::default(),
            recent: VecDeque::new(),
            last: None,
            keyframes: VecDeque::new(),
            map: None,
            grid: None,
            grid_is_current: false,
            failures: 0,
        }
    }

    /// The current pose estimate.
    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// Processes one scan taken at `time` (s) with ranges `ranges` (m), beams from `angle_min`
    /// every `angle_increment` (rad), and optionally the wheel-odometry pose at that time
    /// (needed by [`MotionPrior2::WheelOdometry`]; without it the constant-velocity prior is
    /// used). On "no estimate" the state moves on by the prior and the caller gets the reason;
    /// a non-finite time, beam angle or odometry pose is refused before anything moves.
    pub fn process(
        &mut self,
        time: f64,
        ranges: &[f64],
        angle_min: f64,
        angle_increment: f64,
        odom: Option<Pose2>,
    ) -> Result<Estimate2, NoEstimate2> {
        if !time.is_finite() {
            return Err(NoEstimate2::NonFiniteTime { time });
        }
        if !(angle_min.is_finite() && angle_increment.is_finite()) {
            return Err(NoEstimate2::NonFiniteBeams {
                angle_min,
                angle_increment,
            });
        }
        if let Some(p) = odom.filter(|p| !p.is_finite()) {
            return Err(NoEstimate2::NonFiniteOdometry {
                x: p.x,
                y: p.y,
                yaw: p.yaw,
            });
        }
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
            self.recent.push_back((time, self.pose));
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
        let wheels = match (c.prior, last_odom, odom) {
            (MotionPrior2::WheelOdometry, Some(a), Some(b)) => {
                Some(se2::between_mounted(&a, &b, &c.laser_offset))
            }
            _ => None,
        };
        let velocity = self
            .recent
            .front()
            .filter(|(t, _)| *t < last_time)
            .map(|(t, p)| (se2::between(p, &self.pose), last_time - t));
        let (increment, sigma) = match (wheels, velocity) {
            (Some(increment), _) => (increment, c.wheel_odometry_sigma),
            (None, Some((d, d_dt))) => (
                constant_velocity_step(&d, d_dt, dt, c.max_speed, c.max_turn_rate),
                c.constant_velocity_sigma,
            ),
            (None, None) => (Pose2::default(), c.constant_velocity_sigma),
        };
        let predicted = se2::compose(&self.pose, &increment);
        if wheels.is_none() && !self.grid_is_current {
            let stale = self.grid.take();
            self.grid = self
                .map
                .as_ref()
                .and_then(|m| LikelihoodGrid::reusing(stale, m.points(), c.likelihood));
            self.grid_is_current = true;
        }
        let searched = match (&self.grid, wheels) {
            (Some(grid), None) if points.len() >= c.icp.min_correspondences => {
                grid.search(&points, &predicted, &c.laser_only_window, &sigma)
            }
            _ => None,
        };
        let prior = PosePrior2 {
            pose: searched.unwrap_or(predicted),
            sigma,
            sigma_point: c.range_sigma,
        };
        self.last = Some((time, odom));
        let result = if points.len() < c.icp.min_correspondences {
            Err(NoEstimate2::TooFewPoints {
                valid: points.len(),
            })
        } else {
            match &self.map {
                // Where the prior fails, its heading is the likeliest culprit: the odometry
                // and the laser are stamped by separate processes, so in a fast turn the
                // odometry's heading increment can be off by about the whole turn of a step.
                Some(map) => match_scan_with_heading_search(
                    map,
                    &points,
                    &prior,
                    increment.yaw.abs() + 3.0 * sigma.heading,
                    &c.icp,
                    match (&self.grid, searched) {
                        (Some(grid), Some(seed)) => HeadingChoice::Likeliest { grid, seed },
                        _ => HeadingChoice::MostCorrespondences,
                    },
                )
                .map_err(NoEstimate2::from)
                .and_then(|m| self.plausible(m, dt)),
                None => Err(NoEstimate2::TooFewPoints { valid: 0 }),
            }
        };
        // The pose the state takes after `result`.
        let taken = |result: &Result<Match2, NoEstimate2>| match result {
            Ok(m) => m.pose,
            // The scene did not fix a match from the search's pose, the likeliest of its
            // window (or the prediction where there was no search).
            Err(NoEstimate2::Match(_)) => prior.pose,
            // A false minimum or too few points: the prediction.
            Err(_) => predicted,
        };
        // After a gap, the search of every pose the robot can have reached, where the
        // scan is likelier under its match than under the pose the state would take without
        // it, and that match is plausible.
        let kept = taken(&result);
        let result = searched
            .and_then(|_| self.gap_match(&points, &predicted, &sigma, dt, &kept))
            .and_then(|wide| self.plausible(wide, dt).ok())
            .map_or(result, Ok);
        let new_pose = taken(&result);
        self.pose = new_pose;
        self.recent.push_back((time, new_pose));
        // NaN and negative baselines are 0 (`max` takes the number).
        let baseline = self.config.velocity_baseline.max(0.0);
        while self.recent.len() > 2 && self.recent[1].0 <= time - baseline {
            self.recent.pop_front();
        }
        let matched = match result {
            Ok(m) => {
                self.failures = 0;
                m
            }
            Err(e) => {
                // One failed scan keeps the map (it still overlaps the next scans); after
                // `MAX_FAILURES` in a row the robot is lost: restart the local map from this
                // scan at the predicted pose.
                self.failures += 1;
                if self.failures >= MAX_FAILURES
                    && points.len() >= self.config.icp.min_correspondences
                {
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

    /// Without wheel odometry, more than [`Odometry2dConfig::laser_only_gap`] (`dt`, s) after
    /// the last scan: the match from the correlative search of every heading within
    /// `max_turn_rate * dt` of the prediction (every `laser_only_gap_heading_step`, no heading
    /// prior) and every translation within `max_speed * dt` of it (up to half the grid), if
    /// the scan is likelier under it than at `kept`, the pose the state takes without it, on
    /// the search's grid.
    fn gap_match(
        &self,
        points: &[Point2<f64>],
        predicted: &Pose2,
        sigma: &PriorSigma2,
        dt: f64,
        kept: &Pose2,
    ) -> Option<Match2> {
        let c = &self.config;
        // A NaN gap, as an infinite one, never searches.
        (dt > c.laser_only_gap).then_some(())?;
        let (grid, map) = (self.grid.as_ref()?, self.map.as_ref()?);
        // The robot can be anywhere within `max_speed * dt` of the prediction's start, and
        // a scan matches only where it overlaps the map: within the grid.
        let reach = (c.max_speed * dt).min(0.5 * grid.side().max());
        let window = SearchWindow {
            half_translation: c.laser_only_window.half_translation.max(reach),
            half_heading: (c.max_turn_rate * dt).min(std::f64::consts::PI),
            heading_step: c.laser_only_gap_heading_step,
        };
        let free = PriorSigma2 {
            heading: f64::INFINITY,
            ..*sigma
        };
        let seed = grid.search(points, predicted, &window, &free)?;
        let prior = PosePrior2 {
            pose: seed,
            sigma: free,
            sigma_point: c.range_sigma,
        };
        let matched = match_scan(map, points, &prior, &c.icp).ok()?;
        (grid.scan_score(points, &matched.pose) > grid.scan_score(points, kept)).then_some(matched)
    }

    /// `matched` if the motion it implies since the last pose, over `dt` (s), is within the
    /// robot's bounds.
    fn plausible(&self, matched: Match2, dt: f64) -> Result<Match2, NoEstimate2> {
        let step = se2::between(&self.pose, &matched.pose);
        let (speed, turn_rate) = rates(&step, dt.max(MIN_BOUND_INTERVAL));
        if speed > self.config.max_speed || turn_rate > self.config.max_turn_rate {
            return Err(NoEstimate2::ImplausibleMotion { speed, turn_rate });
        }
        Ok(matched)
    }

    fn add_keyframe(&mut self, points: Vec<Point2<f64>>) {
        let place = se2::Placement::new(&self.pose);
        let world: Vec<Point2<f64>> = points.iter().map(|p| place.apply(p)).collect();
        self.keyframes.push_back((self.pose, world));
        self.grid_is_current = false;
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

#[cfg(test)]
mod tests {
    use super::*;

    const ANGLE_MIN: f64 = -std::f64::consts::FRAC_PI_2;
    const INCREMENT: f64 = std::f64::consts::PI / 180.0;

    /// Ranges of 180 beams from `(x, y)` (heading 0) in a 6 m x 4 m room centred on the
    /// origin, m.
    fn room_ranges_from(x: f64, y: f64) -> Vec<f64> {
        room_ranges_around(&Pose2::new(x, y, 0.0), 180)
    }

    /// Sine and cosine of the direction of beam `i` from `pose`, the first at [`ANGLE_MIN`].
    fn beam_direction(pose: &Pose2, i: usize) -> (f64, f64) {
        (pose.yaw + ANGLE_MIN + i as f64 * INCREMENT).sin_cos()
    }

    /// Ranges of `beams` beams 1 degree apart from `pose`, the first at [`ANGLE_MIN`], in the
    /// room of [`room_ranges_from`], m.
    fn room_ranges_around(pose: &Pose2, beams: usize) -> Vec<f64> {
        let (x, y) = (pose.x, pose.y);
        // Distance along a beam of direction `d` from `p` to the wall at +-`half`.
        let to_wall = |d: f64, p: f64, half: f64| {
            if d.abs() > 1e-12 {
                (half.copysign(d) - p) / d
            } else {
                f64::INFINITY
            }
        };
        (0..beams)
            .map(|i| {
                let (s, c) = beam_direction(pose, i);
                to_wall(c, x, 3.0).min(to_wall(s, y, 2.0))
            })
            .collect()
    }

    /// [`room_ranges_around`] with a 1 m x 0.6 m box in the room's corner at (-3, -2), which
    /// tells the room's ends apart, m.
    fn boxed_room_ranges_around(pose: &Pose2, beams: usize) -> Vec<f64> {
        let (lo, hi) = (Vector2::new(-2.5, -1.8), Vector2::new(-1.5, -1.2));
        room_ranges_around(pose, beams)
            .into_iter()
            .enumerate()
            .map(|(i, range)| {
                // The slabs' entry and exit distances along the beam.
                let (s, c) = beam_direction(pose, i);
                let (mut near, mut far) = (0.0_f64, f64::INFINITY);
                for (o, d, lo, hi) in [(pose.x, c, lo.x, hi.x), (pose.y, s, lo.y, hi.y)] {
                    let (a, b) = ((lo - o) / d, (hi - o) / d);
                    near = near.max(a.min(b));
                    far = far.min(a.max(b));
                }
                if near <= far { range.min(near) } else { range }
            })
            .collect()
    }

    /// Ranges of 180 beams from the centre of the room of [`room_ranges_from`], m.
    fn room_ranges() -> Vec<f64> {
        room_ranges_from(0.0, 0.0)
    }

    /// A match that moves the scan 1.2 m in 0.1 s is rejected (2.4 m/s over the shortest
    /// bound interval of 0.5 s), and the pose stays at the prediction; the same scan 1 s later
    /// (1.2 m/s) is accepted.
    #[test]
    fn a_match_faster_than_the_robot_is_rejected() {
        let mut odom = Odometry2d::new(Odometry2dConfig {
            prior: MotionPrior2::ConstantVelocity,
            ..Odometry2dConfig::default()
        });
        odom.process(0.0, &room_ranges(), ANGLE_MIN, INCREMENT, None)
            .expect("first scan");
        let moved = room_ranges_from(1.2, 0.0);
        let r = odom.process(0.1, &moved, ANGLE_MIN, INCREMENT, None);
        let Err(NoEstimate2::ImplausibleMotion { speed, turn_rate }) = r else {
            panic!("{r:?}");
        };
        assert!((speed - 2.4).abs() < 0.02 && turn_rate < 0.02, "{r:?}");
        assert!(odom.pose().x.abs() < 1e-9, "{:?}", odom.pose());
        let e = odom
            .process(1.1, &moved, ANGLE_MIN, INCREMENT, None)
            .expect("1.2 m/s is plausible");
        assert!(
            (e.pose.x - 1.2).abs() < 0.01 && e.pose.y.abs() < 0.01,
            "{e:?}"
        );
    }

    /// Where ICP cannot fix a match from the correlative search's pose (here: fewer
    /// correspondences than asked for), the scan gives no estimate and the pose moves to the
    /// search's pose, the likeliest of its window, rather than to the bare prediction.
    #[test]
    fn without_a_match_the_pose_moves_to_the_searched_pose() {
        let mut odom = Odometry2d::new(Odometry2dConfig {
            prior: MotionPrior2::ConstantVelocity,
            icp: Icp2dConfig {
                min_correspondences: 179,
                ..Icp2dConfig::default()
            },
            ..Odometry2dConfig::default()
        });
        odom.process(0.0, &room_ranges(), ANGLE_MIN, INCREMENT, None)
            .expect("first scan");
        let r = odom.process(0.5, &room_ranges_from(0.2, 0.0), ANGLE_MIN, INCREMENT, None);
        assert!(matches!(r, Err(NoEstimate2::Match(_))), "{r:?}");
        let p = odom.pose();
        assert!((p.x - 0.2).abs() < 0.03 && p.y.abs() < 0.03, "{p:?}");
    }

    /// After a 2 s gap in which the robot moved 3 m and turned 69 degrees, beyond the window
    /// around the constant-velocity prediction (standing still), the heading search's reach
    /// and ICP's capture, the search of every pose within reach places the scan; with it off
    /// (`laser_only_gap` infinite) the scan is not placed at its pose. (Nor was it, checked by
    /// editing the search, with the translations left to the window: every heading alone.)
    ///
    /// The scans see all around (360 beams), so that the map holds the whole room: of a
    /// 180-degree view, the turned scan fits the half of the room first seen better at a
    /// wrong pose (147 of 180 points within 1.5 mm) than at its own, where a third of it
    /// falls outside that half. A box in a corner tells the room's ends apart.
    #[test]
    fn after_a_gap_every_pose_within_reach_is_searched() {
        let start = Pose2::new(2.0, 1.0, 0.0);
        let turned = Pose2::new(-1.0, 0.5, 1.2);
        let run = |laser_only_gap: f64| {
            let mut odom = Odometry2d::new(Odometry2dConfig {
                prior: MotionPrior2::ConstantVelocity,
                laser_only_gap,
                ..Odometry2dConfig::default()
            });
            let still = boxed_room_ranges_around(&start, 360);
            for time in [0.0, 0.2] {
                odom.process(time, &still, ANGLE_MIN, INCREMENT, None)
                    .expect("matched");
            }
            let scan = boxed_room_ranges_around(&turned, 360);
            let r = odom.process(2.2, &scan, ANGLE_MIN, INCREMENT, None);
            (r, odom.pose())
        };
        let gap = Odometry2dConfig::default().laser_only_gap;
        let (r, pose) = run(gap);
        r.expect("placed");
        // The odometry frame is the first scan's pose.
        let truth = se2::between(&start, &turned);
        let off = |p: &Pose2| (p.x - truth.x).hypot(p.y - truth.y);
        assert!(
            off(&pose) < 0.02 && (pose.yaw - truth.yaw).abs() < 0.01,
            "{pose:?}"
        );
        let (r, pose) = run(f64::INFINITY);
        assert!(off(&pose) > 0.5, "{r:?} {pose:?}");
    }

    /// Two scans stamped 1 ms apart 5 cm from each other (as `intel` stamps some a scan
    /// period apart) make a velocity of 50 m/s; held within the robot's 2 m/s, the next
    /// prediction is 0.4 m off, which the correlative search and ICP recover, where 10 m off
    /// would leave the room.
    #[test]
    fn the_constant_velocity_is_held_within_the_robots_bounds() {
        let mut odom = Odometry2d::new(Odometry2dConfig {
            prior: MotionPrior2::ConstantVelocity,
            ..Odometry2dConfig::default()
        });
        for (time, x) in [(0.0, 0.0), (0.001, 0.05), (0.2, 0.1)] {
            let e = odom
                .process(time, &room_ranges_from(x, 0.0), ANGLE_MIN, INCREMENT, None)
                .expect("matched");
            assert!(
                (e.pose.x - x).abs() < 0.01 && e.pose.y.abs() < 0.01,
                "{time} s: {e:?}"
            );
        }
    }

    /// The velocity's baseline starts at the newest pose at least `velocity_baseline` older
    /// than the last scan, or the oldest kept (for 0, and for NaN or a negative baseline, the
    /// scan before the last).
    #[test]
    fn the_velocity_baseline_starts_at_the_newest_pose_old_enough() {
        for (baseline, expected) in [
            (0.5, [0.0, 0.0, 0.0, 0.0, 0.2]),
            (0.0, [0.0, 0.0, 0.2, 0.4, 0.6]),
            (f64::NAN, [0.0, 0.0, 0.2, 0.4, 0.6]),
            (-1.0, [0.0, 0.0, 0.2, 0.4, 0.6]),
        ] {
            let mut odom = Odometry2d::new(Odometry2dConfig {
                prior: MotionPrior2::ConstantVelocity,
                velocity_baseline: baseline,
                ..Odometry2dConfig::default()
            });
            for (k, expected) in expected.iter().enumerate() {
                let (time, x) = (0.2 * k as f64, 0.02 * k as f64);
                odom.process(time, &room_ranges_from(x, 0.0), ANGLE_MIN, INCREMENT, None)
                    .expect("matched");
                let first = odom.recent.front().map(|(t, _)| *t);
                assert!(
                    first.is_some_and(|t| (t - expected).abs() < 1e-9),
                    "{baseline}: {first:?}"
                );
            }
        }
    }

    /// On an arc at 0.4 m/s and 1.2 rad/s, the step predicted from 0.5 s of it is the arc's
    /// next 0.2 s within 1.5 mm (the chords' lengths differ by 1.3 %), where the 0.5 s chord's
    /// direction, scaled down unturned, would be 14 mm off.
    #[test]
    fn the_constant_velocity_step_follows_a_turn() {
        let (v, w) = (0.4, 1.2);
        let arc = |t: f64| Pose2::new(v / w * (w * t).sin(), v / w * (1.0 - (w * t).cos()), w * t);
        let step = constant_velocity_step(&arc(0.5), 0.5, 0.2, 2.0, 3.0);
        let truth = arc(0.2);
        let off = (step.x - truth.x).hypot(step.y - truth.y);
        assert!(off < 1.5e-3, "{off} m: {step:?} against {truth:?}");
        assert!((step.yaw - truth.yaw).abs() < 1e-12, "{step:?}");
        // Held within the bounds: at 0.2 m/s and 0.5 rad/s, 0.04 m and 0.1 rad in 0.2 s.
        let step = constant_velocity_step(&arc(0.5), 0.5, 0.2, 0.2, 0.5);
        assert!((step.yaw - 0.1).abs() < 1e-12, "{step:?}");
        assert!((step.x.hypot(step.y) - 0.04).abs() < 1e-12, "{step:?}");
    }

    #[test]
    fn bad_scans_give_no_estimate_with_a_reason_not_a_jump() {
        let mut odom = Odometry2d::new(Odometry2dConfig::default());
        let first = odom
            .process(0.0, &room_ranges(), ANGLE_MIN, INCREMENT, None)
            .expect("first scan");
        assert!(first.matched.is_none());
        // Non-finite ranges are dropped and counted.
        let mut ranges = room_ranges();
        ranges[10] = f64::NAN;
        ranges[20] = f64::INFINITY;
        let e = odom
            .process(0.2, &ranges, ANGLE_MIN, INCREMENT, None)
            .expect("matched");
        assert_eq!(e.dropped_non_finite, 2);
        assert!(
            e.pose.x.hypot(e.pose.y) < 1e-3 && e.pose.yaw.abs() < 1e-3,
            "{e:?}"
        );
        // An empty scan.
        let r = odom.process(0.4, &[f64::NAN; 180], ANGLE_MIN, INCREMENT, None);
        assert_eq!(r, Err(NoEstimate2::TooFewPoints { valid: 0 }));
        assert_eq!(r.map_err(|e| e.kind()), Err("too few valid ranges"));
        // One straight wall (the rest no return) fixes nothing along it.
        let wall: Vec<f64> = room_ranges()
            .iter()
            .enumerate()
            .map(|(i, &r)| if (65..115).contains(&i) { r } else { 50.0 })
            .collect();
        let r = odom.process(0.6, &wall, ANGLE_MIN, INCREMENT, None);
        assert!(
            matches!(r, Err(NoEstimate2::Match(MatchError2::Degenerate { .. }))),
            "{r:?}"
        );
        assert!(
            odom.pose().x.hypot(odom.pose().y) < 1e-3,
            "{:?}",
            odom.pose()
        );
        // Time must increase, and be finite.
        let r = odom.process(0.6, &room_ranges(), ANGLE_MIN, INCREMENT, None);
        assert!(
            matches!(r, Err(NoEstimate2::TimeNotIncreasing { .. })),
            "{r:?}"
        );
        for time in [f64::NAN, f64::INFINITY] {
            let r = odom.process(time, &room_ranges(), ANGLE_MIN, INCREMENT, None);
            assert!(matches!(r, Err(NoEstimate2::NonFiniteTime { .. })), "{r:?}");
        }
        // NaN or infinite beam angles or wheel odometry are refused, the state left as it was.
        let before = odom.pose();
        let r = odom.process(0.8, &room_ranges(), f64::NAN, INCREMENT, None);
        assert!(
            matches!(r, Err(NoEstimate2::NonFiniteBeams { .. })),
            "{r:?}"
        );
        let r = odom.process(0.8, &room_ranges(), ANGLE_MIN, f64::INFINITY, None);
        assert_eq!(r.map_err(|e| e.kind()), Err("beam angles not finite"));
        let bad = Some(Pose2::new(f64::NAN, 0.0, 0.0));
        let r = odom.process(0.8, &room_ranges(), ANGLE_MIN, INCREMENT, bad);
        assert!(
            matches!(r, Err(NoEstimate2::NonFiniteOdometry { .. })),
            "{r:?}"
        );
        assert_eq!(odom.pose(), before);
        let e = odom
            .process(0.8, &room_ranges(), ANGLE_MIN, INCREMENT, None)
            .expect("matched after them");
        assert!(
            e.pose.x.is_finite() && e.pose.x.hypot(e.pose.y) < 1e-3,
            "{e:?}"
        );
        // A first scan with a NaN time does not start the odometry with it.
        let mut fresh = Odometry2d::new(Odometry2dConfig::default());
        let r = fresh.process(f64::NAN, &room_ranges(), ANGLE_MIN, INCREMENT, None);
        assert!(matches!(r, Err(NoEstimate2::NonFiniteTime { .. })), "{r:?}");
        fresh
            .process(0.0, &room_ranges(), ANGLE_MIN, INCREMENT, None)
            .expect("first scan");
        fresh
            .process(0.2, &room_ranges(), ANGLE_MIN, INCREMENT, None)
            .expect("matched after it");
    }
}
