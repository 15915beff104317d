//! Rock: the GPU against the CPU reference with rock in the grid (both models, every heuristic,
//! K = 1 to 3, wind, both advections, two brick edges), and what rock does to sand: it never
//! holds any, sand rests on it and against it still and asleep, flows through its openings, and wind does not
//! blow through it.

mod common;

use common::{gpu, random_state, Rng};
use loam_core::cpu::CpuWorld;
use loam_core::{Advection, Heuristic, Model, Reach, Shape, SimParams, Solid, State, World};

/// `state` with random rock (about `fraction` of the voxels) where it holds no sand, plus a
/// rock floor slab and a wall, so that sand meets rock from above and from the side.
fn with_rock(mut state: State, seed: u64, fraction: f32) -> State {
    let size = state.size();
    let mut rng = Rng::new(seed);
    let mut solid = Solid::empty(size);
    for i in 0..state.len() {
        let p = state.position(i);
        let wall = p[0] == size[0] / 2 && p[1] < size[1] / 2;
        let slab = p[1] == 1 && p[2] < size[2] / 2;
        if state.mass[i] == 0 && (rng.unit() < fraction || wall || slab) {
            solid.set(i, true).unwrap();
        }
    }
    state.set_solid(solid).unwrap();
    state
}

fn run_both(state: &State, params: &SimParams, steps: u32, advection: Advection, edge: u32) -> (State, State) {
    let (g, _lock) = gpu().expect("GPU");
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let mut world = World::with_brick_edge(device, queue, g.pipelines.clone(), state, params.clone(), edge).unwrap();
    world.set_advection(advection);
    let gpu_state = loam_core::gpu::device::validated(device, || world.step(device, queue, steps)).and_then(|_| world.read_state(device, queue)).unwrap();
    let mut cpu = CpuWorld::new(state.clone(), params.clone()).unwrap();
    cpu.step_n(steps);
    (cpu.state().clone(), gpu_state)
}

fn sand_in_rock(s: &State) -> usize {
    (0..s.len()).filter(|&i| s.mass[i] != 0 && s.solid().contains(i)).count()
}

fn assert_identical(c: &State, g: &State, what: &str) {
    if let Some(i) = (0..c.len()).find(|&i| c.mass[i] != g.mass[i] || c.velocity[i] != g.velocity[i]) {
        panic!("{what}: first difference at {:?}: cpu {} {:?} gpu {} {:?}", c.position(i), c.mass[i], c.velocity[i], g.mass[i], g.velocity[i]);
    }
    assert_eq!(c.solid(), g.solid(), "{what}: the rock reads back as given");
}

#[test]
fn with_rock_the_gpu_matches_the_cpu_bit_for_bit() {
    if gpu().is_none() {
        return;
    }
    let random = with_rock(random_state([12, 14, 10], 21, 0.4, 40.0), 3, 0.15);
    let mut shelf = State::new([14, 18, 12]).unwrap();
    shelf.add_rock(&Shape::Box { min: [2.0, 6.0, 2.0], max: [9.0, 6.0, 9.0] }).unwrap();
    shelf.fill(&Shape::Box { min: [3.0, 9.0, 3.0], max: [11.0, 15.0, 8.0] }, 1.0).unwrap();
    // Sand falling from high onto a ledge: most bricks are far from rock (they skip its checks,
    // `rock_near`) until the sand arrives near it.
    let mut tall = State::new([12, 48, 12]).unwrap();
    tall.add_rock(&Shape::Box { min: [0.0, 0.0, 0.0], max: [5.0, 3.0, 11.0] }).unwrap();
    tall.fill(&Shape::Sphere { centre: [5.0, 36.0, 6.0], radius: 4.0 }, 1.0).unwrap();
    let states = [("random rock", random), ("shelf", shelf)];
    let variants = [(1, "1"), (2, "2"), (3, "3"), (1, "4"), (2, "2,1")];
    for (name, state) in &states {
        for model in Model::ALL {
            for &(k, heuristics) in &variants {
                let params = SimParams {
                    k: Reach::new(k).unwrap(),
                    model,
                    heuristics: Heuristic::parse_sequence(heuristics).unwrap(),
                    passes: 3,
                    gravity: 9.81 * 4.0,
                    wind: [8.0, 0.0, -4.0],
                    ..SimParams::default()
                };
                for (advection, edge) in [(Advection::Gather, 8), (Advection::Scatter, 4)] {
                    let (c, g) = run_both(state, &params, 25, advection, edge);
                    let what = format!("{name}, {model}, K={k}, h={heuristics}, {advection:?}, bricks of {edge}");
                    assert_eq!(c.total_mass(), state.total_mass(), "mass exact, {what}");
                    assert_eq!(sand_in_rock(&c), 0, "no sand enters rock, {what}");
                    assert_identical(&c, &g, &what);
                }
            }
        }
    }
    // The ball lands on the ledge at about step 70.
    for model in Model::ALL {
        for (k, h, advection, edge) in [(1, Heuristic::PushUp, Advection::Gather, 8), (2, Heuristic::Spread, Advection::Scatter, 4)] {
            let params = SimParams { k: Reach::new(k).unwrap(), model, heuristics: vec![h], gravity: 9.81 * 4.0, ..SimParams::default() };
            let (c, g) = run_both(&tall, &params, 110, advection, edge);
            let what = format!("tall drop, {model}, K={k}, {h:?}, {advection:?}, bricks of {edge}");
            let on_ledge: u64 = (0..c.len()).filter(|&i| c.position(i)[1] < 12 && c.position(i)[0] < 7).map(|i| c.mass[i] as u64).sum();
            assert!(on_ledge > 0, "{what}: the ball reached the ledge");
            assert_identical(&c, &g, &what);
        }
    }
}

