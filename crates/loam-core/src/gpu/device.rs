//! Adapter and device creation from the environment (`WGPU_BACKEND`, `WGPU_ADAPTER_NAME`).
//! Hosts with their own device skip this and hand theirs to [`crate::SimPipelines::new`].

use crate::{Error, Result};

/// A device with the adapter it came from.
#[derive(Debug, Clone)]
pub struct GpuContext {
    /// The adapter.
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
}

impl GpuContext {
    /// One line naming the adapter: name, backend, device type, driver.
    pub fn adapter_line(&self) -> String {
        adapter_line(&self.adapter.get_info())
    }
}

/// One line naming an adapter.
pub fn adapter_line(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?}, {} {})", info.name, info.backend, info.device_type, info.driver, info.driver_info)
}

/// Creates a device on the adapter the environment selects: `WGPU_BACKEND` (vulkan, gl, metal,
/// dx12) limits the backends, `WGPU_ADAPTER_NAME` picks an adapter by a substring of its name,
/// and otherwise the default (high-performance) adapter is used. Software adapters are allowed.
/// `TIMESTAMP_QUERY` is enabled when the adapter has it.
pub fn create_device_from_env() -> Result<GpuContext> {
    pollster::block_on(create_device_from_env_async())
}

/// Async form of [`create_device_from_env`].
pub async fn create_device_from_env_async() -> Result<GpuContext> {
    // Without WGPU_BACKEND the primary backends are tried first, and GL (whose EGL probe prints
    // driver errors on machines without it) only when they offer nothing.
    let primary_first = wgpu::Backends::from_env().is_none() && std::env::var_os("WGPU_ADAPTER_NAME").is_none();
    if primary_first {
        let primary = wgpu::Instance::new(backend_descriptor(wgpu::Backends::PRIMARY));
        if let Ok(adapter) = select_adapter_in(&primary, wgpu::Backends::PRIMARY, None).await {
            let (device, queue) = request_device(&adapter).await?;
            return Ok(GpuContext { adapter, device, queue });
        }
    }
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = select_adapter(&instance, None).await?;
    let (device, queue) = request_device(&adapter).await?;
    Ok(GpuContext { adapter, device, queue })
}

/// Picks an adapter as [`create_device_from_env`] does, optionally compatible with a surface.
pub async fn select_adapter(instance: &wgpu::Instance, surface: Option<&wgpu::Surface<'_>>) -> Result<wgpu::Adapter> {
    // Without WGPU_BACKEND: the primary backends first, GL only as a fallback (probing EGL
    // prints driver errors on machines without it).
    let backends = match wgpu::Backends::from_env() {
        Some(b) => b,
        None if surface.is_none() => {
            let primary = wgpu::Instance::new(backend_descriptor(wgpu::Backends::PRIMARY));
            if let Ok(a) = select_adapter_in(&primary, wgpu::Backends::PRIMARY, surface).await {
                return Ok(a);
            }
            wgpu::Backends::all()
        }
        None => wgpu::Backends::all(),
    };
    select_adapter_in(instance, backends, surface).await
}

fn backend_descriptor(backends: wgpu::Backends) -> wgpu::InstanceDescriptor {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = backends;
    desc
}

async fn select_adapter_in(
    instance: &wgpu::Instance,
    backends: wgpu::Backends,
    surface: Option<&wgpu::Surface<'_>>,
) -> Result<wgpu::Adapter> {
    if let Ok(wanted) = std::env::var("WGPU_ADAPTER_NAME") {
        let wanted_lc = wanted.to_lowercase();
        let adapters = instance.enumerate_adapters(backends).await;
        let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
        return adapters
            .into_iter()
            .find(|a| {
                a.get_info().name.to_lowercase().contains(&wanted_lc)
                    && surface.is_none_or(|s| a.is_surface_supported(s))
            })
            .ok_or_else(|| Error::NoAdapter(format!("WGPU_ADAPTER_NAME={wanted} matches none of {names:?}")));
    }
    let options = wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::from_env().unwrap_or(wgpu::PowerPreference::HighPerformance),
        force_fallback_adapter: false,
        compatible_surface: surface,
        ..Default::default()
    };
    match instance.request_adapter(&options).await {
        Ok(a) => Ok(a),
        Err(e) => Err(Error::NoAdapter(format!("backends {backends:?}: {e}"))),
    }
}

/// Requests a device with the adapter's own limits and the optional features Loam can use.
pub async fn request_device(adapter: &wgpu::Adapter) -> Result<(wgpu::Device, wgpu::Queue)> {
    request_device_with_limits(adapter, adapter.limits()).await
}

/// [`request_device`] with `limits`, each held to what the adapter allows: with
/// `wgpu::Limits::defaults()`, what a browser's WebGPU grants a page that asks for nothing more.
/// A device that allows fewer storage buffers per stage than scattering advection binds gathers
/// instead (K 1 to 3, the same bits).
pub async fn request_device_with_limits(adapter: &wgpu::Adapter, limits: wgpu::Limits) -> Result<(wgpu::Device, wgpu::Queue)> {
    let optional = wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS;
    let desc = wgpu::DeviceDescriptor {
        label: Some("loam.device"),
        required_features: adapter.features() & optional,
        required_limits: limits.or_worse_values_from(&adapter.limits()),
        ..Default::default()
    };
    adapter.request_device(&desc).await.map_err(Error::RequestDevice)
}

/// Runs `f` inside a validation error scope and turns a caught error into [`Error::Validation`]
/// (waits for the GPU). In a browser, which cannot wait, it pushes no scope: errors reach the
/// device's handler (use [`validated_async`] to catch them there).
pub fn validated<T>(device: &wgpu::Device, f: impl FnOnce() -> T) -> Result<T> {
    #[cfg(target_arch = "wasm32")]
    {
        let _ = device;
        Ok(f())
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let out = f();
        match pollster::block_on(scope.pop()) {
            None => Ok(out),
            Some(e) => Err(Error::Validation(e.to_string())),
        }
    }
}

/// [`validated`] without blocking.
pub async fn validated_async<T>(device: &wgpu::Device, f: impl FnOnce() -> T) -> Result<T> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let out = f();
    match scope.pop().await {
        None => Ok(out),
        Some(e) => Err(Error::Validation(e.to_string())),
    }
}
