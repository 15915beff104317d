//! Stability under extreme input (the cases of `loam report stability`): dt up to 0.5 s,
//! gravity x100, wind far past gravity, a full grid, a single voxel, 50x capacity,
//! checkerboards, densities of exactly 0.5 and 1.0, speeds far beyond K/dt, and 1x1x1, 1x64x1
//! and 256x2x256 grids. After every step: all values finite, no negative density, mass exact,
//! speed within K/dt·√3 + (|g| + |wind|)·dt. The CPU reference runs every case for every K and
//! heuristic; the GPU runs each case and must match the CPU bit for bit.

mod common;

use common::Rng;
use loam_core::cpu::CpuWorld;
use loam_core::units::MASS_ONE;
use loam_core::{Heuristic, Reach, SimParams, State, World};

struct Case {
    name: &'static str,
    state: State,
    params: SimParams,
}

fn sphere_on_floor(size: [u32; 3]) -> State {
    let mut s = State::new(size).unwrap();
    let [x, y, z] = size.map(|d| d as f32);
    s.add_box([0.0, 0.0, 0.0], [x - 1.0, (y / 8.0).floor(), z - 1.0], 1.0).unwrap();
    s.add_sphere([(x - 1.0) / 2.0, y * 0.6, (z - 1.0) / 2.0], x.min(y).min(z) / 4.0, 1.0).unwrap();
    s
}

fn checkerboard(n: u32, hi: f32, lo: f32) -> State {
    let d: Vec<f32> = (0..n * n * n).map(|i| if (i % n + (i / n) % n + i / (n * n)) & 1 == 0 { hi } else { lo }).collect();
    State::from_densities([n; 3], &d).unwrap()
}

fn cases() -> Vec<Case> {
    let d = SimParams::default();
    let n = 16u32;
    let mut v = Vec::new();
    let mut push = |name, state, params| v.push(Case { name, state, params });
    push("dt 0.5 s", sphere_on_floor([n; 3]), SimParams { dt: 0.5, ..d.clone() });
    push("gravity x100", sphere_on_floor([n; 3]), SimParams { gravity: 981.0, ..d.clone() });
    push("wind >> gravity", sphere_on_floor([n; 3]), SimParams { wind: [2000.0, 0.0, 500.0], ..d.clone() });
    push("full grid", State::from_densities([n; 3], &vec![1.0; (n * n * n) as usize]).unwrap(), d.clone());
    let mut one = State::new([n; 3]).unwrap();
    one.add_box([7.0, 12.0, 7.0], [7.0, 12.0, 7.0], 0.7).unwrap();
    push("single voxel", one, d.clone());
    let mut heavy = State::new([n; 3]).unwrap();
    heavy.add_box([8.0, 8.0, 8.0], [8.0, 8.0, 8.0], 50.0).unwrap();
    push("50x capacity", heavy, d.clone());
    push("checkerboard 1/0", checkerboard(n, 1.0, 0.0), d.clone());
    push("checkerboard 2/0.5", checkerboard(n, 2.0, 0.5), d.clone());
    let mut half = State::new([n; 3]).unwrap();
    half.add_box([0.0, 0.0, 0.0], [15.0, 7.0, 15.0], 0.5).unwrap();
    push("density 0.5", half, d.clone());
    let mut exact = State::new([n; 3]).unwrap();
    exact.add_box([4.0, 4.0, 4.0], [11.0, 11.0, 11.0], 1.0).unwrap();
    push("density 1.0", exact, d.clone());
    let mut fast = sphere_on_floor([n; 3]);
    let mut rng = Rng::new(7);
    let vel: Vec<[f32; 3]> = (0..fast.len()).map(|_| [0, 1, 2].map(|_| rng.range(-10_000.0, 10_000.0))).collect();
    fast.set_velocities(&vel).unwrap();
    push("speed >> K/dt", fast, d.clone());
    let mut single = State::new([1, 1, 1]).unwrap();
    single.mass[0] = 3 * MASS_ONE / 2;
    single.velocity[0] = [1 << 20, -(1 << 22), 1 << 18, 0];
    push("grid 1x1x1", single, SimParams { wind: [30.0, 0.0, 0.0], ..d.clone() });
    let mut column = State::new([1, 64, 1]).unwrap();
    column.add_box([0.0, 20.0, 0.0], [0.0, 50.0, 0.0], 1.3).unwrap();
    push("grid 1x64x1", column, d.clone());
    push("grid 256x2x256", sphere_on_floor([256, 2, 256]), d.clone());
    v
}

