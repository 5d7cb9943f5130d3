//! [`LikelihoodGrid::search`]: the branch and bound over a window of poses.
//!
//! The search starts from groups of [`GROUP`] consecutive headings. A group's bound takes, for
//! each point, the box of cells its arc sweeps over the group's headings ([`Sweep`]), widened
//! by the window's translations, and the grid's largest value over that region. The cells of
//! a heading are only computed once its group's bound reaches the best pose found so far. Below
//! a group come the blocks of translations at each of its headings, bounded by the grid's block
//! maxima, down to single poses.
//!
//! Every sum of values or bounds stops once it falls below what it must reach to matter
//! ([`sum_above`]): most blocks are pruned that way part of the way through their points.
//!
//! On the laser-only `aces` run (201 headings, 13 groups) the cells of 64 headings a scan are
//! computed (median; 68 mean) instead of all, and the bench's median went from 0.61 to 0.50 ms
//! a scan; stopping the sums early took it to 0.46 ms. Groups of 4, 8 and 32 headings gave
//! 0.59, 0.55 and 0.53 ms; groups of 32 or 64 split in halves down to 8 or 16 were no faster
//! than 16 alone.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::FRAC_PI_2;

use nalgebra::{Point2, Vector2};
use rosi_kinematics::{Pose2, wrap_angle};

use super::{LikelihoodGrid, MAX_HEADINGS, MAX_LEVEL, MAX_SIDE, SearchWindow, cell_of};
use crate::icp2d::PriorSigma2;
use crate::se2;

/// Headings per group of the search's first level (module doc: the figures behind 16).
const GROUP: i64 = 16;

/// A region of cells wider than this many blocks of the highest level a side is bounded by 0,
/// the largest value any cell holds (a log-likelihood), instead of by its blocks' maxima.
const MAX_TILES: i64 = 4;

impl LikelihoodGrid {
    /// The pose of `scan` (scan-frame points, m) in `window` around `predicted` that
    /// maximises the scan's log-likelihood plus that of a Gaussian prior of deviations `sigma`
    /// about `predicted` (which only breaks ties where the scene leaves the pose free, such as
    /// along a corridor). Translations are tried every grid cell, headings every
    /// `window.heading_step`; of equal scores the first in the order (heading, y, x), each
    /// ascending, is kept. `None` for an empty scan, or a window that is not finite, wider
    /// than the largest grid or of more than [`MAX_HEADINGS`] headings.
    pub fn search(
        &self,
        scan: &[Point2<f64>],
        predicted: &Pose2,
        window: &SearchWindow,
        sigma: &PriorSigma2,
    ) -> Option<Pose2> {
        let c = self.model.cell;
        let (k, i, j) = Search::new(self, scan, predicted, window, sigma)?.run();
        Some(Pose2::new(
            predicted.x + i as f64 * c,
            predicted.y + j as f64 * c,
            wrap_angle(predicted.yaw + k as f64 * window.heading_step),
        ))
    }
}

/// One search: a scan, a window of `2 m + 1` headings and `2 n + 1` cells a side around a
/// prediction, and the cells of the scan's points at the headings computed so far.
struct Search<'a> {
    grid: &'a LikelihoodGrid,
    scan: &'a [Point2<f64>],
    predicted: &'a Pose2,
    /// Between headings, rad.
    step: f64,
    n: i64,
    m: i64,
    prior: Prior,
    /// The distance of each point from the scan's origin, m.
    ranges: Vec<f64>,
    /// `cells[k + m]`: the cell of each point at heading `k` with the translation (0, 0);
    /// empty until computed.
    cells: Vec<Vec<(i32, i32)>>,
}

