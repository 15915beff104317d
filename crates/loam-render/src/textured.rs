//! What the renderer draws from textures the host fills: the cross-section's image on its plane
//! and the speed volume the sand's surface can be coloured by (each with its pipeline, made
//! the first time it is given).

use crate::pipelines::{render_pipeline, PipelineSpec, SURFACE};
use crate::{Renderer, RenderError, Result};

/// A texture the host fills (the cross-section's image, the speed volume) and the pipeline that
/// draws with it (its group 1).
#[derive(Debug)]
pub(crate) struct Textured {
    pub(crate) texture: wgpu::Texture,
    pub(crate) group: wgpu::BindGroup,
    pub(crate) pipeline: wgpu::RenderPipeline,
}

impl Renderer {
    /// Sets the cross-section's image: `size` texels (columns along the first of
    /// [`Section::image_axes`], rows along the second, row 0 at the lowest coordinate), sRGB
    /// RGBA; a texel with alpha below half is see-through. Drawn on the plane of
    /// [`Frame::section`] while it is set.
    pub fn set_section_image(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, size: [u32; 2], rgba: &[u8]) -> Result<()> {
        if size.contains(&0) || rgba.len() != 4 * size[0] as usize * size[1] as usize {
            return Err(RenderError::BadMesh(format!("a section image of {}x{} needs {} bytes, got {}", size[0], size[1], 4 * size[0] as usize * size[1] as usize, rgba.len())));
        }
        let extent = wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 };
        if self.section.as_ref().is_none_or(|s| s.texture.size() != extent) {
            let spec = PipelineSpec { label: "loam.render.section", vs: "section_vs", fs: "section_fs", buffers: &[], topology: wgpu::PrimitiveTopology::TriangleList, depth_write: true };
            self.section = Some(self.textured(device, extent, wgpu::TextureDimension::D2, wgpu::TextureFormat::Rgba8UnormSrgb, spec)?);
        }
        write_texels(queue, &self.section.as_ref().expect("made above").texture, rgba, 4);
        Ok(())
    }

    /// Sets the speed per voxel the surface is coloured by when [`Frame::colour_by_speed`]:
    /// one byte a voxel of a grid of `size` (x fastest), 0 at rest to 255 at the top of the
    /// ramp. A surface point takes the speed of the voxel its position rounds to, so the host
    /// gives the empty voxels beside sand the speed of that sand.
    pub fn set_speed_volume(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, size: [u32; 3], speed: &[u8]) -> Result<()> {
        if size.contains(&0) || speed.len() != size.iter().map(|&s| s as usize).product::<usize>() {
            return Err(RenderError::BadMesh(format!("a speed volume of {size:?} needs a byte a voxel, got {}", speed.len())));
        }
        let extent = wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: size[2] };
        if self.speed.as_ref().is_none_or(|s| s.texture.size() != extent) {
            let spec = PipelineSpec { label: "loam.render.surface_speed", fs: "surface_speed_fs", ..SURFACE };
            self.speed = Some(self.textured(device, extent, wgpu::TextureDimension::D3, wgpu::TextureFormat::R8Unorm, spec)?);
        }
        write_texels(queue, &self.speed.as_ref().expect("made above").texture, speed, 1);
        Ok(())
    }

    /// A texture of `extent` the fragment shader reads (group 1, binding 0) and the pipeline
    /// `spec` that reads it.
    fn textured(&self, device: &wgpu::Device, extent: wgpu::Extent3d, dimension: wgpu::TextureDimension, format: wgpu::TextureFormat, spec: PipelineSpec) -> Result<Textured> {
        let scope = crate::ValidationScope::push(device);
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some(spec.label),
            size: extent,
            mip_level_count: 1,
            sample_count: 1,
            dimension,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let view_dimension = match dimension {
            wgpu::TextureDimension::D3 => wgpu::TextureViewDimension::D3,
            _ => wgpu::TextureViewDimension::D2,
        };
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(spec.label),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture { sample_type: wgpu::TextureSampleType::Float { filterable: false }, view_dimension, multisampled: false },
                count: None,
            }],
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(spec.label),
            layout: &texture_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&texture.create_view(&Default::default())) }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(spec.label),
            bind_group_layouts: &[Some(&self.frame_layout), Some(&texture_layout)],
            immediate_size: 0,
        });
        let pipeline = render_pipeline(device, &layout, &self.module, self.target_format, spec);
        if let Some(e) = scope.pop() {
            return Err(RenderError::Validation(e.to_string()));
        }
        Ok(Textured { texture, group, pipeline })
    }
}

/// Writes a whole texture of `texel_bytes` texels, x fastest, then y, then layers.
fn write_texels(queue: &wgpu::Queue, texture: &wgpu::Texture, bytes: &[u8], texel_bytes: u32) {
    let extent = texture.size();
    queue.write_texture(
        wgpu::TexelCopyTextureInfo { texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
        bytes,
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(texel_bytes * extent.width), rows_per_image: Some(extent.height) },
        extent,
    );
}
