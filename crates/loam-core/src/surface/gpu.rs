//! Marching cubes on wgpu compute: classify every cell, compact the active ones into a list,
//! then generate triangles only for those (an indirect dispatch), straight into a vertex buffer
//! with an indirect draw, so a renderer draws the surface without reading anything back.
//!
//! Overflow is never silent. The kernel counts the active cells and triangles it needed and
//! writes only what fits; the draw count is clamped to what was written, so an overflowed
//! buffer draws a valid part of the surface, never garbage. Reading the counts back
//! ([`Surface::read_counts`], [`Surface::read_needed`]) tells whether the buffers were large
//! enough; [`Surface::ensure_capacity`] grows them when not and [`Surface::extract_checked`]
//! extracts, checks, grows and extracts again.
//!
//! A renderer records [`Surface::encode_extract`] into its frame's encoder and draws with
//! `draw_indirect(surface.indirect_buffer(), 0)`. To learn about overflow it either
//! - calls [`Surface::poll_counts`] once a frame after submitting (never blocks; the counts
//!   arrive a frame or two late) and passes what it returns to [`Surface::grow_for`], or
//! - every N frames (say 30) calls [`Surface::ensure_capacity`] after submitting (a blocking
//!   read of 24 bytes).
//!
//! When either grows the buffers (returns `true`) they were replaced: fetch
//! [`Surface::vertex_buffer`] again and extract again before drawing. Until then an overflowed
//! extraction draws a valid part of the surface. Tools and tests call
//! [`Surface::extract_checked`] and then [`Surface::read_mesh`]. Use one [`SurfacePipelines`]
//! per surface (bind groups are cached per mass view).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

use wgpu::util::DeviceExt;

use super::tables::tables;
use super::SurfaceVertex;
use crate::gpu::timer::GpuTimer;
use crate::kernels::{ComputeKernel, Resource, SURFACE};

/// Why making a surface bind group cannot fail: its resources are named after the registry's
/// `loam.surface` bindings, which every surface test builds (a mismatch is a bug in Loam).
const REGISTRY_MATCH: &str = "the surface's resources match the kernel registry";
use crate::shaders::TextureLayout;
use crate::{Error, Result};

mod extract;
mod readback;

use readback::Poll;
pub use readback::SurfaceCounts;

/// Entry points of the kernel: an extraction dispatches `classify` (or `classify_blocks` then
/// `compact`), `prepare_generate`, `generate` and `prepare_draw`.
pub const ENTRY_POINTS: [&str; 6] = ["classify", "prepare_generate", "generate", "prepare_draw", "classify_blocks", "compact"];
const CLASSIFY: usize = 0;
const PREPARE_GENERATE: usize = 1;
const GENERATE: usize = 2;
const PREPARE_DRAW: usize = 3;
const CLASSIFY_BLOCKS: usize = 4;
const COMPACT: usize = 5;

/// Workgroup of `generate` (1D); `classify` uses WORKGROUP_EDGE³ like the simulation kernels.
pub const GENERATE_GROUP: u32 = crate::shaders::LIST_GROUP;

const VERTEX_BYTES: u64 = std::mem::size_of::<SurfaceVertex>() as u64;
const ACTIVE_BYTES: u64 = 8;

/// The kernel's uniforms (`SurfaceUniforms` in the WGSL; a test checks the layout with naga).
#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SurfaceUniforms {
    /// Grid size in samples.
    pub size: [u32; 3],
    /// Iso value in capacities (density).
    pub iso: f32,
    /// Cells per axis: size + 1 (cells -1..size).
    pub cells: [u32; 3],
    /// Entries the active-cell list holds.
    pub active_capacity: u32,
    /// Triangles the vertex buffer holds.
    pub triangle_capacity: u32,
    /// Padding to 16 bytes.
    pub _pad: [u32; 3],
}

/// The full WGSL for a texture layout (see `loam.surface` in the kernel registry).
pub fn source(layout: TextureLayout) -> String {
    SURFACE.source(layout)
}

