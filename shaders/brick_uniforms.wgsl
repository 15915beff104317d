// loam: how the grid is tiled in bricks (BrickUniforms in loam-core's gpu/bricks.rs).
struct BrickUniforms {
    // Bricks per axis.
    grid: vec3<u32>,
    // Voxels per brick edge: a multiple of BRICK.
    edge: u32,
    // Workgroups per brick edge: edge / BRICK.
    groups_edge: u32,
    // How far (in bricks) a change reaches in one step: advection's K, wind and the passes.
    reach: u32,
    // Bricks in the grid.
    total: u32,
    // How far (in bricks) advection's sources lie from the voxels they reach: ceil(K / edge).
    source_reach: u32,
};
