//! Flow with inertia in the sand model (`SimParams::flow`): the GPU equals the CPU reference bit
//! for bit, whatever the advection, brick size or sleeping state; a column slumps and spreads
//! further and sooner than without flow, mass exact, and comes to rest with every velocity 0.

mod common;

use common::{gpu, random_state, Rng};
use loam_core::analysis::Deposit;
use loam_core::cpu::CpuWorld;
use loam_core::{model, Advection, Heuristic, Model, Reach, SimParams, State, World};

fn flow() -> SimParams {
    SimParams { flow: true, ..SimParams::default() }
}

fn column(r0: f32, h0: f32, side: u32) -> State {
    let mut s = State::new([side, h0 as u32 + 4, side]).unwrap();
    let c = side as f32 / 2.0 - 0.5;
    s.add_height_field(1.0, |x, z| if ((x - c).powi(2) + (z - c).powi(2)).sqrt() <= r0 { h0 } else { 0.0 }).unwrap();
    s
}

/// The CPU world and a GPU world with bricks of `edge`, stepped together, compared every
/// `every` steps; returns the CPU's state at the end.
fn lockstep(state: &State, params: &SimParams, advection: Advection, edge: u32, steps: u32, every: u32, what: &str) -> State {
    let (g, _lock) = gpu().expect("GPU");
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let mut world = World::with_brick_edge(device, queue, g.pipelines.clone(), state, params.clone(), edge).unwrap();
    world.set_advection(advection);
    let mut cpu = CpuWorld::new(state.clone(), params.clone()).unwrap();
    let mut done = 0;
    while done < steps {
        let n = every.min(steps - done);
        world.step(device, queue, n);
        cpu.step_n(n);
        done += n;
        let gpu_state = world.read_state(device, queue).unwrap();
        let c = cpu.state();
        assert_eq!(c.total_mass(), state.total_mass(), "{what}: CPU mass after {done} steps");
        if let Some(i) = (0..c.len()).find(|&i| c.mass[i] != gpu_state.mass[i] || c.velocity[i] != gpu_state.velocity[i]) {
            panic!("{what}, step {done}: first difference at {:?}: cpu {} {:?}, gpu {} {:?}", c.position(i), c.mass[i], c.velocity[i], gpu_state.mass[i], gpu_state.velocity[i]);
        }
    }
    cpu.state().clone()
}

#[test]
fn flow_matches_the_cpu_bit_for_bit() {
    if gpu().is_none() {
        return;
    }
    let mut block = State::new([14, 20, 12]).unwrap();
    block.add_box([0.0, 0.0, 0.0], [13.0, 2.0, 11.0], 1.0).unwrap();
    block.add_box([4.0, 9.0, 3.0], [9.0, 14.0, 8.0], 1.0).unwrap();
    let mut tall = column(3.0, 14.0, 20);
    tall.add_box([1.0, 0.0, 1.0], [4.0, 2.0, 3.0], 0.7).unwrap();
    // A column standing on a rock shelf, beside a rock wall: the deep heights count rock as full.
    let mut shelf = column(3.0, 10.0, 20);
    shelf.set_rock_where(|[x, y, z]| (y < 3.0 && x > 13.0) || (x > 16.0 && z < 12.0 && y < 12.0)).unwrap();
    let states = [("random", random_state([12, 14, 10], 8, 0.45, 40.0)), ("falling block", block), ("tall column", tall), ("column by rock", shelf)];
    let variants = [(1, "1", 33.0), (2, "2,1", 25.0), (3, "3", 40.0)];
    // Each state with each variant, gather and scatter taking turns (every state and every K
    // meets both): the full product was the longest test of the command (408 s on GL, another
    // run beside it).
    for (i, (name, state)) in states.iter().enumerate() {
        for (j, &(k, heuristics, repose)) in variants.iter().enumerate() {
            let advection = [Advection::Gather, Advection::Scatter][(i + j) % 2];
            let params = SimParams {
                k: Reach::new(k).unwrap(),
                heuristics: Heuristic::parse_sequence(heuristics).unwrap(),
                passes: 3,
                gravity: 9.81 * 4.0,
                wind: [8.0, 0.0, -4.0],
                repose,
                ..flow()
            };
            lockstep(state, &params, advection, 8, 30, 30, &format!("flow, {name}, K={k}, h={heuristics}, repose {repose}, {advection:?}"));
        }
    }
}

