//! Readbacks of a world's brick lists, for statistics and tests (stepping reads nothing back).

use super::World;
use crate::Result;

impl World {
    /// The bricks the last submitted step ran on, by id (x fastest), in increasing order; waits
    /// for the GPU. For statistics and tests: stepping never reads anything back.
    pub fn active_bricks(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Vec<u32>> {
        self.read_list(device, queue, &self.bricks.active_list.list)
    }

    /// The bricks the last submitted step's scattering advection took sources from: those
    /// holding sand among the active bricks and the ones within K of them, by id, in increasing
    /// order; waits for the GPU.
    pub fn source_bricks(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Vec<u32>> {
        self.read_list(device, queue, &self.bricks.source_list.list)
    }

    /// Records a copy of the number of bricks the last recorded step ran on (one u32) into
    /// `dst` at `offset` (a COPY_DST buffer). Zero means the world is asleep: every later step
    /// leaves the state as it is until an edit (`set_state`, `wake_box`, a brush stroke) or
    /// `set_params` wakes it, so a caller that reads it back may stop stepping until then.
    pub fn encode_copy_active_count(&self, encoder: &mut wgpu::CommandEncoder, dst: &wgpu::Buffer, offset: u64) {
        encoder.copy_buffer_to_buffer(&self.bricks.active_list.list, 0, dst, offset, 4);
    }

    /// [`World::active_bricks`] without blocking: the copy is submitted now, and the future
    /// (which borrows nothing) maps it.
    pub fn active_bricks_async(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> impl std::future::Future<Output = Result<Vec<u32>>> + 'static {
        let staging = self.copy_list(device, queue, &self.bricks.active_list.list);
        let (device, grid) = (device.clone(), self.bricks.uniforms.grid);
        async move { list_of(&crate::gpu::resources::map_and_read_async(&device, &staging).await?, grid) }
    }

    fn read_list(&self, device: &wgpu::Device, queue: &wgpu::Queue, list: &wgpu::Buffer) -> Result<Vec<u32>> {
        let staging = self.copy_list(device, queue, list);
        list_of(&crate::gpu::resources::map_and_read(device, &staging)?, self.bricks.uniforms.grid)
    }

    /// Submits a copy of a brick list (its count, then packed ids) into a new readback buffer.
    fn copy_list(&self, device: &wgpu::Device, queue: &wgpu::Queue, list: &wgpu::Buffer) -> wgpu::Buffer {
        let bytes = (self.bricks.uniforms.total as u64 + 1) * 4;
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loam.bricks.readback"),
            size: bytes,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.bricks.readback") });
        encoder.copy_buffer_to_buffer(list, 0, &staging, 0, bytes);
        queue.submit([encoder.finish()]);
        staging
    }
}

/// The brick ids of a list read back (its count, then ids packed in a grid of `grid` bricks),
/// in increasing order.
fn list_of(bytes: &[u8], grid: [u32; 3]) -> Result<Vec<u32>> {
    let words: Vec<u32> = bytemuck::pod_collect_to_vec(bytes);
    let count = (words[0] as usize).min(words.len() - 1);
    let mut ids: Vec<u32> = words[1..=count].iter().map(|&p| crate::tiling::unpack_brick_id(p, grid)).collect();
    ids.sort_unstable();
    Ok(ids)
}
