// loam.marching_cubes: the soil surface from the mass field (Lorensen & Cline 1987, Bourke's
// corner and edge numbering). CPU reference: crates/loam-core/src/surface/cpu.rs.
// Preceded by the layout prelude (load_u); loam-core dispatches, in order:
//   classify          one invocation per cell, cells -1..size per axis (samples outside are 0):
//                     its case (which corners are outside) into `cases`, and each cell that
//                     holds surface appended to `active_cells`; or, when only some of the mass
//                     changed, classify_blocks (the cases of the 4^3 blocks of cells whose
//                     samples changed; the others keep the last extraction's) then compact (one
//                     invocation per cell: the active list from `cases`)
//   prepare_generate  one invocation: the indirect dispatch of `generate`
//   generate          one invocation per active cell: reserves its triangles with an atomic and
//                     writes those that fit the vertex buffer
//   prepare_draw      one invocation: the indirect draw arguments
// Both lists count what they needed (counters) and never write past their capacity.

// MASS_ONE, WORKGROUP_EDGE, LIST_GROUP and MAX_GROUPS come from the generated constants prelude.
const MASS_ONE_F: f32 = f32(MASS_ONE);

// Mirrors surface::gpu::SurfaceUniforms.
struct SurfaceUniforms {
    size: vec3<u32>,
    iso: f32,
    // size + 1 per axis.
    cells: vec3<u32>,
    active_capacity: u32,
    triangle_capacity: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
};

// surface::tables::Tables::gpu_words.
struct Tables {
    // Per case: triangle count, edge mask, edges 0..7 and 8..14 of the list (4 bits each).
    cases: array<vec4<u32>, 256>,
    // Per edge e, in edges[e / 4][e % 4]: low corner | axis << 4.
    edges: array<vec4<u32>, 3>,
};

struct SurfaceVertex {
    position: vec4<f32>,
    normal: vec4<f32>,
};

@group(0) @binding(0) var<uniform> u: SurfaceUniforms;
@group(0) @binding(1) var<uniform> tables: Tables;
@group(0) @binding(2) var mass: texture_3d<u32>;
// [0] active cells needed, [1] triangles needed.
@group(0) @binding(3) var<storage, read_write> counters: array<atomic<u32>, 2>;
// Active cell: (x | y << 16, z | case << 16), cell coordinates + 1.
@group(0) @binding(4) var<storage, read_write> active_cells: array<vec2<u32>>;
// The case of every cell, kept between extractions (cell index x + cells.x * (y + cells.y * z)).
@group(0) @binding(5) var<storage, read_write> cases: array<u32>;
@group(0) @binding(6) var<storage, read_write> vertices: array<SurfaceVertex>;
@group(0) @binding(7) var<storage, read_write> draw_args: array<u32, 4>;
// In its own group, bound only for prepare_generate: generate reads it as its indirect arguments.
@group(1) @binding(0) var<storage, read_write> dispatch_args: array<u32, 3>;
// For classify_blocks: [count, blocks of cells packed x | y << 10 | z << 20...].
@group(2) @binding(0) var<storage, read> blocks: array<u32>;

fn density(p: vec3<i32>) -> f32 {
    if any(p < vec3<i32>(0)) || any(p >= vec3<i32>(u.size)) {
        return 0.0;
    }
    return f32(load_u(mass, p).x) / MASS_ONE_F;
}

// Offset of corner i (Bourke's numbering) from the cell's lowest corner.
fn corner(i: u32) -> vec3<i32> {
    return vec3<i32>(i32((i ^ (i >> 1u)) & 1u), i32((i >> 1u) & 1u), i32((i >> 2u) & 1u));
}

fn unit_axis(axis: u32) -> vec3<i32> {
    return vec3<i32>(select(0, 1, axis == 0u), select(0, 1, axis == 1u), select(0, 1, axis == 2u));
}

fn gradient(p: vec3<i32>) -> vec3<f32> {
    let dx = vec3<i32>(1, 0, 0);
    let dy = vec3<i32>(0, 1, 0);
    let dz = vec3<i32>(0, 0, 1);
    return vec3<f32>(
        0.5 * (density(p + dx) - density(p - dx)),
        0.5 * (density(p + dy) - density(p - dy)),
        0.5 * (density(p + dz) - density(p - dz)),
    );
}

// Inside the soil iff density > iso: a tie is outside, in every cell.
fn inside(d: f32) -> bool {
    return d > u.iso;
}

fn cell_index(gid: vec3<u32>) -> u32 {
    return gid.x + u.cells.x * (gid.y + u.cells.y * gid.z);
}

