//! The sand model's angle of repose on geometries that `FAILURE_OVER_REST` was not fitted on
//! (it was fitted on cylinders of aspect ratio 1 collapsing at 25°, 33° and 40°: physics.rs's
//! `a_column_collapses_to_its_angle_of_repose_and_rests` and `loam report fidelity`): a heap
//! poured at one point, and slopes built at a given angle. On the CPU reference, which the GPU
//! matches bit for bit (gpu_matches_cpu.rs).

mod common;

use common::run_to_rest;
use loam_core::cpu::CpuWorld;
use loam_core::analysis::Deposit;
use loam_core::model::FAILURE_OVER_REST;
use loam_core::units::MASS_ONE;
use loam_core::{SimParams, State};

/// How far (degrees) a poured heap's flank may lie from the angle of repose asked for: the
/// tolerance of the collapse test and of the fidelity report. Measured (the flank between 0.2
/// and 0.8 of the top, `Deposit::flank_angle`): 24.91°, 33.64° and 40.96° for 25°, 33° and 40°;
/// poured from 4 voxels lower (y = 12), 23.33°, 32.59° and 41.82°.
const HEAP_TOLERANCE: f64 = 2.0;
/// Sand poured, in voxels (full capacities).
const POURED: u64 = 1200;
/// The poured heap's grid: centre column (17, 17), the heap's foot (radius 13 at 25°) four
/// voxels clear of the walls.
const HEAP_GRID: [u32; 3] = [35, 18, 35];

/// Pours [`POURED`] voxels of sand from a 3 × 3 patch of voxels 16 above the floor, centred on
/// the grid: every step each voxel of the patch is filled up to capacity (sand added to an
/// empty voxel is at rest) and the world steps on, until all is poured; then runs to rest.
/// Returns the heap and the steps taken.
fn poured_heap(repose: f32) -> (State, u32) {
    let params = SimParams { repose, ..Default::default() };
    let mut world = CpuWorld::new(State::new(HEAP_GRID).unwrap(), params.clone()).unwrap();
    let c = HEAP_GRID[0] / 2;
    let patch: Vec<[u32; 3]> = (c - 1..=c + 1).flat_map(|x| (c - 1..=c + 1).map(move |z| [x, 16, z])).collect();
    let (mut poured, mut steps) = (0u64, 0u32);
    while poured < POURED * MASS_ONE as u64 {
        let mut state = world.state().clone();
        for &p in &patch {
            let i = state.index(p);
            let add = (MASS_ONE.saturating_sub(state.mass[i]) as u64).min(POURED * MASS_ONE as u64 - poured) as u32;
            if state.mass[i] == 0 {
                state.velocity[i] = [0; 4];
            }
            state.mass[i] += add;
            poured += add as u64;
        }
        world = CpuWorld::new(state, params.clone()).unwrap();
        world.step();
        steps += 1;
    }
    steps += run_to_rest(&mut world, 3000);
    (world.state().clone(), steps)
}

/// A heap poured at one point comes to rest with its flank at the angle of repose.
fn check_poured_heap(repose: f32) {
    let (heap, steps) = poured_heap(repose);
    let deposit = Deposit::of(&heap);
    let angle = deposit.flank_angle(0.2, 0.8).unwrap();
    let top = deposit.height.iter().copied().fold(0.0, f64::max);
    eprintln!("repose {repose}: poured heap's flank {angle:.2}°, top {top:.2}, radius {:.2}, at rest after {steps} steps", deposit.radius(0.25));
    assert_eq!(heap.total_mass(), POURED * MASS_ONE as u64, "repose {repose}: all the sand poured is there");
    assert!(heap.velocity.iter().all(|v| *v == [0; 4]), "repose {repose}: at rest, velocity exactly 0");
    // A free heap: its foot stays clear of the walls (the outer two columns hold at most a
    // tenth of a voxel of splashed grains; 0.009 measured at 33°).
    let [sx, _, sz] = HEAP_GRID;
    let at_walls: f64 = (0..sz).flat_map(|z| (0..sx).map(move |x| (x, z))).filter(|&(x, z)| x.min(z) < 2 || x.max(z) + 2 >= sx).map(|(x, z)| deposit.height[(x + sx * z) as usize]).sum();
    assert!(at_walls <= 0.1, "repose {repose}: the heap reached the walls ({at_walls:.3} voxels there)");
    assert!((angle - repose as f64).abs() <= HEAP_TOLERANCE, "repose {repose}: the poured heap's flank lies at {angle:.2}°");
}

