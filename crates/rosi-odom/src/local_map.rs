//! The local map of 3D odometry: a voxel hash map of world points (m), bounded in size by a
//! maximum number of points per voxel and a maximum distance from the robot, with the local
//! shape of each voxel (plane, line or volume) for point-to-plane registration.

use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};
use rustc_hash::FxHashMap;

use crate::voxel::{VoxelKey, voxel_key};

/// The local shape of the points in a voxel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VoxelShape {
    /// Too few points, or spread along a line only (e.g. one LiDAR ring arc): no reliable
    /// constraint, not used for registration.
    Unknown,
    /// A plane through `centroid` with unit `normal`.
    Plane {
        /// Centroid of the points, m.
        centroid: Point3<f64>,
        /// Unit normal.
        normal: Vector3<f64>,
    },
    /// Spread in all directions (edges, corners, pillars, clutter): registered against the
    /// local plane around the nearest point where there is one.
    Volume,
}

#[derive(Debug, Clone)]
struct Voxel {
    points: Vec<Point3<f64>>,
    shape: VoxelShape,
    /// Points were added since the shape was last computed (within one [`VoxelMap::add`]).
    touched: bool,
}

/// The voxel-hashed local map.
#[derive(Debug, Clone)]
pub struct VoxelMap {
    voxel_size: f64,
    max_points_per_voxel: usize,
    min_point_distance: f64,
    voxels: FxHashMap<VoxelKey, Voxel>,
}

/// The map point nearest a query, with the shape of its voxel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbour<'a> {
    /// The nearest map point, m.
    pub point: Point3<f64>,
    /// Its squared distance from the query, m^2.
    pub distance2: f64,
    /// The shape of its voxel.
    pub shape: VoxelShape,
    /// All the points of its voxel, m.
    pub voxel_points: &'a [Point3<f64>],
}

impl Neighbour<'_> {
    /// The plane through the voxel points within `radius` (m) of the neighbour (PCA), if they
    /// are at least five and planar: the local surface of a volume voxel (a pillar's face, one
    /// side of a corner).
    pub fn local_plane(&self, radius: f64) -> Option<(Point3<f64>, Vector3<f64>)> {
        let r2 = radius * radius;
        let near: Vec<Point3<f64>> = self
            .voxel_points
            .iter()
            .filter(|p| (*p - self.point).norm_squared() <= r2)
            .copied()
            .collect();
        match shape_of(&near, radius) {
            VoxelShape::Plane { centroid, normal } => Some((centroid, normal)),
            _ => None,
        }
    }
}

impl VoxelMap {
    /// An empty map with voxels of edge `voxel_size` (m), at most `max_points_per_voxel` points
    /// in a voxel, no two closer than `min_point_distance` (m).
    pub fn new(voxel_size: f64, max_points_per_voxel: usize, min_point_distance: f64) -> Self {
        Self {
            voxel_size,
            max_points_per_voxel,
            min_point_distance,
            voxels: FxHashMap::default(),
        }
    }

    /// `true` if the map holds no point.
    pub fn is_empty(&self) -> bool {
        self.voxels.is_empty()
    }

    /// Number of points in the map.
    pub fn len(&self) -> usize {
        self.voxels.values().map(|v| v.points.len()).sum()
    }

    /// Adds world points (m) and updates the shapes of the voxels they fall in.
    pub fn add(&mut self, points: &[Point3<f64>]) {
        let mut touched = Vec::new();
        let d2 = self.min_point_distance * self.min_point_distance;
        for p in points {
            let key = voxel_key(p, self.voxel_size);
            // The points grow as they come: `max_points_per_voxel` may be far more than a
            // voxel ever holds (4294967295 had been reserved for each, 100 GB).
            let voxel = self.voxels.entry(key).or_insert_with(|| Voxel {
                points: Vec::new(),
                shape: VoxelShape::Unknown,
                touched: false,
            });
            if voxel.points.len() < self.max_points_per_voxel
                && voxel.points.iter().all(|q| (q - p).norm_squared() >= d2)
            {
                voxel.points.push(*p);
                if !voxel.touched {
                    voxel.touched = true;
                    touched.push(key);
                }
            }
        }
        let size = self.voxel_size;
        for key in touched {
            if let Some(v) = self.voxels.get_mut(&key) {
                v.shape = shape_of(&v.points, size);
                v.touched = false;
            }
        }
    }

    /// Removes the voxels farther than `max_distance` (m) from `origin`.
    pub fn remove_far(&mut self, origin: &Point3<f64>, max_distance: f64) {
        let d2 = max_distance * max_distance;
        self.voxels.retain(|_, v| {
            v.points
                .first()
                .is_some_and(|p| (p - origin).norm_squared() <= d2)
        });
    }

