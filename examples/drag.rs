//! Where a step goes while a ball body is dragged through settled sand: the sandbox's opening
//! scene at 64³ (a floor four voxels deep and the ball of sand it drops), run until it sleeps,
//! then a ball body of radius 3 (the Body tool's at the default brush) dragged along a circle of
//! radius 20 through the floor, as the sandbox's grip drags it. Prints the GPU time of each pass
//! (timestamps, mean over the steps after the first 20), the wall time a step and the awake
//! bricks: the simulation's own cost, without the sandbox's frames.
//!
//! `cargo run --release -p loam-core --example drag -- [SPEED] [BRICK_EDGE]` (defaults: 30
//! voxels/s, the sandbox's fastest drag; bricks of 8).

use std::collections::BTreeMap;
use std::sync::Arc;

use loam_core::{Body, BodyShape, GpuTimer, Model, SimParams, SimPipelines, State, World};

/// Steps dragged; the first `WARM` of them are not counted.
const STEPS: u32 = 120;
const WARM: u32 = 20;

fn number(text: Option<&String>, what: &str, default: f64) -> f64 {
    match text.map(|t| t.parse::<f64>()) {
        None => default,
        Some(Ok(v)) if v.is_finite() && v > 0.0 => v,
        Some(_) => {
            eprintln!("drag: {what} '{}' is not a positive number", text.map_or("", |t| t));
            std::process::exit(2);
        }
    }
}

fn main() -> loam_core::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let speed = number(args.first(), "SPEED", 30.0) as f32;
    let edge = number(args.get(1), "BRICK_EDGE", 8.0) as u32;
    let ctx = loam_core::create_device_from_env()?;
    let (device, queue) = (&ctx.device, &ctx.queue);
    println!("{}; ball body of radius 3 dragged at {speed} voxels/s, bricks of {edge}", ctx.adapter_line());
    let n = 64.0f32;
    let mut state = State::new([64; 3])?;
    state.add_box([0.0; 3], [n - 1.0, 3.0, n - 1.0], 1.0)?;
    state.add_sphere([n * 0.5 - 0.5, n * 0.45, n * 0.5 - 0.5], n / 7.0, 1.0)?;
    let params = SimParams { model: Model::Sand, ..SimParams::default() };
    let mut world = World::with_brick_edge(device, queue, Arc::new(SimPipelines::new(device)), &state, params.clone(), edge)?;
    let mut settle = 0;
    loop {
        world.step(device, queue, 100);
        settle += 100;
        if world.active_bricks(device, queue)?.is_empty() {
            break;
        }
        if settle >= 6000 {
            eprintln!("drag: the opening scene did not fall asleep within 6,000 steps");
            std::process::exit(1);
        }
    }
    println!("asleep after {settle} steps");
    let Some(mut timer) = GpuTimer::new(device, queue, World::passes_per_step(&params) + 8) else {
        eprintln!("drag: the adapter has no timestamps");
        std::process::exit(1);
    };
    let (centre, radius) = (31.5f32, 20.0f32);
    let turn = speed / radius * params.dt;
    let mut passes: BTreeMap<&str, f64> = BTreeMap::new();
    let mut awake = Vec::new();
    let start = std::time::Instant::now();
    for i in 0..STEPS {
        let (s, c) = (i as f32 * turn).sin_cos();
        let ball = Body::new(BodyShape::Sphere { radius: 3.0 }, [centre + radius * c, 6.0, centre + radius * s]).moving([-speed * s, 0.0, speed * c]);
        world.set_bodies(device, queue, &[ball])?;
        let mut encoder = device.create_command_encoder(&Default::default());
        world.encode_step_timed(&mut encoder, Some(&mut timer));
        timer.resolve(&mut encoder);
        queue.submit([encoder.finish()]);
        let times = timer.read(device)?;
        if i >= WARM {
            for (label, ms) in times {
                *passes.entry(label).or_default() += ms;
            }
            if i % 10 == 0 {
                awake.push(world.active_bricks(device, queue)?.len());
            }
        }
    }
    let wall = start.elapsed().as_secs_f64() * 1e3 / STEPS as f64;
    let counted = (STEPS - WARM) as f64;
    let mut rows: Vec<(&str, f64)> = passes.into_iter().map(|(l, ms)| (l, ms / counted)).collect();
    rows.sort_by(|a, b| b.1.total_cmp(&a.1));
    let total: f64 = rows.iter().map(|r| r.1).sum();
    println!("GPU {total:.2} ms a step (every pass, the bodies' too), wall {wall:.1} ms a step (with the readbacks), awake bricks every 10 steps {awake:?}");
    for (label, ms) in rows {
        println!("  {label:28} {ms:6.2} ms");
    }
    Ok(())
}
