use iceoryx2::prelude::ZeroCopySend;

/// The first field of every message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("rosi::Header")]
#[repr(C)]
pub struct Header {
    /// Time the data refers to, ns of the monotonic (or simulated) clock.
    pub stamp_ns: u64,
    /// Sequence number; the bus publisher sets it (0, 1, 2, ... per publisher).
    pub seq: u64,
}

impl Header {
    /// A header with the stamp `stamp_ns` and sequence number 0.
    pub fn at(stamp_ns: u64) -> Self {
        Self { stamp_ns, seq: 0 }
    }
}
