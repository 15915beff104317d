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
#[cfg(not(target_arch = "wasm32"))]
pub fn open(event_loop: &ActiveEventLoop, one_device: bool) -> AppResult<Opened> {
    let attrs = Window::default_attributes().with_title("Loam sandbox").with_inner_size(winit::dpi::LogicalSize::new(1280.0, 800.0));
    let window = Arc::new(event_loop.create_window(attrs).map_err(|e| AppError::run(format!("cannot open a window: {e}")))?);
    pollster::block_on(connect(window, one_device))
}

/// The page's canvas as the window (appended to the page, which styles it to fill the view).
#[cfg(target_arch = "wasm32")]
pub fn create_canvas(event_loop: &ActiveEventLoop) -> AppResult<Arc<Window>> {
    use winit::platform::web::WindowAttributesExtWebSys;
    let attrs = Window::default_attributes().with_title("Loam sandbox").with_append(true);
    Ok(Arc::new(event_loop.create_window(attrs).map_err(|e| AppError::run(format!("cannot make the canvas: {e}")))?))
}

/// The window's surface and device (and the simulation's: in a browser always the window's),
/// without blocking, as a page must.
pub async fn connect(window: Arc<Window>, one_device: bool) -> AppResult<Opened> {
    #[cfg(not(target_arch = "wasm32"))]
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(Box::new(window.clone())));
    #[cfg(target_arch = "wasm32")]
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor { backends: wgpu::Backends::BROWSER_WEBGPU, ..wgpu::InstanceDescriptor::new_without_display_handle() });
    let surface = instance.create_surface(window.clone()).map_err(|e| AppError::run(format!("cannot make a wgpu surface: {e}")))?;
    let adapter = loam_core::gpu::device::select_adapter(&instance, Some(&surface)).await?;
    let (device, queue) = request_device(&adapter).await?;
    // A page pushes no error scopes (it cannot wait for them): what the device reports goes to
    // the console.
    #[cfg(target_arch = "wasm32")]
    device.on_uncaptured_error(std::sync::Arc::new(|e| log::error!("WebGPU: {e}")));
    #[cfg(target_arch = "wasm32")]
    device.set_device_lost_callback(|reason, message| log::error!("WebGPU device lost ({reason:?}): {message}"));
    let size = window.inner_size();
    let mut config = surface
        .get_default_config(&adapter, size.width.max(1), size.height.max(1))
        .ok_or_else(|| AppError::run("the adapter cannot present to this window"))?;
    // An sRGB format natively; a page's canvas offers none, so its frames are drawn through an
    // sRGB view of its preferred format.
    if let Some(f) = surface.get_capabilities(&adapter).formats.iter().find(|f| f.is_srgb()) {
        config.format = *f;
    } else if cfg!(target_arch = "wasm32") && config.format.add_srgb_suffix() != config.format {
        config.view_formats = vec![config.format.add_srgb_suffix()];
    }
    config.present_mode = wgpu::PresentMode::AutoVsync;
    // Frames are copied out as 8-bit RGBA or BGRA (capture.rs); other formats are not offered.
    use wgpu::TextureFormat as F;
    let eight_bit = matches!(config.format, F::Bgra8Unorm | F::Bgra8UnormSrgb | F::Rgba8Unorm | F::Rgba8UnormSrgb);
    // wgpu names RENDER_ATTACHMENT alone for a canvas, which WebGPU configures with COPY_SRC
    // as well (any usage its format allows).
    let copyable = cfg!(target_arch = "wasm32") || surface.get_capabilities(&adapter).usages.contains(wgpu::TextureUsages::COPY_SRC);
    let readable = eight_bit && copyable;
    if readable {
        config.usage |= wgpu::TextureUsages::COPY_SRC;
    }
    surface.configure(&device, &config);
    let second = if one_device || cfg!(target_arch = "wasm32") { None } else { Some(request_device(&adapter).await) };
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

/// The device Loam asks for: natively the adapter's limits; in a browser WebGPU's defaults and
/// the 10 storage buffers per stage scattering advection binds where the adapter grants them
/// (Chrome does), so that the page runs wherever WebGPU does (with 8 its worlds gather).
async fn request_device(adapter: &wgpu::Adapter) -> loam_core::Result<(wgpu::Device, wgpu::Queue)> {
    #[cfg(not(target_arch = "wasm32"))]
    return loam_core::gpu::device::request_device(adapter).await;
    #[cfg(target_arch = "wasm32")]
    {
        let storage = adapter.limits().max_storage_buffers_per_shader_stage.min(10);
        let limits = wgpu::Limits { max_storage_buffers_per_shader_stage: storage, ..wgpu::Limits::defaults() };
        loam_core::gpu::device::request_device_with_limits(adapter, limits).await
    }
}

impl Screen {
    /// The format frames are drawn in: the surface's, or its sRGB view's.
    pub fn view_format(&self) -> wgpu::TextureFormat {
        self.config.view_formats.first().copied().unwrap_or(self.config.format)
    }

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