impl<'a> Search<'a> {
    /// The search of `window` around `predicted`, no cells computed yet; `None` for an empty
    /// scan, or a window that is not finite, wider than [`MAX_SIDE`] cells or of more than
    /// [`MAX_HEADINGS`] headings.
    fn new(
        grid: &'a LikelihoodGrid,
        scan: &'a [Point2<f64>],
        predicted: &'a Pose2,
        window: &SearchWindow,
        sigma: &PriorSigma2,
    ) -> Option<Self> {
        let c = grid.model.cell;
        let finite = window.half_translation.is_finite()
            && window.half_heading.is_finite()
            && window.heading_step.is_finite()
            && window.heading_step > 0.0;
        if scan.is_empty() || !finite {
            return None;
        }
        let n = (window.half_translation.max(0.0) / c).round() as i64;
        if 2 * n + 1 > MAX_SIDE as i64 || window.headings() > MAX_HEADINGS as f64 {
            return None;
        }
        let m = window.half_headings() as i64;
        Some(Self {
            grid,
            scan,
            predicted,
            step: window.heading_step,
            n,
            m,
            prior: Prior::new(predicted.yaw, c, window.heading_step, sigma),
            ranges: scan.iter().map(|p| p.coords.norm()).collect(),
            cells: vec![Vec::new(); (2 * m + 1) as usize],
        })
    }

    /// The best pose `(k, i, j)` (heading steps, cells).
    fn run(&mut self) -> (i64, i64, i64) {
        let (n, m) = (self.n, self.m);
        let top = side_level((2 * n + 1) as usize).min(MAX_LEVEL);
        self.compute_cells(0);
        let mut best = Candidate {
            score: f64::NEG_INFINITY,
            order: i64::MAX,
            pose: (0, 0, 0),
        };
        best = best.or(self.candidate(0, 0, 0, best.score));
        let mut blocks: BinaryHeap<Block> = (-m..=m)
            .step_by(GROUP as usize)
            .filter_map(|k| self.group(k, best.score))
            .collect();
        while let Some(b) = blocks.pop() {
            if b.bound < best.score - slack(best.score) {
                break;
            }
            match b.span {
                Span::Headings { first } => {
                    for k in first..=(first + GROUP - 1).min(m) {
                        self.compute_cells(k);
                        if top == 0 {
                            best = best.or(self.candidate(k, 0, 0, best.score));
                            continue;
                        }
                        let starts = || (-n..=n).step_by(1 << top);
                        for j in starts() {
                            for i in starts() {
                                blocks.extend(self.block(top, k, i, j, best.score));
                            }
                        }
                    }
                }
                Span::Translations { level, k, i, j } => {
                    let half = 1i64 << (level - 1);
                    for (di, dj) in [(0, 0), (half, 0), (0, half), (half, half)] {
                        let (i, j) = (i + di, j + dj);
                        if i > n || j > n {
                            continue;
                        }
                        if level == 1 {
                            best = best.or(self.candidate(k, i, j, best.score));
                        } else {
                            blocks.extend(self.block(level - 1, k, i, j, best.score));
                        }
                    }
                }
            }
        }
        best.pose
    }

    /// The pose of the prediction's translation at heading `k`.
    fn pose(&self, k: i64) -> Pose2 {
        let yaw = self.predicted.yaw + k as f64 * self.step;
        Pose2::new(self.predicted.x, self.predicted.y, yaw)
    }

    /// Fills `cells` at heading `k`, if not yet done.
    fn compute_cells(&mut self, k: i64) {
        let index = (k + self.m) as usize;
        if !self.cells[index].is_empty() {
            return;
        }
        let place = se2::Placement::new(&self.pose(k));
        let (origin, c) = (&self.grid.origin, self.grid.model.cell);
        self.cells[index] = self
            .scan
            .iter()
            .map(|p| cell_of(origin, c, &place.apply(p)))
            .collect();
    }

    /// The sum of the values of `level` at the points' cells at heading `k` shifted by
    /// `(i, j)`: a pose's log-likelihood at level 0, the bound of a block of translations
    /// above; `None` once it falls below `limit` ([`sum_above`]).
    fn block_score(&self, level: u32, k: i64, i: i64, j: i64, limit: f64) -> Option<f64> {
        let values = self.grid.level(level);
        let points = self.cells[(k + self.m) as usize]
            .iter()
            .map(|&(x, y)| values.bound(i64::from(x) + i, i64::from(y) + j));
        sum_above(points, limit)
    }