#[test]
fn sand_on_a_rock_shelf_in_mid_air_comes_to_rest_and_sleeps() {
    let Some((g, _lock)) = gpu() else {
        return;
    };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    // A shelf across the grid, 8 voxels above the floor with air below; the sand is dropped
    // from 4 voxels above it. (On a narrower shelf the sand model spreads a film that slides
    // off the edges: sand_slides_off_a_ledge.)
    let mut state = State::new([24, 32, 24]).unwrap();
    state.add_rock(&Shape::Box { min: [0.0, 8.0, 0.0], max: [23.0, 9.0, 23.0] }).unwrap();
    state.fill(&Shape::Box { min: [8.0, 14.0, 8.0], max: [15.0, 17.0, 15.0] }, 1.0).unwrap();
    let params = SimParams { model: Model::Sand, ..SimParams::default() };
    let mut world = World::new(device, queue, g.pipelines.clone(), &state, params.clone()).unwrap();
    world.step(device, queue, 420);
    let after = world.read_state(device, queue).unwrap();
    assert_eq!(after.total_mass(), state.total_mass());
    let below: u64 = (0..after.len()).filter(|&i| after.position(i)[1] < 8).map(|i| after.mass[i] as u64).sum();
    assert_eq!(below, 0, "no sand passes through the shelf");
    let moving = (0..after.len()).filter(|&i| after.mass[i] != 0 && after.velocity[i] != [0; 4]).count();
    assert_eq!(moving, 0, "every sand voxel on the shelf is still, velocity exactly 0");
    world.step(device, queue, 2);
    assert_eq!(world.active_bricks(device, queue).unwrap(), Vec::<u32>::new(), "the world sleeps");
    let mut cpu = CpuWorld::new(state, params).unwrap();
    cpu.step_n(420);
    assert_eq!(cpu.state().mass, after.mass, "the CPU reference rests the same");
}

