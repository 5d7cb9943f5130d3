//! Sequential RANSAC extraction of straight lines from planar points, with a least-squares
//! refit of each line on its inliers. Seeded, so a run is reproducible.

use nalgebra::{Matrix2, Point2, SymmetricEigen, Vector2};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Parameters of [`extract_lines`].
#[derive(Debug, Clone, PartialEq)]
pub struct RansacConfig {
    /// Random hypotheses per line.
    pub iterations: usize,
    /// Largest distance of an inlier from its line, m.
    pub inlier_distance: f64,
    /// Fewest inliers of a line.
    pub min_inliers: usize,
    /// Most lines extracted.
    pub max_lines: usize,
    /// Seed of the random generator.
    pub seed: u64,
}

impl Default for RansacConfig {
    fn default() -> Self {
        Self {
            iterations: 200,
            inlier_distance: 0.01,
            min_inliers: 4,
            max_lines: 8,
            seed: 7,
        }
    }
}

/// A line `normal . p = offset` with a unit normal, and the indices of its inliers.
#[derive(Debug, Clone, PartialEq)]
pub struct Line2 {
    /// Unit normal.
    pub normal: Vector2<f64>,
    /// Signed distance of the line from the origin along `normal`, m.
    pub offset: f64,
    /// Indices of the inlier points, in increasing order.
    pub inliers: Vec<usize>,
}

impl Line2 {
    /// Signed distance of `p` from the line along the normal, m.
    pub fn distance(&self, p: &Point2<f64>) -> f64 {
        self.normal.dot(&p.coords) - self.offset
    }

    /// Unit direction of the line (the normal turned by -90 degrees).
    pub fn direction(&self) -> Vector2<f64> {
        Vector2::new(self.normal.y, -self.normal.x)
    }
}

/// Total least-squares line through `points`, or `None` for fewer than two distinct points.
pub fn fit_line(points: impl Iterator<Item = Point2<f64>> + Clone) -> Option<(Vector2<f64>, f64)> {
    let n = points.clone().count();
    if n < 2 {
        return None;
    }
    let mean = points.clone().fold(Vector2::zeros(), |a, p| a + p.coords) / n as f64;
    let cov = points.fold(Matrix2::zeros(), |a, p| {
        let d = p.coords - mean;
        a + d * d.transpose()
    });
    let eig = SymmetricEigen::new(cov);
    let k = if eig.eigenvalues[0] <= eig.eigenvalues[1] {
        0
    } else {
        1
    };
    if eig.eigenvalues[1 - k] <= 0.0 {
        return None;
    }
    let normal: Vector2<f64> = eig.eigenvectors.column(k).into_owned();
    Some((normal, normal.dot(&mean)))
}

/// Extracts up to `max_lines` lines, each time from the points not yet explained, best
/// supported first.
pub fn extract_lines(points: &[Point2<f64>], config: &RansacConfig) -> Vec<Line2> {
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let mut free: Vec<usize> = (0..points.len()).collect();
    let mut lines = Vec::new();
    let min_inliers = config.min_inliers.max(2);
    while lines.len() < config.max_lines && free.len() >= min_inliers {
        let mut best: Option<(Vector2<f64>, f64, usize)> = None;
        for _ in 0..config.iterations {
            let a = points[free[rng.random_range(0..free.len())]];
            let b = points[free[rng.random_range(0..free.len())]];
            let d = b - a;
            if d.norm() < 1e-9 {
                continue;
            }
            let normal = Vector2::new(-d.y, d.x).normalize();
            let offset = normal.dot(&a.coords);
            let count = free
                .iter()
                .filter(|&&i| {
                    (normal.dot(&points[i].coords) - offset).abs() <= config.inlier_distance
                })
                .count();
            if best.is_none_or(|(_, _, c)| count > c) {
                best = Some((normal, offset, count));
            }
        }
        let Some((mut normal, mut offset, count)) = best else {
            break;
        };
        if count < min_inliers {
            break;
        }
        // Refit on the inliers, then take the inliers of the refined line.
        let near = |normal: &Vector2<f64>, offset: f64| -> Vec<usize> {
            free.iter()
                .copied()
                .filter(|&i| {
                    (normal.dot(&points[i].coords) - offset).abs() <= config.inlier_distance
                })
                .collect()
        };
        let first = near(&normal, offset);
        if let Some((n, o)) = fit_line(first.iter().map(|&i| points[i])) {
            let refined = near(&n, o);
            if refined.len() >= first.len() {
                (normal, offset) = (n, o);
            }
        }
        let inliers = near(&normal, offset);
        if inliers.len() < min_inliers {
            break;
        }
        free.retain(|i| inliers.binary_search(i).is_err());
        lines.push(Line2 {
            normal,
            offset,
            inliers,
        });
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_two_lines_among_outliers() {
        let mut pts: Vec<Point2<f64>> =
            (0..50).map(|k| Point2::new(k as f64 * 0.02, 0.0)).collect();
        pts.extend((0..30).map(|k| Point2::new(1.2, 0.1 + k as f64 * 0.01)));
        pts.extend([Point2::new(0.3, 0.5), Point2::new(0.7, -0.4)]);
        let lines = extract_lines(&pts, &RansacConfig::default());
        assert!(lines.len() >= 2);
        assert_eq!(lines[0].inliers.len(), 50);
        assert!(lines[0].normal.y.abs() > 0.999 && lines[0].offset.abs() < 1e-9);
        assert_eq!(lines[1].inliers.len(), 30);
        assert!((lines[1].distance(&Point2::new(1.2, 5.0))).abs() < 1e-9);
    }
}
