//! Voxel grids: integer voxel keys and voxel downsampling of 3D points (m).

use nalgebra::Point3;
use rustc_hash::FxHashSet;

/// Integer coordinates of a cubic voxel.
pub type VoxelKey = [i32; 3];

/// The key of the voxel of edge `size` (m) that holds `p`.
pub fn voxel_key(p: &Point3<f64>, size: f64) -> VoxelKey {
    let inverse = size.recip();
    [
        floor(p.x * inverse),
        floor(p.y * inverse),
        floor(p.z * inverse),
    ]
}

/// `v.floor() as i32` without the call into libm that `f64::floor` becomes on targets without
/// SSE4.1 (this runs for every point of a revolution); out-of-range values saturate.
fn floor(v: f64) -> i32 {
    let t = v as i32;
    t - i32::from(f64::from(t) > v)
}

/// Keeps the first point of every voxel of edge `size` (m), in input order.
pub fn voxel_downsample(points: &[Point3<f64>], size: f64) -> Vec<Point3<f64>> {
    voxel_firsts(points, size).map(|i| points[i]).collect()
}

/// The indices of the first point of every voxel of edge `size` (m), in input order.
pub fn voxel_firsts(points: &[Point3<f64>], size: f64) -> impl Iterator<Item = usize> + '_ {
    let mut seen = FxHashSet::default();
    seen.reserve(points.len());
    // One 64-bit word per key hashes faster than three; 21 bits per axis cover +-1 million
    // voxels, and keys farther out only share words, which keeps fewer points.
    let packed = |[x, y, z]: VoxelKey| {
        let axis = |v: i32| u64::from(v as u32) & 0x1f_ffff;
        axis(x) | axis(y) << 21 | axis(z) << 42
    };
    (0..points.len()).filter(move |&i| seen.insert(packed(voxel_key(&points[i], size))))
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
        for v in [-2.0, -1.5, -1e-9, 0.0, 0.7, 3.0] {
            assert_eq!(floor(v), v.floor() as i32, "{v}");
        }
    }
}
