//! Bodies: the GPU against the CPU reference with moving bodies in the sand (both models, every
//! heuristic, K = 1 to 3, wind, rock, both advections, two brick edges), forces included, and
//! what a body does to sand: mass stays exact, no sand stays inside a body, a blade pushes a
//! berm and feels the sand push back, a platform carries the sand on it, a sphere pressed in
//! leaves a dent whose rim slumps to the angle of repose.

mod common;

use common::gpu;
use loam_core::cpu::CpuWorld;
use loam_core::{Advection, Body, BodyShape, Heuristic, Model, Reach, Shape, SimParams, State, StepForces, World};

/// A sand bed with rock under part of it.
fn bed(size: [u32; 3], depth: f32) -> State {
    let mut s = State::new(size).unwrap();
    s.add_rock(&Shape::Box { min: [0.0, 0.0, 0.0], max: [size[0] as f32 - 1.0, 0.0, size[2] as f32 / 2.0] }).unwrap();
    s.fill(&Shape::Box { min: [0.0, 0.0, 0.0], max: [size[0] as f32 - 1.0, depth, size[2] as f32 - 1.0] }, 1.0).unwrap();
    s
}

/// Three bodies: a blade pushed along x, a sphere pressed down and turning, a capsule sliding
/// across and turning about y.
fn bodies(size: [u32; 3]) -> Vec<Body> {
    let [x, _, z] = size.map(|c| c as f32);
    let blade = Body::new(BodyShape::Box { half_extents: [0.8, 2.5, 3.5] }, [3.0, 4.0, z * 0.3]).moving([6.0, 0.0, 0.0]);
    let sphere = Body { angular_velocity: [0.0, 0.0, 1.5], ..Body::new(BodyShape::Sphere { radius: 2.5 }, [x * 0.7, 6.5, z * 0.7]).moving([0.0, -4.0, 0.0]) };
    let capsule = Body {
        angular_velocity: [0.0, 0.8, 0.0],
        rotation: [0.0, 0.0, std::f32::consts::FRAC_1_SQRT_2, std::f32::consts::FRAC_1_SQRT_2],
        ..Body::new(BodyShape::Capsule { radius: 1.5, half_height: 2.0 }, [x * 0.5, 5.0, z * 0.8]).moving([-3.0, 0.0, -2.0])
    };
    vec![blade, sphere, capsule]
}

fn run_both(state: &State, params: &SimParams, bodies: &[Body], steps: u32, advection: Advection, edge: u32) -> ((State, StepForces), (State, StepForces)) {
    let (g, _lock) = gpu().expect("GPU");
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let mut world = World::with_brick_edge(device, queue, g.pipelines.clone(), state, params.clone(), edge).unwrap();
    world.set_advection(advection);
    world.set_bodies(device, queue, bodies).unwrap();
    let gpu_state = loam_core::gpu::device::validated(device, || world.step(device, queue, steps)).and_then(|_| world.read_state(device, queue)).unwrap();
    let gpu_forces = world.read_body_forces(device, queue).unwrap();
    let mut cpu = CpuWorld::new(state.clone(), params.clone()).unwrap();
    cpu.set_bodies(bodies).unwrap();
    cpu.step_n(steps);
    ((cpu.state().clone(), cpu.body_forces().clone()), (gpu_state, gpu_forces))
}

fn assert_identical(c: &State, g: &State, what: &str) {
    if let Some(i) = (0..c.len()).find(|&i| c.mass[i] != g.mass[i] || c.velocity[i] != g.velocity[i]) {
        panic!("{what}: first difference at {:?}: cpu {} {:?} gpu {} {:?}", c.position(i), c.mass[i], c.velocity[i], g.mass[i], g.velocity[i]);
    }
}

