//! Loam's kernels in a real browser: WebGPU in headless Chromium (SwiftShader), through
//! `wasm-bindgen-test` (`web/test.sh`, which `.ci/run` runs). A step of every kernel in both
//! models, with rock, a moving body, a brush stroke, a source and a sink, gives the CPU
//! reference's bits, read back asynchronously as a page must; the surface the CPU's triangles.
//! The device asks for WebGPU's default limits only, so scattering advection is left out and
//! the worlds gather (`tests/webgpu_limits.rs` is the same check natively). Empty natively.
#![cfg(target_arch = "wasm32")]

#[path = "common/states.rs"]
mod states;

use std::sync::Arc;

use states::{random_state, rock_blade_source_sink};

use loam_core::cpu::CpuWorld;
use loam_core::surface::{cpu as surface_cpu, Surface, SurfacePipelines};
use loam_core::{Advection, Body, Exchange, Heuristic, Reach, SimParams, SimPipelines, State, Stroke, TextureLayout, World};
use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

async fn webgpu() -> (wgpu::Adapter, wgpu::Device, wgpu::Queue) {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor { backends: wgpu::Backends::BROWSER_WEBGPU, ..wgpu::InstanceDescriptor::new_without_display_handle() });
    let adapter = instance.request_adapter(&wgpu::RequestAdapterOptions::default()).await.expect("a WebGPU adapter (Chromium needs --enable-unsafe-webgpu)");
    let (device, queue) = loam_core::gpu::device::request_device_with_limits(&adapter, wgpu::Limits::defaults()).await.expect("a device with WebGPU's default limits");
    (adapter, device, queue)
}

struct Case<'a> {
    what: String,
    state: &'a State,
    params: SimParams,
    steps: u32,
    bodies: Vec<Body>,
    exchange: Option<Exchange>,
    stroke: Option<Stroke>,
}

/// Runs a case on the GPU and on the CPU and checks the bits; returns the GPU world.
async fn check(device: &wgpu::Device, queue: &wgpu::Queue, pipelines: &Arc<SimPipelines>, case: Case<'_>) -> World {
    let mut world = World::new(device, queue, pipelines.clone(), case.state, case.params.clone()).unwrap();
    world.set_advection(Advection::Scatter);
    assert_eq!(world.advection(), Advection::Gather, "{}: no scattering within the default limits", case.what);
    // A brush stroke first, on both (the GPU's through `loam.brush`).
    let mut start = case.state.clone();
    if let Some(stroke) = &case.stroke {
        let mut encoder = device.create_command_encoder(&Default::default());
        world.encode_brush(device, &mut encoder, stroke).unwrap();
        queue.submit([encoder.finish()]);
        let moved = loam_core::cpu::brush::brush(stroke, &mut start);
        assert_eq!(world.brush_moved_async(device, queue).await.unwrap(), moved, "{}: what the stroke moved", case.what);
    }
    let mut cpu = CpuWorld::new(start, case.params.clone()).unwrap();
    if !case.bodies.is_empty() {
        world.set_bodies(device, queue, &case.bodies).unwrap();
        cpu.set_bodies(&case.bodies).unwrap();
    }
    let has_exchange = case.exchange.is_some();
    if let Some(exchange) = case.exchange {
        world.set_exchange(device, exchange.clone()).unwrap();
        cpu.set_exchange(exchange).unwrap();
    }
    loam_core::gpu::device::validated_async(device, || world.step(device, queue, case.steps)).await.unwrap();
    cpu.step_n(case.steps);
    let gpu = world.read_state_async(device, queue).await.unwrap();
    let exchanged = world.exchanged_async(device, queue).await.unwrap();
    assert_eq!(exchanged, cpu.exchanged(), "{}: what the sources poured and the sinks drained", case.what);
    assert!(!has_exchange || exchanged.poured > 0, "{}: the source poured", case.what);
    let cpu = cpu.state();
    assert_eq!(gpu.total_mass(), cpu.total_mass(), "{}: mass", case.what);
    assert!(gpu.densities() == cpu.densities() && gpu.velocities() == cpu.velocities(), "{}: the GPU's bits differ from the CPU reference's", case.what);
    web_sys_log(&format!("{}: {} steps, the CPU's bits", case.what, case.steps));
    world
}

