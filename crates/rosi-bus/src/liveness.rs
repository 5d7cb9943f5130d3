//! Liveness of a topic's publishers.

use std::time::Duration;

/// What a subscriber knows of its publishers ([`Subscriber::liveness`](crate::Subscriber::liveness)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Liveness {
    /// A publisher is connected and sent within the allowed silence.
    Alive,
    /// No publisher has appeared yet.
    NoPublisher,
    /// Publishers are connected but nothing arrived for `since`.
    Silent {
        /// Time since the last message (or since the subscriber was created).
        since: Duration,
    },
    /// Every publisher went away (dropped, or its process died).
    Gone,
}
