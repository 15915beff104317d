//! # loam-render
//!
//! Draws Loam's soil surface: a triangle mesh in the surface contract's format (see [`Vertex`])
//! straight from GPU buffers with `draw_indirect`, so a surface extracted on the GPU is drawn
//! without any readback. The soil is coloured by altitude (dark ochre at the floor to pale sand
//! at the top of the grid) and lit Lambert + ambient from its normals, over a ground grid at
//! y = -0.5, the domain's bounding box and a sky gradient. Rock, when a world has any, is a
//! second mesh in the same format (static: meshed once on the host, [`GpuMesh::rock`]) drawn in
//! the same pass and depth buffer in a colour of its own ([`Frame::rock`]), lit alike.
//!
//! The renderer takes the host's device and queue and records into the host's encoder; it
//! renders into any colour view of the format it was made for (a window's surface texture, an
//! offscreen texture) and owns its depth buffer, resized to the target as needed. It does not
//! need the simulation: any vertex + indirect buffer pair in the contract format will do.
//!
//! ```no_run
//! use loam_render::{cpu_surface, Frame, GpuMesh, OffscreenTarget, OrbitCamera, Renderer};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let gpu = loam_core::create_device_from_env()?;
//! let (device, queue) = (&gpu.device, &gpu.queue);
//! let size = [16, 16, 16];
//! let density: Vec<f32> = (0..16 * 16 * 16).map(|i| if (i / 16) % 16 < 4 { 1.0 } else { 0.0 }).collect();
//! let mesh = GpuMesh::from_vertices(device, queue, &cpu_surface(size, &density, 0.5));
//! let target = OffscreenTarget::new(device, [640, 400]);
//! let mut renderer = Renderer::new(device, OffscreenTarget::FORMAT)?;
//! let frame = Frame::new(size, OrbitCamera::framing(size));
//! let mut encoder = device.create_command_encoder(&Default::default());
//! renderer.render(device, queue, &mut encoder, target.view(), target.size(), &frame, Some(mesh.buffers()), &[])?;
//! queue.submit([encoder.finish()]);
//! let rgba = target.read_rgba(device, queue)?; // 640 * 400 * 4 bytes, rows top to bottom
//! # Ok(()) }
//! ```

mod camera;
mod mesh;
mod offscreen;
mod pipelines;
mod textured;

use textured::Textured;

pub use camera::{OrbitCamera, MAX_PITCH};
pub use mesh::{cpu_surface, GpuMesh, MeshBuffers, Vertex};
pub use offscreen::OffscreenTarget;
pub use wgpu;

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use pipelines::{frame_binding, render_pipeline, PipelineSpec, SURFACE};

/// The renderer's WGSL source (`shaders/render.wgsl`).
pub const SHADER: &str = include_str!("../../../shaders/render.wgsl");

/// The rock's default colour (linear RGB): a grey-brown, darker and far less saturated than
/// any colour of the sand's ramp.
pub const ROCK_COLOUR: Vec3 = Vec3::new(0.20, 0.17, 0.14);

/// Format of the renderer's depth buffer.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Errors of the renderer.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The target size has a zero side or exceeds the device's 2D texture limit.
    #[error("render target {width}x{height} is empty or larger than the device allows ({limit})")]
    BadTargetSize {
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
        /// The device's `max_texture_dimension_2d`.
        limit: u32,
    },
    /// The grid size has a zero side.
    #[error("grid size {0:?} has a zero side")]
    EmptyGrid([u32; 3]),
    /// The mesh's indirect offset is not a multiple of 4, or its buffers are too small.
    #[error("mesh buffers: {0}")]
    BadMesh(String),
    /// wgpu reported a validation error while creating the pipelines.
    #[error("wgpu validation: {0}")]
    Validation(String),
    /// Reading a frame back failed.
    #[error("frame readback failed: {0}")]
    Readback(String),
}

/// Result with [`RenderError`].
pub type Result<T> = std::result::Result<T, RenderError>;

