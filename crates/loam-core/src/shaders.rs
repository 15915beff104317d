//! WGSL sources of the kernels, from the workspace's top-level `shaders/` folder.
//!
//! WGSL has no include: each kernel is `common.wgsl` followed by the kernel's own file.

/// Definitions shared by all simulation kernels.
pub const COMMON: &str = include_str!("../../../shaders/common.wgsl");
/// `loam.advect`.
pub const ADVECT: &str = include_str!("../../../shaders/advect.wgsl");
/// `loam.wind`.
pub const WIND: &str = include_str!("../../../shaders/wind.wgsl");
/// `loam.overflow`.
pub const OVERFLOW: &str = include_str!("../../../shaders/overflow.wgsl");

/// A kernel's WGSL source and entry point.
#[derive(Copy, Clone, Debug)]
pub struct KernelSource {
    /// Label and file stem (`loam.advect`).
    pub label: &'static str,
    /// Entry point name (the same as the CPU reference function).
    pub entry_point: &'static str,
    /// Source files, concatenated in order.
    pub parts: &'static [&'static str],
}

impl KernelSource {
    /// The full source text.
    pub fn source(&self) -> String {
        self.parts.concat()
    }
}

/// Every simulation kernel.
pub const KERNELS: [KernelSource; 3] = [
    KernelSource { label: "loam.advect", entry_point: "advect", parts: &[COMMON, ADVECT] },
    KernelSource { label: "loam.wind", entry_point: "wind", parts: &[COMMON, WIND] },
    KernelSource { label: "loam.overflow", entry_point: "overflow", parts: &[COMMON, OVERFLOW] },
];

/// Workgroup edge of every 3D kernel: one workgroup covers one 4x4x4 brick of the grid. This is
/// the unit a later activity mask would skip (indirect dispatch over active bricks).
pub const BRICK: u32 = 4;
