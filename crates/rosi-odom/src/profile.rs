//! The obstacle profile of the 2D laser (thesis 4.1): the laser's points in the robot frame
//! and an estimate of the obstacle ahead from RANSAC lines.
//!
//! In the laser frame beam angle `psi` and range `r` give the point `(r cos psi, r sin psi, 0)`
//! (eq. 4.2); the mounting pose `T` of the laser in base_link gives `p = T (r cos psi, r sin psi, 0)`
//! (eq. 4.1). On ROSI the scan plane is turned vertical (roll pi/2) and pitched down, so the scan
//! plane is the base_link x-z plane and a profile point is `(x, z)`: x forward, z up, metres.

use nalgebra::{Point2, Vector2, Vector3};
use rosi_bus::LaserScan;
use rosi_kinematics::Pose;

use crate::odom2d::scan_to_points;
use crate::ransac::{Line2, RansacConfig, extract_lines};

/// Field of view, resolution and range limits of a 2D laser.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaserSpec {
    /// Field of view, rad, centred on the laser's x axis.
    pub fov: f64,
    /// Angle between beams, rad.
    pub resolution: f64,
    /// Ranges below this are no return, m.
    pub min_range: f64,
    /// Ranges at or above this are no return, m.
    pub max_range: f64,
}

impl LaserSpec {
    /// ROSI's profiling laser (Hokuyo class): 240 deg field of view, 0.36 deg resolution,
    /// 0.02 .. 5.6 m.
    pub fn rosi() -> Self {
        Self {
            fov: 240f64.to_radians(),
            resolution: 0.36f64.to_radians(),
            min_range: 0.02,
            max_range: 5.6,
        }
    }

    /// Number of beams.
    pub fn beams(&self) -> usize {
        (self.fov / self.resolution).round() as usize + 1
    }

    /// Angle `psi` of beam `i` in the laser frame, rad (counter-clockwise, 0 = laser x).
    pub fn beam_angle(&self, i: usize) -> f64 {
        -0.5 * self.fov + i as f64 * self.resolution
    }
}

/// A profile point in base_link: `x` forward, `z` up, m.
pub type ProfilePoint = Point2<f64>;

/// The laser's returns in base_link's x-z plane (eq. 4.1, 4.2), in beam order, and the count
/// of non-finite ranges dropped. Ranges outside `[min_range, max_range)` are no return.
pub fn profile_points(
    ranges: &[f64],
    spec: &LaserSpec,
    mount: &Pose,
) -> (Vec<ProfilePoint>, usize) {
    let (in_laser, non_finite) = scan_to_points(
        ranges,
        spec.beam_angle(0),
        spec.resolution,
        spec.min_range,
        spec.max_range,
    );
    (in_base_link(&in_laser, mount), non_finite)
}

/// The returns of a bus `LaserScan` in base_link's x-z plane, read with the message's own beam
/// geometry and range limits, from the laser mounted at `mount` in base_link; and the count of
/// non-finite ranges dropped. A scan whose beam angles are not finite, or do not advance, is
/// [`ProfileError::BadBeams`].
pub fn scan_profile_points(
    scan: &LaserScan,
    mount: &Pose,
) -> Result<(Vec<ProfilePoint>, usize), ProfileError> {
    if !(scan.angle_min.is_finite()
        && scan.angle_increment.is_finite()
        && scan.angle_increment != 0.0)
    {
        return Err(ProfileError::BadBeams {
            angle_min: scan.angle_min,
            angle_increment: scan.angle_increment,
        });
    }
    let ranges: Vec<f64> = scan.ranges().iter().map(|&r| f64::from(r)).collect();
    let (in_laser, non_finite) = scan_to_points(
        &ranges,
        scan.angle_min,
        scan.angle_increment,
        f64::from(scan.range_min),
        f64::from(scan.range_max),
    );
    Ok((in_base_link(&in_laser, mount), non_finite))
}

