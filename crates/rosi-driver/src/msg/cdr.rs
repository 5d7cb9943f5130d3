//! CDR payloads as ROS 2 puts them on the wire: a 4-byte encapsulation header (`00 01 00 00`,
//! plain CDR little endian) followed by the CDR body, aligned from the start of the body.

use byteorder::{BigEndian, LittleEndian};
use serde::{Serialize, de::DeserializeOwned};
use thiserror::Error;

/// Encapsulation header of plain CDR, little endian.
const CDR_LE: [u8; 2] = [0x00, 0x01];
/// Encapsulation header of plain CDR, big endian.
const CDR_BE: [u8; 2] = [0x00, 0x00];
/// CDR bodies are padded to a multiple of 4 bytes; more unread bytes than that are an error.
const MAX_PADDING: usize = 3;

/// A payload that is not a valid CDR encoding of the expected type.
#[derive(Debug, Error)]
pub enum CdrError {
    /// Fewer than the 4 bytes of the encapsulation header.
    #[error("payload of {0} bytes is shorter than the CDR encapsulation header")]
    TooShort(usize),
    /// An encapsulation other than plain CDR (for example XCDR2).
    #[error("unsupported encapsulation {0:02x?} (only plain CDR, 00 00 or 00 01)")]
    Encapsulation([u8; 2]),
    /// The body does not decode (truncated, a bad length, invalid UTF-8, ...).
    #[error("CDR: {0}")]
    Cdr(#[from] cdr_encoding::Error),
    /// The body decodes but leaves bytes over (the sender's type is larger).
    #[error("{0} bytes left over after the message")]
    TrailingBytes(usize),
}

/// The payload of `msg`: encapsulation header (CDR little endian) and body.
pub fn encode<T: Serialize>(msg: &T) -> Result<Vec<u8>, CdrError> {
    let mut bytes = vec![CDR_LE[0], CDR_LE[1], 0, 0];
    cdr_encoding::to_writer::<T, LittleEndian, _>(&mut bytes, msg)?;
    Ok(bytes)
}

/// The message in `payload` (either byte order); truncated or oversized payloads are errors.
pub fn decode<T: DeserializeOwned>(payload: &[u8]) -> Result<T, CdrError> {
    let (header, body) = payload
        .split_at_checked(4)
        .ok_or(CdrError::TooShort(payload.len()))?;
    let kind = [header[0], header[1]];
    let (msg, used) = match kind {
        CDR_LE => cdr_encoding::from_bytes::<T, LittleEndian>(body)?,
        CDR_BE => cdr_encoding::from_bytes::<T, BigEndian>(body)?,
        other => return Err(CdrError::Encapsulation(other)),
    };
    match body.len() - used {
        left if left > MAX_PADDING => Err(CdrError::TrailingBytes(left)),
        _ => Ok(msg),
    }
}
