//! The errors of the bus.

use thiserror::Error;

/// A message would hold more entries than its fixed capacity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("{message} holds at most {capacity} entries, {requested} requested")]
pub struct CapacityError {
    /// The message type.
    pub message: &'static str,
    /// Its capacity.
    pub capacity: usize,
    /// The count that was asked for.
    pub requested: usize,
}

impl CapacityError {
    /// `Ok` if `requested` fits `capacity`.
    pub(crate) fn check(
        message: &'static str,
        capacity: usize,
        requested: usize,
    ) -> Result<(), Self> {
        if requested <= capacity {
            Ok(())
        } else {
            Err(Self {
                message,
                capacity,
                requested,
            })
        }
    }
}

/// A `ControllerStatus` carried a state code that is not a `NegotiationState`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("unknown negotiation state code {0}")]
pub struct UnknownState(pub u8);

/// What went wrong on the bus.
#[derive(Debug, Error)]
pub enum BusError {
    /// A prefix, topic or node name that iceoryx2 does not accept.
    #[error("invalid bus name {name:?}: {reason}")]
    InvalidName {
        /// The offending name.
        name: String,
        /// Why it was refused.
        reason: String,
    },
    /// The iceoryx2 node could not be created.
    #[error("cannot create the bus node: {0}")]
    Node(String),
    /// The service exists with another payload type: the processes disagree on the message.
    #[error("service {service} carries another message type than {expected}")]
    TypeMismatch {
        /// The full service name.
        service: String,
        /// The type this process asked for.
        expected: &'static str,
    },
    /// Opening or creating a service, or one of its ports, failed.
    #[error("service {service}: {reason}")]
    Service {
        /// The full service name.
        service: String,
        /// The iceoryx2 failure.
        reason: String,
    },
    /// Loaning, sending or notifying failed.
    #[error("cannot publish on {service}: {reason}")]
    Send {
        /// The full service name.
        service: String,
        /// The iceoryx2 failure.
        reason: String,
    },
    /// Receiving or waiting failed.
    #[error("cannot receive on {service}: {reason}")]
    Receive {
        /// The full service name.
        service: String,
        /// The iceoryx2 failure.
        reason: String,
    },
    /// A received message claims more entries than its capacity.
    #[error("malformed message on {service}: {source}")]
    Capacity {
        /// The full service name.
        service: String,
        /// The violated capacity.
        source: CapacityError,
    },
    /// Nothing arrived in time.
    #[error("timed out after {timeout:?} waiting for {what}")]
    Timeout {
        /// What was awaited.
        what: String,
        /// How long.
        timeout: std::time::Duration,
    },
    /// A lock-step participant or a publisher went away.
    #[error("{what} went away")]
    Gone {
        /// Who.
        what: String,
    },
    /// A lock-step protocol violation (for example an acknowledgement of the wrong tick).
    #[error("lock-step protocol error: {0}")]
    Protocol(String),
}