/// The obstacle ahead in a bus `LaserScan` from the laser mounted at `mount` in base_link:
/// [`scan_profile_points`], then [`find_obstacle`] seen from the mount's origin.
pub fn obstacle_in_scan(
    scan: &LaserScan,
    mount: &Pose,
    config: &ProfileConfig,
) -> Result<Option<Obstacle>, ProfileError> {
    let (points, _non_finite) = scan_profile_points(scan, mount)?;
    let origin = mount.translation;
    find_obstacle(&points, Point2::new(origin.x, origin.z), config)
}

/// Points of the laser's scan plane (laser frame x-y, m) in base_link's x-z plane.
fn in_base_link(in_laser: &[Point2<f64>], mount: &Pose) -> Vec<ProfilePoint> {
    in_laser
        .iter()
        .map(|q| {
            let p = mount.transform_point(&Vector3::new(q.x, q.y, 0.0));
            Point2::new(p.x, p.z)
        })
        .collect()
}

/// The kind of obstacle ahead.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObstacleKind {
    /// The terrain rises and stays up (a step).
    StepUp,
    /// The terrain drops (a step down or a ledge).
    StepDown,
    /// The terrain rises and comes back down within `bump_max_width` (a rail, a bar).
    Bump,
    /// The terrain rises, and less than `bump_max_width` of its top is seen before the view
    /// ends: its far side is in its own shadow or beyond the range, so a bump and a step
    /// cannot be told apart (on ROSI, whose laser is 0.43 m above the floor, a rail 3 m ahead).
    Rise,
}

/// The obstacle ahead, measured on the floor the robot stands on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    /// What it is.
    pub kind: ObstacleKind,
    /// Distance along the floor from below the base_link origin to the obstacle's near edge,
    /// m: a step's face; a bump's near face in its upper quarter (a rail's head, not its low
    /// foot, which the tracks roll over).
    pub distance: f64,
    /// Height of its top above the floor, m (negative for a step down).
    pub height: f64,
    /// Extent along the floor of a bump, m (`None` for the other kinds).
    pub width: Option<f64>,
}

/// Parameters of [`find_obstacle`].
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileConfig {
    /// Line extraction.
    pub ransac: RansacConfig,
    /// Only points with base_link x above this are used, m (ahead of the laser).
    pub min_x: f64,
    /// Largest angle of a "horizontal" line from the floor, rad.
    pub horizontal_tolerance: f64,
    /// Points farther than this from the floor line belong to an obstacle, m.
    pub obstacle_threshold: f64,
    /// The near face is settled on the face's returns within this of it along the floor (or
    /// within their noise, if larger), m.
    pub face_tolerance: f64,
    /// A rise that comes back to the floor within this is a bump, m.
    pub bump_max_width: f64,
    /// Consecutive beams beyond the threshold that make an obstacle (or the floor again).
    pub min_run: usize,
    /// Standard deviation of a range reading, m.
    pub range_sigma: f64,
    /// A point must be this many range-noise deviations (across the floor) off the floor.
    pub noise_factor: f64,
    /// The top of an obstacle (the lower floor of a drop): first its returns within this of
    /// the highest (lowest), then those within this of the settled top (or within their
    /// noise across the floor, if larger), m.
    pub top_tolerance: f64,
    /// The top (or lower floor) is measured within this beyond the near edge, m.
    pub top_window: f64,
    /// After a rise, returns lower than this above the floor mean the floor is back; at a
    /// drop, returns less deep than this below it are the floor's edge (the lower floor is
    /// measured from the first deeper return, if any), m.
    pub floor_return: f64,
    /// The floor line must start within this of the nearest return ahead, m.
    pub floor_reach: f64,
}

impl Default for ProfileConfig {
    fn default() -> Self {
        Self {
            ransac: RansacConfig::default(),
            min_x: 0.4,
            horizontal_tolerance: 10f64.to_radians(),
            obstacle_threshold: 0.015,
            face_tolerance: 0.02,
            bump_max_width: 0.4,
            min_run: 3,
            range_sigma: 0.01,
            noise_factor: 3.0,
            top_tolerance: 0.01,
            top_window: 0.3,
            floor_return: 0.04,
            floor_reach: 0.3,
        }
    }
}

