//! Correlative scan matching (E. Olson, "Real-time correlative scan matching", ICRA 2009): every
//! pose of a window around a prediction is scored against a precomputed log-likelihood grid of
//! the map, and the best is kept. Where a local matcher started from a poor prediction (a turn
//! begun between two scans, seen by the laser alone) slides into a wrong basin, this exhaustive
//! search still finds the right one; [`crate::odom2d`] refines its result with point-to-line ICP.
//! The search ([`LikelihoodGrid::search`], in `correlative/search.rs`) is a branch and bound
//! over groups of headings, then blocks of translations at each heading (Olson's
//! multi-resolution search): a block's score is bounded from above by the grid's maxima over
//! blocks of cells, and only blocks whose bound beats the best pose found so far are split, so
//! it returns the very pose an exhaustive search would, at a fraction of the lookups.
//!
//! Frames: the map's points and the poses are in the world (odometry) frame, the scan's points
//! in the scan frame. Units m, rad.

mod search;

use nalgebra::{Point2, Vector2};
use rosi_kinematics::Pose2;

use crate::se2;

/// How a [`LikelihoodGrid`] scores a point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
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
    /// 5 cm cells and deviation, 15 cm cut-off: coarse enough for an exhaustive search of the
    /// default window in about a million lookups per 180-beam scan (the branch and bound needs
    /// far fewer), fine enough to land in ICP's capture range.
    fn default() -> Self {
        Self {
            cell: 0.05,
            sigma: 0.05,
            max_distance: 0.15,
        }
    }
}

/// The window of poses [`LikelihoodGrid::search`] tries around a prediction.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchWindow {
    /// Half the side of the square of translations, m (tried every grid cell).
    pub half_translation: f64,
    /// Half the range of headings, rad.
    pub half_heading: f64,
    /// Step between the headings, rad.
    pub heading_step: f64,
}

impl SearchWindow {
    /// Headings on either side of the prediction: `half_heading` (at most a half turn) over
    /// `heading_step`, rounded.
    fn half_headings(&self) -> f64 {
        (self.half_heading.clamp(0.0, std::f64::consts::PI) / self.heading_step).round()
    }

    /// The headings [`LikelihoodGrid::search`] tries over this window (a float: a tiny step
    /// makes more than any integer holds).
    pub fn headings(&self) -> f64 {
        2.0 * self.half_headings() + 1.0
    }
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
    /// `maxima[l - 1]`: the block maxima of level `l`, for `l` in `1..=MAX_LEVEL`.
    maxima: Vec<BlockMaxima>,
    /// Memory kept for [`Self::reusing`]: the row pass of the block maxima.
    scratch: Vec<f32>,
}

/// The largest value of each block of `side` x `side` cells of a [`LikelihoodGrid`]: at
/// `(x, y)` that of the cells `[x, x + side) x [y, y + side)`, cells outside the grid counting
/// as its floor. Stored for every block that overlaps the grid, from `(1 - side, 1 - side)`.
#[derive(Debug, Clone)]
struct BlockMaxima {
    side: usize,
    width: usize,
    height: usize,
    /// Row-major, `(y + side - 1) * width + (x + side - 1)`.
    values: Vec<f32>,
}

/// Levels of block maxima: blocks of 2, 4, 8 and 16 cells (10, 20, 40 and 80 cm by default).
/// The search starts from blocks of the highest level: one covers the default +-0.25 m window
/// (11 cells a side) at each heading. With 8 cells as the highest, the 4 blocks that took
/// were 72 % of the blocks scored (about a fifth of the laser-only `aces` run's time, by
/// `perf`); the looser bounds of one block let twice as many headings (48 of 201, against 27)
/// on to the level below, and the run was faster by a sixth.
const MAX_LEVEL: u32 = 4;

/// Largest grid side, cells: 4000 cells of 5 cm are 200 m (a 40 m range scanner's map is at
/// most 80 m across); a map wider than this is not gridded.
pub const MAX_SIDE: usize = 4000;

