//! Time-stamped trajectories and pose interpolation.

use nalgebra::UnitQuaternion;
use rosi_kinematics::Pose;

/// A pose at a time: the pose of the robot (or sensor) frame in the trajectory's fixed frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StampedPose {
    /// Time, s.
    pub time: f64,
    /// Pose, m and rotation.
    pub pose: Pose,
}

/// A trajectory: poses in increasing time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    poses: Vec<StampedPose>,
}

impl Trajectory {
    /// An empty trajectory.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a pose; a pose not later than the last one is ignored (returns `false`).
    pub fn push(&mut self, time: f64, pose: Pose) -> bool {
        if !time.is_finite() || self.poses.last().is_some_and(|p| p.time >= time) {
            return false;
        }
        self.poses.push(StampedPose { time, pose });
        true
    }

    /// The poses, in time order.
    pub fn poses(&self) -> &[StampedPose] {
        &self.poses
    }

    /// Number of poses.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// `true` without poses.
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// Length of the path through the positions, m; 0 (not the `-0` of an empty `f64` sum)
    /// with fewer than two poses.
    pub fn path_length(&self) -> f64 {
        self.poses
            .windows(2)
            .map(|w| (w[1].pose.translation - w[0].pose.translation).norm())
            .fold(0.0, |length, step| length + step)
    }

    /// The pose at `time`, linearly interpolated (slerp for the rotation) between the two
    /// neighbouring poses; `None` outside the trajectory's time span.
    pub fn at(&self, time: f64) -> Option<Pose> {
        let first = self.poses.first()?;
        let last = self.poses.last()?;
        if time < first.time || time > last.time {
            return None;
        }
        let k = self.poses.partition_point(|p| p.time < time);
        let b = &self.poses[k];
        if b.time == time || k == 0 {
            return Some(b.pose);
        }
        let a = &self.poses[k - 1];
        let s = (time - a.time) / (b.time - a.time);
        let qa = UnitQuaternion::from_rotation_matrix(&a.pose.rotation);
        let qb = UnitQuaternion::from_rotation_matrix(&b.pose.rotation);
        let q = qa.try_slerp(&qb, s, 1e-12).unwrap_or(qa);
        Some(Pose::new(
            a.pose.translation.lerp(&b.pose.translation, s),
            q.to_rotation_matrix(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_between_poses() {
        let mut t = Trajectory::new();
        assert!(t.push(1.0, Pose::from_xyz_rpy([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])));
        assert!(t.push(2.0, Pose::from_xyz_rpy([2.0, 0.0, 0.0], [0.0, 0.0, 1.0])));
        assert!(!t.push(2.0, Pose::identity()));
        let p = t.at(1.5).expect("inside");
        assert!((p.translation.x - 1.0).abs() < 1e-12);
        assert!((p.rpy().z - 0.5).abs() < 1e-12);
        assert!(t.at(0.5).is_none() && t.at(2.5).is_none());
        assert!((t.path_length() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn a_path_without_steps_has_length_positive_zero() {
        let mut t = Trajectory::new();
        assert!(t.path_length().is_sign_positive());
        assert!(t.push(1.0, Pose::identity()));
        assert_eq!(t.path_length().to_bits(), 0.0f64.to_bits());
    }
}
