//! The sandbox's window: its wgpu surface and device, and the device the simulation runs on (a
//! second one on the same adapter, or the window's).

use std::sync::Arc;

use loam_core::wgpu;
use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

use crate::error::{AppError, AppResult};

/// The window, its surface and the device that draws into it.
pub struct Screen {
    /// The window.
    pub window: Arc<Window>,
    /// Its wgpu surface.
    pub surface: wgpu::Surface<'static>,
    /// The surface's size, format and present mode.
    pub config: wgpu::SurfaceConfiguration,
    /// The device that draws the frames.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Whether its frames can be copied out (screenshots and recordings).
    pub readable: bool,
}

/// A window just opened: its screen, the adapter's name, and the simulation's device.
pub struct Opened {
    /// The window and its device.
    pub screen: Screen,
    /// The adapter, in one line.
    pub adapter_line: String,
    /// The device the simulation runs on (the window's, or a second one on its adapter).
    pub sim_device: wgpu::Device,
    /// Its queue.
    pub sim_queue: wgpu::Queue,
}

/// Opens the window and its device, and a second device on the same adapter for the
/// simulation (unless `one_device`, or none can be had: then the simulation shares the window's).
pub fn open(event_loop: &ActiveEventLoop, one_device: bool) -> AppResult<Opened> {
    let attrs = Window::default_attributes().with_title("Loam sandbox").with_inner_size(winit::dpi::LogicalSize::new(1280.0, 800.0));
    let window = Arc::new(event_loop.create_window(attrs).map_err(|e| AppError::run(format!("cannot open a window: {e}")))?);
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(Box::new(window.clone())));
    let surface = instance.create_surface(window.clone()).map_err(|e| AppError::run(format!("cannot make a wgpu surface: {e}")))?;
    let adapter = pollster::block_on(loam_core::gpu::device::select_adapter(&instance, Some(&surface)))?;
    let (device, queue) = pollster::block_on(loam_core::gpu::device::request_device(&adapter))?;
    let size = window.inner_size();
    let mut config = surface
        .get_default_config(&adapter, size.width.max(1), size.height.max(1))
        .ok_or_else(|| AppError::run("the adapter cannot present to this window"))?;
    if let Some(f) = surface.get_capabilities(&adapter).formats.iter().find(|f| f.is_srgb()) {
        config.format = *f;
    }
    config.present_mode = wgpu::PresentMode::AutoVsync;
    // Frames are copied out as 8-bit RGBA or BGRA (capture.rs); other formats are not offered.
    use wgpu::TextureFormat as F;
    let eight_bit = matches!(config.format, F::Bgra8Unorm | F::Bgra8UnormSrgb | F::Rgba8Unorm | F::Rgba8UnormSrgb);
    let readable = eight_bit && surface.get_capabilities(&adapter).usages.contains(wgpu::TextureUsages::COPY_SRC);
    if readable {
        config.usage |= wgpu::TextureUsages::COPY_SRC;
    }
    surface.configure(&device, &config);
    let second = if one_device { None } else { Some(pollster::block_on(loam_core::gpu::device::request_device(&adapter))) };
    let (sim_device, sim_queue) = match second {
        Some(Ok(dq)) => dq,
        Some(Err(e)) => {
            log::warn!("no second device for the simulation ({e}); sharing the window's");
            (device.clone(), queue.clone())
        }
        None => (device.clone(), queue.clone()),
    };
    let adapter_line = loam_core::adapter_line(&adapter.get_info());
    Ok(Opened { screen: Screen { window, surface, config, device, queue, readable }, adapter_line, sim_device, sim_queue })
}

impl Screen {
    /// The surface's size in pixels.
    pub fn size(&self) -> [u32; 2] {
        [self.config.width, self.config.height]
    }

    /// The window was resized to `width` × `height` pixels (both above 0).
    pub fn resize(&mut self, width: u32, height: u32) {
        (self.config.width, self.config.height) = (width, height);
        self.surface.configure(&self.device, &self.config);
    }

    /// The window's next texture, or `None` (after reconfiguring when it was outdated).
    pub fn acquire(&mut self) -> Option<wgpu::SurfaceTexture> {
        match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => Some(t),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.device, &self.config);
                None
            }
            _ => None,
        }
    }
}
