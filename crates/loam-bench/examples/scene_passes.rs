//! Where a scene's step spends its time: GPU ms per pass of one step of each `loam bench` scene,
//! with the bricks it ran on. `cargo run --release -p loam-bench --example scene_passes [N]
//! [--parts] [--edges] [--landed N] [--repeat R] [--model seed] [--scene TEXT] [--brush]`: `--parts` times the drop scene's parts woken, `--edges` each
//! scene's step for bricks of 4, 8 and 16 voxels (the brick-size measurement of
//! docs/performance.md), `--landed N` the drop scene N steps after the release, `--repeat R` the
//! median of R steps, `--model seed` the thesis's rules, `--scene TEXT` only the scenes
//! whose name contains TEXT, `--brush` the wall time of brush strokes on the settled layer,
//! `--surface` the surface extraction on the fourth scene, whole and after a step.

use std::sync::Arc;

use loam_bench::{scene_states, Scene, Stopwatch};
use loam_core::{SimPipelines, World};

/// What every measurement runs with.
struct Bench {
    /// Grid edge (cube).
    n: u32,
    device: loam_core::wgpu::Device,
    queue: loam_core::wgpu::Queue,
    pipelines: Arc<SimPipelines>,
    watch: Stopwatch,
}

fn main() -> loam_core::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let flag = |name: &str| args.iter().any(|a| a == name);
    let value = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1));
    let n: u32 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(64);
    let ctx = loam_core::create_device_from_env()?;
    println!("adapter: {}", ctx.adapter_line());
    let (device, queue) = (ctx.device.clone(), ctx.queue.clone());
    let pipelines = Arc::new(SimPipelines::new(&device));
    let watch = Stopwatch::new(&device, &queue, 64);
    let mut b = Bench { n, device, queue, pipelines, watch };
    let mut scenes = if flag("--parts") { parts(n)? } else { scene_states([n; 3])? };
    if flag("--surface") {
        return surface(&mut b, &scenes[3]);
    }
    if flag("--edges") {
        return edges(&mut b, &scenes);
    }
    if flag("--brush") {
        return brush(&b, &scenes[0]);
    }
    let repeat: usize = value("--repeat").and_then(|s| s.parse().ok()).unwrap_or(1).max(1);
    // `--landed N`: the drop scene N steps on (the ball landed, the pile sliding) instead.
    if let Some(steps) = value("--landed").and_then(|s| s.parse().ok()) {
        let drop = scenes.into_iter().find(|s| s.name == "scene: drop, falling").expect("the drop scene is listed");
        scenes = vec![Scene { name: "scene: drop, landed", settle: steps, ..drop }];
    }
    // `--model seed`: the thesis's rules instead of the default sand model.
    if args.windows(2).any(|w| w[0] == "--model" && w[1] == "seed") {
        for scene in scenes.iter_mut() {
            scene.params = loam_core::SimParams { k: scene.params.k, ..loam_core::SimParams::seed() };
        }
    }
    // `--scene TEXT`: only the scenes whose name contains TEXT.
    if let Some(only) = value("--scene") {
        scenes.retain(|s| s.name.contains(only.as_str()));
    }
    for scene in scenes {
        passes(&mut b, scene, repeat)?;
    }
    Ok(())
}

/// `--parts`: the drop scene's parts, every brick woken: an empty grid, the floor alone, the
/// ball alone, and an overfull grid.
fn parts(n: u32) -> loam_core::Result<Vec<Scene>> {
    let empty = loam_core::State::new([n; 3])?;
    let mut floor = empty.clone();
    floor.add_box([0.0; 3], [n as f32 - 1.0, (n as f32 / 8.0).floor() - 1.0, n as f32 - 1.0], 1.0)?;
    let mut ball = empty.clone();
    let c = (n as f32 - 1.0) / 2.0;
    ball.add_sphere([c, (n as f32 - 1.0) * 0.625, c], n as f32 / 4.0, 1.0)?;
    let params = loam_core::SimParams::default();
    let n3 = (n * n * n) as usize;
    let overfull = loam_core::State::from_densities([n; 3], &vec![1.5; n3])?;
    Ok([("empty, woken", empty), ("floor, woken", floor), ("ball, woken", ball), ("overfull, woken", overfull)]
        .into_iter()
        .map(|(name, state)| Scene { name, state, settle: 0, params: params.clone(), bodies: vec![] })
        .collect())
}

