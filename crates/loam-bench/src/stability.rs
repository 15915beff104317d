//! The extreme inputs of `loam report stability` and of the stability tests, defined once: dt up
//! to 0.5 s, gravity x100, wind far past gravity, a full grid, a single voxel, 50x capacity,
//! checkerboards, densities of exactly 0.5 and 1.0, speeds far beyond K/dt, and 1x1x1, 1x64x1
//! and 256x2x256 grids. Each must stay finite, non-negative, exact in mass and within
//! [`speed_bound`] after every step.

use loam_core::units::MASS_ONE;
use loam_core::{Heuristic, Reach, Result, SimParams, State};

/// One extreme input.
#[derive(Clone, Debug)]
pub struct Case {
    /// Short name.
    pub name: &'static str,
    /// What it tests.
    pub what: &'static str,
    /// Initial state.
    pub state: State,
    /// Parameters (K and heuristic are varied on top, see [`variants`]).
    pub params: SimParams,
}

fn sphere_on_floor(size: [u32; 3]) -> Result<State> {
    let mut s = State::new(size)?;
    let [x, y, z] = size.map(|d| d as f32);
    s.add_box([0.0, 0.0, 0.0], [x - 1.0, (y / 8.0).floor(), z - 1.0], 1.0)?;
    s.add_sphere([(x - 1.0) / 2.0, y * 0.6, (z - 1.0) / 2.0], x.min(y).min(z) / 4.0, 1.0)?;
    Ok(s)
}

/// A 3D checkerboard of `hi` (where x + y + z is even) and `lo` on an `n`³ grid.
fn checkerboard(n: u32, hi: f32, lo: f32) -> Result<State> {
    let d: Vec<f32> = (0..n * n * n).map(|i| if (i % n + (i / n) % n + i / (n * n)).is_multiple_of(2) { hi } else { lo }).collect();
    State::from_densities([n; 3], &d)
}

/// `sphere_on_floor` with random velocities (xorshift64, fixed seed) up to 10,000 voxels/s.
fn fast_sphere(n: u32) -> Result<State> {
    let mut fast = sphere_on_floor([n; 3])?;
    let mut rng = 0x2545_F491_4F6C_DD1Du64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        ((rng >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) as f32 * 10_000.0
    };
    let vel: Vec<[f32; 3]> = (0..fast.len()).map(|_| [next(), next(), next()]).collect();
    fast.set_velocities(&vel)?;
    Ok(fast)
}

/// A state of `size` with one box from `lo` to `hi` of `density`.
fn boxed(size: [u32; 3], lo: [f32; 3], hi: [f32; 3], density: f32) -> Result<State> {
    let mut s = State::new(size)?;
    s.add_box(lo, hi, density)?;
    Ok(s)
}

/// The cases, in the order the report lists them.
pub fn cases() -> Result<Vec<Case>> {
    let d = SimParams::default();
    let n = 16u32;
    let mut v = Vec::new();
    let mut push = |name, what, state: State, params: SimParams| v.push(Case { name, what, state, params });
    push("dt 0.5 s", "a sphere dropped on a floor with dt = 0.5 s", sphere_on_floor([n; 3])?, SimParams { dt: 0.5, ..d.clone() });
    push("gravity x100", "gravity 981 voxels/s^2", sphere_on_floor([n; 3])?, SimParams { gravity: 981.0, ..d.clone() });
    push(
        "wind >> gravity",
        "wind 2000 voxels/s^2 along x and 500 along z on a pile (gravity 9.81)",
        sphere_on_floor([n; 3])?,
        SimParams { wind: [2000.0, 0.0, 500.0], ..d.clone() },
    );
    let full = State::from_densities([n; 3], &vec![1.0; (n * n * n) as usize])?;
    push("full grid", "every voxel at capacity (1.0)", full, d.clone());
    push("single voxel", "one voxel of density 0.7 in the air", boxed([n; 3], [7.0, 12.0, 7.0], [7.0, 12.0, 7.0], 0.7)?, d.clone());
    push("50x capacity", "one voxel holding 50 capacities", boxed([n; 3], [8.0; 3], [8.0; 3], 50.0)?, d.clone());
    push("checkerboard 1/0", "3D checkerboard of full and empty voxels", checkerboard(n, 1.0, 0.0)?, d.clone());
    push("checkerboard 2/0.5", "3D checkerboard of 2.0 (overflowed) and 0.5", checkerboard(n, 2.0, 0.5)?, d.clone());
    push("density 0.5", "a layer of exactly 0.5 (the iso value)", boxed([n; 3], [0.0; 3], [15.0, 7.0, 15.0], 0.5)?, d.clone());
    push("density 1.0", "a block of exactly 1.0 (capacity) in the air", boxed([n; 3], [4.0; 3], [11.0; 3], 1.0)?, d.clone());
    push("speed >> K/dt", "random velocities up to 10,000 voxels/s (K/dt = 60)", fast_sphere(n)?, d.clone());
    let mut single = State::new([1, 1, 1])?;
    single.mass[0] = 3 * MASS_ONE / 2;
    single.velocity[0] = [1 << 20, -(1 << 22), 1 << 18, 0];
    push("grid 1x1x1", "one voxel holding 1.5, moving fast", single, SimParams { wind: [30.0, 0.0, 0.0], ..d.clone() });
    let column = boxed([1, 64, 1], [0.0, 20.0, 0.0], [0.0, 50.0, 0.0], 1.3)?;
    push("grid 1x64x1", "a single column, 1.3 from y = 20 to 50", column, d.clone());
    push("grid 256x2x256", "a flat wide grid with a pile", sphere_on_floor([256, 2, 256])?, d.clone());
    Ok(v)
}

/// The (K, heuristics) variants each case runs: quick, K = 1 with heuristic 1 and K = 3 with
/// heuristic 2; else K = 1, 2, 3 × heuristics 1-4, and K = 2 with the sequence 2,1,2,1.
pub fn variants(quick: bool) -> Vec<(Reach, Vec<Heuristic>)> {
    let k = |n| Reach::new(n).expect("K = 1..=3 are accepted");
    if quick {
        return vec![(k(1), vec![Heuristic::PushUp]), (k(3), vec![Heuristic::Spread])];
    }
    let mut v: Vec<(Reach, Vec<Heuristic>)> = (1..=3).flat_map(|n| Heuristic::ALL.map(|h| (k(n), vec![h]))).collect();
    v.push((k(2), Heuristic::parse_sequence("2,1,2,1").expect("a valid sequence")));
    v
}

/// The speed bound of `params`: K/dt·√3 + (|g| + |wind|)·dt, plus one velocity unit of rounding.
pub fn speed_bound(params: &SimParams) -> f32 {
    let wind = params.wind.iter().map(|w| w * w).sum::<f32>().sqrt();
    params.max_speed() * 3f32.sqrt() + (params.gravity.abs() + wind) * params.dt + 1e-4
}
