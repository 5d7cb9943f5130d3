//! Robust point-to-plane ICP of a scan against the voxel local map (KISS-ICP style, with
//! planes): Gauss-Newton on SE(3) with the Geman-McClure kernel, an adaptive correspondence
//! threshold and point-to-plane residuals only: against the voxel's plane where the map is
//! planar, against the local plane around the nearest point in a volume voxel, and none where
//! it is line-like. Point-to-point residuals are avoided on purpose: the ring arcs a spinning
//! LiDAR draws on the floor move with the sensor, so matching points to points pulls the
//! estimate toward zero motion for a slow ground robot; a plane residual has no component
//! along the surface.
//!
//! Degeneracy: the normal matrix's translational and rotational blocks are examined apart. A
//! direction whose eigenvalue is a tiny fraction of its block's largest is left free by the
//! geometry (along a corridor, along a rail, in yaw over a bare floor). Without a measurement
//! of that block the scan gives no estimate. Where another sensor measured it (see
//! [`MeasuredPrior`]), the measurement enters as a Gaussian prior on the pose, weighed against
//! the points by their standard deviations: the points decide the directions they constrain
//! well, a weakly constrained direction gets a blend, and in the free ones the points' own
//! (artefact) information is projected out so that only the measurement speaks. A long hall
//! or a bare floor with one rail then gives an estimate instead of a slide.

use nalgebra::{Matrix6, Point3, Rotation3, Vector3, Vector6};
use rosi_kinematics::{Pose, rotation_angle, rotation_vector};

use crate::local_map::{VoxelMap, VoxelShape};

/// Parameters of [`register`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Icp3dConfig {
    /// Most Gauss-Newton iterations.
    pub max_iterations: usize,
    /// Stop when the update is below this (m and rad).
    pub convergence: f64,
    /// The planes of the points are searched again only after an update at least this large
    /// (m and rad); below it the Gauss-Newton steps reuse them (the nearest-point search is
    /// most of the cost of an iteration).
    pub research_above: f64,
    /// Fewest correspondences for an estimate.
    pub min_correspondences: usize,
    /// Smallest accepted ratio of the smallest to the largest eigenvalue of the normal matrix.
    pub min_eigen_ratio: f64,
    /// Radius of the local plane fitted in a volume voxel, m.
    pub local_plane_radius: f64,
    /// Eigenvalues of the translational block of the normal matrix at most this ratio of its
    /// largest mark free directions. A bare floor gives 1e-5 at first and up to 5e-3 after a
    /// few seconds of mapping (range noise and the ring arcs tilt the map's floor normals a
    /// little, so along the floor is never exactly free, and the tilt pulls toward zero
    /// motion); it slid by metres under the 6 x 6 test alone. The simulated inspection hall
    /// gives 0.13 or more.
    pub min_translation_ratio: f64,
    /// The same for the rotational block (about the sensor): a bare floor leaves yaw free
    /// (1e-5 to 3e-4); the synthetic hall gives 8.6e-3 or more, the simulated inspection hall
    /// 2.8e-2.
    pub min_rotation_ratio: f64,
    /// Standard deviation of a point's distance from its map plane, m (the VLP-16's range
    /// noise of about 2 cm and the plane's own thickness): weighs the points against a
    /// measured prior.
    pub point_sigma: f64,
}

impl Default for Icp3dConfig {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            convergence: 1e-4,
            research_above: 1e-2,
            min_correspondences: 50,
            min_eigen_ratio: 1e-7,
            local_plane_radius: 0.3,
            min_translation_ratio: 1e-2,
            min_rotation_ratio: 1e-3,
            point_sigma: 0.03,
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
    /// The geometry does not constrain a direction of motion that no other sensor measured.
    #[error("degenerate geometry (eigenvalue ratio {ratio:.2e})")]
    Degenerate {
        /// Smallest over largest eigenvalue of the normal matrix or of its translational or
        /// rotational block.
        ratio: f64,
    },
}