#[test]
fn with_bodies_the_gpu_matches_the_cpu_bit_for_bit() {
    if gpu().is_none() {
        return;
    }
    let size = [20, 14, 16];
    let state = bed(size, 4.0);
    let bodies = bodies(size);
    let variants = [(1, "1"), (2, "2"), (3, "3"), (1, "4"), (2, "2,1")];
    for model in Model::ALL {
        for &(k, heuristics) in &variants {
            let params = SimParams {
                k: Reach::new(k).unwrap(),
                model,
                heuristics: Heuristic::parse_sequence(heuristics).unwrap(),
                passes: 3,
                wind: [6.0, 0.0, -3.0],
                ..SimParams::default()
            };
            for (advection, edge) in [(Advection::Gather, 8), (Advection::Scatter, 4)] {
                let what = format!("{model:?} K={k} h={heuristics} {advection:?} edge {edge}");
                let ((c, cf), (g, gf)) = run_both(&state, &params, &bodies, 12, advection, edge);
                assert_identical(&c, &g, &what);
                assert_eq!(cf, gf, "{what}: the forces");
                assert_eq!(c.total_mass(), state.total_mass(), "{what}: mass exact");
                assert!(cf.bodies.iter().any(|f| f.force != [0.0; 3]), "{what}: the sand pushes back");
            }
        }
    }
}

#[test]
fn a_blade_pushes_a_berm_and_feels_it() {
    if gpu().is_none() {
        return;
    }
    let (g, _lock) = gpu().expect("GPU");
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let size = [40, 16, 12];
    let mut state = State::new(size).unwrap();
    state.fill(&Shape::Box { min: [0.0, 0.0, 0.0], max: [39.0, 3.0, 11.0] }, 1.0).unwrap();
    let params = SimParams::default();
    let mut world = World::new(device, queue, g.pipelines.clone(), &state, params.clone()).unwrap();
    let blade = Body::new(BodyShape::Box { half_extents: [0.6, 3.0, 6.0] }, [4.0, 4.0, 6.0]).moving([12.0, 0.0, 0.0]);
    world.set_bodies(device, queue, &[blade]).unwrap();
    let mut forces = Vec::new();
    let steps = (20.0 / (12.0 * params.dt)).round() as u32;
    for _ in 0..steps {
        world.step(device, queue, 1);
        forces.push(world.read_body_forces(device, queue).unwrap().bodies[0].force[0]);
    }
    let after = world.read_state(device, queue).unwrap();
    assert_eq!(after.total_mass(), state.total_mass(), "mass exact");
    // The blade's pose in the last step (world.bodies() is the next step's).
    let next = world.bodies()[0];
    let at = Body { centre: [next.centre[0] - 12.0 * params.dt, next.centre[1], next.centre[2]], ..next };
    let inside = (0..after.len()).filter(|&i| after.mass[i] != 0 && at.contains(after.position(i).map(|c| c as f32 + 0.5))).count();
    assert!(inside <= 2, "sand inside the blade: {inside} voxels");
    // The berm ahead of the blade rises above the bed (4 voxels deep).
    let height = |x: u32| (0..size[1]).rev().find(|&y| (0..size[2]).map(|z| after.mass[after.index([x, y, z])] as f32 / 65536.0).sum::<f32>() / size[2] as f32 > 0.5).map_or(0, |y| y + 1);
    let front = at.centre[0] as u32 + 1;
    let berm = (front..(front + 4).min(size[0])).map(height).max().unwrap();
    assert!(berm >= 5, "berm height {berm} ahead of the blade at x = {front}");
    // The sand opposes the motion, more as the berm grows.
    let early: f64 = forces[2..steps as usize / 4].iter().sum::<f64>() / (steps as usize / 4 - 2) as f64;
    let late: f64 = forces[steps as usize * 3 / 4..].iter().sum::<f64>() / (steps as usize / 4) as f64;
    assert!(late < 0.0 && late < early, "force along x: early {early}, late {late}");
}

