//! NumPy `.npy` (format 1.0) for PDFs: little-endian float64, C order.

use std::io::Write;

/// Writes `data` (row-major, `rows * cols` values) as an `.npy` array of
/// shape `(rows, cols)`.
pub fn write(out: &mut impl Write, rows: usize, cols: usize, data: &[f64]) -> std::io::Result<()> {
    if data.len() != rows * cols {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{} values for a {rows}x{cols} array", data.len()),
        ));
    }
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    // Magic (6) + version (2) + length (2) + header must be a multiple of 64,
    // the header ending in a newline.
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    out.write_all(b"\x93NUMPY\x01\x00")?;
    let len = u16::try_from(header.len())
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidInput, "npy header too long"))?;
    out.write_all(&len.to_le_bytes())?;
    out.write_all(header.as_bytes())?;
    let mut body = Vec::with_capacity(data.len() * 8);
    for v in data {
        body.extend_from_slice(&v.to_le_bytes());
    }
    out.write_all(&body)
}

#[cfg(test)]
mod tests {
    #[test]
    fn header_is_aligned_and_data_follows() {
        let mut out = Vec::new();
        super::write(&mut out, 2, 3, &[0.0, 1.0, 2.0, 3.0, 4.0, 5.5]).unwrap();
        assert_eq!(&out[..8], b"\x93NUMPY\x01\x00");
        let hlen = u16::from_le_bytes([out[8], out[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        let header = std::str::from_utf8(&out[10..10 + hlen]).unwrap();
        assert!(header.contains("'shape': (2, 3)"));
        assert!(header.ends_with('\n'));
        let last = &out[out.len() - 8..];
        assert_eq!(f64::from_le_bytes(last.try_into().unwrap()), 5.5);
        assert_eq!(out.len(), 10 + hlen + 6 * 8);
    }

    #[test]
    fn wrong_length_is_refused() {
        assert!(super::write(&mut Vec::new(), 2, 2, &[1.0]).is_err());
    }
}
