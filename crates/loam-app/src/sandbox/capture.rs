//! Screenshots and recordings of the window: F12 writes the next frame, panel included, as a
//! PNG named with the time in the current folder; a recording writes numbered PNG frames into a
//! folder of its own, one every N simulation steps (the batches are held at each frame's step
//! until it is drawn, so a recording is the same on a fast machine and a slow one).
//!
//! A video of a recording: `ffmpeg -framerate 30 -i loam-recording-…/frame-%06d.png -pix_fmt yuv420p out.mp4`.

use std::path::{Path, PathBuf};

use loam_core::wgpu;

use crate::error::{AppError, AppResult};

/// The steps between recorded frames the sandbox starts with.
pub const DEFAULT_RECORD_EVERY: u32 = 2;

/// Whether the sandbox records: a recording writes a folder of frames, which a page cannot
/// (screenshots there are downloads).
pub const RECORDS: bool = !cfg!(target_arch = "wasm32");

/// A recording in progress.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// Its folder.
    pub folder: PathBuf,
    /// Steps between frames.
    pub every: u32,
    /// The step the next frame shows.
    pub next_step: u64,
    /// Frames written.
    pub frames: u32,
}

impl Recording {
    /// A recording into a new folder (named with the time) in the current folder, its first
    /// frame at `step`.
    pub fn start(every: u32, step: u64) -> AppResult<Self> {
        let folder = PathBuf::from(format!("loam-recording-{}", stamp()));
        std::fs::create_dir_all(&folder).map_err(|source| AppError::Write { path: folder.clone(), source })?;
        Ok(Self { folder, every: every.max(1), next_step: step, frames: 0 })
    }

    /// Where the next frame goes.
    pub fn next_path(&self) -> PathBuf {
        self.folder.join(format!("frame-{:06}.png", self.frames + 1))
    }

    /// A frame was written: the next is `every` steps later.
    pub fn wrote(&mut self) {
        self.frames += 1;
        self.next_step += u64::from(self.every);
    }
}

/// The current time (UTC) as `YYYYMMDD-HHMMSS`, for file names.
pub fn stamp() -> String {
    // The browser's clock in a page (std's panics on wasm32).
    let secs = web_time::SystemTime::now().duration_since(web_time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rest) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    format!("{y:04}{m:02}{d:02}-{:02}{:02}{:02}", rest / 3600, rest % 3600 / 60, rest % 60)
}

/// The proleptic Gregorian date of a day count from 1970-01-01 (Howard Hinnant's algorithm).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// The screenshot's path: `loam-YYYYMMDD-HHMMSS.png` in the current folder (with a counter when
/// two fall in the same second).
pub fn screenshot_path() -> PathBuf {
    let base = format!("loam-{}", stamp());
    let mut path = PathBuf::from(format!("{base}.png"));
    let mut n = 2;
    while path.exists() {
        path = PathBuf::from(format!("{base}-{n}.png"));
        n += 1;
    }
    path
}

/// A frame's pixels on their way to the host: the copy recorded into the frame's encoder.
pub struct PendingFrame {
    buffer: wgpu::Buffer,
    size: [u32; 2],
    padded_row: u32,
    bgra: bool,
}

/// Records a copy of `texture` (the window's frame, `size` pixels, `format`) into `encoder`.
/// `None` for a format that is not 8-bit RGBA or BGRA.
pub fn copy_frame(device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture, format: wgpu::TextureFormat, size: [u32; 2]) -> Option<PendingFrame> {
    use wgpu::TextureFormat as F;
    let bgra = match format {
        F::Bgra8Unorm | F::Bgra8UnormSrgb => true,
        F::Rgba8Unorm | F::Rgba8UnormSrgb => false,
        _ => return None,
    };
    let [w, h] = size;
    let padded_row = (4 * w).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("loam.sandbox.capture"),
        size: u64::from(padded_row) * u64::from(h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo { texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
        wgpu::TexelCopyBufferInfo { buffer: &buffer, layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded_row), rows_per_image: Some(h) } },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
    );
    Some(PendingFrame { buffer, size, padded_row, bgra })
}

impl PendingFrame {
    /// Waits for the copy (submitted) and writes the frame as a PNG at `path`.
    pub fn write_png(self, device: &wgpu::Device, path: &Path) -> AppResult<()> {
        let bytes = loam_core::gpu::resources::map_and_read(device, &self.buffer)?;
        crate::files::write_atomic(path, &self.png(&bytes)?)
    }

    /// The frame as a PNG, once the copy (submitted) has been read back without blocking (in a
    /// page).
    #[cfg(target_arch = "wasm32")]
    pub async fn png_async(self, device: wgpu::Device) -> AppResult<Vec<u8>> {
        let bytes = loam_core::gpu::resources::map_and_read_async(&device, &self.buffer).await?;
        self.png(&bytes)
    }

    /// The frame's pixels read back (rows padded) as a PNG.
    fn png(&self, bytes: &[u8]) -> AppResult<Vec<u8>> {
        let [w, h] = self.size;
        let mut rgba = Vec::with_capacity((4 * w * h) as usize);
        for row in bytes.chunks_exact(self.padded_row as usize).take(h as usize) {
            for px in row[..(4 * w) as usize].chunks_exact(4) {
                let (r, b) = if self.bgra { (px[2], px[0]) } else { (px[0], px[2]) };
                // The window is opaque: alpha is 255 whatever the compositor left in it.
                rgba.extend_from_slice(&[r, px[1], b, 255]);
            }
        }
        crate::files::encode_png(&rgba, w, h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn days_turn_into_dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(20_805), (2026, 12, 18));
        assert_eq!(stamp().len(), "20261218-143000".len());
    }

    #[test]
    fn a_recording_numbers_its_frames_and_steps_them_evenly() {
        let mut r = Recording { folder: PathBuf::from("rec"), every: 3, next_step: 10, frames: 0 };
        assert_eq!(r.next_path(), PathBuf::from("rec/frame-000001.png"));
        r.wrote();
        r.wrote();
        assert_eq!((r.frames, r.next_step), (2, 16));
        assert_eq!(r.next_path(), PathBuf::from("rec/frame-000003.png"));
    }
}
