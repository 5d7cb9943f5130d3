//! Correlative scan matching (E. Olson, "Real-time correlative scan matching", ICRA 2009): every
//! pose of a window around a prediction is scored against a precomputed log-likelihood grid of
//! the map, and the best is kept. Where a local matcher started from a poor prediction (a turn
//! begun between two scans, seen by the laser alone) slides into a wrong basin, this exhaustive
//! search still finds the right one; [`crate::odom2d`] refines its result with point-to-line ICP.
//!
//! Frames: the map's points and the poses are in the world (odometry) frame, the scan's points
//! in the scan frame. Units m, rad.

use nalgebra::{Point2, Vector2};
use rosi_kinematics::{Pose2, wrap_angle};

use crate::icp2d::PriorSigma2;

/// How a [`LikelihoodGrid`] scores a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LikelihoodModel {
    /// Side of a grid cell, m; also the translation step of [`LikelihoodGrid::search`].
    pub cell: f64,
    /// Standard deviation of a point about the nearest map point, m.
    pub sigma: f64,
    /// A point farther than this from every map point scores as if at this distance, m (an
    /// outlier or a part of the scene the map has not seen costs a bounded amount).
    pub max_distance: f64,
}

impl Default for LikelihoodModel {
    /// 5 cm cells and deviation, 15 cm cut-off: coarse enough for a search of about 2 million
    /// lookups per 180-beam scan, fine enough to land in ICP's capture range.
    fn default() -> Self {
        Self {
            cell: 0.05,
            sigma: 0.05,
            max_distance: 0.15,
        }
    }
}

/// The window of poses [`LikelihoodGrid::search`] tries around a prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchWindow {
    /// Half the side of the square of translations, m (tried every grid cell).
    pub half_translation: f64,
    /// Half the range of headings, rad.
    pub half_heading: f64,
    /// Step between the headings, rad.
    pub heading_step: f64,
}

/// The log-likelihood of a point at each cell of a grid over a map: `-d² / (2 sigma²)` for the
/// distance `d` from the cell's centre to the nearest map point, `d` capped at
/// [`LikelihoodModel::max_distance`].
#[derive(Debug, Clone)]
pub struct LikelihoodGrid {
    model: LikelihoodModel,
    /// World position of the lower corner of cell `(0, 0)`, m.
    origin: Point2<f64>,
    width: usize,
    height: usize,
    /// Row-major (`y * width + x`) log-likelihoods.
    values: Vec<f32>,
    /// The value outside every map point's reach.
    floor: f32,
}

/// Largest grid side, cells: 4000 cells of 5 cm are 200 m (a 40 m range scanner's map is at
/// most 80 m across); a map wider than this is not gridded.
const MAX_SIDE: usize = 4000;

impl LikelihoodGrid {
    /// The grid of `map` (world points, m); `None` for an empty map, a non-positive or
    /// non-finite model, or a map wider than 4000 cells.
    pub fn new(map: &[Point2<f64>], model: LikelihoodModel) -> Option<Self> {
        let LikelihoodModel {
            cell,
            sigma,
            max_distance,
        } = model;
        let valid = |v: f64| v > 0.0 && v.is_finite();
        if !(valid(cell) && valid(sigma) && valid(max_distance)) {
            return None;
        }
        if map.iter().any(|p| !(p.x.is_finite() && p.y.is_finite())) {
            return None;
        }
        let (mut lo, mut hi) = (map.first()?.coords, map.first()?.coords);
        for p in map {
            lo = lo.inf(&p.coords);
            hi = hi.sup(&p.coords);
        }
        let reach = (max_distance / cell).ceil() as usize;
        let margin = Vector2::repeat((reach + 1) as f64 * cell);
        let origin = Point2::from(lo - margin);
        let extent = hi + margin - origin.coords;
        let (width, height) = (
            (extent.x / cell).ceil() as usize + 1,
            (extent.y / cell).ceil() as usize + 1,
        );
        if width > MAX_SIDE || height > MAX_SIDE {
            return None;
        }
        let scale = 1.0 / (2.0 * sigma * sigma);
        let floor = -(max_distance * max_distance * scale) as f32;
        let mut values = vec![floor; width * height];
        let d2_max = max_distance * max_distance;
        for p in map {
            // Inside the grid by its margin, so the indices are positive.
            let (cx, cy) = cell_of(&origin, cell, p);
            let (cx, cy) = (cx as usize, cy as usize);
            for y in cy - reach..=cy + reach {
                for x in cx - reach..=cx + reach {
                    let centre = origin + Vector2::new(x as f64 + 0.5, y as f64 + 0.5) * cell;
                    let d2 = (centre - p).norm_squared();
                    if d2 < d2_max {
                        let v = &mut values[y * width + x];
                        *v = v.max(-(d2 * scale) as f32);
                    }
                }
            }
        }
        Some(Self {
            model,
            origin,
            width,
            height,
            values,
            floor,
        })
    }

    /// The log-likelihood of a world point.
    pub fn score(&self, p: &Point2<f64>) -> f64 {
        let (x, y) = cell_of(&self.origin, self.model.cell, p);
        f64::from(self.value(x, y))
    }

