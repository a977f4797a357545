//! NumPy `.npy` for PDFs (RECORD.md `pdf/`): little-endian float64, C
//! order, shape `(ny, nx)`. Written as format 1.0; read in versions 1 to 3.

use std::io::Write;
use std::path::Path;

pub use crate::error::NpyError;
use crate::error::ReadError;

/// `a<agent>_t<target>_k<step>.npy`, a PDF's name in `pdf/<estimator>/`.
pub fn file_name(agent: i64, target: u16, step: u32) -> String {
    format!("a{agent}_t{target}_k{step}.npy")
}

/// `a<agent>_t<target>_k<step>.npy` -> (agent, target, step).
pub fn parse_file_name(name: &str) -> Option<(i64, u16, u32)> {
    let rest = name.strip_prefix('a')?.strip_suffix(".npy")?;
    let (agent, rest) = rest.split_once("_t")?;
    let (target, step) = rest.split_once("_k")?;
    Some((agent.parse().ok()?, target.parse().ok()?, step.parse().ok()?))
}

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

/// A 2-D array: `data[iy * nx + ix]` is the mass of cell `(ix, iy)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Array2 {
    pub ny: usize,
    pub nx: usize,
    pub data: Vec<f64>,
}

/// Reads `path`, which must hold a `(ny, nx)` float64 array.
pub fn read(path: &Path, ny: usize, nx: usize) -> Result<Array2, ReadError> {
    let bytes = std::fs::read(path).map_err(|source| ReadError::Io { path: path.to_owned(), source })?;
    let npy = |source| ReadError::Npy { path: path.to_owned(), source };
    let a = parse(&bytes).map_err(npy)?;
    if (a.ny, a.nx) != (ny, nx) {
        return Err(npy(NpyError::NotTheGrid { ny: a.ny, nx: a.nx, want_ny: ny, want_nx: nx }));
    }
    Ok(a)
}

/// Parses `.npy` bytes (format versions 1 to 3) holding a 2-D `<f8` array.
pub fn parse(bytes: &[u8]) -> Result<Array2, NpyError> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(NpyError::Magic);
    }
    // Version 1 has a u16 header length; 2 and 3 a u32.
    let (hlen, start) = match bytes[6] {
        1 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
        2 | 3 if bytes.len() >= 12 => {
            let n = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
            (usize::try_from(n).map_err(|_| NpyError::Header)?, 12)
        }
        v => return Err(NpyError::Version(v)),
    };
    let header = bytes
        .get(start..start + hlen)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or(NpyError::Header)?;
    if !header.contains("'descr': '<f8'") {
        return Err(NpyError::Dtype(header.trim().to_owned()));
    }
    if !header.contains("'fortran_order': False") {
        return Err(NpyError::Order(header.trim().to_owned()));
    }
    let shape_text = header
        .split("'shape': (")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .ok_or_else(|| NpyError::Shape(header.trim().to_owned()))?;
    let shape: Vec<usize> = shape_text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().map_err(|_| NpyError::Shape(shape_text.to_owned())))
        .collect::<Result<_, _>>()?;
    let [ny, nx] = shape[..] else {
        return Err(NpyError::Shape(format!("({shape_text}) is not 2-D")));
    };
    let body = &bytes[start + hlen..];
    if Some(body.len()) != ny.checked_mul(nx).and_then(|n| n.checked_mul(8)) {
        return Err(NpyError::Length { got: body.len(), ny, nx });
    }
    let data =
        body.chunks_exact(8).map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]])).collect();
    Ok(Array2 { ny, nx, data })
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

    use super::*;

    #[test]
    fn reads_what_it_writes() {
        let mut bytes = Vec::new();
        write(&mut bytes, 2, 3, &[0.0, 1.0, 2.0, 3.0, 4.0, 5.5]).unwrap();
        assert_eq!(parse(&bytes).unwrap(), Array2 { ny: 2, nx: 3, data: vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.5] });
    }

    #[test]
    fn truncated_data_and_garbage_are_refused() {
        let mut bytes = Vec::new();
        write(&mut bytes, 2, 2, &[1.0; 4]).unwrap();
        bytes.pop();
        assert!(matches!(parse(&bytes), Err(NpyError::Length { got: 31, .. })));
        assert_eq!(parse(b"hello world"), Err(NpyError::Magic));
        assert_eq!(parse(b""), Err(NpyError::Magic));
    }

    #[test]
    fn wrong_shape_names_the_file() {
        let mut bytes = Vec::new();
        write(&mut bytes, 2, 2, &[1.0; 4]).unwrap();
        let path = std::env::temp_dir().join(format!("record-npy-{}.npy", std::process::id()));
        std::fs::write(&path, &bytes).unwrap();
        let err = read(&path, 3, 3).unwrap_err();
        let _ = std::fs::remove_file(&path);
        assert!(matches!(err, ReadError::Npy { .. }));
        let cause = std::error::Error::source(&err).map(ToString::to_string).unwrap_or_default();
        assert!(cause.contains("the grid is (3, 3)"), "{cause}");
    }

    #[test]
    fn file_names_parse_including_cf() {
        assert_eq!(file_name(-1, 0, 50), "a-1_t0_k50.npy");
        assert_eq!(parse_file_name("a0_t2_k10.npy"), Some((0, 2, 10)));
        assert_eq!(parse_file_name("a-1_t0_k50.npy"), Some((-1, 0, 50)));
        assert_eq!(parse_file_name("a0_t0_k1.npy.tmp"), None);
        assert_eq!(parse_file_name("notes.txt"), None);
    }
}
