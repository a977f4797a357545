//! The one encoding of every message: `version ++ postcard(body)`.

use serde::{de::DeserializeOwned, Serialize};

/// Bumped whenever the layout of any message changes.
pub const PROTOCOL_VERSION: u16 = 10;

/// A type that travels on the wire. Only the message roots implement it, so
/// that nobody encodes a fragment by accident.
pub trait Message: Serialize + DeserializeOwned {}

/// Why bytes could not be turned into a message.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum DecodeError {
    /// The buffer ended before the version prefix was complete.
    #[error("message too short to hold a protocol version")]
    MissingVersion,
    /// The sender speaks another protocol version.
    #[error("protocol version {found}, expected {PROTOCOL_VERSION}")]
    Version { found: u16 },
    /// The body does not have the layout of the expected message.
    #[error("malformed message body: {0}")]
    Malformed(postcard::Error),
    /// A complete message was followed by more bytes.
    #[error("{0} trailing bytes after the message")]
    TrailingBytes(usize),
}

/// Encodes `msg` with the protocol version in front.
pub fn encode<T: Message>(msg: &T) -> Vec<u8> {
    let out = postcard::to_allocvec(&PROTOCOL_VERSION).unwrap_or_default();
    // Serialising our own plain-data types into a Vec has no failure mode
    // (no maps with non-string keys, no unsized sequences).
    match postcard::to_extend(msg, out) {
        Ok(bytes) => bytes,
        Err(e) => unreachable!("postcard cannot fail on protocol types: {e}"),
    }
}

/// Decodes one message: the version must match and every byte must be used.
pub fn decode<T: Message>(bytes: &[u8]) -> Result<T, DecodeError> {
    let (version, rest) =
        postcard::take_from_bytes::<u16>(bytes).map_err(|_| DecodeError::MissingVersion)?;
    if version != PROTOCOL_VERSION {
        return Err(DecodeError::Version { found: version });
    }
    let (msg, rest) = postcard::take_from_bytes::<T>(rest).map_err(DecodeError::Malformed)?;
    if !rest.is_empty() {
        return Err(DecodeError::TrailingBytes(rest.len()));
    }
    Ok(msg)
}

/// The header of an encoded [`AgentMessage`](crate::agent_to_agent::AgentMessage),
/// read without decoding its payloads.
///
/// Every robot hears every robot's broadcast, and most of what reaches a
/// robot came over a link that is down: a real network would never have
/// delivered it, so the receiver drops it on its header alone instead of
/// paying for a decode of buffers it will not look at. This is no
/// validation: whatever is kept still goes through [`decode`].
pub fn peek_agent_header(bytes: &[u8]) -> Result<crate::Header, DecodeError> {
    let (version, rest) =
        postcard::take_from_bytes::<u16>(bytes).map_err(|_| DecodeError::MissingVersion)?;
    if version != PROTOCOL_VERSION {
        return Err(DecodeError::Version { found: version });
    }
    // The message's first field: postcard lays out fields in order.
    postcard::take_from_bytes::<crate::Header>(rest).map(|(h, _)| h).map_err(DecodeError::Malformed)
}

/// Bytes `value` takes on the wire inside a message (no version prefix):
/// what a payload costs a link.
pub fn encoded_len<T: Serialize + ?Sized>(value: &T) -> usize {
    postcard::experimental::serialized_size(value).unwrap_or(0)
}
