//! Point-to-line ICP of a planar scan against a planar point map (Censi's PL-ICP residual,
//! solved by Gauss-Newton with a Cauchy kernel).
//!
//! Points are in metres; the map is in the world frame and the scan in the laser/robot frame,
//! so the result is the pose of the scan frame in the world.

mod nearest;

use std::num::NonZero;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use nalgebra::{Matrix2, Matrix3, Point2, SymmetricEigen, Vector2, Vector3};
use rosi_kinematics::{Pose2, wrap_angle};

use crate::correlative::LikelihoodGrid;
use crate::se2;
use nearest::{NearestPoints, Neighbours};

/// Parameters of [`match_scan`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Icp2dConfig {
    /// Largest distance of a correspondence in the first iteration, m; it halves every
    /// iteration down to `min_correspondence_distance` (coarse to fine).
    pub max_correspondence_distance: f64,
    /// Largest distance of a correspondence in the final iterations, m.
    pub min_correspondence_distance: f64,
    /// Scale of the Cauchy kernel on the point-to-line residual, m.
    pub kernel_scale: f64,
    /// Most Gauss-Newton iterations.
    pub max_iterations: usize,
    /// Stop when the update is below this (m, and rad for the heading).
    pub convergence: f64,
    /// Fewest correspondences for an estimate.
    pub min_correspondences: usize,
}

impl Default for Icp2dConfig {
    fn default() -> Self {
        Self {
            max_correspondence_distance: 1.0,
            min_correspondence_distance: 0.3,
            kernel_scale: 0.05,
            max_iterations: 40,
            convergence: 1e-6,
            min_correspondences: 20,
        }
    }
}

/// Why a scan could not be matched.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MatchError2 {
    /// Fewer correspondences than `min_correspondences`.
    #[error("only {found} correspondences, {needed} needed")]
    TooFewCorrespondences {
        /// Correspondences found.
        found: usize,
        /// Correspondences needed.
        needed: usize,
    },
    /// The normal equations are singular: the scene does not constrain every direction.
    #[error("degenerate geometry (smallest/largest eigenvalue of the normal matrix {ratio:.2e})")]
    Degenerate {
        /// Ratio of the smallest to the largest eigenvalue of the normal matrix.
        ratio: f64,
    },
}

/// A planar point map with, per point, the local line of its neighbourhood (centroid and unit
/// normal; `None` where the neighbourhood is not line-like), a k-d tree over the points, and
/// each point's nearest map points, kept from fitting the lines: from them [`match_scan`]
/// finds most correspondences without the tree, with the tree's answers (`nearest`).
pub struct LineMap2 {
    points: Vec<Point2<f64>>,
    lines: Vec<Option<(Point2<f64>, Vector2<f64>)>>,
    tree: ImmutableKdTree<f64, 2>,
    neighbours: Neighbours,
}

impl LineMap2 {
    /// Builds the map from world-frame points; normals come from the `neighbours` nearest points
    /// within `radius` (m). Returns `None` for an empty point set.
    pub fn new(points: Vec<Point2<f64>>, neighbours: usize, radius: f64) -> Option<Self> {
        if points.is_empty() {
            return None;
        }
        let coords: Vec<[f64; 2]> = points.iter().map(|p| [p.x, p.y]).collect();
        let tree = ImmutableKdTree::<f64, 2>::new_from_slice(&coords);
        let k = NonZero::new(neighbours.max(3)).unwrap_or(NonZero::<usize>::MIN);
        let mut near_points = Neighbours::default();
        let lines = coords
            .iter()
            .map(|q| {
                let found = tree.nearest_n::<SquaredEuclidean>(q, k);
                near_points.push(&found, points.len());
                let near: Vec<Point2<f64>> = found
                    .iter()
                    .filter(|n| n.distance <= radius * radius)
                    .map(|n| points[n.item as usize])
                    .collect();
                local_line(&near)
            })
            .collect();
        Some(Self {
            points,
            lines,
            tree,
            neighbours: near_points,
        })
    }

    /// The map points, world frame, m.
    pub fn points(&self) -> &[Point2<f64>] {
        &self.points
    }
}

