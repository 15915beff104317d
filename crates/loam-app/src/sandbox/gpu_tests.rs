//! The sandbox's GPU side without a window: the simulation's batches on one device, the view
//! (mass copy and surface) on another, for the grid sizes whose layer counts wgpu-hal's GL
//! backend could mistake for a cube-map array (48³, 96³). Run with `WGPU_BACKEND=gl` and
//! `WGPU_BACKEND=vulkan`.

use loam_core::gpu::device::{request_device, validated};
use loam_core::TextureLayout;
use loam_core::surface::{cpu, Mesh};
use loam_core::{wgpu, SimParams};

use super::batches::Batches;
use super::default_scene;
use super::view::{GridView, ISO};

/// What a skipped GPU test reports (`SKIPPED <test>: <why>`), shared with every test binary of
/// the workspace.
#[path = "../../../loam-core/tests/common/skip.rs"]
pub(super) mod skip;

/// The tests of this file take turns with the device (lavapipe and wgpu have had bugs with
/// devices made concurrently).
static DEVICE_TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// This test's turn with a new device, or `None` (the test reported as skipped) when
/// `LOAM_SKIP_GPU_TESTS=1` or no adapter opens.
pub(super) fn device_turn() -> Option<(std::sync::MutexGuard<'static, ()>, loam_core::GpuContext)> {
    if let Some(why) = skip::skip_requested() {
        skip::skipped(&why);
        return None;
    }
    let turn = DEVICE_TURN.lock().unwrap_or_else(|e| e.into_inner());
    match loam_core::create_device_from_env() {
        Ok(ctx) => Some((turn, ctx)),
        Err(e) => {
            skip::skipped(&e.to_string());
            None
        }
    }
}

/// Extracts until the surface fits (growing it as the sandbox does); returns the mesh. Each
/// timed extraction's GPU time is the sum of its passes' timestamps, so it lies within the wall
/// time of its submission (above 0), or is exactly 0 on a device without timestamps.
fn extract(view: &mut GridView, device: &wgpu::Device, queue: &wgpu::Queue) -> Mesh {
    let timestamps = device.features().contains(wgpu::Features::TIMESTAMP_QUERY);
    loop {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.test.extract") });
        let Some(times) = view.extract(device, queue, &mut encoder, true).unwrap() else { break };
        assert!(times.wall_ms.is_finite() && times.wall_ms > 0.0, "{times:?}");
        if timestamps {
            assert!(times.gpu_ms > 0.0 && times.gpu_ms <= times.wall_ms, "GPU time of the passes within the submission's wall time: {times:?}");
        } else {
            assert_eq!(times.gpu_ms, 0.0, "no timestamps, no GPU time: {times:?}");
        }
        queue.submit([encoder.finish()]);
        view.check_capacity(device, queue).unwrap();
    }
    view.surface().read_mesh(device, queue).unwrap()
}

fn same_triangles(cpu: &Mesh, gpu: &Mesh, what: &str) {
    assert_eq!(cpu.triangle_count(), gpu.triangle_count(), "{what}: triangle counts");
    assert!(cpu.triangle_count() > 1000, "{what}: {} triangles", cpu.triangle_count());
    let (a, b) = (cpu.canonical(), gpu.canonical());
    let dp = a.vertices.iter().zip(&b.vertices).flat_map(|(u, v)| (0..3).map(move |k| (u.position[k] - v.position[k]).abs())).fold(0f32, f32::max);
    assert!(dp <= 1e-5, "{what}: positions differ by {dp}");
}