/// Dust (under `model::DUST_MASS`) scattered over a half-full layer at rest, over a block below
/// capacity that falls, over a rock shelf and over nothing, some of it moving: the branches of
/// `moving_mass` (contact.wgsl) that random states seldom reach.
fn dusty(seed: u64) -> State {
    let size = [14, 16, 12];
    let mut s = State::new(size).unwrap();
    s.add_box([0.0, 0.0, 0.0], [13.0, 2.0, 11.0], 1.0).unwrap();
    s.add_box([0.0, 3.0, 0.0], [13.0, 3.0, 11.0], 0.5).unwrap();
    s.add_box([8.0, 8.0, 3.0], [11.0, 10.0, 7.0], 0.6).unwrap();
    let mut rng = Rng::new(seed);
    let shelf = |[x, y, _]: [u32; 3]| x < 4 && (7..=8).contains(&y);
    let velocity: Vec<[f32; 3]> = (0..s.len())
        .map(|i| match s.position(i) {
            p if p[1] < 4 => [0.0; 3],
            p if s.mass[i] != 0 && p[1] >= 8 => [0.0, -6.0, 0.0],
            _ if rng.unit() < 0.5 => [rng.range(-3.0, 3.0), rng.range(-12.0, 1.0), rng.range(-3.0, 3.0)],
            _ => [0.0; 3],
        })
        .collect();
    s.set_velocities(&velocity).unwrap();
    let mut mass = s.mass.clone();
    let mut velocity = s.velocity.clone();
    for i in 0..s.len() {
        let p = s.position(i);
        if mass[i] == 0 && p[1] >= 4 && !shelf(p) && rng.unit() < 0.3 {
            mass[i] = 1 + (rng.unit() * (model::DUST_MASS - 1) as f32) as u32;
        } else if mass[i] == 0 {
            velocity[i] = [0; 4];
        }
    }
    let mut s = State::from_fields(size, mass, velocity).unwrap();
    s.set_rock_where(|p| shelf(p.map(|c| c as u32))).unwrap();
    s
}

#[test]
fn dust_matches_the_cpu_bit_for_bit_with_and_without_flow() {
    if gpu().is_none() {
        return;
    }
    let state = dusty(5);
    let dust = |s: &State| (0..s.len()).filter(|&i| (1..model::DUST_MASS).contains(&s.mass[i]) && s.position(i)[1] >= 4).count();
    let before = dust(&state);
    // Of its 546 crumbs, 94 are still above the layer after 40 steps, with flow or without; 364 were
    // without the dust rule (DUST_MASS set to 1).
    assert!(before >= 200, "the state holds dust to move: {before} voxels");
    for flow_on in [false, true] {
        for (k, edge) in [(1, 4), (2, 8), (3, 4)] {
            let params = SimParams { k: Reach::new(k).unwrap(), flow: flow_on, gravity: 9.81 * 4.0, ..SimParams::default() };
            for advection in [Advection::Gather, Advection::Scatter] {
                let end = lockstep(&state, &params, advection, edge, 40, 20, &format!("dust, flow {flow_on}, K={k}, bricks of {edge}, {advection:?}"));
                let after = dust(&end);
                assert!(after * 4 < before, "flow {flow_on}, K={k}: the dust fell ({before} voxels of it, {after} left above the layer)");
            }
        }
    }
}