    /// The pose `(k, i, j)` and its score, unless that is below `to_beat` (then it could not
    /// be the best).
    fn candidate(&self, k: i64, i: i64, j: i64, to_beat: f64) -> Option<Candidate> {
        let (n, side) = (self.n, 2 * self.n + 1);
        let offset = self.prior.offset(i, j, k);
        let points = self.block_score(0, k, i, j, to_beat - slack(to_beat) + offset)?;
        Some(Candidate {
            score: points - offset,
            order: ((k + self.m) * side + j + n) * side + i + n,
            pose: (k, i, j),
        })
    }

    /// The block of translations `[i, i + 2^level) x [j, j + 2^level)` (clipped to the
    /// window) at heading `k`, with its bound, unless that is below `to_beat`.
    fn block(&self, level: u32, k: i64, i: i64, j: i64, to_beat: f64) -> Option<Block> {
        let prior = self.prior.lower_bound(level, self.n, i, j, k);
        let points = self.block_score(level, k, i, j, to_beat - slack(to_beat) + prior)?;
        Some(Block {
            bound: points - prior,
            span: Span::Translations { level, k, i, j },
        })
    }

    /// The group of headings `[k, k + GROUP)` (clipped to the window) at every translation,
    /// with its bound: for each point, the grid's largest value over the box of cells it
    /// sweeps ([`Sweep`]) widened by the window's translations.
    fn group(&self, k: i64, to_beat: f64) -> Option<Block> {
        let (n, last) = (self.n, (k + GROUP - 1).min(self.m));
        let sweep = Sweep::new(self.pose(k), self.pose(last));
        let (origin, c) = (&self.grid.origin, self.grid.model.cell);
        let top = self.grid.level(MAX_LEVEL);
        let side = 1i64 << MAX_LEVEL;
        let points = self.scan.iter().zip(&self.ranges).map(|(p, &range)| {
            let (lo, hi) = sweep.cells(origin, c, p, range);
            let (x0, y0) = (i64::from(lo.0) - n, i64::from(lo.1) - n);
            let (x1, y1) = (i64::from(hi.0) + n, i64::from(hi.1) + n);
            let tiles = |lo: i64, hi: i64| (hi - lo) / side + 1;
            let (tx, ty) = (tiles(x0, x1), tiles(y0, y1));
            if tx == 1 && ty == 1 {
                top.bound(x0, y0)
            } else if tx > MAX_TILES || ty > MAX_TILES {
                0.0
            } else {
                let xs = || (x0..=x1).step_by(side as usize);
                (y0..=y1)
                    .step_by(side as usize)
                    .flat_map(|y| xs().map(move |x| (x, y)))
                    .map(|(x, y)| top.bound(x, y))
                    .fold(f32::NEG_INFINITY, f32::max)
            }
        });
        // The window holds the prediction's translation, which the prior does not price.
        let nearest = 0i64.clamp(k, last);
        let covering = side_level((2 * n + 1) as usize);
        let prior = self.prior.lower_bound(covering, n, -n, -n, nearest);
        let points = sum_above(points, to_beat - slack(to_beat) + prior)?;
        Some(Block {
            bound: points - prior,
            span: Span::Headings { first: k },
        })
    }
}

/// The sum of `values`, each at most 0 (log-likelihoods and their maxima), in their order and
/// in `f32`, or `None` once a partial sum falls below `limit`: adding such a value never
/// raises a sum, rounding included, so the whole would be below it too. Summing bounds in the
/// order of the values they bound gives a sum at least theirs, rounding included. The partial
/// sum is checked every 16 values.
fn sum_above(values: impl Iterator<Item = f32>, limit: f64) -> Option<f64> {
    let mut sum = 0f32;
    for (index, v) in values.enumerate() {
        sum += v;
        if index % 16 == 15 && f64::from(sum) < limit {
            return None;
        }
    }
    let sum = f64::from(sum);
    (sum >= limit).then_some(sum)
}

