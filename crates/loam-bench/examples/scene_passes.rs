//! Where a scene's step spends its time: GPU ms per pass of one step of each `loam bench` scene,
//! with the bricks it ran on. `cargo run --release -p loam-bench --example scene_passes [N]
//! [--parts] [--edges] [--landed N] [--repeat R] [--model seed] [--scene TEXT] [--brush]`: `--parts` times the drop scene's parts woken, `--edges` each
//! scene's step for bricks of 4, 8 and 16 voxels (the brick-size measurement of
//! docs/performance.md), `--landed N` the drop scene N steps after the release, `--repeat R` the
//! median of R steps, `--model seed` the thesis's rules, `--scene TEXT` only the scenes
//! whose name contains TEXT, `--brush` the wall time of brush strokes on the settled layer.

use std::sync::Arc;

use loam_bench::{scene_states, Stopwatch};
use loam_core::{SimPipelines, World};

fn main() -> loam_core::Result<()> {
    let n: u32 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(64);
    let ctx = loam_core::create_device_from_env()?;
    println!("adapter: {}", ctx.adapter_line());
    let (device, queue) = (&ctx.device, &ctx.queue);
    let pipelines = Arc::new(SimPipelines::new(device));
    let mut watch = Stopwatch::new(device, queue, 64);
    let mut scenes = scene_states([n; 3])?;
    if std::env::args().any(|a| a == "--parts") {
        // The drop scene's parts, every brick woken: an empty grid, the floor alone, the ball alone.
        let empty = loam_core::State::new([n; 3])?;
        let mut floor = empty.clone();
        floor.add_box([0.0; 3], [n as f32 - 1.0, (n as f32 / 8.0).floor() - 1.0, n as f32 - 1.0], 1.0)?;
        let mut ball = empty.clone();
        let c = (n as f32 - 1.0) / 2.0;
        ball.add_sphere([c, (n as f32 - 1.0) * 0.625, c], n as f32 / 4.0, 1.0)?;
        let params = loam_core::SimParams::default();
        let n3 = (n * n * n) as usize;
        let overfull = loam_core::State::from_densities([n; 3], &vec![1.5; n3])?;
        scenes = [("empty, woken", empty), ("floor, woken", floor), ("ball, woken", ball), ("overfull, woken", overfull)]
            .into_iter()
            .map(|(name, state)| loam_bench::Scene { name, state, settle: 0, params: params.clone() })
            .collect();
    }
    if std::env::args().any(|a| a == "--surface") {
        use loam_core::surface::{Surface, SurfacePipelines, DEFAULT_ISO};
        let scene = &scenes[3];
        let world = World::new(device, queue, pipelines.clone(), &scene.state, scene.params.clone())?;
        let sp = SurfacePipelines::new(device, pipelines.layout());
        let mut surface = Surface::new(device, [n; 3], 1024)?;
        surface.extract_checked(&sp, device, queue, world.mass_view(), DEFAULT_ISO)?;
        let mut world = world;
        for _ in 0..3 {
            let s = watch.run(device, queue, |r| surface.encode_extract_timed(&sp, device, r.encoder, world.mass_view(), DEFAULT_ISO, r.timer.as_deref_mut()))?;
            println!("full: {:?}", s.labels.iter().map(|(l, t)| format!("{l} {t:.2}")).collect::<Vec<_>>());
        }
        // A step of the falling ball, then an extraction of the blocks that changed.
        for _ in 0..3 {
            let before = world.read_state(device, queue)?;
            world.step(device, queue, 1);
            let after = world.read_state(device, queue)?;
            let mut changed: Vec<[u32; 3]> = (0..after.len()).filter(|&i| before.mass[i] != after.mass[i]).map(|i| after.position(i).map(|c| c / 4)).collect();
            changed.sort_unstable();
            changed.dedup();
            let s = watch.run(device, queue, |r| {
                surface.encode_extract_changed(&sp, device, r.encoder, world.mass_view(), DEFAULT_ISO, &changed, r.timer.as_deref_mut())
            })?;
            println!("{} changed blocks of 4³: {:?}", changed.len(), s.labels.iter().map(|(l, t)| format!("{l} {t:.2}")).collect::<Vec<_>>());
        }
        return Ok(());
    }
    if std::env::args().any(|a| a == "--edges") {
        for scene in &scenes {
            let mut line = format!("{:<26}", scene.name);
            // Each edge's world stepped in turn, so that all see the same machine.
            let mut worlds = Vec::new();
            for edge in [4, 8, 16] {
                let mut w = World::with_brick_edge(device, queue, pipelines.clone(), &scene.state, scene.params.clone(), edge)?;
                w.step(device, queue, scene.settle + 1);
                worlds.push((edge, w, Vec::new()));
            }
            for _ in 0..5 {
                for (_, w, ms) in worlds.iter_mut() {
                    let s = watch.run(device, queue, |r| w.encode_step_timed(r.encoder, r.timer.as_deref_mut()))?;
                    ms.push(s.gpu_ms(""));
                }
            }
            for (edge, w, mut ms) in worlds {
                ms.sort_by(f64::total_cmp);
                let listed = w.active_bricks(device, queue)?.len();
                line += &format!("  edge {edge}: {:8.3} ms ({listed}/{} bricks)", ms[2], w.bricks().total);
            }
            println!("{line}");
        }
        return Ok(());
    }
    let args: Vec<String> = std::env::args().collect();
    // `--brush`: wall time of brush strokes (pour, then dig, in turn) on the settled layer.
    if args.iter().any(|a| a == "--brush") {
        let scene = &scenes[0];
        let world = World::new(device, queue, pipelines.clone(), &scene.state, scene.params.clone())?;
        let c = (n as f32 - 1.0) / 2.0;
        let mut walls = Vec::new();
        for i in 0..16 {
            let pour = i % 2 == 0;
            let Some(stroke) = loam_core::Stroke::sphere([n; 3], [c, n as f32 / 2.0, c], 3.0, 0.5, pour)? else { continue };
            let t = std::time::Instant::now();
            let mut encoder = device.create_command_encoder(&Default::default());
            world.encode_brush(device, &mut encoder, &stroke)?;
            queue.submit([encoder.finish()]);
            device.poll(loam_core::wgpu::PollType::wait_indefinitely()).map_err(loam_core::Error::Poll)?;
            walls.push(t.elapsed().as_secs_f64() * 1e3);
        }
        walls.sort_by(f64::total_cmp);
        println!("brush strokes ({n}³, radius 3, pour and dig in turn): median {:.3} ms wall, range {:.3}-{:.3}", walls[walls.len() / 2], walls[0], walls[walls.len() - 1]);
        return Ok(());
    }
    let repeat: usize = args.iter().position(|a| a == "--repeat").and_then(|i| args.get(i + 1)).and_then(|s| s.parse().ok()).unwrap_or(1).max(1);
    // `--landed N`: the drop scene N steps on (the ball landed, the pile sliding) instead.
    if let Some(steps) = args.iter().position(|a| a == "--landed").and_then(|i| args.get(i + 1)).and_then(|s| s.parse().ok()) {
        let drop = scenes.into_iter().find(|s| s.name == "scene: drop, falling").expect("the drop scene is listed");
        scenes = vec![loam_bench::Scene { name: "scene: drop, landed", settle: steps, ..drop }];
    }
    // `--model seed`: the thesis's rules instead of the default sand model.
    if args.windows(2).any(|w| w[0] == "--model" && w[1] == "seed") {
        for scene in scenes.iter_mut() {
            scene.params = loam_core::SimParams { k: scene.params.k, ..loam_core::SimParams::seed() };
        }
    }
    // `--scene TEXT`: only the scenes whose name contains TEXT.
    if let Some(only) = args.iter().position(|a| a == "--scene").and_then(|i| args.get(i + 1)) {
        scenes.retain(|s| s.name.contains(only.as_str()));
    }
    for scene in scenes {
        let mut world = World::new(device, queue, pipelines.clone(), &scene.state, scene.params.clone())?;
        world.step(device, queue, scene.settle + 1);
        if scene.name.ends_with("woken") {
            world.set_state(queue, &scene.state)?;
        }
        // The median of `--repeat R` steps (default 1), per pass.
        let mut samples = Vec::new();
        for _ in 0..repeat {
            samples.push(watch.run(device, queue, |r| world.encode_step_timed(r.encoder, r.timer.as_deref_mut()))?);
        }
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let bricks = world.active_bricks(device, queue)?.len();
        let sources = world.source_bricks(device, queue)?.len();
        let step = median(samples.iter().map(|s| s.gpu_ms("")).collect());
        // The same steps untimed, submitted and waited for one by one: wall time per step.
        let mut walls = Vec::new();
        for _ in 0..repeat {
            let t = std::time::Instant::now();
            world.step(device, queue, 1);
            device.poll(loam_core::wgpu::PollType::wait_indefinitely()).map_err(loam_core::Error::Poll)?;
            walls.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let wall = median(walls);
        println!("{} ({n}³): {bricks} of {} bricks ({sources} with sources), {step:.3} ms (timestamps), {wall:.3} ms wall", scene.name, world.bricks().total);
        for (i, (label, _)) in samples[0].labels.iter().enumerate() {
            let ms = median(samples.iter().map(|s| s.labels.get(i).map_or(0.0, |l| l.1)).collect());
            println!("  {label:<24} {ms:9.3}");
        }
    }
    Ok(())
}
