//! The sandbox's world keeping on the GPU: a snapshot (what undo keeps) loaded again gives the
//! world before the edits bit for bit, and a page's deferred reads hold the batches and give the
//! world as it stands.

use loam_core::{wgpu, SimParams};

use super::{device_turn, run_batch};
use crate::sandbox::batches::{Batches, RockEdit};
use crate::sandbox::stats::Stats;

/// A 24³ bed with a ball above it and a source (and `sinks`), its batches on `device`.
fn bed_with_a_source(device: &wgpu::Device, queue: &wgpu::Queue, sinks: Vec<loam_core::Sink>) -> (loam_core::State, Batches, loam_core::Source) {
    let mut state = loam_core::State::new([24, 24, 24]).unwrap();
    state.add_box([0.0; 3], [23.0, 3.0, 23.0], 1.0).unwrap();
    state.add_sphere([12.0, 12.0, 12.0], 3.0, 1.0).unwrap();
    let mut batches = Batches::new(device.clone(), queue.clone(), &state, SimParams::default(), 2).unwrap();
    let source = loam_core::Source { region: loam_core::Shape::Sphere { centre: [6.0, 18.0, 6.0], radius: 2.0 }, rate: 20.0, velocity: [0.0; 3] };
    batches.set_exchange(loam_core::Exchange { sources: vec![source.clone()], sinks }).unwrap();
    (state, batches, source)
}

#[test]
fn a_snapshot_loaded_again_undoes_every_edit_exactly_and_the_books_go_on_from_it() {
    use loam_core::{Shape, Sink, Source, WorldFile};
    let Some((_turn, ctx)) = device_turn() else { return };
    let (device, queue) = (&ctx.device, &ctx.queue);
    let (state, mut batches, source) = bed_with_a_source(device, queue, vec![Sink { min: [20, 0, 20], max: [23, 1, 23] }]);
    for _ in 0..3 {
        run_batch(&mut batches).expect("a batch ran");
    }
    // The batches' account (their readbacks') is the world's counters, read back.
    let account = |b: &Batches| (b.exchanged(), b.world().exchanged(device, queue).unwrap());
    let (kept, read) = account(&batches);
    assert_eq!(kept, read, "after the batches");
    let (before, landed) = batches.snapshot().unwrap();
    let before = before.expect("natively a snapshot is read at once");
    assert!(landed.is_none(), "nothing was in flight");
    assert!(before.exchanged.poured > 0 && before.exchanged.drained > 0, "{:?}", before.exchanged);
    let bytes = before.to_bytes();
    // Edits of every kind: a stroke, rock, a second source, a body.
    let stroke = loam_core::Stroke::sphere(state.size(), [12.0, 6.0, 12.0], 4.0, 1.0, false).unwrap().unwrap();
    batches.brush(&stroke).unwrap();
    assert!(matches!(batches.edit_rock(&Shape::Sphere { centre: [16.0, 3.0, 8.0], radius: 3.0 }, true).unwrap(), RockEdit::Done { .. }));
    let mut ex = batches.exchange();
    ex.sources.push(Source { region: Shape::Sphere { centre: [18.0, 18.0, 18.0], radius: 2.0 }, ..source });
    batches.set_exchange(ex).unwrap();
    batches.set_bodies(&[loam_core::Body::new(loam_core::BodyShape::Sphere { radius: 2.0 }, [8.0, 8.0, 16.0])]).unwrap();
    run_batch(&mut batches).expect("a batch ran");
    let (kept, read) = account(&batches);
    assert_eq!(kept, read, "after a new exchange and a batch");
    assert_ne!(batches.read_state().unwrap(), before.state);
    // Undo: the world file's bytes loaded again give the world before the edits, bit for bit.
    let undone = WorldFile::from_bytes(&bytes).unwrap();
    batches.load(&undone).unwrap();
    let (kept, read) = account(&batches);
    assert_eq!(kept, read, "after a load");
    let again = batches.snapshot().unwrap().0.expect("read at once");
    assert_eq!(again, before, "the world before the edits, mass to the unit, with its sources, bodies and books");
    assert_eq!(again.to_bytes(), bytes);
    // The books go on from the file: the drift line reads 0 after more steps.
    let mut stats = Stats::new("test".into(), false, 0);
    stats.restart_from(undone.state.total_mass(), undone.exchanged);
    for _ in 0..2 {
        let landed = run_batch(&mut batches).expect("a batch ran");
        stats.batch(&landed, 0.0);
        stats.refresh(&landed.mass, 0, 0, std::time::Instant::now());
        assert_eq!(stats.overlay.drift_units(), 0, "after a load ({:?})", landed.exchanged);
    }
}