/// Centroid and unit normal of the line through `points` (PCA), or `None` when there are fewer
/// than three points or they are not spread along a line.
fn local_line(points: &[Point2<f64>]) -> Option<(Point2<f64>, Vector2<f64>)> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let mean = points.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / n;
    let cov = points.iter().fold(Matrix2::zeros(), |a, p| {
        let d = p.coords - mean;
        a + d * d.transpose()
    }) / n;
    let eig = SymmetricEigen::new(cov);
    let (small, large) = if eig.eigenvalues[0] < eig.eigenvalues[1] {
        (0, 1)
    } else {
        (1, 0)
    };
    if eig.eigenvalues[large] <= 0.0 || eig.eigenvalues[small] > 0.1 * eig.eigenvalues[large] {
        return None;
    }
    Some((
        Point2::from(mean),
        eig.eigenvectors.column(small).into_owned(),
    ))
}

/// Standard deviations of a predicted planar pose, in the frame of the prediction: a wheeled
/// robot's odometry is far surer across its heading (it does not slide sideways) than along it
/// (wheel slip, the timing of the odometry against the scan).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PriorSigma2 {
    /// Along the predicted heading, m.
    pub along: f64,
    /// Across the predicted heading, m.
    pub across: f64,
    /// Of the heading, rad.
    pub heading: f64,
}

impl PriorSigma2 {
    /// The same standard deviation `translation` (m) in every direction, and `heading` (rad).
    pub fn isotropic(translation: f64, heading: f64) -> Self {
        Self {
            along: translation,
            across: translation,
            heading,
        }
    }

    /// The information matrix (inverse covariance) of `(x, y, yaw)` in the world frame for a
    /// prediction of heading `yaw` (rad), scaled by `scale` (the variance of a point residual,
    /// m^2, to put it in point-residual units).
    fn information(&self, yaw: f64, scale: f64) -> Matrix3<f64> {
        let (s, c) = yaw.sin_cos();
        let r = Matrix2::new(c, -s, s, c);
        let local = Matrix2::new(
            scale / self.along.powi(2),
            0.0,
            0.0,
            scale / self.across.powi(2),
        );
        let t = r * local * r.transpose();
        Matrix3::new(
            t[(0, 0)],
            t[(0, 1)],
            0.0,
            t[(1, 0)],
            t[(1, 1)],
            0.0,
            0.0,
            0.0,
            scale / self.heading.powi(2),
        )
    }
}

/// A Gaussian prior on the pose of the scan: the predicted pose and its standard deviations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosePrior2 {
    /// The predicted pose (also the initial guess).
    pub pose: Pose2,
    /// Standard deviations of the prediction.
    pub sigma: PriorSigma2,
    /// Standard deviation of a point-to-line residual, m: weighs the prior against the points.
    pub sigma_point: f64,
}

impl PosePrior2 {
    /// An uninformative prior: only the initial guess.
    pub fn initial_guess(pose: Pose2) -> Self {
        Self {
            pose,
            sigma: PriorSigma2::isotropic(f64::INFINITY, f64::INFINITY),
            sigma_point: 0.01,
        }
    }
}

/// The result of [`match_scan`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Match2 {
    /// Pose of the scan frame in the map (world) frame.
    pub pose: Pose2,
    /// The Gauss-Newton iteration that gave [`Self::pose`] (the cheapest iterate; more may
    /// have run after it).
    pub iterations: usize,
    /// Correspondences at [`Self::pose`].
    pub correspondences: usize,
    /// Root-mean-square point-to-line residual at [`Self::pose`], m.
    pub rms: f64,
}

/// The point-to-line residuals of a scan at one pose, linearised: the Gauss-Newton normal
/// equations (prior included) and the robust cost they descend.
struct Linearisation {
    /// Normal matrix of the points and the prior.
    h: Matrix3<f64>,
    /// Gradient of [`Self::cost`].
    g: Vector3<f64>,
    /// Smallest / largest eigenvalue of the points' normal matrix (no prior): how well the
    /// scene alone fixes the pose.
    ratio: f64,
    /// Cauchy cost of the points (a point without correspondence costs as much as one at the
    /// correspondence distance, so the cost does not drop by losing points) plus the prior's,
    /// m^2.
    cost: f64,
    /// Points with a correspondence.
    count: usize,
    /// Sum of their squared residuals, m^2.
    sum_r2: f64,
}

