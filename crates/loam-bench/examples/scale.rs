//! Does a settled world cost what its moving sand costs? On an N³ grid (default 256): a ball
//! falling through empty space, then the same ball over a settled floor; GPU ms per step of
//! each, with the bricks each step ran on. `cargo run --release -p loam-bench --example scale [N]`.

use std::sync::Arc;

use loam_bench::Stopwatch;
use loam_core::{SimParams, SimPipelines, State, World};

fn main() -> loam_core::Result<()> {
    let n: u32 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(256);
    let ctx = loam_core::create_device_from_env()?;
    println!("adapter: {}", ctx.adapter_line());
    let (device, queue) = (&ctx.device, &ctx.queue);
    let pipelines = Arc::new(SimPipelines::new(device));
    let mut watch = Stopwatch::new(device, queue, 64);
    let params = SimParams::default();
    let size = [n; 3];
    let ball = |s: &mut State| s.add_sphere([n as f32 / 2.0, n as f32 * 0.6, n as f32 / 2.0], 10.0, 1.0);

    // The floor, stepped on the GPU until every brick sleeps.
    let mut floor = State::new(size)?;
    floor.add_box([0.0; 3], [n as f32 - 1.0, 7.0, n as f32 - 1.0], 1.0)?;
    let mut world = World::new(device, queue, pipelines.clone(), &floor, params.clone())?;
    let mut settle = 0;
    while settle < 400 {
        world.step(device, queue, 10);
        settle += 10;
        if world.active_bricks(device, queue)?.is_empty() {
            break;
        }
    }
    let settled = world.read_state(device, queue)?;
    println!("floor 8 voxels deep settled after {settle} steps ({} bricks of {})", world.bricks().total, world.bricks().edge);

    let mut alone = State::new(size)?;
    ball(&mut alone)?;
    let mut over_floor = settled;
    ball(&mut over_floor)?;
    // Both worlds stepped in turn, so that both see the same machine.
    let mut worlds = Vec::new();
    let mut floor_only = over_floor.clone();
    for i in 0..floor_only.len() {
        if floor_only.position(i)[1] > 20 {
            floor_only.mass[i] = 0;
            floor_only.velocity[i] = [0; 4];
        }
    }
    let stats = over_floor.stats();
    println!("over floor: {stats:?}");
    for (name, state) in [("ball alone", alone), ("ball over the settled floor", over_floor), ("settled floor, ball removed", floor_only)] {
        let mut w = World::new(device, queue, pipelines.clone(), &state, params.clone())?;
        w.step(device, queue, 2);
        worlds.push((name, w, Vec::new()));
    }
    for _ in 0..7 {
        for (_, w, ms) in worlds.iter_mut() {
            let s = watch.run(device, queue, |r| w.encode_step_timed(r.encoder, r.timer.as_deref_mut()))?;
            ms.push(if s.labels.is_empty() { s.wall_ms } else { s.gpu_ms("") });
            if std::env::var_os("LOAM_PASSES").is_some() {
                println!("{:?}", s.labels.iter().map(|(l, t)| format!("{l} {t:.2}")).collect::<Vec<_>>());
            }
        }
    }
    for (name, w, mut ms) in worlds {
        ms.sort_by(f64::total_cmp);
        let (active, sources) = (w.active_bricks(device, queue)?.len(), w.source_bricks(device, queue)?.len());
        println!("{name} ({n}³): median {:.2} ms per step (of 7, stepped in turn), {active} bricks active, {sources} with sources", ms[3]);
    }
    Ok(())
}
