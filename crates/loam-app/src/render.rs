//! `loam render`: runs a simulation from a `.npy` density or a scene, then draws one frame of
//! its soil surface headlessly (offscreen `Rgba8UnormSrgb` texture) and writes it as a PNG. The
//! surface is extracted by GPU marching cubes (`loam_core::surface`) and drawn by indirect draw;
//! the rock, when the state has any, is meshed once on the host and drawn in its own colour.

use std::path::PathBuf;

use loam_core::surface::{Surface, SurfaceCounts, SurfacePipelines};
use loam_core::{wgpu, World};
use loam_render::{Frame, GpuMesh, MeshBuffers, OffscreenTarget, OrbitCamera, Renderer, MAX_PITCH};

use crate::error::{AppError, AppResult};
use crate::params::ParamArgs;
use crate::sim::{Gpu, Sim};
use crate::simulate::{check_writable, initial, Initial, InputArgs};

/// Largest side of a rendered frame accepted before the adapter is asked.
pub const MAX_FRAME_SIDE: u32 = 8192;

/// Arguments of `loam render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// The state to draw and the steps to simulate first (a --density is drawn as given unless
    /// --steps asks for steps; a scene runs its own step count).
    #[command(flatten)]
    pub input: InputArgs,
    /// Simulation parameters (override the scene's).
    #[command(flatten)]
    pub params: ParamArgs,
    /// The frame, as PNG (required).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Frame size WIDTHxHEIGHT in pixels.
    #[arg(long, default_value = "960x600")]
    pub size: String,
    /// Camera yaw around the vertical axis, degrees [default 35].
    #[arg(long, allow_negative_numbers = true)]
    pub yaw: Option<f32>,
    /// Camera elevation above the horizon, degrees, within ±89 [default 28].
    #[arg(long, allow_negative_numbers = true)]
    pub pitch: Option<f32>,
    /// Camera distance from the domain's lower middle, voxels [default: fits the grid].
    #[arg(long, allow_negative_numbers = true)]
    pub distance: Option<f32>,
    /// Iso value of the drawn surface, as a fraction of capacity.
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub iso: f32,
}

/// Parses "WIDTHxHEIGHT".
pub fn parse_size(text: &str) -> AppResult<[u32; 2]> {
    let bad = || AppError::input(format!("--size '{text}' must be WIDTHxHEIGHT, e.g. 960x600"));
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if w == 0 || h == 0 || w > MAX_FRAME_SIDE || h > MAX_FRAME_SIDE {
        return Err(AppError::input(format!("--size {w}x{h}: each side must be 1..={MAX_FRAME_SIDE} pixels")));
    }
    Ok([w, h])
}

/// The camera for a grid of `size` with the flags' overrides, checked.
pub fn camera(size: [u32; 3], yaw: Option<f32>, pitch: Option<f32>, distance: Option<f32>) -> AppResult<OrbitCamera> {
    let mut cam = OrbitCamera::framing(size);
    if let Some(y) = yaw {
        if !y.is_finite() {
            return Err(AppError::input(format!("--yaw {y} is not finite")));
        }
        cam.yaw = y.to_radians();
    }
    if let Some(p) = pitch {
        if !(p.is_finite() && p.to_radians().abs() <= MAX_PITCH) {
            return Err(AppError::input(format!("--pitch {p} must be within -89..=89 degrees")));
        }
        cam.pitch = p.to_radians();
    }
    if let Some(d) = distance {
        if !(d.is_finite() && d > 0.0 && d <= 1.0e5) {
            return Err(AppError::input(format!("--distance {d} must be above 0 and at most 100000 voxels")));
        }
        cam.distance = d;
    }
    Ok(cam)
}

/// Checks an iso value: finite, above 0, at most 16 (capacities).
pub fn check_iso(iso: f32) -> AppResult<f32> {
    if !(iso.is_finite() && iso > 0.0 && iso <= 16.0) {
        return Err(AppError::input(format!("--iso {iso} must be above 0 and at most 16")));
    }
    Ok(iso)
}

/// Draws `world` (the sand's surface at `iso`, extracted on the GPU, and its rock) as `frame`
/// sees it into a `size` offscreen target; returns its RGBA8 rows (top first) and the surface's
/// counts. The frame is recorded under a validation error scope.
pub fn draw_frame(device: &wgpu::Device, queue: &wgpu::Queue, world: &World, iso: f32, frame: &Frame, size: [u32; 2]) -> AppResult<(Vec<u8>, SurfaceCounts)> {
    draw_frame_with(device, queue, world, iso, frame, size, |_| Ok(()))
}

