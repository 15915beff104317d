//! The models and the constants they share: one home for what the CPU reference, the GPU
//! kernels (through the generated WGSL prelude, `shaders::shared_constants`) and the
//! brick tiling need, so that no side imports it from another.

use crate::units::MASS_ONE;
use crate::{Error, Result};

/// Which rules a step follows.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash)]
pub enum Model {
    /// The thesis's rules exactly: a voxel at capacity is locked against all inflow but its own;
    /// resting sand keeps the downward speed its returned flow leaves (√g voxels/s). For
    /// reproducing the thesis ([`crate::SimParams::seed`]).
    Seed = 0,
    /// The seed's advection and overflow, and sand's contact rules on top (`loam.slope`):
    /// sand resting on the floor, or on full sand that is not falling and reaches the floor,
    /// stops dead (inelastic contact); a surface steeper than the angle of repose fails,
    /// sliding downhill with the speed its grains bring until Coulomb friction stops it; a full
    /// block falls whole (whole-voxel vertical moves, not locked while it leaves); x and z split
    /// together (no directional bias); sand at rest has velocity exactly 0, a fixed point that
    /// sleeps. The default.
    #[default]
    Sand = 1,
}

impl Model {
    /// Both, seed first.
    pub const ALL: [Model; 2] = [Model::Seed, Model::Sand];

    /// `seed` or `sand`.
    pub fn name(self) -> &'static str {
        match self {
            Model::Seed => "seed",
            Model::Sand => "sand",
        }
    }

    /// Parses `seed` or `sand`.
    pub fn parse(text: &str) -> Result<Self> {
        match text.trim() {
            "seed" => Ok(Model::Seed),
            "sand" => Ok(Model::Sand),
            other => Err(Error::OutOfRange(format!("model '{other}' is not seed or sand"))),
        }
    }
}

impl std::fmt::Display for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How far below a voxel the sand model looks for the floor before it calls a voxel supported
/// (`supported` in contact.wgsl): sand resting on this much full, still sand, or on the floor,
/// stops dead.
pub const SUPPORT_DEPTH: i32 = 8;

/// Sand of less than this mass (16 units, 1/4096 of a voxel's capacity) that falls moves by whole
/// voxels vertically over whatever lies below it (`moving_mass` in contact.wgsl), not only over
/// nothing or over sand that falls too. The split's integer parts of so little round to nothing:
/// a few units of sand falling onto sand that does not fall stayed where they were, step after
/// step, while gravity's speed grew in them (until a third of a voxel a step), hovering for
/// seconds and keeping their bricks awake (the dust a dragged body throws, examples/drag.rs).
/// Dust that moves so does not pass whole motion on to the sand above it (only sand of
/// DUST_MASS or more that falls by whole voxels does): otherwise sand settling on a flank above a
/// crumb fell whole too, and columns came to rest up to 4° below their angle of repose.
pub const DUST_MASS: u32 = MASS_ONE >> 12;

/// Levels above and below a voxel that its column's local height counts (`loam.slope_heights`):
/// the slope rule compares the sand of five-voxel column windows, so a surface one voxel thick
/// and a buried step read the same.
pub const SLOPE_WINDOW: i32 = 2;

/// Levels above and below a voxel that its column's deep height counts, with flow
/// (`SimParams::flow`): the depth whose gradient pushes resting and flowing sand (`pull` in
/// slope_apply.wgsl). A collapse is driven by the weight of the sand above and beside it, not only
/// by the surface within SLOPE_WINDOW. Above the voxel only the sand lying on it counts (up to the
/// first empty voxel): sand falling through the air presses on nothing. Fifteen, the most the
/// heights texel holds (LOCAL_HEIGHT_BITS): at eight, the layer a collapse spreads was deeper
/// than the window at R0 ≥ 12, its lower part was not pushed, and the runout at a = 2 fell from
/// 1.70 R0 (R0 = 8) to 1.51 (12) and 1.24 (16); at fifteen 2.07, 2.10 and 2.05
/// (docs/fidelity.md, "A deeper pull").
pub const DEEP_WINDOW: i32 = 15;

/// With flow, the Coulomb friction of resting and flowing sand is tan(repose) plus this
/// (`loam.slope_apply`), as μ(I) rheology's μ_s + Δμ of flowing grains (Jop, Forterre &
/// Pouliquen 2006; Δμ ≈ 0.26 for glass beads at high I): sand that flows with inertia
/// overshoots, and with friction at tan(repose) itself poured heaps came to rest 3° to 9° below
/// the angle asked for. It was 1.25 · tan(repose); this is the same at the default 33° (a
/// quarter of tan 33°, the same friction step to the bit), where the heaps at 33° and 40° came
/// to rest within 1° of the angle but the one at 25° at 20.3°, with too little friction
/// (docs/fidelity.md, "Friction as μ_s + Δμ").
pub const FLOW_FRICTION_EXCESS: f64 = 0.1623;