/// How far a bound may fall short of a score and still be split: the bound and a pose's score
/// are summed alike, but the prior's bound is another expression of the same quadratic.
fn slack(score: f64) -> f64 {
    1e-9 * score.abs().max(1.0)
}

/// A scan turned about its origin from one pose's heading to another's.
struct Sweep {
    /// The pose at the turn's first heading, as the map from scan to grid coordinates.
    first: se2::Placement,
    /// The same at its last heading.
    last: se2::Placement,
    /// `1 - cos(a / 2)` for a turn `a` of less than a half turn: a point at range `r` sweeps
    /// an arc that strays at most `r` times this from its chord. 2 for larger turns: the box
    /// of the ends widened by `2 r` holds the whole circle.
    sag: f64,
}

impl Sweep {
    /// The turn from `first`'s heading to `last`'s about their translation (`first`'s).
    fn new(first: Pose2, last: Pose2) -> Self {
        let half = 0.5 * (last.yaw - first.yaw).abs();
        let sag = if half < FRAC_PI_2 {
            1.0 - half.cos()
        } else {
            2.0
        };
        Self {
            first: se2::Placement::new(&first),
            last: se2::Placement::new(&last),
            sag,
        }
    }

    /// The lower and upper corner cells of a box that holds scan point `p` (at `range` m from
    /// the scan's origin) at every heading of the turn, in a grid whose cell `(0, 0)` has
    /// its lower corner at `origin` and cells of side `cell` (m): the box of its positions
    /// at the two ends, widened by the arc's stray and a micrometre for rounding.
    fn cells(
        &self,
        origin: &Point2<f64>,
        cell: f64,
        p: &Point2<f64>,
        range: f64,
    ) -> ((i32, i32), (i32, i32)) {
        let (a, b) = (self.first.apply(p), self.last.apply(p));
        let widen = Vector2::repeat(range * self.sag + 1e-6);
        (
            cell_of(origin, cell, &(a.inf(&b) - widen)),
            cell_of(origin, cell, &(a.sup(&b) + widen)),
        )
    }
}

/// The prior's cost of a translation of `(i, j)` cells and `k` heading steps from the
/// prediction: half the squared Mahalanobis distance, along and across the predicted heading.
pub(super) struct Prior {
    /// Sine and cosine of the predicted heading (computed once: the search prices thousands
    /// of poses).
    sin_cos: (f64, f64),
    cell: f64,
    heading_step: f64,
    sigma: PriorSigma2,
}

impl Prior {
    /// The prior about a prediction of heading `predicted_yaw` (rad), deviations `sigma`, on
    /// cells of `cell` (m) and headings every `heading_step` (rad).
    pub(super) fn new(
        predicted_yaw: f64,
        cell: f64,
        heading_step: f64,
        sigma: &PriorSigma2,
    ) -> Self {
        Self {
            sin_cos: predicted_yaw.sin_cos(),
            cell,
            heading_step,
            sigma: *sigma,
        }
    }

    pub(super) fn offset(&self, i: i64, j: i64, k: i64) -> f64 {
        let (s, co) = self.sin_cos;
        let (dx, dy) = (i as f64 * self.cell, j as f64 * self.cell);
        let (along, across) = (co * dx + s * dy, -s * dx + co * dy);
        let dyaw = k as f64 * self.heading_step;
        0.5 * ((along / self.sigma.along).powi(2)
            + (across / self.sigma.across).powi(2)
            + (dyaw / self.sigma.heading).powi(2))
    }