/// Why no profile estimate could be made.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ProfileError {
    /// Too few points ahead of the robot.
    #[error("only {0} profile points ahead")]
    TooFewPoints(usize),
    /// No horizontal line was found nearest the robot: the floor is not visible.
    #[error("no floor line found ahead")]
    NoFloor,
    /// The scan's beam angles are not finite or do not advance.
    #[error("unusable beam angles: first {angle_min} rad, increment {angle_increment} rad")]
    BadBeams {
        /// Angle of the first beam, rad.
        angle_min: f64,
        /// Angle between beams, rad.
        angle_increment: f64,
    },
}

/// Finds the first obstacle ahead in the profile points (base_link x-z, m) seen from the laser
/// at `laser` (base_link x-z, m): `Ok(None)` when the floor ahead is flat as far as the laser
/// sees. A point belongs to an obstacle when it is farther from the floor line than
/// `obstacle_threshold` and than `noise_factor` times its range noise across the floor.
pub fn find_obstacle(
    points: &[ProfilePoint],
    laser: ProfilePoint,
    config: &ProfileConfig,
) -> Result<Option<Obstacle>, ProfileError> {
    let ahead: Vec<ProfilePoint> = points
        .iter()
        .copied()
        .filter(|p| p.x > config.min_x)
        .collect();
    if ahead.len() < 2 * config.ransac.min_inliers.max(2) {
        return Err(ProfileError::TooFewPoints(ahead.len()));
    }
    let (floor, floor_start) = find_floor(&ahead, laser, config)?;
    // Height of a point above the floor in units of its threshold.
    let level = |p: &ProfilePoint| {
        floor.h(p)
            / config
                .obstacle_threshold
                .max(config.noise_factor * floor.sigma_h(p))
    };
    let run = config.min_run.max(1);
    // Points from the floor's start on, in beam order (increasing distance ahead).
    let order: Vec<&ProfilePoint> = ahead.iter().filter(|p| p.x >= floor_start).collect();
    // The first of `run` consecutive points whose levels all pass `test`.
    let first_run = |test: &dyn Fn(f64) -> bool| -> Option<usize> {
        (0..order.len().saturating_sub(run - 1))
            .find(|&i| order[i..i + run].iter().all(|p| test(level(p))))
    };
    if let Some(start) = first_run(&|v| v > 1.0) {
        // The floor is back after the peak: a run of returns near the floor level again.
        let rest: Vec<f64> = order[start..].iter().map(|p| floor.h(p)).collect();
        let peak = start
            + local_medians(&rest)
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map_or(0, |(i, _)| i);
        let back = (peak..order.len().saturating_sub(run - 1)).find(|&i| {
            order[i..i + run]
                .iter()
                .all(|p| level(p) <= 1.0 || floor.h(p) < config.floor_return)
        });
        // Indices in `order` of the raised returns.
        let raised: Vec<usize> = (start..back.unwrap_or(order.len()))
            .filter(|&i| level(order[i]) > 1.0)
            .collect();
        let above: Vec<&ProfilePoint> = raised.iter().map(|&i| order[i]).collect();
        // Empty when the floor is back at once: returns just above the threshold and below
        // `floor_return` (the floor's far end at a drop, against a floor line tilted by the
        // lower floor beyond it), not an obstacle.
        if !above.is_empty() {
            let passing = raised.last().and_then(|&i| passing_ray(&order, i, laser));
            return Ok(Some(measure_rise(
                &above,
                passing,
                back.is_some(),
                &floor,
                config,
            )));
        }
    }
    let Some(drop) = first_run(&|v| v < -1.0) else {
        return Ok(None);
    };
    let below: Vec<&ProfilePoint> = order[drop..]
        .iter()
        .copied()
        .filter(|p| level(p) < -1.0)
        .collect();
    Ok(measure_drop(&order[..drop], &below, &floor, config))
}

