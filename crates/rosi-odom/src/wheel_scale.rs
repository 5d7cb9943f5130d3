//! Online calibration of the wheel odometry's scale against the scan matching.
//!
//! The wheel odometry's distance is `lambda r` times the wheel angle (the skid-steer model of
//! the ROSI challenge, lambda = 0.965); how far the robot really goes per wheel turn depends on
//! the ground and the load, and in simulation, where the tracks do not slip, it is `r`. Where
//! the scene lets the LiDAR fix the motion along the wheels' translation (a wall or a step
//! ahead), the ratio of the registered to the wheel distance measures the scale; the scale
//! then carries the wheel translation where the scene does not (a bare floor, along a rail).
//!
//! The registered translation along the wheels' direction blends what the points say with
//! the prior (the scaled wheel distance), by the points' share: one minus the posterior over
//! the prior variance there. A revolution whose share is at least `min_share` is a sample; the
//! prior's part is taken out again, so a sample measures the points' own distance whatever
//! the scale was, and it is weighted by its share. A weakly constrained direction is left out
//! rather than weighted down: there the points' information is mostly an artefact (the ring
//! arcs a spinning LiDAR draws on a bare floor move with it and pull toward zero motion).
//! Samples fade exponentially with the distance travelled, so the scale follows a change of
//! ground within about `window` metres.

use nalgebra::{Matrix3, Vector3};

/// Parameters of [`WheelScale`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WheelScaleConfig {
    /// Calibrate; without, the wheel translation is taken as given.
    pub enabled: bool,
    /// Distance travelled over which a sample fades to 1/e, m.
    pub window: f64,
    /// Least share of the estimate along the wheels' translation that the points determine
    /// (one minus the posterior over the prior variance) for a revolution to be a sample.
    /// Measured: 0.6-0.9 among pillars (a 1-degree VLP-16 at 1 m/s), 0 along a bare hall,
    /// below 0.1 over the step scenario's floor.
    pub min_share: f64,
    /// Least wheel translation of a sample, m (below it the ratio is noise).
    pub min_translation: f64,
    /// Least (faded) wheel distance of the samples before the scale departs from 1, m.
    pub min_distance: f64,
    /// Smallest and largest scale: beyond them the ground or the sensor is at fault, not the
    /// wheel radius.
    pub limits: (f64, f64),
}

impl Default for WheelScaleConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            window: 5.0,
            min_share: 0.5,
            min_translation: 0.005,
            min_distance: 0.3,
            limits: (0.8, 1.25),
        }
    }
}

/// The running estimate of the wheel odometry's scale.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelScale {
    config: WheelScaleConfig,
    /// Faded sum of the points' own distances along the wheels' translation, each weighted by
    /// its share, m.
    registered: f64,
    /// Faded sum of the wheel distances, each weighted by its share, m.
    wheels: f64,
}

impl WheelScale {
    /// No samples yet: scale 1.
    pub fn new(config: WheelScaleConfig) -> Self {
        Self {
            config,
            registered: 0.0,
            wheels: 0.0,
        }
    }

    /// The factor for the wheel translation: 1 until the samples cover `min_distance`, then
    /// their ratio within `limits`.
    pub fn scale(&self) -> f64 {
        if self.wheels < self.config.min_distance {
            return 1.0;
        }
        let (low, high) = self.config.limits;
        (self.registered / self.wheels).clamp(low, high)
    }

    /// Faded, share-weighted wheel distance of the samples so far, m.
    pub fn sampled_distance(&self) -> f64 {
        self.wheels
    }

