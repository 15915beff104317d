//! Active bricks: the GPU world runs each step only on the bricks that can change, and that
//! is exact. The dense CPU reference stays the oracle: GPU == CPU bit for bit while bricks sleep
//! and wake (a falling ball, edits, parameter changes), for several brick edges; the GPU's list
//! of bricks equals the CPU port of the planner step by step.

mod common;

use common::gpu;
use loam_core::cpu::bricks::plan_bricks;
use loam_core::cpu::CpuWorld;
use loam_core::{Advection, Heuristic, Reach, SimParams, State, World};

fn assert_identical(cpu: &State, gpu: &State, what: &str) {
    if let Some(i) = (0..cpu.len()).find(|&i| cpu.mass[i] != gpu.mass[i] || cpu.velocity[i] != gpu.velocity[i]) {
        let diff = (0..cpu.len()).filter(|&i| cpu.mass[i] != gpu.mass[i] || cpu.velocity[i] != gpu.velocity[i]).count();
        panic!(
            "{what}: {diff} voxels differ; first at {:?}: cpu {} {:?} gpu {} {:?}",
            cpu.position(i),
            cpu.mass[i],
            cpu.velocity[i],
            gpu.mass[i],
            gpu.velocity[i]
        );
    }
}

/// A floor `depth` voxels deep, stepped on the CPU until it is a fixed point.
fn settled_floor(size: [u32; 3], depth: f32, params: &SimParams) -> State {
    let mut state = State::new(size).unwrap();
    state.add_box([0.0, 0.0, 0.0], [size[0] as f32, depth, size[2] as f32], 1.0).unwrap();
    let mut cpu = CpuWorld::new(state, params.clone()).unwrap();
    for _ in 0..400 {
        let before = cpu.state().clone();
        cpu.step();
        if cpu.state() == &before {
            return before;
        }
    }
    panic!("the floor did not settle");
}

/// Steps the GPU world and the CPU reference in lockstep, checking each step's brick list
/// against the CPU planner and the states every `check_every` steps. Returns the list sizes.
fn lockstep(
    dq: (&wgpu::Device, &wgpu::Queue),
    world: &mut World,
    cpu: &mut CpuWorld,
    steps: u32,
    check_every: u32,
    what: &str,
) -> Vec<usize> {
    let all = vec![true; world.bricks().total as usize];
    lockstep_from(dq, world, cpu, all, steps, check_every, what)
}

/// [`lockstep`] when the bricks flagged for the first step are `woken` (not all of them).
fn lockstep_from(
    (device, queue): (&wgpu::Device, &wgpu::Queue),
    world: &mut World,
    cpu: &mut CpuWorld,
    woken: Vec<bool>,
    steps: u32,
    check_every: u32,
    what: &str,
) -> Vec<usize> {
    let tiling = *world.bricks();
    let mut changed = woken;
    let mut sizes = Vec::new();
    for step in 1..=steps {
        world.step(device, queue, 1);
        let listed = world.active_bricks(device, queue).unwrap();
        assert_eq!(listed, plan_bricks(&tiling, &changed), "{what}: bricks of step {step}");
        sizes.push(listed.len());
        changed = cpu.step_tracked(&tiling);
        if step % check_every == 0 || step == steps {
            assert_identical(cpu.state(), &world.read_state(device, queue).unwrap(), &format!("{what}, step {step}"));
        }
    }
    sizes
}

fn falling_ball_scene(size: [u32; 3], params: &SimParams) -> State {
    let mut state = settled_floor(size, 4.0, params);
    state.add_sphere([size[0] as f32 * 0.5, size[1] as f32 - 7.0, size[2] as f32 * 0.5], 4.5, 1.0).unwrap();
    state
}