    /// The map point nearest `q` within `max_distance` (m). The voxels the search box touches
    /// are visited from `q`'s own outwards, and one whose box lies farther than the best
    /// point so far is skipped.
    pub fn nearest(&self, q: &Point3<f64>, max_distance: f64) -> Option<Neighbour<'_>> {
        let size = self.voxel_size;
        let lo = voxel_key(&(q - Vector3::repeat(max_distance)), size);
        let hi = voxel_key(&(q + Vector3::repeat(max_distance)), size);
        let own = voxel_key(q, size);
        // Squared distance from `q` to the box of voxel `key`, m^2 (0 for `q`'s own).
        let box_distance2 = |key: &VoxelKey| {
            (0..3)
                .map(|i| {
                    let low = f64::from(key[i]) * size;
                    let gap = (low - q[i]).max(q[i] - (low + size)).max(0.0);
                    gap * gap
                })
                .sum::<f64>()
        };
        let others = (lo[0]..=hi[0])
            .flat_map(|x| {
                (lo[1]..=hi[1]).flat_map(move |y| (lo[2]..=hi[2]).map(move |z| [x, y, z]))
            })
            .filter(|key| *key != own);
        let mut best: Option<Neighbour> = None;
        let mut best_d2 = max_distance * max_distance;
        for key in std::iter::once(own).chain(others) {
            if box_distance2(&key) > best_d2 {
                continue;
            }
            let Some(v) = self.voxels.get(&key) else {
                continue;
            };
            for p in &v.points {
                let d2 = (p - q).norm_squared();
                if d2 <= best_d2 {
                    best_d2 = d2;
                    best = Some(Neighbour {
                        point: *p,
                        distance2: d2,
                        shape: v.shape,
                        voxel_points: &v.points,
                    });
                }
            }
        }
        best
    }
}

/// The shape of a voxel's points (PCA): a plane when thin in one direction and spread in the
/// other two (the second spread at least a tenth of the voxel), unknown when line-like or
/// fewer than five points, else a volume.
fn shape_of(points: &[Point3<f64>], voxel_size: f64) -> VoxelShape {
    if points.len() < 5 {
        return VoxelShape::Unknown;
    }
    let n = points.len() as f64;
    let mean = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let cov = points.iter().fold(Matrix3::zeros(), |a, p| {
        let d = p.coords - mean;
        a + d * d.transpose()
    }) / n;
    let eig = SymmetricEigen::new(cov);
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let (l0, l1) = (eig.eigenvalues[order[0]], eig.eigenvalues[order[1]]);
    let spread = (0.1 * voxel_size).powi(2);
    if l1 < spread {
        VoxelShape::Unknown
    } else if l0 < 0.05 * l1 {
        VoxelShape::Plane {
            centroid: Point3::from(mean),
            normal: eig.eigenvectors.column(order[0]).into_owned(),
        }
    } else {
        VoxelShape::Volume
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classifies_planes_lines_and_finds_neighbours() {
        let mut map = VoxelMap::new(1.0, 50, 0.01);
        let plane: Vec<Point3<f64>> = (0..7)
            .flat_map(|i| {
                (0..7).map(move |j| Point3::new(0.1 + 0.13 * i as f64, 0.1 + 0.13 * j as f64, 0.5))
            })
            .collect();
        let line: Vec<Point3<f64>> = (0..9)
            .map(|i| Point3::new(3.1 + 0.1 * i as f64, 0.5, 0.5))
            .collect();
        map.add(&plane);
        map.add(&line);
        let n = map
            .nearest(&Point3::new(0.5, 0.5, 0.6), 0.3)
            .expect("plane point");
        match n.shape {
            VoxelShape::Plane { normal, .. } => assert!(normal.z.abs() > 0.999),
            s => panic!("expected a plane, got {s:?}"),
        }
        let l = map
            .nearest(&Point3::new(3.5, 0.5, 0.55), 0.3)
            .expect("line point");
        assert_eq!(l.shape, VoxelShape::Unknown);
        assert!(map.nearest(&Point3::new(10.0, 0.0, 0.0), 0.5).is_none());
        map.remove_far(&Point3::origin(), 2.0);
        assert_eq!(map.len(), plane.len());
    }

    /// A limit of points per voxel far above what any voxel holds is no limit, not memory
    /// reserved for each voxel (the process had aborted, unable to allocate 100 GB).
    #[test]
    fn a_huge_point_limit_reserves_nothing() {
        let mut map = VoxelMap::new(1.0, u32::MAX as usize, 0.01);
        let points: Vec<Point3<f64>> = (0..30)
            .map(|i| Point3::new(0.5 * i as f64, 0.2, 0.3))
            .collect();
        map.add(&points);
        assert_eq!(map.len(), points.len());
    }
}