/// The parts of the initial pose of [`register`] that other sensors measured, with their
/// standard deviations: a Gaussian prior centred on the initial pose. `None` marks a part that
/// is only the constant-velocity guess, which carries no weight.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MeasuredPrior {
    /// Standard deviation of each coordinate of the translation, m (the wheel odometry).
    pub translation_sigma: Option<f64>,
    /// Standard deviation of each component of the rotation vector, rad (the IMU).
    pub rotation_sigma: Option<f64>,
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
    /// Directions the geometry left free (in the last iteration), carried by the prior.
    pub prior_directions: usize,
    /// Covariance of the pose from the points and the prior (the inverse of the last
    /// iteration's system): translation (m) then rotation vector (rad), in the update's
    /// coordinates (map axes, about the sensor). Where the points constrain a direction well
    /// it is far below the prior's; in a free direction it is the prior's.
    pub covariance: Matrix6<f64>,
}

/// Registers `points` (scan frame, m) to `map` from `initial`, with correspondences up to
/// `max_distance` (m) and the Geman-McClure kernel of scale `kernel` (m). `prior` says which
/// parts of `initial` other sensors measured, and how well.
///
/// The update is a small rigid motion about the sensor's current position in the map frame
/// (translation, then rotation vector), so the rotational block of the normal matrix measures
/// the scan's own lever arms, not its distance from the map origin.
pub fn register(
    map: &VoxelMap,
    points: &[Point3<f64>],
    initial: Pose,
    max_distance: f64,
    kernel: f64,
    config: &Icp3dConfig,
    prior: MeasuredPrior,
) -> Result<Registration, RegistrationError> {
    let mut pose = initial;
    let k2 = kernel * kernel;
    let point_information = config.point_sigma.powi(-2);
    let mut result = Registration {
        pose,
        iterations: 0,
        correspondences: 0,
        prior_directions: 0,
        covariance: Matrix6::zeros(),
    };
    let mut previous = Vector6::zeros();
    // Each point's plane (point index, centroid, unit normal), searched again after a step
    // that could have changed the nearest map points.
    let mut planes: Vec<(usize, Point3<f64>, Vector3<f64>)> = Vec::with_capacity(points.len());
    let mut search = true;
    for iteration in 1..=config.max_iterations {
        if search {
            planes.clear();
            planes.extend(points.iter().enumerate().filter_map(|(i, p)| {
                let q = Point3::from(pose.transform_point(&p.coords));
                let n = map.nearest(&q, max_distance)?;
                let (centroid, normal) = match n.shape {
                    VoxelShape::Unknown => None,
                    VoxelShape::Plane { centroid, normal } => Some((centroid, normal)),
                    VoxelShape::Volume => n.local_plane(config.local_plane_radius),
                }?;
                Some((i, centroid, normal))
            }));
        }
        let centre = pose.translation;
        let mut h = Matrix6::<f64>::zeros();
        let mut g = Vector6::<f64>::zeros();
        for (i, centroid, normal) in &planes {
            let q = Point3::from(pose.transform_point(&points[*i].coords));
            let r = normal.dot(&(q - centroid));
            let w = k2 / (kernel + r * r).powi(2);
            let lever = q.coords - centre;
            let mut j = Vector6::zeros();
            j.fixed_rows_mut::<3>(0).copy_from(normal);
            j.fixed_rows_mut::<3>(3).copy_from(&lever.cross(normal));
            h += w * j * j.transpose();
            g += w * r * j;
        }
        let count = planes.len();
        if count < config.min_correspondences {
            return Err(RegistrationError::TooFewCorrespondences {
                found: count,
                needed: config.min_correspondences,
            });
        }
        // What the points say along a free direction is an artefact (ring arcs on a floor
        // move with the sensor), so only the prior speaks there.
        let (free, projection) = free_directions(&h, config, prior)?;
        result.prior_directions = free;
        let h = projection * h * projection;
        let g = projection * g;
        // The prior's residual: this pose against the initial one, in the update's coordinates.
        let mut information = Matrix6::zeros();
        let mut residual = Vector6::zeros();
        if let Some(sigma) = prior.translation_sigma {
            information
                .fixed_view_mut::<3, 3>(0, 0)
                .fill_diagonal(sigma.powi(-2));
            residual
                .fixed_rows_mut::<3>(0)
                .copy_from(&(pose.translation - initial.translation));
        }
        if let Some(sigma) = prior.rotation_sigma {
            information
                .fixed_view_mut::<3, 3>(3, 3)
                .fill_diagonal(sigma.powi(-2));
            residual.fixed_rows_mut::<3>(3).copy_from(&rotation_vector(
                &(pose.rotation * initial.rotation.inverse()),
            ));
        }
        let system = point_information * h + information;
        let rhs = -(point_information * g + information * residual);
        let Some(cholesky) = system.cholesky() else {
            return Err(RegistrationError::Degenerate { ratio: 0.0 });
        };
        let mut delta = cholesky.solve(&rhs);
        // A correspondence flipping between two map points makes the steps alternate: stop
        // half way between the two poses of the cycle.
        let cycling = (delta + previous).norm() < config.convergence;
        if cycling {
            delta *= 0.5;
        }
        previous = delta;
        // A step this small moves no point by more than a few millimetres: the planes stay.
        search = delta.norm() >= config.research_above;
        let rotation = Rotation3::new(Vector3::new(delta[3], delta[4], delta[5]));
        pose = Pose::new(
            centre + Vector3::new(delta[0], delta[1], delta[2]),
            rotation * pose.rotation,
        );
        result.pose = pose;
        result.iterations = iteration;
        result.correspondences = count;
        if cycling || delta.norm() < config.convergence || iteration == config.max_iterations {
            result.covariance = cholesky.inverse();
            break;
        }
    }
    Ok(result)
}