#[test]
fn a_falling_ball_wakes_the_floor_it_lands_on_bit_for_bit() {
    let Some((g, _lock)) = gpu() else { return };
    let dq = (&g.ctx.device, &g.ctx.queue);
    let seq = Heuristic::parse_sequence("2,3,1").unwrap();
    let fast = SimParams { gravity: 9.81 * 4.0, ..SimParams::seed() };
    let variants = [
        ("K1 h1", fast.clone(), Advection::Scatter, &[4, 8, 16][..], 48),
        ("K2 h1 gathering", SimParams { k: Reach::new(2).unwrap(), ..fast.clone() }, Advection::Gather, &[8][..], 48),
        (
            "K3 h2,3,1 wind",
            SimParams { k: Reach::new(3).unwrap(), heuristics: seq, passes: 3, wind: [6.0, 0.0, -3.0], ..fast.clone() },
            Advection::Scatter,
            &[8][..],
            30,
        ),
        // Beyond the seed's K (the CPU's gather is slow here: fewer steps).
        ("K4 h1", SimParams { k: Reach::new(4).unwrap(), ..fast }, Advection::Scatter, &[4][..], 16),
    ];
    let size = [40, 28, 40];
    for (name, params, advection, edges, steps) in variants {
        let state = falling_ball_scene(size, &params);
        for &edge in edges {
            let mut world = World::with_brick_edge(dq.0, dq.1, g.pipelines.clone(), &state, params.clone(), edge).unwrap();
            world.set_advection(advection);
            let mut cpu = CpuWorld::new(state.clone(), params.clone()).unwrap();
            let total = world.bricks().total as usize;
            let what = format!("{name}, bricks of {edge}");
            let sizes = lockstep(dq, &mut world, &mut cpu, steps, 8, &what);
            assert_eq!(sizes[0], total, "{what}: the first step runs everywhere");
            eprintln!("{what}: {total} bricks; listed per step {sizes:?}");
            // With bricks of 16 every brick of this small grid is within reach of the ball.
            let fewest = sizes[1..].iter().copied().min().unwrap();
            assert!(edge == 16 || fewest < total, "{what}: some bricks sleep while the ball falls ({sizes:?})");
        }
    }
}

#[test]
fn a_settled_floor_sleeps_after_one_step() {
    let Some((g, _lock)) = gpu() else { return };
    let dq = (&g.ctx.device, &g.ctx.queue);
    let params = SimParams::default();
    let state = settled_floor([48, 16, 40], 5.0, &params);
    let mut world = World::new(dq.0, dq.1, g.pipelines.clone(), &state, params.clone()).unwrap();
    let mut cpu = CpuWorld::new(state, params).unwrap();
    let sizes = lockstep(dq, &mut world, &mut cpu, 6, 3, "settled floor");
    assert_eq!(sizes, vec![world.bricks().total as usize, 0, 0, 0, 0, 0], "woken once at creation, then asleep");
}

#[test]
fn run_to_rest_finds_a_settled_state_at_once_and_a_falling_ball_not_at_rest() {
    let Some((g, _lock)) = gpu() else { return };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let params = SimParams::default();
    let floor = settled_floor([24, 16, 24], 4.0, &params);
    let mut world = World::new(device, queue, g.pipelines.clone(), &floor, params.clone()).unwrap();
    let mut seen = Vec::new();
    let run = world.run_to_rest(device, queue, 10, 200, |steps, _| seen.push(steps)).unwrap();
    assert!(run.settled && run.state == floor, "a settled floor is at rest at the first check");
    assert_eq!((run.steps, seen), (10, vec![10]));
    // A ball still in the air after 40 steps: never two checks alike.
    let ball = falling_ball_scene([24, 16, 24], &params);
    let mut world = World::new(device, queue, g.pipelines.clone(), &ball, params).unwrap();
    let run = world.run_to_rest(device, queue, 10, 40, |_, _| {}).unwrap();
    assert!(!run.settled && run.steps == 40 && run.state != ball, "a falling ball is not at rest");
    assert_eq!(run.state.total_mass(), ball.total_mass());
}