/// What to draw in one frame besides the mesh: the grid, the camera and the look.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Grid size in voxels; the domain spans [-0.5, size - 0.5] on each axis.
    pub grid_size: [u32; 3],
    /// The camera.
    pub camera: OrbitCamera,
    /// Direction towards the light (normalised when used).
    pub light_dir: Vec3,
    /// Sand colour at the floor (linear RGB).
    pub sand_low: Vec3,
    /// Sand colour at the top of the grid (linear RGB).
    pub sand_high: Vec3,
    /// Sky colour at the horizon (linear RGB).
    pub sky_horizon: Vec3,
    /// Sky colour at the zenith (linear RGB).
    pub sky_zenith: Vec3,
    /// Rock colour (linear RGB): one colour, not the sand's altitude ramp.
    pub rock: Vec3,
    /// Ambient light, 0..1.
    pub ambient: f32,
    /// Diffuse (Lambert) light, 0..1.
    pub diffuse: f32,
    /// Draw the ground plane with its grid.
    pub ground: bool,
    /// Draw the domain's bounding box.
    pub bounding_box: bool,
    /// A cross-section: the surfaces beyond the plane are cut away and the plane shows the
    /// image given to [`Renderer::set_section_image`].
    pub section: Option<Section>,
    /// Colour the sand's surface by the speed given to [`Renderer::set_speed_volume`] rather
    /// than by altitude (while a volume is set).
    pub colour_by_speed: bool,
}

/// A cross-section's plane: across `axis` (0 x, 1 y, 2 z) through the voxel centres at `at`.
/// Everything with a larger coordinate along the axis is cut away.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Section {
    /// The axis the plane is across.
    pub axis: usize,
    /// The plane's coordinate (voxel centres are at integers).
    pub at: f32,
}

impl Section {
    /// The grid axes along the section image's columns and rows: (z, y) across x, (x, z)
    /// across y, (x, y) across z.
    pub fn image_axes(axis: usize) -> [usize; 2] {
        match axis {
            0 => [2, 1],
            1 => [0, 2],
            _ => [0, 1],
        }
    }
}

impl Frame {
    /// The default look for a grid of `size` seen by `camera`.
    pub fn new(grid_size: [u32; 3], camera: OrbitCamera) -> Self {
        Self {
            grid_size,
            camera,
            light_dir: Vec3::new(0.35, 1.0, 0.55),
            sand_low: Vec3::new(0.20, 0.085, 0.02),
            sand_high: Vec3::new(0.95, 0.80, 0.52),
            sky_horizon: Vec3::new(0.62, 0.70, 0.80),
            sky_zenith: Vec3::new(0.16, 0.30, 0.58),
            rock: ROCK_COLOUR,
            ambient: 0.42,
            diffuse: 0.65,
            ground: true,
            bounding_box: true,
            section: None,
            colour_by_speed: false,
        }
    }
}

/// The uniform block of `render.wgsl` (`struct Frame`).
#[repr(C)]
#[derive(Copy, Clone, Debug, Pod, Zeroable)]
pub struct FrameUniforms {
    /// World to clip.
    pub view_proj: [[f32; 4]; 4],
    /// Clip to world.
    pub inv_view_proj: [[f32; 4]; 4],
    /// Camera position, w unused.
    pub eye: [f32; 4],
    /// Unit direction towards the light, w unused.
    pub light_dir: [f32; 4],
    /// Grid size, w: ground margin in voxels.
    pub grid: [f32; 4],
    /// Sand colour at the floor.
    pub sand_low: [f32; 4],
    /// Sand colour at the top.
    pub sand_high: [f32; 4],
    /// Sky at the horizon.
    pub sky_horizon: [f32; 4],
    /// Sky at the zenith.
    pub sky_zenith: [f32; 4],
    /// Rock colour.
    pub rock: [f32; 4],
    /// Ambient, diffuse, grid lines on/off, unused.
    pub shading: [f32; 4],
    /// The cross-section: x its axis (−1: none), y its coordinate.
    pub section: [f32; 4],
}

impl FrameUniforms {
    /// The uniforms for `frame` on a target of `width` x `height` pixels.
    pub fn new(frame: &Frame, width: u32, height: u32) -> Self {
        let aspect = width as f32 / height.max(1) as f32;
        let vp = frame.camera.view_proj(aspect);
        let s = frame.grid_size.map(|d| d as f32);
        let margin = s[0].max(s[2]) * 0.75;
        let v4 = |v: Vec3, w: f32| [v.x, v.y, v.z, w];
        Self {
            view_proj: vp.to_cols_array_2d(),
            inv_view_proj: vp.inverse().to_cols_array_2d(),
            eye: v4(frame.camera.eye(), 1.0),
            light_dir: v4(frame.light_dir.normalize_or(Vec3::Y), 0.0),
            grid: [s[0], s[1], s[2], margin],
            sand_low: v4(frame.sand_low, 1.0),
            sand_high: v4(frame.sand_high, 1.0),
            sky_horizon: v4(frame.sky_horizon, 1.0),
            sky_zenith: v4(frame.sky_zenith, 1.0),
            rock: v4(frame.rock, 1.0),
            shading: [frame.ambient, frame.diffuse, 1.0, 0.0],
            section: frame.section.map_or([-1.0, 0.0, 0.0, 0.0], |s| [s.axis as f32, s.at, 0.0, 0.0]),
        }
    }
}

