//! The world file: a world saved after 50 steps and loaded again runs the same bits as one that
//! ran 100 steps without stopping, on the CPU reference and on the GPU (whose file equals the
//! CPU's), with rock, moving and resting bodies, a source, a sink and flow.

mod common;

use common::gpu;
use loam_core::{Body, BodyShape, CpuWorld, Exchange, Shape, SimParams, Sink, Source, State, WorldFile};

/// A world with everything a file holds: sand, rock, a body moving through the sand and one at
/// rest on it, a source and a sink.
fn busy_world(params: SimParams) -> WorldFile {
    let mut state = State::new([24, 20, 22]).unwrap();
    state.add_box([0.0, 0.0, 0.0], [23.0, 4.0, 21.0], 1.0).unwrap();
    state.add_sphere([12.0, 10.0, 11.0], 3.5, 0.8).unwrap();
    state.add_rock(&Shape::Box { min: [17.0, 0.0, 3.0], max: [19.0, 9.0, 6.0] }).unwrap();
    let bodies = vec![
        Body::new(BodyShape::Sphere { radius: 2.0 }, [6.0, 6.5, 6.0]).moving([3.0, -1.0, 2.0]),
        Body::new(BodyShape::Box { half_extents: [1.5, 1.0, 2.0] }, [16.0, 6.2, 15.0]),
    ];
    let exchange = Exchange {
        sources: vec![Source { region: Shape::Sphere { centre: [5.0, 16.0, 16.0], radius: 1.5 }, rate: 25.0, velocity: [0.0, -2.0, 0.0] }],
        sinks: vec![Sink { min: [21, 0, 18], max: [23, 2, 21] }],
    };
    let file = WorldFile { state, params, steps: 0, bodies, exchange, exchanged: Default::default() };
    file.check().unwrap();
    file
}

fn cases() -> Vec<(&'static str, SimParams)> {
    vec![("sand", SimParams::default()), ("flow", SimParams { flow: true, ..SimParams::default() }), ("seed", SimParams::seed())]
}

fn assert_same(a: &WorldFile, b: &WorldFile, what: &str) {
    assert_eq!(a.steps, b.steps, "{what}: steps");
    assert_eq!(a.exchanged, b.exchanged, "{what}: poured and drained");
    assert_eq!(a.bodies, b.bodies, "{what}: bodies");
    if let Some(i) = (0..a.state.len()).find(|&i| a.state.mass[i] != b.state.mass[i] || a.state.velocity[i] != b.state.velocity[i]) {
        panic!("{what}: first difference at {:?}: {} {:?} against {} {:?}", a.state.position(i), a.state.mass[i], a.state.velocity[i], b.state.mass[i], b.state.velocity[i]);
    }
    assert_eq!(a, b, "{what}");
}

#[test]
fn saving_and_loading_halfway_changes_no_bit_on_the_cpu() {
    for (name, params) in cases() {
        let start = busy_world(params);
        let mut straight = start.cpu_world().unwrap();
        straight.step_n(100);
        let mut first = start.cpu_world().unwrap();
        first.step_n(50);
        let bytes = WorldFile::of_cpu_world(&first).to_bytes();
        let mut second = WorldFile::from_bytes(&bytes).unwrap().cpu_world().unwrap();
        second.step_n(50);
        let (a, b) = (WorldFile::of_cpu_world(&straight), WorldFile::of_cpu_world(&second));
        assert_same(&a, &b, name);
        assert!(a.exchanged.poured > 0 && a.exchanged.drained > 0, "{name}: the source pours and the sink drains ({:?})", a.exchanged);
        assert_eq!(start.state.total_mass() + a.exchanged.poured - a.exchanged.drained, a.state.total_mass(), "{name}: the books balance");
        assert_eq!(a.steps, 100);
    }
}

#[test]
fn saving_and_loading_halfway_on_the_gpu_gives_the_cpus_bits() {
    let Some((g, _lock)) = gpu() else { return };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    for (name, params) in cases() {
        let start = busy_world(params);
        let mut cpu: CpuWorld = start.cpu_world().unwrap();
        cpu.step_n(100);
        let mut first = start.gpu_world(device, queue, g.pipelines.clone()).unwrap();
        first.step(device, queue, 50);
        let bytes = WorldFile::of_gpu_world(&first, device, queue).unwrap().to_bytes();
        drop(first);
        let mut second = WorldFile::from_bytes(&bytes).unwrap().gpu_world(device, queue, g.pipelines.clone()).unwrap();
        second.step(device, queue, 50);
        let gpu_file = WorldFile::of_gpu_world(&second, device, queue).unwrap();
        assert_same(&WorldFile::of_cpu_world(&cpu), &gpu_file, name);
    }
}

#[test]
fn what_sources_moved_stays_counted_in_a_world_that_has_none_left() {
    let mut file = busy_world(SimParams::default());
    file.exchange = Exchange::default();
    file.exchanged = loam_core::Exchanged { poured: 123_456, drained: 789 };
    let mut cpu = file.cpu_world().unwrap();
    cpu.step_n(3);
    assert_eq!(WorldFile::of_cpu_world(&cpu).exchanged, file.exchanged);
    let Some((g, _lock)) = gpu() else { return };
    let (device, queue) = (&g.ctx.device, &g.ctx.queue);
    let mut world = file.gpu_world(device, queue, g.pipelines.clone()).unwrap();
    world.step(device, queue, 3);
    assert_same(&WorldFile::of_cpu_world(&cpu), &WorldFile::of_gpu_world(&world, device, queue).unwrap(), "no sources left");
}

#[test]
fn a_world_file_on_disk_is_refused_in_one_line_when_it_is_not_whole() {
    let dir = std::env::temp_dir().join(format!("loam-world-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("w.loam");
    let bytes = busy_world(SimParams::default()).to_bytes();
    std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
    let e = WorldFile::read(&path).unwrap_err().to_string();
    assert!(e.starts_with(&path.display().to_string()) && e.contains("truncated") && !e.contains('\n'), "{e}");
    let e = WorldFile::read(&dir.join("missing.loam")).unwrap_err().to_string();
    assert!(e.contains("cannot read"), "{e}");
    std::fs::write(&path, &bytes).unwrap();
    assert_eq!(WorldFile::read(&path).unwrap(), busy_world(SimParams::default()));
    std::fs::remove_dir_all(&dir).unwrap();
}
