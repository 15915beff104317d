//! The GPU kernels against their CPU reference: identical bits after many steps, for every K and
//! every heuristic, with gravity, wind and overflow; plus the GPU's own mass bookkeeping.

mod common;

use common::{gpu, random_state};
use loam_core::cpu::CpuWorld;
use loam_core::{Advection, Heuristic, Reach, SimParams, World};

fn run_both(state: &loam_core::State, params: &SimParams, steps: u32) -> (loam_core::State, loam_core::State) {
    run_both_with(state, params, steps, Advection::default_for(params.k))
}

/// The CPU reference (which gathers) and the GPU world advecting by `advection`.
fn run_both_with(state: &loam_core::State, params: &SimParams, steps: u32, advection: Advection) -> (loam_core::State, loam_core::State) {
    let (g, _lock) = gpu().expect("GPU");
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let mut world = World::new(device, queue, g.pipelines.clone(), state, params.clone()).unwrap();
    world.set_advection(advection);
    let gpu_state = loam_core::gpu::device::validated(device, || {
        world.step(device, queue, steps);
    })
    .and_then(|_| world.read_state(device, queue))
    .unwrap();
    let mut cpu = CpuWorld::new(state.clone(), params.clone()).unwrap();
    cpu.step_n(steps);
    (cpu.state().clone(), gpu_state)
}

fn assert_identical(cpu: &loam_core::State, gpu: &loam_core::State, what: &str) {
    let mass_diff = cpu.mass.iter().zip(&gpu.mass).filter(|(a, b)| a != b).count();
    let vel_diff = cpu.velocity.iter().zip(&gpu.velocity).filter(|(a, b)| a != b).count();
    if let Some(i) = (0..cpu.len()).find(|&i| cpu.mass[i] != gpu.mass[i] || cpu.velocity[i] != gpu.velocity[i]) {
        panic!(
            "{what}: {mass_diff} mass and {vel_diff} velocity voxels differ; first at {:?}: cpu {} {:?} gpu {} {:?}",
            cpu.position(i),
            cpu.mass[i],
            cpu.velocity[i],
            gpu.mass[i],
            gpu.velocity[i]
        );
    }
}

#[test]
fn one_step_of_each_kernel_is_bit_identical() {
    if gpu().is_none() {
        return;
    }
    let state = random_state([9, 7, 6], 11, 0.6, 90.0);
    for k in Reach::seed() {
        let params = SimParams { k, passes: 0, gravity: 0.0, ..SimParams::seed() };
        for advection in [Advection::Gather, Advection::Scatter] {
            let (c, g) = run_both_with(&state, &params, 1, advection);
            assert_identical(&c, &g, &format!("advect K={k} {advection:?}"));
        }
    }
    let params = SimParams { passes: 0, wind: [30.0, -5.0, 12.0], ..SimParams::seed() };
    let (c, g) = run_both(&state, &params, 1);
    assert_identical(&c, &g, "advect + wind");
    for h in Heuristic::ALL {
        let params = SimParams { passes: 1, heuristics: vec![h], gravity: 0.0, ..SimParams::seed() };
        let (c, g) = run_both(&state, &params, 1);
        assert_identical(&c, &g, &format!("advect + overflow {h:?}"));
    }
}

#[test]
fn forty_steps_with_gravity_wind_and_overflow_are_bit_identical() {
    if gpu().is_none() {
        return;
    }
    let state = random_state([12, 14, 10], 5, 0.45, 40.0);
    for k in Reach::seed() {
        for h in Heuristic::ALL {
            let params = SimParams {
                k,
                heuristics: vec![h],
                passes: 4,
                gravity: 9.81 * 5.0,
                wind: [25.0, 0.0, -10.0],
                ..SimParams::seed()
            };
            let (c, g) = run_both(&state, &params, 40);
            assert_eq!(c.total_mass(), state.total_mass(), "cpu mass K={k} {h:?}");
            assert_identical(&c, &g, &format!("40 steps K={k} {h:?}"));
        }
    }
    let params = SimParams {
        k: Reach::new(2).unwrap(),
        heuristics: Heuristic::parse_sequence("2,1,2,1").unwrap(),
        passes: 8,
        wind: [0.0, 0.0, 40.0],
        dt: 0.05,
        ..SimParams::seed()
    };
    let (c, g) = run_both(&state, &params, 40);
    assert_identical(&c, &g, "40 steps, sequence 2,1,2,1");
}

