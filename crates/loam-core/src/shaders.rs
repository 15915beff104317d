//! WGSL sources of the kernels, from the workspace's top-level `shaders/` folder.
//!
//! WGSL has no include: each kernel is `common.wgsl` followed by the kernel's own file.

/// Definitions shared by all simulation kernels.
pub const COMMON: &str = include_str!("../../../shaders/common.wgsl");
/// Texel access for grids in 3D textures.
pub const LAYOUT_VOLUME: &str = include_str!("../../../shaders/layout_volume.wgsl");
/// Texel access for grids in 2D array textures (one layer per z).
pub const LAYOUT_LAYERS: &str = include_str!("../../../shaders/layout_layers.wgsl");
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

/// How a grid is held on the GPU.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum TextureLayout {
    /// One 3D texture per field (every backend but GL).
    Volume,
    /// One 2D array texture per field, a layer per z. Used on GL, where wgpu-hal 30 binds a 3D
    /// storage texture non-layered, so a compute shader could only write its z = 0 slice.
    Layers,
}

impl TextureLayout {
    /// The layout Loam uses on `backend`.
    pub fn for_backend(backend: wgpu::Backend) -> Self {
        match backend {
            wgpu::Backend::Gl => Self::Layers,
            _ => Self::Volume,
        }
    }

    /// The texture dimension of a grid texture.
    pub fn dimension(self) -> wgpu::TextureDimension {
        match self {
            Self::Volume => wgpu::TextureDimension::D3,
            Self::Layers => wgpu::TextureDimension::D2,
        }
    }

    /// The view dimension of a grid texture.
    pub fn view_dimension(self) -> wgpu::TextureViewDimension {
        match self {
            Self::Volume => wgpu::TextureViewDimension::D3,
            Self::Layers => wgpu::TextureViewDimension::D2Array,
        }
    }

    /// The size to allocate for a grid of `size` voxels. On GL (`Layers`) wgpu-hal 30 guesses the
    /// GL target from the layer count: one layer makes a plain 2D texture and a multiple of six
    /// layers on a square base a cube-map array, and either breaks a 2D-array view (the data
    /// silently reads back as zero). One spare layer avoids both; kernels never touch it.
    pub fn texture_extent(self, size: [u32; 3]) -> wgpu::Extent3d {
        let mut layers = size[2];
        if self == Self::Layers && (layers == 1 || (layers.is_multiple_of(6) && size[0] == size[1])) {
            layers += 1;
        }
        wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: layers }
    }

    /// The WGSL that defines `load_u` / `load_i` for this layout.
    pub fn prelude(self) -> &'static str {
        match self {
            Self::Volume => LAYOUT_VOLUME,
            Self::Layers => LAYOUT_LAYERS,
        }
    }

    /// Rewrites kernel text written for 3D textures (`texture_3d`, `texture_storage_3d`,
    /// `textureStore(t, STORE_AT(x), v)`) for this layout.
    pub fn rewrite(self, src: &str) -> String {
        match self {
            Self::Volume => src.replace("STORE_AT(x)", "x"),
            Self::Layers => src
                .replace("texture_3d<", "texture_2d_array<")
                .replace("texture_storage_3d<", "texture_storage_2d_array<")
                .replace("STORE_AT(x)", "x.xy, x.z"),
        }
    }
}

impl KernelSource {
    /// The full source text for `layout`.
    pub fn source(&self, layout: TextureLayout) -> String {
        let mut src = String::from(layout.prelude());
        for part in self.parts {
            src.push_str(part);
        }
        layout.rewrite(&src)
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
