//! A step records the plan's stages and nothing else, pass by pass, as docs/ARCHITECTURE.md
//! draws it: the labels the timer sees, in order, for the default sand step and for the seed's
//! gathering step with wind, and for a step with a moving body; and `World::passes_per_step`
//! (with `World::BODY_PASSES` for bodies) holds every pass of a step.

mod common;

use loam_core::{Advection, GpuTimer, Heuristic, Reach, SimParams, World};

/// The labels of the passes one step of `world` records (a step on a fresh world, so every
/// brick is active).
fn pass_labels(world: &mut World, device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Vec<&'static str>> {
    let bodies = if world.bodies().is_empty() { 0 } else { World::BODY_PASSES };
    let mut timer = GpuTimer::new(device, queue, World::passes_per_step(world.params()) + bodies)?;
    let mut encoder = device.create_command_encoder(&Default::default());
    world.encode_step_timed(&mut encoder, Some(&mut timer));
    timer.resolve(&mut encoder);
    queue.submit([encoder.finish()]);
    Some(timer.read(device).unwrap().into_iter().map(|(label, _)| label).collect())
}

#[test]
fn a_default_sand_step_records_its_stages_in_order() {
    let Some((g, _guard)) = common::gpu() else { return };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let state = common::random_state([16, 16, 16], 7, 0.4, 4.0);
    let params = SimParams::default();
    let mut world = World::new(device, queue, g.pipelines.clone(), &state, params.clone()).unwrap();
    let Some(labels) = pass_labels(&mut world, device, queue) else {
        return common::skip::skipped("no TIMESTAMP_QUERY on this adapter: the pass list is not checked");
    };
    let mut expected = vec![
        "loam.bricks",
        "loam.advect.scatter",
        "loam.resolve_bricks",
        "loam.advect.resolve",
        "loam.slope_bricks.heights",
        "loam.slope_heights",
        "loam.slope_bricks.flux",
        "loam.slope_flux",
        "loam.slope_bricks.apply",
        "loam.slope_apply",
        "loam.slope_apply.copy_back",
    ];
    for _ in 0..params.passes {
        expected.extend(["loam.overflow_bricks", "loam.overflow.h1", "loam.overflow.copy_back"]);
    }
    assert_eq!(labels, expected);
    assert_eq!(labels.len(), 23, "docs/ARCHITECTURE.md's count");
    assert_eq!(World::passes_per_step(&params), labels.len() as u32);
}

#[test]
fn a_seed_step_that_gathers_with_wind_records_the_gather_and_wind() {
    let Some((g, _guard)) = common::gpu() else { return };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let state = common::random_state([16, 16, 16], 9, 0.4, 4.0);
    let heuristics = Heuristic::parse_sequence("2,4").unwrap();
    let params = SimParams { k: Reach::new(2).unwrap(), wind: [30.0, 0.0, 0.0], passes: 2, heuristics, ..SimParams::seed() };
    let mut world = World::new(device, queue, g.pipelines.clone(), &state, params.clone()).unwrap();
    world.set_advection(Advection::Gather);
    let Some(labels) = pass_labels(&mut world, device, queue) else {
        return common::skip::skipped("no TIMESTAMP_QUERY on this adapter: the pass list is not checked");
    };
    let expected = [
        "loam.bricks",
        "loam.advect.k2",
        "loam.wind",
        "loam.overflow_bricks",
        "loam.overflow.h2",
        "loam.overflow.copy_back",
        "loam.overflow_bricks",
        "loam.overflow.h4",
        "loam.overflow.copy_back",
    ];
    assert_eq!(labels, expected);
    // The bound counts scattering advection's three passes; the gather records one.
    assert_eq!(World::passes_per_step(&params), labels.len() as u32 + 2);
}

#[test]
fn a_step_with_a_moving_body_pushes_before_the_plan_and_touches_after_the_stages() {
    let Some((g, _guard)) = common::gpu() else { return };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let state = common::random_state([16, 16, 16], 11, 0.4, 4.0);
    let params = SimParams::default();
    let mut world = World::new(device, queue, g.pipelines.clone(), &state, params.clone()).unwrap();
    let ball = loam_core::Body::new(loam_core::BodyShape::Sphere { radius: 3.0 }, [8.0, 6.0, 8.0]).moving([20.0, 0.0, 0.0]);
    world.set_bodies(device, queue, &[ball]).unwrap();
    let Some(labels) = pass_labels(&mut world, device, queue) else {
        return common::skip::skipped("no TIMESTAMP_QUERY on this adapter: the pass list is not checked");
    };
    let n = labels.len();
    assert_eq!(labels[..3], ["loam.body.push", "loam.body.settle", "loam.bricks"]);
    assert_eq!(labels[n - 1], "loam.body.contact");
    assert_eq!(World::passes_per_step(&params) + World::BODY_PASSES, n as u32);
}