    fn value(&self, x: i64, y: i64) -> f32 {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return self.floor;
        }
        self.values[y as usize * self.width + x as usize]
    }

    /// Adds to `sums` (row-major, side `2 n + 1`) the values of the cells `(x + i, y + j)`,
    /// `i, j` in `-n..=n`: a point's score at each translation of the window.
    fn add_window(&self, sums: &mut [f32], x: i64, y: i64, n: i64) {
        let side = (2 * n + 1) as usize;
        let inside = x - n >= 0
            && y - n >= 0
            && ((x + n) as usize) < self.width
            && ((y + n) as usize) < self.height;
        if !inside {
            for (index, sum) in sums.iter_mut().enumerate() {
                let (i, j) = window_offset(index, n);
                *sum += self.value(x + i, y + j);
            }
            return;
        }
        for (row, chunk) in sums.chunks_exact_mut(side).enumerate() {
            let start = (y - n) as usize * self.width + row * self.width + (x - n) as usize;
            for (sum, v) in chunk.iter_mut().zip(&self.values[start..start + side]) {
                *sum += v;
            }
        }
    }

    /// The pose of `scan` (scan-frame points, m) in `window` around `predicted` that
    /// maximises the scan's log-likelihood plus that of a Gaussian prior of deviations `sigma`
    /// about `predicted` (which only breaks ties where the scene leaves the pose free, such as
    /// along a corridor). Translations are tried every grid cell, headings every
    /// `window.heading_step`. `None` for an empty scan, or a window that is not finite or
    /// wider than the largest grid.
    pub fn search(
        &self,
        scan: &[Point2<f64>],
        predicted: &Pose2,
        window: &SearchWindow,
        sigma: &PriorSigma2,
    ) -> Option<Pose2> {
        let c = self.model.cell;
        let finite = window.half_translation.is_finite()
            && window.half_heading.is_finite()
            && window.heading_step.is_finite()
            && window.heading_step > 0.0;
        if scan.is_empty() || !finite {
            return None;
        }
        let n = (window.half_translation.max(0.0) / c).round() as i64;
        if 2 * n + 1 > MAX_SIDE as i64 {
            return None;
        }
        let m = (window.half_heading.clamp(0.0, std::f64::consts::PI) / window.heading_step).round()
            as i64;
        let (s, co) = predicted.yaw.sin_cos();
        let prior_offset = |i: i64, j: i64, k: i64| {
            let (dx, dy) = (i as f64 * c, j as f64 * c);
            let (along, across) = (co * dx + s * dy, -s * dx + co * dy);
            let dyaw = k as f64 * window.heading_step;
            0.5 * ((along / sigma.along).powi(2)
                + (across / sigma.across).powi(2)
                + (dyaw / sigma.heading).powi(2))
        };
        let side = (2 * n + 1) as usize;
        let mut sums = vec![0f32; side * side];
        let mut best: Option<(f64, i64, i64, i64)> = None;
        for k in -m..=m {
            let yaw = predicted.yaw + k as f64 * window.heading_step;
            let (sin, cos) = yaw.sin_cos();
            sums.fill(0.0);
            for p in scan {
                let world = Point2::new(
                    predicted.x + cos * p.x - sin * p.y,
                    predicted.y + sin * p.x + cos * p.y,
                );
                let (x, y) = cell_of(&self.origin, c, &world);
                self.add_window(&mut sums, x, y, n);
            }
            for (index, &points) in sums.iter().enumerate() {
                let (i, j) = window_offset(index, n);
                let score = f64::from(points) - prior_offset(i, j, k);
                if best.is_none_or(|(b, ..)| score > b) {
                    best = Some((score, i, j, k));
                }
            }
        }
        best.map(|(_, i, j, k)| {
            Pose2::new(
                predicted.x + i as f64 * c,
                predicted.y + j as f64 * c,
                wrap_angle(predicted.yaw + k as f64 * window.heading_step),
            )
        })
    }
}

/// The cell holding world point `p` of a grid with lower corner `origin` and cells of side
/// `cell` (m).
fn cell_of(origin: &Point2<f64>, cell: f64, p: &Point2<f64>) -> (i64, i64) {
    (
        ((p.x - origin.x) / cell).floor() as i64,
        ((p.y - origin.y) / cell).floor() as i64,
    )
}

