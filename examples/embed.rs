//! Embedding loam-core in a host that owns its device: the host creates the instance, adapter,
//! device and queue, records the simulation into its own command encoder next to its own work,
//! and decides when to submit.
//!
//! Run: `cargo run --example embed -p loam-core`

use std::sync::Arc;

use loam_core::wgpu;
use loam_core::{SimParams, SimPipelines, State, World};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The host's own device (any adapter; here the environment's choice, software is fine).
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("host.device"),
        required_limits: adapter.limits(),
        ..Default::default()
    }))?;
    println!("host adapter: {}", loam_core::adapter_line(&adapter.get_info()));

    // Pipelines once per device; any number of worlds share them.
    let pipelines = Arc::new(SimPipelines::new(&device));
    let mut sand = State::new([32, 32, 32])?;
    sand.add_box([0.0, 0.0, 0.0], [31.0, 2.0, 31.0], 1.0)?;
    sand.add_sphere([16.0, 20.0, 16.0], 6.0, 1.0)?;
    let mut world = World::new(&device, &queue, pipelines.clone(), &sand, SimParams::default())?;
    let mut windy = World::new(&device, &queue, pipelines, &sand, SimParams { wind: [20.0, 0.0, 0.0], ..Default::default() })?;

    // A frame of the host: its own work, then 4 fixed steps of each world, one submission.
    let mut step = loam_core::FixedStep::new(SimParams::default().dt as f64, 8);
    for _frame in 0..30 {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("host.frame") });
        // ... the host's own passes would be recorded here ...
        for _ in 0..step.advance(1.0 / 15.0) {
            world.encode_step(&mut encoder);
            windy.encode_step(&mut encoder);
        }
        queue.submit([encoder.finish()]);
    }

    let calm = world.read_state(&device, &queue)?;
    let blown = windy.read_state(&device, &queue)?;
    for (name, s, w) in [("calm", &calm, &world), ("windy", &blown, &windy)] {
        let st = s.stats();
        let com = s.centre_of_mass().expect("the grid holds soil");
        println!(
            "{name}: {} steps, mass {} units (start {}), centre of mass ({:.2}, {:.2}, {:.2}), max speed {:.2} voxels/s",
            w.steps(),
            st.mass_units,
            sand.total_mass(),
            com[0],
            com[1],
            com[2],
            st.max_speed
        );
        assert_eq!(st.mass_units, sand.total_mass(), "mass is exact");
    }
    Ok(())
}