/// What [`match_scan`] holds fixed while it linearises: the data, the prior's information in
/// point-residual units, and the kernel.
struct Problem<'a> {
    map: &'a LineMap2,
    scan: &'a [Point2<f64>],
    prior: &'a PosePrior2,
    prior_info: Matrix3<f64>,
    /// Squared kernel scale, m^2.
    c2: f64,
}

impl Problem<'_> {
    /// Cauchy cost of a residual `r` (m), whose gradient is `w r` with `w = 1 / (1 + r²/c²)`.
    fn rho(&self, r2: f64) -> f64 {
        0.5 * self.c2 * (r2 / self.c2).ln_1p()
    }

    /// Correspondences within `threshold` (m) of `pose` (the nearest map points, from
    /// `nearest`), and the linearisation there.
    fn linearise(
        &self,
        pose: &Pose2,
        threshold: f64,
        nearest: &mut NearestPoints<'_>,
    ) -> Linearisation {
        let max_d2 = threshold * threshold;
        let unmatched = self.rho(max_d2);
        let mut h = Matrix3::<f64>::zeros();
        let mut g = Vector3::<f64>::zeros();
        let (mut cost, mut count, mut sum_r2) = (0.0, 0, 0.0);
        let place = se2::Placement::new(pose);
        for (i, p) in self.scan.iter().enumerate() {
            let q = place.apply(p);
            let line = nearest
                .within(i, q, max_d2)
                .and_then(|item| self.map.lines[item as usize]);
            let Some((c, n)) = line else {
                cost += unmatched;
                continue;
            };
            let r = n.dot(&(q - c));
            // d(R p)/d(yaw) = perp(R p).
            let rp = q - Vector2::new(pose.x, pose.y);
            let j = Vector3::new(n.x, n.y, n.x * -rp.y + n.y * rp.x);
            let w = 1.0 / (1.0 + r * r / self.c2);
            h += w * j * j.transpose();
            g += w * r * j;
            cost += self.rho(r * r);
            count += 1;
            sum_r2 += r * r;
        }
        let eig = h.symmetric_eigenvalues();
        let e = Vector3::new(
            pose.x - self.prior.pose.x,
            pose.y - self.prior.pose.y,
            wrap_angle(pose.yaw - self.prior.pose.yaw),
        );
        let pulled = self.prior_info * e;
        Linearisation {
            h: h + self.prior_info,
            g: g + pulled,
            ratio: eig.min() / eig.max(),
            cost: cost + 0.5 * e.dot(&pulled),
            count,
            sum_r2,
        }
    }
}

/// Gauss-Newton iterations at the final correspondence distance without a lower cost after
/// which [`match_scan`] stops: it is cycling between sets of correspondences.
const MAX_ITERATIONS_WITHOUT_PROGRESS: usize = 5;

