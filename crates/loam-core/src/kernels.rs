//! The kernel registry: every compute kernel Loam compiles is declared here once — its label,
//! WGSL parts, entry points with their workgroup sizes, override constants and bindings — and
//! its bind-group layouts and pipelines are built from that declaration. `tests/shaders.rs`
//! checks each declaration against naga's reflection of the assembled WGSL (bindings, their
//! types, workgroup sizes, overrides), so a kernel and its table cannot drift apart.

use crate::shaders::{self, TextureLayout, BRICK, LIST_GROUP};

/// What a binding holds, as the host sees it.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum BindingKind {
    /// A uniform buffer.
    Uniform,
    /// A grid texture read with `textureLoad` (3D, or a 2D array on GL).
    GridRead(wgpu::TextureSampleType),
    /// A write-only grid storage texture of this format.
    GridWrite(wgpu::TextureFormat),
    /// A storage buffer.
    Storage {
        /// Read-only in the shader.
        read_only: bool,
    },
}

/// One binding of a kernel's bind group.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct Binding {
    /// `@binding(n)`.
    pub binding: u32,
    /// The WGSL variable's name.
    pub name: &'static str,
    /// What it holds.
    pub kind: BindingKind,
}

/// One entry point of a kernel module.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct EntryPoint {
    /// The WGSL function (the CPU reference has the same name).
    pub name: &'static str,
    /// `@workgroup_size`.
    pub workgroup: [u32; 3],
    /// Bind groups the entry point uses: groups `0..groups` of the kernel.
    pub groups: usize,
}

/// A compute kernel: one WGSL module and everything needed to build its pipelines.
#[derive(Copy, Clone, Debug)]
pub struct KernelDef {
    /// Label prefix of the module, layouts and pipelines (`loam.advect`).
    pub label: &'static str,
    /// WGSL parts after the generated preludes, concatenated in order.
    pub parts: &'static [&'static str],
    /// Entry points.
    pub entry_points: &'static [EntryPoint],
    /// Pipeline-overridable constants (`override NAME`).
    pub overrides: &'static [&'static str],
    /// Bindings of each bind group, group 0 first.
    pub groups: &'static [&'static [Binding]],
}

const fn b(binding: u32, name: &'static str, kind: BindingKind) -> Binding {
    Binding { binding, name, kind }
}

const BRICK_GROUP: [u32; 3] = [BRICK, BRICK, BRICK];
const MASS_READ: BindingKind = BindingKind::GridRead(wgpu::TextureSampleType::Uint);
const VELOCITY_READ: BindingKind = BindingKind::GridRead(wgpu::TextureSampleType::Sint);
const MASS_WRITE: BindingKind = BindingKind::GridWrite(MASS_FORMAT);
const VELOCITY_WRITE: BindingKind = BindingKind::GridWrite(VELOCITY_FORMAT);
const READ_WRITE: BindingKind = BindingKind::Storage { read_only: false };
const READ_ONLY: BindingKind = BindingKind::Storage { read_only: true };

/// Group 1 of every simulation kernel: the active bricks it runs on (`shaders/brick_list.wgsl`).
const BRICK_LIST_GROUP: &[Binding] = &[
    b(0, "bricks", BindingKind::Uniform),
    b(1, "brick_list", READ_ONLY),
    b(2, "brick_changed", READ_WRITE),
    b(3, "brick_overfull", READ_WRITE),
    b(4, "brick_occupied", READ_WRITE),
];

/// A kernel that reads one copy of the state and writes the other (bindings 0-4 of `loam.advect`,
/// which adds its flags after them): what loam-bench's roofline copy kernel declares.
pub const STATE_PAIR: &[Binding] = &[
    b(0, "u", BindingKind::Uniform),
    b(1, "mass_in", MASS_READ),
    b(2, "velocity_in", VELOCITY_READ),
    b(3, "mass_out", MASS_WRITE),
    b(4, "velocity_out", VELOCITY_WRITE),
];

/// Texture format of the mass field.
pub const MASS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
/// Texture format of the velocity field.
pub const VELOCITY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Sint;

