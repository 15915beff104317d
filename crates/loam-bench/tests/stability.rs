//! Stability under extreme input (`loam_bench::stability`, the cases of `loam report
//! stability`): dt up to 0.5 s, gravity x100, wind far past gravity, a full grid, a single
//! voxel, 50x capacity, checkerboards, densities of exactly 0.5 and 1.0, speeds far beyond K/dt,
//! and 1x1x1, 1x64x1 and 256x2x256 grids. After every step: mass exact, no voxel holding more
//! than the whole world or 2^31 units (a mass that wrapped below 0), speed within
//! K/dt·√3 + (|g| + |wind|)·dt.
//! The CPU reference runs every case for every K and heuristic; the GPU runs each case and must
//! match the CPU bit for bit.

// The device opener and random states loam-core's tests use: one definition for both crates.
#[path = "../../loam-core/tests/common/mod.rs"]
mod common;

use loam_bench::stability::{speed_bound, variants};
use loam_core::cpu::CpuWorld;
use loam_core::{Heuristic, Reach, SimParams, State, World};

fn cases() -> Vec<loam_bench::stability::Case> {
    loam_bench::stability::cases().unwrap()
}

/// Panics with the case, parameters and step when a check fails.
fn check(what: &str, step: u32, s: &State, mass0: u64, bound: f32) {
    // Mass and velocity are integers (always finite, mass never negative): what can go wrong is
    // a mass that wrapped below 0 and reads as nearly 2^32 units. No voxel may hold more than
    // the world's mass, nor more than 2^31 units (32768 capacities; the most any case starts
    // with in one voxel is 50).
    let most = mass0.min(1 << 31);
    if let Some(i) = s.mass.iter().position(|&m| m as u64 > most) {
        panic!("{what}, step {step}: {} mass units at {:?}, more than {most} (the world holds {mass0})", s.mass[i], s.position(i));
    }
    assert_eq!(s.total_mass(), mass0, "{what}, step {step}: mass changed");
    let speed = s.stats().max_speed;
    assert!(speed <= bound, "{what}, step {step}: speed {speed} above the bound {bound}");
}

#[test]
fn every_case_stays_exact_and_bounded_on_the_cpu_for_every_k_and_heuristic() {
    let mut runs = 0;
    for case in cases() {
        let mass0 = case.state.total_mass();
        assert!(mass0 > 0, "{}: the case holds soil", case.name);
        for (k, h) in variants(false) {
            let params = SimParams { k, heuristics: h.clone(), ..case.params.clone() };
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
    for k in Reach::seed() {
        let params = SimParams { k, ..case.params.clone() };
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
        for (k, h, model) in [
            (Reach::ONE, Heuristic::PushUp, loam_core::Model::Sand),
            (Reach::new(3).unwrap(), Heuristic::Spread, loam_core::Model::Sand),
            (Reach::new(2).unwrap(), Heuristic::SpreadAbove, loam_core::Model::Seed),
        ] {
            let params = SimParams { k, heuristics: vec![h], model, ..case.params.clone() };
            let what = format!("{} ({model}, K={k}, h{})", case.name, h.number());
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
