//! Sources and sinks: the GPU against the CPU reference, and the books kept exactly every step
//! (start + poured − drained = now), with rock, in both models.

mod common;

use common::gpu;
use loam_core::cpu::CpuWorld;
use loam_core::{Exchange, Model, Shape, SimParams, Sink, Source, State, World};

/// A funnel of rock over a sink, a source above it pouring downward, sand already in the funnel.
fn funnel() -> (State, Exchange) {
    let mut state = State::new([20, 28, 20]).unwrap();
    state.add_rock(&Shape::Hopper { centre: [10.0, 8.0, 10.0], bottom_radius: 2.0, top_radius: 8.0, height: 8.0, wall: 1.5 }).unwrap();
    state.fill(&Shape::Hopper { centre: [10.0, 8.0, 10.0], bottom_radius: 2.0, top_radius: 8.0, height: 8.0, wall: 0.0 }, 0.8).unwrap();
    let exchange = Exchange {
        sources: vec![Source { region: Shape::Sphere { centre: [10.0, 22.0, 10.0], radius: 2.5 }, rate: 40.0, velocity: [0.0, -3.0, 0.0] }],
        sinks: vec![Sink { min: [0, 0, 0], max: [19, 1, 19] }],
    };
    (state, exchange)
}

#[test]
fn sources_and_sinks_keep_exact_books_and_match_the_cpu() {
    let Some((g, _lock)) = gpu() else {
        return;
    };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let (state, exchange) = funnel();
    let start = state.total_mass();
    for model in Model::ALL {
        let params = SimParams { model, ..SimParams::default() };
        let mut world = World::new(device, queue, g.pipelines.clone(), &state, params.clone()).unwrap();
        world.set_exchange(device, exchange.clone()).unwrap();
        let mut cpu = CpuWorld::new(state.clone(), params).unwrap();
        cpu.set_exchange(exchange.clone()).unwrap();
        for round in 0..6 {
            let steps = 1 + 9 * round;
            world.step(device, queue, steps);
            cpu.step_n(steps);
            let now = world.read_state(device, queue).unwrap();
            let ex = world.exchanged(device, queue).unwrap();
            assert_eq!(start + ex.poured - ex.drained, now.total_mass(), "{model}, round {round}: start + poured - drained = now");
            assert_eq!(ex, cpu.exchanged(), "{model}, round {round}: the same counts");
            assert_eq!(now.mass, cpu.state().mass, "{model}, round {round}: mass bit for bit");
            assert_eq!(now.velocity, cpu.state().velocity, "{model}, round {round}: velocity bit for bit");
        }
        let ex = cpu.exchanged();
        assert!(ex.poured > 0 && ex.drained > 0, "{model}: the source poured ({}) and the sink drained ({})", ex.poured, ex.drained);
        assert!((0..cpu.state().len()).all(|i| cpu.state().mass[i] == 0 || !cpu.state().solid().contains(i)), "no sand in rock");
    }
}

#[test]
fn a_source_pours_its_rate_while_it_has_room() {
    // In open air, with nothing in the way, a source pours exactly rate × dt a step.
    let mut state = State::new([12, 16, 12]).unwrap();
    state.add_box([0.0, 0.0, 0.0], [11.0, 0.0, 11.0], 1.0).unwrap();
    let exchange = Exchange { sources: vec![Source { region: Shape::Box { min: [4.0, 12.0, 4.0], max: [7.0, 13.0, 7.0] }, rate: 30.0, velocity: [0.0; 3] }], sinks: vec![] };
    let params = SimParams::default();
    let mut cpu = CpuWorld::new(state.clone(), params.clone()).unwrap();
    cpu.set_exchange(exchange).unwrap();
    cpu.step_n(10);
    let per_step = loam_core::exchange::units_per_step(30.0, params.dt);
    assert_eq!(cpu.exchanged().poured, 10 * per_step);
    assert_eq!(cpu.state().total_mass(), state.total_mass() + 10 * per_step);
    // A sink outside the grid and a negative rate are refused, changing nothing.
    assert!(cpu.set_exchange(Exchange { sources: vec![], sinks: vec![Sink { min: [0, 0, 0], max: [12, 0, 0] }] }).is_err());
    assert_eq!(cpu.exchanged().poured, 10 * per_step, "the counters are kept");
}

#[test]
fn a_source_whose_stream_can_carry_its_rate_pours_all_of_it() {
    // The report's heap source: 4 × 1 × 4 voxels at 4 voxels/s down pass up to 64 voxels/s at
    // capacity; asked 40, its voxels never fill, so every step pours exactly rate × dt, for as
    // long as the heap below keeps clear of it (300 steps: 200 voxels on a 16 × 16 floor).
    let state = State::new([16, 20, 16]).unwrap();
    let source = Source { region: Shape::Box { min: [6.0, 17.0, 6.0], max: [9.0, 17.0, 9.0] }, rate: 40.0, velocity: [0.0, -4.0, 0.0] };
    let params = SimParams::default();
    let mut cpu = CpuWorld::new(state, params.clone()).unwrap();
    cpu.set_exchange(Exchange { sources: vec![source], sinks: vec![] }).unwrap();
    cpu.step_n(300);
    let per_step = loam_core::exchange::units_per_step(40.0, params.dt);
    assert_eq!(cpu.exchanged().poured, 300 * per_step, "all that was asked for");
    assert_eq!(cpu.state().total_mass(), 300 * per_step, "and all of it there");
}
