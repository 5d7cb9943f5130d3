//! Typed errors of the crate.

use std::path::PathBuf;

/// Why a robot model could not be loaded. Every variant names the source (a file path, or the
/// name given to [`crate::RobotGeometry::from_urdf_str`]) and the offending element.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("cannot read robot model {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The text is not well-formed XML or not a URDF robot.
    #[error("robot model {source_name} is not a valid URDF: {message}")]
    Malformed {
        /// The file or source name.
        source_name: String,
        /// What the parser said.
        message: String,
    },
    /// A link the model must have is absent.
    #[error("robot model {source_name}: missing link `{link}`")]
    MissingLink {
        /// The file or source name.
        source_name: String,
        /// The link name.
        link: String,
    },
    /// A joint the model must have is absent, or has the wrong type or parent/child.
    #[error("robot model {source_name}: joint `{joint}`: {problem}")]
    BadJoint {
        /// The file or source name.
        source_name: String,
        /// The joint name.
        joint: String,
        /// What is missing or wrong.
        problem: String,
    },
    /// An element or attribute the model must have is absent or unreadable.
    #[error("robot model {source_name}: element `{element}`: {problem}")]
    BadElement {
        /// The file or source name.
        source_name: String,
        /// The element (and attribute) path.
        element: String,
        /// What is missing or wrong.
        problem: String,
    },
    /// A length, mass, radius or limit that must be positive is not.
    #[error("robot model {source_name}: `{element}` must be positive and finite, got {value}")]
    NonPositive {
        /// The file or source name.
        source_name: String,
        /// The element (and attribute) holding the value.
        element: String,
        /// The value found.
        value: f64,
    },
}

/// The four flipper tips do not span a plane (the two diagonals are parallel or a tip coincides
/// with another), so the height and orientation mobility are undefined.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("flipper contacts are degenerate: they do not span a plane (|n| = {normal_norm:e})")]
pub struct DegenerateContacts {
    /// Norm of the un-normalised plane normal, m^2.
    pub normal_norm: f64,
}

/// Invalid parameters of a posture regulator or a waypoint route, or a pose it cannot act on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A gain violates the local stability conditions of eq. 3.39.
    #[error(
        "posture gains violate the stability condition {condition} (k_rho = {k_rho}, k_alpha = {k_alpha}, k_beta = {k_beta})"
    )]
    UnstableGains {
        /// The violated condition, as text.
        condition: &'static str,
        /// Distance gain, 1/s.
        k_rho: f64,
        /// Bearing gain, 1/s.
        k_alpha: f64,
        /// Goal-heading gain, 1/s.
        k_beta: f64,
    },
    /// A parameter must be positive and finite.
    #[error("`{name}` must be positive and finite, got {value}")]
    NonPositive {
        /// The parameter name.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A waypoint route needs at least one point.
    #[error("a waypoint route needs at least one waypoint")]
    EmptyRoute,
    /// A waypoint has a non-finite coordinate.
    #[error("waypoint {index} has a non-finite coordinate")]
    NonFiniteWaypoint {
        /// Index in the route.
        index: usize,
    },
    /// The pose or the goal given to the posture regulator has a NaN or infinite coordinate:
    /// no speeds are commanded from it (NaN speeds would reach the wheels).
    #[error("the {which} ({x}, {y}, {yaw}) given to the posture regulator is not finite")]
    NonFinitePose {
        /// `"pose"` or `"goal"`.
        which: &'static str,
        /// The coordinates given, m.
        x: f64,
        /// The coordinates given, m.
        y: f64,
        /// The heading given, rad.
        yaw: f64,
    },
}