#[test]
fn the_view_of_48_and_96_cubed_grids_holds_the_worlds_mass_and_surface() {
    let Some((_turn, ctx)) = device_turn() else { return };
    eprintln!("adapter: {}", ctx.adapter_line());
    let (device, queue) = (&ctx.device, &ctx.queue);
    // The simulation's own device, as in the sandbox (the same one when a second cannot be had).
    let (sim_device, sim_queue) = pollster::block_on(request_device(&ctx.adapter)).unwrap_or_else(|_| (device.clone(), queue.clone()));
    let layout = TextureLayout::for_backend(ctx.adapter.get_info().backend);
    for n in [48, 96] {
        let what = format!("{n}³ on {layout:?}");
        let state = default_scene(n);
        let mut batches = Batches::new(sim_device.clone(), sim_queue.clone(), &state, SimParams::default(), 1).unwrap();
        assert_eq!(batches.world().texture_layout(), layout);
        let mut view = validated(device, || GridView::new(device, queue, layout, state.size(), &state.mass)).unwrap().unwrap();
        assert_eq!(view.read_mass(device, queue).unwrap(), state.mass, "{what}: the view's copy of the opening mass");
        let opening = validated(device, || extract(&mut view, device, queue)).unwrap();
        same_triangles(&cpu::marching_cubes(&state.densities(), state.size(), ISO), &opening, &format!("{what}, opening"));

        // One batch: its mass comes back through the readback thread, equal to the world's.
        batches.single_step();
        batches.schedule(0.0, true, 1);
        batches.launch_due();
        assert!(!batches.idle());
        let landed = batches.wait().unwrap().expect("a batch was in flight");
        assert_eq!(landed.steps, 1);
        let world = batches.read_state().unwrap();
        assert_eq!(landed.mass, world.mass, "{what}: the batch's mass readback");
        assert_eq!(world.total_mass(), state.total_mass(), "{what}: mass conserved");
        // The changed blocks only are classified again: the surface is still the CPU's.
        view.update(queue, &state.mass, &landed.mass);
        assert_eq!(view.read_mass(device, queue).unwrap(), landed.mass, "{what}: the view's copy after a batch");
        let stepped = validated(device, || extract(&mut view, device, queue)).unwrap();
        same_triangles(&cpu::marching_cubes(&world.densities(), world.size(), ISO), &stepped, &format!("{what}, after a step"));

        // A dig and a pour on the GPU leave the world's mass where the host's copy goes.
        let mut host = world.mass.clone();
        let c = n as f32 / 2.0;
        for (pour, y) in [(false, 4.0), (true, 12.0)] {
            let stroke = loam_core::Stroke::sphere(world.size(), [c, y, c], 4.0, 0.8, pour).unwrap().unwrap();
            batches.brush(&stroke).unwrap();
            let moved = loam_core::cpu::brush::brush_fields(&stroke, world.size(), &mut host, None);
            assert!(moved.poured + moved.dug > 0, "{what}: the stroke moved mass");
        }
        assert_eq!(batches.read_state().unwrap().mass, host, "{what}: GPU strokes and the host's copy agree");
    }
}

#[test]
fn a_world_at_rest_falls_asleep_launches_no_steps_and_an_edit_wakes_it() {
    let Some((_turn, ctx)) = device_turn() else { return };
    let (device, queue) = (&ctx.device, &ctx.queue);
    let mut floor = loam_core::State::new([24, 16, 24]).unwrap();
    floor.add_box([0.0; 3], [23.0, 3.0, 23.0], 1.0).unwrap();
    let mut batches = Batches::new(device.clone(), queue.clone(), &floor, SimParams::default(), 2).unwrap();
    // Schedules steps and launches them once the pause after a slow batch is over (the first
    // batch compiles the pipelines); `None` when nothing was launched within 5 s.
    let run_batch = |batches: &mut Batches| {
        batches.schedule(1.0, false, 2);
        let start = std::time::Instant::now();
        while batches.idle() && start.elapsed().as_secs() < 5 {
            batches.launch_due();
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        batches.wait().unwrap()
    };
    // The first step wakes every brick; the next finds the floor at rest (a batch is one step
    // where steps are slow, two otherwise).
    let first = run_batch(&mut batches).expect("a batch ran");
    if first.steps == 1 {
        assert_eq!(first.active_bricks, batches.world().bricks().total, "the first step runs everywhere");
        assert!(!batches.asleep());
        let second = run_batch(&mut batches).expect("a second batch ran");
        assert_eq!(second.active_bricks, 0, "asleep after the second step");
    } else {
        assert_eq!((first.steps, first.active_bricks), (2, 0), "asleep after the second step");
    }
    assert!(batches.asleep());
    let steps = batches.world().steps();
    assert!(run_batch(&mut batches).is_none(), "no batch is launched while asleep");
    assert_eq!(batches.world().steps(), steps);
    assert!(!batches.busy());
    // A pour wakes it: the next batch runs on the bricks the stroke changed.
    let stroke = loam_core::Stroke::sphere([24, 16, 24], [12.0, 10.0, 12.0], 2.0, 1.0, true).unwrap().unwrap();
    batches.brush(&stroke).unwrap();
    assert!(!batches.asleep());
    let woken = run_batch(&mut batches).expect("the edit woke the world");
    assert!(woken.active_bricks > 0, "the poured sand falls");
    assert_eq!(batches.world().steps(), steps + woken.steps as u64);
}