#[test]
fn a_platform_carries_the_sand_on_it_and_a_still_body_is_rock() {
    if gpu().is_none() {
        return;
    }
    let size = [24, 16, 10];
    let mut state = State::new(size).unwrap();
    state.fill(&Shape::Box { min: [5.0, 6.0, 3.0], max: [8.0, 7.0, 6.0] }, 1.0).unwrap();
    let params = SimParams::default();
    let platform = Body::new(BodyShape::Box { half_extents: [4.5, 0.5, 4.0] }, [7.0, 5.0, 5.0]).moving([4.0, 0.0, 0.0]);
    let mut cpu = CpuWorld::new(state.clone(), params.clone()).unwrap();
    cpu.set_bodies(&[platform]).unwrap();
    let steps = (2.0 / params.dt).round() as u32;
    cpu.step_n(steps);
    let s = cpu.state();
    let centroid = |s: &State| s.centre_of_mass().unwrap()[0];
    let moved = centroid(s) - centroid(&state);
    let platform_moved = cpu.bodies()[0].centre[0] - 7.0;
    assert!(moved > 0.5 * platform_moved as f64, "the sand rode {moved:.2} voxels, the platform {platform_moved:.2}");
    assert_eq!(s.total_mass(), state.total_mass());
    // A body at rest is rock: sand poured on it comes to rest on it.
    let mut still = CpuWorld::new(state.clone(), params.clone()).unwrap();
    still.set_bodies(&[Body::new(BodyShape::Box { half_extents: [4.5, 0.5, 4.0] }, [7.0, 5.0, 5.0])]).unwrap();
    still.step_n(steps);
    let lowest = (0..still.state().len()).filter(|&i| still.state().mass[i] != 0).map(|i| still.state().position(i)[1]).min().unwrap();
    assert_eq!(lowest, 6, "sand rests on the still body");
    assert!(still.body_forces().bodies[0].force == [0.0; 3]);
}

#[test]
fn bad_bodies_are_refused_with_one_line() {
    let mut cpu = CpuWorld::new(State::new([8, 8, 8]).unwrap(), SimParams::default()).unwrap();
    let ball = Body::new(BodyShape::Sphere { radius: 2.0 }, [4.0, 4.0, 4.0]);
    let err = |b: Body| cpu.clone().set_bodies(&[ball, b]).unwrap_err().to_string();
    assert!(err(Body { centre: [9.0, 1.0, 1.0], ..ball }).contains("body 2: a sphere body's centre [9.0, 1.0, 1.0] is outside the [8, 8, 8] grid"));
    assert!(err(Body { velocity: [f32::NAN, 0.0, 0.0], ..ball }).contains("must be finite"));
    assert!(err(Body::new(BodyShape::Box { half_extents: [1.0, -1.0, 1.0] }, [4.0; 3])).contains("size must be finite and above 0"));
    assert!(err(Body::new(BodyShape::Sphere { radius: 40.0 }, [4.0; 3])).contains("sphere of radius 32"));
    assert!(!err(Body { centre: [9.0, 1.0, 1.0], ..ball }).contains('\n'));
    // A refused set changes nothing.
    cpu.set_bodies(&[ball]).unwrap();
    assert!(cpu.set_bodies(&[Body { centre: [-1.0, 0.0, 0.0], ..ball }]).is_err());
    assert_eq!(cpu.bodies(), &[ball]);
    // Too fast: held to a voxel a step.
    let fast = ball.moving([1000.0, 0.0, 0.0]).held(SimParams::default().dt);
    assert!((fast.surface_speed() * SimParams::default().dt - 1.0).abs() < 1e-4);
}