#[test]
fn sand_against_a_rock_wall_rests_and_sleeps() {
    let Some((g, _lock)) = gpu() else {
        return;
    };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    // A wall standing in a bed of sand and rising 8 voxels above it, and a heap against it that
    // slumps: the wall is no slope (rock bounds the sand as the grid's faces do), so the sand at
    // its foot comes to rest instead of sliding away from it for ever (before: 27 voxels/s after
    // 400 steps).
    let mut state = State::new([24, 20, 16]).unwrap();
    state.add_rock(&Shape::Box { min: [11.0, 0.0, 0.0], max: [12.0, 11.0, 15.0] }).unwrap();
    state.fill(&Shape::Box { min: [0.0, 0.0, 0.0], max: [23.0, 3.0, 15.0] }, 1.0).unwrap();
    state.fill(&Shape::Box { min: [13.0, 4.0, 4.0], max: [15.0, 7.0, 11.0] }, 1.0).unwrap();
    let params = SimParams { model: Model::Sand, ..SimParams::default() };
    let mut world = World::new(device, queue, g.pipelines.clone(), &state, params.clone()).unwrap();
    world.step(device, queue, 300);
    let after = world.read_state(device, queue).unwrap();
    assert_eq!(after.total_mass(), state.total_mass());
    let moving = (0..after.len()).filter(|&i| after.mass[i] != 0 && after.velocity[i] != [0; 4]).count();
    assert_eq!(moving, 0, "every sand voxel is still, velocity exactly 0");
    world.step(device, queue, 2);
    assert_eq!(world.active_bricks(device, queue).unwrap(), Vec::<u32>::new(), "the world sleeps");
    let mut cpu = CpuWorld::new(state, params).unwrap();
    cpu.step_n(300);
    assert_eq!(cpu.state().mass, after.mass, "the CPU reference rests the same");
}

#[test]
fn sand_drains_through_a_hole_in_a_rock_plate() {
    // The CPU reference is the oracle (the GPU equals it, above): a plate with a round hole of
    // radius 2.5 under a box of sand; sand passes the hole and nowhere else.
    let mut state = State::new([20, 24, 20]).unwrap();
    state.add_rock(&Shape::Plate { min: [0.0, 10.0, 0.0], max: [19.0, 10.0, 19.0], hole_centre: [10.0, 10.0], hole_radius: 2.5 }).unwrap();
    state.fill(&Shape::Box { min: [4.0, 11.0, 4.0], max: [15.0, 18.0, 15.0] }, 1.0).unwrap();
    for model in Model::ALL {
        let mut cpu = CpuWorld::new(state.clone(), SimParams { model, ..SimParams::default() }).unwrap();
        cpu.step_n(150);
        let s = cpu.state();
        let below: u64 = (0..s.len()).filter(|&i| s.position(i)[1] < 10).map(|i| s.mass[i] as u64).sum();
        assert_eq!(s.total_mass(), state.total_mass(), "{model}");
        assert_eq!(sand_in_rock(s), 0, "{model}");
        assert!(below > state.total_mass() / 10, "{model}: {below} of {} units went through the hole", state.total_mass());
    }
}

#[test]
fn wind_does_not_blow_through_rock() {
    // A sand voxel in a slot of rock, the wind coming from the rock's side: no gain; the same
    // voxel with open air upwind gains the wind.
    let mut state = State::new([6, 4, 3]).unwrap();
    state.add_rock(&Shape::Box { min: [0.0, 0.0, 0.0], max: [1.0, 3.0, 2.0] }).unwrap();
    state.fill(&Shape::Box { min: [2.0, 0.0, 1.0], max: [2.0, 0.0, 1.0] }, 1.0).unwrap();
    state.fill(&Shape::Box { min: [4.0, 2.0, 1.0], max: [4.0, 2.0, 1.0] }, 1.0).unwrap();
    let params = SimParams { wind: [60.0, 0.0, 0.0], gravity: 0.0, passes: 0, ..SimParams::seed() };
    let mut cpu = CpuWorld::new(state.clone(), params).unwrap();
    cpu.step();
    let s = cpu.state();
    let sheltered = s.velocity[s.index([2, 0, 1])];
    let open = s.velocity[s.index([4, 2, 1])];
    assert_eq!(sheltered[0], 0, "sheltered by rock");
    assert!(open[0] > 0, "open air upwind: {open:?}");
}