    /// Takes one revolution: `wheels` the wheel translation as measured (unscaled), `registered`
    /// the translation registered with the prior `scale() * wheels`, both in the same frame
    /// (m); `covariance` the registered translation's covariance and `prior_variance` the
    /// variance of each coordinate of the prior (m²). Returns whether it was a sample.
    pub fn update(
        &mut self,
        wheels: &Vector3<f64>,
        registered: &Vector3<f64>,
        covariance: &Matrix3<f64>,
        prior_variance: f64,
    ) -> bool {
        let distance = wheels.norm();
        if !(distance >= self.config.min_translation && prior_variance > 0.0) {
            return false;
        }
        let along = wheels / distance;
        let variance = along.dot(&(covariance * along));
        let share = 1.0 - variance / prior_variance;
        let projected = registered.dot(&along);
        if !(share >= self.config.min_share && projected.is_finite()) {
            return false;
        }
        // `projected` = share * (the points' own) + (1 - share) * prior.
        let prior = self.scale() * distance;
        let fade = (-distance / self.config.window).exp();
        self.registered = fade * self.registered + projected - (1.0 - share) * prior;
        self.wheels = fade * self.wheels + share * distance;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A revolution of `wheels` m along x whose points fix the motion along it
    /// (`share` of it) to `truth` m.
    fn revolution(scale: &mut WheelScale, wheels: f64, truth: f64, share: f64) -> bool {
        let prior_variance = 1e-4;
        let covariance = Matrix3::from_diagonal_element((1.0 - share) * prior_variance);
        // The estimate blends the points with the scaled prior by the points' share.
        let prior = scale.scale() * wheels;
        let registered = share * truth + (1.0 - share) * prior;
        scale.update(
            &Vector3::new(wheels, 0.0, 0.0),
            &Vector3::new(registered, 0.0, 0.0),
            &covariance,
            prior_variance,
        )
    }

    #[test]
    fn converges_to_the_ratio_of_the_true_to_the_wheel_distance() {
        let mut scale = WheelScale::new(WheelScaleConfig::default());
        // The wheels read 3.5 % short (lambda 0.965 on tracks that do not slip): 1 cm per
        // revolution where the robot goes 1.036 cm, the points deciding 60 %.
        let ratio = 1.0 / 0.965;
        for k in 0..1000 {
            assert!(revolution(&mut scale, 0.01, 0.01 * ratio, 0.6));
            if k < 45 {
                // 0.3 m at 60 %: 50 revolutions (a few more with the fading).
                assert_eq!(scale.scale(), 1.0, "too few samples yet ({k})");
            } else if k >= 60 {
                // The prior's part taken out, the first estimate is the ratio already.
                assert!(
                    (scale.scale() - ratio).abs() < 1e-9,
                    "{k}: {}",
                    scale.scale()
                );
            }
        }
        // The faded distance approaches the window (times the share): 10 m travelled is two
        // windows.
        let faded = 0.6 * 5.0 * (1.0 - (-2.0f64).exp());
        assert!((scale.sampled_distance() - faded).abs() < 0.01);
    }

    #[test]
    fn revolutions_the_points_do_not_decide_are_not_samples() {
        let mut scale = WheelScale::new(WheelScaleConfig::default());
        // A bare floor: the points say little along the track (and what they say pulls toward
        // zero motion); at a share of 0.3 the revolution is left out.
        for _ in 0..100 {
            assert!(!revolution(&mut scale, 0.01, 0.0, 0.3));
        }
        // Standing still, or a NaN estimate, is no sample either.
        assert!(!revolution(&mut scale, 0.001, 0.001, 0.99));
        assert!(!revolution(&mut scale, 0.01, f64::NAN, 0.99));
        assert_eq!(scale.scale(), 1.0);
        assert_eq!(scale.sampled_distance(), 0.0);
    }

    #[test]
    fn follows_a_change_of_ground_and_stays_within_its_limits() {
        let mut scale = WheelScale::new(WheelScaleConfig::default());
        for _ in 0..1000 {
            revolution(&mut scale, 0.01, 0.01, 0.99);
        }
        assert!((scale.scale() - 1.0).abs() < 1e-6);
        // Onto ground where the tracks slip 10 %: after 10 m (two windows) the old ground's
        // samples weigh exp(-2) of the new ones'.
        for _ in 0..1000 {
            revolution(&mut scale, 0.01, 0.009, 0.99);
        }
        let old = (-2.0f64).exp();
        let expected = (0.9 + old) / (1.0 + old);
        assert!((scale.scale() - expected).abs() < 1e-3, "{}", scale.scale());
        // A sensor fault reporting twice the motion is held at the upper limit.
        for _ in 0..2000 {
            revolution(&mut scale, 0.01, 0.02, 0.99);
        }
        assert_eq!(scale.scale(), 1.25);
    }
}