/// The floor the robot stands on, as a frame: `u` along it (forward), `h` above it, m, and the
/// range noise of a return in each direction, seen from the laser.
struct Floor {
    /// Upward unit normal.
    up: Vector2<f64>,
    /// Offset along `up`, m.
    offset: f64,
    /// The laser, base_link x-z, m.
    laser: ProfilePoint,
    /// Standard deviation of a range, m.
    range_sigma: f64,
}

impl Floor {
    /// Forward along the floor.
    fn fwd(&self) -> Vector2<f64> {
        Vector2::new(self.up.y, -self.up.x)
    }

    /// Height of `p` above the floor, m.
    fn h(&self, p: &ProfilePoint) -> f64 {
        self.up.dot(&p.coords) - self.offset
    }

    /// Position of `p` along the floor, m.
    fn u(&self, p: &ProfilePoint) -> f64 {
        self.fwd().dot(&p.coords)
    }

    /// Range noise of the return `p` across the floor, m.
    fn sigma_h(&self, p: &ProfilePoint) -> f64 {
        self.range_sigma * (p - self.laser).normalize().dot(&self.up).abs()
    }

    /// Height above the floor at which the ray from the laser through `p` passes `u` along
    /// the floor, m; `None` unless `u` lies between the laser and `p`.
    fn ray_height(&self, p: &ProfilePoint, u: f64) -> Option<f64> {
        let (u0, h0) = (self.u(&self.laser), self.h(&self.laser));
        let (u1, h1) = (self.u(p), self.h(p));
        (u0 < u && u < u1).then(|| h0 + (h1 - h0) * (u - u0) / (u1 - u0))
    }

    /// Range noise of the return `p` along the floor, m.
    fn sigma_u(&self, p: &ProfilePoint) -> f64 {
        self.range_sigma * (p - self.laser).normalize().dot(&self.fwd()).abs()
    }
}

/// The floor the robot stands on among the points `ahead`, and where along base_link x its
/// returns start, m.
///
/// It is the surface of the horizontal line that starts nearest the robot (within
/// `floor_reach` of the nearest return), and of its lines the best supported (the noisy steep
/// returns near the robot can split it into short lines of poor slope). Not simply the best
/// supported line: close to a step the step's top is a longer line than the strip of floor
/// before it, and taken for the floor it hid the step. The line is then refitted, each return
/// weighted by its range noise across the floor (grazing returns fix the slope far better than
/// the steep ones below the laser).
fn find_floor(
    ahead: &[ProfilePoint],
    laser: ProfilePoint,
    config: &ProfileConfig,
) -> Result<(Floor, f64), ProfileError> {
    let lines = extract_lines(ahead, &config.ransac);
    let cos_tol = config.horizontal_tolerance.cos();
    let horizontal = |l: &Line2| l.normal.y.abs() >= cos_tol;
    let nearest = |l: &Line2| {
        l.inliers
            .iter()
            .map(|&i| ahead[i].x)
            .fold(f64::INFINITY, f64::min)
    };
    let closest = ahead.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
    let candidates: Vec<&Line2> = lines
        .iter()
        .filter(|l| horizontal(l) && nearest(l) <= closest + config.floor_reach)
        .collect();
    let first = candidates
        .iter()
        .min_by(|a, b| nearest(a).total_cmp(&nearest(b)))
        .ok_or(ProfileError::NoFloor)?;
    // Height of a (horizontal) line at `x`, m.
    let z_at = |l: &Line2, x: f64| (l.offset - l.normal.x * x) / l.normal.y;
    let start = nearest(first);
    let line = candidates
        .iter()
        .filter(|l| (z_at(l, start) - z_at(first, start)).abs() <= 2.0 * config.obstacle_threshold)
        .max_by_key(|l| l.inliers.len())
        .unwrap_or(first);
    let mut inliers: Vec<ProfilePoint> = line.inliers.iter().map(|&i| ahead[i]).collect();
    let reach = inliers
        .iter()
        .map(|p| p.x)
        .fold(f64::NEG_INFINITY, f64::max);
    let (up, offset) = if line.normal.y >= 0.0 {
        (line.normal, line.offset)
    } else {
        (-line.normal, -line.offset)
    };
    let mut floor = Floor {
        up,
        offset,
        laser,
        range_sigma: config.range_sigma,
    };
    // Iteratively reweighted: the inliers are the returns within `noise_factor` noise
    // deviations of the last fit.
    for _ in 0..3 {
        let Some((up, offset)) = weighted_floor(inliers.iter().copied(), laser, config.range_sigma)
        else {
            break;
        };
        (floor.up, floor.offset) = (up, offset);
        inliers = ahead
            .iter()
            .copied()
            .filter(|p| p.x <= reach)
            .filter(|p| {
                let gate =
                    (config.noise_factor * floor.sigma_h(p)).max(config.ransac.inlier_distance);
                floor.h(p).abs() <= gate
            })
            .collect();
    }
    Ok((floor, nearest(line)))
}