#[test]
fn flow_matches_the_cpu_while_bricks_sleep_at_every_brick_size() {
    if gpu().is_none() {
        return;
    }
    // A settled floor (it sleeps), a column on it that collapses and wakes it, and a ball that
    // falls onto it: the deep heights reach two bricks of 4 up and down.
    let mut state = State::new([40, 30, 36]).unwrap();
    state.add_box([0.0, 0.0, 0.0], [39.0, 3.0, 35.0], 1.0).unwrap();
    state.add_box([8.0, 4.0, 8.0], [13.0, 20.0, 13.0], 1.0).unwrap();
    state.add_sphere([28.0, 22.0, 24.0], 4.5, 1.0).unwrap();
    for edge in [4, 8, 16] {
        lockstep(&state, &flow(), Advection::Scatter, edge, 90, 15, &format!("flow, floor, column and ball, bricks of {edge}"));
    }
}

#[test]
fn switching_flow_on_and_off_between_steps_matches() {
    let Some((g, _lock)) = gpu() else { return };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let start = column(3.0, 10.0, 20);
    let (off, on) = (SimParams::default(), flow());
    for (first, then) in [(&off, &on), (&on, &off)] {
        let mut world = World::new(device, queue, g.pipelines.clone(), &start, first.clone()).unwrap();
        let mut cpu = CpuWorld::new(start.clone(), first.clone()).unwrap();
        world.step(device, queue, 10);
        cpu.step_n(10);
        world.set_params(queue, then.clone()).unwrap();
        cpu.set_params(then.clone()).unwrap();
        world.step(device, queue, 20);
        cpu.step_n(20);
        assert!(*cpu.state() == world.read_state(device, queue).unwrap(), "flow {} then {}: GPU = CPU", first.flow, then.flow);
    }
}

/// The CPU's run to rest (the reports' `--backend cpu`) reads the same states at the same steps
/// as the GPU's, so it ends where the GPU's does, after as many steps.
#[test]
fn run_to_rest_on_the_cpu_ends_where_the_gpus_does() {
    if gpu().is_none() {
        return;
    }
    let start = column(3.0, 6.0, 24);
    let (mut gpu_seen, mut cpu_seen) = (Vec::new(), Vec::new());
    let (g, lock) = gpu().expect("GPU");
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let mut world = World::new(device, queue, g.pipelines.clone(), &start, flow()).unwrap();
    let on_gpu = world.run_to_rest(device, queue, 15, 900, |n, s| gpu_seen.push((n, s.total_mass(), s.stats().max_speed))).unwrap();
    drop(lock);
    let on_cpu = CpuWorld::new(start.clone(), flow()).unwrap().run_to_rest(15, 900, |n, s| cpu_seen.push((n, s.total_mass(), s.stats().max_speed)));
    assert!(on_gpu.settled && on_cpu.settled, "both at rest within 900 steps");
    assert_eq!((on_cpu.steps, on_cpu.settled), (on_gpu.steps, on_gpu.settled));
    assert!(on_cpu.state == on_gpu.state, "the same state at rest");
    assert_eq!(cpu_seen, gpu_seen, "the same readings on the way");
    // Cut short, neither settles and both stop at the cap.
    let short = CpuWorld::new(start, flow()).unwrap().run_to_rest(15, 30, |_, _| {});
    assert_eq!((short.steps, short.settled), (30, false));
}

