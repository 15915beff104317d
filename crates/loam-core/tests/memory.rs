//! Stepping a world does not grow the process's memory: every stage of both models (flow, wind,
//! a moving body, a source and a sink, all four heuristics, K = 2) and the surface's extraction,
//! hundreds of times over. Lavapipe (Mesa 22.3) recompiles a kernel at every dispatch, and never
//! frees the code, when inlining the values of a uniform buffer it reads would fold at least half
//! of it or a loop's bound depends on them: `slope_heights`, `slope_apply`, `wind` and the
//! brush (a source's stroke) grew the process by up to 870 KB a step that way, until they read
//! their uniforms from storage buffers, or (slope_apply) took flow as an override
//! (docs/performance.md, 2026-12-22). Its own test binary: its own device, and no other test
//! allocating while it measures.

mod common;

use common::{gpu, rock_blade_source_sink};
use loam_core::surface::{Surface, SurfacePipelines};
use loam_core::{Heuristic, Model, Reach, SimParams, TextureLayout, World};

/// Resident memory of this process in KB (Linux), or None.
fn resident_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status.lines().find(|l| l.starts_with("VmRSS:"))?.split_whitespace().nth(1)?.parse().ok()
}

/// Measured (lavapipe and llvmpipe GL, 2026-12-22): 8 KB and 0 KB over these steps after the
/// warm-up; 319 KB a step on lavapipe with the brush's stroke (a source's) in a uniform buffer,
/// 870 KB with slope_heights' and slope_apply's step uniforms there, 180 KB with wind's.
const STEPS: u32 = 240;
const GROWTH_LIMIT_KB: u64 = 4 * 1024;

#[test]
fn stepping_every_stage_does_not_grow_the_process() {
    let Some((g, _lock)) = gpu() else { return };
    if resident_kb().is_none() {
        common::skip::skipped("no /proc/self/status to read the process's memory from");
        return;
    }
    let every_stage = SimParams {
        model: Model::Sand,
        flow: true,
        wind: [6.0, 0.0, -3.0],
        heuristics: Heuristic::ALL.to_vec(),
        k: Reach::new(2).unwrap(),
        ..Default::default()
    };
    let cases = [
        ("sand with flow", every_stage.clone()),
        ("sand without flow", SimParams { flow: false, ..every_stage.clone() }),
        ("seed", SimParams { model: Model::Seed, flow: false, ..every_stage }),
    ];
    for (what, params) in cases {
        let growth = growth_over_steps(g, params);
        eprintln!("{what}: {STEPS} more steps grew the process by {growth} KB ({:.1} KB a step)", growth as f64 / STEPS as f64);
        assert!(growth < GROWTH_LIMIT_KB, "{what}: stepping grew the process by {growth} KB over {STEPS} steps ({:.0} KB a step)", growth as f64 / STEPS as f64);
    }
}

/// KB the process grows by over STEPS steps (and extractions) of a world with every stage, after
/// a warm-up.
fn growth_over_steps(g: &common::Gpu, params: SimParams) -> u64 {
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let (mut state, blade, exchange) = rock_blade_source_sink();
    state.add_sphere([8.0, 9.0, 6.0], 1.5, 0.6).unwrap();
    let mut world = World::new(device, queue, g.pipelines.clone(), &state, params).unwrap();
    world.set_bodies(device, queue, &[blade]).unwrap();
    world.set_exchange(device, exchange).unwrap();
    let surface_pipelines = SurfacePipelines::new(device, TextureLayout::for_backend(g.ctx.adapter.get_info().backend));
    let surface = Surface::new(device, state.size(), 4096).unwrap();
    let mut run = |steps: u32| {
        for _ in 0..steps / 10 {
            let mut encoder = device.create_command_encoder(&Default::default());
            for _ in 0..10 {
                world.encode_step(&mut encoder);
            }
            surface.encode_extract(&surface_pipelines, device, &mut encoder, world.mass_view(), 0.5);
            queue.submit([encoder.finish()]);
            device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
        }
    };
    // The first steps compile what each kernel needs once and fill the allocators' pools.
    run(60);
    let before = resident_kb().unwrap();
    run(STEPS);
    resident_kb().unwrap().saturating_sub(before)
}