fn web_sys_log(line: &str) {
    wasm_bindgen_test::console_log!("{line}");
}

#[wasm_bindgen_test]
async fn every_kernel_in_the_browser_gives_the_cpu_references_bits() {
    let (adapter, device, queue) = webgpu().await;
    web_sys_log(&format!("adapter {}", loam_core::adapter_line(&adapter.get_info())));
    let pipelines = Arc::new(loam_core::gpu::device::validated_async(&device, || SimPipelines::new(&device)).await.expect("every pipeline within the limits"));
    let state = random_state([12, 10, 9], 5, 0.6, 60.0);
    let case = |what: String, params, steps| Case { what, state: &state, params, steps, bodies: vec![], exchange: None, stroke: None };
    for k in Reach::seed() {
        let params = SimParams { k, passes: 1, heuristics: vec![Heuristic::Spread], wind: [20.0, 0.0, -8.0], ..SimParams::seed() };
        check(&device, &queue, &pipelines, case(format!("seed, K={k}, wind, heuristic 1"), params, 1)).await;
    }
    for h in Heuristic::ALL {
        let params = SimParams { passes: 2, heuristics: vec![h], ..SimParams::seed() };
        check(&device, &queue, &pipelines, case(format!("seed, heuristic {}", h.number()), params, 1)).await;
    }
    check(&device, &queue, &pipelines, case("sand".into(), SimParams::default(), 3)).await;
    check(&device, &queue, &pipelines, case("sand with flow".into(), SimParams { flow: true, ..SimParams::default() }, 3)).await;
    // Rock, a body pushed through the sand, a brush stroke, a source and a sink.
    let (rocky, blade, exchange) = rock_blade_source_sink();
    let stroke = Stroke::sphere(rocky.size(), [11.0, 7.0, 6.0], 2.5, 0.7, true).unwrap();
    let world = check(
        &device,
        &queue,
        &pipelines,
        Case { what: "sand with rock, a body, a stroke, a source and a sink".into(), state: &rocky, params: SimParams::default(), steps: 4, bodies: vec![blade], exchange: Some(exchange), stroke },
    )
    .await;
    // The surface: marching cubes, the CPU reference's triangles.
    let layout = TextureLayout::for_backend(adapter.get_info().backend);
    let mc = SurfacePipelines::new(&device, layout);
    let state = world.read_state_async(&device, &queue).await.unwrap();
    let surface = Surface::new(&device, state.size(), 1 << 14).unwrap();
    let mut encoder = device.create_command_encoder(&Default::default());
    surface.encode_extract(&mc, &device, &mut encoder, world.mass_view(), 0.5);
    queue.submit([encoder.finish()]);
    let mesh = surface.read_mesh_async(&device, &queue).await.unwrap();
    let reference = surface_cpu::marching_cubes(&state.densities(), state.size(), 0.5);
    assert!(mesh.triangle_count() > 0 && mesh.triangle_count() == reference.triangle_count(), "the surface: {} triangles, the CPU's {}", mesh.triangle_count(), reference.triangle_count());
    let (a, b) = (mesh.canonical(), reference.canonical());
    let apart = a.vertices.iter().zip(&b.vertices).flat_map(|(u, v)| (0..4).map(move |k| (u.position[k] - v.position[k]).abs())).fold(0f32, f32::max);
    assert!(apart <= 1e-5, "the surface's vertices lie {apart} from the CPU's");
    web_sys_log(&format!("surface: {} triangles, the CPU's within {apart:.1e}", mesh.triangle_count()));
}
