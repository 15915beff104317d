//! The measuring code behind `loam bench` and the criterion benchmarks, run once on small grids
//! (`cargo test` covers it). Without an adapter (or with LOAM_SKIP_GPU_TESTS=1) the tests are
//! reported as skipped.

// The device opener and random states loam-core's tests use: one definition for both crates.
#[path = "../../loam-core/tests/common/mod.rs"]
mod common;

use loam_bench::{measure_kernels, measure_kernels_with, Case, CaseRunner, Stopwatch, TimeSource};
use loam_core::gpu::device::validated;
use loam_core::{Heuristic, SimParams};

#[test]
fn measure_kernels_runs_once() {
    let Some((gpu, _guard)) = common::gpu() else { return };
    let (device, queue) = (&gpu.ctx.device, &gpu.ctx.queue);
    // The wall-clock path (adapters without timestamps) as well as the adapter's own.
    let wall = measure_kernels_with(device, queue, &gpu.pipelines, [8, 8, 8], 1, Stopwatch::wall_clock()).unwrap();
    assert_eq!(wall.source, TimeSource::WallClock);
    assert_eq!(wall.rows.len(), 24);
    assert!(wall.rows.iter().all(|r| r.ms > 0.0 && r.fraction_of_copy > 0.0), "{:?}", wall.rows);
    let report = validated(device, || measure_kernels(device, queue, &gpu.pipelines, [8, 12, 8], 1)).unwrap().unwrap();
    let names: Vec<&str> = report.rows.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names[..5], ["loam.copy", "loam.advect.k1", "loam.advect.k2", "loam.advect.k3", "loam.advect.k16"]);
    assert_eq!(names[5..8], ["loam.advect.k1 gather", "loam.advect.k2 gather", "loam.advect.k3 gather"]);
    assert!(names.contains(&"loam.overflow.h4") && names.contains(&"loam.wind"));
    assert_eq!(names[14..16], ["loam.surface (MC)", "step + extract"]);
    assert_eq!(names[16..], ["scene: settled", "scene: all moving", "scene: all moving, K=3", "scene: drop, falling", "scene: drop r10, falling", "scene: drop r10 on rock, falling", "scene: hourglass, draining", "scene: blade through a bed"]);
    assert_eq!(report.rows.len(), 24);
    for r in &report.rows {
        assert!(r.ms.is_finite() && r.ms > 0.0, "{r:?}");
        assert!(r.fraction_of_copy.is_finite() && r.fraction_of_copy > 0.0, "{r:?}");
    }
    // The extraction wrote triangles, so its byte model exceeds the 4-byte read.
    assert!(report.rows[14].bytes_per_voxel > 4.0, "{:?}", report.rows[14]);
    // The copy moves the byte model's bytes per voxel; each row's bandwidth is its bytes over
    // its time on the 8 x 12 x 8 grid, and its fraction and multiple of the copy follow from its
    // bandwidth and time against the copy's.
    let copy = &report.rows[0];
    assert_eq!(copy.bytes_per_voxel, loam_bench::copy_bytes_per_voxel() as f64);
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    for r in &report.rows {
        assert!(rel(r.gb_per_s, r.bytes_per_voxel * (8 * 12 * 8) as f64 / r.ms / 1e6) < 1e-9, "{r:?}");
        assert!(rel(r.fraction_of_copy, r.gb_per_s / copy.gb_per_s) < 1e-9, "{r:?}");
        assert!(rel(r.copies, r.ms / copy.ms) < 1e-9, "{r:?}");
    }
}

/// Every benchmark case of `benches/kernels.rs`, run once (what `cargo bench -- --test`
/// does, but under `cargo test`).
#[test]
fn every_bench_case_runs_once() {
    let Some((gpu, _guard)) = common::gpu() else { return };
    let (device, queue) = (&gpu.ctx.device, &gpu.ctx.queue);
    let mut watch = Stopwatch::new(device, queue, 64);
    let mut wall = Stopwatch::wall_clock();
    let mut cases = vec![Case::Copy, Case::Extract, Case::StepExtract, Case::Step(SimParams::default())];
    cases.extend(loam_core::Reach::seed().map(|k| Case::Advect { k }));
    cases.extend(Heuristic::ALL.map(|h| Case::Overflow { h, passes: 17 }));
    cases.extend(loam_bench::scene_states([8, 8, 8]).unwrap().iter().map(|s| Case::Scene(s.name)));
    for case in cases {
        let mut r = CaseRunner::new(device, queue, &gpu.pipelines, [8, 8, 8], case.clone()).unwrap();
        let ms = validated(device, || r.run(device, queue, &mut watch)).unwrap().unwrap();
        assert!(ms.is_finite() && ms > 0.0, "{}: {ms}", case.name());
        let wall_ms = r.run(device, queue, &mut wall).unwrap();
        assert!(wall_ms.is_finite() && wall_ms > 0.0, "{} (wall): {wall_ms}", case.name());
        assert!(r.bytes_per_voxel() >= 4.0, "{}: {}", case.name(), r.bytes_per_voxel());
        if let Case::Overflow { passes, .. } = case {
            assert_eq!(r.bytes_per_voxel(), 8.0 * passes as f64);
        }
    }
}
