// loam: how the grid is tiled in bricks (BrickUniforms in loam-core's gpu/bricks.rs).
struct BrickUniforms {
    // Bricks per axis.
    grid: vec3<u32>,
    // Voxels per brick edge: a multiple of WORKGROUP_EDGE.
    edge: u32,
    // Workgroups per brick edge: edge / WORKGROUP_EDGE.
    groups_edge: u32,
    // How far (in bricks) a change reaches in one step: advection's K, wind and the passes.
    reach: u32,
    // Bricks in the grid.
    total: u32,
    // How far (in bricks) advection's sources lie from the voxels they reach: ceil(K / edge).
    source_reach: u32,
    // How much further (in bricks) a change reaches upward: the sand model's rest looks down.
    lift: u32,
    // 1 when the grid holds rock (`solid`, brick_list.wgsl): else no kernel loads it.
    rock: u32,
    // How much further (in bricks) a change reaches downward: the sand model's pull reads the
    // deep heights, DEEP_WINDOW levels up and down.
    sink: u32,
    _pad2: u32,
};

// A brick on a list: its coordinates packed in 10 bits each (x, then y, then z), so that the
// kernels find their voxels with shifts rather than divisions.
fn pack_brick(c: vec3<u32>) -> u32 {
    return c.x | (c.y << BRICK_COORD_BITS) | (c.z << (2u * BRICK_COORD_BITS));
}

fn unpack_brick(p: u32) -> vec3<u32> {
    return vec3<u32>(p & BRICK_COORD_MASK, (p >> BRICK_COORD_BITS) & BRICK_COORD_MASK, p >> (2u * BRICK_COORD_BITS));
}

// The brick of invocation `gid` of a one-invocation-per-brick pass of `ng` workgroups.
fn brick_of_invocation(gid: vec3<u32>, ng: vec3<u32>) -> u32 {
    return gid.x + gid.y * ng.x * LIST_GROUP;
}

// The coordinates of brick `b` (x fastest).
fn brick_coords(b: u32, g: vec3<u32>) -> vec3<u32> {
    return vec3<u32>(b % g.x, (b / g.x) % g.y, b / (g.x * g.y));
}

// Indirect dispatch arguments over `listed` bricks: groups_edge^3 workgroups each, at most
// MAX_GROUPS per dimension.
fn list_args(listed: u32, groups_edge: u32) -> vec3<u32> {
    let groups = listed * groups_edge * groups_edge * groups_edge;
    let x = min(groups, MAX_GROUPS);
    return vec3<u32>(x, select(1u, (groups + x - 1u) / max(x, 1u), x > 0u), 1u);
}