/// The return of the beam after `order[last]` (beam order), if that beam is the next one:
/// the angle between their rays is at most 1.5 times that between `order[last]` and the
/// return before it. Past a beam between them that gave no return, the top could lie up to
/// two beams' spacing above `order[last]`.
fn passing_ray<'a>(
    order: &[&'a ProfilePoint],
    last: usize,
    laser: ProfilePoint,
) -> Option<&'a ProfilePoint> {
    let angle = |a: &ProfilePoint, b: &ProfilePoint| (a - laser).angle(&(b - laser));
    let (before, hit, next) = (
        order.get(last.checked_sub(1)?)?,
        order.get(last)?,
        order.get(last + 1)?,
    );
    (angle(hit, next) <= 1.5 * angle(before, hit)).then_some(*next)
}

/// The obstacle that rises from the floor at the returns `above` it (from its first raised
/// return on, in beam order, up to where the floor is seen again if it is: `back`), and
/// `passing`, the return of the beam after its last raised return.
fn measure_rise(
    above: &[&ProfilePoint],
    passing: Option<&ProfilePoint>,
    back: bool,
    floor: &Floor,
    config: &ProfileConfig,
) -> Obstacle {
    let (h, u) = (|p: &ProfilePoint| floor.h(p), |p: &ProfilePoint| floor.u(p));
    let first = above.iter().map(|p| u(p)).fold(f64::INFINITY, f64::min);
    let far = above.iter().map(|p| u(p)).fold(f64::NEG_INFINITY, f64::max);
    // A first top, within `top_window` of the first raised return (near the robot, where the
    // floor line is best known): the median of the returns near the highest. It is biased up
    // by the noise (1 cm at half a metre, where the noise across the floor is near a
    // centimetre), so it only serves to pick the face's and the top's returns below.
    let near: Vec<&ProfilePoint> = above
        .iter()
        .copied()
        .filter(|p| u(p) <= first + config.top_window)
        .collect();
    let heights: Vec<f64> = near.iter().map(|p| h(p)).collect();
    let highest = second_extreme(&heights, |a, b| b.total_cmp(a));
    let rough = median(
        heights
            .iter()
            .copied()
            .filter(|&v| v >= highest - config.top_tolerance),
    );
    let band_h =
        |p: &ProfilePoint| (config.noise_factor * floor.sigma_h(p)).max(config.top_tolerance);
    let band_u =
        |p: &ProfilePoint| (config.noise_factor * floor.sigma_u(p)).max(config.face_tolerance);
    // The near face, from the nearest return above half the height: the returns near it in
    // the upper quarter of the height (below the top's returns), settled on the median of
    // those within their noise of it. The nearest alone is biased toward the robot by the
    // noise along the floor (about 1 cm at grazing angles); the upper quarter is a rail's
    // head, under which its web, 3 cm behind, is seen too. A rail's foot, a flange of 10-20 %
    // of its height that the tracks roll over, is not the edge a flipper meets, and, a
    // centimetre or two high, is seen above the floor's noise only at times: measured from
    // it, the distance jumped by the foot's overhang (4 cm).
    let nearest_upper = above
        .iter()
        .filter(|p| h(p) > 0.5 * rough)
        .map(|p| u(p))
        .fold(f64::INFINITY, f64::min);
    // Returns of the face above `fraction` of the height, at most `bands` of their noise
    // beyond the nearest. The nearest is at most a band short of the face, and the face's
    // returns within a band of it: two bands keep all of them, where one had cut them off at a
    // nearest return 3 cm short (1.5 m ahead), on which the distance then settled. One band
    // where a rail's web, 3 cm behind its head, can be among them.
    let face_above = |fraction: f64, bands: f64| -> Vec<&ProfilePoint> {
        above
            .iter()
            .copied()
            .filter(|p| h(p) > fraction * rough && h(p) < rough - band_h(p))
            .filter(|p| u(p) <= nearest_upper + bands * band_u(p))
            .collect()
    };
    let mut face = face_above(0.75, 2.0);
    if face.len() < 2 {
        // A low face seen from near: the noise of the top takes up its upper quarter.
        face = face_above(0.5, 1.0);
    }
    let start = if face.is_empty() {
        nearest_upper
    } else {
        median(face.iter().map(|p| u(p)))
    };
    let distance = settle(start, face.iter().map(|p| (u(p), band_u(p))));
    // The top: the returns beyond the face (on the top, not its edge) settled the same way
    // from the first top; without any, the first top.
    let beyond_face = |p: &ProfilePoint| u(p) > distance + band_u(p);
    let top: Vec<&ProfilePoint> = near
        .iter()
        .copied()
        .filter(|p| beyond_face(p) && h(p) > 0.5 * rough)
        .collect();
    // Unless no beam reached the top (a rail's head far ahead, between two beams). Beams meet
    // the face from its foot up, then the top, and the next beam after the last raised return
    // passed over the obstacle. With the top seen, other returns beyond the face lie at the
    // last one's height; without, those are the web's, below the head, or the face's own,
    // moved along the floor by the noise, and the last return is the face's highest. The next
    // beam passed over the whole head, descending across it: on a rail that return lies
    // within a few millimetres of the top (2 m ahead a beam meets the face every 1.3 cm, and
    // the ray descends 1.1 cm across a 7.5 cm head), where the first top, from the face's
    // second-highest returns, was up to a spacing low. Without the next beam's return, the
    // top as above.
    let face_top = || {
        let (&last, before) = above.split_last()?;
        let over = floor.ray_height(passing?, distance)?;
        let top_seen = before
            .iter()
            .any(|p| beyond_face(p) && (h(p) - h(last)).abs() <= band_h(p));
        (!top_seen && (rough..over).contains(&h(last))).then(|| h(last))
    };
    let height = face_top().unwrap_or_else(|| settle(rough, top.iter().map(|p| (h(p), band_h(p)))));
    let width = far - distance;
    let kind = match (back, width <= config.bump_max_width) {
        (true, true) => ObstacleKind::Bump,
        (false, true) => ObstacleKind::Rise,
        (_, false) => ObstacleKind::StepUp,
    };
    // A step's face is one plane from the floor up, with no head or foot: its returns from a
    // quarter of the height up settle the distance, three to four times as many as those of
    // the upper quarter where few beams meet the face (2 m ahead, one every 1.3 cm of it).
    let distance = if kind == ObstacleKind::StepUp {
        settle(
            distance,
            face_above(0.25, 2.0).iter().map(|p| (u(p), band_u(p))),
        )
    } else {
        distance
    };
    Obstacle {
        kind,
        distance,
        height,
        width: (kind == ObstacleKind::Bump).then_some(width),
    }
}

