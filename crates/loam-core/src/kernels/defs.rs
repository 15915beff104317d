//! The declarations of every kernel (see the parent module for what a declaration holds).

use super::{Binding, BindingKind, EntryPoint, KernelDef};
use crate::model::WORKGROUP_EDGE;
use crate::shaders::{self, LIST_GROUP};

const fn b(binding: u32, name: &'static str, kind: BindingKind) -> Binding {
    Binding { binding, name, kind }
}

const BRICK_GROUP: [u32; 3] = [WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE];
const MASS_READ: BindingKind = BindingKind::GridRead(wgpu::TextureSampleType::Uint);
const VELOCITY_READ: BindingKind = BindingKind::GridRead(wgpu::TextureSampleType::Sint);
const MASS_WRITE: BindingKind = BindingKind::GridWrite(MASS_FORMAT);
const VELOCITY_WRITE: BindingKind = BindingKind::GridWrite(VELOCITY_FORMAT);
const READ_WRITE: BindingKind = BindingKind::Storage { read_only: false };
const READ_ONLY: BindingKind = BindingKind::Storage { read_only: true };
/// Uniforms read from a storage buffer: lavapipe (Mesa 22.3) recompiles, at every dispatch, and
/// never frees, a kernel whose uniform-buffer values it can fold into it (half its code, or a
/// loop's bound); the kernels that it did that to read theirs this way, but slope_apply, at
/// WebGPU's limit of storage buffers, which takes flow as an override instead (tests/memory.rs).
const UNIFORMS_IN_STORAGE: BindingKind = READ_ONLY;

/// Group 1 of every simulation kernel: the active bricks it runs on (`shaders/brick_list.wgsl`).
const BRICK_LIST_GROUP: &[Binding] = &[
    b(0, "bricks", BindingKind::Uniform),
    b(1, "brick_list", READ_ONLY),
    b(2, "brick_changed", READ_WRITE),
    b(3, "brick_overfull", READ_WRITE),
    b(4, "brick_occupied", READ_WRITE),
    b(5, "solid", READ_ONLY),
    b(6, "rock_near", READ_ONLY),
];

/// A kernel that reads one copy of the state and writes the other (bindings 0-4 of `loam.advect`,
/// which adds its flags after them): what loam-bench's roofline copy kernel declares.
#[cfg_attr(not(feature = "internals"), allow(dead_code))]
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
    entry_points: &[EntryPoint { name: "advect", label: "loam.advect", workgroup: BRICK_GROUP, groups: 2 }],
    overrides: &["ROCK", "MODEL", "K"],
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
        EntryPoint { name: "scatter", label: "loam.advect.scatter", workgroup: BRICK_GROUP, groups: 2 },
        EntryPoint { name: "resolve", label: "loam.advect.resolve", workgroup: BRICK_GROUP, groups: 2 },
    ],
    overrides: &["ROCK", "MODEL"],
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
    entry_points: &[EntryPoint { name: "wind", label: "loam.wind", workgroup: BRICK_GROUP, groups: 2 }],
    overrides: &["ROCK"],
    groups: &[
        &[
            b(0, "u", UNIFORMS_IN_STORAGE),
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
    entry_points: &[EntryPoint { name: "slope_heights", label: "loam.slope_heights", workgroup: BRICK_GROUP, groups: 2 }],
    overrides: &["ROCK", "FLOW"],
    groups: &[&[b(0, "u", UNIFORMS_IN_STORAGE), b(1, "mass_in", MASS_READ), b(2, "heights_out", MASS_WRITE)], BRICK_LIST_GROUP],
};

/// `loam.slope_flux`: what each voxel of a too-steep surface sends downhill (sand model).
pub const SLOPE_FLUX: KernelDef = KernelDef {
    label: "loam.slope_flux",
    parts: &[shaders::COMMON, shaders::BRICK_UNIFORMS, shaders::BRICK_LIST, shaders::SLOPE_FLUX, shaders::SLOPE],
    entry_points: &[EntryPoint { name: "slope_flux", label: "loam.slope_flux", workgroup: BRICK_GROUP, groups: 2 }],
    overrides: &["ROCK"],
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
        EntryPoint { name: "slope_apply", label: "loam.slope_apply", workgroup: BRICK_GROUP, groups: 2 },
        EntryPoint { name: "copy_back", label: "loam.slope_apply.copy_back", workgroup: BRICK_GROUP, groups: 2 },
    ],
    overrides: &["ROCK", "FLOW"],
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
        EntryPoint { name: "overflow", label: "loam.overflow", workgroup: BRICK_GROUP, groups: 2 },
        EntryPoint { name: "copy_back", label: "loam.overflow.copy_back", workgroup: BRICK_GROUP, groups: 2 },
    ],
    overrides: &["ROCK", "HEURISTIC"],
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
        EntryPoint { name: "plan_bricks", label: "loam.bricks", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
        EntryPoint { name: "prepare_bricks", label: "loam.bricks.prepare", workgroup: [1, 1, 1], groups: 1 },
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
        b(7, "occupied_last", READ_ONLY),
    ]],
};

/// `loam.brick_flags`: the per-brick flags that follow from each step's active bricks (the
/// overflow passes' start, occupancy, where scattering's resolve runs), the dispatch after
/// `loam.bricks` (the two as one would bind more storage buffers than WebGPU allows by default).
pub const BRICK_FLAGS: KernelDef = KernelDef {
    label: "loam.brick_flags",
    parts: &[shaders::BRICK_UNIFORMS, shaders::BRICK_FLAGS],
    entry_points: &[EntryPoint { name: "plan_brick_flags", label: "loam.brick_flags", workgroup: [LIST_GROUP, 1, 1], groups: 1 }],
    overrides: &[],
    groups: &[&[
        b(0, "bricks", BindingKind::Uniform),
        b(1, "brick_active", READ_ONLY),
        b(2, "overfull_end", READ_ONLY),
        b(3, "overfull_start", READ_WRITE),
        b(4, "occupied_last", READ_ONLY),
        b(5, "occupied_now", READ_WRITE),
        b(6, "must_resolve", READ_WRITE),
    ]],
};