    /// A lower bound of [`Self::offset`] over the translations of the block `[i, i + 2^level)
    /// x [j, j + 2^level)` within `-n..=n`: the nearest of them to the prediction, at the
    /// smaller of the two translation weights.
    fn lower_bound(&self, level: u32, n: i64, i: i64, j: i64, k: i64) -> f64 {
        let last = (1i64 << level) - 1;
        let nearest = |lo: i64| (0i64.clamp(lo, (lo + last).min(n)) as f64) * self.cell;
        let (dx, dy) = (nearest(i), nearest(j));
        let weight = self.sigma.along.max(self.sigma.across).powi(-2);
        let dyaw = k as f64 * self.heading_step;
        0.5 * ((dx * dx + dy * dy) * weight + (dyaw / self.sigma.heading).powi(2))
    }
}

/// The smallest level whose blocks (`2^level` cells) cover `side` cells.
fn side_level(side: usize) -> u32 {
    side.next_power_of_two().trailing_zeros()
}

/// A pose of the search and its score; `pose` is `(k, i, j)` (heading steps, cells).
#[derive(Debug, Clone, Copy)]
struct Candidate {
    score: f64,
    /// Its place in the order (heading, y, x) that breaks ties.
    order: i64,
    pose: (i64, i64, i64),
}

impl Candidate {
    /// The better of `self` and `other`, if any.
    fn or(self, other: Option<Self>) -> Self {
        match other {
            Some(other) if other.beats(&self) => other,
            _ => self,
        }
    }

    fn beats(&self, other: &Self) -> bool {
        self.score > other.score || (self.score == other.score && self.order < other.order)
    }
}

/// A set of poses of the search and the upper bound of their scores.
struct Block {
    bound: f64,
    span: Span,
}

/// The poses of a [`Block`].
#[derive(Debug, Clone, Copy)]
enum Span {
    /// Headings `[first, first + GROUP)` (clipped to the window) at every translation.
    Headings { first: i64 },
    /// Translations `[i, i + 2^level) x [j, j + 2^level)` (clipped to the window) at heading
    /// `k`.
    Translations { level: u32, k: i64, i: i64, j: i64 },
}

impl PartialEq for Block {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Block {}

impl PartialOrd for Block {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Block {
    fn cmp(&self, other: &Self) -> Ordering {
        self.bound.total_cmp(&other.bound)
    }
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    use super::*;
    use crate::correlative::LikelihoodModel;

    /// `sum_above` is the sum in order, in `f32`, where it reaches the limit, and `None`
    /// where it does not, wherever the partial sums cross it.
    #[test]
    fn sum_above_is_the_ordered_sum_or_none_below_the_limit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for len in [0, 1, 15, 16, 17, 100] {
            let values: Vec<f32> = (0..len).map(|_| -rng.random_range(0.0..4.5f32)).collect();
            let sum = f64::from(values.iter().fold(0f32, |s, v| s + v));
            for limit in [
                f64::NEG_INFINITY,
                sum - 1e-3,
                sum,
                sum + 1e-3,
                0.5 * sum,
                1.0,
            ] {
                let expected = (sum >= limit).then_some(sum);
                assert_eq!(
                    sum_above(values.iter().copied(), limit),
                    expected,
                    "{len} {limit}"
                );
            }
        }
    }

    /// The box of a sweep holds the point's cell at every heading between its ends, for
    /// turns of up to 40 degrees either way and points out to 40 m, where the arc strays up
    /// to 2.4 m (48 cells) from its chord, and for turns of up to 800 degrees.
    #[test]
    fn a_sweeps_box_holds_the_cells_at_every_heading_between() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let origin = Point2::new(-50.0, -50.0);
        for _ in 0..2000 {
            let start = Pose2::new(
                rng.random_range(-1.0..1.0),
                0.3,
                rng.random_range(-3.0..3.0),
            );
            let most: f64 = if rng.random_bool(0.8) { 40.0 } else { 800.0 };
            let turn = rng.random_range(-most..most).to_radians();
            let end = Pose2::new(start.x, start.y, start.yaw + turn);
            let p = Point2::new(rng.random_range(-40.0..40.0), rng.random_range(-40.0..40.0));
            let sweep = Sweep::new(start, end);
            let (lo, hi) = sweep.cells(&origin, 0.05, &p, p.coords.norm());
            for t in 0..=50 {
                let pose = Pose2::new(start.x, start.y, start.yaw + turn * f64::from(t) / 50.0);
                let (x, y) = cell_of(&origin, 0.05, &se2::transform(&pose, &p));
                assert!((lo.0..=hi.0).contains(&x) && (lo.1..=hi.1).contains(&y));
            }
        }
    }