/// Most headings [`LikelihoodGrid::search`] tries: 16384, a full turn every 0.022 degree. The
/// cells of a 180-point scan at that many headings take 24 MB.
pub const MAX_HEADINGS: usize = 1 << 14;

impl LikelihoodGrid {
    /// The grid of `map` (world points, m); `None` for an empty map, a non-positive or
    /// non-finite model, or a map wider than 4000 cells.
    pub fn new(map: &[Point2<f64>], model: LikelihoodModel) -> Option<Self> {
        Self::reusing(None, map, model)
    }

    /// [`Self::new`] in the memory of `previous`, a grid of an earlier map. A local map's grid
    /// is remade at every keyframe, and its few megabytes, allocated anew each time, cost more
    /// in page faults than in filling them.
    pub fn reusing(
        previous: Option<Self>,
        map: &[Point2<f64>],
        model: LikelihoodModel,
    ) -> Option<Self> {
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
        // Sizes in cells are checked as floats, before they become indices: a cell of
        // 1e308 m makes the margin infinite, one of 1e-300 m the reach.
        let within = |cells: f64| cells <= MAX_SIDE as f64;
        let reach = (max_distance / cell).ceil();
        if !within(reach) {
            return None;
        }
        let margin = Vector2::repeat((reach + 1.0) * cell);
        let origin = Point2::from(lo - margin);
        let extent = hi + margin - origin.coords;
        let (width, height) = (
            (extent.x / cell).ceil() + 1.0,
            (extent.y / cell).ceil() + 1.0,
        );
        if !(within(width) && within(height)) {
            return None;
        }
        let (reach, width, height) = (reach as usize, width as usize, height as usize);
        let scale = 1.0 / (2.0 * sigma * sigma);
        let floor = -(max_distance * max_distance * scale) as f32;
        let (mut values, mut levels, mut scratch) = previous.map_or_else(Default::default, |g| {
            let levels: Vec<Vec<f32>> = g.maxima.into_iter().map(|m| m.values).collect();
            (g.values, levels, g.scratch)
        });
        values.clear();
        values.resize(width * height, floor);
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
        let mut grid = Self {
            model,
            origin,
            width,
            height,
            values,
            floor,
            maxima: Vec::new(),
            scratch: Vec::new(),
        };
        levels.resize_with(MAX_LEVEL as usize, Vec::new);
        for (level, out) in (1..=MAX_LEVEL).zip(levels) {
            let maxima = grid.block_maxima(level, out, &mut scratch);
            grid.maxima.push(maxima);
        }
        grid.scratch = scratch;
        Some(grid)
    }

    /// The block maxima of `level` (blocks of `2^level` cells), from those of the level below:
    /// a block of `2 h` cells at `x` is the larger of the blocks of `h` at `x` and `x + h`, in
    /// rows, then in columns.
    /// `values` and `rows` are memory to reuse.
    fn block_maxima(&self, level: u32, mut values: Vec<f32>, rows: &mut Vec<f32>) -> BlockMaxima {
        let (below, below_width) = match self.maxima.last() {
            Some(m) => (&m.values[..], m.width),
            None => (&self.values[..], self.width),
        };
        let h = 1usize << (level - 1);
        let width = below_width + h;
        // Index X of this level holds the blocks below at X - h and X (`BlockMaxima`'s shift).
        // In runs, so that the middle one, where both blocks are inside, vectorises: every
        // value is at least the floor, which stands for a block outside.
        let inside = h.min(below_width);
        rows.clear();
        for row in below.chunks_exact(below_width) {
            rows.extend_from_slice(&row[..inside]);
            rows.resize(rows.len() + h - inside, self.floor);
            let both = row[..below_width - inside].iter().zip(&row[inside..]);
            rows.extend(both.map(|(left, right)| left.max(*right)));
            rows.extend_from_slice(&row[below_width - inside..]);
        }
        let below_height = rows.len() / width;
        let height = below_height + h;
        values.clear();
        for y in 0..height {
            let row = |y: usize| (y < below_height).then(|| &rows[y * width..(y + 1) * width]);
            match (y.checked_sub(h).and_then(row), row(y)) {
                (Some(a), Some(b)) => values.extend(a.iter().zip(b).map(|(a, b)| a.max(*b))),
                // Every value is at least the floor, which stands for the missing row.
                (Some(r), None) | (None, Some(r)) => values.extend_from_slice(r),
                (None, None) => values.resize(values.len() + width, self.floor),
            }
        }
        BlockMaxima {
            side: 2 * h,
            width,
            height,
            values,
        }
    }