/// The marching cubes pipelines and case table for one device and texture layout.
#[derive(Debug)]
pub struct SurfacePipelines {
    layout: TextureLayout,
    bind_group_layout: wgpu::BindGroupLayout,
    dispatch_layout: wgpu::BindGroupLayout,
    blocks_layout: wgpu::BindGroupLayout,
    tables: wgpu::Buffer,
    pipelines: [ComputeKernel; 6],
}

impl SurfacePipelines {
    /// Compiles the kernels for `device`, reading mass textures in `layout`
    /// (`World::texture_layout()`), and uploads the case table.
    pub fn new(device: &wgpu::Device, layout: TextureLayout) -> Self {
        let layouts = SURFACE.bind_group_layouts(device, layout);
        let tables = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("loam.surface.tables"),
            contents: bytemuck::cast_slice(&tables().gpu_words()),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let module = SURFACE.module(device, layout);
        let pipelines = ENTRY_POINTS.map(|entry| {
            SURFACE.pipeline(device, &module, &layouts, entry, &[])
        });
        let [bind_group_layout, dispatch_layout, blocks_layout]: [wgpu::BindGroupLayout; 3] =
            layouts.try_into().expect("the registry declares three surface groups");
        Self { layout, bind_group_layout, dispatch_layout, blocks_layout, tables, pipelines }
    }

    /// The texture layout the kernels read.
    pub fn layout(&self) -> TextureLayout {
        self.layout
    }
}

#[derive(Debug)]
struct Buffers {
    active: wgpu::Buffer,
    active_capacity: u32,
    vertices: wgpu::Buffer,
    triangle_capacity: u32,
}

#[derive(Debug, Default)]
struct Cache {
    /// (iso bits, uniform buffer) for the current capacities.
    uniforms: Option<(u32, wgpu::Buffer)>,
    /// Bind groups for recently used mass views (a world alternates between two).
    groups: Vec<(wgpu::TextureView, wgpu::BindGroup)>,
    /// Group 1 of `prepare_generate`: the indirect dispatch arguments.
    dispatch: Option<wgpu::BindGroup>,
}

/// The surface of one world on the GPU: the active-cell list, the vertex buffer and the
/// indirect arguments.
#[derive(Debug)]
pub struct Surface {
    size: [u32; 3],
    cells: u64,
    counters: wgpu::Buffer,
    dispatch: wgpu::Buffer,
    draw: wgpu::Buffer,
    readback: wgpu::Buffer,
    buffers: Buffers,
    cache: Mutex<Cache>,
    /// Incremented whenever the buffers are replaced.
    generation: u64,
    /// Set by an extraction, cleared when the buffers are replaced (the counts are then stale).
    extracted: AtomicBool,
    /// Non-blocking readback of the counts ([`Surface::poll_counts`]).
    poll: Poll,
    /// The case of every cell as of the last extraction.
    cases: wgpu::Buffer,
    /// The iso value (bits) `cases` holds, or `NO_CASES` before the first extraction.
    cases_iso: AtomicU64,
}

const NO_CASES: u64 = u64::MAX;

fn cells_of(size: [u32; 3]) -> u64 {
    size.iter().map(|&d| d as u64 + 1).product()
}

