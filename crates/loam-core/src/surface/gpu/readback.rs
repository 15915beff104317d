//! Reading a [`Surface`]'s results back: the counts of the last extraction (blocking, or
//! polled without blocking by [`Surface::poll_counts`]), growing the buffers when they
//! overflowed, the mesh and the indirect draw arguments.

use std::sync::atomic::Ordering;
use std::sync::Mutex;

use super::{Surface, VERTEX_BYTES};
use crate::gpu::resources::{block_on_readback, map_and_read, map_and_read_async};
use crate::surface::Mesh;
use crate::{Error, Result};

/// What the last extraction needed, read back from the GPU.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct SurfaceCounts {
    /// Cells that hold surface.
    pub active_cells: u32,
    /// Entries the active-cell list holds.
    pub active_capacity: u32,
    /// Triangles the surface needed (a lower bound when the active list overflowed).
    pub triangles: u32,
    /// Triangles the vertex buffer holds.
    pub triangle_capacity: u32,
    /// Triangles the indirect draw covers: min(triangles, triangle_capacity).
    pub drawn_triangles: u32,
    /// Cells examined: (X + 1)(Y + 1)(Z + 1).
    pub cells: u64,
}

impl SurfaceCounts {
    /// True when something did not fit: the mesh is incomplete.
    pub fn overflowed(&self) -> bool {
        self.active_cells > self.active_capacity || self.triangles > self.triangle_capacity
    }

    /// Fraction of cells that held surface.
    pub fn active_fraction(&self) -> f64 {
        self.active_cells as f64 / self.cells.max(1) as f64
    }
}

/// State of the non-blocking counts readback.
#[derive(Debug)]
pub(super) struct Poll {
    buffer: wgpu::Buffer,
    /// None: idle; Some(None): copy submitted, map pending; Some(Some(ok)): map finished.
    state: std::sync::Arc<Mutex<Option<Option<bool>>>>,
    /// The buffers' generation when the pending copy was recorded.
    generation: std::sync::atomic::AtomicU64,
}

impl Poll {
    /// Idle, with its own 24-byte mappable buffer.
    pub(super) fn new(device: &wgpu::Device) -> Self {
        Poll {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("loam.surface.poll_readback"),
                size: 24,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            state: Default::default(),
            generation: Default::default(),
        }
    }
}

impl Surface {
    /// The counts from the words read back: counters (active cells, triangles), then the
    /// draw arguments (vertex count first).
    fn counts_from(&self, words: &[u32]) -> SurfaceCounts {
        SurfaceCounts {
            active_cells: words[0],
            active_capacity: self.buffers.active_capacity,
            triangles: words[1],
            triangle_capacity: self.buffers.triangle_capacity,
            drawn_triangles: words[2] / 3,
            cells: self.cells,
        }
    }

