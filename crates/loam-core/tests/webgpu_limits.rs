//! Loam on a device held to WebGPU's default limits (what a browser grants a page that asks for
//! nothing more): every kernel's pipeline builds, scattering advection is left out (it binds 10
//! storage buffers, the default is 8) and its worlds gather, with the same bits as the CPU
//! reference in both models, with rock, a moving body, a source and a sink, and the surface.
//! Its own test binary: one device per binary.

mod common;

use common::{random_state, rock_blade_source_sink, skip};
use loam_core::cpu::CpuWorld;
use loam_core::surface::{cpu as surface_cpu, Surface, SurfacePipelines};
use loam_core::{Advection, Body, Exchange, Heuristic, Model, Reach, SimParams, SimPipelines, State, TextureLayout, World};
use std::sync::Arc;

/// A device on the environment's adapter with WebGPU's default limits, or `None` (reported
/// skipped) without an adapter.
fn webgpu_device() -> Option<(wgpu::Device, wgpu::Queue)> {
    if let Some(why) = skip::skip_requested() {
        skip::skipped(&why);
        return None;
    }
    std::env::set_var("XDG_RUNTIME_DIR", std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()));
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = match pollster::block_on(loam_core::gpu::device::select_adapter(&instance, None)) {
        Ok(a) => a,
        Err(e) => {
            skip::skipped(&e.to_string());
            return None;
        }
    };
    eprintln!("loam tests: adapter {}", loam_core::adapter_line(&adapter.get_info()));
    Some(pollster::block_on(loam_core::gpu::device::request_device_with_limits(&adapter, wgpu::Limits::defaults())).expect("a device with WebGPU's default limits"))
}

fn assert_same(cpu: &State, gpu: &State, what: &str) {
    assert_eq!(cpu.total_mass(), gpu.total_mass(), "{what}: mass");
    assert!(cpu.densities() == gpu.densities() && cpu.velocities() == gpu.velocities(), "{what}: the GPU's bits differ from the CPU reference's");
}

#[test]
fn every_kernel_runs_within_webgpus_default_limits_with_the_cpu_references_bits() {
    let Some((device, queue)) = webgpu_device() else { return };
    assert_eq!(device.limits().max_storage_buffers_per_shader_stage, 8);
    let pipelines = Arc::new(loam_core::gpu::device::validated(&device, || SimPipelines::new(&device)).expect("every pipeline within the limits"));
    let run = |state: &State, params: &SimParams, steps: u32, bodies: &[Body], exchange: Option<Exchange>, what: &str| {
        let mut world = World::new(&device, &queue, pipelines.clone(), state, params.clone()).unwrap();
        world.set_advection(Advection::Scatter);
        assert_eq!(world.advection(), Advection::Gather, "{what}: no scattering on this device");
        let mut cpu = CpuWorld::new(state.clone(), params.clone()).unwrap();
        if !bodies.is_empty() {
            world.set_bodies(&device, &queue, bodies).unwrap();
            cpu.set_bodies(bodies).unwrap();
        }
        if let Some(exchange) = exchange {
            world.set_exchange(&device, exchange.clone()).unwrap();
            cpu.set_exchange(exchange).unwrap();
        }
        loam_core::gpu::device::validated(&device, || world.step(&device, &queue, steps)).unwrap();
        cpu.step_n(steps);
        assert_same(cpu.state(), &world.read_state(&device, &queue).unwrap(), what);
        world
    };
    let state = random_state([12, 10, 9], 5, 0.6, 60.0);
    for k in Reach::seed() {
        for h in Heuristic::ALL {
            let params = SimParams { k, heuristics: vec![h], wind: [20.0, 0.0, -8.0], ..SimParams::seed() };
            run(&state, &params, 3, &[], None, &format!("seed K={k} {h:?}"));
        }
    }
    for flow in [false, true] {
        let params = SimParams { flow, ..SimParams::default() };
        assert_eq!(params.model, Model::Sand);
        run(&state, &params, 6, &[], None, &format!("sand, flow {flow}"));
    }
    // Rock, a body pushed through sand, a source and a sink.
    let (rocky, blade, exchange) = rock_blade_source_sink();
    let world = run(&rocky, &SimParams::default(), 12, &[blade], Some(exchange), "sand with rock, a body, a source and a sink");
    // The surface: marching cubes within the same limits, the CPU reference's triangles.
    let layout = TextureLayout::for_backend(device.adapter_info().backend);
    let mc = loam_core::gpu::device::validated(&device, || SurfacePipelines::new(&device, layout)).expect("the surface's pipelines within the limits");
    let state = world.read_state(&device, &queue).unwrap();
    let mut surface = Surface::new(&device, state.size(), 1 << 14).unwrap();
    let counts = loam_core::gpu::device::validated(&device, || surface.extract_checked(&mc, &device, &queue, world.mass_view(), 0.5)).unwrap().unwrap();
    let mesh = surface.read_mesh(&device, &queue).unwrap();
    let reference = surface_cpu::marching_cubes(&state.densities(), state.size(), 0.5);
    assert!(counts.triangles > 0 && mesh.triangle_count() == reference.triangle_count(), "the surface: {} triangles, the CPU's {}", mesh.triangle_count(), reference.triangle_count());
    let (a, b) = (mesh.canonical(), reference.canonical());
    let apart = a.vertices.iter().zip(&b.vertices).flat_map(|(u, v)| (0..4).map(move |k| (u.position[k] - v.position[k]).abs())).fold(0f32, f32::max);
    assert!(apart <= 1e-5, "the surface's vertices lie {apart} from the CPU's");
    // K above 3 needs scattering: refused in one line, the world unchanged.
    let big_k = SimParams { k: Reach::new(5).unwrap(), ..SimParams::seed() };
    let state = random_state([12, 10, 9], 5, 0.6, 60.0);
    let err = World::new(&device, &queue, pipelines.clone(), &state, big_k).unwrap_err().to_string();
    assert!(err.contains("storage buffers") && err.contains("8") && !err.contains('\n'), "{err}");
}
