//! Reading and writing `.npy` arrays (NumPy format 1.0–3.0): little-endian float32 or float64,
//! or bool and uint8 (a solid field), C order. The reader works on bytes already read and never trusts the header: the values it
//! allocates are the values the data holds, and no input makes it panic (fuzzed in
//! `crates/loam-app/src/fuzz.rs`). Fields use the command line's layout: shape (X, Y, Z) for
//! densities and (X, Y, Z, 3) for velocities, value at `[x, y, z]`, y up.

use std::io::Write;
use std::path::Path;

use crate::{Error, Result};

/// A float array read from a `.npy` file, converted to f32, in C order.
#[derive(Clone, Debug, PartialEq)]
pub struct NpyArray {
    /// The array's shape.
    pub shape: Vec<usize>,
    /// Values in C order (last index fastest).
    pub data: Vec<f32>,
}

fn bad(path: &Path, what: impl std::fmt::Display) -> Error {
    Error::Npy { path: path.to_path_buf(), problem: what.to_string() }
}

/// Parses `.npy` bytes (`path` only names the source in errors).
pub fn parse_npy(path: &Path, bytes: &[u8]) -> Result<NpyArray> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad(path, "not a .npy file (no NUMPY magic)"));
    }
    let major = bytes[6];
    let (header_len, start) = match major {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
        _ => return Err(bad(path, format!("unsupported .npy version {major}"))),
    };
    let header = bytes.get(start..start + header_len).ok_or_else(|| bad(path, "truncated .npy header"))?;
    let header = std::str::from_utf8(header).map_err(|_| bad(path, "the .npy header is not text"))?;
    let descr = dict_value(header, "descr").ok_or_else(|| bad(path, "the .npy header has no 'descr'"))?;
    let descr = quoted(descr).ok_or_else(|| bad(path, "the .npy header's 'descr' is not a string"))?;
    let fortran = dict_value(header, "fortran_order").ok_or_else(|| bad(path, "the .npy header has no 'fortran_order'"))?;
    if fortran.starts_with("True") {
        return Err(bad(path, "Fortran-order arrays are not supported; save with C order"));
    }
    let shape_text = dict_value(header, "shape").ok_or_else(|| bad(path, "the .npy header has no 'shape'"))?;
    let inner = shape_text.trim_start_matches('(').split(')').next().unwrap_or("");
    let mut shape = Vec::new();
    for part in inner.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        shape.push(part.parse::<usize>().map_err(|_| bad(path, format!("bad shape {shape_text}")))?);
    }
    let count = shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).ok_or_else(|| bad(path, "shape overflows"))?;
    let body = &bytes[start + header_len..];
    let width = match descr {
        "<f4" | "=f4" => 4,
        "<f8" | "=f8" => 8,
        "|b1" | "|u1" | "<u1" | "=u1" => 1,
        other => return Err(bad(path, format!("dtype '{other}' is not supported; use float32, float64, bool or uint8"))),
    };
    // The header may lie: compare its claim with the bytes actually there before allocating,
    // so the array is never larger than the file.
    let needed = count.checked_mul(width).ok_or_else(|| bad(path, format!("shape {shape:?} overflows")))?;
    if body.len() < needed {
        return Err(bad(path, format!("holds {} bytes of data but shape {shape:?} needs {needed}", body.len())));
    }
    let data = if width == 1 {
        body[..count].iter().map(|&b| b as f32).collect()
    } else if width == 4 {
        body[..count * 4].chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
    } else {
        body[..count * 8]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]) as f32)
            .collect()
    };
    Ok(NpyArray { shape, data })
}

fn dict_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let at = header.find(&format!("'{key}'")).or_else(|| header.find(&format!("\"{key}\"")))?;
    let rest = &header[at + key.len() + 2..];
    let rest = rest.trim_start().strip_prefix(':')?.trim_start();
    Some(rest)
}

fn quoted(text: &str) -> Option<&str> {
    let q = text.chars().next().filter(|c| *c == '\'' || *c == '"')?;
    let rest = &text[1..];
    rest.find(q).map(|end| &rest[..end])
}

/// Reads a `.npy` file.
pub fn read_npy(path: &Path) -> Result<NpyArray> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), action: "read", source })?;
    parse_npy(path, &bytes)
}

/// Encodes a float32 C-order array as `.npy` bytes.
pub fn encode_npy(shape: &[usize], data: &[f32]) -> Vec<u8> {
    let mut out = npy_header(shape, "<f4", data.len() * 4);
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Encodes a uint8 C-order array (a solid field: 1 rock, 0 open) as `.npy` bytes.
pub fn encode_npy_u8(shape: &[usize], data: &[u8]) -> Vec<u8> {
    let mut out = npy_header(shape, "|u1", data.len());
    out.extend_from_slice(data);
    out
}

fn npy_header(shape: &[usize], descr: &str, data_bytes: usize) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_text = if dims.len() == 1 { format!("({},)", dims[0]) } else { format!("({})", dims.join(", ")) };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_text}, }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data_bytes);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out
}

/// Writes a float32 array atomically: to a temporary file beside `path`, then renamed, so a
/// failure never leaves a partial output.
pub fn write_npy(path: &Path, shape: &[usize], data: &[f32]) -> Result<()> {
    write_atomic(path, &encode_npy(shape, data))
}

/// Writes bytes to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().ok_or_else(|| bad(path, "not a file name"))?;
    let tmp = dir.join(format!(".{}.tmp{}", name.to_string_lossy(), std::process::id()));
    let result = std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(bytes).and_then(|_| f.sync_all()))
        .and_then(|_| std::fs::rename(&tmp, path));
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::Io { path: path.to_path_buf(), action: "write", source: e });
    }
    Ok(())
}

