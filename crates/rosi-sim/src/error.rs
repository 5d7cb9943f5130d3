//! Typed errors of the simulator.

use thiserror::Error;

/// Everything that can go wrong when building or commanding a [`crate::Sim`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// The scenario name is not one of the known scenarios.
    #[error("unknown scenario `{name}`; valid scenarios are: {valid}")]
    UnknownScenario {
        /// The name that was asked for.
        name: String,
        /// The valid names, comma separated.
        valid: String,
    },
    /// A configuration or command parameter is outside its physical range.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        /// What the parameter is (with its unit).
        name: &'static str,
        /// The value given.
        value: f64,
        /// Which range it must lie in.
        reason: String,
    },
    /// The robot model cannot be built into a physics world.
    #[error("invalid robot model: {0}")]
    InvalidModel(String),
    /// A commanded speed is above what the robot can do.
    #[error("{what} {value} exceeds the robot's maximum {max}")]
    SpeedAboveMaximum {
        /// Which speed (with its unit).
        what: &'static str,
        /// The commanded value.
        value: f64,
        /// The largest magnitude the robot model allows.
        max: f64,
    },
}

impl SimError {
    /// An [`SimError::InvalidParameter`].
    pub(crate) fn invalid(name: &'static str, value: f64, reason: impl Into<String>) -> Self {
        SimError::InvalidParameter {
            name,
            value,
            reason: reason.into(),
        }
    }
}

/// Checks that `value` is finite and at least `min` (strictly above when `strict`).
pub(crate) fn check_min(
    name: &'static str,
    value: f64,
    min: f64,
    strict: bool,
) -> Result<f64, SimError> {
    let ok = value.is_finite() && if strict { value > min } else { value >= min };
    if ok {
        Ok(value)
    } else {
        let op = if strict { ">" } else { ">=" };
        Err(SimError::invalid(
            name,
            value,
            format!("must be finite and {op} {min}"),
        ))
    }
}

/// Checks that a speed command is finite and its magnitude at most `max`.
pub(crate) fn check_speed(what: &'static str, value: f64, max: f64) -> Result<f64, SimError> {
    if !value.is_finite() {
        return Err(SimError::invalid(what, value, "must be finite"));
    }
    // A tiny relative tolerance so that the model's own maximum (computed in f64) is accepted.
    if value.abs() > max * (1.0 + 1e-9) {
        return Err(SimError::SpeedAboveMaximum { what, value, max });
    }
    Ok(value)
}
