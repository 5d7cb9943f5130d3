//! Robust point-to-plane ICP of a scan against the voxel local map (KISS-ICP style, with
//! planes): Gauss-Newton on SE(3) with the Geman-McClure kernel, an adaptive correspondence
//! threshold and point-to-plane residuals only: against the voxel's plane where the map is
//! planar, against the local plane around the nearest point in a volume voxel, and none where
//! it is line-like. Point-to-point residuals are avoided on purpose: the ring arcs a spinning
//! LiDAR draws on the floor move with the sensor, so matching points to points pulls the
//! estimate toward zero motion for a slow ground robot; a plane residual has no component
//! along the surface.

use nalgebra::{Matrix6, Point3, Rotation3, Vector3, Vector6};
use rosi_kinematics::{Pose, rotation_angle};

use crate::local_map::{VoxelMap, VoxelShape};

/// Parameters of [`register`].
#[derive(Debug, Clone, PartialEq)]
pub struct Icp3dConfig {
    /// Most Gauss-Newton iterations.
    pub max_iterations: usize,
    /// Stop when the update is below this (m and rad).
    pub convergence: f64,
    /// Fewest correspondences for an estimate.
    pub min_correspondences: usize,
    /// Smallest accepted ratio of the smallest to the largest eigenvalue of the normal matrix.
    pub min_eigen_ratio: f64,
    /// Radius of the local plane fitted in a volume voxel, m.
    pub local_plane_radius: f64,
    /// Smallest accepted ratio of the smallest to the largest eigenvalue of the translational
    /// block of the normal matrix. A bare floor gives 3e-6 to 1e-5 (range noise tilts the
    /// voxel normals a little, so along the floor is never exactly free) and slid by metres
    /// under the 6 x 6 test alone; the simulated inspection hall gives 0.13 or more.
    pub min_translation_ratio: f64,
}

impl Default for Icp3dConfig {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            convergence: 1e-4,
            min_correspondences: 50,
            min_eigen_ratio: 1e-7,
            local_plane_radius: 0.3,
            min_translation_ratio: 1e-3,
        }
    }
}

/// Why a registration gave no estimate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RegistrationError {
    /// Too few scan points matched the map.
    #[error("only {found} correspondences, {needed} needed")]
    TooFewCorrespondences {
        /// Correspondences found.
        found: usize,
        /// Correspondences needed.
        needed: usize,
    },
    /// The geometry does not constrain every direction of motion.
    #[error("degenerate geometry (eigenvalue ratio {ratio:.2e})")]
    Degenerate {
        /// Smallest over largest eigenvalue of the normal matrix, or of its translational
        /// block.
        ratio: f64,
    },
}

/// The result of [`register`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Registration {
    /// Pose of the scan frame in the map frame.
    pub pose: Pose,
    /// Iterations run.
    pub iterations: usize,
    /// Correspondences in the last iteration.
    pub correspondences: usize,
}

/// Registers `points` (scan frame, m) to `map` from `initial`, with correspondences up to
/// `max_distance` (m) and the Geman-McClure kernel of scale `kernel` (m).
pub fn register(
    map: &VoxelMap,
    points: &[Point3<f64>],
    initial: Pose,
    max_distance: f64,
    kernel: f64,
    config: &Icp3dConfig,
) -> Result<Registration, RegistrationError> {
    let mut pose = initial;
    let k2 = kernel * kernel;
    let mut result = Registration {
        pose,
        iterations: 0,
        correspondences: 0,
    };
    for iteration in 1..=config.max_iterations {
        let mut h = Matrix6::<f64>::zeros();
        let mut g = Vector6::<f64>::zeros();
        let mut count = 0;
        for p in points {
            let q = Point3::from(pose.transform_point(&p.coords));
            let Some(n) = map.nearest(&q, max_distance) else {
                continue;
            };
            let plane = match n.shape {
                VoxelShape::Unknown => None,
                VoxelShape::Plane { centroid, normal } => Some((centroid, normal)),
                VoxelShape::Volume => n.local_plane(config.local_plane_radius),
            };
            let Some((centroid, normal)) = plane else {
                continue;
            };
            let r = normal.dot(&(q - centroid));
            let w = k2 / (kernel + r * r).powi(2);
            let j = Vector6::new(
                normal.x,
                normal.y,
                normal.z,
                q.y * normal.z - q.z * normal.y,
                q.z * normal.x - q.x * normal.z,
                q.x * normal.y - q.y * normal.x,
            );
            h += w * j * j.transpose();
            g += w * r * j;
            count += 1;
        }
        if count < config.min_correspondences {
            return Err(RegistrationError::TooFewCorrespondences {
                found: count,
                needed: config.min_correspondences,
            });
        }
        let eig = h.symmetric_eigenvalues();
        let ratio = eig.min() / eig.max();
        if ratio.is_nan() || ratio <= config.min_eigen_ratio {
            return Err(RegistrationError::Degenerate { ratio });
        }
        let translation = h
            .fixed_view::<3, 3>(0, 0)
            .into_owned()
            .symmetric_eigenvalues();
        let ratio = translation.min() / translation.max();
        if ratio.is_nan() || ratio <= config.min_translation_ratio {
            return Err(RegistrationError::Degenerate { ratio });
        }
        let Some(delta) = h.cholesky().map(|c| c.solve(&-g)) else {
            return Err(RegistrationError::Degenerate { ratio });
        };
        let step = Pose::new(
            Vector3::new(delta[0], delta[1], delta[2]),
            Rotation3::new(Vector3::new(delta[3], delta[4], delta[5])),
        );
        pose = step.compose(&pose);
        result = Registration {
            pose,
            iterations: iteration,
            correspondences: count,
        };
        if delta.norm() < config.convergence {
            break;
        }
    }
    Ok(result)
}