/// The count `encode_copy_active_count` copies after the steps already submitted.
fn active_count(dq: (&wgpu::Device, &wgpu::Queue), world: &World) -> u32 {
    let staging = dq.0.create_buffer(&wgpu::BufferDescriptor {
        label: Some("test.active_count"),
        size: 4,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = dq.0.create_command_encoder(&Default::default());
    world.encode_copy_active_count(&mut enc, &staging, 0);
    dq.1.submit([enc.finish()]);
    bytemuck::pod_collect_to_vec::<u8, u32>(&loam_core::gpu::resources::map_and_read(dq.0, &staging).unwrap())[0]
}

#[test]
fn an_active_count_of_zero_means_the_steps_change_nothing_until_woken() {
    let Some((g, _lock)) = gpu() else { return };
    let dq = (&g.ctx.device, &g.ctx.queue);
    let params = SimParams::default();
    let state = settled_floor([32, 16, 24], 4.0, &params);
    let mut world = World::new(dq.0, dq.1, g.pipelines.clone(), &state, params.clone()).unwrap();
    world.step(dq.0, dq.1, 1);
    assert_eq!(active_count(dq, &world), world.bricks().total, "the first step runs on every brick");
    assert_eq!(active_count(dq, &world) as usize, world.active_bricks(dq.0, dq.1).unwrap().len());
    world.step(dq.0, dq.1, 1);
    assert_eq!(active_count(dq, &world), 0, "a settled floor is asleep after one step");
    let asleep = world.read_state(dq.0, dq.1).unwrap();
    world.step(dq.0, dq.1, 5);
    assert_eq!(active_count(dq, &world), 0);
    assert_identical(&asleep, &world.read_state(dq.0, dq.1).unwrap(), "steps of a sleeping world");
    // New parameters wake it: the count says so after the next step.
    world.set_params(dq.1, SimParams { gravity: -9.81, ..params }).unwrap();
    world.step(dq.0, dq.1, 1);
    assert_eq!(active_count(dq, &world), world.bricks().total);
}

/// A scene that has come to rest on the GPU: every brick asleep.
fn rested(dq: (&wgpu::Device, &wgpu::Queue), g: &common::Gpu, params: &SimParams) -> (World, CpuWorld) {
    let state = settled_floor([32, 20, 32], 4.0, params);
    let mut world = World::new(dq.0, dq.1, g.pipelines.clone(), &state, params.clone()).unwrap();
    let mut cpu = CpuWorld::new(state, params.clone()).unwrap();
    lockstep(dq, &mut world, &mut cpu, 2, 2, "rest");
    assert!(world.active_bricks(dq.0, dq.1).unwrap().is_empty());
    (world, cpu)
}

#[test]
fn edits_wake_the_bricks_they_touch() {
    let Some((g, _lock)) = gpu() else { return };
    let dq = (&g.ctx.device, &g.ctx.queue);
    let params = SimParams::default();

    // A whole new state: every brick wakes.
    let (mut world, cpu) = rested(dq, g, &params);
    let mut edited = cpu.state().clone();
    edited.add_sphere([10.0, 12.0, 20.0], 3.0, 1.0).unwrap();
    world.set_state(dq.1, &edited).unwrap();
    let mut cpu = CpuWorld::new(edited, params.clone()).unwrap();
    let sizes = lockstep(dq, &mut world, &mut cpu, 30, 10, "set_state");
    assert_eq!(sizes[0], world.bricks().total as usize);

    // A box written straight into the mass texture, then woken with wake_box: only the bricks
    // around it run, and the result is still the CPU's.
    let (mut world, cpu) = rested(dq, g, &params);
    let (lo, hi) = ([20u32, 10, 4], [24u32, 14, 8]);
    let mut edited = cpu.state().clone();
    let mut block = Vec::new();
    for z in lo[2]..hi[2] {
        for y in lo[1]..hi[1] {
            for x in lo[0]..hi[0] {
                let i = edited.index([x, y, z]);
                edited.mass[i] = loam_core::units::MASS_ONE;
                block.push(loam_core::units::MASS_ONE);
            }
        }
    }
    dq.1.write_texture(
        wgpu::TexelCopyTextureInfo { texture: world.mass_texture(), mip_level: 0, origin: wgpu::Origin3d { x: lo[0], y: lo[1], z: lo[2] }, aspect: wgpu::TextureAspect::All },
        bytemuck::cast_slice(&block),
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * 4), rows_per_image: Some(4) },
        wgpu::Extent3d { width: 4, height: 4, depth_or_array_layers: 4 },
    );
    world.wake_box(dq.1, lo, hi);
    let mut cpu = CpuWorld::new(edited, params.clone()).unwrap();
    let t = *world.bricks();
    let woken: Vec<bool> = (0..t.total)
        .map(|b| {
            let c = [b % t.grid[0], (b / t.grid[0]) % t.grid[1], b / (t.grid[0] * t.grid[1])];
            (0..3).all(|a| c[a] * t.edge < hi[a] && (c[a] + 1) * t.edge > lo[a])
        })
        .collect();
    let sizes = lockstep_from(dq, &mut world, &mut cpu, woken, 40, 10, "wake_box");
    assert!(sizes[0] > 0 && sizes[0] < world.bricks().total as usize, "only the bricks near the edit run: {sizes:?}");
}

#[test]
fn new_parameters_wake_every_brick() {
    let Some((g, _lock)) = gpu() else { return };
    let dq = (&g.ctx.device, &g.ctx.queue);
    let params = SimParams::default();
    let (mut world, mut cpu) = rested(dq, g, &params);
    // Gravity upwards: the whole floor must move, though every brick was asleep.
    let up = SimParams { gravity: -9.81, heuristics: vec![Heuristic::Spread], ..params };
    world.set_params(dq.1, up.clone()).unwrap();
    cpu.set_params(up).unwrap();
    let sizes = lockstep(dq, &mut world, &mut cpu, 20, 5, "gravity up");
    assert_eq!(sizes[0], world.bricks().total as usize);
}

