//! The 3D odometry's parameters as TOML: every field of [`Odometry3dConfig`] at the top
//! level, its registration in an `[icp]` table and its wheel-scale calibration in a
//! `[wheel_scale]` table, read and written through [`Parameters`].
//!
//! ```
//! use rosi_odom::config::Parameters;
//! use rosi_odom::odom3d::Odometry3dConfig;
//!
//! let config = Odometry3dConfig::from_toml_str(
//!     "registration_voxel = 0.4\n[wheel_scale]\nenabled = false\n",
//! )
//! .unwrap();
//! assert_eq!(config.registration_voxel, 0.4);
//! assert!(!config.wheel_scale.enabled);
//! // The text of a configuration gives it back exactly.
//! let text = config.to_toml().unwrap();
//! assert_eq!(Odometry3dConfig::from_toml_str(&text).unwrap(), config);
//! // Bad values are named.
//! let err = Odometry3dConfig::from_toml_str("max_range = -1.0").unwrap_err();
//! assert!(err.to_string().contains("max_range"));
//! ```

use crate::config::{
    OdomConfigError, Parameters, count, non_negative, positive, range_limits, ratio, require,
};
use crate::odom3d::Odometry3dConfig;

impl Parameters for Odometry3dConfig {
    /// Checks every field: sizes, distances and deviations positive (or at least 0 where 0
    /// switches something off), `min_range < max_range`, `min_sigma <= max_sigma <=
    /// voxel_size`, ratios in `[0, 1)`, the wheel scale's limits around 1.
    fn validate(&self) -> Result<(), OdomConfigError> {
        positive("voxel_size", self.voxel_size)?;
        positive("registration_voxel", self.registration_voxel)?;
        range_limits(self.min_range, self.max_range)?;
        count("max_points_per_voxel", self.max_points_per_voxel)?;
        positive("min_point_distance", self.min_point_distance)?;
        positive("initial_sigma", self.initial_sigma)?;
        positive("min_sigma", self.min_sigma)?;
        positive("max_sigma", self.max_sigma)?;
        let min_sigma = self.min_sigma;
        let not_below = |v: f64| v >= min_sigma;
        require(
            "max_sigma",
            self.max_sigma,
            not_below,
            "must be at least min_sigma",
        )?;
        // The correspondence search visits every map voxel within 3 sigma of a point: with
        // voxels at least max_sigma wide, at most 8 a side (the default 1 m voxels, 2).
        let max_sigma = self.max_sigma;
        require(
            "voxel_size",
            self.voxel_size,
            |v| v >= max_sigma,
            "must be at least max_sigma (the correspondence search visits every voxel within \
             3 max_sigma of a point)",
        )?;
        non_negative("min_motion", self.min_motion)?;
        count("min_points", self.min_points)?;
        non_negative("wheel_sigma[0]", self.wheel_sigma.0)?;
        positive("wheel_sigma[1]", self.wheel_sigma.1)?;
        positive("imu_sigma", self.imu_sigma)?;
        let s = &self.wheel_scale;
        positive("wheel_scale.window", s.window)?;
        let share = |v: f64| v > 0.0 && v <= 1.0;
        require(
            "wheel_scale.min_share",
            s.min_share,
            share,
            "must lie in (0, 1]",
        )?;
        non_negative("wheel_scale.min_translation", s.min_translation)?;
        non_negative("wheel_scale.min_distance", s.min_distance)?;
        let low = |v: f64| v > 0.0 && v <= 1.0;
        require(
            "wheel_scale.limits[0]",
            s.limits.0,
            low,
            "must lie in (0, 1]",
        )?;
        let high = |v: f64| v.is_finite() && v >= 1.0;
        require(
            "wheel_scale.limits[1]",
            s.limits.1,
            high,
            "must be at least 1",
        )?;
        let icp = &self.icp;
        count("icp.max_iterations", icp.max_iterations)?;
        positive("icp.convergence", icp.convergence)?;
        non_negative("icp.research_above", icp.research_above)?;
        let six = |v: f64| v >= 6.0;
        let reason = "must be at least 6 (one per degree of freedom)";
        require(
            "icp.min_correspondences",
            icp.min_correspondences as f64,
            six,
            reason,
        )?;
        ratio("icp.min_eigen_ratio", icp.min_eigen_ratio)?;
        positive("icp.local_plane_radius", icp.local_plane_radius)?;
        ratio("icp.min_translation_ratio", icp.min_translation_ratio)?;
        ratio("icp.min_rotation_ratio", icp.min_rotation_ratio)?;
        positive("icp.point_sigma", icp.point_sigma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid_and_written_exactly() {
        let config = Odometry3dConfig::default();
        config.validate().unwrap();
        assert_eq!(Odometry3dConfig::from_toml_str("").unwrap(), config);
        let mut awkward = config;
        awkward.registration_voxel = 1.0 / 3.0;
        awkward.icp.min_eigen_ratio = 1e-7;
        awkward.wheel_scale.limits = (0.1 + 0.2, 4.0 / 3.0);
        let text = awkward.to_toml().unwrap();
        assert_eq!(Odometry3dConfig::from_toml_str(&text).unwrap(), awkward);
    }

    #[test]
    fn a_bad_value_or_an_unknown_key_is_named() {
        for (text, field) in [
            ("voxel_size = 0.0", "voxel_size"),
            ("voxel_size = 0.1", "voxel_size"),
            ("voxel_size = 1e-6", "voxel_size"),
            ("min_range = 70.0", "max_range"),
            ("max_sigma = 0.01", "max_sigma"),
            ("imu_sigma = nan", "imu_sigma"),
            ("wheel_sigma = [0.1, 0.0]", "wheel_sigma[1]"),
            ("[icp]\nmin_correspondences = 3", "icp.min_correspondences"),
            (
                "[icp]\nmin_translation_ratio = 1.0",
                "icp.min_translation_ratio",
            ),
            (
                "[wheel_scale]\nlimits = [0.9, 0.95]",
                "wheel_scale.limits[1]",
            ),
            ("[wheel_scale]\nmin_share = 0.0", "wheel_scale.min_share"),
        ] {
            match Odometry3dConfig::from_toml_str(text) {
                Err(OdomConfigError::Invalid { field: f, .. }) => assert_eq!(f, field, "{text}"),
                other => panic!("{text}: {other:?}"),
            }
        }
        let err = Odometry3dConfig::from_toml_str("registration_voxels = 0.4").unwrap_err();
        assert!(matches!(err, OdomConfigError::Parse(_)), "{err}");
        assert!(err.to_string().contains("registration_voxels"), "{err}");
        let err = Odometry3dConfig::from_file("/nonexistent/odometry.toml").unwrap_err();
        assert!(
            err.to_string().contains("/nonexistent/odometry.toml"),
            "{err}"
        );
    }
}