#[test]
fn a_sphere_pressed_in_leaves_a_dent_whose_rim_slumps_to_the_angle_of_repose() {
    let size = [26, 16, 26];
    let mut state = State::new(size).unwrap();
    state.fill(&Shape::Box { min: [0.0, 0.0, 0.0], max: [25.0, 5.0, 25.0] }, 1.0).unwrap();
    // Heuristic 2: the sand the ball presses in spreads sideways and rises round it.
    let params = SimParams { heuristics: vec![Heuristic::Spread], ..SimParams::default() };
    let mut cpu = CpuWorld::new(state.clone(), params.clone()).unwrap();
    let ball = Body::new(BodyShape::Sphere { radius: 4.0 }, [13.0, 10.5, 13.0]).moving([0.0, -6.0, 0.0]);
    cpu.set_bodies(&[ball]).unwrap();
    // Pressed down 4 voxels (its bottom 2.5 voxels into the bed), then lifted away.
    cpu.step_n((4.0 / (6.0 * params.dt)).round() as u32);
    let pressed = cpu.bodies()[0];
    assert!((pressed.centre[1] - 6.5).abs() < 0.1, "{pressed:?}");
    cpu.set_bodies(&[]).unwrap();
    cpu.step_n(240);
    let s = cpu.state();
    assert_eq!(s.total_mass(), state.total_mass());
    let height = |x: u32, z: u32| (0..size[1]).map(|y| s.mass[s.index([x, y, z])] as f64).sum::<f64>() / 65536.0;
    // Measured: 0.90 voxel deep, 24° at the steepest (1.4 voxels deep before sand below
    // capacity that falls freely moved by whole voxels, contact.wgsl's moving_mass).
    eprintln!("the dent: {:.2} voxels deep", 6.0 - height(13, 13));
    assert!(height(13, 13) < 6.0 - 0.5, "a dent under the ball: {:.2}", height(13, 13));
    // The rim and the dent's walls: no slope steeper than the repose angle (33°) beyond the
    // grid's resolution, along x and z over two voxels.
    let tan = (params.repose as f64 + 6.0).to_radians().tan();
    let mut steepest: f64 = 0.0;
    for a in 2..size[0] - 2 {
        for b in 2..size[2] - 4 {
            steepest = steepest.max((height(a, b + 2) - height(a, b)).abs() / 2.0).max((height(b + 2, a) - height(b, a)).abs() / 2.0);
        }
    }
    eprintln!("steepest slope {:.1}°", steepest.atan().to_degrees());
    assert!(steepest <= tan, "steepest slope {:.1}°", steepest.atan().to_degrees());
    let rim = (0..size[0]).flat_map(|x| (0..size[2]).map(move |z| (x, z))).map(|(x, z)| height(x, z)).fold(0.0, f64::max);
    assert!(rim > 6.0, "the pushed sand rose round the dent: {rim:.2}");
}

#[test]
fn bodies_set_cleared_and_set_again_leave_no_rock_behind() {
    if gpu().is_none() {
        return;
    }
    let (g, _lock) = gpu().expect("GPU");
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let size = [16, 16, 16];
    let mut state = State::new(size).unwrap();
    state.fill(&Shape::Box { min: [0.0, 0.0, 0.0], max: [15.0, 3.0, 15.0] }, 1.0).unwrap();
    state.fill(&Shape::Sphere { centre: [8.0, 11.0, 8.0], radius: 2.5 }, 1.0).unwrap();
    let params = SimParams::default();
    let mut world = World::new(device, queue, g.pipelines.clone(), &state, params.clone()).unwrap();
    let mut cpu = CpuWorld::new(state.clone(), params).unwrap();
    // A slab under the falling ball, gone before it lands; then a ball elsewhere, moving.
    let slab = Body::new(BodyShape::Box { half_extents: [4.0, 0.5, 4.0] }, [8.0, 7.0, 8.0]);
    let ball = Body::new(BodyShape::Sphere { radius: 2.0 }, [3.0, 5.0, 3.0]).moving([3.0, 0.0, 3.0]);
    for bodies in [vec![slab], vec![], vec![ball]] {
        world.set_bodies(device, queue, &bodies).unwrap();
        cpu.set_bodies(&bodies).unwrap();
        world.step(device, queue, 15);
        cpu.step_n(15);
    }
    let gpu_state = world.read_state(device, queue).unwrap();
    assert_identical(cpu.state(), &gpu_state, "set, cleared, set again");
    assert_eq!(gpu_state.total_mass(), state.total_mass());
    assert_eq!(world.read_body_forces(device, queue).unwrap(), *cpu.body_forces());
}
