//! Writer of trajectories in the TUM format read by `evo`: one line per pose,
//! `timestamp tx ty tz qx qy qz qw` (s, m, unit quaternion).

use std::io::Write;

use nalgebra::UnitQuaternion;

use crate::trajectory::Trajectory;

/// Writes `trajectory` in TUM format.
pub fn write_tum(mut out: impl Write, trajectory: &Trajectory) -> std::io::Result<()> {
    for p in trajectory.poses() {
        let t = p.pose.translation;
        let q = UnitQuaternion::from_rotation_matrix(&p.pose.rotation);
        writeln!(
            out,
            "{:.6} {:.6} {:.6} {:.6} {:.9} {:.9} {:.9} {:.9}",
            p.time, t.x, t.y, t.z, q.i, q.j, q.k, q.w
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rosi_kinematics::Pose;

    #[test]
    fn writes_one_line_per_pose_with_a_unit_quaternion() {
        let mut t = Trajectory::new();
        t.push(
            0.5,
            Pose::from_xyz_rpy([1.0, 2.0, 3.0], [0.0, 0.0, std::f64::consts::FRAC_PI_2]),
        );
        t.push(1.5, Pose::identity());
        let mut buf = Vec::new();
        write_tum(&mut buf, &t).expect("write");
        let text = String::from_utf8(buf).expect("utf8");
        let lines: Vec<Vec<f64>> = text
            .lines()
            .map(|l| l.split(' ').map(|v| v.parse().expect("number")).collect())
            .collect();
        assert_eq!(lines.len(), 2);
        let l = &lines[0];
        assert_eq!(&l[..4], &[0.5, 1.0, 2.0, 3.0]);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((l[6] - h).abs() < 1e-8 && (l[7] - h).abs() < 1e-8, "{l:?}");
        assert_eq!(&lines[1][4..], &[0.0, 0.0, 0.0, 1.0]);
    }
}
