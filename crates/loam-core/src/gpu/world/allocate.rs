//! A world's device memory: its state textures and advection's accumulators, allocated under
//! error scopes, and the limits a grid must fit.

use crate::gpu::pipelines::{FLUX_FORMAT, MASS_FORMAT, VELOCITY_FORMAT};
use crate::gpu::resources::grid_texture;
use crate::shaders::TextureLayout;
use crate::{Error, Result, SimParams};

/// Fails when `size` exceeds the adapter's texture limits in `layout`.
pub(super) fn check_texture_limits(limits: &wgpu::Limits, layout: TextureLayout, size: [u32; 3]) -> Result<()> {
    let too_large = match layout {
        TextureLayout::Volume => (size.iter().any(|&d| d > limits.max_texture_dimension_3d))
            .then_some(("the adapter's largest 3D texture per dimension", limits.max_texture_dimension_3d)),
        TextureLayout::Layers => (size[0] > limits.max_texture_dimension_2d || size[1] > limits.max_texture_dimension_2d)
            .then_some(("the adapter's largest 2D texture per dimension", limits.max_texture_dimension_2d))
            .or((size[2] >= limits.max_texture_array_layers)
                .then_some(("the adapter's most texture layers", limits.max_texture_array_layers - 1))),
    };
    match too_large {
        Some((what, limit)) => Err(Error::GridTooLarge { size, what, limit: limit as u64 }),
        None => Ok(()),
    }
}

/// A world's state textures and advection's accumulators.
pub(super) struct Allocated {
    pub mass: [wgpu::Texture; 2],
    pub velocity: [wgpu::Texture; 2],
    /// The sand model's slope flux (`loam.slope_flux` to `loam.slope_apply`).
    pub flux: wgpu::Texture,
    /// The sand model's local heights (`loam.slope_heights` to the slope kernels).
    pub heights: wgpu::Texture,
    pub acc: wgpu::Buffer,
    /// Whether the accumulators fit the adapter's largest storage binding (else a stand-in).
    pub scatter_fits: bool,
}

/// Allocates a world's state under error scopes: a grid the device cannot hold is an error
/// naming what it needed, never an abort.
/// `scatters`: whether the device's pipelines scatter (else the accumulators are a stand-in).
pub(super) fn allocate(device: &wgpu::Device, limits: &wgpu::Limits, layout: TextureLayout, size: [u32; 3], params: &SimParams, scatters: bool) -> Result<Allocated> {
    let texture = |label, format| grid_texture(device, layout, size, label, format);
    // In a browser the scopes cannot be waited for: there an allocation that fails reaches the
    // device's error handler (the page's console) instead.
    #[cfg(not(target_arch = "wasm32"))]
    let out_of_memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    #[cfg(not(target_arch = "wasm32"))]
    let invalid = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let mass = [texture("loam.mass.0", MASS_FORMAT), texture("loam.mass.1", MASS_FORMAT)];
    let velocity = [texture("loam.velocity.0", VELOCITY_FORMAT), texture("loam.velocity.1", VELOCITY_FORMAT)];
    let flux = texture("loam.slope.flux", FLUX_FORMAT);
    let heights = texture("loam.slope.heights", MASS_FORMAT);
    let voxels: u64 = size.iter().map(|&d| d as u64).product();
    // Scattering needs its accumulators in one storage binding; where the adapter's largest
    // binding is smaller (lavapipe: 128 MiB, about 160³ at 32 bytes a voxel), the world gathers (K <= 3).
    let acc_bytes = voxels * ACC_BYTES_PER_VOXEL;
    let scatter_fits = scatters && acc_bytes <= limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
    let acc = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("loam.advect.acc"),
        size: if scatter_fits { acc_bytes.max(4) } else { 4 },
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    #[cfg(not(target_arch = "wasm32"))]
    let invalid = pollster::block_on(invalid.pop());
    #[cfg(not(target_arch = "wasm32"))]
    if let Some(e) = pollster::block_on(out_of_memory.pop()).or(invalid) {
        return Err(Error::DeviceMemory {
            what: "the world's state textures and accumulators",
            bytes: super::World::DEVICE_BYTES_PER_VOXEL * voxels,
            message: e.to_string().lines().next().unwrap_or_default().to_string(),
        });
    }
    if !scatter_fits && params.k.get() > crate::params::SEED_MAX_K {
        return Err(scatter_refused(scatters, size, limits));
    }
    Ok(Allocated { mass, velocity, flux, heights, acc, scatter_fits })
}

/// Why K above 3 (which only scattering computes) is refused: the device's pipelines do not
/// scatter, or the grid's accumulators exceed its largest binding.
pub(super) fn scatter_refused(scatters: bool, size: [u32; 3], limits: &wgpu::Limits) -> Error {
    if scatters {
        Error::GridTooLarge { size, what: SCATTER_LIMIT, limit: limits.max_storage_buffer_binding_size }
    } else {
        Error::MissingFeature(format!(
            "the {} storage buffers per shader stage that K above 3 needs (scattering advection; the device allows {})",
            crate::kernels::ADVECT_SCATTER.storage_buffers("scatter"),
            limits.max_storage_buffers_per_shader_stage
        ))
    }
}

/// What a grid too large to scatter exceeds, when K needs scattering.
pub(super) const SCATTER_LIMIT: &str = "what K above 3 needs: 32 bytes a voxel in one storage binding, and the adapter's largest binding in bytes is";

/// Bytes per voxel of advection's accumulators.
pub(super) const ACC_BYTES_PER_VOXEL: u64 = crate::model::ACC_WORDS as u64 * 4;
/// Bytes per voxel of the sand model's slope flux (`FLUX_FORMAT`) and local heights.
pub(super) const FLUX_BYTES_PER_VOXEL: u64 = 16 + 4;