/// The drop after the floor returns `upper` (in beam order) to the returns `below` the floor;
/// `None` without any floor return before it.
fn measure_drop(
    upper: &[&ProfilePoint],
    below: &[&ProfilePoint],
    floor: &Floor,
    config: &ProfileConfig,
) -> Option<Obstacle> {
    let (h, u) = (|p: &ProfilePoint| floor.h(p), |p: &ProfilePoint| floor.u(p));
    // The last return on the upper floor before the drop.
    let mut floor_u: Vec<f64> = upper.iter().map(|p| u(p)).collect();
    floor_u.sort_by(f64::total_cmp);
    let &edge = floor_u.last()?;
    // The edge lies between the last floor return and the next beam's: add half the spacing.
    let k = floor_u.len().saturating_sub(4);
    let spacing = if floor_u.len() > k + 1 {
        (edge - floor_u[k]) / (floor_u.len() - 1 - k) as f64
    } else {
        0.0
    };
    // The lower floor: the median height of the points below, near the lowest, from the
    // first one deeper than `floor_return` if any (the first below can be a noisy return of
    // the floor's own edge, short of the lower floor, which is seen only beyond the shadow).
    let deep = below.iter().filter(|p| h(p) < -config.floor_return);
    let first_deep = deep.map(|p| u(p)).fold(f64::INFINITY, f64::min);
    let first_below = if first_deep.is_finite() {
        first_deep
    } else {
        below.iter().map(|p| u(p)).fold(f64::INFINITY, f64::min)
    };
    let near: Vec<f64> = below
        .iter()
        .filter(|p| u(p) <= first_below + config.top_window)
        .map(|p| h(p))
        .collect();
    let lowest = second_extreme(&near, f64::total_cmp);
    let height = median(
        near.iter()
            .copied()
            .filter(|&v| v <= lowest + config.top_tolerance),
    );
    Some(Obstacle {
        kind: ObstacleKind::StepDown,
        distance: edge + 0.5 * spacing,
        height,
        width: None,
    })
}

