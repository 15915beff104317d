//! How a grid is tiled in bricks, the unit whose activity a world tracks: the tiling's sizes,
//! how far one step's change reaches in bricks, and the packing of a brick on a list. Shared by
//! the GPU world's brick lists ([`crate::gpu::bricks`]) and their CPU port ([`crate::cpu::bricks`]).

use crate::model::{Model, BRICK_COORD_BITS, DEEP_WINDOW, MAX_BRICKS_PER_AXIS, MAX_BRICK_EDGE, SLOPE_WINDOW, SUPPORT_DEPTH, WORKGROUP_EDGE};
use crate::params::SimParams;
use crate::shaders::{LIST_GROUP, MAX_GROUPS};
use crate::{Error, Result};


/// A brick's id (x fastest) from its packed coordinates on a list (`pack_brick` in
/// `shaders/brick_uniforms.wgsl`).
pub fn unpack_brick_id(packed: u32, grid: [u32; 3]) -> u32 {
    let mask = MAX_BRICKS_PER_AXIS - 1;
    let c = [packed & mask, (packed >> BRICK_COORD_BITS) & mask, packed >> (2 * BRICK_COORD_BITS)];
    c[0] + grid[0] * (c[1] + grid[1] * c[2])
}

/// How a grid is tiled in bricks (`BrickUniforms` in `shaders/brick_uniforms.wgsl`).
#[repr(C)]
#[derive(Copy, Clone, Debug, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BrickUniforms {
    /// Bricks per axis.
    pub grid: [u32; 3],
    /// Voxels per brick edge.
    pub edge: u32,
    /// Workgroups per brick edge (`edge / WORKGROUP_EDGE`).
    pub groups_edge: u32,
    /// Bricks a change reaches in one step.
    pub reach: u32,
    /// Bricks in the grid.
    pub total: u32,
    /// Bricks from a voxel to the sources advection brings into it: ceil(K / edge).
    pub source_reach: u32,
    /// Bricks a change reaches upward beyond `reach`: the sand model's rest looks down
    /// SUPPORT_DEPTH voxels, so what lies above a change may change with it.
    pub lift: u32,
    /// 1 when the grid holds rock: the kernels read the solid field only then.
    pub rock: u32,
    /// Bricks a change reaches downward beyond `reach`: with flow, the sand model's pull reads
    /// the deep heights, DEEP_WINDOW levels up and down, so what lies below a change may change with it.
    pub sink: u32,
    /// Padding to the WGSL struct size.
    pub _pad: u32,
}

impl BrickUniforms {
    /// The tiling of a `size` grid in bricks of `edge` voxels, for steps with `params`.
    pub fn new(size: [u32; 3], edge: u32, params: &SimParams) -> Result<Self> {
        if edge < WORKGROUP_EDGE || !edge.is_power_of_two() || edge > MAX_BRICK_EDGE {
            return Err(Error::OutOfRange(format!("brick edge {edge} must be a power of two from {WORKGROUP_EDGE} to {MAX_BRICK_EDGE}")));
        }
        let grid = size.map(|d| d.div_ceil(edge));
        if let Some(&g) = grid.iter().find(|&&g| g > MAX_BRICKS_PER_AXIS) {
            return Err(Error::OutOfRange(format!("{g} bricks of {edge} voxels along an axis (at most {MAX_BRICKS_PER_AXIS})")));
        }
        let total = grid.iter().map(|&g| g as u64).product::<u64>();
        let total = u32::try_from(total).map_err(|_| Error::OutOfRange(format!("{total} bricks of {edge} voxels")))?;
        let source_reach = params.k.get().div_ceil(edge);
        let reach = reach_in_bricks(params, edge);
        let lift = (reach_in_voxels(params) + deep_in_voxels(params) + support_in_voxels(params)).div_ceil(edge) - reach;
        let sink = (reach_in_voxels(params) + deep_in_voxels(params)).div_ceil(edge) - reach;
        Ok(Self { grid, edge, groups_edge: edge / WORKGROUP_EDGE, reach, total, source_reach, lift, rock: 0, sink, _pad: 0 })
    }

    /// Workgroups of `plan_bricks` (one invocation per brick), as (x, y).
    pub fn plan_groups(&self) -> (u32, u32) {
        split_groups(self.total.div_ceil(LIST_GROUP))
    }
}

/// How far one step's update reaches, in voxels (Chebyshev): advection gathers from K, wind
/// looks one voxel upwind, the sand model's slope reads its neighbours' flux, which reads their
/// neighbours' columns (SLOPE_WINDOW levels up and down), and each overflow pass moves mass one
/// voxel. Upward a change reaches [`support_in_voxels`] further.
pub fn reach_in_voxels(params: &SimParams) -> u32 {
    let slope = if params.model == Model::Sand { SLOPE_WINDOW as u32 + 1 } else { 0 };
    params.k.get() + params.has_wind() as u32 + slope + params.passes
}

/// How much further than [`reach_in_voxels`] a change reaches upward: the sand model's rest
/// (advection's `at_rest`) looks SUPPORT_DEPTH voxels down for the floor, and then the slope
/// rule's `rests` looks as far down again, beyond the SLOPE_WINDOW + 1 that reach counts.
pub fn support_in_voxels(params: &SimParams) -> u32 {
    if params.model == Model::Sand {
        2 * SUPPORT_DEPTH as u32 - (SLOPE_WINDOW as u32 + 1).min(SUPPORT_DEPTH as u32)
    } else {
        0
    }
}

/// How much further than [`reach_in_voxels`] a change reaches up and down: with flow, the sand
/// model's pull reads the deep heights of the neighbour columns, DEEP_WINDOW levels up and down
/// where the slope rule reads SLOPE_WINDOW.
pub fn deep_in_voxels(params: &SimParams) -> u32 {
    if params.model == Model::Sand && params.flow {
        (DEEP_WINDOW - SLOPE_WINDOW) as u32
    } else {
        0
    }
}

/// How far (voxels, per axis) a kernel looks for rock from the voxel it computes: advection's
/// parts land within K + 1, the sand model's rest looks SUPPORT_DEPTH down and its slope
/// SLOPE_WINDOW levels up and down (with flow DEEP_WINDOW) and one column aside; wind and
/// overflow one voxel.
pub fn rock_reach(params: &SimParams) -> u32 {
    let window = if params.flow { DEEP_WINDOW } else { SLOPE_WINDOW };
    (params.k.get() + 1).max(SUPPORT_DEPTH as u32).max(window as u32 + 1)
}

/// [`reach_in_voxels`] in bricks of `edge` voxels, rounded up.
pub fn reach_in_bricks(params: &SimParams, edge: u32) -> u32 {
    reach_in_voxels(params).div_ceil(edge)
}

/// `groups` workgroups in at most `MAX_GROUPS` per dimension, as (x, y) with x * y >= groups.
pub fn split_groups(groups: u32) -> (u32, u32) {
    let x = groups.min(MAX_GROUPS);
    (x, if x == 0 { 1 } else { groups.div_ceil(x) })
}