/// The directions the normal matrix `h` leaves free: eigenvectors of its translational or
/// rotational block whose eigenvalue is at most the block's ratio times its largest. Returns
/// their number and the projection onto the other directions. Free directions in a block
/// `prior` does not measure, or a nearly singular `h` without any prior, give
/// [`RegistrationError::Degenerate`].
fn free_directions(
    h: &Matrix6<f64>,
    config: &Icp3dConfig,
    prior: MeasuredPrior,
) -> Result<(usize, Matrix6<f64>), RegistrationError> {
    if prior.translation_sigma.is_none() && prior.rotation_sigma.is_none() {
        let eig = h.symmetric_eigenvalues();
        let ratio = eig.min() / eig.max();
        if ratio.is_nan() || ratio <= config.min_eigen_ratio {
            return Err(RegistrationError::Degenerate { ratio });
        }
    }
    let blocks = [
        (0, config.min_translation_ratio, prior.translation_sigma),
        (3, config.min_rotation_ratio, prior.rotation_sigma),
    ];
    let mut free = 0;
    let mut projection = Matrix6::identity();
    for (offset, min_ratio, measured) in blocks {
        let eigen = h
            .fixed_view::<3, 3>(offset, offset)
            .into_owned()
            .symmetric_eigen();
        let largest = eigen.eigenvalues.max();
        for (value, vector) in eigen
            .eigenvalues
            .iter()
            .zip(eigen.eigenvectors.column_iter())
        {
            let ratio = value / largest;
            if ratio > min_ratio {
                continue;
            }
            if measured.is_none() || ratio.is_nan() {
                return Err(RegistrationError::Degenerate { ratio });
            }
            let mut v = Vector6::zeros();
            v.fixed_rows_mut::<3>(offset).copy_from(&vector);
            projection -= v * v.transpose();
            free += 1;
        }
    }
    Ok((free, projection))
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

    /// The map of the world points `pts` (0.5 m voxels) and every fifth of them as a scan taken
    /// from the sensor pose `truth`.
    fn map_and_scan(pts: &[Point3<f64>], truth: &Pose) -> (VoxelMap, Vec<Point3<f64>>) {
        let mut map = VoxelMap::new(0.5, 200, 0.04);
        map.add(pts);
        let inv = truth.inverse();
        let scan = pts
            .iter()
            .step_by(5)
            .map(|p| Point3::from(inv.transform_point(&p.coords)))
            .collect();
        (map, scan)
    }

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
        let truth = Pose::from_xyz_rpy([0.08, -0.05, 0.02], [0.01, -0.02, 0.04]);
        let (map, scan) = map_and_scan(&pts, &truth);
        let r = register(
            &map,
            &scan,
            Pose::identity(),
            0.5,
            0.1,
            &Icp3dConfig::default(),
            MeasuredPrior::default(),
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
            MeasuredPrior::default(),
        );
        assert!(matches!(
            err,
            Err(RegistrationError::TooFewCorrespondences { .. })
        ));
    }

    /// A corridor (floor and two side walls, open ends) constrains everything but the motion
    /// along it: without a measured prior no estimate; with one, the along-corridor coordinate
    /// stays at the prior's (here 10 cm off the truth, which the scan cannot see) while the
    /// walls and the floor correct the rest. The walls stand inside voxels of their own (no
    /// floor-wall corner voxel, whose local planes tilt a little and would constrain the
    /// corridor's axis slightly).
    #[test]
    fn a_corridor_keeps_the_prior_along_it() {
        let step = 0.05;
        let mut pts = Vec::new();
        for i in 0..=120 {
            let x = -3.0 + i as f64 * step;
            for j in 0..=60 {
                let z = j as f64 * step;
                pts.push(Point3::new(x, -2.25, z));
                pts.push(Point3::new(x, 2.25, z));
            }
            for j in 0..=78 {
                pts.push(Point3::new(x, -1.95 + j as f64 * step, 0.0));
            }
        }
        let truth = Pose::from_xyz_rpy([0.05, -0.05, 0.02], [0.01, -0.01, 0.03]);
        let (map, scan) = map_and_scan(&pts, &truth);
        let initial = Pose::new(
            truth.translation + Vector3::new(0.1, 0.04, -0.01),
            truth.rotation,
        );
        let config = Icp3dConfig::default();
        let alone = register(
            &map,
            &scan,
            initial,
            0.5,
            0.1,
            &config,
            MeasuredPrior::default(),
        );
        assert!(
            matches!(alone, Err(RegistrationError::Degenerate { .. })),
            "{alone:?}"
        );
        let measured = MeasuredPrior {
            translation_sigma: Some(0.01),
            rotation_sigma: Some(0.002),
        };
        let r = register(&map, &scan, initial, 0.5, 0.1, &config, measured).expect("estimate");
        assert_eq!(r.prior_directions, 1, "{r:?}");
        let t = r.pose.translation;
        assert!((t.x - initial.translation.x).abs() < 1e-3, "{r:?}");
        assert!((t.y - truth.translation.y).abs() < 3e-3, "{r:?}");
        assert!((t.z - truth.translation.z).abs() < 3e-3, "{r:?}");
        assert!(r.pose.rotation.angle_to(&truth.rotation) < 2e-3, "{r:?}");
        // Along the corridor the estimate is the prior's, its variance too; across it and
        // vertically the walls and the floor know far better.
        let variance = r.covariance.diagonal();
        assert!(
            (variance[0] / 0.01f64.powi(2) - 1.0).abs() < 1e-6,
            "{variance}"
        );
        assert!(variance[1] < 1e-2 * 0.01f64.powi(2), "{variance}");
        assert!(variance[2] < 1e-2 * 0.01f64.powi(2), "{variance}");
    }
}