/// `loam.advect`: soil advection and gravity (override `K`, the neighbourhood).
pub const ADVECT: KernelDef = KernelDef {
    label: "loam.advect",
    parts: &[shaders::COMMON, shaders::BRICK_UNIFORMS, shaders::BRICK_LIST, shaders::CONTACT, shaders::SLOPE_FLAGS, shaders::ADVECT],
    entry_points: &[EntryPoint { name: "advect", workgroup: BRICK_GROUP, groups: 2 }],
    overrides: &["MODEL", "K"],
    groups: &[
        &[
            b(0, "u", BindingKind::Uniform),
            b(1, "mass_in", MASS_READ),
            b(2, "velocity_in", VELOCITY_READ),
            b(3, "mass_out", MASS_WRITE),
            b(4, "velocity_out", VELOCITY_WRITE),
            b(5, "slope_resting", READ_WRITE),
        ],
        BRICK_LIST_GROUP,
    ],
};

/// `loam.advect_scatter`: advection whose cost does not depend on K (scatter → resolve).
pub const ADVECT_SCATTER: KernelDef = KernelDef {
    label: "loam.advect_scatter",
    parts: &[shaders::COMMON, shaders::BRICK_UNIFORMS, shaders::BRICK_LIST, shaders::CONTACT, shaders::SLOPE_FLAGS, shaders::ADVECT_SCATTER],
    entry_points: &[
        EntryPoint { name: "scatter", workgroup: BRICK_GROUP, groups: 2 },
        EntryPoint { name: "resolve", workgroup: BRICK_GROUP, groups: 2 },
    ],
    overrides: &["MODEL"],
    groups: &[
        &[
            b(0, "u", BindingKind::Uniform),
            b(1, "mass_in", MASS_READ),
            b(2, "velocity_in", VELOCITY_READ),
            b(3, "mass_out", MASS_WRITE),
            b(4, "velocity_out", VELOCITY_WRITE),
            b(5, "acc", READ_WRITE),
            b(6, "brick_active", READ_ONLY),
            b(7, "must_resolve", READ_WRITE),
            b(8, "slope_resting", READ_WRITE),
        ],
        BRICK_LIST_GROUP,
    ],
};

/// `loam.wind`: wind on exposed voxels.
pub const WIND: KernelDef = KernelDef {
    label: "loam.wind",
    parts: &[shaders::COMMON, shaders::BRICK_UNIFORMS, shaders::BRICK_LIST, shaders::WIND],
    entry_points: &[EntryPoint { name: "wind", workgroup: BRICK_GROUP, groups: 2 }],
    overrides: &[],
    groups: &[
        &[
            b(0, "u", BindingKind::Uniform),
            b(1, "mass_in", MASS_READ),
            b(2, "velocity_in", VELOCITY_READ),
            b(3, "velocity_out", VELOCITY_WRITE),
        ],
        BRICK_LIST_GROUP,
    ],
};

/// Texture format of the sand model's slope flux (`loam.slope_flux`): eight 16-bit parts.
pub const FLUX_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;

/// `loam.slope_heights`: the local heights the slope kernels read (sand model).
pub const SLOPE_HEIGHTS: KernelDef = KernelDef {
    label: "loam.slope_heights",
    parts: &[shaders::COMMON, shaders::BRICK_UNIFORMS, shaders::BRICK_LIST, shaders::SLOPE_HEIGHTS],
    entry_points: &[EntryPoint { name: "slope_heights", workgroup: BRICK_GROUP, groups: 2 }],
    overrides: &[],
    groups: &[&[b(0, "u", BindingKind::Uniform), b(1, "mass_in", MASS_READ), b(2, "heights_out", MASS_WRITE)], BRICK_LIST_GROUP],
};