#[test]
fn rock_rejects_sand_and_pushes_it_aside_without_loss() {
    let mut state = State::new([4, 6, 4]).unwrap();
    state.add_box([0.0, 0.0, 0.0], [3.0, 2.0, 3.0], 1.0).unwrap();
    let total = state.total_mass();
    // Painting rock over sand pushes it up its column.
    state.add_rock(&Shape::Box { min: [0.0, 0.0, 0.0], max: [3.0, 1.0, 3.0] }).unwrap();
    assert_eq!(state.total_mass(), total);
    assert_eq!(sand_in_rock(&state), 0);
    assert_eq!(state.mass[state.index([1, 2, 1])], 3 * loam_core::units::MASS_ONE, "two voxels of sand pushed onto the third");
    // A solid field that would hold sand is refused, changing nothing.
    let mut flags = vec![false; state.len()];
    flags[state.index([1, 2, 1])] = true;
    let e = state.set_solid(Solid::from_flags(state.size(), &flags).unwrap()).unwrap_err();
    assert_eq!(e.to_string(), "1 voxels hold sand inside rock: sand and rock cannot share a voxel");
    assert_eq!(state.solid().count(), 32);
    // A column of rock from floor to top has nowhere to put its sand.
    let mut full = State::new([2, 3, 2]).unwrap();
    full.add_box([0.0, 1.0, 0.0], [0.0, 1.0, 0.0], 0.5).unwrap();
    let before = full.clone();
    assert!(full.add_rock(&Shape::Box { min: [0.0, 0.0, 0.0], max: [0.0, 2.0, 0.0] }).is_err());
    assert_eq!(full, before, "nothing changed");
}

#[test]
fn an_hourglass_stays_symmetric_bit_for_bit_while_it_drains() {
    let Some((g, _lock)) = gpu() else {
        return;
    };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    // Chambers of radius 7 joined by a neck of radius 1.5, about the grid's centre column.
    let mut state = State::new([17, 40, 17]).unwrap();
    state.add_rock(&Shape::Box { min: [0.0; 3], max: [16.0, 39.0, 16.0] }).unwrap();
    let chamber = |y: f32, h: f32| Shape::Cylinder { centre: [8.0, y, 8.0], radius: 7.0, height: h, wall: 0.0 };
    let funnel = |y: f32, bottom: f32, top: f32| Shape::Hopper { centre: [8.0, y, 8.0], bottom_radius: bottom, top_radius: top, height: 4.0, wall: 0.0 };
    for open in [chamber(2.0, 14.0), funnel(16.0, 7.0, 1.5), funnel(20.0, 1.5, 7.0), chamber(24.0, 13.0)] {
        state.clear_rock(&open).unwrap();
    }
    state.fill(&funnel(20.0, 1.5, 7.0), 1.0).unwrap();
    state.fill(&chamber(24.0, 8.0), 1.0).unwrap();
    let asymmetric = loam_core::analysis::mirror_asymmetry;
    assert_eq!(asymmetric(&state), [0; 3]);
    for model in Model::ALL {
        let params = SimParams { model, heuristics: vec![Heuristic::Spread], ..SimParams::default() };
        let mut world = World::new(device, queue, g.pipelines.clone(), &state, params).unwrap();
        for round in 1..=3 {
            world.step(device, queue, 60);
            let s = world.read_state(device, queue).unwrap();
            assert_eq!(asymmetric(&s), [0; 3], "{model}, after {} steps", 60 * round);
            assert_eq!(s.total_mass(), state.total_mass());
        }
        let s = world.read_state(device, queue).unwrap();
        let below: u64 = (0..s.len()).filter(|&i| s.position(i)[1] < 16).map(|i| s.mass[i] as u64).sum();
        assert!(below > 20 * loam_core::units::MASS_ONE as u64, "{model}: sand drains through the neck ({below} units)");
    }
}

#[test]
fn a_world_given_rock_later_runs_its_rock_kernels() {
    let Some((g, _lock)) = gpu() else {
        return;
    };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    // Made without rock (the kernels compiled without it), then given a state with rock, then
    // one without again: each time the GPU matches the CPU reference.
    let plain = random_state([12, 14, 10], 4, 0.4, 30.0);
    let rocky = with_rock(plain.clone(), 9, 0.2);
    let params = SimParams::default();
    let mut world = World::new(device, queue, g.pipelines.clone(), &plain, params.clone()).unwrap();
    for state in [&rocky, &plain, &rocky] {
        world.set_state(queue, state).unwrap();
        world.step(device, queue, 15);
        let mut cpu = CpuWorld::new(state.clone(), params.clone()).unwrap();
        cpu.step_n(15);
        let got = world.read_state(device, queue).unwrap();
        assert_identical(cpu.state(), &got, &format!("{} rock voxels", state.solid().count()));
        assert_eq!(sand_in_rock(&got), 0);
    }
}
