//! The 2D odometry's parameters as TOML, read and written through [`Parameters`]: every
//! field of [`Odometry2dConfig`] at the top level (`prior = "wheel-odometry"` or
//! `"constant-velocity"`, `laser_offset = [x, y]` in m), its ICP in an `[icp]` table and the
//! correlative search's grid in a `[likelihood]` table, where a key left out keeps its
//! default. The tables `[laser_only_window]`, `[constant_velocity_sigma]` and
//! `[wheel_odometry_sigma]` are given whole or not at all: their defaults differ by field.
//!
//! ```
//! use rosi_odom::config::Parameters;
//! use rosi_odom::odom2d::{MotionPrior2, Odometry2dConfig};
//!
//! let config = Odometry2dConfig::from_toml_str(
//!     "prior = \"constant-velocity\"\nkeyframes = 4\n[icp]\nkernel_scale = 0.03\n",
//! )
//! .unwrap();
//! assert_eq!(config.prior, MotionPrior2::ConstantVelocity);
//! assert_eq!((config.keyframes, config.icp.kernel_scale), (4, 0.03));
//! let text = config.to_toml().unwrap();
//! assert_eq!(Odometry2dConfig::from_toml_str(&text).unwrap(), config);
//! let err = Odometry2dConfig::from_toml_str("[likelihood]\ncell = 0.0").unwrap_err();
//! assert!(err.to_string().contains("likelihood.cell"));
//! ```

use std::f64::consts::PI;

use crate::config::{
    OdomConfigError, Parameters, count, non_negative, positive, range_limits, require,
};
use crate::correlative::{MAX_HEADINGS, MAX_SIDE, SearchWindow};
use crate::icp2d::PriorSigma2;
use crate::odom2d::Odometry2dConfig;

/// Checks that the heading step of `window`, a field named `field`, is positive and makes at
/// most [`MAX_HEADINGS`] headings, `reason` saying where.
fn heading_step(
    field: &'static str,
    window: &SearchWindow,
    reason: &'static str,
) -> Result<(), OdomConfigError> {
    positive(field, window.heading_step)?;
    let few = |_| window.headings() <= MAX_HEADINGS as f64;
    require(field, window.heading_step, few, reason)
}