/// Run on the CPU reference (the same bits as the GPU: `run_to_rest_on_the_cpu_ends_where_the_gpus_does`),
/// which steps a column sooner than a software adapter.
#[test]
fn a_column_with_flow_slumps_runs_out_further_and_rests_still() {
    // a = 2, R0 = 6: τ = sqrt(H0 / g) = 1.11 s, 66 steps. Measured (CPU reference): without flow
    // the front ran out 1.01 R0 and the column rested by 7.7 τ, its deposit 1.27 R0 tall; with
    // flow 1.51 R0, by 5.0 τ, 0.89 R0 tall. (At R0 = 4, this test's until the deep gradient was
    // fitted over 5 × 5 columns and landings took Coulomb's friction, the stencil spanned the
    // column and the flow deposit stood 4.70 voxels tall against 4.73 without.)
    let (r0, h0) = (6.0, 12.0);
    let start = column(r0, h0, 40);
    let tau_steps = (h0 as f64 / 9.81).sqrt() * 60.0;
    let r0_area = (Deposit::of(&start).height.iter().filter(|&&h| h > 0.0).count() as f64 / std::f64::consts::PI).sqrt();
    let runout = |s: &State| (Deposit::of(s).front(0.25) - r0_area) / r0_area;
    let on_cpu = |params: SimParams| {
        let run = CpuWorld::new(start.clone(), params).unwrap().run_to_rest(15, 1200, |_, _| {});
        assert!(run.settled, "at rest within 1200 steps");
        (run.state, run.steps)
    };
    let (still, _) = on_cpu(SimParams::default());
    let (flowed, steps) = on_cpu(flow());
    assert_eq!(flowed.total_mass(), start.total_mass(), "mass exact");
    assert!(flowed.velocity.iter().all(|v| *v == [0; 4]), "at rest every velocity is exactly 0");
    assert!((steps as f64) <= 10.0 * tau_steps, "at rest by 10 τ: {steps} steps, τ = {tau_steps:.0} steps");
    let (with, without) = (runout(&flowed), runout(&still));
    assert!(with >= 1.25 * without, "flow runs out further: {with:.3} R0 against {without:.3} without");
    let top = |s: &State| Deposit::of(s).height.iter().copied().fold(0.0, f64::max);
    assert!(top(&flowed) < 0.8 * top(&still), "and leaves a flatter deposit: {:.2} against {:.2}", top(&flowed), top(&still));
}

/// With flow a tall column runs out as Lube et al. (2004) say: a = 4, R0 = 6, the front (the
/// outer edge of the outermost ring whose mean height exceeds 0.25 voxel) within ±30% of
/// 1.6 a^0.5, at rest by 10 τ. On the CPU reference, as the test above. Measured
/// (`examples/collapse.rs -- 6 4 --flow --cpu`): 3.02 R0 against 3.21 (0.94), at rest by 4.16 τ
/// (3.52 R0, 1.10, by 2.24 τ before the deep gradient's 5 × 5 fit and a landing's friction; with
/// the pull's window at 8 levels instead of DEEP_WINDOW = 15, 2.20, 0.69).
#[test]
fn with_flow_a_tall_column_runs_out_within_30_percent_of_lubes_law() {
    let (r0, h0) = (6.0, 24.0);
    let lube = 1.6 * (h0 as f64 / r0 as f64).sqrt();
    let start = column(r0, h0, 2 * (r0 as u32 * 7 + 2));
    let tau_steps = (h0 as f64 / 9.81).sqrt() * 60.0;
    let r0_area = (Deposit::of(&start).height.iter().filter(|&&h| h > 0.0).count() as f64 / std::f64::consts::PI).sqrt();
    let a = h0 as f64 / r0_area;
    let lube_area = 1.6 * a.sqrt();
    assert!((lube_area - lube).abs() < 0.1, "the cylinder's area gives a near {}: {a:.2}", h0 / r0);
    let run = CpuWorld::new(start.clone(), flow()).unwrap().run_to_rest(15, (12.0 * tau_steps) as u32, |_, _| {});
    let (end, steps) = (run.state, run.steps);
    assert_eq!(end.total_mass(), start.total_mass(), "mass exact");
    assert!(end.velocity.iter().all(|v| *v == [0; 4]), "at rest every velocity is exactly 0");
    assert!((steps as f64) <= 10.0 * tau_steps, "at rest by 10 τ: {steps} steps, τ = {tau_steps:.0} steps");
    let runout = (Deposit::of(&end).front(0.25) - r0_area) / r0_area;
    eprintln!("a = {a:.2}, R0 = {r0_area:.2}: runout {runout:.3} against Lube's {lube_area:.3} ({:.2}), at rest after {steps} steps ({:.2} τ)", runout / lube_area, steps as f64 / tau_steps);
    assert!((runout / lube_area - 1.0).abs() <= 0.3, "runout {runout:.3} R0 against Lube's {lube_area:.3}");
}

#[test]
fn flow_is_the_sand_models_only() {
    let err = SimParams { flow: true, model: Model::Seed, ..SimParams::default() }.validate().unwrap_err();
    assert!(err.to_string().contains("flow needs the sand model"), "{err}");
    assert!(flow().validate().is_ok());
}
