//! Typed errors of the crate.

use rosi_kinematics::DegenerateContacts;
use std::path::PathBuf;

/// An invalid or unreadable configuration. Every variant names the offending field or file.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// A field holds a value outside its allowed range.
    #[error("invalid configuration field `{field}`: {reason}")]
    Invalid {
        /// Dotted path of the field, e.g. `pfc.alpha`.
        field: String,
        /// What is wrong with the value.
        reason: String,
    },
    /// The TOML text does not parse or does not match the schema (the message names the key).
    #[error("cannot parse the configuration: {0}")]
    Parse(#[from] toml::de::Error),
    /// The configuration file cannot be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

impl ConfigError {
    /// An [`ConfigError::Invalid`] for `field` (already prefixed by its section).
    pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        ConfigError::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// A control step could not be computed from its inputs. The controller state is left
/// unchanged, so the caller may hold the flippers and retry with the next sample.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StepError {
    /// A measured value is NaN or infinite.
    #[error("measurement field `{field}` is not finite")]
    NonFiniteMeasurement {
        /// The field of [`crate::Measurement`].
        field: &'static str,
    },
    /// A set-point value is not usable.
    #[error("set-point field `{field}` is invalid: {reason}")]
    InvalidSetpoint {
        /// The field of [`crate::Setpoint`].
        field: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// The flipper tips do not span a contact plane, so the outputs are undefined.
    #[error(transparent)]
    Degenerate(#[from] DegenerateContacts),
}
