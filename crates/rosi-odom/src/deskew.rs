//! Motion compensation ("deskewing") of a LiDAR revolution under constant velocity.

use nalgebra::{Point3, Rotation3};
use rosi_kinematics::{Pose, Twist};

/// The motion of a frame moving with the constant body `twist` (its own frame) for `dt` s:
/// rotation `exp(omega dt)`, translation `v dt` (first order in the rotation, exact for pure
/// translation).
pub fn motion(twist: &Twist, dt: f64) -> Pose {
    Pose::new(twist.linear * dt, Rotation3::new(twist.angular * dt))
}

/// Expresses points measured at times `times[i]` (s, relative to the scan stamp) in the
/// sensor frame at the stamp, for a sensor moving with the body `twist` (sensor frame).
/// `points` and `times` have the same length.
/// Returns that share a firing time (a VLP-16 fires its lasers in groups) share one motion.
pub fn deskew(points: &[Point3<f64>], times: &[f64], twist: &Twist) -> Vec<Point3<f64>> {
    let mut last: Option<(f64, Pose)> = None;
    points
        .iter()
        .zip(times)
        .map(|(p, &t)| {
            let m = match last {
                Some((time, m)) if time == t => m,
                _ => last.insert((t, motion(twist, t))).1,
            };
            Point3::from(m.transform_point(&p.coords))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn undoes_a_constant_translation() {
        // A fixed world point seen by a sensor moving at 1 m/s along x.
        let twist = Twist::new(Vector3::new(1.0, 0.0, 0.0), Vector3::zeros());
        let world = Point3::new(5.0, 1.0, 0.0);
        let times = [0.0, 0.05, 0.1];
        let seen: Vec<Point3<f64>> = times
            .iter()
            .map(|t| world - Vector3::new(*t, 0.0, 0.0))
            .collect();
        for p in deskew(&seen, &times, &twist) {
            assert!((p - world).norm() < 1e-12);
        }
    }
}