/// Registers `scan` (points in the scan frame, m) to `map`, starting from and regularised by
/// `prior` (a maximum a posteriori estimate: point-to-line residuals plus the prior).
///
/// Nearest-point correspondences make the cost piecewise, and Gauss-Newton can cycle between
/// two sets of them for ever, its last iterate then falling wherever the iteration limit does.
/// So once the correspondence distance is final, each iterate's robust cost is evaluated with
/// the correspondences found again there, the cheapest iterate is the result, and the
/// iteration stops after five iterates in a row that are not cheaper.
pub fn match_scan(
    map: &LineMap2,
    scan: &[Point2<f64>],
    prior: &PosePrior2,
    config: &Icp2dConfig,
) -> Result<Match2, MatchError2> {
    let problem = Problem {
        map,
        scan,
        prior,
        prior_info: prior
            .sigma
            .information(prior.pose.yaw, prior.sigma_point.powi(2)),
        c2: config.kernel_scale.powi(2),
    };
    let mut nearest = NearestPoints::new(map, scan.len());
    let mut pose = prior.pose;
    let mut threshold = config.max_correspondence_distance;
    let mut lin = problem.linearise(&pose, threshold, &mut nearest);
    let mut best: Option<(f64, Match2)> = None;
    let mut without_progress = 0;
    for iteration in 1..=config.max_iterations {
        if lin.count < config.min_correspondences {
            // Drifting off the map after a good iterate: keep that one.
            if best.is_some() {
                break;
            }
            return Err(MatchError2::TooFewCorrespondences {
                found: lin.count,
                needed: config.min_correspondences,
            });
        }
        if lin.ratio.is_nan() || lin.ratio <= 1e-9 {
            return Err(MatchError2::Degenerate { ratio: lin.ratio });
        }
        let Some(delta) = lin.h.cholesky().map(|c| c.solve(&-lin.g)) else {
            return Err(MatchError2::Degenerate { ratio: lin.ratio });
        };
        // Rotation about the scan origin, then translation: q' = R_d (q - t) + t + d_t.
        pose = Pose2::new(
            pose.x + delta.x,
            pose.y + delta.y,
            wrap_angle(pose.yaw + delta.z),
        );
        threshold = (0.5 * threshold).max(config.min_correspondence_distance);
        lin = problem.linearise(&pose, threshold, &mut nearest);
        // The costs are comparable once the distance is final (or at the last iteration, so
        // that a limit reached before then still gives its iterate).
        if threshold > config.min_correspondence_distance && iteration < config.max_iterations {
            continue;
        }
        if lin.count >= config.min_correspondences
            && best.as_ref().is_none_or(|(cost, _)| lin.cost < *cost)
        {
            let m = Match2 {
                pose,
                iterations: iteration,
                correspondences: lin.count,
                rms: (lin.sum_r2 / lin.count as f64).sqrt(),
            };
            best = Some((lin.cost, m));
            without_progress = 0;
        } else {
            without_progress += 1;
        }
        if delta.norm() < config.convergence || without_progress >= MAX_ITERATIONS_WITHOUT_PROGRESS
        {
            break;
        }
    }
    best.map(|(_, m)| m)
        .ok_or(MatchError2::TooFewCorrespondences {
            found: lin.count,
            needed: config.min_correspondences,
        })
}

/// Step between the headings tried by [`match_scan_with_heading_search`], rad (2 degrees):
/// well inside the heading capture range of [`match_scan`], whose first correspondence window
/// (1 m by default) subtends about 11 degrees at a typical indoor range of 5 m.
pub const HEADING_SEARCH_STEP: f64 = 2.0 * std::f64::consts::PI / 180.0;

/// How [`match_scan_with_heading_search`] chooses among the matches of its heading search.
#[derive(Debug, Clone, Copy)]
pub enum HeadingChoice<'a> {
    /// The match with the most correspondences, then the smallest residual.
    MostCorrespondences,
    /// The match under which the scan is likeliest on `grid` ([`LikelihoodGrid::scan_score`]),
    /// of those under which it is at least as likely as at `seed`. The seed is the
    /// correlative search's pose, the likeliest of its window: a match outside that window
    /// is kept only where it explains the scan better (as after a gap in which the robot
    /// turned beyond the window), not because it pairs many points loosely, as a false
    /// minimum in clutter does.
    Likeliest {
        /// The likelihood grid of the map matched against.
        grid: &'a LikelihoodGrid,
        /// The pose to beat, map frame.
        seed: Pose2,
    },
}

