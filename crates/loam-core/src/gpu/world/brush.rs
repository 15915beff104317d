//! Brush strokes on a world: pour and dig on the GPU (`loam.brush`).

use super::World;
use crate::stroke::{Moved, Stroke};
use crate::{Error, Result};

impl World {
    /// Records a brush stroke into `encoder`: pours or digs on the GPU (nothing is read back)
    /// and wakes the bricks it changed. The same edit as `cpu::brush::brush`, bit for
    /// bit; [`World::brush_moved`] counts the mass it moved. Rock takes nothing
    /// ([`Stroke::outside_rock`]). Record it between steps. Fails,
    /// recording nothing, when the stroke's box leaves the grid or its amounts do not fill it.
    pub fn encode_brush(&self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder, stroke: &Stroke) -> Result<()> {
        use wgpu::util::DeviceExt;
        let voxels: u64 = stroke.extent.iter().map(|&e| e as u64).product();
        if (0..3).any(|a| stroke.extent[a] == 0 || stroke.origin[a] as u64 + stroke.extent[a] as u64 > self.size[a] as u64) {
            return Err(Error::OutOfRange(format!(
                "brush box at {:?} of {:?} voxels leaves the {:?} grid",
                stroke.origin, stroke.extent, self.size
            )));
        }
        if stroke.amounts.len() as u64 != voxels {
            return Err(Error::FieldLength { field: "brush amounts", got: stroke.amounts.len(), expected: voxels as usize });
        }
        let stroke = &stroke.outside_rock(&self.solid);
        let (m, v) = (self.current.mass, self.current.velocity);
        let stroke_uniforms = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("loam.brush.stroke"),
            contents: bytemuck::bytes_of(&stroke.uniforms()),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let amounts = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("loam.brush.amounts"),
            contents: bytemuck::cast_slice(&stroke.amounts),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let group = self.stroke_group(device, (&stroke_uniforms, &amounts, &self.brush_moved), (m, v, self.bricks.last()))?;
        self.record_stroke(encoder, &group, stroke.origin, stroke.extent);
        Ok(())
    }

    /// The brush kernel's group 0 for a stroke's (uniforms, amounts, counters), reading copies
    /// (m, v) of the state and setting the change flags the step after `last` plans from.
    pub(super) fn stroke_group(&self, device: &wgpu::Device, (stroke, amounts, moved): (&wgpu::Buffer, &wgpu::Buffer, &wgpu::Buffer), (m, v, last): (usize, usize, usize)) -> Result<wgpu::BindGroup> {
        use crate::kernels::Resource::Buffer as B;
        let bricks = &self.bricks;
        let (changed, occupied) = bricks.next_flags_after(last);
        let mut resources = self.resources.state_pair(m, v);
        resources.extend([
            ("stroke", B("stroke", stroke)),
            ("amounts", B("amounts", amounts)),
            ("moved", B("moved", moved)),
            ("changed_next", B("changed", changed)),
            ("bricks", B("bricks", bricks.uniform_buffer())),
            ("occupied", B("occupied", occupied)),
        ]);
        crate::kernels::BRUSH.bind_group(device, &self.pipelines.brush.layout, 0, &resources)
    }

    /// Records one stroke over its box with its `group` (made for the current copies), then
    /// copies the box back so both copies agree there.
    pub(super) fn record_stroke(&self, encoder: &mut wgpu::CommandEncoder, group: &wgpu::BindGroup, origin: [u32; 3], extent: [u32; 3]) {
        let (m, v) = (self.current.mass, self.current.velocity);
        let brush = &self.pipelines.brush;
        let groups = extent.map(|e| e.div_ceil(crate::model::WORKGROUP_EDGE));
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(brush.brush.label), timestamp_writes: None });
            pass.set_pipeline(&brush.brush.pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(groups[0], groups[1], groups[2]);
        }
        // The stroke wrote the box into the other textures; copy it back, so both copies agree
        // there (a brick may sleep on either) and the current ones hold the edit.
        for (from, to) in [(&self.mass[1 - m], &self.mass[m]), (&self.velocity[1 - v], &self.velocity[v])] {
            self.copy_box(encoder, from, to, origin, extent);
        }
    }

    /// Copies voxels `origin..origin + extent` of grid texture `from` into `to`. On GL (2D array
    /// textures) one copy per layer: wgpu-core 30 panics on a copy over layers whose tracked
    /// states differ ("ArrayVec: capacity exceeded", command/transfer.rs).
    pub(super) fn copy_box(&self, encoder: &mut wgpu::CommandEncoder, from: &wgpu::Texture, to: &wgpu::Texture, origin: [u32; 3], extent: [u32; 3]) {
        let at = |texture, z| wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d { x: origin[0], y: origin[1], z },
            aspect: wgpu::TextureAspect::All,
        };
        if self.pipelines.layout() == crate::TextureLayout::Volume {
            let size = wgpu::Extent3d { width: extent[0], height: extent[1], depth_or_array_layers: extent[2] };
            encoder.copy_texture_to_texture(at(from, origin[2]), at(to, origin[2]), size);
        } else {
            let size = wgpu::Extent3d { width: extent[0], height: extent[1], depth_or_array_layers: 1 };
            for z in origin[2]..origin[2] + extent[2] {
                encoder.copy_texture_to_texture(at(from, z), at(to, z), size);
            }
        }
    }

    /// The mass brush strokes moved since the world was made (waits for the GPU).
    pub fn brush_moved(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Moved> {
        crate::gpu::resources::block_on_readback("World::brush_moved", self.brush_moved_async(device, queue))
    }

    /// [`World::brush_moved`] without blocking.
    pub async fn brush_moved_async(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Moved> {
        read_counters(device, queue, &self.brush_moved).await
    }
}

/// Reads a stroke's counters, [poured lo, hi, dug lo, hi].
pub(super) async fn read_counters(device: &wgpu::Device, queue: &wgpu::Queue, counters: &wgpu::Buffer) -> Result<Moved> {
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("loam.brush.readback"),
        size: 16,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.brush.readback") });
    encoder.copy_buffer_to_buffer(counters, 0, &staging, 0, 16);
    queue.submit([encoder.finish()]);
    let w: Vec<u32> = bytemuck::pod_collect_to_vec(&crate::gpu::resources::map_and_read_async(device, &staging).await?);
    let wide = |lo: u32, hi: u32| lo as u64 | (hi as u64) << 32;
    Ok(Moved { poured: wide(w[0], w[1]), dug: wide(w[2], w[3]) })
}

/// The counters of the mass brush strokes moved: [poured lo, hi, dug lo, hi].
pub(super) fn moved_counters(device: &wgpu::Device) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("loam.brush.moved"),
        size: 16,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    })
}