/// `loam.slope_flux`: what each voxel of a too-steep surface sends downhill (sand model).
pub const SLOPE_FLUX: KernelDef = KernelDef {
    label: "loam.slope_flux",
    parts: &[shaders::COMMON, shaders::BRICK_UNIFORMS, shaders::BRICK_LIST, shaders::SLOPE_FLUX, shaders::SLOPE],
    entry_points: &[EntryPoint { name: "slope_flux", workgroup: BRICK_GROUP, groups: 2 }],
    overrides: &[],
    groups: &[
        &[
            b(0, "u", BindingKind::Uniform),
            b(1, "mass_in", MASS_READ),
            b(2, "velocity_in", VELOCITY_READ),
            b(3, "flux_out", BindingKind::GridWrite(FLUX_FORMAT)),
            b(4, "heights_in", MASS_READ),
            b(5, "slope_sending", READ_WRITE),
        ],
        BRICK_LIST_GROUP,
    ],
};

/// `loam.slope_apply`: moves what `loam.slope_flux` sends, then sand's sliding and friction.
pub const SLOPE_APPLY: KernelDef = KernelDef {
    label: "loam.slope_apply",
    parts: &[shaders::COMMON, shaders::BRICK_UNIFORMS, shaders::BRICK_LIST, shaders::SLOPE_APPLY, shaders::SLOPE],
    entry_points: &[
        EntryPoint { name: "slope_apply", workgroup: BRICK_GROUP, groups: 2 },
        EntryPoint { name: "copy_back", workgroup: BRICK_GROUP, groups: 2 },
    ],
    overrides: &[],
    groups: &[
        &[
            b(0, "u", BindingKind::Uniform),
            b(1, "mass_in", MASS_READ),
            b(2, "velocity_in", VELOCITY_READ),
            b(3, "flux_in", MASS_READ),
            b(4, "mass_out", MASS_WRITE),
            b(5, "velocity_out", VELOCITY_WRITE),
            b(6, "heights_in", MASS_READ),
            b(7, "slope_resting", READ_ONLY),
            b(8, "slope_sending", READ_ONLY),
        ],
        BRICK_LIST_GROUP,
    ],
};

/// `loam.overflow`: one overflow pass (override `HEURISTIC`).
pub const OVERFLOW: KernelDef = KernelDef {
    label: "loam.overflow",
    parts: &[shaders::COMMON, shaders::BRICK_UNIFORMS, shaders::BRICK_LIST, shaders::OVERFLOW],
    entry_points: &[
        EntryPoint { name: "overflow", workgroup: BRICK_GROUP, groups: 2 },
        EntryPoint { name: "copy_back", workgroup: BRICK_GROUP, groups: 2 },
    ],
    overrides: &["HEURISTIC"],
    groups: &[
        &[b(0, "u", BindingKind::Uniform), b(1, "mass_in", MASS_READ), b(2, "mass_out", MASS_WRITE)],
        BRICK_LIST_GROUP,
    ],
};

