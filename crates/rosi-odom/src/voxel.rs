//! Voxel grids: integer voxel keys and voxel downsampling of 3D points (m).

use nalgebra::Point3;
use rustc_hash::FxHashSet;

/// Integer coordinates of a cubic voxel.
pub type VoxelKey = [i32; 3];

/// The key of the voxel of edge `size` (m) that holds `p`.
pub fn voxel_key(p: &Point3<f64>, size: f64) -> VoxelKey {
    [
        (p.x / size).floor() as i32,
        (p.y / size).floor() as i32,
        (p.z / size).floor() as i32,
    ]
}

/// Keeps the first point of every voxel of edge `size` (m), in input order.
pub fn voxel_downsample(points: &[Point3<f64>], size: f64) -> Vec<Point3<f64>> {
    let mut seen = FxHashSet::default();
    seen.reserve(points.len());
    points
        .iter()
        .filter(|p| seen.insert(voxel_key(p, size)))
        .copied()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_one_point_per_voxel() {
        let pts = [
            Point3::new(0.1, 0.1, 0.1),
            Point3::new(0.2, 0.3, 0.4),
            Point3::new(-0.1, 0.1, 0.1),
            Point3::new(1.1, 0.1, 0.1),
        ];
        let d = voxel_downsample(&pts, 0.5);
        assert_eq!(d, vec![pts[0], pts[2], pts[3]]);
        assert_eq!(voxel_key(&pts[2], 0.5), [-1, 0, 0]);
    }
}
