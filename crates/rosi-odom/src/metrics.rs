//! Trajectory error metrics: APE (absolute pose error after a rigid alignment) and RPE
//! (relative pose error over a distance travelled), as the `evo` tool defines them
//! (`tests/evo.rs` sets the real evo's figures against these).

use nalgebra::{Matrix3, Rotation3, Vector3};
use rosi_kinematics::{Pose, rotation_angle};

use crate::trajectory::Trajectory;

/// Summary statistics of a set of non-negative errors.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorStats {
    /// Number of errors.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// Standard deviation (population).
    pub std: f64,
    /// Root mean square.
    pub rmse: f64,
    /// Largest.
    pub max: f64,
}

impl ErrorStats {
    /// Statistics of `errors` (all zero for an empty slice).
    pub fn from_errors(errors: &[f64]) -> Self {
        if errors.is_empty() {
            return Self::default();
        }
        let n = errors.len() as f64;
        let mean = errors.iter().sum::<f64>() / n;
        let ms = errors.iter().map(|e| e * e).sum::<f64>() / n;
        Self {
            count: errors.len(),
            mean,
            std: (ms - mean * mean).max(0.0).sqrt(),
            rmse: ms.sqrt(),
            max: errors.iter().copied().fold(0.0, f64::max),
        }
    }
}

/// Pairs each ground-truth pose with the estimate interpolated at its time.
fn associate(estimate: &Trajectory, truth: &Trajectory) -> Vec<(Pose, Pose)> {
    truth
        .poses()
        .iter()
        .filter_map(|g| estimate.at(g.time).map(|e| (e, g.pose)))
        .collect()
}

/// The rigid transform `T` minimising `sum |T e_i - g_i|^2` (Umeyama/Kabsch without scale).
pub fn align_rigid(estimate: &[Vector3<f64>], truth: &[Vector3<f64>]) -> Pose {
    let n = estimate.len().min(truth.len());
    if n == 0 {
        return Pose::identity();
    }
    let me = estimate[..n].iter().sum::<Vector3<f64>>() / n as f64;
    let mg = truth[..n].iter().sum::<Vector3<f64>>() / n as f64;
    let cov = estimate[..n]
        .iter()
        .zip(&truth[..n])
        .fold(Matrix3::zeros(), |a, (e, g)| {
            a + (g - mg) * (e - me).transpose()
        });
    let svd = cov.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Pose::new(mg - me, Rotation3::identity());
    };
    let mut s = Matrix3::identity();
    if (u * v_t).determinant() < 0.0 {
        s[(2, 2)] = -1.0;
    }
    let r = Rotation3::from_matrix_unchecked(u * s * v_t);
    Pose::new(mg - r * me, r)
}

/// APE: translational error (m) of the estimate at the ground-truth times after the rigid
/// alignment of its positions to the truth (`evo_ape -a`).
pub fn ape(estimate: &Trajectory, truth: &Trajectory) -> ErrorStats {
    let pairs = associate(estimate, truth);
    let e: Vec<Vector3<f64>> = pairs.iter().map(|(e, _)| e.translation).collect();
    let g: Vec<Vector3<f64>> = pairs.iter().map(|(_, g)| g.translation).collect();
    let t = align_rigid(&e, &g);
    let errors: Vec<f64> = e
        .iter()
        .zip(&g)
        .map(|(e, g)| (t.transform_point(e) - g).norm())
        .collect();
    ErrorStats::from_errors(&errors)
}

/// RPE over a distance travelled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RpeReport {
    /// The distance travelled of each pair, m.
    pub delta: f64,
    /// Translational error of the relative motion, m.
    pub translation: ErrorStats,
    /// Rotational error of the relative motion, rad.
    pub rotation: ErrorStats,
}

impl RpeReport {
    /// Mean translational error as a fraction of the distance travelled.
    pub fn translation_ratio(&self) -> f64 {
        self.translation.mean / self.delta
    }
}

/// RPE: for each ground-truth pose `i`, the first pose `j` after at least `delta` m of path
/// (along the ground truth) gives the error `inverse(gt_i^-1 gt_j) (est_i^-1 est_j)`.
///
/// `evo_rpe --delta D --delta_unit m --pairs_from_reference` measures the same errors but
/// only over consecutive pairs (each `j` the next `i`), and without `--pairs_from_reference`
/// it measures the path along the estimate.
pub fn rpe(estimate: &Trajectory, truth: &Trajectory, delta: f64) -> RpeReport {
    let pairs = associate(estimate, truth);
    let mut along = Vec::with_capacity(pairs.len());
    let mut s = 0.0;
    for (k, (_, g)) in pairs.iter().enumerate() {
        if k > 0 {
            s += (g.translation - pairs[k - 1].1.translation).norm();
        }
        along.push(s);
    }
    let mut trans = Vec::new();
    let mut rot = Vec::new();
    let mut j = 0;
    for i in 0..pairs.len() {
        j = j.max(i);
        while j < pairs.len() && along[j] - along[i] < delta {
            j += 1;
        }
        if j == pairs.len() {
            break;
        }
        let (ei, gi) = &pairs[i];
        let (ej, gj) = &pairs[j];
        let de = ei.inverse().compose(ej);
        let dg = gi.inverse().compose(gj);
        let err = dg.inverse().compose(&de);
        trans.push(err.translation.norm());
        rot.push(rotation_angle(&err.rotation));
    }
    RpeReport {
        delta,
        translation: ErrorStats::from_errors(&trans),
        rotation: ErrorStats::from_errors(&rot),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(scale: f64, offset: Pose) -> Trajectory {
        let mut t = Trajectory::new();
        for k in 0..=100 {
            let s = k as f64 * 0.1;
            t.push(
                s,
                offset.compose(&Pose::from_xyz_rpy(
                    [scale * s, 0.1 * s * s, 0.0],
                    [0.0, 0.0, 0.2 * s],
                )),
            );
        }
        t
    }

    #[test]
    fn ape_is_zero_for_a_rigidly_moved_copy_and_rpe_sees_scale() {
        let truth = line(1.0, Pose::identity());
        let moved = line(1.0, Pose::from_xyz_rpy([3.0, -1.0, 0.5], [0.1, 0.0, 1.0]));
        assert!(ape(&moved, &truth).max < 1e-9);
        let r = rpe(&moved, &truth, 1.0);
        assert!(r.translation.count > 50 && r.translation.max < 1e-9 && r.rotation.max < 1e-9);
        // 2 % too long in x: RPE sees about 2 % of the x part of each relative motion.
        let long = line(1.02, Pose::identity());
        let r = rpe(&long, &truth, 1.0);
        assert!(
            r.translation.mean > 0.005 && r.translation.mean < 0.03,
            "{r:?}"
        );
        assert!(ape(&long, &truth).mean > 0.01);
    }
}
