//! Parameter files of the odometries: the [`Parameters`] trait that reads, checks and writes
//! a parameter set as TOML ([`crate::config2d`], [`crate::config3d`]), its typed error, and the
//! checks their `validate` share.
//!
//! A key left out keeps its default, an unknown key is refused, every value is checked, and
//! the text written gives the same values back to the bit (a bag's run description holds it,
//! so that a replay runs the same odometry).

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

/// A parameter set read from and written to TOML.
pub trait Parameters: Serialize + DeserializeOwned {
    /// Checks every value; the error names the first bad field by its dotted path.
    fn validate(&self) -> Result<(), OdomConfigError>;

    /// Parses and checks parameters given as TOML text.
    fn from_toml_str(text: &str) -> Result<Self, OdomConfigError> {
        let config: Self = toml::from_str(text)?;
        config.validate()?;
        Ok(config)
    }

    /// Reads and checks a parameter file.
    fn from_file(path: impl AsRef<Path>) -> Result<Self, OdomConfigError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| OdomConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text)
    }

    /// Every parameter as TOML, each value written exactly.
    fn to_toml(&self) -> Result<String, OdomConfigError> {
        Ok(toml::to_string(self)?)
    }
}

/// Why a set of odometry parameters cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum OdomConfigError {
    /// A field holds a value outside its allowed range.
    #[error("invalid odometry parameter `{field}` = {value}: {reason}")]
    Invalid {
        /// Dotted path of the field, e.g. `icp.point_sigma`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
    /// The TOML text does not parse or does not match the fields (the message names the key).
    #[error("cannot parse the odometry parameters: {0}")]
    Parse(#[from] toml::de::Error),
    /// The parameters could not be written as TOML.
    #[error("cannot write the odometry parameters: {0}")]
    Write(#[from] toml::ser::Error),
    /// The file cannot be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// `Ok` if `check(value)`, else [`OdomConfigError::Invalid`] with `reason`.
pub(crate) fn require(
    field: &'static str,
    value: f64,
    check: impl Fn(f64) -> bool,
    reason: &'static str,
) -> Result<(), OdomConfigError> {
    if check(value) {
        Ok(())
    } else {
        Err(OdomConfigError::Invalid {
            field,
            value,
            reason,
        })
    }
}

pub(crate) fn positive(field: &'static str, value: f64) -> Result<(), OdomConfigError> {
    require(
        field,
        value,
        |v| v.is_finite() && v > 0.0,
        "must be positive",
    )
}

pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<(), OdomConfigError> {
    require(
        field,
        value,
        |v| v.is_finite() && v >= 0.0,
        "must be at least 0",
    )
}

/// A ratio in `[0, 1)`.
pub(crate) fn ratio(field: &'static str, value: f64) -> Result<(), OdomConfigError> {
    let check = |v: f64| (0.0..1.0).contains(&v);
    require(field, value, check, "must lie in [0, 1)")
}

/// A count of at least 1.
pub(crate) fn count(field: &'static str, value: usize) -> Result<(), OdomConfigError> {
    require(field, value as f64, |v| v >= 1.0, "must be at least 1")
}

/// The range limits of a sensor, m: `min_range` at least 0, `max_range` finite and above it.
pub(crate) fn range_limits(min_range: f64, max_range: f64) -> Result<(), OdomConfigError> {
    non_negative("min_range", min_range)?;
    positive("max_range", max_range)?;
    let above = |v: f64| v > min_range;
    require("max_range", max_range, above, "must exceed min_range")
}