    /// Waits for the GPU and reads what the last extraction needed (in a browser use
    /// [`Surface::read_counts_async`]).
    pub fn read_counts(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<SurfaceCounts> {
        block_on_readback("Surface::read_counts", self.read_counts_async(device, queue))
    }

    /// [`Surface::read_counts`] without blocking.
    pub async fn read_counts_async(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<SurfaceCounts> {
        if !self.extracted.load(Ordering::Relaxed) {
            return Err(Error::OutOfRange("the surface has not been extracted since its buffers were made".into()));
        }
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.surface.read_counts") });
        encoder.copy_buffer_to_buffer(&self.counters, 0, &self.readback, 0, 8);
        encoder.copy_buffer_to_buffer(&self.draw, 0, &self.readback, 8, 16);
        queue.submit([encoder.finish()]);
        let bytes = map_and_read_async(device, &self.readback).await?;
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes);
        Ok(self.counts_from(&words))
    }

    /// Waits for the GPU and returns the triangles the last extraction needed (compare with
    /// [`Surface::triangle_capacity`]).
    pub fn read_needed(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<u32> {
        Ok(self.read_counts(device, queue)?.triangles)
    }

    /// Reads the counts of the last extraction (blocking) and, when it overflowed, grows the
    /// buffers (see [`Surface::grow_for`]). Returns true when it grew them: the buffers are new
    /// and empty, so extract again (and re-fetch [`Surface::vertex_buffer`]) before drawing.
    pub fn ensure_capacity(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<bool> {
        let counts = self.read_counts(device, queue)?;
        self.grow_for(device, &counts)
    }

    /// Grows the buffers when `counts` overflowed them, to a quarter more than was needed.
    /// Returns true when it grew them (new, empty buffers: extract again before drawing).
    pub fn grow_for(&mut self, device: &wgpu::Device, counts: &SurfaceCounts) -> Result<bool> {
        // Compared with the current capacities, so counts read before an earlier growth are
        // harmless.
        if counts.active_cells <= self.active_capacity() && counts.triangles <= self.triangle_capacity() {
            return Ok(false);
        }
        let grow = |n: u32| n.saturating_add(n / 4).saturating_add(64);
        self.reserve(device, grow(counts.active_cells), grow(counts.triangles))?;
        Ok(true)
    }

    /// The non-blocking check, for a renderer that must never wait on the GPU: call it once a
    /// frame after submitting the frame's extraction. When no readback is in flight it records a
    /// copy of the counters (of the extraction submitted last) and starts mapping it; once that
    /// map has finished, a later call returns those counts (then starts the next copy). It never
    /// blocks (it polls the device without waiting). Counts from before the buffers were replaced
    /// are dropped. Pass `Some` counts to [`Surface::grow_for`].
    pub fn poll_counts(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Option<SurfaceCounts> {
        let _ = device.poll(wgpu::PollType::Poll);
        let ready = {
            let state = self.poll.state.lock().unwrap_or_else(|p| p.into_inner());
            match *state {
                Some(None) => return None,
                Some(Some(ok)) => Some(ok),
                None => None,
            }
        };
        let mut out = None;
        if let Some(ok) = ready {
            if ok {
                let words: Option<Vec<u32>> =
                    self.poll.buffer.get_mapped_range(..).ok().map(|view| bytemuck::pod_collect_to_vec(&view));
                self.poll.buffer.unmap();
                if let Some(w) = words.filter(|_| self.poll.generation.load(Ordering::Relaxed) == self.generation) {
                    out = Some(self.counts_from(&w));
                }
            }
            *self.poll.state.lock().unwrap_or_else(|p| p.into_inner()) = None;
        }
        if !self.extracted.load(Ordering::Relaxed) {
            return out;
        }
        // Start the next readback.
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.surface.poll_counts") });
        encoder.copy_buffer_to_buffer(&self.counters, 0, &self.poll.buffer, 0, 8);
        encoder.copy_buffer_to_buffer(&self.draw, 0, &self.poll.buffer, 8, 16);
        queue.submit([encoder.finish()]);
        self.poll.generation.store(self.generation, Ordering::Relaxed);
        *self.poll.state.lock().unwrap_or_else(|p| p.into_inner()) = Some(None);
        let state = self.poll.state.clone();
        self.poll.buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            *state.lock().unwrap_or_else(|p| p.into_inner()) = Some(Some(r.is_ok()));
        });
        let _ = device.poll(wgpu::PollType::Poll);
        out
    }

    /// Waits for the GPU and reads the last extraction's triangles. Fails when it overflowed
    /// (the mesh would be incomplete).
    pub fn read_mesh(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Mesh> {
        block_on_readback("Surface::read_mesh", self.read_mesh_async(device, queue))
    }

    /// [`Surface::read_mesh`] without blocking (what a browser page can do).
    pub async fn read_mesh_async(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Mesh> {
        let counts = self.read_counts_async(device, queue).await?;
        if counts.overflowed() {
            return Err(Error::OutOfRange(format!(
                "the surface needed {} active cells and {} triangles but holds {} and {}: call ensure_capacity or \
                 extract_checked",
                counts.active_cells, counts.triangles, counts.active_capacity, counts.triangle_capacity
            )));
        }
        let bytes = counts.triangles as u64 * 3 * VERTEX_BYTES;
        if bytes == 0 {
            return Ok(Mesh::default());
        }
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loam.surface.mesh_readback"),
            size: bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.surface.read_mesh") });
        encoder.copy_buffer_to_buffer(&self.buffers.vertices, 0, &staging, 0, bytes);
        queue.submit([encoder.finish()]);
        let data = map_and_read_async(device, &staging).await?;
        Ok(Mesh { vertices: bytemuck::pod_collect_to_vec(&data) })
    }

    /// Reads the indirect draw arguments (for tests: they must match the counts).
    pub fn read_draw_args(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<wgpu::util::DrawIndirectArgs> {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.surface.read_draw") });
        encoder.copy_buffer_to_buffer(&self.draw, 0, &self.readback, 8, 16);
        queue.submit([encoder.finish()]);
        let bytes = map_and_read(device, &self.readback)?;
        Ok(bytemuck::pod_read_unaligned(&bytes[8..24]))
    }}