/// Draws frames into colour views of one format. Pipelines are made once; the depth buffer is
/// remade when the target size changes.
#[derive(Debug)]
pub struct Renderer {
    target_format: wgpu::TextureFormat,
    uniforms: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    sky: wgpu::RenderPipeline,
    ground: wgpu::RenderPipeline,
    bounding_box: wgpu::RenderPipeline,
    surface: wgpu::RenderPipeline,
    /// The rock's pipeline, compiled the first time a frame has rock (none without it).
    rock: Option<wgpu::RenderPipeline>,
    /// What the rock's pipeline is compiled from, kept until then.
    module: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    depth: Option<(wgpu::TextureView, [u32; 2])>,
    /// The cross-section's image and its pipeline, made when first given.
    section: Option<Textured>,
    /// The speed per voxel the surface can be coloured by, and its pipeline, made when first given.
    speed: Option<Textured>,
    frame_layout: wgpu::BindGroupLayout,
}


impl Renderer {
    /// Compiles the pipelines for colour targets of `target_format` on `device`.
    pub fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat) -> Result<Self> {
        let scope = ValidationScope::push(device);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("loam.render.shader"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let (bind_group_layout, uniforms, bind_group) = frame_binding(device);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("loam.render.layout"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let pipeline = |spec| render_pipeline(device, &layout, &module, target_format, spec);
        use wgpu::PrimitiveTopology::{LineList, TriangleList};
        let sky = pipeline(PipelineSpec { label: "loam.render.sky", vs: "sky_vs", fs: "sky_fs", buffers: &[], topology: TriangleList, depth_write: false });
        let ground =
            pipeline(PipelineSpec { label: "loam.render.ground", vs: "ground_vs", fs: "ground_fs", buffers: &[], topology: TriangleList, depth_write: true });
        let bounding_box = pipeline(PipelineSpec { label: "loam.render.box", vs: "box_vs", fs: "box_fs", buffers: &[], topology: LineList, depth_write: false });
        let surface = pipeline(SURFACE);
        if let Some(e) = scope.pop() {
            return Err(RenderError::Validation(e.to_string()));
        }
        Ok(Self { target_format, uniforms, bind_group, sky, ground, bounding_box, surface, rock: None, module, layout, depth: None, section: None, speed: None, frame_layout: bind_group_layout })
    }


    /// The rock's pipeline, compiled on first use.
    fn rock_pipeline(&mut self, device: &wgpu::Device) -> Result<&wgpu::RenderPipeline> {
        if self.rock.is_none() {
            let scope = ValidationScope::push(device);
            let spec = PipelineSpec { label: "loam.render.rock", fs: "rock_fs", ..SURFACE };
            let pipeline = render_pipeline(device, &self.layout, &self.module, self.target_format, spec);
            if let Some(e) = scope.pop() {
                return Err(RenderError::Validation(e.to_string()));
            }
            self.rock = Some(pipeline);
        }
        Ok(self.rock.as_ref().expect("compiled above"))
    }

    /// The colour format this renderer draws into.
    pub fn target_format(&self) -> wgpu::TextureFormat {
        self.target_format
    }

    fn depth_view(&mut self, device: &wgpu::Device, size: [u32; 2]) -> &wgpu::TextureView {
        if self.depth.as_ref().is_none_or(|(_, s)| *s != size) {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("loam.render.depth"),
                size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            });
            self.depth = Some((texture.create_view(&Default::default()), size));
        }
        &self.depth.as_ref().expect("depth buffer made above").0
    }

    /// Records one frame into `encoder`: clears `target` (a view of `target_size` pixels in the
    /// renderer's format), draws sky, ground, bounding box and, when given, the sand's mesh and
    /// the solid meshes, rock and bodies (each with `draw_indirect`; in [`Frame::rock`], their
    /// pipeline compiled the first time one is given). The uniforms are written through `queue` now, so record one
    /// frame per submission.
    #[allow(clippy::too_many_arguments)]
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        target_size: [u32; 2],
        frame: &Frame,
        mesh: Option<MeshBuffers<'_>>,
        rock: &[MeshBuffers<'_>],
    ) -> Result<()> {
        let limit = device.limits().max_texture_dimension_2d;
        let [width, height] = target_size;
        if width == 0 || height == 0 || width > limit || height > limit {
            return Err(RenderError::BadTargetSize { width, height, limit });
        }
        if frame.grid_size.contains(&0) {
            return Err(RenderError::EmptyGrid(frame.grid_size));
        }
        for m in mesh.iter().chain(rock) {
            check_mesh(m)?;
        }
        let rock_pipeline = match rock.is_empty() {
            false => Some(self.rock_pipeline(device)?.clone()),
            true => None,
        };
        let section = self.section.as_ref().filter(|_| frame.section.is_some()).map(|s| (s.pipeline.clone(), s.group.clone()));
        let speed = self.speed.as_ref().filter(|_| frame.colour_by_speed).map(|s| (s.pipeline.clone(), s.group.clone()));
        queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&FrameUniforms::new(frame, width, height)));
        let depth = self.depth_view(device, target_size).clone();
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("loam.render.pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        // Front to back, so the depth test spares the fragment shaders of what is hidden.
        pass.set_bind_group(0, &self.bind_group, &[]);
        if let Some(m) = mesh {
            match &speed {
                Some((pipeline, group)) => {
                    pass.set_pipeline(pipeline);
                    pass.set_bind_group(1, group, &[]);
                }
                None => pass.set_pipeline(&self.surface),
            }
            pass.set_vertex_buffer(0, m.vertices.slice(..));
            pass.draw_indirect(m.indirect, m.indirect_offset);
        }
        if let Some(pipeline) = &rock_pipeline {
            pass.set_pipeline(pipeline);
            for m in rock {
                pass.set_vertex_buffer(0, m.vertices.slice(..));
                pass.draw_indirect(m.indirect, m.indirect_offset);
            }
        }
        if let Some((pipeline, group)) = &section {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(1, group, &[]);
            pass.draw(0..6, 0..1);
        }
        if frame.ground {
            pass.set_pipeline(&self.ground);
            pass.draw(0..6, 0..1);
        }
        pass.set_pipeline(&self.sky);
        pass.draw(0..3, 0..1);
        // The box writes no depth, so it goes after the sky (which fills depth-1 pixels).
        if frame.bounding_box {
            pass.set_pipeline(&self.bounding_box);
            pass.draw(0..24, 0..1);
        }
        Ok(())
    }
}

