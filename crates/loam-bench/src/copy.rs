//! The roofline: `loam.copy` (shaders/copy.wgsl), a plain copy of mass and velocity over the
//! simulation's own storage, made like a [`loam_core::World`]'s textures.

use loam_core::gpu::pipelines::{MASS_FORMAT, VELOCITY_FORMAT};
use loam_core::gpu::resources::{grid_texture, write_grid_texture};
use loam_core::kernels::{EntryPoint, KernelDef};
use loam_core::model::WORKGROUP_EDGE;
use loam_core::TextureLayout;
use loam_core::{Error, GpuTimer, Result, State};

use crate::bytes::{mass_bytes, velocity_bytes};

/// WGSL of `loam.copy` (before the preludes and rewrite).
pub const COPY: &str = include_str!("../../../shaders/copy.wgsl");

/// `loam.copy` in the form of loam-core's kernel registry: the state bindings of `loam.advect`.
pub const COPY_KERNEL: KernelDef = KernelDef {
    label: "loam.copy",
    parts: &[COPY],
    entry_points: &[EntryPoint { name: "copy", label: "loam.copy", workgroup: [WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE], groups: 1 }],
    overrides: &[],
    groups: &[loam_core::kernels::STATE_PAIR],
};

/// The full WGSL source of the copy kernel for `layout`.
pub fn copy_source(layout: TextureLayout) -> String {
    COPY_KERNEL.source(layout)
}

/// The copy pipeline for one device.
#[derive(Debug)]
pub struct CopyKernel {
    layout: TextureLayout,
    group_layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
}

impl CopyKernel {
    /// Compiles `loam.copy` for `device` in the layout the simulation uses there.
    pub fn new(device: &wgpu::Device, layout: TextureLayout) -> Self {
        let layouts = COPY_KERNEL.bind_group_layouts(device, layout);
        let pipeline = COPY_KERNEL.pipeline(device, &COPY_KERNEL.module(device, layout), &layouts, "copy", &[]).pipeline;
        let group_layout = layouts.into_iter().next().expect("one group");
        Self { layout, group_layout, pipeline }
    }
}

/// Two pairs of mass + velocity textures, made like a [`loam_core::World`]'s, that the copy
/// ping-pongs.
#[derive(Debug)]
pub struct CopyGrid {
    size: [u32; 3],
    _textures: Vec<wgpu::Texture>,
    _uniforms: wgpu::Buffer,
    groups: [wgpu::BindGroup; 2],
    current: usize,
}

impl CopyGrid {
    /// Textures of `size` voxels for `kernel`, filled from `state` when given (else zero).
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, kernel: &CopyKernel, size: [u32; 3], state: Option<&State>) -> Result<Self> {
        loam_core::state::check_size(size)?;
        let texture = |label, format| grid_texture(device, kernel.layout, size, label, format);
        let textures = vec![
            texture("loam.copy.mass.0", MASS_FORMAT),
            texture("loam.copy.velocity.0", VELOCITY_FORMAT),
            texture("loam.copy.mass.1", MASS_FORMAT),
            texture("loam.copy.velocity.1", VELOCITY_FORMAT),
        ];
        if let Some(s) = state {
            if s.size() != size {
                return Err(Error::SizeMismatch { got: s.size(), expected: size });
            }
            let write = |t: &wgpu::Texture, bytes: &[u8], texel: u64| write_grid_texture(queue, t, size, bytes, texel as u32);
            write(&textures[0], bytemuck::cast_slice(&s.mass), mass_bytes());
            write(&textures[1], bytemuck::cast_slice(&s.velocity), velocity_bytes());
        }
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loam.copy.uniforms"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        queue.write_buffer(&uniforms, 0, bytemuck::cast_slice(&[size[0], size[1], size[2], 0]));
        let dim = Some(kernel.layout.view_dimension());
        let views: Vec<wgpu::TextureView> =
            textures.iter().map(|t| t.create_view(&wgpu::TextureViewDescriptor { dimension: dim, ..Default::default() })).collect();
        let view = |i: usize| wgpu::BindingResource::TextureView(&views[i]);
        let group = |from: usize, to: usize| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("loam.copy.group"),
                layout: &kernel.group_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: view(2 * from) },
                    wgpu::BindGroupEntry { binding: 2, resource: view(2 * from + 1) },
                    wgpu::BindGroupEntry { binding: 3, resource: view(2 * to) },
                    wgpu::BindGroupEntry { binding: 4, resource: view(2 * to + 1) },
                ],
            })
        };
        let groups = [group(0, 1), group(1, 0)];
        Ok(Self { size, _textures: textures, _uniforms: uniforms, groups, current: 0 })
    }

    /// Records one copy (one compute pass labelled `loam.copy`), timed into `timer` when given.
    pub fn encode(&mut self, kernel: &CopyKernel, encoder: &mut wgpu::CommandEncoder, timer: Option<&mut GpuTimer>) {
        let timestamp_writes = timer.and_then(|t| t.pass_writes("loam.copy"));
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("loam.copy"), timestamp_writes });
        pass.set_pipeline(&kernel.pipeline);
        pass.set_bind_group(0, &self.groups[self.current], &[]);
        let g = self.size.map(|d| d.div_ceil(WORKGROUP_EDGE));
        pass.dispatch_workgroups(g[0], g[1], g[2]);
        drop(pass);
        self.current = 1 - self.current;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn copy_shader_validates_in_both_layouts() {
        for layout in [TextureLayout::Volume, TextureLayout::Layers] {
            let src = copy_source(layout);
            let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{layout:?}: {}", e.emit_to_string(&src)));
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
                .validate(&module)
                .unwrap_or_else(|e| panic!("{layout:?}: {e:?}"));
            assert!(module.entry_points.iter().any(|e| e.name == "copy" && e.workgroup_size == [WORKGROUP_EDGE; 3]));
        }
    }
}