/// Weighted least-squares line `z = a + b x` through floor points seen from `laser`, each
/// weighted by the inverse variance of its range noise across the line; returns the upward
/// unit normal and offset, or `None` when degenerate.
fn weighted_floor(
    points: impl Iterator<Item = ProfilePoint>,
    laser: ProfilePoint,
    range_sigma: f64,
) -> Option<(Vector2<f64>, f64)> {
    let (mut sw, mut sx, mut sz, mut sxx, mut sxz) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for p in points {
        let ray = (p - laser).normalize();
        let sigma = (range_sigma * ray.y).abs().max(1e-4);
        let w = 1.0 / (sigma * sigma);
        sw += w;
        sx += w * p.x;
        sz += w * p.y;
        sxx += w * p.x * p.x;
        sxz += w * p.x * p.y;
    }
    let det = sw * sxx - sx * sx;
    if det.is_nan() || det.abs() <= 1e-12 * sw * sw {
        return None;
    }
    let b = (sw * sxz - sx * sz) / det;
    let a = (sz - b * sx) / sw;
    // z - b x = a  <=>  n . p = offset with n = (-b, 1) / norm.
    let norm = (1.0 + b * b).sqrt();
    Some((Vector2::new(-b, 1.0) / norm, a / norm))
}

/// An estimate moved from `start` to the median of the values within their band of it
/// (`(value, band)` pairs), three times: the median of the values about the estimate, not of
/// those on one side of it. It stays where no value is within.
fn settle(start: f64, values: impl Iterator<Item = (f64, f64)> + Clone) -> f64 {
    (0..3).fold(start, |estimate, _| {
        let within: Vec<f64> = values
            .clone()
            .filter(|&(v, band)| (v - estimate).abs() <= band)
            .map(|(v, _)| v)
            .collect();
        if within.is_empty() {
            estimate
        } else {
            median(within.into_iter())
        }
    })
}

/// Medians of three consecutive values (the values themselves when fewer than three): a
/// single noisy return cannot set an extreme.
fn local_medians(values: &[f64]) -> impl Iterator<Item = f64> + '_ {
    let short = (values.len() < 3).then_some(values.iter().copied());
    let windows = values.windows(3).map(|w| median(w.iter().copied()));
    short.into_iter().flatten().chain(windows)
}

/// The second value in the order `cmp` (the first for a single value): a single noisy return
/// cannot set an extreme.
fn second_extreme(values: &[f64], cmp: impl Fn(&f64, &f64) -> std::cmp::Ordering) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(cmp);
    v.get(1).or(v.first()).copied().unwrap_or(0.0)
}

/// Median of the values (0 for none).
fn median(values: impl Iterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.collect();
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}