/// Checks that the three deviations of a prior, whose fields are named `name`, are positive.
fn sigma(name: [&'static str; 3], s: &PriorSigma2) -> Result<(), OdomConfigError> {
    positive(name[0], s.along)?;
    positive(name[1], s.across)?;
    positive(name[2], s.heading)
}

impl Parameters for Odometry2dConfig {
    /// Checks every field: distances, deviations, rates and steps positive (at least 0 where 0
    /// means "every scan" or "no window"; `laser_only_gap` may also be infinite: never), the
    /// correspondence distances and the ranges ordered, at least 3 correspondences (one per
    /// degree of freedom) and 3 neighbours of a normal, at most a half turn of heading window,
    /// heading steps that make at most [`MAX_HEADINGS`] headings a search (the gap search's
    /// reaching a half turn either way), a likelihood cell no wider than the likelihood's
    /// `max_distance` and of which [`MAX_SIDE`] span `2 max_range` and the window's
    /// translations, a finite laser offset.
    fn validate(&self) -> Result<(), OdomConfigError> {
        let icp = &self.icp;
        positive(
            "icp.max_correspondence_distance",
            icp.max_correspondence_distance,
        )?;
        positive(
            "icp.min_correspondence_distance",
            icp.min_correspondence_distance,
        )?;
        let max = icp.max_correspondence_distance;
        require(
            "icp.min_correspondence_distance",
            icp.min_correspondence_distance,
            |v| v <= max,
            "must not exceed icp.max_correspondence_distance",
        )?;
        positive("icp.kernel_scale", icp.kernel_scale)?;
        count("icp.max_iterations", icp.max_iterations)?;
        positive("icp.convergence", icp.convergence)?;
        let three = |v: f64| v >= 3.0;
        require(
            "icp.min_correspondences",
            icp.min_correspondences as f64,
            three,
            "must be at least 3 (one per degree of freedom)",
        )?;
        sigma(
            [
                "constant_velocity_sigma.along",
                "constant_velocity_sigma.across",
                "constant_velocity_sigma.heading",
            ],
            &self.constant_velocity_sigma,
        )?;
        non_negative("velocity_baseline", self.velocity_baseline)?;
        sigma(
            [
                "wheel_odometry_sigma.along",
                "wheel_odometry_sigma.across",
                "wheel_odometry_sigma.heading",
            ],
            &self.wheel_odometry_sigma,
        )?;
        let finite = |v: f64| v.is_finite();
        require(
            "laser_offset[0]",
            self.laser_offset.x,
            finite,
            "must be finite",
        )?;
        require(
            "laser_offset[1]",
            self.laser_offset.y,
            finite,
            "must be finite",
        )?;
        let w = &self.laser_only_window;
        non_negative("laser_only_window.half_translation", w.half_translation)?;
        let half_turn = |v: f64| (0.0..=PI).contains(&v);
        require(
            "laser_only_window.half_heading",
            w.half_heading,
            half_turn,
            "must lie in [0, pi] rad",
        )?;
        heading_step(
            "laser_only_window.heading_step",
            w,
            "makes more than correlative::MAX_HEADINGS (16384) headings in the window",
        )?;
        let gap = |v: f64| v >= 0.0;
        let reason = "must be at least 0 (inf: never)";
        require("laser_only_gap", self.laser_only_gap, gap, reason)?;
        // The gap search's headings reach a half turn either way.
        let gap_window = SearchWindow {
            half_translation: 0.0,
            half_heading: PI,
            heading_step: self.laser_only_gap_heading_step,
        };
        heading_step(
            "laser_only_gap_heading_step",
            &gap_window,
            "makes more than correlative::MAX_HEADINGS (16384) headings in a half turn either way",
        )?;
        let l = &self.likelihood;
        positive("likelihood.cell", l.cell)?;
        positive("likelihood.sigma", l.sigma)?;
        positive("likelihood.max_distance", l.max_distance)?;
        positive("range_sigma", self.range_sigma)?;
        positive("max_speed", self.max_speed)?;
        positive("max_turn_rate", self.max_turn_rate)?;
        range_limits(self.min_range, self.max_range)?;
        let reach = l.max_distance;
        require(
            "likelihood.cell",
            l.cell,
            |v| v <= reach,
            "must not exceed likelihood.max_distance (a wider cell samples the likelihood \
             nowhere near a point)",
        )?;
        // The grid is at most MAX_SIDE cells a side, and the window's translations are cells.
        let sides = |extent: f64| move |v: f64| extent / v <= MAX_SIDE as f64;
        require(
            "likelihood.cell",
            l.cell,
            sides(2.0 * self.max_range),
            "must be at least 2 max_range / correlative::MAX_SIDE (4000): the grid must span \
             a scan",
        )?;
        require(
            "laser_only_window.half_translation",
            w.half_translation,
            |v| sides(2.0 * v)(l.cell),
            "makes more than correlative::MAX_SIDE (4000) translations a side of likelihood.cell",
        )?;
        non_negative("keyframe_distance", self.keyframe_distance)?;
        non_negative("keyframe_angle", self.keyframe_angle)?;
        count("keyframes", self.keyframes)?;
        non_negative("map_resolution", self.map_resolution)?;
        require(
            "normal_neighbours",
            self.normal_neighbours as f64,
            three,
            "must be at least 3 (the point and two neighbours make a line)",
        )?;
        positive("normal_radius", self.normal_radius)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::panic)]

    use super::*;
    use crate::odom2d::MotionPrior2;
    use nalgebra::Vector2;

    #[test]
    fn the_defaults_are_valid_and_written_exactly() {
        let config = Odometry2dConfig::default();
        config.validate().unwrap();
        assert_eq!(Odometry2dConfig::from_toml_str("").unwrap(), config);
        let mut awkward = config;
        awkward.prior = MotionPrior2::ConstantVelocity;
        awkward.laser_offset = Vector2::new(0.1 + 0.2, -1.0 / 3.0);
        awkward.laser_only_window.half_heading = 25f64.to_radians();
        awkward.wheel_odometry_sigma.across = 1e-7;
        awkward.likelihood.sigma = 0.07;
        awkward.laser_only_gap = f64::INFINITY;
        let text = awkward.to_toml().unwrap();
        assert_eq!(Odometry2dConfig::from_toml_str(&text).unwrap(), awkward);
        assert!(text.contains("prior = \"constant-velocity\""), "{text}");
    }

    #[test]
    fn a_prior_is_shown_by_its_name_in_the_file() {
        for prior in [MotionPrior2::ConstantVelocity, MotionPrior2::WheelOdometry] {
            let config = Odometry2dConfig {
                prior,
                ..Odometry2dConfig::default()
            };
            let text = config.to_toml().unwrap();
            assert!(text.contains(&format!("prior = \"{prior}\"")), "{text}");
        }
    }

    #[test]
    fn a_bad_value_or_an_unknown_key_is_named() {
        for (text, field) in [
            ("max_speed = 0.0", "max_speed"),
            ("velocity_baseline = nan", "velocity_baseline"),
            ("laser_only_gap = -0.5", "laser_only_gap"),
            (
                "laser_only_gap_heading_step = 0.0",
                "laser_only_gap_heading_step",
            ),
            (
                "laser_only_gap_heading_step = 1e-6",
                "laser_only_gap_heading_step",
            ),
            (
                "[laser_only_window]\nhalf_translation = 0.2\nhalf_heading = 0.4\nheading_step = 1e-6",
                "laser_only_window.heading_step",
            ),
            ("min_range = 50.0", "max_range"),
            ("keyframes = 0", "keyframes"),
            ("normal_neighbours = 2", "normal_neighbours"),
            ("laser_offset = [0.1, inf]", "laser_offset[1]"),
            (
                "[icp]\nmin_correspondence_distance = 2.0",
                "icp.min_correspondence_distance",
            ),
            ("[icp]\nmin_correspondences = 2", "icp.min_correspondences"),
            (
                "[laser_only_window]\nhalf_translation = 0.2\nhalf_heading = 4.0\nheading_step = 0.01",
                "laser_only_window.half_heading",
            ),
            (
                "[wheel_odometry_sigma]\nalong = 0.01\nacross = -0.01\nheading = 0.02",
                "wheel_odometry_sigma.across",
            ),
            (
                "[likelihood]\nmax_distance = 0.0",
                "likelihood.max_distance",
            ),
            ("[likelihood]\ncell = 1e308", "likelihood.cell"),
            ("[likelihood]\ncell = 0.2", "likelihood.cell"),
            ("[likelihood]\ncell = 0.01", "likelihood.cell"),
            (
                "max_range = 1.0\n[likelihood]\ncell = 0.001\n[laser_only_window]\n\
                 half_translation = 2.5\nhalf_heading = 0.4\nheading_step = 0.01",
                "laser_only_window.half_translation",
            ),
        ] {
            match Odometry2dConfig::from_toml_str(text) {
                Err(OdomConfigError::Invalid { field: f, .. }) => assert_eq!(f, field, "{text}"),
                other => panic!("{text}: {other:?}"),
            }
        }
        for (text, named) in [
            ("keyframe = 4", "keyframe"),
            ("prior = \"wheels\"", "wheels"),
            ("[wheel_odometry_sigma]\nalong = 0.01", "across"),
        ] {
            let err = Odometry2dConfig::from_toml_str(text).unwrap_err();
            assert!(matches!(err, OdomConfigError::Parse(_)), "{text}: {err}");
            assert!(err.to_string().contains(named), "{text}: {err}");
        }
    }
}
