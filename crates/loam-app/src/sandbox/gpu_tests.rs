//! The sandbox's GPU side without a window: the simulation's batches on one device, the view
//! (mass copy and surface) on another, for the grid sizes whose layer counts wgpu-hal's GL
//! backend could mistake for a cube-map array (48³, 96³). Run with `WGPU_BACKEND=gl` and
//! `WGPU_BACKEND=vulkan`.

use loam_core::gpu::device::{request_device, validated};
use loam_core::TextureLayout;
use loam_core::surface::{cpu, Mesh};
use loam_core::{wgpu, SimParams};

use super::batches::{Batches, Landed, RockEdit};
use super::default_scene;
use super::stats::Stats;
use super::tools::Moved;
use super::view::{GridView, ISO};

/// What a skipped GPU test reports (`SKIPPED <test>: <why>`), shared with every test binary of
/// the workspace.
#[path = "../../../loam-core/tests/common/skip.rs"]
pub(super) mod skip;

/// Keeping worlds: snapshots, loads, and a page's deferred reads.
mod worlds;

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
            let stroke = loam_core::Stroke::sphere(world.size(), [c, y, c], 4.0, 0.8, pour).unwrap().unwrap().outside_rock(world.solid());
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

/// Schedules steps and launches them once the pause after a slow batch is over (the first
/// batch compiles the pipelines), then waits for the batch; `None` when nothing was launched
/// within 5 s.
fn run_batch(batches: &mut Batches) -> Option<Landed> {
    batches.schedule(1.0, false, 2);
    let start = std::time::Instant::now();
    while batches.idle() && start.elapsed().as_secs() < 5 {
        batches.launch_due();
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    batches.wait().unwrap()
}

/// Voxels of `state` that are rock and hold sand.
fn sand_in_rock(state: &loam_core::State) -> usize {
    (0..state.mass.len()).filter(|&i| state.solid().contains(i) && state.mass[i] != 0).count()
}

#[test]
fn painting_rock_over_sand_pushes_it_up_keeps_the_mass_exactly_and_the_host_copy_follows() {
    let Some((_turn, ctx)) = device_turn() else { return };
    let (device, queue) = (&ctx.device, &ctx.queue);
    let mut state = loam_core::State::new([32, 24, 32]).unwrap();
    state.add_box([0.0; 3], [31.0, 3.0, 31.0], 1.0).unwrap();
    state.add_sphere([15.5, 12.0, 15.5], 4.0, 0.7).unwrap();
    let mut batches = Batches::new(device.clone(), queue.clone(), &state, SimParams::default(), 2).unwrap();
    let start = state.total_mass();
    let mut stats = Stats::new("test".into(), false, start);
    let landed = run_batch(&mut batches).expect("a batch ran");
    stats.batch(&landed, 0.0);

    // A ball of rock half in the floor: its sand goes up the columns, none is lost.
    let ball = loam_core::Shape::Sphere { centre: [16.0, 3.0, 16.0], radius: 4.0 };
    let RockEdit::Done { state: edited, dropped_sources } = batches.edit_rock(&ball, true).unwrap() else { panic!("the rock was made") };
    assert_eq!(dropped_sources, 0);
    let world = batches.read_state().unwrap();
    assert!(world.solid().count() > 100, "{} rock voxels", world.solid().count());
    assert_eq!(world.solid(), edited.solid());
    assert_eq!(world.mass, edited.mass, "the host's copy is the world's");
    assert_eq!(world.total_mass(), start, "painting rock over sand keeps the mass exactly");
    assert_eq!(sand_in_rock(&world), 0, "no sand in the rock");
    assert!(world.mass[world.index([16, 8, 16])] > 0, "the floor's sand was pushed up above the rock");
    // The same ball again changes nothing, and nothing is rewritten.
    assert!(matches!(batches.edit_rock(&ball, true).unwrap(), RockEdit::Unchanged));

    // Strokes over the rock: the host's copy (outside the rock, as the sandbox makes it) stays
    // the world's, and the books stay exact.
    let mut host = world.mass.clone();
    for (pour, y) in [(true, 6.0), (false, 4.0)] {
        let stroke = loam_core::Stroke::sphere(world.size(), [16.0, y, 16.0], 5.0, 0.8, pour).unwrap().unwrap().outside_rock(batches.world().solid());
        batches.brush(&stroke).unwrap();
        let m = loam_core::cpu::brush::brush_fields(&stroke, world.size(), &mut host, None);
        assert!(m.poured + m.dug > 0);
        stats.edit(Moved { poured: m.poured, dug: m.dug });
    }
    let world = batches.read_state().unwrap();
    assert!(world.mass == host, "GPU strokes over rock and the host's copy agree");
    assert_eq!(sand_in_rock(&world), 0);
    stats.refresh(&host, 0, 0, std::time::Instant::now());
    assert_eq!(stats.overlay.drift_units(), 0, "the drift line with rock");

    // Steps on the rock: mass conserved, none enters it; then clearing part of it.
    for _ in 0..3 {
        let landed = run_batch(&mut batches).expect("a batch ran");
        stats.batch(&landed, 0.0);
        stats.refresh(&landed.mass, 0, 0, std::time::Instant::now());
        assert_eq!(stats.overlay.drift_units(), 0, "the drift line after steps on rock");
    }
    let rock_before = batches.world().solid().count();
    let mass_before = batches.read_state().unwrap().total_mass();
    let RockEdit::Done { state: cleared, .. } = batches.edit_rock(&loam_core::Shape::Sphere { centre: [16.0, 3.0, 16.0], radius: 2.0 }, false).unwrap() else { panic!("rock was cleared") };
    assert!(cleared.solid().count() < rock_before && cleared.solid().count() > 0);
    assert_eq!(batches.read_state().unwrap().total_mass(), mass_before, "clearing rock moves no sand");
    assert_eq!(batches.world().solid(), cleared.solid());
}

#[test]
fn the_books_stay_exact_with_sources_and_sinks_across_new_sources_and_rock() {
    use loam_core::{Exchange, Shape, Sink, Source};
    let Some((_turn, ctx)) = device_turn() else { return };
    let (device, queue) = (&ctx.device, &ctx.queue);
    let mut state = loam_core::State::new([24, 24, 24]).unwrap();
    state.add_box([0.0; 3], [23.0, 2.0, 23.0], 1.0).unwrap();
    let source = |c: [f32; 3]| Source { region: Shape::Sphere { centre: c, radius: super::SOURCE_RADIUS }, rate: super::SOURCE_RATE, velocity: [0.0; 3] };
    // A sink under a corner of the floor drains sand at once; the source pours above the middle.
    let exchange = Exchange { sources: vec![source([12.0, 16.0, 12.0])], sinks: vec![Sink { min: [0, 0, 0], max: [5, 1, 5] }] };
    let mut batches = Batches::new(device.clone(), queue.clone(), &state, SimParams::default(), 2).unwrap();
    batches.set_exchange(exchange).unwrap();
    let mut stats = Stats::new("test".into(), false, state.total_mass());
    let mut last = loam_core::Exchanged::default();
    // A batch, counted as the sandbox counts it: the drift line must read 0.
    fn check(batches: &mut Batches, stats: &mut Stats, last: &mut loam_core::Exchanged, what: &str) -> Landed {
        let landed = run_batch(batches).expect("a batch ran");
        assert!(landed.exchanged.poured >= last.poured && landed.exchanged.drained >= last.drained, "{what}: the counts only grow");
        *last = landed.exchanged;
        stats.batch(&landed, 0.0);
        stats.refresh(&landed.mass, 0, 0, std::time::Instant::now());
        assert_eq!(stats.overlay.drift_units(), 0, "{what}: start + poured - drained = now, exactly ({:?})", landed.exchanged);
        landed
    }
    for _ in 0..3 {
        check(&mut batches, &mut stats, &mut last, "one source, one sink");
    }
    let first = last;
    assert!(first.poured > 0 && first.drained > 0, "{first:?}");
    // A second source, as the Source tool adds it: the world's counters start again, the books
    // keep what the first poured.
    let mut ex = batches.exchange();
    ex.sources.push(source([6.0, 16.0, 18.0]));
    batches.set_exchange(ex).unwrap();
    for _ in 0..3 {
        check(&mut batches, &mut stats, &mut last, "two sources");
    }
    assert!(last.poured > first.poured);
    // Rock over the second source: it is dropped, the first pours on, the books stay exact.
    let RockEdit::Done { dropped_sources, .. } = batches.edit_rock(&Shape::Sphere { centre: [6.0, 16.0, 18.0], radius: 3.5 }, true).unwrap() else { panic!("rock made") };
    assert_eq!((dropped_sources, batches.exchange().sources.len()), (1, 1));
    let before_rock = last;
    let landed = check(&mut batches, &mut stats, &mut last, "after rock over a source");
    assert!(landed.exchanged.poured > before_rock.poured, "the first source pours on");
    // No sources: the sink alone.
    let mut ex = batches.exchange();
    ex.sources.clear();
    batches.set_exchange(ex).unwrap();
    let poured = last.poured;
    check(&mut batches, &mut stats, &mut last, "the sink alone");
    assert_eq!(last.poured, poured, "nothing pours without sources");
}

#[test]
fn a_frame_of_the_terrain_scene_shows_its_rock_in_the_rock_colour() {
    let Some((_turn, ctx)) = device_turn() else { return };
    let (device, queue) = (&ctx.device, &ctx.queue);
    let scene = crate::scene::load("terrain").unwrap();
    let pipelines = std::sync::Arc::new(loam_core::SimPipelines::new(device));
    let world = loam_core::World::new(device, queue, pipelines.clone(), &scene.state, scene.params.clone()).unwrap();
    let size = [320, 200];
    let mut frame = loam_render::Frame::new(scene.state.size(), loam_render::OrbitCamera::framing(scene.state.size()));
    let draw = |world: &loam_core::World, frame: &loam_render::Frame| crate::render::draw_frame(device, queue, world, ISO, frame, size).unwrap().0;
    let pixels = |rgba: &[u8]| rgba.chunks_exact(4).map(|p| [p[0], p[1], p[2]]).collect::<Vec<_>>();
    let plain = pixels(&draw(&world, &frame));
    // Magenta rock: no other thing drawn has no green at all (sand, sky, ground and box do).
    frame.rock = glam::Vec3::new(1.0, 0.0, 1.0);
    let magenta = pixels(&draw(&world, &frame));
    let is_magenta = |p: &[u8; 3]| p[1] == 0 && p[0] > 30 && p[2] > 30;
    let rock: Vec<usize> = (0..magenta.len()).filter(|&i| is_magenta(&magenta[i])).collect();
    assert!(rock.len() > magenta.len() / 20, "{} rock pixels of {}", rock.len(), magenta.len());
    // The rock colour changes the rock's pixels only, and in the default colour they are the
    // grey-brown (red >= green >= blue, little apart), not the sand's ramp.
    let changed: Vec<usize> = (0..plain.len()).filter(|&i| plain[i] != magenta[i]).collect();
    assert_eq!(changed, rock, "only the rock's pixels follow the rock colour");
    for &i in &rock {
        let [r, g, b] = plain[i];
        assert!(r >= g && g >= b && r - b <= 40, "pixel {i}: {:?} is not the rock's grey-brown", plain[i]);
    }
    // The sand is there too, in its own colours.
    let sand = (0..plain.len()).filter(|&i| !rock.contains(&i) && plain[i][0] as i32 - plain[i][2] as i32 > 40).count();
    assert!(sand > plain.len() / 50, "{sand} sand pixels");
    // Without rock, no rock is drawn.
    let mut bare = scene.state.clone();
    bare.set_solid(loam_core::Solid::empty(bare.size())).unwrap();
    let bare_world = loam_core::World::new(device, queue, pipelines, &bare, scene.params.clone()).unwrap();
    assert_eq!(pixels(&draw(&bare_world, &frame)).iter().filter(|p| is_magenta(p)).count(), 0, "no rock, no rock pixels");
}

#[test]
fn a_cross_section_draws_its_image_on_its_plane_and_a_speed_volume_colours_the_surface() {
    let Some((_turn, ctx)) = device_turn() else { return };
    let (device, queue) = (&ctx.device, &ctx.queue);
    let mut state = loam_core::State::new([24, 16, 24]).unwrap();
    state.add_box([0.0; 3], [23.0, 3.0, 23.0], 1.0).unwrap();
    state.add_box([6.0, 4.0, 6.0], [17.0, 11.0, 17.0], 1.0).unwrap();
    let pipelines = std::sync::Arc::new(loam_core::SimPipelines::new(device));
    let world = loam_core::World::new(device, queue, pipelines, &state, SimParams::default()).unwrap();
    let size = [320, 200];
    let grid = state.size();
    let frame = loam_render::Frame::new(grid, loam_render::OrbitCamera::framing(grid));
    let pixels = |rgba: Vec<u8>| rgba.chunks_exact(4).map(|p| [p[0], p[1], p[2]]).collect::<Vec<_>>();
    let plain = pixels(crate::render::draw_frame(device, queue, &world, ISO, &frame, size).unwrap().0);
    // A magenta image on a plane across x through the block: magenta where the plane shows.
    let cut = loam_render::Frame { section: Some(super::section::plane(grid, 0, 0.5)), ..frame.clone() };
    let [u, v] = loam_render::Section::image_axes(0);
    let (w, h) = (grid[u], grid[v]);
    let magenta: Vec<u8> = (0..w * h).flat_map(|_| [255, 0, 255, 255]).collect();
    let drawn = pixels(crate::render::draw_frame_with(device, queue, &world, ISO, &cut, size, |r| r.set_section_image(device, queue, [w, h], &magenta)).unwrap().0);
    let is_magenta = |p: &[u8; 3]| p[0] > 200 && p[1] < 30 && p[2] > 200;
    let shown = drawn.iter().filter(|p| is_magenta(p)).count();
    assert!(shown > drawn.len() / 50, "{shown} pixels of the plane's image");
    assert_eq!(plain.iter().filter(|p| is_magenta(p)).count(), 0);
    // A see-through image: the plane shows nothing, and the surfaces beyond it are cut away.
    let clear: Vec<u8> = vec![0; (4 * w * h) as usize];
    let cut_only = pixels(crate::render::draw_frame_with(device, queue, &world, ISO, &cut, size, |r| r.set_section_image(device, queue, [w, h], &clear)).unwrap().0);
    assert_eq!(cut_only.iter().filter(|p| is_magenta(p)).count(), 0);
    assert_ne!(cut_only, plain, "the half beyond the plane is cut away");
    // The surface by speed: at rest it is the ramp's dark blue, not the sand's ochre.
    let rest = vec![0u8; state.len()];
    let by_speed = loam_render::Frame { colour_by_speed: true, ..frame.clone() };
    let blue = pixels(crate::render::draw_frame_with(device, queue, &world, ISO, &by_speed, size, |r| r.set_speed_volume(device, queue, grid, &rest)).unwrap().0);
    let changed: Vec<usize> = (0..plain.len()).filter(|&i| plain[i] != blue[i]).collect();
    assert!(changed.len() > plain.len() / 20, "{} pixels of the surface", changed.len());
    assert!(changed.iter().all(|&i| blue[i][2] >= blue[i][0]), "dark blue at rest");
    assert!(changed.iter().all(|&i| plain[i][0] >= plain[i][2]), "ochre by altitude");
}
