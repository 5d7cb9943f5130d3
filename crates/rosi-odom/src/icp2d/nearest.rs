//! The nearest map point of each scan point, Gauss-Newton iteration after iteration, with
//! fewer k-d tree queries and the same answers.
//!
//! The map keeps, for each of its points, its `k` nearest map points (itself among them; the
//! neighbourhood its normal is fitted to) and the distance `reach` of the farthest
//! ([`Neighbours`]). Between two iterations of [`super::match_scan`] a scan point moves by the
//! pose update, millimetres once the match settles, and its nearest map point `p` of the last
//! iteration stays near. Every map point outside `p`'s neighbourhood is at least `reach` from
//! `p`, so at least `reach - |q - p|` from the scan point's new place `q` (triangle
//! inequality). Where the nearest of the neighbourhood is nearer than that, it is the nearest
//! of the map, and the answer the tree's `nearest_one` gives, to the bit: its squared distance
//! is computed as the tree computes it, and a tie, where the tree's order would decide, goes to
//! the tree instead. Where the bound puts every map point beyond the correspondence distance,
//! the point has no correspondence, as the tree would have said.

use kiddo::{NearestNeighbour, SquaredEuclidean};
use nalgebra::Point2;

use super::LineMap2;

/// How much nearer than the bound the nearest neighbour must be, m: far above the rounding of
/// distances of some metres (about 1e-15 m), far below the spacing of map points.
const SLACK: f64 = 1e-9;

/// The squared distance of `a` and `b`, m^2, summed as the tree sums it.
fn squared_distance(a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    let (dx, dy) = (a.x - b.x, a.y - b.y);
    dx * dx + dy * dy
}

/// Each map point's nearest map points (itself among them) and how far they reach.
#[derive(Debug, Clone, Default)]
pub struct Neighbours {
    /// The neighbours of point `i` are `items[i * stride..(i + 1) * stride]`.
    items: Vec<u32>,
    /// Neighbours per point: the `k` asked for, or all points of a smaller map.
    stride: usize,
    /// Distance from each point to its farthest neighbour, m; infinite where they are the
    /// whole map.
    reach: Vec<f64>,
}

impl Neighbours {
    /// Adds the next map point's neighbours, `found` by the tree's `nearest_n` (nearest first),
    /// of a map of `map_len` points.
    pub fn push(&mut self, found: &[NearestNeighbour<f64, u64>], map_len: usize) {
        self.stride = found.len();
        self.items.extend(found.iter().map(|n| n.item as u32));
        self.reach.push(match found.last() {
            Some(last) if found.len() < map_len => last.distance.sqrt(),
            _ => f64::INFINITY,
        });
    }

    fn of(&self, point: u32) -> &[u32] {
        let i = point as usize * self.stride;
        &self.items[i..i + self.stride]
    }
}

/// Correspondences for the points of one scan, as the map's tree (`nearest_one`) gives them.
pub struct NearestPoints<'a> {
    map: &'a LineMap2,
    /// Each scan point's nearest map point of the last iteration.
    last: Vec<Option<u32>>,
}

impl<'a> NearestPoints<'a> {
    /// For `scan_points` points of a scan, over `map`.
    pub fn new(map: &'a LineMap2, scan_points: usize) -> Self {
        Self {
            map,
            last: vec![None; scan_points],
        }
    }

    /// The map point nearest to scan point `i` at `q` (map frame, m), by index, where its
    /// squared distance is at most `max_d2` (m^2); `None` where it is farther.
    pub fn within(&mut self, i: usize, q: Point2<f64>, max_d2: f64) -> Option<u32> {
        if let Some(last) = self.last[i] {
            let neighbourhood = self.map.neighbours.of(last);
            let mut best = (last, f64::INFINITY);
            let mut tie = false;
            for &item in neighbourhood {
                let d2 = squared_distance(&self.map.points[item as usize], &q);
                if d2 < best.1 {
                    best = (item, d2);
                    tie = false;
                } else if d2 == best.1 {
                    tie = true;
                }
            }
            // Every map point outside the neighbourhood is at least this far from `q`.
            let moved = squared_distance(&self.map.points[last as usize], &q).sqrt();
            let beyond = self.map.neighbours.reach[last as usize] - moved - SLACK;
            if !tie && best.1.sqrt() < beyond {
                self.last[i] = Some(best.0);
                return (best.1 <= max_d2).then_some(best.0);
            }
            if best.1 > max_d2 && beyond > 0.0 && beyond * beyond > max_d2 {
                return None;
            }
        }
        let nearest = self.map.tree.nearest_one::<SquaredEuclidean>(&[q.x, q.y]);
        let item = nearest.item as u32;
        self.last[i] = Some(item);
        (nearest.distance <= max_d2).then_some(item)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every answer is the tree's own `nearest_one` within the distance, to the bit, along
    /// random walks of scan points through maps of walls, grids (ties) and repeated points,
    /// in steps small and large, at correspondence distances small and large.
    #[test]
    fn answers_as_the_tree_does() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut random = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for case in 0..60 {
            let n = [1, 3, 6, 7, 50, 400][case % 6];
            let k = [3, 4, 6, 10][case % 4];
            let mut points: Vec<Point2<f64>> = (0..n)
                .map(|j| match j % 3 {
                    // A wall, a grid (equidistant points) and scatter.
                    0 => Point2::new(0.05 * j as f64, 2.0),
                    1 => Point2::new((j % 7) as f64 * 0.1, (j % 5) as f64 * 0.1),
                    _ => Point2::new(4.0 * random() - 2.0, 4.0 * random() - 2.0),
                })
                .collect();
            if n > 3 {
                points[n - 1] = points[0];
            }
            let map = LineMap2::new(points, k, 0.4).expect("a map");
            let tree = &map.tree;
            let mut nearest = NearestPoints::new(&map, 8);
            let mut walkers: Vec<Point2<f64>> = (0..8)
                .map(|_| Point2::new(4.0 * random() - 2.0, 4.0 * random() - 2.0))
                .collect();
            for step in 0..80 {
                let scale = [1e-4, 3e-3, 0.05, 0.5][step % 4];
                let max_d = [0.01, 0.05, 0.3, 1.0, 10.0][step % 5];
                for (i, w) in walkers.iter_mut().enumerate() {
                    // Now and then exactly onto a point of the grid or between two, for ties.
                    *w = if step % 13 == 5 {
                        Point2::new(0.05 * (i % 5) as f64, 0.1 * (i % 3) as f64)
                    } else {
                        *w + scale * nalgebra::Vector2::new(random() - 0.5, random() - 0.5)
                    };
                    let want = tree.nearest_one::<SquaredEuclidean>(&[w.x, w.y]);
                    let want = (want.distance <= max_d * max_d).then_some(want.item as u32);
                    let got = nearest.within(i, *w, max_d * max_d);
                    assert_eq!(got, want, "case {case} step {step} point {i}");
                }
            }
        }
    }
}
