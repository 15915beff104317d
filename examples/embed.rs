//! Embedding loam-core in a host that owns its device: the host creates the instance, adapter,
//! device and queue, records the simulation into its own command encoder next to its own work,
//! and decides when to submit. A ball (a kinematic body) rolls through the first world's sand;
//! the host reads the force the sand exerts on it a frame or more late, without stalling.
//!
//! Run: `cargo run --example embed -p loam-core`

use std::sync::Arc;

use loam_core::wgpu;
use loam_core::{Body, BodyShape, SimParams, SimPipelines, State, World};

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

    // A ball of radius 3 rolling along x through the floor's sand at 6 voxels/s: a host (or its
    // rigid-body engine) would set its pose every frame; here it keeps the velocity it was given.
    let ball = Body { angular_velocity: [0.0, 0.0, -2.0], ..Body::new(BodyShape::Sphere { radius: 3.0 }, [6.0, 3.5, 16.0]).moving([6.0, 0.0, 0.0]) };
    world.set_bodies(&device, &queue, &[ball])?;

    // A frame of the host: its own work, then 4 fixed steps of each world, one submission.
    let mut step = loam_core::FixedStep::new(SimParams::default().dt as f64, 8);
    let mut latest = None;
    for frame in 0..30 {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("host.frame") });
        // ... the host's own passes would be recorded here ...
        for _ in 0..step.advance(1.0 / 15.0) {
            world.encode_step(&mut encoder);
            windy.encode_step(&mut encoder);
        }
        queue.submit([encoder.finish()]);
        // The newest forces that have arrived (a step or more late; None while none has).
        if let Some(f) = world.poll_body_forces(&device) {
            latest = Some(f);
        }
        if let Some(f) = latest.as_ref().filter(|_| frame % 10 == 9) {
            let (force, torque) = (f.bodies[0].force, f.bodies[0].torque);
            println!("frame {frame}: force on the ball in step {}: ({:.0}, {:.0}, {:.0}), torque ({:.0}, {:.0}, {:.0})", f.step, force[0], force[1], force[2], torque[0], torque[1], torque[2]);
        }
    }
    let last = world.read_body_forces(&device, &queue)?;
    println!("ball at x = {:.1} after {} steps: the sand pushes back along x with {:.0} voxel-mass·voxels/s²", world.bodies()[0].centre[0], last.step, last.bodies[0].force[0]);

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
