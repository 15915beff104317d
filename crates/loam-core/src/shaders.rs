//! WGSL sources from the workspace's top-level `shaders/` folder, the constants prelude generated
//! from the Rust constants, the texture layouts, and [`assemble`]: the one function that turns a
//! kernel's parts into the source a device compiles. The kernels themselves are declared in
//! [`crate::kernels`].

use std::fmt::Write as _;

use crate::model::{
    Model, ACC_WORDS, BRICK_COORD_BITS, FLUX_PART_BITS, FLUX_PART_MAX, DEEP_GRADIENT_REACH, DEEP_GRADIENT_WEIGHTS, GRADIENT_WEIGHTS, HEIGHT_ONE, MASS_TO_HEIGHT, MAX_BRICKS_PER_AXIS, SLOPE_WINDOW, DEEP_WINDOW, LOCAL_HEIGHT_BITS, PULL_LIMIT_BITS,
    SUPPORT_DEPTH, WORKGROUP_EDGE, DUST_MASS,
};
use crate::units::{FRAC_BITS, FRAC_HALF, FRAC_MASK, FRAC_ONE, MASS_ONE, VEL_ONE};

/// Definitions shared by all simulation kernels.
pub const COMMON: &str = include_str!("../../../shaders/common.wgsl");
/// Texel access for grids in 3D textures.
pub const LAYOUT_VOLUME: &str = include_str!("../../../shaders/layout_volume.wgsl");
/// Texel access for grids in 2D array textures (one layer per z).
pub const LAYOUT_LAYERS: &str = include_str!("../../../shaders/layout_layers.wgsl");
/// `loam.advect`.
pub const ADVECT: &str = include_str!("../../../shaders/advect.wgsl");
/// `loam.advect_scatter`: the same advection by scattering with integer atomics.
pub const ADVECT_SCATTER: &str = include_str!("../../../shaders/advect_scatter.wgsl");
/// Contact rules shared by both advection kernels (locking, the sand model's rest).
pub const CONTACT: &str = include_str!("../../../shaders/contact.wgsl");
/// `loam.wind`.
pub const WIND: &str = include_str!("../../../shaders/wind.wgsl");
/// The sand model's resting flag per brick, which advection sets (`mark_resting`).
pub const SLOPE_FLAGS: &str = include_str!("../../../shaders/slope_flags.wgsl");
/// `loam.slope_heights`: the local heights the sand model's slope kernels read.
pub const SLOPE_HEIGHTS: &str = include_str!("../../../shaders/slope_heights.wgsl");
/// The sand model's slope rule, shared by `loam.slope_flux` and `loam.slope_apply`.
pub const SLOPE: &str = include_str!("../../../shaders/slope.wgsl");
/// `loam.slope_flux`.
pub const SLOPE_FLUX: &str = include_str!("../../../shaders/slope_flux.wgsl");
/// `loam.slope_apply`.
pub const SLOPE_APPLY: &str = include_str!("../../../shaders/slope_apply.wgsl");
/// `loam.overflow`.
pub const OVERFLOW: &str = include_str!("../../../shaders/overflow.wgsl");
/// How the grid is tiled in bricks (`BrickUniforms`).
pub const BRICK_UNIFORMS: &str = include_str!("../../../shaders/brick_uniforms.wgsl");
/// The active-brick list as the simulation kernels see it (their group 1).
pub const BRICK_LIST: &str = include_str!("../../../shaders/brick_list.wgsl");
/// `loam.bricks`: builds each step's list of active bricks.
pub const BRICKS: &str = include_str!("../../../shaders/bricks.wgsl");
/// `loam.brick_flags`: the flags that follow from the active bricks.
pub const BRICK_FLAGS: &str = include_str!("../../../shaders/brick_flags.wgsl");
/// `loam.overflow_bricks`: the list each overflow pass runs on.
pub const OVERFLOW_BRICKS: &str = include_str!("../../../shaders/overflow_bricks.wgsl");
/// `loam.slope_bricks`: the lists the sand model's slope kernels run on.
pub const SLOPE_BRICKS: &str = include_str!("../../../shaders/slope_bricks.wgsl");
/// `loam.resolve_bricks`: the list scattering advection's resolve runs on.
pub const RESOLVE_BRICKS: &str = include_str!("../../../shaders/resolve_bricks.wgsl");
/// `loam.body`: kinematic bodies in the sand.
pub const BODY: &str = include_str!("../../../shaders/body.wgsl");
/// `loam.brush`: pouring and digging on the GPU.
pub const BRUSH: &str = include_str!("../../../shaders/brush.wgsl");
/// `loam.surface`: marching cubes.
pub const MARCHING_CUBES: &str = include_str!("../../../shaders/marching_cubes.wgsl");