#[test]
fn brush_strokes_on_the_gpu_are_the_cpus_and_wake_what_they_change() {
    use loam_core::cpu::brush::brush;
    use loam_core::Moved;
    use loam_core::Stroke;
    let Some((g, _lock)) = gpu() else { return };
    let dq = (&g.ctx.device, &g.ctx.queue);
    let params = SimParams::default();
    let (mut world, cpu) = rested(dq, g, &params);
    let mut state = cpu.state().clone();
    let strokes = [
        Stroke::sphere(state.size(), [16.0, 9.0, 16.0], 3.5, 0.6, true).unwrap().unwrap(),
        Stroke::sphere(state.size(), [5.0, 3.0, 30.0], 4.0, 0.9, false).unwrap().unwrap(),
        // Clipped by the grid's corner.
        Stroke::sphere(state.size(), [31.5, 0.0, 0.0], 2.5, 1.0, false).unwrap().unwrap(),
    ];
    let mut expected = Moved::default();
    let before = state.clone();
    let mut encoder = dq.0.create_command_encoder(&Default::default());
    for stroke in &strokes {
        let m = brush(stroke, &mut state);
        (expected.poured, expected.dug) = (expected.poured + m.poured, expected.dug + m.dug);
        world.encode_brush(dq.0, &mut encoder, stroke).unwrap();
    }
    dq.1.submit([encoder.finish()]);
    assert!(expected.poured > 0 && expected.dug > 0);
    assert_identical(&state, &world.read_state(dq.0, dq.1).unwrap(), "after the strokes");
    assert_eq!(world.brush_moved(dq.0, dq.1).unwrap(), expected);
    assert_eq!(state.total_mass() + expected.dug, before.total_mass() + expected.poured, "mass exact");
    // The next step runs on the bricks the strokes changed and those within reach of them.
    let t = *world.bricks();
    let mut woken = vec![false; t.total as usize];
    loam_core::cpu::bricks::mark_changed(&t, state.size(), &before.mass, &state.mass, &mut woken);
    let flagged = woken.iter().filter(|&&w| w).count();
    assert!(flagged > 0 && flagged < t.total as usize, "the strokes flag the bricks they changed, not all: {flagged}");
    let mut cpu = CpuWorld::new(state, params).unwrap();
    lockstep_from(dq, &mut world, &mut cpu, woken, 40, 10, "after brush strokes");
    assert!(Stroke::sphere([8, 8, 8], [100.0, 0.0, 0.0], 2.0, 0.5, true).unwrap().is_none(), "a stroke off the grid");
    assert!(Stroke::sphere([8, 8, 8], [1.0, 1.0, 1.0], f32::NAN, 0.5, true).is_err());
    // A stroke made by hand that leaves the grid, or whose amounts do not fill its box, is an
    // error and records nothing.
    let mut encoder = dq.0.create_command_encoder(&Default::default());
    let outside = Stroke { pour: true, origin: [30, 0, 0], extent: [4, 1, 1], amounts: vec![1; 4], velocity: [0; 3] };
    assert!(world.encode_brush(dq.0, &mut encoder, &outside).is_err());
    let short = Stroke { pour: true, origin: [0, 0, 0], extent: [2, 2, 2], amounts: vec![1; 3], velocity: [0; 3] };
    assert!(world.encode_brush(dq.0, &mut encoder, &short).is_err());
    dq.1.submit([encoder.finish()]);
}

#[test]
fn in_the_sand_model_a_settled_pile_is_still_and_sleeps() {
    let Some((g, _lock)) = gpu() else { return };
    let dq = (&g.ctx.device, &g.ctx.queue);
    let params = SimParams { model: loam_core::Model::Sand, ..Default::default() };
    let mut state = settled_floor([32, 16, 32], 4.0, &params);
    assert!(state.velocity.iter().all(|v| *v == [0; 4]), "sand at rest has velocity 0");
    state.add_sphere([16.0, 9.0, 16.0], 3.0, 1.0).unwrap();
    let mut world = World::new(dq.0, dq.1, g.pipelines.clone(), &state, params.clone()).unwrap();
    let mut cpu = CpuWorld::new(state, params).unwrap();
    // The pile is a fixed point after 327 steps (CPU reference; its last grains of dust, a few
    // mass units each, trickle down onto sand below capacity until their speed makes a whole
    // voxel of displacement).
    let sizes = lockstep(dq, &mut world, &mut cpu, 360, 90, "sand pile");
    assert_eq!(*sizes.last().unwrap(), 0, "the ball landed, came to rest and every brick sleeps: {sizes:?}");
    assert!(cpu.state().velocity.iter().all(|v| *v == [0; 4]), "at rest, velocity exactly 0");
}