/// [`match_scan`], and where it fails, a coarse search over the heading: it is retried from
/// headings every [`HEADING_SEARCH_STEP`] within `half_range` (rad) of the prior's, with no
/// heading prior (the prior's heading is the one in doubt), and one result is kept as
/// `choice` says. The first error is returned if every start fails or is refused.
pub fn match_scan_with_heading_search(
    map: &LineMap2,
    scan: &[Point2<f64>],
    prior: &PosePrior2,
    half_range: f64,
    config: &Icp2dConfig,
    choice: HeadingChoice<'_>,
) -> Result<Match2, MatchError2> {
    let first = match match_scan(map, scan, prior, config) {
        Ok(m) => return Ok(m),
        Err(e) => e,
    };
    let steps = (half_range.clamp(0.0, std::f64::consts::PI) / HEADING_SEARCH_STEP).ceil() as i32;
    let matches = (-steps..=steps).filter(|&k| k != 0).filter_map(|k| {
        let start = PosePrior2 {
            pose: Pose2::new(
                prior.pose.x,
                prior.pose.y,
                wrap_angle(prior.pose.yaw + f64::from(k) * HEADING_SEARCH_STEP),
            ),
            sigma: PriorSigma2 {
                heading: f64::INFINITY,
                ..prior.sigma
            },
            ..*prior
        };
        match_scan(map, scan, &start, config).ok()
    });
    let chosen = match choice {
        HeadingChoice::MostCorrespondences => matches.max_by(|a, b| {
            a.correspondences
                .cmp(&b.correspondences)
                .then(b.rms.total_cmp(&a.rms))
        }),
        HeadingChoice::Likeliest { grid, seed } => {
            let to_beat = grid.scan_score(scan, &seed);
            matches
                .map(|m| (grid.scan_score(scan, &m.pose), m))
                .filter(|(score, _)| *score >= to_beat)
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, m)| m)
        }
    };
    chosen.ok_or(first)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A room: four walls of a 6 m x 4 m rectangle and a 0.5 m box, sampled every 2 cm.
    fn room() -> Vec<Point2<f64>> {
        let mut pts = Vec::new();
        let mut segment = |a: Point2<f64>, b: Point2<f64>| {
            let n = ((b - a).norm() / 0.02) as usize;
            for k in 0..=n {
                pts.push(a + (b - a) * (k as f64 / n as f64));
            }
        };
        let c = [(-3.0, -2.0), (3.0, -2.0), (3.0, 2.0), (-3.0, 2.0)];
        for k in 0..4 {
            let (a, b) = (c[k], c[(k + 1) % 4]);
            segment(Point2::new(a.0, a.1), Point2::new(b.0, b.1));
        }
        segment(Point2::new(1.0, 0.5), Point2::new(1.5, 0.5));
        segment(Point2::new(1.5, 0.5), Point2::new(1.5, 1.0));
        pts
    }

    /// Every 7th point of the room seen from `pose`, in the scanner frame.
    fn scan_from(pose: &Pose2) -> Vec<Point2<f64>> {
        let inv = se2::inverse(pose);
        room()
            .iter()
            .step_by(7)
            .map(|p| se2::transform(&inv, p))
            .collect()
    }

    #[test]
    fn prior_information_follows_the_predicted_heading() {
        let sigma = PriorSigma2 {
            along: 0.1,
            across: 0.01,
            heading: 0.5,
        };
        // Heading along world y: the tight (across) direction is world x.
        let info = sigma.information(std::f64::consts::FRAC_PI_2, 2.0);
        assert!(
            (info[(0, 0)] - 2.0 / 0.01f64.powi(2)).abs() < 1e-6,
            "{info}"
        );
        assert!((info[(1, 1)] - 2.0 / 0.1f64.powi(2)).abs() < 1e-6, "{info}");
        assert!(info[(0, 1)].abs() < 1e-9 && info[(0, 2)] == 0.0, "{info}");
        assert!((info[(2, 2)] - 2.0 / 0.25).abs() < 1e-12, "{info}");
        // At 45 degrees the two directions mix equally.
        let info = sigma.information(std::f64::consts::FRAC_PI_4, 1.0);
        assert!((info[(0, 0)] - info[(1, 1)]).abs() < 1e-6, "{info}");
        assert!(
            (info[(0, 1)] - 0.5 * (1.0 / 0.01 - 1.0 / 1e-4)).abs() < 1e-6,
            "{info}"
        );
    }

    #[test]
    fn recovers_a_known_offset() {
        let map = LineMap2::new(room(), 5, 0.2).expect("map");
        let truth = Pose2::new(0.12, -0.07, 0.05);
        let scan = scan_from(&truth);
        let m = match_scan(
            &map,
            &scan,
            &PosePrior2::initial_guess(Pose2::default()),
            &Icp2dConfig::default(),
        )
        .expect("match");
        assert!((m.pose.x - truth.x).abs() < 2e-3, "{m:?}");
        assert!((m.pose.y - truth.y).abs() < 2e-3, "{m:?}");
        assert!((m.pose.yaw - truth.yaw).abs() < 1e-3, "{m:?}");
        // An iteration limit reached before the correspondence distance is final still gives
        // the last iterate, one Gauss-Newton step closer.
        let one = Icp2dConfig {
            max_iterations: 1,
            ..Icp2dConfig::default()
        };
        let m = match_scan(
            &map,
            &scan,
            &PosePrior2::initial_guess(Pose2::default()),
            &one,
        )
        .expect("one step");
        assert_eq!(m.iterations, 1);
        let error = |p: &Pose2| (p.x - truth.x).hypot(p.y - truth.y);
        assert!(error(&m.pose) < 0.5 * error(&Pose2::default()), "{m:?}");
    }

    #[test]
    fn heading_search_recovers_a_bad_heading_prior() {
        let map = LineMap2::new(room(), 5, 0.2).expect("map");
        let truth = Pose2::new(0.05, 0.02, 0.6);
        let scan = scan_from(&truth);
        let prior = PosePrior2 {
            pose: Pose2::default(),
            sigma: PriorSigma2::isotropic(0.02, 0.02),
            sigma_point: 0.015,
        };
        // A 34-degree heading error: from the prior, ICP lands in a local minimum that leaves
        // most of the ~150 scan points without a correspondence.
        let config = Icp2dConfig {
            max_correspondence_distance: 0.3,
            min_correspondences: 100,
            ..Icp2dConfig::default()
        };
        let direct = match_scan(&map, &scan, &prior, &config);
        assert!(
            matches!(direct, Err(MatchError2::TooFewCorrespondences { .. })),
            "{direct:?}"
        );
        let grid = LikelihoodGrid::new(map.points(), Default::default()).expect("grid");
        let search =
            |choice| match_scan_with_heading_search(&map, &scan, &prior, 0.7, &config, choice);
        for choice in [
            HeadingChoice::MostCorrespondences,
            // The scan is far likelier at the truth than at the prior.
            HeadingChoice::Likeliest {
                grid: &grid,
                seed: prior.pose,
            },
        ] {
            let m = search(choice).expect("match");
            assert!((m.pose.yaw - truth.yaw).abs() < 1e-3, "{choice:?}: {m:?}");
            assert!(
                (m.pose.x - truth.x).abs() < 2e-3 && (m.pose.y - truth.y).abs() < 2e-3,
                "{choice:?}: {m:?}"
            );
        }
        // On a grid of the scan itself placed at the prior, no match beats the prior: the
        // first error is returned.
        let placed: Vec<Point2<f64>> = scan
            .iter()
            .map(|p| se2::transform(&prior.pose, p))
            .collect();
        let own = LikelihoodGrid::new(&placed, Default::default()).expect("grid");
        let refused = search(HeadingChoice::Likeliest {
            grid: &own,
            seed: prior.pose,
        });
        assert_eq!(refused, direct);
    }

    #[test]
    fn a_single_wall_is_degenerate_or_too_few() {
        let wall: Vec<Point2<f64>> = (0..200)
            .map(|k| Point2::new(k as f64 * 0.02, 1.0))
            .collect();
        let map = LineMap2::new(wall.clone(), 5, 0.2).expect("map");
        let r = match_scan(
            &map,
            &wall,
            &PosePrior2::initial_guess(Pose2::default()),
            &Icp2dConfig::default(),
        );
        assert!(matches!(r, Err(MatchError2::Degenerate { .. })), "{r:?}");
        let r = match_scan(
            &map,
            &wall[..5],
            &PosePrior2::initial_guess(Pose2::default()),
            &Icp2dConfig::default(),
        );
        assert!(
            matches!(r, Err(MatchError2::TooFewCorrespondences { .. })),
            "{r:?}"
        );
    }
}
