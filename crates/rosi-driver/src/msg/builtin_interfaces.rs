//! `builtin_interfaces`: time stamps.

use super::{MsgDefinition, RosMessage};
use serde::{Deserialize, Serialize};

/// `builtin_interfaces/msg/Time`: a point in time, seconds and nanoseconds since the epoch of
/// the clock that stamped it (wall clock on a real robot, simulated time in simulation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds, s.
    pub sec: i32,
    /// Nanoseconds within the second, 0 to 999 999 999, ns.
    pub nanosec: u32,
}

impl RosMessage for Time {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "builtin_interfaces",
        name: "Time",
        text: "int32 sec\nuint32 nanosec\n",
        dependencies: &[],
    };
}

const NANOS_PER_SEC: u64 = 1_000_000_000;

impl Time {
    /// The time `ns` nanoseconds after the epoch (saturating at `i32::MAX` seconds).
    pub fn from_nanos(ns: u64) -> Self {
        Self {
            sec: i32::try_from(ns / NANOS_PER_SEC).unwrap_or(i32::MAX),
            nanosec: (ns % NANOS_PER_SEC) as u32,
        }
    }

    /// Nanoseconds since the epoch; `None` before the epoch or for a nanosecond field of a
    /// second or more.
    pub fn to_nanos(self) -> Option<u64> {
        let sec = u64::try_from(self.sec).ok()?;
        (u64::from(self.nanosec) < NANOS_PER_SEC)
            .then(|| sec * NANOS_PER_SEC + u64::from(self.nanosec))
    }

    /// The wall-clock time now (the time ROS 2 nodes stamp with).
    pub fn now() -> Self {
        Self::from_nanos(crate::clock::wall_ns())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::{decode, encode};

    #[test]
    fn time_layout_is_two_little_endian_words() {
        let t = Time::from_nanos(3 * NANOS_PER_SEC + 7);
        assert_eq!(t, Time { sec: 3, nanosec: 7 });
        let bytes = encode(&t).unwrap();
        assert_eq!(bytes, [0, 1, 0, 0, 3, 0, 0, 0, 7, 0, 0, 0]);
        assert_eq!(decode::<Time>(&bytes).unwrap(), t);
        assert_eq!(t.to_nanos(), Some(3 * NANOS_PER_SEC + 7));
    }

    #[test]
    fn invalid_times_have_no_nanosecond_value() {
        assert_eq!(
            Time {
                sec: -1,
                nanosec: 0
            }
            .to_nanos(),
            None
        );
        assert_eq!(
            Time {
                sec: 0,
                nanosec: 1_000_000_000
            }
            .to_nanos(),
            None
        );
        assert_eq!(Time::from_nanos(u64::MAX).sec, i32::MAX);
    }

    #[test]
    fn big_endian_payloads_decode_too() {
        let bytes = [0, 0, 0, 0, 0, 0, 0, 3, 0, 0, 0, 7];
        assert_eq!(decode::<Time>(&bytes).unwrap(), Time { sec: 3, nanosec: 7 });
    }
}
