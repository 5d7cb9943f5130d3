//! The reference trajectory of eq. 4.6 and the choice of its decay factor alpha.

use crate::error::ConfigError;

/// `w(k+i) = r - alpha^i (r - y_p(k))` (eq. 4.6 with a constant set-point `r`): the path from
/// the measured output `y_p` to `r`, re-initialised at every sample. Units of `r` and `y_p`.
pub fn reference_trajectory(setpoint: f64, measured: f64, alpha: f64, i: usize) -> f64 {
    setpoint - alpha.powi(i as i32) * (setpoint - measured)
}

/// The alpha of eq. 4.6 that gives a closed-loop response time `response_time` (s, the time to
/// cover 95 % of a set-point step, `alpha^(T/dt) = e^-3`) at the sample time `sample_time` (s):
/// `alpha = exp(-3 dt / T)`.
pub fn alpha_from_response_time(response_time: f64, sample_time: f64) -> Result<f64, ConfigError> {
    if !(sample_time.is_finite() && sample_time > 0.0) {
        return Err(ConfigError::invalid(
            "sample_time",
            "must be positive and finite",
        ));
    }
    if !(response_time.is_finite() && response_time > 0.0) {
        return Err(ConfigError::invalid(
            "response_time",
            "must be positive and finite",
        ));
    }
    Ok((-3.0 * sample_time / response_time).exp())
}

/// The response time (s) of a given alpha at `sample_time` (s): the inverse of
/// [`alpha_from_response_time`].
pub fn response_time_of_alpha(alpha: f64, sample_time: f64) -> f64 {
    -3.0 * sample_time / alpha.ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trajectory_starts_at_the_measurement_and_tends_to_the_setpoint() {
        assert!((reference_trajectory(1.0, 0.2, 0.5, 0) - 0.2).abs() < 1e-15);
        assert!((reference_trajectory(1.0, 0.2, 0.5, 1) - 0.6).abs() < 1e-12);
        assert!((reference_trajectory(1.0, 0.2, 0.5, 60) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn alpha_helper_round_trips_and_rejects_bad_input() {
        let a = alpha_from_response_time(2.0, 0.05).unwrap();
        assert!(a > 0.0 && a < 1.0);
        assert!((response_time_of_alpha(a, 0.05) - 2.0).abs() < 1e-12);
        // After T/dt samples 95 % of the step is covered.
        assert!((1.0 - reference_trajectory(1.0, 0.0, a, 40) - (-3f64).exp()).abs() < 1e-12);
        assert!(alpha_from_response_time(0.0, 0.05).is_err());
        assert!(alpha_from_response_time(1.0, f64::NAN).is_err());
    }
}