    /// The values of `level` (level 0: the cells), looked up once for the many points a block
    /// sums.
    fn level(&self, level: u32) -> Level<'_> {
        let (values, width, height, shift) = match level
            .checked_sub(1)
            .and_then(|l| self.maxima.get(l as usize))
        {
            Some(m) => (&m.values[..], m.width, m.height, m.side as i64 - 1),
            None => (&self.values[..], self.width, self.height, 0),
        };
        Level {
            values,
            width,
            height,
            shift,
            floor: self.floor,
        }
    }

    /// The side lengths of the grid along x and y, m.
    pub fn side(&self) -> Vector2<f64> {
        Vector2::new(self.width as f64, self.height as f64) * self.model.cell
    }

    /// The log-likelihood of a world point.
    pub fn score(&self, p: &Point2<f64>) -> f64 {
        let (x, y) = cell_of(&self.origin, self.model.cell, p);
        f64::from(self.value(x.into(), y.into()))
    }

    /// The log-likelihood of a scan (points in its own frame, m) at `pose`: the sum of its
    /// points' [`Self::score`].
    pub fn scan_score(&self, scan: &[Point2<f64>], pose: &Pose2) -> f64 {
        let place = se2::Placement::new(pose);
        scan.iter().map(|p| self.score(&place.apply(p))).sum()
    }

    /// The value of cell `(x, y)`, the floor outside the grid.
    fn value(&self, x: i64, y: i64) -> f32 {
        self.level(0).bound(x, y)
    }
}

/// One level of a [`LikelihoodGrid`]: its cells' values or a level of block maxima.
struct Level<'a> {
    values: &'a [f32],
    width: usize,
    height: usize,
    /// The shift of the block maxima's index ([`BlockMaxima`]), cells; 0 for the cells.
    shift: i64,
    floor: f32,
}

impl Level<'_> {
    /// The largest value of the cells `[x, x + 2^level) x [y, y + 2^level)` of this level
    /// (level 0: the value of cell `(x, y)`).
    #[inline]
    fn bound(&self, x: i64, y: i64) -> f32 {
        let (w, h) = (self.width, self.height);
        cell_value(self.values, w, h, x + self.shift, y + self.shift).unwrap_or(self.floor)
    }
}

/// The value at `(x, y)` of a row-major array of `width` x `height` cells, `None` outside it.
#[inline]
fn cell_value(values: &[f32], width: usize, height: usize, x: i64, y: i64) -> Option<f32> {
    let inside = x >= 0 && y >= 0 && (x as usize) < width && (y as usize) < height;
    inside.then(|| values[y as usize * width + x as usize])
}

/// The cell holding world point `p` of a grid with lower corner `origin` and cells of side
/// `cell` (m), its indices clamped to +-2^30: a cell that far is outside every grid
/// ([`MAX_SIDE`]) at every translation of a search window, as its exact index would be.
#[inline]
fn cell_of(origin: &Point2<f64>, cell: f64, p: &Point2<f64>) -> (i32, i32) {
    (
        floor_cell((p.x - origin.x) / cell),
        floor_cell((p.y - origin.y) / cell),
    )
}