/// `loam.bricks`: each step's list of active bricks and the indirect arguments over it.
pub const BRICKS: KernelDef = KernelDef {
    label: "loam.bricks",
    parts: &[shaders::BRICK_UNIFORMS, shaders::BRICKS],
    entry_points: &[
        EntryPoint { name: "plan_bricks", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
        EntryPoint { name: "prepare_bricks", workgroup: [1, 1, 1], groups: 1 },
    ],
    overrides: &[],
    groups: &[&[
        b(0, "bricks", BindingKind::Uniform),
        b(1, "changed_last", READ_ONLY),
        b(2, "changed_now", READ_WRITE),
        b(3, "active_list", READ_WRITE),
        b(4, "source_list", READ_WRITE),
        b(5, "brick_active", READ_WRITE),
        b(6, "dispatch_args", READ_WRITE),
        b(7, "overfull_end", READ_ONLY),
        b(8, "overfull_start", READ_WRITE),
        b(9, "occupied_last", READ_ONLY),
        b(10, "occupied_now", READ_WRITE),
        b(11, "must_resolve", READ_WRITE),
    ]],
};

/// `loam.overflow_bricks`: the list each overflow pass runs on, and its indirect arguments.
pub const OVERFLOW_BRICKS: KernelDef = KernelDef {
    label: "loam.overflow_bricks",
    parts: &[shaders::BRICK_UNIFORMS, shaders::OVERFLOW_BRICKS],
    entry_points: &[
        EntryPoint { name: "plan_overflow", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
        EntryPoint { name: "prepare_overflow", workgroup: [1, 1, 1], groups: 1 },
    ],
    overrides: &[],
    groups: &[&[
        b(0, "bricks", BindingKind::Uniform),
        b(1, "overfull_last", READ_ONLY),
        b(2, "overfull_next", READ_WRITE),
        b(3, "overflow_list", READ_WRITE),
        b(4, "overflow_args", READ_WRITE),
    ]],
};

/// `loam.resolve_bricks`: the bricks scattering advection's resolve runs on, and its arguments.
pub const RESOLVE_BRICKS: KernelDef = KernelDef {
    label: "loam.resolve_bricks",
    parts: &[shaders::BRICK_UNIFORMS, shaders::RESOLVE_BRICKS],
    entry_points: &[
        EntryPoint { name: "plan_resolve", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
        EntryPoint { name: "prepare_resolve", workgroup: [1, 1, 1], groups: 1 },
    ],
    overrides: &[],
    groups: &[&[
        b(0, "bricks", BindingKind::Uniform),
        b(1, "brick_active", READ_ONLY),
        b(2, "must_resolve", READ_ONLY),
        b(3, "resolve_list", READ_WRITE),
        b(4, "resolve_args", READ_WRITE),
    ]],
};

/// `loam.slope_bricks`: the bricks the sand model's slope kernels run on, and their arguments.
pub const SLOPE_BRICKS: KernelDef = KernelDef {
    label: "loam.slope_bricks",
    parts: &[shaders::BRICK_UNIFORMS, shaders::SLOPE_BRICKS],
    entry_points: &[
        EntryPoint { name: "plan_slope_heights", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
        EntryPoint { name: "plan_slope_flux", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
        EntryPoint { name: "plan_slope_apply", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
        EntryPoint { name: "prepare_slope", workgroup: [1, 1, 1], groups: 1 },
    ],
    overrides: &[],
    groups: &[&[
        b(0, "bricks", BindingKind::Uniform),
        b(1, "brick_active", READ_ONLY),
        b(2, "slope_resting", READ_ONLY),
        b(3, "slope_sending", READ_ONLY),
        b(4, "slope_list", READ_WRITE),
        b(5, "slope_args", READ_WRITE),
    ]],
};

/// `loam.brush`: a brush stroke (pour or dig) applied on the GPU.
pub const BRUSH: KernelDef = KernelDef {
    label: "loam.brush",
    parts: &[shaders::COMMON, shaders::BRICK_UNIFORMS, shaders::BRUSH],
    entry_points: &[EntryPoint { name: "brush", workgroup: BRICK_GROUP, groups: 1 }],
    overrides: &[],
    groups: &[&[
        b(0, "u", BindingKind::Uniform),
        b(1, "mass_in", MASS_READ),
        b(2, "velocity_in", VELOCITY_READ),
        b(3, "mass_out", MASS_WRITE),
        b(4, "velocity_out", VELOCITY_WRITE),
        b(5, "stroke", BindingKind::Uniform),
        b(6, "amounts", READ_ONLY),
        b(7, "moved", READ_WRITE),
        b(8, "woken", READ_WRITE),
        b(9, "bricks", BindingKind::Uniform),
        b(10, "occupied", READ_WRITE),
    ]],
};

/// `loam.surface`: marching cubes (classify or classify_blocks → compact → prepare_generate →
/// generate → prepare_draw).
pub const SURFACE: KernelDef = KernelDef {
    label: "loam.surface",
    parts: &[shaders::MARCHING_CUBES],
    entry_points: &[
        EntryPoint { name: "classify", workgroup: BRICK_GROUP, groups: 1 },
        EntryPoint { name: "prepare_generate", workgroup: [1, 1, 1], groups: 2 },
        EntryPoint { name: "generate", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
        EntryPoint { name: "prepare_draw", workgroup: [1, 1, 1], groups: 1 },
        EntryPoint { name: "classify_blocks", workgroup: BRICK_GROUP, groups: 3 },
        EntryPoint { name: "compact", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
    ],
    overrides: &[],
    groups: &[
        &[
            b(0, "u", BindingKind::Uniform),
            b(1, "tables", BindingKind::Uniform),
            b(2, "mass", MASS_READ),
            b(3, "counters", READ_WRITE),
            b(4, "active_cells", READ_WRITE),
            b(5, "cases", READ_WRITE),
            b(6, "vertices", READ_WRITE),
            b(7, "draw_args", READ_WRITE),
        ],
        &[b(0, "dispatch_args", READ_WRITE)],
        &[b(0, "blocks", READ_ONLY)],
    ],
};

/// Every kernel of loam-core (the naga test walks this list).
pub const ALL: [&KernelDef; 13] = [
    &ADVECT,
    &ADVECT_SCATTER,
    &WIND,
    &SLOPE_HEIGHTS,
    &SLOPE_FLUX,
    &SLOPE_APPLY,
    &OVERFLOW,
    &BRICKS,
    &OVERFLOW_BRICKS,
    &RESOLVE_BRICKS,
    &SLOPE_BRICKS,
    &BRUSH,
    &SURFACE,
];

impl Binding {
    /// The wgpu layout entry of this binding for grids in `layout`.
    pub fn layout_entry(&self, layout: TextureLayout) -> wgpu::BindGroupLayoutEntry {
        let buffer = |ty| wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None };
        let ty = match self.kind {
            BindingKind::Uniform => buffer(wgpu::BufferBindingType::Uniform),
            BindingKind::Storage { read_only } => buffer(wgpu::BufferBindingType::Storage { read_only }),
            BindingKind::GridRead(sample_type) => {
                wgpu::BindingType::Texture { sample_type, view_dimension: layout.view_dimension(), multisampled: false }
            }
            BindingKind::GridWrite(format) => wgpu::BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format,
                view_dimension: layout.view_dimension(),
            },
        };
        wgpu::BindGroupLayoutEntry { binding: self.binding, visibility: wgpu::ShaderStages::COMPUTE, ty, count: None }
    }
}

impl KernelDef {
    /// The kernel's full WGSL for `layout` (see [`shaders::assemble`]).
    pub fn source(&self, layout: TextureLayout) -> String {
        shaders::assemble(layout, self.parts)
    }

    /// The entry point called `name`.
    pub fn entry(&self, name: &str) -> Option<&EntryPoint> {
        self.entry_points.iter().find(|e| e.name == name)
    }

    /// The kernel's bind-group layouts for grids in `layout`, group 0 first.
    pub fn bind_group_layouts(&self, device: &wgpu::Device, layout: TextureLayout) -> Vec<wgpu::BindGroupLayout> {
        self.groups
            .iter()
            .enumerate()
            .map(|(g, bindings)| {
                let entries: Vec<_> = bindings.iter().map(|b| b.layout_entry(layout)).collect();
                let label = format!("{}.group{g}", self.label);
                device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(&label), entries: &entries })
            })
            .collect()
    }

    /// Compiles the module for `layout`.
    pub fn module(&self, device: &wgpu::Device, layout: TextureLayout) -> wgpu::ShaderModule {
        device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(self.label),
            source: wgpu::ShaderSource::Wgsl(self.source(layout).into()),
        })
    }

    /// A pipeline of entry point `entry` labelled `label`, with override `constants`, over the
    /// kernel's first `groups` bind-group layouts (`layouts` from [`KernelDef::bind_group_layouts`]).
    ///
    /// # Panics
    /// If `entry` is not one of the kernel's entry points: the registry is static, so that is a
    /// bug in Loam, not bad input.
    pub fn pipeline(
        &self,
        device: &wgpu::Device,
        module: &wgpu::ShaderModule,
        layouts: &[wgpu::BindGroupLayout],
        entry: &str,
        label: &str,
        constants: &[(&str, f64)],
    ) -> wgpu::ComputePipeline {
        let groups = self.entry(entry).unwrap_or_else(|| panic!("{}: no entry point {entry}", self.label)).groups;
        let groups: Vec<Option<&wgpu::BindGroupLayout>> = layouts[..groups].iter().map(Some).collect();
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &groups,
            immediate_size: 0,
        });
        device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(label),
            layout: Some(&pipeline_layout),
            module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
            cache: None,
        })
    }
}
