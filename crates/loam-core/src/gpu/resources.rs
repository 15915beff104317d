//! GPU resource helpers shared by the simulation, the surface, the renderer, the benchmarks and
//! the sandbox: grid textures in the layout the backend needs, uploads, and readbacks without
//! row padding.

use std::future::Future;
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll, Waker};

use crate::shaders::TextureLayout;
use crate::{Error, Result};

/// Runs a readback to its end: on native by polling the device inside it; in a browser an
/// error naming `what`, since a page cannot wait (nothing of `readback` runs then).
pub(crate) fn block_on_readback<T>(what: &'static str, readback: impl Future<Output = Result<T>>) -> Result<T> {
    #[cfg(not(target_arch = "wasm32"))]
    {
        let _ = what;
        pollster::block_on(readback)
    }
    #[cfg(target_arch = "wasm32")]
    {
        drop(readback);
        Err(Error::WouldBlock(what))
    }
}

/// A grid texture of `size` voxels in `layout` (3D, or a 2D array on GL), usable as a sampled
/// and a storage texture and for copies both ways.
pub fn grid_texture(
    device: &wgpu::Device,
    layout: TextureLayout,
    size: [u32; 3],
    label: &str,
    format: wgpu::TextureFormat,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: layout.texture_extent(size),
        mip_level_count: 1,
        sample_count: 1,
        dimension: layout.dimension(),
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::STORAGE_BINDING
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    })
}

/// Uploads a whole field (x fastest, `texel` bytes per voxel) into a grid texture.
pub fn write_grid_texture(queue: &wgpu::Queue, texture: &wgpu::Texture, size: [u32; 3], bytes: &[u8], texel: u32) {
    queue.write_texture(
        wgpu::TexelCopyTextureInfo { texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
        bytes,
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(size[0] * texel), rows_per_image: Some(size[1]) },
        wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: size[2] },
    );
}

/// Copies a whole 3D texture into host memory, x fastest, without row padding (waits for the GPU;
/// in a browser use [`read_texture_async`]).
pub fn read_texture<T: bytemuck::Pod>(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    size: [u32; 3],
    texel_bytes: u32,
) -> Result<Vec<T>> {
    block_on_readback("read_texture", read_texture_async(device, queue, texture, size, texel_bytes))
}

/// [`read_texture`] without blocking: the copy is submitted when the future is first polled.
pub async fn read_texture_async<T: bytemuck::Pod>(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    size: [u32; 3],
    texel_bytes: u32,
) -> Result<Vec<T>> {
    let row = size[0] * texel_bytes;
    let padded = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let rows = size[1] as u64 * size[2] as u64;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("loam.readback"),
        size: padded as u64 * rows,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.readback") });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo { texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(size[1]) },
        },
        wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: size[2] },
    );
    queue.submit([encoder.finish()]);
    let bytes = map_and_read_async(device, &buffer).await?;
    let mut out = Vec::with_capacity(bytes.len() / padded as usize * row as usize / texel_bytes as usize);
    for chunk in bytes.chunks_exact(padded as usize) {
        out.extend(bytemuck::pod_collect_to_vec::<u8, T>(&chunk[..row as usize]));
    }
    Ok(out)
}

/// Maps a MAP_READ buffer, waits, and copies its bytes out (in a browser use
/// [`map_and_read_async`]).
pub fn map_and_read(device: &wgpu::Device, buffer: &wgpu::Buffer) -> Result<Vec<u8>> {
    block_on_readback("map_and_read", map_and_read_async(device, buffer))
}

/// Maps a MAP_READ buffer and copies its bytes out without blocking: on native the device is
/// polled until the map is done; in a browser the map completes when the page's event loop runs.
pub async fn map_and_read_async(device: &wgpu::Device, buffer: &wgpu::Buffer) -> Result<Vec<u8>> {
    let mapped = Arc::new(Mutex::new(Mapping::default()));
    let done = mapped.clone();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        // The lock is let go before the wake: a waker may poll at once.
        let waker = {
            let mut m = done.lock().unwrap_or_else(|p| p.into_inner());
            m.result = Some(r);
            m.waker.take()
        };
        if let Some(w) = waker {
            w.wake();
        }
    });
    #[cfg(not(target_arch = "wasm32"))]
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(Error::Poll)?;
    #[cfg(target_arch = "wasm32")]
    let _ = device;
    MapDone(mapped).await.map_err(Error::Map)?;
    let data = buffer.get_mapped_range(..).map_err(Error::MapRange)?.to_vec();
    buffer.unmap();
    Ok(data)
}

/// A buffer mapping's outcome, and who waits for it.
#[derive(Default)]
struct Mapping {
    result: Option<std::result::Result<(), wgpu::BufferAsyncError>>,
    waker: Option<Waker>,
}

/// Resolves when the mapping's callback has run.
struct MapDone(Arc<Mutex<Mapping>>);

impl Future for MapDone {
    type Output = std::result::Result<(), wgpu::BufferAsyncError>;

    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        let mut m = self.0.lock().unwrap_or_else(|p| p.into_inner());
        match m.result.take() {
            Some(r) => Poll::Ready(r),
            None => {
                m.waker = Some(cx.waker().clone());
                Poll::Pending
            }
        }
    }
}
