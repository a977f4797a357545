//! Reading the record's PDFs: NumPy `.npy`, little-endian float64, C order,
//! shape `(ny, nx)` (RECORD.md `pdf/`). The inverse of `record::npy::write`.

use std::path::Path;

use super::read::ReadError;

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
    let a = parse(&bytes).map_err(|message| ReadError::Npy { path: path.to_owned(), message })?;
    if (a.ny, a.nx) != (ny, nx) {
        return Err(ReadError::Npy {
            path: path.to_owned(),
            message: format!("shape ({}, {}), the grid is ({ny}, {nx})", a.ny, a.nx),
        });
    }
    Ok(a)
}

/// Parses `.npy` bytes (format versions 1 to 3) holding a 2-D `<f8` array.
pub fn parse(bytes: &[u8]) -> Result<Array2, String> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err("not a .npy file (no \\x93NUMPY magic)".into());
    }
    // Version 1 has a u16 header length; 2 and 3 a u32.
    let (hlen, start) = match bytes[6] {
        1 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
        2 | 3 if bytes.len() >= 12 => {
            let n = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
            (usize::try_from(n).map_err(|_| "header too long")?, 12)
        }
        v => return Err(format!("unknown .npy version {v}")),
    };
    let header = bytes
        .get(start..start + hlen)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or("truncated or non-text header")?;
    if !header.contains("'descr': '<f8'") {
        return Err(format!("not little-endian float64: {}", header.trim()));
    }
    if !header.contains("'fortran_order': False") {
        return Err(format!("not C order: {}", header.trim()));
    }
    let shape_text = header
        .split("'shape': (")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .ok_or_else(|| format!("no shape: {}", header.trim()))?;
    let shape: Vec<usize> = shape_text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().map_err(|_| format!("bad shape ({shape_text})")))
        .collect::<Result<_, _>>()?;
    let [ny, nx] = shape[..] else {
        return Err(format!("shape ({shape_text}) is not 2-D"));
    };
    let body = &bytes[start + hlen..];
    if body.len() != ny * nx * 8 {
        return Err(format!("{} data bytes for shape ({ny}, {nx}), expected {}", body.len(), ny * nx * 8));
    }
    let data =
        body.chunks_exact(8).map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]])).collect();
    Ok(Array2 { ny, nx, data })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_what_the_record_writes() {
        let mut bytes = Vec::new();
        record::npy::write(&mut bytes, 2, 3, &[0.0, 1.0, 2.0, 3.0, 4.0, 5.5]).unwrap();
        let a = parse(&bytes).unwrap();
        assert_eq!((a.ny, a.nx), (2, 3));
        assert_eq!(a.data, [0.0, 1.0, 2.0, 3.0, 4.0, 5.5]);
    }

    #[test]
    fn truncated_data_is_refused() {
        let mut bytes = Vec::new();
        record::npy::write(&mut bytes, 2, 2, &[1.0; 4]).unwrap();
        bytes.pop();
        assert!(parse(&bytes).unwrap_err().contains("data bytes"));
    }

    #[test]
    fn garbage_is_refused() {
        assert!(parse(b"hello world").is_err());
        assert!(parse(b"").is_err());
    }

    #[test]
    fn wrong_shape_names_the_file() {
        let mut bytes = Vec::new();
        record::npy::write(&mut bytes, 2, 2, &[1.0; 4]).unwrap();
        let path = std::env::temp_dir().join(format!("report-npy-{}.npy", std::process::id()));
        std::fs::write(&path, &bytes).unwrap();
        let err = read(&path, 3, 3).unwrap_err();
        let _ = std::fs::remove_file(&path);
        assert!(matches!(err, ReadError::Npy { .. }));
        assert!(err.to_string().contains("the grid is (3, 3)"), "{err}");
    }
}