/// KISS-ICP's adaptive threshold: the spread of the motion prior's error, from which the
/// correspondence distance (3 sigma) and the kernel scale (sigma / 3) follow.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveThreshold {
    initial: f64,
    min_sigma: f64,
    min_motion: f64,
    max_range: f64,
    sum_sq: f64,
    samples: usize,
}

impl AdaptiveThreshold {
    /// `initial`: sigma before any sample (m); `min_sigma`: floor of sigma (m); `min_motion`:
    /// prior errors below this are not sampled (m); `max_range`: lever arm of rotation errors (m).
    pub fn new(initial: f64, min_sigma: f64, min_motion: f64, max_range: f64) -> Self {
        Self {
            initial,
            min_sigma,
            min_motion,
            max_range,
            sum_sq: 0.0,
            samples: 0,
        }
    }

    /// Records the error `model_error = predicted^-1 * estimated` of the motion prior.
    pub fn update(&mut self, model_error: &Pose) {
        let theta = rotation_angle(&model_error.rotation);
        let err = model_error.translation.norm() + 2.0 * self.max_range * (0.5 * theta).sin();
        if err > self.min_motion {
            self.sum_sq += err * err;
            self.samples += 1;
        }
    }

    /// The current sigma, m.
    pub fn sigma(&self) -> f64 {
        if self.samples == 0 {
            self.initial
        } else {
            (self.sum_sq / self.samples as f64)
                .sqrt()
                .max(self.min_sigma)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registers_a_box_room() {
        // Walls and floor of a 6 x 4 x 3 m room sampled every 5 cm.
        let mut pts = Vec::new();
        let step = 0.05;
        for i in 0..=120 {
            for j in 0..=60 {
                let (a, b) = (-3.0 + i as f64 * step, j as f64 * step);
                pts.push(Point3::new(a, -2.0, b));
                pts.push(Point3::new(a, 2.0, b));
                if j <= 80 {
                    pts.push(Point3::new(a, -2.0 + b * 4.0 / 3.0, 0.0));
                }
            }
        }
        for i in 0..=80 {
            for j in 0..=60 {
                let (a, b) = (-2.0 + i as f64 * step, j as f64 * step);
                pts.push(Point3::new(-3.0, a, b));
                pts.push(Point3::new(3.0, a, b));
            }
        }
        let mut map = VoxelMap::new(0.5, 200, 0.04);
        map.add(&pts);
        let truth = Pose::from_xyz_rpy([0.08, -0.05, 0.02], [0.01, -0.02, 0.04]);
        let inv = truth.inverse();
        let scan: Vec<Point3<f64>> = pts
            .iter()
            .step_by(5)
            .map(|p| Point3::from(inv.transform_point(&p.coords)))
            .collect();
        let r = register(
            &map,
            &scan,
            Pose::identity(),
            0.5,
            0.1,
            &Icp3dConfig::default(),
        )
        .expect("registration");
        assert!(
            (r.pose.translation - truth.translation).norm() < 5e-3,
            "{r:?}"
        );
        assert!(r.pose.rotation.angle_to(&truth.rotation) < 2e-3, "{r:?}");
        let err = register(
            &map,
            &scan[..10],
            Pose::identity(),
            0.5,
            0.1,
            &Icp3dConfig::default(),
        );
        assert!(matches!(
            err,
            Err(RegistrationError::TooFewCorrespondences { .. })
        ));
    }
}