/// Waits until the snapshot a page would take lands (reads deferred), ticking as the sandbox
/// does: the batches are asked to launch meanwhile and must not.
fn deferred_snapshot(batches: &mut Batches) -> loam_core::WorldFile {
    let steps = batches.world().steps();
    for _ in 0..2000 {
        if let (Some(file), _) = batches.snapshot().unwrap() {
            return file;
        }
        batches.schedule(0.1, false, 2);
        batches.launch_due();
        assert!(batches.idle() && batches.world().steps() == steps, "a batch launched while the world was read back");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    panic!("the deferred read never landed");
}

#[test]
fn a_page_s_deferred_reads_hold_the_batches_and_give_the_world_as_it_stands() {
    use loam_core::Shape;
    let Some((_turn, ctx)) = device_turn() else { return };
    let (device, queue) = (&ctx.device, &ctx.queue);
    let (state, mut batches, _) = bed_with_a_source(device, queue, vec![]);
    run_batch(&mut batches).expect("a batch ran");
    batches.defer_reads();
    // Steps are owed and the pause after the first (slow, compiling) batch is over, so only the
    // read can hold them.
    std::thread::sleep(std::time::Duration::from_secs(2));
    batches.schedule(0.1, false, 2);
    let steps = batches.world().steps();
    // The first ask starts the read and gives nothing; the batches wait for it.
    assert!(batches.snapshot().unwrap().0.is_none(), "a deferred read gives nothing at once");
    assert!(batches.reading());
    batches.launch_due();
    assert!(batches.idle() && batches.world().steps() == steps, "a batch launched while the world was read back");
    let file = deferred_snapshot(&mut batches);
    assert!(!batches.reading(), "the read landed");
    assert_eq!(file.state, batches.read_state().unwrap(), "the world's state as it stands");
    assert_eq!((file.steps, file.exchanged), (batches.world().steps(), batches.exchanged()));
    // Asked again with no change, the kept state answers at once; after a stroke it is read again.
    assert!(batches.snapshot().unwrap().0.is_some(), "the state kept answers while the world has not changed");
    let stroke = loam_core::Stroke::sphere(state.size(), [12.0, 6.0, 12.0], 3.0, 1.0, true).unwrap().unwrap();
    batches.brush(&stroke).unwrap();
    assert!(batches.snapshot().unwrap().0.is_none(), "a stroke makes the kept state stale");
    let after = deferred_snapshot(&mut batches);
    assert_eq!(after.state, batches.read_state().unwrap());
    assert!(after.state.total_mass() > file.state.total_mass(), "the stroke poured");
    // A rock edit waits for the state too, then is the blocking one's, bit for bit.
    let ball = Shape::Sphere { centre: [16.0, 3.0, 8.0], radius: 3.0 };
    batches.brush(&loam_core::Stroke::sphere(state.size(), [4.0, 6.0, 4.0], 2.0, 1.0, true).unwrap().unwrap()).unwrap();
    let mut expected = batches.read_state().unwrap();
    expected.add_rock(&ball).unwrap();
    assert!(matches!(batches.edit_rock(&ball, true).unwrap(), RockEdit::Waiting));
    let mut edited = None;
    for _ in 0..2000 {
        match batches.edit_rock(&ball, true).unwrap() {
            RockEdit::Waiting => std::thread::sleep(std::time::Duration::from_millis(5)),
            RockEdit::Done { state, .. } => {
                edited = Some(state);
                break;
            }
            other => panic!("{other:?}"),
        }
    }
    let edited = edited.expect("the rock edit was made once the state landed");
    assert_eq!(edited, expected, "the deferred rock edit is the blocking one's");
    assert_eq!(batches.read_state().unwrap(), expected);
    // The batches go on once nothing is read.
    assert!(run_batch(&mut batches).is_some(), "batches launch again");
}
