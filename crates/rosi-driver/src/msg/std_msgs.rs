//! `std_msgs`: the standard header.

use super::builtin_interfaces::Time;
use super::{MsgDefinition, RosMessage};
use serde::{Deserialize, Serialize};

/// `std_msgs/msg/Header`: when and in which frame the data of a message was measured.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Time of the measurement (the sender's clock).
    pub stamp: Time,
    /// Coordinate frame of the data, for example `base_link`.
    pub frame_id: String,
}

impl RosMessage for Header {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "std_msgs",
        name: "Header",
        text: "builtin_interfaces/Time stamp\nstring frame_id\n",
        dependencies: &[Time::DEFINITION],
    };
}

impl Header {
    /// A header stamped now (wall clock) in `frame_id`.
    pub fn now(frame_id: &str) -> Self {
        Self {
            stamp: Time::now(),
            frame_id: frame_id.to_owned(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::{CdrError, decode, encode};

    #[test]
    fn header_layout_has_a_nul_terminated_counted_string() {
        let header = Header {
            stamp: Time { sec: 1, nanosec: 2 },
            frame_id: "ab".into(),
        };
        let bytes = encode(&header).unwrap();
        assert_eq!(
            bytes,
            [
                0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 3, 0, 0, 0, b'a', b'b', 0
            ]
        );
        assert_eq!(decode::<Header>(&bytes).unwrap(), header);
        // Senders pad the body to a multiple of 4; the padding is accepted.
        let mut padded = bytes.clone();
        padded.push(0);
        assert_eq!(decode::<Header>(&padded).unwrap(), header);
    }

    #[test]
    fn truncated_and_oversized_payloads_are_errors() {
        let bytes = encode(&Header::now("base_link")).unwrap();
        assert!(matches!(
            decode::<Header>(&bytes[..bytes.len() - 3]),
            Err(CdrError::Cdr(_))
        ));
        let mut long = bytes.clone();
        long.extend_from_slice(&[0; 8]);
        assert!(matches!(
            decode::<Header>(&long),
            Err(CdrError::TrailingBytes(_))
        ));
        assert!(matches!(
            decode::<Header>(&[0, 1]),
            Err(CdrError::TooShort(2))
        ));
        let mut xcdr2 = bytes;
        xcdr2[1] = 0x07;
        assert!(matches!(
            decode::<Header>(&xcdr2),
            Err(CdrError::Encapsulation([0, 7]))
        ));
    }
}