impl Surface {
    /// A surface for a world of `size` samples, holding `initial_capacity_triangles` triangles
    /// until it grows. Fails when the grid has a zero or oversized dimension, or when the
    /// buffers would exceed the device's storage binding limit.
    pub fn new(device: &wgpu::Device, size: [u32; 3], initial_capacity_triangles: u32) -> Result<Self> {
        crate::state::check_size(size)?;
        let cells = cells_of(size);
        let storage = |label, bytes: u64, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE | usage,
                mapped_at_creation: false,
            })
        };
        let counters = storage("loam.surface.counters", 8, wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST);
        let dispatch = storage("loam.surface.dispatch", 12, wgpu::BufferUsages::INDIRECT);
        let draw = storage("loam.surface.draw", 16, wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_SRC);
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loam.surface.readback"),
            size: 24,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let poll = Poll::new(device);
        let triangles = initial_capacity_triangles.max(1);
        // Active cells are about half the triangles on smooth surfaces.
        let active = (triangles as u64).max(4096).min(cells) as u32;
        let buffers = Self::allocate(device, active, triangles)?;
        let cases = storage("loam.surface.cases", cells * 4, wgpu::BufferUsages::empty());
        Ok(Self {
            size,
            cells,
            counters,
            dispatch,
            draw,
            readback,
            buffers,
            cache: Mutex::new(Cache::default()),
            extracted: AtomicBool::new(false),
            poll,
            generation: 0,
            cases,
            cases_iso: AtomicU64::new(NO_CASES),
        })
    }

    fn allocate(device: &wgpu::Device, active_capacity: u32, triangle_capacity: u32) -> Result<Buffers> {
        let limits = device.limits();
        let max = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        let active_bytes = active_capacity as u64 * ACTIVE_BYTES;
        let vertex_bytes = triangle_capacity as u64 * 3 * VERTEX_BYTES;
        if active_bytes > max || vertex_bytes > max {
            return Err(Error::OutOfRange(format!(
                "the surface needs {active_capacity} active cells ({active_bytes} bytes) and {triangle_capacity} triangles \
                 ({vertex_bytes} bytes), above the adapter's storage buffer limit of {max} bytes"
            )));
        }
        let active = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loam.surface.active"),
            size: active_bytes,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let vertices = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loam.surface.vertices"),
            size: vertex_bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        Ok(Buffers { active, active_capacity, vertices, triangle_capacity })
    }

    /// Grid size this surface was made for.
    pub fn size(&self) -> [u32; 3] {
        self.size
    }

    /// Triangles the vertex buffer holds.
    pub fn triangle_capacity(&self) -> u32 {
        self.buffers.triangle_capacity
    }

    /// Entries the active-cell list holds.
    pub fn active_capacity(&self) -> u32 {
        self.buffers.active_capacity
    }

    /// The vertices: [`SurfaceVertex`] triangle list, usage `VERTEX | STORAGE | COPY_SRC`.
    /// Replaced when the surface grows.
    pub fn vertex_buffer(&self) -> &wgpu::Buffer {
        &self.buffers.vertices
    }

    /// `wgpu::util::DrawIndirectArgs` for the last extraction (vertex_count = 3 x triangles
    /// written, one instance), usage `INDIRECT | STORAGE | COPY_SRC`.
    pub fn indirect_buffer(&self) -> &wgpu::Buffer {
        &self.draw
    }

    /// Replaces the buffers with ones holding at least `active_cells` and `triangles`
    /// (capped at the cell count for active cells). Their contents are lost until the next
    /// extraction.
    pub fn reserve(&mut self, device: &wgpu::Device, active_cells: u32, triangles: u32) -> Result<()> {
        let active = (active_cells as u64).min(self.cells).max(self.buffers.active_capacity as u64) as u32;
        let triangles = triangles.max(self.buffers.triangle_capacity);
        if active == self.buffers.active_capacity && triangles == self.buffers.triangle_capacity {
            return Ok(());
        }
        self.buffers = Self::allocate(device, active, triangles)?;
        *self.cache.lock().unwrap_or_else(|p| p.into_inner()) = Cache::default();
        self.extracted.store(false, Ordering::Relaxed);
        self.generation += 1;
        Ok(())
    }

    fn bind_groups(
        &self,
        pipelines: &SurfacePipelines,
        device: &wgpu::Device,
        mass_view: &wgpu::TextureView,
        iso: f32,
    ) -> (wgpu::BindGroup, wgpu::BindGroup) {
        let mut cache = self.cache.lock().unwrap_or_else(|p| p.into_inner());
        let dispatch = cache
            .dispatch
            .get_or_insert_with(|| {
                SURFACE
                    .bind_group(device, &pipelines.dispatch_layout, 1, &[("dispatch_args", Resource::Buffer("dispatch_args", &self.dispatch))])
                    .expect(REGISTRY_MATCH)
            })
            .clone();
        if cache.uniforms.as_ref().is_none_or(|(bits, _)| *bits != iso.to_bits()) {
            let uniforms = SurfaceUniforms {
                size: self.size,
                iso,
                cells: self.size.map(|d| d + 1),
                active_capacity: self.buffers.active_capacity,
                triangle_capacity: self.buffers.triangle_capacity,
                _pad: [0; 3],
            };
            let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("loam.surface.uniforms"),
                contents: bytemuck::bytes_of(&uniforms),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            cache.uniforms = Some((iso.to_bits(), buffer));
            cache.groups.clear();
        }
        if let Some((_, g)) = cache.groups.iter().find(|(v, _)| v == mass_view) {
            return (g.clone(), dispatch);
        }
        let uniforms = &cache.uniforms.as_ref().expect("uniforms set above").1;
        use Resource::Buffer as B;
        let resources = [
            ("u", B("u", uniforms)),
            ("tables", B("tables", &pipelines.tables)),
            ("mass", Resource::Texture("mass", mass_view)),
            ("counters", B("counters", &self.counters)),
            ("active_cells", B("active_cells", &self.buffers.active)),
            ("cases", B("cases", &self.cases)),
            ("vertices", B("vertices", &self.buffers.vertices)),
            ("draw_args", B("draw_args", &self.draw)),
        ];
        let group = SURFACE.bind_group(device, &pipelines.bind_group_layout, 0, &resources).expect(REGISTRY_MATCH);
        if cache.groups.len() >= 2 {
            cache.groups.remove(0);
        }
        cache.groups.push((mass_view.clone(), group.clone()));
        (group, dispatch)
    }

    /// Records the extraction of the `iso` surface of the mass texture behind `mass_view`
    /// (R32Uint, `MASS_ONE` per capacity, in `pipelines.layout()`) into `encoder`: a clear
    /// and four compute passes. The vertex buffer and indirect arguments hold the result once
    /// the encoder has run. `iso` must be finite.
    pub fn encode_extract(
        &self,
        pipelines: &SurfacePipelines,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        mass_view: &wgpu::TextureView,
        iso: f32,
    ) {
        self.encode_extract_timed(pipelines, device, encoder, mass_view, iso, None);
    }

    /// [`Surface::encode_extract`] with a timestamp pair around each pass when `timer` is given
    /// (labels `loam.surface.classify`, `.prepare_generate`, `.generate`, `.prepare_draw`).
    pub fn encode_extract_timed(
        &self,
        pipelines: &SurfacePipelines,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        mass_view: &wgpu::TextureView,
        iso: f32,
        timer: Option<&mut GpuTimer>,
    ) {
        self.encode(pipelines, device, encoder, mass_view, iso, None, timer);
    }

    /// Extracts, submits, checks the counts and, until everything fits, grows and extracts
    /// again. Returns the counts of the complete extraction.
    pub fn extract_checked(
        &mut self,
        pipelines: &SurfacePipelines,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        mass_view: &wgpu::TextureView,
        iso: f32,
    ) -> Result<SurfaceCounts> {
        if !iso.is_finite() {
            return Err(Error::NonFinite(format!("iso value {iso}")));
        }
        // The active list grows at most once (to the exact need), then the triangles once.
        for _ in 0..3 {
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.surface.extract") });
            self.encode_extract(pipelines, device, &mut encoder, mass_view, iso);
            queue.submit([encoder.finish()]);
            if !self.ensure_capacity(device, queue)? {
                return self.read_counts(device, queue);
            }
        }
        Err(Error::OutOfRange("the surface kept overflowing its buffers after growing them".into()))
    }
}