/// With flow, gravity's pull is held to a slope of 2^PULL_LIMIT_BITS and to max_speed over
/// 2^PULL_LIMIT_BITS a step, so that its product stays within 32 bits under any gravity (a pull
/// beyond max_speed is held there anyway).
pub const PULL_LIMIT_BITS: u32 = 4;

/// Bits of a heights texel that hold the local height (mass units, at most
/// (2 SLOPE_WINDOW + 1) MASS_ONE); the bits above hold the deep height in height units (at
/// most (2 DEEP_WINDOW + 1) HEIGHT_ONE).
pub const LOCAL_HEIGHT_BITS: u32 = 19;
const _: () = assert!(((2 * SLOPE_WINDOW + 1) as u64) * (MASS_ONE as u64) < 1u64 << LOCAL_HEIGHT_BITS);
const _: () = assert!(((2 * DEEP_WINDOW + 1) as u64) * (HEIGHT_ONE as u64) < 1u64 << (32 - LOCAL_HEIGHT_BITS));
const _: () = assert!(DEEP_WINDOW >= SLOPE_WINDOW);

/// How much steeper (in tan) a surface must be to fail than the slope it comes to rest at: an
/// avalanche overshoots (granular hysteresis, the angle of motion above the angle of repose),
/// so the slope rule fails a surface at tan(repose) times this, and the deposit it leaves lies
/// at the angle asked for. Measured by `loam report fidelity` (docs/fidelity.md): with the
/// failure at tan(repose) itself, deposits came to rest at 0.92 of it for 25°, 33° and 40°.
pub const FAILURE_OVER_REST: f64 = 1.087;
/// Bits of a voxel in the slope rule's heights and gradients: they are in 1/256 voxel
/// ([`HEIGHT_ONE`] units per voxel), fine enough to tell a 1° slope over a few voxels, coarse
/// enough that squared gradients fit in 32 bits.
pub const HEIGHT_BITS: u32 = 8;
/// Height units per voxel.
pub const HEIGHT_ONE: u32 = 1 << HEIGHT_BITS;
/// Right shift from mass units (a column's local height) to height units.
pub const MASS_TO_HEIGHT: u32 = MASS_ONE.trailing_zeros() - HEIGHT_BITS;
/// Sum of the weights of the gradient stencil along one axis (`downhill` in slope_apply.wgsl):
/// 2 for each of the two face neighbours, 1 for each of the four diagonals.
pub const GRADIENT_WEIGHTS: i32 = 8;

/// With flow, the columns on each side of a voxel over which the deep heights' gradient is fitted
/// (`deep_downhill` in slope_apply.wgsl): a plane over 5 × 5 columns.
pub const DEEP_GRADIENT_REACH: i32 = 2;
// The way from a voxel to a column of the stencil passes the column at half its offset (one between).
const _: () = assert!(DEEP_GRADIENT_REACH == 2);
/// Σ offset² along one axis over that stencil: (2 REACH + 1) columns of Σ d² for d in −REACH..=REACH.
pub const DEEP_GRADIENT_WEIGHTS: i32 = (2 * DEEP_GRADIENT_REACH + 1) * (DEEP_GRADIENT_REACH * (DEEP_GRADIENT_REACH + 1) * (2 * DEEP_GRADIENT_REACH + 1) / 3);

/// Bits of one part of the slope flux: `loam.slope_flux` packs the mass sent in each of eight
/// directions in 16-bit parts, two to a word of its Rgba32Uint texel.
pub const FLUX_PART_BITS: u32 = 16;
/// The largest part of the slope flux a voxel sends in one direction in one step.
pub const FLUX_PART_MAX: u32 = (1 << FLUX_PART_BITS) - 1;

/// Words per voxel of scattering advection's accumulators (`acc` in advect_scatter.wgsl):
/// total mass, the three momenta as (lo, hi), the offset.
pub const ACC_WORDS: u32 = 8;

/// Edge of the workgroup of every 3D kernel, in voxels: one workgroup covers a
/// WORKGROUP_EDGE³ block of a brick.
pub const WORKGROUP_EDGE: u32 = 4;
/// Edge of a brick, the tile whose activity is tracked (voxels), of a world made with
/// [`crate::World::new`]; see `docs/performance.md` for the measurement behind it.
pub const DEFAULT_BRICK_EDGE: u32 = 8;
/// Largest brick edge accepted.
pub const MAX_BRICK_EDGE: u32 = 32;
/// Bits of each coordinate of a brick on a list (`pack_brick` in brick_uniforms.wgsl).
pub const BRICK_COORD_BITS: u32 = 10;
/// Most bricks along an axis.
pub const MAX_BRICKS_PER_AXIS: u32 = 1 << BRICK_COORD_BITS;