/// [`draw_frame`], with `setup` given the renderer first (a cross-section's image, a speed
/// volume).
pub fn draw_frame_with(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    world: &World,
    iso: f32,
    frame: &Frame,
    size: [u32; 2],
    setup: impl FnOnce(&mut Renderer) -> loam_render::Result<()>,
) -> AppResult<(Vec<u8>, SurfaceCounts)> {
    // The surface is extracted on the GPU and drawn from its buffers; only its counts come back.
    let surface_pipelines = SurfacePipelines::new(device, world.texture_layout());
    let mut surface = Surface::new(device, world.size(), 1 << 16)?;
    let counts = surface.extract_checked(&surface_pipelines, device, queue, world.mass_view(), iso)?;
    // The rock is static: meshed on the host once (nothing at all without rock); the bodies
    // where the next step will place them, drawn as rock is.
    let mut vertices = loam_core::surface::rock_mesh(world.solid()).vertices;
    for b in world.bodies() {
        vertices.extend(loam_core::surface::body_mesh(b).vertices);
    }
    let rock = (!vertices.is_empty()).then(|| GpuMesh::from_vertices(device, queue, bytemuck::cast_slice(&vertices)));
    let mut renderer = Renderer::new(device, OffscreenTarget::FORMAT).map_err(AppError::run)?;
    setup(&mut renderer).map_err(AppError::run)?;
    let target = OffscreenTarget::new(device, size);
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.render.frame") });
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let sand = MeshBuffers { vertices: surface.vertex_buffer(), indirect: surface.indirect_buffer(), indirect_offset: 0 };
    renderer.render(device, queue, &mut encoder, target.view(), target.size(), frame, Some(sand), &rock.as_ref().map(GpuMesh::buffers).into_iter().collect::<Vec<_>>()).map_err(AppError::run)?;
    queue.submit([encoder.finish()]);
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(AppError::run(format!("wgpu validation: {e}")));
    }
    let rgba = target.read_rgba(device, queue).map_err(AppError::run)?;
    Ok((rgba, counts))
}

/// Runs `loam render`.
pub fn run(args: RenderArgs) -> AppResult<()> {
    let out = args.out.clone().ok_or_else(|| AppError::input("give --out FRAME.png"))?;
    check_writable("out", &out)?;
    let frame_size = parse_size(&args.size)?;
    let iso = check_iso(args.iso)?;
    let Initial { world: start, steps, .. } = initial(&args.input, &args.params, 0)?;
    let cam = camera(start.state.size(), args.yaw, args.pitch, args.distance)?;
    let gpu = Gpu::open()?;
    let (device, queue) = (&gpu.ctx.device, &gpu.ctx.queue);
    let limit = device.limits().max_texture_dimension_2d;
    if frame_size.iter().any(|&s| s > limit) {
        return Err(AppError::input(format!("--size {}x{}: this adapter allows at most {limit} per side", frame_size[0], frame_size[1])));
    }
    // A scene's sources, sinks and bodies run while it is stepped, as in `simulate`.
    let mut sim = Sim::from_file(Some(&gpu), &start)?;
    sim.step(steps);
    let world = match &sim {
        Sim::Gpu(_, w) => w,
        Sim::Cpu(_) => unreachable!("render simulates on the GPU"),
    };
    let last = sim.state()?;
    let frame = Frame::new(last.size(), cam);
    let (rgba, counts) = draw_frame(device, queue, world, iso, &frame, frame_size)?;
    let png = crate::files::encode_png(&rgba, frame_size[0], frame_size[1])?;
    crate::files::write_atomic(&out, &png)?;
    let s = last.stats();
    eprintln!(
        "loam: {steps} steps on {} | {} triangles at iso {iso} | mass {:.4} voxels | {}x{} frame -> {}",
        sim.adapter(),
        counts.drawn_triangles,
        s.mass,
        frame_size[0],
        frame_size[1],
        out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_camera_flags_are_checked() {
        assert_eq!(parse_size("320x200").unwrap(), [320, 200]);
        assert_eq!(parse_size("64X48").unwrap(), [64, 48]);
        for bad in ["", "320", "0x10", "10x0", "axb", "99999x10", "-1x5"] {
            assert!(matches!(parse_size(bad), Err(AppError::Input(_))), "{bad}");
        }
        assert!(camera([8, 8, 8], Some(10.0), Some(89.0), Some(50.0)).is_ok());
        assert!(camera([8, 8, 8], None, Some(90.5), None).is_err());
        assert!(camera([8, 8, 8], Some(f32::NAN), None, None).is_err());
        assert!(camera([8, 8, 8], None, None, Some(0.0)).is_err());
        assert!(check_iso(0.0).is_err() && check_iso(f32::INFINITY).is_err() && check_iso(0.5).is_ok());
    }
}