/// `--surface`: the surface of `scene`, extracted whole three times, then after each of three
/// steps only in the blocks that changed.
fn surface(b: &mut Bench, scene: &Scene) -> loam_core::Result<()> {
    use loam_core::surface::{Surface, SurfacePipelines, DEFAULT_ISO};
    let (device, queue) = (&b.device, &b.queue);
    let mut world = World::new(device, queue, b.pipelines.clone(), &scene.state, scene.params.clone())?;
    let sp = SurfacePipelines::new(device, b.pipelines.layout());
    let mut surface = Surface::new(device, [b.n; 3], 1024)?;
    surface.extract_checked(&sp, device, queue, world.mass_view(), DEFAULT_ISO)?;
    for _ in 0..3 {
        let s = b.watch.run(device, queue, |r| surface.encode_extract_timed(&sp, device, r.encoder, world.mass_view(), DEFAULT_ISO, r.timer.as_deref_mut()))?;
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
        let s = b.watch.run(device, queue, |r| surface.encode_extract_changed(&sp, device, r.encoder, world.mass_view(), DEFAULT_ISO, &changed, r.timer.as_deref_mut()))?;
        println!("{} changed blocks of 4³: {:?}", changed.len(), s.labels.iter().map(|(l, t)| format!("{l} {t:.2}")).collect::<Vec<_>>());
    }
    Ok(())
}

/// `--edges`: each scene's step for bricks of 4, 8 and 16 voxels, the median of 5.
fn edges(b: &mut Bench, scenes: &[Scene]) -> loam_core::Result<()> {
    let (device, queue) = (&b.device, &b.queue);
    for scene in scenes {
        let mut line = format!("{:<26}", scene.name);
        // Each edge's world stepped in turn, so that all see the same machine.
        let mut worlds = Vec::new();
        for edge in [4, 8, 16] {
            let mut w = World::with_brick_edge(device, queue, b.pipelines.clone(), &scene.state, scene.params.clone(), edge)?;
            w.step(device, queue, scene.settle + 1);
            worlds.push((edge, w, Vec::new()));
        }
        for _ in 0..5 {
            for (_, w, ms) in worlds.iter_mut() {
                let s = b.watch.run(device, queue, |r| w.encode_step_timed(r.encoder, r.timer.as_deref_mut()))?;
                ms.push(s.gpu_ms(""));
            }
        }
        for (edge, w, ms) in worlds {
            let listed = w.active_bricks(device, queue)?.len();
            line += &format!("  edge {edge}: {:8.3} ms ({listed}/{} bricks)", median(ms), w.bricks().total);
        }
        println!("{line}");
    }
    Ok(())
}

/// `--brush`: wall time of brush strokes (pour, then dig, in turn) on `scene`, the settled layer.
fn brush(b: &Bench, scene: &Scene) -> loam_core::Result<()> {
    let (device, queue, n) = (&b.device, &b.queue, b.n);
    let world = World::new(device, queue, b.pipelines.clone(), &scene.state, scene.params.clone())?;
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
    Ok(())
}

/// One scene: the median of `repeat` steps, per pass (timestamps), and of as many untimed
/// steps (wall time), with the bricks the step ran on.
fn passes(b: &mut Bench, scene: Scene, repeat: usize) -> loam_core::Result<()> {
    let (device, queue, n) = (&b.device, &b.queue, b.n);
    let mut world = World::new(device, queue, b.pipelines.clone(), &scene.state, scene.params.clone())?;
    world.step(device, queue, scene.settle + 1);
    if scene.name.ends_with("woken") {
        world.set_state(queue, &scene.state)?;
    }
    let mut samples = Vec::new();
    for _ in 0..repeat {
        samples.push(b.watch.run(device, queue, |r| world.encode_step_timed(r.encoder, r.timer.as_deref_mut()))?);
    }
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
    Ok(())
}

/// The median of `v` (the upper one of an even count).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
