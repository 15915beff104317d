//! What the window's device draws of the world: its own copy of the mass texture, refreshed
//! when a batch of steps lands or a tool edits the state (uploaded from the host, or copied on
//! the GPU when the world shares the device), and the surface marching cubes extracts from it;
//! and the rock's surface, meshed on the host when the rock is set (static between edits).

use web_time::Instant;

use loam_core::gpu::resources::{grid_texture, write_grid_texture};
use loam_core::TextureLayout;
use loam_core::surface::{Surface, SurfacePipelines};
use loam_core::wgpu;
use loam_core::GpuTimer;
use loam_core::Solid;
use loam_render::{GpuMesh, MeshBuffers};

use crate::error::{AppError, AppResult};

/// Iso value of the drawn surface.
pub const ISO: f32 = 0.5;
/// Triangles the surface holds before it first grows.
const INITIAL_TRIANGLES: u32 = 1 << 16;

/// Timings of one extraction, measured alone (submitted and waited for).
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct ExtractTimes {
    /// Submit to idle, ms.
    pub wall_ms: f64,
    /// Sum of its passes' GPU timestamps, ms (0 without timestamps).
    pub gpu_ms: f64,
}

/// The window device's copy of one world's mass and its surface.
pub struct GridView {
    pipelines: SurfacePipelines,
    /// Timestamps of the extraction on timed frames, when the device has them.
    timer: Option<GpuTimer>,
    size: [u32; 3],
    /// R32Uint grid texture in the layout the surface kernels read; the mass is copied in,
    /// never read back except by tests.
    mass: wgpu::Texture,
    mass_view: wgpu::TextureView,
    surface: Surface,
    /// The mass changed since the surface was extracted.
    dirty: bool,
    /// Where it changed (4³ blocks of voxels), when known; `None`: everywhere.
    changed: Option<Vec<[u32; 3]>>,
    /// The rock's surface; `None` without rock (nothing allocated, nothing drawn).
    rock: Option<GpuMesh>,
    /// The bodies' surfaces, meshed each time they move; `None` without bodies.
    bodies: Option<GpuMesh>,
    /// The triangles the last counts read back said were drawn.
    drawn_triangles: u32,
}

