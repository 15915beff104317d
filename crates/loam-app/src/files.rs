//! Reading inputs and writing outputs with typed errors: an input that cannot be read is bad
//! input (exit 2) with its I/O error as source; an output is written through a temporary file
//! and a rename, so a failure never leaves a partial file.

use std::io::Write as _;
use std::path::Path;

use loam_core::npy::{self, NpyArray};

use crate::error::{AppError, AppResult};

/// Reads and parses a `.npy` file.
pub fn read_npy(path: &Path) -> AppResult<NpyArray> {
    let bytes = std::fs::read(path).map_err(|source| AppError::Read { path: path.into(), source })?;
    Ok(npy::parse_npy(path, &bytes)?)
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> AppResult<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    if name.is_empty() {
        return Err(AppError::input(format!("{}: not a file name", path.display())));
    }
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(bytes).and_then(|_| f.sync_all()))
        .and_then(|_| std::fs::rename(&tmp, path));
    result.map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        AppError::Write { path: path.into(), source }
    })
}

/// Encodes RGBA8 rows (top first) as a PNG.
pub fn encode_png(rgba: &[u8], width: u32, height: u32) -> AppResult<Vec<u8>> {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, width, height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut writer = enc.write_header()?;
        writer.write_image_data(rgba)?;
        writer.finish()?;
    }
    Ok(bytes)
}