#[test]
fn gpu_mass_is_exact_under_violent_steps() {
    let Some((g, _lock)) = gpu() else { return };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let mut state = random_state([16, 16, 16], 99, 0.5, 5000.0);
    let centre = state.index([8, 8, 8]);
    state.mass[centre] = 50 * loam_core::units::MASS_ONE;
    let start = state.total_mass();
    let params = SimParams { k: Reach::new(1).unwrap(), gravity: 9.81 * 50.0, wind: [400.0, 0.0, -300.0], dt: 0.05, ..Default::default() };
    let mut world = World::new(device, queue, g.pipelines.clone(), &state, params).unwrap();
    for _ in 0..10 {
        world.step(device, queue, 200);
        let s = world.read_state(device, queue).unwrap();
        assert_eq!(s.total_mass(), start, "after {} steps", world.steps());
    }
}

#[test]
fn gpu_runs_are_repeatable_and_a_settled_layer_rests() {
    let Some((g, _lock)) = gpu() else { return };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let state = random_state([10, 12, 9], 21, 0.5, 60.0);
    let params = SimParams { k: Reach::new(2).unwrap(), wind: [10.0, 0.0, 5.0], ..Default::default() };
    let run = || {
        let mut w = World::new(device, queue, g.pipelines.clone(), &state, params.clone()).unwrap();
        w.step(device, queue, 30);
        w.read_state(device, queue).unwrap()
    };
    assert_eq!(run(), run(), "same input, same bits");

    let mut layer = loam_core::State::new([16, 16, 16]).unwrap();
    layer.add_box([0.0, 0.0, 0.0], [15.0, 3.0, 15.0], 1.0).unwrap();
    let mut w = World::new(device, queue, g.pipelines.clone(), &layer, SimParams::default()).unwrap();
    w.step(device, queue, 500);
    assert_eq!(w.read_state(device, queue).unwrap().mass, layer.mass, "a settled layer rests for 500 steps");
}

#[test]
fn awkward_grid_shapes_round_trip_and_match() {
    // 24^3 and 48^3 (six-multiple layers on a square base) and Z = 1 once broke GL's layout;
    // lines, slabs and single voxels must hold their state and step like the CPU.
    if gpu().is_none() {
        return;
    }
    for size in [[24, 24, 24], [48, 48, 12], [12, 12, 6], [7, 5, 1], [1, 1, 1], [1, 9, 1], [16, 3, 12]] {
        let state = random_state(size, 2, 0.6, 30.0);
        {
            let (g, _lock) = gpu().unwrap();
            let (device, queue) = (&g.ctx.device, &g.ctx.queue);
            let world = World::new(device, queue, g.pipelines.clone(), &state, SimParams::default()).unwrap();
            assert_eq!(world.read_state(device, queue).unwrap(), state, "{size:?}: upload and readback");
        }
        let (c, gs) = run_both(&state, &SimParams { wind: [5.0, 0.0, 0.0], ..Default::default() }, 5);
        assert_identical(&c, &gs, &format!("{size:?}: 5 steps"));
    }
}

#[test]
fn scattering_advection_matches_for_large_k() {
    if gpu().is_none() {
        return;
    }
    // K beyond the seed's 3: speeds up to K/dt, the (2K+1)^3 gather only on the CPU.
    for k in [4, 7, 16] {
        let state = random_state([14, 12, 10], 40 + k as u64, 0.5, 60.0 * k as f32);
        let params = SimParams { k: Reach::new(k).unwrap(), passes: 2, heuristics: vec![Heuristic::Spread], wind: [0.0, 0.0, 20.0], ..SimParams::seed() };
        let (c, g) = run_both(&state, &params, 4);
        assert_eq!(c.total_mass(), state.total_mass(), "cpu mass K={k}");
        assert_identical(&c, &g, &format!("4 steps K={k}"));
    }
}

#[test]
fn gathering_advection_matches_over_many_steps() {
    if gpu().is_none() {
        return;
    }
    let state = random_state([12, 14, 10], 6, 0.45, 40.0);
    for k in Reach::seed() {
        let params = SimParams { k, passes: 3, heuristics: Heuristic::parse_sequence("1,3").unwrap(), gravity: 9.81 * 5.0, ..SimParams::seed() };
        let (c, g) = run_both_with(&state, &params, 25, Advection::Gather);
        assert_identical(&c, &g, &format!("25 gathering steps K={k}"));
    }
}