impl GridView {
    /// A view of a `size` grid holding `mass`, for a world whose textures are in `layout`.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, layout: TextureLayout, size: [u32; 3], mass: &[u32]) -> AppResult<Self> {
        let pipelines = SurfacePipelines::new(device, layout);
        let timer = GpuTimer::new(device, queue, 4);
        let (texture, view, surface) = grid(device, layout, size)?;
        let mut v = Self { pipelines, timer, size, mass: texture, mass_view: view, surface, dirty: true, changed: None, rock: None, bodies: None, drawn_triangles: 0 };
        v.upload(queue, mass);
        Ok(v)
    }

    /// Starts over with a grid of `size` holding `mass` (a reset or a new grid size).
    pub fn restart(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, size: [u32; 3], mass: &[u32]) -> AppResult<()> {
        (self.mass, self.mass_view, self.surface) = grid(device, self.pipelines.layout(), size)?;
        self.size = size;
        self.upload(queue, mass);
        Ok(())
    }

    /// Meshes `solid` (the world's rock, now) and keeps it for drawing; without rock, drops it.
    pub fn set_rock(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, solid: &Solid) {
        self.rock = GpuMesh::rock(device, queue, solid);
    }

    /// Meshes the bodies where they are now (a few thousand voxels each, every time they
    /// move); without any, drops their mesh.
    pub fn set_bodies(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bodies: &[loam_core::Body]) {
        let vertices: Vec<loam_core::surface::SurfaceVertex> = bodies.iter().flat_map(|b| loam_core::surface::body_mesh(b).vertices).collect();
        self.bodies = (!vertices.is_empty()).then(|| GpuMesh::from_vertices(device, queue, bytemuck::cast_slice(&vertices)));
    }

    /// The solid meshes to draw in the rock's colour: the rock's and the bodies'.
    pub fn solid_meshes(&self) -> Vec<MeshBuffers<'_>> {
        self.rock.iter().chain(&self.bodies).map(GpuMesh::buffers).collect()
    }

    /// Triangles of the rock's surface (0 without rock).
    pub fn rock_triangles(&self) -> u32 {
        self.rock.as_ref().map_or(0, |m| m.vertex_count() / 3)
    }

    /// Grid size.
    pub fn size(&self) -> [u32; 3] {
        self.size
    }

    /// Writes `mass` (x fastest) into the copy; the surface is extracted again with the next
    /// frame.
    pub fn upload(&mut self, queue: &wgpu::Queue, mass: &[u32]) {
        write_grid_texture(queue, &self.mass, self.size, bytemuck::cast_slice(mass), 4);
        self.dirty = true;
        self.changed = None;
    }

    /// [`GridView::upload`] of `mass` where the copy held `old`: the next extraction classifies
    /// again only the cells of the blocks that changed (cost that follows the moving sand).
    /// Returns whether a block changed; when none did, nothing is written.
    pub fn update(&mut self, queue: &wgpu::Queue, old: &[u32], mass: &[u32]) -> bool {
        let blocks = changed_blocks(self.size, old, mass);
        if blocks.is_empty() {
            return false;
        }
        write_grid_texture(queue, &self.mass, self.size, bytemuck::cast_slice(mass), 4);
        self.mark_changed(blocks);
        true
    }

    /// [`GridView::update`] from `source`, a mass texture of this view's device, size and
    /// layout that holds `mass` (the world's, when the simulation shares the window's
    /// device): copied on the GPU, not uploaded; `mass` and `old` only say which blocks changed.
    pub fn update_on_gpu(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, source: &wgpu::Texture, old: &[u32], mass: &[u32]) -> bool {
        let blocks = changed_blocks(self.size, old, mass);
        if blocks.is_empty() {
            return false;
        }
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.sandbox.mass_copy") });
        encoder.copy_texture_to_texture(source.as_image_copy(), self.mass.as_image_copy(), self.mass.size());
        queue.submit([encoder.finish()]);
        self.mark_changed(blocks);
        true
    }

    /// The copy changed in `blocks` since it was written last: with the extraction pending,
    /// they join the blocks already owed (or everything stays owed).
    fn mark_changed(&mut self, mut blocks: Vec<[u32; 3]>) {
        let was_dirty = std::mem::replace(&mut self.dirty, true);
        self.changed = match (was_dirty, self.changed.take()) {
            (false, _) => Some(blocks),
            (true, Some(mut pending)) => {
                pending.append(&mut blocks);
                Some(pending)
            }
            (true, None) => None,
        };
    }

    /// Records the extraction into `encoder` when the mass changed. With `timed`, it is
    /// submitted alone and waited for (a fresh encoder takes its place) and its times returned.
    pub fn extract(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        timed: bool,
    ) -> AppResult<Option<ExtractTimes>> {
        if !std::mem::take(&mut self.dirty) {
            return Ok(None);
        }
        let timer = if timed { self.timer.as_mut() } else { None };
        match self.changed.take() {
            Some(blocks) => self.surface.encode_extract_changed(&self.pipelines, device, encoder, &self.mass_view, ISO, &blocks, timer),
            None => self.surface.encode_extract_timed(&self.pipelines, device, encoder, &self.mass_view, ISO, timer),
        }
        if !timed {
            return Ok(None);
        }
        if let Some(t) = &self.timer {
            t.resolve(encoder);
        }
        let wall_ms = flush(device, queue, encoder)?;
        let gpu_ms = match self.timer.as_mut() {
            Some(t) => t.read(device)?.iter().map(|(_, ms)| ms).sum(),
            None => 0.0,
        };
        Ok(Some(ExtractTimes { wall_ms, gpu_ms }))
    }

    /// Reads what the last extraction needed (waits for the GPU; in a browser the counts of an
    /// earlier extraction, polled); when it did not fit, grows the surface and asks for another
    /// extraction. Returns the triangles drawn.
    pub fn check_capacity(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) -> AppResult<u32> {
        #[cfg(target_arch = "wasm32")]
        let Some(counts) = self.surface.poll_counts(device, queue) else { return Ok(self.drawn_triangles) };
        #[cfg(not(target_arch = "wasm32"))]
        let counts = self.surface.read_counts(device, queue)?;
        self.drawn_triangles = counts.drawn_triangles;
        if self.surface.grow_for(device, &counts)? {
            self.dirty = true;
            self.changed = None;
        }
        Ok(counts.drawn_triangles)
    }

    /// The surface's buffers, for drawing.
    pub fn mesh(&self) -> MeshBuffers<'_> {
        MeshBuffers { vertices: self.surface.vertex_buffer(), indirect: self.surface.indirect_buffer(), indirect_offset: 0 }
    }

    /// The surface (for reading it back).
    #[cfg(test)]
    pub fn surface(&self) -> &Surface {
        &self.surface
    }

    /// The copy of the mass, read back (waits for the GPU).
    #[cfg(test)]
    pub fn read_mass(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> AppResult<Vec<u32>> {
        Ok(loam_core::gpu::resources::read_texture(device, queue, &self.mass, self.size, 4)?)
    }
}

/// The 4³ blocks of voxels (block coordinates) in which `old` and `new` differ.
pub fn changed_blocks(size: [u32; 3], old: &[u32], new: &[u32]) -> Vec<[u32; 3]> {
    let grid = size.map(|d| d.div_ceil(4));
    let mut marked = vec![false; (grid[0] * grid[1] * grid[2]) as usize];
    let (sx, sy) = (size[0] as usize, size[1] as usize);
    let mut out = Vec::new();
    for (i, (a, b)) in old.iter().zip(new).enumerate() {
        if a != b {
            let p = [i % sx, (i / sx) % sy, i / (sx * sy)].map(|c| c as u32 / 4);
            let k = (p[0] + grid[0] * (p[1] + grid[1] * p[2])) as usize;
            if !std::mem::replace(&mut marked[k], true) {
                out.push(p);
            }
        }
    }
    out
}

/// The mass texture, its view and a surface for a `size` grid.
fn grid(device: &wgpu::Device, layout: TextureLayout, size: [u32; 3]) -> AppResult<(wgpu::Texture, wgpu::TextureView, Surface)> {
    let texture = grid_texture(device, layout, size, "loam.sandbox.mass", wgpu::TextureFormat::R32Uint);
    let view = texture.create_view(&wgpu::TextureViewDescriptor { dimension: Some(layout.view_dimension()), ..Default::default() });
    let surface = Surface::new(device, size, INITIAL_TRIANGLES)?;
    Ok((texture, view, surface))
}

/// Submits what `encoder` holds, waits for the GPU, and starts a new encoder; returns the
/// wall time from submission to idle in ms.
pub fn flush(device: &wgpu::Device, queue: &wgpu::Queue, encoder: &mut wgpu::CommandEncoder) -> AppResult<f64> {
    let done = std::mem::replace(
        encoder,
        device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.sandbox.frame") }),
    );
    let t = Instant::now();
    queue.submit([done.finish()]);
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| AppError::run(e.to_string()))?;
    Ok(t.elapsed().as_secs_f64() * 1e3)
}