/// The translation `(i, j)` (cells, each in `-n..=n`) at `index` of a row-major window of side
/// `2 n + 1`.
fn window_offset(index: usize, n: i64) -> (i64, i64) {
    let side = (2 * n + 1) as usize;
    ((index % side) as i64 - n, (index / side) as i64 - n)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An L of walls and a post, sampled every 2 cm (m, world frame).
    fn scene() -> Vec<Point2<f64>> {
        let mut pts = Vec::new();
        for k in 0..=200 {
            let t = k as f64 * 0.02;
            pts.push(Point2::new(t, 0.0));
            pts.push(Point2::new(0.0, t));
        }
        for k in 0..=10 {
            pts.push(Point2::new(2.0 + k as f64 * 0.02, 2.0));
        }
        pts
    }

    fn seen_from(pose: &Pose2, world: &[Point2<f64>]) -> Vec<Point2<f64>> {
        let inv = crate::se2::inverse(pose);
        world
            .iter()
            .map(|p| crate::se2::transform(&inv, p))
            .collect()
    }

    const WIDE: PriorSigma2 = PriorSigma2 {
        along: 10.0,
        across: 10.0,
        heading: 10.0,
    };

    #[test]
    fn a_map_point_scores_zero_and_far_points_the_floor() {
        let model = LikelihoodModel::default();
        let grid = LikelihoodGrid::new(&scene(), model).expect("grid");
        // A cell centre is at most half a diagonal (3.5 cm) from a point on a 2 cm line.
        let on = grid.score(&Point2::new(1.0, 0.0));
        assert!(
            on <= 0.0 && on > -(0.036f64.powi(2)) / (2.0 * 0.05f64.powi(2)),
            "{on}"
        );
        let floor = -(0.15f64.powi(2)) / (2.0 * 0.05f64.powi(2));
        assert!((grid.score(&Point2::new(1.0, 1.0)) - floor).abs() < 1e-6);
        assert!((grid.score(&Point2::new(-50.0, 9.0)) - floor).abs() < 1e-6);
    }

    #[test]
    fn the_search_finds_a_pose_a_local_matcher_could_not_reach() {
        let world = scene();
        let grid = LikelihoodGrid::new(&world, LikelihoodModel::default()).expect("grid");
        let truth = Pose2::new(1.0, 1.0, 0.3);
        let scan = seen_from(&truth, &world);
        // 20 cm and 15 degrees off: beyond the small-angle basin at the walls' 1-3 m ranges.
        let predicted = Pose2::new(1.2, 0.85, 0.3 - 15f64.to_radians());
        let window = SearchWindow {
            half_translation: 0.3,
            half_heading: 25f64.to_radians(),
            heading_step: 1f64.to_radians(),
        };
        let found = grid
            .search(&scan, &predicted, &window, &WIDE)
            .expect("pose");
        // Within a cell (5 cm) and a heading step (1 degree) of the truth.
        assert!((found.x - truth.x).abs() <= 0.05, "{found:?}");
        assert!((found.y - truth.y).abs() <= 0.05, "{found:?}");
        assert!(wrap_angle(found.yaw - truth.yaw).abs() <= 1f64.to_radians() + 1e-9);
    }

    #[test]
    fn along_a_corridor_the_prior_breaks_the_tie() {
        // Two long parallel walls: the scene fixes y and the heading, not x.
        let world: Vec<Point2<f64>> = (0..=1000)
            .flat_map(|k| {
                let x = -10.0 + k as f64 * 0.02;
                [Point2::new(x, -1.0), Point2::new(x, 1.0)]
            })
            .collect();
        let grid = LikelihoodGrid::new(&world, LikelihoodModel::default()).expect("grid");
        let truth = Pose2::new(0.0, 0.1, 0.0);
        let scan: Vec<Point2<f64>> = seen_from(&truth, &world)
            .into_iter()
            .filter(|p| p.x.abs() < 4.0)
            .collect();
        let predicted = Pose2::new(0.2, 0.0, 0.05);
        let window = SearchWindow {
            half_translation: 0.3,
            half_heading: 0.1,
            heading_step: 0.01,
        };
        let sigma = PriorSigma2::isotropic(0.2, 0.2);
        let found = grid
            .search(&scan, &predicted, &window, &sigma)
            .expect("pose");
        assert!((found.x - predicted.x).abs() < 1e-9, "{found:?}");
        assert!((found.y - truth.y).abs() <= 0.05, "{found:?}");
        assert!(found.yaw.abs() <= 0.01 + 1e-9, "{found:?}");
    }

    #[test]
    fn bad_maps_and_windows_give_none() {
        let model = LikelihoodModel::default();
        assert!(LikelihoodGrid::new(&[], model).is_none());
        let nan = [Point2::new(f64::NAN, 0.0)];
        assert!(LikelihoodGrid::new(&nan, model).is_none());
        let wide = [Point2::new(0.0, 0.0), Point2::new(1e4, 0.0)];
        assert!(LikelihoodGrid::new(&wide, model).is_none());
        let zero = LikelihoodModel { cell: 0.0, ..model };
        assert!(LikelihoodGrid::new(&scene(), zero).is_none());
        let grid = LikelihoodGrid::new(&scene(), model).expect("grid");
        let window = SearchWindow {
            half_translation: 0.1,
            half_heading: 0.1,
            heading_step: 0.0,
        };
        let pose = Pose2::default();
        let scan = scene();
        assert!(grid.search(&scan, &pose, &window, &WIDE).is_none());
        let window = SearchWindow {
            heading_step: 0.01,
            ..window
        };
        assert!(grid.search(&[], &pose, &window, &WIDE).is_none());
        let huge = SearchWindow {
            half_translation: 1e3,
            ..window
        };
        assert!(grid.search(&scan, &pose, &huge, &WIDE).is_none());
        assert!(grid.search(&scan, &pose, &window, &WIDE).is_some());
    }
}