/// `loam.overflow_bricks`: the list each overflow pass runs on, and its indirect arguments.
pub const OVERFLOW_BRICKS: KernelDef = KernelDef {
    label: "loam.overflow_bricks",
    parts: &[shaders::BRICK_UNIFORMS, shaders::OVERFLOW_BRICKS],
    entry_points: &[
        EntryPoint { name: "plan_overflow", label: "loam.overflow_bricks", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
        EntryPoint { name: "prepare_overflow", label: "loam.overflow_bricks.prepare", workgroup: [1, 1, 1], groups: 1 },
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
        EntryPoint { name: "plan_resolve", label: "loam.resolve_bricks", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
        EntryPoint { name: "prepare_resolve", label: "loam.resolve_bricks.prepare", workgroup: [1, 1, 1], groups: 1 },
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
        EntryPoint { name: "plan_slope_heights", label: "loam.slope_bricks.heights", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
        EntryPoint { name: "plan_slope_flux", label: "loam.slope_bricks.flux", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
        EntryPoint { name: "plan_slope_apply", label: "loam.slope_bricks.apply", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
        EntryPoint { name: "prepare_slope", label: "loam.slope_bricks.prepare", workgroup: [1, 1, 1], groups: 1 },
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
    entry_points: &[EntryPoint { name: "brush", label: "loam.brush", workgroup: BRICK_GROUP, groups: 1 }],
    overrides: &[],
    groups: &[&[
        b(0, "u", UNIFORMS_IN_STORAGE),
        b(1, "mass_in", MASS_READ),
        b(2, "velocity_in", VELOCITY_READ),
        b(3, "mass_out", MASS_WRITE),
        b(4, "velocity_out", VELOCITY_WRITE),
        b(5, "stroke", UNIFORMS_IN_STORAGE),
        b(6, "amounts", READ_ONLY),
        b(7, "moved", READ_WRITE),
        b(8, "changed_next", READ_WRITE),
        b(9, "bricks", BindingKind::Uniform),
        b(10, "occupied", READ_WRITE),
    ]],
};

/// `loam.body`: kinematic bodies in the sand (body_push → body_settle at the start of a step,
/// body_contact at its end; see `body.rs`).
pub const BODY: KernelDef = KernelDef {
    label: "loam.body",
    parts: &[shaders::COMMON, shaders::BRICK_UNIFORMS, shaders::BODY],
    entry_points: &[
        EntryPoint { name: "body_push", label: "loam.body.push", workgroup: BRICK_GROUP, groups: 1 },
        EntryPoint { name: "body_settle", label: "loam.body.settle", workgroup: BRICK_GROUP, groups: 1 },
        EntryPoint { name: "body_contact", label: "loam.body.contact", workgroup: BRICK_GROUP, groups: 1 },
    ],
    overrides: &[],
    groups: &[&[
        b(0, "u", BindingKind::Uniform),
        b(1, "mass_in", MASS_READ),
        b(2, "velocity_in", VELOCITY_READ),
        b(3, "mass_out", MASS_WRITE),
        b(4, "velocity_out", VELOCITY_WRITE),
        b(5, "header", READ_ONLY),
        b(6, "bodies", READ_ONLY),
        b(7, "masks", READ_ONLY),
        b(8, "body_acc", READ_WRITE),
        b(9, "forces", READ_WRITE),
        b(10, "solid", READ_ONLY),
        b(11, "changed_next", READ_WRITE),
        b(12, "occupied", READ_WRITE),
        b(13, "bricks", BindingKind::Uniform),
    ]],
};

/// `loam.surface`: marching cubes (classify or classify_blocks → compact → prepare_generate →
/// generate → prepare_draw).
pub const SURFACE: KernelDef = KernelDef {
    label: "loam.surface",
    parts: &[shaders::MARCHING_CUBES],
    entry_points: &[
        EntryPoint { name: "classify", label: "loam.surface.classify", workgroup: BRICK_GROUP, groups: 1 },
        EntryPoint { name: "prepare_generate", label: "loam.surface.prepare_generate", workgroup: [1, 1, 1], groups: 2 },
        EntryPoint { name: "generate", label: "loam.surface.generate", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
        EntryPoint { name: "prepare_draw", label: "loam.surface.prepare_draw", workgroup: [1, 1, 1], groups: 1 },
        EntryPoint { name: "classify_blocks", label: "loam.surface.classify_blocks", workgroup: BRICK_GROUP, groups: 3 },
        EntryPoint { name: "compact", label: "loam.surface.compact", workgroup: [LIST_GROUP, 1, 1], groups: 1 },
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
#[cfg_attr(not(feature = "internals"), allow(dead_code))]
pub const ALL: [&KernelDef; 15] = [
    &ADVECT,
    &ADVECT_SCATTER,
    &WIND,
    &SLOPE_HEIGHTS,
    &SLOPE_FLUX,
    &SLOPE_APPLY,
    &OVERFLOW,
    &BRICKS,
    &BRICK_FLAGS,
    &OVERFLOW_BRICKS,
    &RESOLVE_BRICKS,
    &SLOPE_BRICKS,
    &BRUSH,
    &BODY,
    &SURFACE,
];