#[test]
fn a_heap_poured_at_one_point_rests_at_25_degrees() {
    check_poured_heap(25.0);
}

#[test]
fn a_heap_poured_at_one_point_rests_at_33_degrees() {
    check_poured_heap(33.0);
}

#[test]
fn a_heap_poured_at_one_point_rests_at_40_degrees() {
    check_poured_heap(40.0);
}

/// Steps a built slope is watched for.
const SLOPE_STEPS: u32 = 300;
/// The foot of the built slopes: the ramp starts at this x.
const FOOT: u32 = 8;

/// A ramp of full sand on the floor of a 28 × 24 × 4 grid: bare floor for x < [`FOOT`], then a
/// surface rising at `slope` degrees towards the +x wall (19 voxels high at 43°), the same for
/// every z.
fn ramp(slope: f64) -> State {
    let tan = slope.to_radians().tan() as f32;
    let mut s = State::new([28, 24, 4]).unwrap();
    s.add_height_field(1.0, |x, _| if x >= FOOT as f32 { (x - FOOT as f32 + 0.5) * tan } else { 0.0 }).unwrap();
    s
}

/// The steepest surface (degrees) the slope rule lets stand for an angle of repose `repose`:
/// steeper than tan(repose) · FAILURE_OVER_REST it fails (the factor the deposits of failing
/// slopes need to come to rest at `repose`).
fn failure_angle(repose: f64) -> f64 {
    (repose.to_radians().tan() * FAILURE_OVER_REST).atan().to_degrees()
}

#[test]
fn built_slopes_stand_below_the_failure_angle_and_slide_above_it() {
    for repose in [25.0, 33.0, 40.0] {
        // 26.88°, 35.22° and 42.37°: θ + 3° is steeper, θ - 3° gentler than θ itself.
        let fail = failure_angle(repose);
        assert!(repose + 3.0 > fail + 0.25, "repose {repose}: θ + 3° lies above the failure angle {fail:.2}°");
        for (slope, stands) in [(repose - 3.0, true), (fail - 0.25, true), (fail + 0.25, false), (repose + 3.0, false)] {
            let start = ramp(slope);
            let mut world = CpuWorld::new(start.clone(), SimParams { repose: repose as f32, ..Default::default() }).unwrap();
            world.step_n(SLOPE_STEPS);
            let s = world.state();
            let what = format!("repose {repose}, slope built at {slope:.2}° (the rule fails above {fail:.2}°)");
            assert_eq!(s.total_mass(), start.total_mass(), "{what}: mass");
            let downhill = start.centre_of_mass().unwrap()[0] - s.centre_of_mass().unwrap()[0];
            let beyond_foot: u64 = (0..s.len()).filter(|&i| s.position(i)[0] < FOOT).map(|i| s.mass[i] as u64).sum();
            eprintln!("{what}: centre of mass {downhill:+.3} voxel downhill, {:.3} voxels beyond the foot after {SLOPE_STEPS} steps", beyond_foot as f64 / MASS_ONE as f64);
            if stands {
                assert_eq!(s.mass, start.mass, "{what}: it stands, not a unit of mass moved");
                assert!(s.velocity.iter().all(|v| *v == [0; 4]), "{what}: it stands, every velocity 0");
            } else {
                assert!(downhill > 0.1, "{what}: the sand slides downhill ({downhill:+.3} voxel)");
            }
        }
    }
}
