//! Frames on the control socket: a little-endian `u32` length, then the
//! codec's bytes of one message. A reader states the largest frame it
//! takes and refuses a longer length before allocating anything; the body
//! is then read as it arrives, so an announced length costs nothing until
//! its bytes come.

use std::io::{Read, Write};

pub use protocol::control::MAX_FRAME;

/// Largest request the orchestrator reads. Requests are tiny: the largest,
/// a partition of `config::MAX_ROBOTS` robots, is about 3 KiB encoded.
/// Replies (the status of a dense swarm) may be far longer; the client
/// takes up to [`MAX_FRAME`].
pub const MAX_REQUEST: u32 = 64 * 1024;

/// What a body's buffer starts at: the whole of any request in practice.
const INITIAL_CAPACITY: u32 = 4096;

#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    #[error("control socket: {0}")]
    Io(#[from] std::io::Error),
    #[error("frame of {len} bytes, more than {limit}")]
    TooLarge { len: u64, limit: u32 },
    #[error("undecodable control message: {0}")]
    Decode(#[from] protocol::DecodeError),
}

fn length_prefix(bytes: &[u8]) -> Result<[u8; 4], FrameError> {
    match u32::try_from(bytes.len()) {
        Ok(len) if len <= MAX_FRAME => Ok(len.to_le_bytes()),
        _ => Err(FrameError::TooLarge { len: bytes.len() as u64, limit: MAX_FRAME }),
    }
}

fn checked_len(prefix: [u8; 4], limit: u32) -> Result<u32, FrameError> {
    let len = u32::from_le_bytes(prefix);
    if len > limit {
        return Err(FrameError::TooLarge { len: u64::from(len), limit });
    }
    Ok(len)
}

fn whole(bytes: Vec<u8>, len: u32) -> Result<Vec<u8>, FrameError> {
    if bytes.len() != len as usize {
        return Err(std::io::Error::from(std::io::ErrorKind::UnexpectedEof).into());
    }
    Ok(bytes)
}

pub fn write(out: &mut impl Write, bytes: &[u8]) -> Result<(), FrameError> {
    let prefix = length_prefix(bytes)?;
    out.write_all(&prefix)?;
    out.write_all(bytes)?;
    out.flush()?;
    Ok(())
}

/// One frame of at most `limit` bytes.
pub fn read(input: &mut impl Read, limit: u32) -> Result<Vec<u8>, FrameError> {
    let mut prefix = [0u8; 4];
    input.read_exact(&mut prefix)?;
    let len = checked_len(prefix, limit)?;
    let mut bytes = Vec::with_capacity(len.min(INITIAL_CAPACITY) as usize);
    input.take(u64::from(len)).read_to_end(&mut bytes)?;
    whole(bytes, len)
}

/// The frame of `bytes`, as one buffer (for a single non-blocking write).
pub fn framed(bytes: &[u8]) -> Result<Vec<u8>, FrameError> {
    let mut out = Vec::with_capacity(bytes.len() + 4);
    write(&mut out, bytes)?;
    Ok(out)
}

/// The async twins, for the server.
pub mod tokio_io {
    use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};

    use super::{checked_len, length_prefix, whole, FrameError, INITIAL_CAPACITY};

    pub async fn write(out: &mut (impl AsyncWrite + Unpin), bytes: &[u8]) -> Result<(), FrameError> {
        let prefix = length_prefix(bytes)?;
        out.write_all(&prefix).await?;
        out.write_all(bytes).await?;
        out.flush().await?;
        Ok(())
    }

    /// One frame of at most `limit` bytes.
    pub async fn read(input: &mut (impl AsyncRead + Unpin), limit: u32) -> Result<Vec<u8>, FrameError> {
        let mut prefix = [0u8; 4];
        input.read_exact(&mut prefix).await?;
        let len = checked_len(prefix, limit)?;
        let mut bytes = Vec::with_capacity(len.min(INITIAL_CAPACITY) as usize);
        input.take(u64::from(len)).read_to_end(&mut bytes).await?;
        whole(bytes, len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_round_trip_and_oversize_is_refused() {
        let mut buf = Vec::new();
        write(&mut buf, b"hello").unwrap();
        assert_eq!(&buf[..4], &5u32.to_le_bytes());
        assert_eq!(read(&mut buf.as_slice(), MAX_REQUEST).unwrap(), b"hello");
        assert!(matches!(read(&mut buf.as_slice(), 4), Err(FrameError::TooLarge { len: 5, limit: 4 })));
        let huge = (MAX_FRAME + 1).to_le_bytes();
        assert!(matches!(read(&mut huge.as_slice(), MAX_FRAME), Err(FrameError::TooLarge { .. })));
        assert!(read(&mut [1u8, 0].as_slice(), MAX_REQUEST).is_err());
        assert_eq!(framed(b"hello").unwrap(), buf);
    }

    #[test]
    fn a_short_body_is_an_error_not_a_frame() {
        let mut buf = 10u32.to_le_bytes().to_vec();
        buf.extend_from_slice(b"abc");
        match read(&mut buf.as_slice(), MAX_REQUEST) {
            Err(FrameError::Io(e)) => assert_eq!(e.kind(), std::io::ErrorKind::UnexpectedEof),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn the_largest_requests_fit_the_request_limit() {
        use protocol::control::{Action, ControlRequest};
        let n = crate::config::MAX_ROBOTS as u16;
        let every_robot_alone = Action::Partition { groups: (0..n).map(|i| vec![i]).collect() };
        let one_group = Action::Partition { groups: vec![(0..n).collect()] };
        for action in [every_robot_alone, one_group] {
            let len = protocol::encode(&ControlRequest { action }).len();
            assert!(len < MAX_REQUEST as usize / 8, "a request of {len} bytes");
        }
    }
}