/// `v.floor()` clamped to +-2^30, NaN 0, without the call to `floor` that a baseline x86-64
/// target makes, and in 32 bits, which that target converts two at a time: the search takes
/// the cell of every scan point at every heading it tries.
#[inline]
fn floor_cell(v: f64) -> i32 {
    const LIMIT: f64 = (1 << 30) as f64;
    let v = v.clamp(-LIMIT, LIMIT);
    let t = v as i32;
    t - i32::from(f64::from(t) > v)
}

#[cfg(test)]
mod tests {
    use super::search::Prior;
    use super::*;
    use crate::icp2d::PriorSigma2;
    use rosi_kinematics::wrap_angle;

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
        let inv = se2::inverse(pose);
        world.iter().map(|p| se2::transform(&inv, p)).collect()
    }

    /// The search's definition, pose by pose: every translation and heading of the window
    /// scored, the first best in the order (heading, y, x) kept.
    fn exhaustive(
        grid: &LikelihoodGrid,
        scan: &[Point2<f64>],
        predicted: &Pose2,
        window: &SearchWindow,
        sigma: &PriorSigma2,
    ) -> Pose2 {
        let c = grid.model.cell;
        let n = (window.half_translation / c).round() as i64;
        let m = (window.half_heading / window.heading_step).round() as i64;
        let prior = Prior::new(predicted.yaw, c, window.heading_step, sigma);
        let mut best = (f64::NEG_INFINITY, Pose2::default());
        for k in -m..=m {
            let yaw = predicted.yaw + k as f64 * window.heading_step;
            let place = se2::Placement::new(&Pose2::new(predicted.x, predicted.y, yaw));
            for j in -n..=n {
                for i in -n..=n {
                    let points: f32 = scan.iter().fold(0.0, |sum, p| {
                        let (x, y) = cell_of(&grid.origin, c, &place.apply(p));
                        sum + grid.value(i64::from(x) + i, i64::from(y) + j)
                    });
                    let score = f64::from(points) - prior.offset(i, j, k);
                    if score > best.0 {
                        let pose = Pose2::new(
                            predicted.x + i as f64 * c,
                            predicted.y + j as f64 * c,
                            wrap_angle(yaw),
                        );
                        best = (score, pose);
                    }
                }
            }
        }
        best.1
    }

    const WIDE: PriorSigma2 = PriorSigma2 {
        along: 10.0,
        across: 10.0,
        heading: 10.0,
    };

    #[test]
    fn floor_cell_is_the_clamped_floor() {
        let near = (-400..=400).map(|k| f64::from(k) * 0.0125);
        let edges = [
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            1.0 - f64::EPSILON,
            -1.0 + f64::EPSILON,
            1073741823.5,
            -1073741823.5,
            1073741824.5,
            -1073741824.5,
            4.5e15 + 0.5,
            -4.5e15 - 0.5,
            1e19,
            -1e19,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for v in near.chain(edges) {
            let limit = f64::from(1 << 30);
            assert_eq!(floor_cell(v), v.floor().clamp(-limit, limit) as i32, "{v}");
        }
    }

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

    /// Every level's block maxima are the largest value of their block, also where a block
    /// reaches past the grid's edges.
    #[test]
    fn the_block_maxima_are_the_maxima_of_their_blocks() {
        let grid = LikelihoodGrid::new(&scene(), LikelihoodModel::default()).expect("grid");
        let (w, h) = (grid.width as i64, grid.height as i64);
        for level in 1..=MAX_LEVEL {
            let side = 1i64 << level;
            for y in (-side - 1..h + 2).step_by(3) {
                for x in (-side - 1..w + 2).step_by(2) {
                    let max = (0..side)
                        .flat_map(|dy| (0..side).map(move |dx| (dx, dy)))
                        .map(|(dx, dy)| grid.value(x + dx, y + dy))
                        .fold(f32::NEG_INFINITY, f32::max);
                    assert_eq!(
                        grid.level(level).bound(x, y),
                        max,
                        "level {level} at ({x}, {y})"
                    );
                }
            }
        }
    }

    /// A grid made in the memory of another, larger or smaller, is the grid made anew.
    #[test]
    fn a_grid_made_in_an_earlier_grids_memory_is_the_same() {
        let model = LikelihoodModel::default();
        let small: Vec<Point2<f64>> = scene().into_iter().filter(|p| p.x < 1.0).collect();
        let large: Vec<Point2<f64>> = scene()
            .into_iter()
            .chain([Point2::new(9.0, -3.0)])
            .collect();
        for (first, second) in [(&large, &small), (&small, &large)] {
            let earlier = LikelihoodGrid::new(first, model);
            let reused = LikelihoodGrid::reusing(earlier, second, model).expect("grid");
            let fresh = LikelihoodGrid::new(second, model).expect("grid");
            assert_eq!(
                (reused.origin, reused.width, reused.height),
                (fresh.origin, fresh.width, fresh.height)
            );
            assert_eq!(reused.values, fresh.values);
            assert_eq!(reused.maxima.len(), fresh.maxima.len());
            for (a, b) in reused.maxima.iter().zip(&fresh.maxima) {
                assert_eq!((a.side, a.width, a.height), (b.side, b.width, b.height));
                assert_eq!(a.values, b.values);
            }
        }
    }

    /// The branch and bound returns the exhaustive search's pose, to the bit, over random
    /// scenes, scans (some partly outside the map), predictions, priors (from a corridor's
    /// tight one to none), windows of 1 to 25 cells a side (every level of blocks) and of 1
    /// to 301 headings (groups of headings whole and clipped, points whose arcs span one, a
    /// few and too many blocks).
    #[test]
    fn the_branch_and_bound_finds_the_exhaustive_searchs_pose() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let model = LikelihoodModel::default();
        for case in 0..120 {
            let mut world = scene();
            for _ in 0..rng.random_range(0..40) {
                world.push(Point2::new(
                    rng.random_range(-1.0..4.0),
                    rng.random_range(-1.0..4.0),
                ));
            }
            let grid = LikelihoodGrid::new(&world, model).expect("grid");
            let truth = Pose2::new(
                rng.random_range(0.5..2.5),
                rng.random_range(0.5..2.5),
                rng.random_range(-1.0..1.0),
            );
            let mut scan = seen_from(&truth, &world);
            scan.truncate(rng.random_range(5..scan.len()));
            scan.push(Point2::new(30.0, -30.0));
            let predicted = Pose2::new(
                truth.x + rng.random_range(-0.3..0.3),
                truth.y + rng.random_range(-0.3..0.3),
                truth.yaw + rng.random_range(-0.3..0.3),
            );
            let window = SearchWindow {
                half_translation: rng.random_range(0..=12) as f64 * model.cell,
                half_heading: rng.random_range(0.0..1.5),
                heading_step: rng.random_range(0.01..0.05),
            };
            let sigma = match case % 3 {
                0 => WIDE,
                1 => PriorSigma2 {
                    along: 0.3,
                    across: 0.02,
                    heading: 0.05,
                },
                _ => PriorSigma2::isotropic(f64::INFINITY, f64::INFINITY),
            };
            let found = grid.search(&scan, &predicted, &window, &sigma);
            let expected = exhaustive(&grid, &scan, &predicted, &window, &sigma);
            assert_eq!(found, Some(expected), "case {case}: {window:?}");
        }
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
        // Cells so large the margin is infinite, or so small the reach is: too many cells, not
        // indices wrapped around (a debug build had overflowed, a release one sliced by 0).
        for cell in [1e308, 1e-300, f64::MIN_POSITIVE] {
            let extreme = LikelihoodModel { cell, ..model };
            assert!(LikelihoodGrid::new(&scene(), extreme).is_none(), "{cell}");
        }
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
        let fine = SearchWindow {
            half_heading: std::f64::consts::PI,
            heading_step: std::f64::consts::PI / MAX_HEADINGS as f64,
            ..window
        };
        assert!(grid.search(&scan, &pose, &fine, &WIDE).is_none());
        assert!(grid.search(&scan, &pose, &window, &WIDE).is_some());
    }
}
