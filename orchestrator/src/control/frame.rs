//! Frames on the control socket: a little-endian `u32` length, then the
//! codec's bytes of one message.

use std::io::{Read, Write};

use protocol::control::MAX_FRAME;

#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    #[error("control socket: {0}")]
    Io(#[from] std::io::Error),
    #[error("frame of {0} bytes, more than {MAX_FRAME}")]
    TooLarge(u32),
    #[error("undecodable control message: {0}")]
    Decode(#[from] protocol::DecodeError),
}

pub fn write(out: &mut impl Write, bytes: &[u8]) -> Result<(), FrameError> {
    let len = u32::try_from(bytes.len()).map_err(|_| FrameError::TooLarge(u32::MAX))?;
    if len > MAX_FRAME {
        return Err(FrameError::TooLarge(len));
    }
    out.write_all(&len.to_le_bytes())?;
    out.write_all(bytes)?;
    out.flush()?;
    Ok(())
}

pub fn read(input: &mut impl Read) -> Result<Vec<u8>, FrameError> {
    let mut len = [0u8; 4];
    input.read_exact(&mut len)?;
    let len = u32::from_le_bytes(len);
    if len > MAX_FRAME {
        return Err(FrameError::TooLarge(len));
    }
    let mut bytes = vec![0u8; len as usize];
    input.read_exact(&mut bytes)?;
    Ok(bytes)
}

/// The async twins, for the server.
pub mod tokio_io {
    use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};

    use super::{FrameError, MAX_FRAME};

    pub async fn write(out: &mut (impl AsyncWrite + Unpin), bytes: &[u8]) -> Result<(), FrameError> {
        let len = u32::try_from(bytes.len()).map_err(|_| FrameError::TooLarge(u32::MAX))?;
        if len > MAX_FRAME {
            return Err(FrameError::TooLarge(len));
        }
        out.write_all(&len.to_le_bytes()).await?;
        out.write_all(bytes).await?;
        out.flush().await?;
        Ok(())
    }

    pub async fn read(input: &mut (impl AsyncRead + Unpin)) -> Result<Vec<u8>, FrameError> {
        let mut len = [0u8; 4];
        input.read_exact(&mut len).await?;
        let len = u32::from_le_bytes(len);
        if len > MAX_FRAME {
            return Err(FrameError::TooLarge(len));
        }
        let mut bytes = vec![0u8; len as usize];
        input.read_exact(&mut bytes).await?;
        Ok(bytes)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn frames_round_trip_and_oversize_is_refused() {
        let mut buf = Vec::new();
        super::write(&mut buf, b"hello").unwrap();
        assert_eq!(&buf[..4], &5u32.to_le_bytes());
        assert_eq!(super::read(&mut buf.as_slice()).unwrap(), b"hello");
        let huge = (super::MAX_FRAME + 1).to_le_bytes();
        assert!(matches!(super::read(&mut huge.as_slice()), Err(super::FrameError::TooLarge(_))));
        assert!(super::read(&mut [1u8, 0].as_slice()).is_err());
    }
}