#[test]
fn the_sand_model_matches_bit_for_bit() {
    if gpu().is_none() {
        return;
    }
    // A random state, a full block falling onto a floor (it comes to rest there: the sand
    // model's contact rule) and a column that collapses (its slopes fail), for gathering and
    // scattering, K = 1 to 3, every heuristic and a sequence, with wind, at three angles.
    let mut block = loam_core::State::new([14, 20, 12]).unwrap();
    block.add_box([0.0, 0.0, 0.0], [13.0, 2.0, 11.0], 1.0).unwrap();
    block.add_box([4.0, 9.0, 3.0], [9.0, 14.0, 8.0], 1.0).unwrap();
    let mut column = loam_core::State::new([18, 14, 16]).unwrap();
    column.add_box([7.0, 0.0, 6.0], [10.0, 11.0, 9.0], 1.0).unwrap();
    column.add_box([2.0, 0.0, 2.0], [4.0, 2.0, 3.0], 0.7).unwrap();
    let states = [("random", random_state([12, 14, 10], 8, 0.45, 40.0)), ("falling block", block), ("column", column)];
    let variants = [(1, "1", 33.0), (2, "2", 25.0), (3, "3", 40.0), (1, "4", 33.0), (2, "2,1", 60.0)];
    for (name, state) in &states {
        for &(k, heuristics, repose) in &variants {
            let params = SimParams {
                k: Reach::new(k).unwrap(),
                model: loam_core::Model::Sand,
                heuristics: Heuristic::parse_sequence(heuristics).unwrap(),
                passes: 3,
                gravity: 9.81 * 4.0,
                wind: [8.0, 0.0, -4.0],
                repose,
                ..Default::default()
            };
            for advection in [Advection::Gather, Advection::Scatter] {
                let (c, g) = run_both_with(state, &params, 30, advection);
                let what = format!("sand, {name}, K={k}, h={heuristics}, repose {repose}, {advection:?}");
                assert_eq!(c.total_mass(), state.total_mass(), "cpu mass, {what}");
                assert_identical(&c, &g, &what);
            }
        }
        // Wind from below, stronger than gravity: it stops falling sand whose underside is
        // exposed, after advection flagged where sand does not fall (the GPU's slope kernels
        // run only there; such sand never rests on full sand, slope_flags.wgsl).
        let lifting = SimParams { model: loam_core::Model::Sand, wind: [2.0, 12.0, 0.0], passes: 2, ..Default::default() };
        let (c, g) = run_both_with(state, &lifting, 30, Advection::Scatter);
        assert_identical(&c, &g, &format!("sand, {name}, wind from below"));
    }
}

#[test]
fn switching_the_model_between_steps_switches_the_kernels() {
    let Some((g, _lock)) = gpu() else { return };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    // The advection kernels are compiled for one model each (MODEL in contact.wgsl): a world
    // whose parameters change model mid-run must run the other model's kernels from then on.
    let mut state = loam_core::State::new([12, 16, 10]).unwrap();
    state.add_box([0.0, 0.0, 0.0], [11.0, 2.0, 9.0], 1.0).unwrap();
    state.add_box([3.0, 7.0, 3.0], [8.0, 11.0, 6.0], 1.0).unwrap();
    let seed = SimParams { gravity: 9.81 * 4.0, ..SimParams::seed() };
    let sand = SimParams { model: loam_core::Model::Sand, ..seed.clone() };
    for advection in [Advection::Gather, Advection::Scatter] {
        for (first, then) in [(&seed, &sand), (&sand, &seed)] {
            let mut world = World::new(device, queue, g.pipelines.clone(), &state, first.clone()).unwrap();
            world.set_advection(advection);
            let mut cpu = CpuWorld::new(state.clone(), first.clone()).unwrap();
            world.step(device, queue, 6);
            cpu.step_n(6);
            world.set_params(queue, then.clone()).unwrap();
            cpu.set_params(then.clone()).unwrap();
            world.step(device, queue, 12);
            cpu.step_n(12);
            let what = format!("{:?} then {:?}, {advection:?}", first.model, then.model);
            assert_identical(cpu.state(), &world.read_state(device, queue).unwrap(), &what);
        }
    }
}