fn speed_bound(p: &SimParams) -> f32 {
    let wind = p.wind.iter().map(|w| w * w).sum::<f32>().sqrt();
    p.max_speed() * 3f32.sqrt() + (p.gravity.abs() + wind) * p.dt + 1e-4
}

/// Panics with the case, parameters and step when a check fails.
fn check(what: &str, step: u32, s: &State, mass0: u64, bound: f32) {
    for (i, d) in s.densities().iter().enumerate() {
        assert!(d.is_finite() && *d >= 0.0, "{what}, step {step}: density {d} at {:?}", s.position(i));
    }
    for v in s.velocities() {
        assert!(v.iter().all(|c| c.is_finite()), "{what}, step {step}: velocity {v:?}");
    }
    assert_eq!(s.total_mass(), mass0, "{what}, step {step}: mass changed");
    let speed = s.stats().max_speed;
    assert!(speed <= bound, "{what}, step {step}: speed {speed} above the bound {bound}");
}

#[test]
fn every_case_stays_finite_exact_and_bounded_on_the_cpu_for_every_k_and_heuristic() {
    let mut runs = 0;
    for case in cases() {
        let mass0 = case.state.total_mass();
        assert!(mass0 > 0, "{}: the case holds soil", case.name);
        let mut variants: Vec<(u32, Vec<Heuristic>)> = (1..=3).flat_map(|k| Heuristic::ALL.map(|h| (k, vec![h]))).collect();
        variants.push((2, Heuristic::parse_sequence("2,1,2,1").unwrap()));
        for (k, h) in variants {
            let params = SimParams { k: Reach::new(k).unwrap(), heuristics: h.clone(), ..case.params.clone() };
            let what = format!("{} (K={k}, h={h:?})", case.name);
            let bound = speed_bound(&params);
            // The big grid with K = 3 is slow on the CPU: fewer steps there.
            let steps = if case.state.len() > 100_000 { 3 } else { 20 };
            let mut w = CpuWorld::new(case.state.clone(), params).unwrap();
            for step in 1..=steps {
                w.step();
                check(&what, step, w.state(), mass0, bound);
            }
            runs += 1;
        }
    }
    assert_eq!(runs, 14 * 13);
}

#[test]
fn speeds_far_beyond_k_over_dt_are_held_after_one_step() {
    let case = cases().into_iter().find(|c| c.name == "speed >> K/dt").unwrap();
    let before = case.state.stats().max_speed;
    assert!(before > 5_000.0, "the case starts fast ({before})");
    for k in 1..=3 {
        let params = SimParams { k: Reach::new(k).unwrap(), ..case.params.clone() };
        let bound = speed_bound(&params);
        let mut w = CpuWorld::new(case.state.clone(), params).unwrap();
        w.step();
        assert!(w.state().stats().max_speed <= bound, "K={k}: {} > {bound}", w.state().stats().max_speed);
    }
}

#[test]
fn every_case_on_the_gpu_matches_the_cpu_bit_for_bit() {
    let Some((gpu, _guard)) = common::gpu() else { return };
    let (device, queue) = (&gpu.ctx.device, &gpu.ctx.queue);
    for case in cases() {
        for (k, h) in [(1, Heuristic::PushUp), (3, Heuristic::Spread)] {
            let params = SimParams { k: Reach::new(k).unwrap(), heuristics: vec![h], ..case.params.clone() };
            let what = format!("{} (K={k}, h{})", case.name, h.number());
            let bound = speed_bound(&params);
            let mass0 = case.state.total_mass();
            let mut cpu = CpuWorld::new(case.state.clone(), params.clone()).unwrap();
            let scope = device.push_error_scope(loam_core::wgpu::ErrorFilter::Validation);
            let mut world = World::new(device, queue, gpu.pipelines.clone(), &case.state, params).unwrap();
            for step in 1..=3 {
                world.step(device, queue, 1);
                cpu.step();
                let s = world.read_state(device, queue).unwrap();
                check(&what, step, &s, mass0, bound);
                assert!(s == *cpu.state(), "{what}, step {step}: GPU and CPU differ");
            }
            assert!(pollster::block_on(scope.pop()).is_none(), "{what}: validation error");
        }
    }
}
