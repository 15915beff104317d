//! Fixed-point units of the simulation state.
//!
//! Mass and velocity are integers so that every adapter and the CPU reference compute the same
//! bits, and so that no step can create or destroy mass by rounding. The kernels see these
//! constants through a WGSL prelude generated from them (`shaders::constants_prelude`),
//! so they are written once.

/// Bits of the fractional part of a displacement (and of an overlap weight).
pub const FRAC_BITS: u32 = 16;
/// Displacement units in one voxel.
pub const FRAC_ONE: i32 = 1 << FRAC_BITS;
/// Half a voxel of displacement: the tie of an overlap split.
pub const FRAC_HALF: u32 = 1 << (FRAC_BITS - 1);
/// Mask of the fractional part of a displacement.
pub const FRAC_MASK: u32 = (1 << FRAC_BITS) - 1;
/// Mass units in one voxel's capacity (density 1.0).
pub const MASS_ONE: u32 = 1 << 16;
/// Velocity units in one voxel per second.
pub const VEL_ONE: i32 = 1 << 16;

// `mul_frac` (common.wgsl, cpu/common.rs) multiplies the 16-bit halves of a mass by a weight of
// at most FRAC_ONE in 32-bit arithmetic: that is exact only for 16 fractional bits.
const _: () = assert!(FRAC_BITS == 16, "mul_frac splits masses into 16-bit halves");

/// Largest density accepted in an initial state (in capacities). A voxel can hold up to
/// `u32::MAX / MASS_ONE` (65,535) capacities; the cap leaves headroom for pile-ups.
pub const MAX_INITIAL_DENSITY: f32 = 4096.0;
/// Largest speed the fixed-point velocity holds, per axis, in voxels per second (2^30 units).
pub const MAX_REPRESENTABLE_SPEED: f64 = (1u64 << 30) as f64 / VEL_ONE as f64;

/// Density (fraction of capacity) to mass units, rounded to nearest.
pub fn density_to_mass(density: f32) -> u32 {
    (density as f64 * MASS_ONE as f64).round() as u32
}

/// Mass units to density.
pub fn mass_to_density(mass: u32) -> f32 {
    (mass as f64 / MASS_ONE as f64) as f32
}

/// Velocity in voxels per second to velocity units, rounded to nearest and held to the
/// representable range.
pub fn speed_to_units(speed: f32) -> i32 {
    let limit = (1i64 << 30) as f64;
    (speed as f64 * VEL_ONE as f64).round().clamp(-limit, limit) as i32
}

/// Velocity units to voxels per second.
pub fn units_to_speed(units: i32) -> f32 {
    (units as f64 / VEL_ONE as f64) as f32
}