// The case of the cell stored at gid (cell gid - 1), kept in `cases`.
fn classify_cell(gid: vec3<u32>) -> u32 {
    let c = vec3<i32>(gid) - vec3<i32>(1);
    var case_index = 0u;
    for (var i = 0u; i < 8u; i++) {
        if !inside(density(c + corner(i))) {
            case_index |= 1u << i;
        }
    }
    cases[cell_index(gid)] = case_index;
    return case_index;
}

fn append_active(gid: vec3<u32>, case_index: u32) {
    if case_index == 0u || case_index == 255u {
        return;
    }
    let slot = atomicAdd(&counters[0], 1u);
    if slot < u.active_capacity {
        active_cells[slot] = vec2<u32>(gid.x | (gid.y << 16u), gid.z | (case_index << 16u));
    }
}

// Every cell: its case, and the active list in the same pass (no compact needed).
@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn classify(@builtin(global_invocation_id) gid: vec3<u32>) {
    if any(gid >= u.cells) {
        return;
    }
    append_active(gid, classify_cell(gid));
}

@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn classify_blocks(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let w = wg.x + wg.y * ng.x;
    if w >= blocks[0] {
        return;
    }
    let p = blocks[1u + w];
    let gid = vec3<u32>(p & BRICK_COORD_MASK, (p >> BRICK_COORD_BITS) & BRICK_COORD_MASK, p >> (2u * BRICK_COORD_BITS)) * WORKGROUP_EDGE + lid;
    if any(gid >= u.cells) {
        return;
    }
    _ = classify_cell(gid);
}

@compute @workgroup_size(LIST_GROUP)
fn compact(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = id.x + id.y * groups.x * LIST_GROUP;
    if i >= u.cells.x * u.cells.y * u.cells.z {
        return;
    }
    let case_index = cases[i];
    if case_index == 0u || case_index == 255u {
        return;
    }
    let plane = u.cells.x * u.cells.y;
    append_active(vec3<u32>(i % u.cells.x, (i / u.cells.x) % u.cells.y, i / plane), case_index);
}

@compute @workgroup_size(1)
fn prepare_generate() {
    let n = min(atomicLoad(&counters[0]), u.active_capacity);
    let groups = (n + LIST_GROUP - 1u) / LIST_GROUP;
    dispatch_args[0] = min(groups, MAX_GROUPS);
    dispatch_args[1] = max(1u, (groups + MAX_GROUPS - 1u) / MAX_GROUPS);
    dispatch_args[2] = 1u;
}

// The vertex on edge e of the cell at c, interpolated from the edge's lower corner.
fn edge_vertex(c: vec3<i32>, e: u32) -> SurfaceVertex {
    let info = tables.edges[e >> 2u][e & 3u];
    let axis = info >> 4u;
    let step = unit_axis(axis);
    let lo = c + corner(info & 15u);
    let hi = lo + step;
    let d_lo = density(lo);
    let d_hi = density(hi);
    let t = (u.iso - d_lo) / (d_hi - d_lo);
    let position = vec3<f32>(lo) + vec3<f32>(step) * t;
    let g_lo = gradient(lo);
    let g_hi = gradient(hi);
    let g = g_lo + (g_hi - g_lo) * t;
    let len2 = dot(g, g);
    var normal: vec3<f32>;
    if len2 > 1e-20 {
        normal = -g / sqrt(len2);
    } else {
        // No gradient: the edge's direction from the soil corner to the empty one.
        normal = vec3<f32>(step) * select(1.0, -1.0, inside(d_hi));
    }
    return SurfaceVertex(vec4<f32>(position, 1.0), vec4<f32>(normal, 0.0));
}

fn list_edge(entry: vec4<u32>, n: u32) -> u32 {
    if n < 8u {
        return (entry.z >> (4u * n)) & 15u;
    }
    return (entry.w >> (4u * (n - 8u))) & 15u;
}

@compute @workgroup_size(LIST_GROUP)
fn generate(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * LIST_GROUP;
    if i >= min(atomicLoad(&counters[0]), u.active_capacity) {
        return;
    }
    let cell = active_cells[i];
    let c = vec3<i32>(vec3<u32>(cell.x & 0xFFFFu, cell.x >> 16u, cell.y & 0xFFFFu)) - vec3<i32>(1);
    let entry = tables.cases[cell.y >> 16u];
    let count = entry.x;
    let base = atomicAdd(&counters[1], count);
    for (var t = 0u; t < count; t++) {
        let slot = base + t;
        if slot >= u.triangle_capacity {
            return;
        }
        for (var k = 0u; k < 3u; k++) {
            vertices[3u * slot + k] = edge_vertex(c, list_edge(entry, 3u * t + k));
        }
    }
}

@compute @workgroup_size(1)
fn prepare_draw() {
    let triangles = min(atomicLoad(&counters[1]), u.triangle_capacity);
    draw_args[0] = 3u * triangles;
    draw_args[1] = 1u;
    draw_args[2] = 0u;
    draw_args[3] = 0u;
}