    /// Every bound the search uses, of a group of headings or of a block of translations, is
    /// at least the score of each pose it bounds, rounding included: the search's exactness
    /// rests on it. Random walls seen from near the prediction (so that good poses score near
    /// the bounds), out to 8 or 40 m (arcs over one block or many), windows of up to 9 cells
    /// a side and 3 groups of headings 0.05 to 1 degree apart.
    #[test]
    fn every_bound_is_at_least_the_scores_it_bounds() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let model = LikelihoodModel::default();
        for case in 0..40 {
            let reach = if case % 2 == 0 { 8.0 } else { 40.0 };
            let mut map = Vec::new();
            for _ in 0..12 {
                let a = Point2::new(
                    rng.random_range(-reach..reach),
                    rng.random_range(-reach..reach),
                );
                let along = Vector2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                map.extend((0..200).map(|s| a + along * (0.02 * s as f64)));
            }
            let grid = LikelihoodGrid::new(&map, model).expect("grid");
            let truth = Pose2::new(rng.random_range(-1.0..1.0), 0.5, 0.3);
            let inverse = se2::inverse(&truth);
            let scan: Vec<Point2<f64>> = map
                .iter()
                .step_by(40)
                .map(|p| se2::transform(&inverse, p))
                .collect();
            let (n, m) = (rng.random_range(0..=4), rng.random_range(0..=2 * GROUP));
            let step = rng.random_range(0.05..1.0f64).to_radians();
            let off = |rng: &mut rand_chacha::ChaCha8Rng, r: f64| rng.random_range(-r..r);
            let predicted = Pose2::new(
                truth.x + off(&mut rng, 0.1),
                truth.y + off(&mut rng, 0.1),
                truth.yaw + off(&mut rng, m as f64 * step),
            );
            let sigma = PriorSigma2::isotropic(0.3, 0.2);
            let window = SearchWindow {
                half_translation: n as f64 * model.cell,
                half_heading: m as f64 * step,
                heading_step: step,
            };
            let search = Search::new(&grid, &scan, &predicted, &window, &sigma);
            let mut search = search.expect("a valid window");
            assert_eq!((search.n, search.m), (n, m));
            for k in -m..=m {
                search.compute_cells(k);
            }
            let none = f64::NEG_INFINITY;
            let score = |k: i64, i: i64, j: i64| {
                let candidate = search.candidate(k, i, j, none).expect("no limit");
                candidate.score
            };
            for first in (-m..=m).step_by(GROUP as usize) {
                let bound = search.group(first, none).expect("no limit").bound;
                for k in first..=(first + GROUP - 1).min(m) {
                    for (i, j) in (-n..=n).flat_map(|j| (-n..=n).map(move |i| (i, j))) {
                        assert!(
                            bound >= score(k, i, j) - 1e-9,
                            "case {case}: group {first}, {k}"
                        );
                        for level in 1..=MAX_LEVEL {
                            let size = 1i64 << level;
                            let corner = |v: i64| v - (v + n).rem_euclid(size);
                            let b = search.block(level, k, corner(i), corner(j), none);
                            let b = b.expect("no limit").bound;
                            assert!(b >= score(k, i, j) - 1e-9, "case {case}: level {level}");
                        }
                    }
                }
            }
        }
    }
}