/// Converts a density array of shape (X, Y, Z) in C order to a field with x fastest.
pub fn density_from_npy(path: &Path, a: &NpyArray) -> Result<([u32; 3], Vec<f32>)> {
    if a.shape.len() != 3 {
        return Err(bad(path, format!("density must have shape (X, Y, Z), not {:?}", a.shape)));
    }
    let size = dims3(path, &a.shape)?;
    let [sx, sy, sz] = size.map(|d| d as usize);
    let mut out = vec![0.0; sx * sy * sz];
    for x in 0..sx {
        for y in 0..sy {
            for z in 0..sz {
                out[x + sx * (y + sy * z)] = a.data[(x * sy + y) * sz + z];
            }
        }
    }
    Ok((size, out))
}

/// Converts a solid array of shape (X, Y, Z), like the density's (`size`), to flags with x
/// fastest: non-zero is rock.
pub fn solid_from_npy(path: &Path, a: &NpyArray, size: [u32; 3]) -> Result<Vec<bool>> {
    let want = size.map(|d| d as usize).to_vec();
    if a.shape != want {
        return Err(bad(path, format!("solid must have shape {want:?} like the density, not {:?}", a.shape)));
    }
    if let Some(v) = a.data.iter().find(|v| !v.is_finite()) {
        return Err(bad(path, format!("solid holds {v}: use 0 for open voxels and non-zero for rock")));
    }
    let [sx, sy, sz] = size.map(|d| d as usize);
    let mut out = vec![false; sx * sy * sz];
    for x in 0..sx {
        for y in 0..sy {
            for z in 0..sz {
                out[x + sx * (y + sy * z)] = a.data[(x * sy + y) * sz + z] != 0.0;
            }
        }
    }
    Ok(out)
}

/// Converts a velocity array of shape (X, Y, Z, 3) to per-voxel vectors with x fastest.
pub fn velocity_from_npy(path: &Path, a: &NpyArray, size: [u32; 3]) -> Result<Vec<[f32; 3]>> {
    let want = [size[0] as usize, size[1] as usize, size[2] as usize, 3];
    if a.shape != want {
        return Err(bad(path, format!("velocity must have shape {want:?} to match the density, not {:?}", a.shape)));
    }
    let [sx, sy, sz] = size.map(|d| d as usize);
    let mut out = vec![[0.0; 3]; sx * sy * sz];
    for x in 0..sx {
        for y in 0..sy {
            for z in 0..sz {
                let i = ((x * sy + y) * sz + z) * 3;
                out[x + sx * (y + sy * z)] = [a.data[i], a.data[i + 1], a.data[i + 2]];
            }
        }
    }
    Ok(out)
}

/// Converts a field with x fastest to C order (X, Y, Z[, C]) for writing.
pub fn field_to_npy<const C: usize>(size: [u32; 3], field: &[[f32; C]]) -> Vec<f32> {
    let [sx, sy, sz] = size.map(|d| d as usize);
    let mut out = vec![0.0; sx * sy * sz * C];
    for x in 0..sx {
        for y in 0..sy {
            for z in 0..sz {
                let src = &field[x + sx * (y + sy * z)];
                let dst = ((x * sy + y) * sz + z) * C;
                out[dst..dst + C].copy_from_slice(src);
            }
        }
    }
    out
}

fn dims3(path: &Path, shape: &[usize]) -> Result<[u32; 3]> {
    let mut size = [0u32; 3];
    for a in 0..3 {
        size[a] = u32::try_from(shape[a]).map_err(|_| bad(path, format!("dimension {} is too large", shape[a])))?;
    }
    crate::state::check_size(size).map_err(|e| bad(path, e))?;
    Ok(size)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_layout() {
        let size = [2u32, 3, 4];
        let field: Vec<[f32; 1]> = (0..24).map(|i| [i as f32]).collect();
        let c_order = field_to_npy(size, &field);
        let bytes = encode_npy(&[2, 3, 4], &c_order);
        let a = parse_npy(Path::new("t.npy"), &bytes).unwrap();
        assert_eq!(a.shape, vec![2, 3, 4]);
        let (s, back) = density_from_npy(Path::new("t.npy"), &a).unwrap();
        assert_eq!(s, size);
        assert_eq!(back, field.iter().map(|v| v[0]).collect::<Vec<_>>());
        // value at [x=1, y=2, z=3] in C order is element (1*3+2)*4+3
        assert_eq!(a.data[(3 + 2) * 4 + 3], field[1 + 2 * (2 + 3 * 3)][0]);
    }

    fn with_dtype(mut b: Vec<u8>, dtype: &[u8; 3]) -> Vec<u8> {
        let at = b.windows(3).position(|w| w == b"<f4").unwrap();
        b[at..at + 3].copy_from_slice(dtype);
        b
    }

    #[test]
    fn rejects_bad_files() {
        let p = Path::new("x.npy");
        assert!(parse_npy(p, b"hello world").unwrap_err().to_string().contains("not a .npy"));
        let b = with_dtype(encode_npy(&[2, 2, 2], &[0.0; 8]), b"<i4");
        let e = parse_npy(p, &b).unwrap_err().to_string();
        assert!(e.contains("dtype '<i4' is not supported"), "{e}");
        let b = with_dtype(encode_npy(&[2, 2, 2], &[0.0; 16]), b"<f8");
        assert_eq!(parse_npy(p, &b).unwrap().data.len(), 8, "float64 accepted");
        let b = encode_npy(&[2, 2, 2], &[0.0; 8]);
        assert!(parse_npy(p, &b[..b.len() - 4]).unwrap_err().to_string().contains("needs"));
    }
}