/// Checks a mesh's buffers: usages, and room for the draw arguments at an aligned offset.
fn check_mesh(m: &MeshBuffers<'_>) -> Result<()> {
    let args = std::mem::size_of::<wgpu::util::DrawIndirectArgs>() as u64;
    if !m.indirect_offset.is_multiple_of(4) || m.indirect_offset + args > m.indirect.size() {
        return Err(RenderError::BadMesh(format!("indirect offset {} in a buffer of {} bytes", m.indirect_offset, m.indirect.size())));
    }
    if !m.indirect.usage().contains(wgpu::BufferUsages::INDIRECT) || !m.vertices.usage().contains(wgpu::BufferUsages::VERTEX) {
        return Err(RenderError::BadMesh("the buffers need INDIRECT and VERTEX usage".into()));
    }
    Ok(())
}

/// The view-projection matrix [`Renderer::render`] uses for `frame` on a `width` x `height` target.
pub fn view_proj(frame: &Frame, width: u32, height: u32) -> Mat4 {
    frame.camera.view_proj(width as f32 / height.max(1) as f32)
}

/// A validation error scope natively; in a browser none is pushed (a page cannot wait for one
/// to pop), and validation errors reach the device's handler (the console) instead.
pub(crate) struct ValidationScope(Option<wgpu::ErrorScopeGuard>);

impl ValidationScope {
    pub(crate) fn push(device: &wgpu::Device) -> Self {
        Self((!cfg!(target_arch = "wasm32")).then(|| device.push_error_scope(wgpu::ErrorFilter::Validation)))
    }

    /// The error caught, waiting for the GPU to report (natively).
    pub(crate) fn pop(self) -> Option<wgpu::Error> {
        self.0.and_then(|scope| pollster::block_on(scope.pop()))
    }
}