/// Workgroup size of 1D kernels over a list (marching cubes' `generate`).
pub const LIST_GROUP: u32 = 64;
/// Most workgroups per dispatch dimension (WebGPU's `maxComputeWorkgroupsPerDimension`).
pub const MAX_GROUPS: u32 = 65535;

/// Every constant shared by Rust and WGSL, as (name, WGSL type, value). The WGSL prelude is made
/// from this list, so each constant is written once, in Rust.
pub fn shared_constants() -> Vec<(&'static str, &'static str, i64)> {
    vec![
        ("MASS_ONE", "u32", MASS_ONE as i64),
        ("VEL_ONE", "i32", VEL_ONE as i64),
        ("FRAC_BITS", "u32", FRAC_BITS as i64),
        ("FRAC_ONE", "i32", FRAC_ONE as i64),
        ("FRAC_HALF", "u32", FRAC_HALF as i64),
        ("FRAC_MASK", "u32", FRAC_MASK as i64),
        ("WORKGROUP_EDGE", "u32", WORKGROUP_EDGE as i64),
        ("LIST_GROUP", "u32", LIST_GROUP as i64),
        ("MAX_GROUPS", "u32", MAX_GROUPS as i64),
        ("MODEL_SAND", "u32", Model::Sand as i64),
        ("SLOPE_WINDOW", "i32", SLOPE_WINDOW as i64),
        ("DEEP_WINDOW", "i32", DEEP_WINDOW as i64),
        ("LOCAL_HEIGHT_BITS", "u32", LOCAL_HEIGHT_BITS as i64),
        ("PULL_LIMIT_BITS", "u32", PULL_LIMIT_BITS as i64),
        ("SUPPORT_DEPTH", "i32", SUPPORT_DEPTH as i64),
        ("DUST_MASS", "u32", DUST_MASS as i64),
        ("HEIGHT_ONE", "u32", HEIGHT_ONE as i64),
        ("MASS_TO_HEIGHT", "u32", MASS_TO_HEIGHT as i64),
        ("GRADIENT_WEIGHTS", "i32", GRADIENT_WEIGHTS as i64),
        ("DEEP_GRADIENT_REACH", "i32", DEEP_GRADIENT_REACH as i64),
        ("DEEP_GRADIENT_WEIGHTS", "i32", DEEP_GRADIENT_WEIGHTS as i64),
        ("FLUX_PART_BITS", "u32", FLUX_PART_BITS as i64),
        ("FLUX_PART_MAX", "u32", FLUX_PART_MAX as i64),
        ("ACC_WORDS", "u32", ACC_WORDS as i64),
        ("BRICK_COORD_BITS", "u32", BRICK_COORD_BITS as i64),
        ("BRICK_COORD_MASK", "u32", (MAX_BRICKS_PER_AXIS - 1) as i64),
    ]
}

/// The WGSL prelude of [`shared_constants`], which every assembled kernel starts with.
pub fn constants_prelude() -> String {
    let mut out = String::from("// Generated by loam-core from its Rust constants (shaders::shared_constants).\n");
    for (name, ty, value) in shared_constants() {
        let suffix = if ty == "u32" { "u" } else { "" };
        let _ = writeln!(out, "const {name}: {ty} = {value}{suffix};");
    }
    out
}

/// Assembles a kernel: the constants prelude, the layout's texel access, then `parts` in order,
/// rewritten for `layout`. Every compute kernel Loam compiles goes through here.
pub fn assemble(layout: TextureLayout, parts: &[&str]) -> String {
    let mut src = constants_prelude();
    src.push_str(layout.prelude());
    for part in parts {
        src.push_str(part);
    }
    layout.rewrite(&src)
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
    /// Both layouts.
    pub const ALL: [TextureLayout; 2] = [TextureLayout::Volume, TextureLayout::Layers];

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
