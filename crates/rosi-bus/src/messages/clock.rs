use super::{Header, impl_message};
use iceoryx2::prelude::ZeroCopySend;

/// A tick of the simulation clock; `header.stamp_ns` is the simulated time of the tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("rosi::Clock")]
#[repr(C)]
pub struct Clock {
    /// Stamp (simulated time of the tick) and sequence number.
    pub header: Header,
    /// Tick number, 0, 1, 2, ...
    pub tick: u64,
    /// Simulated time until the next tick, ns.
    pub step_ns: u64,
}
impl_message!(Clock, "clock");

/// A lock-step participant's answer to a tick: it has published everything it had to for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("rosi::ClockAck")]
#[repr(C)]
pub struct ClockAck {
    /// Stamp and sequence number of this acknowledgement.
    pub header: Header,
    /// The tick acknowledged ([`Clock::tick`]); [`ClockAck::HELLO`] announces the participant.
    pub tick: u64,
}
impl_message!(ClockAck, "clock_ack");

impl ClockAck {
    /// The `tick` of the announcement a participant sends when it joins.
    pub const HELLO: u64 = u64::MAX;
}
