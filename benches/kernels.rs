//! Criterion benchmarks of the Loam kernels on the adapter the environment selects
//! (WGPU_BACKEND, WGPU_ADAPTER_NAME): the roofline copy, advection (K = 1, 2, 3), overflow
//! (each heuristic, 1-17 passes), marching cubes, a whole step and a step + extraction.
//!
//! One device for the whole run, one warm-up run per case (plus criterion's warm-up); times are
//! GPU time from timestamp queries when the adapter has them, else wall time after waiting for
//! the queue, fed to criterion through `iter_custom`. The benchmark id says which (`gpu`/`wall`).
//! After the benchmarks a roofline table gives every case's effective bandwidth as a fraction
//! of the copy's at the same size (byte model: `loam_bench::bytes`).
//!
//! Sizes: 32³ and 64³ by default (overflow at 32³ only, to keep a lavapipe run to minutes);
//! `LOAM_BENCH_SIZES=32,64,128` sets the sizes of every group, overflow included.
//! Smoke test (each case once, on a 16³ grid unless LOAM_BENCH_SIZES is set):
//! `cargo bench -- --test` (from the workspace root; the benchmarks are loam-bench's).

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, SamplingMode};
use loam_bench::{Case, CaseRunner, Stopwatch, TimeSource};
use loam_core::{GpuContext, Heuristic, SimParams, SimPipelines};

struct Bench {
    ctx: GpuContext,
    pipelines: Arc<SimPipelines>,
    watch: Stopwatch,
    /// (size, case name) -> (total ms, runs, bytes per voxel).
    totals: BTreeMap<(u32, String), (f64, u64, f64)>,
    /// Keys of `totals` in the order the cases ran.
    order: Vec<(u32, String)>,
    /// Criterion's `--test` mode: each case runs once, on small grids.
    smoke: bool,
}

impl Bench {
    fn group(&mut self, c: &mut Criterion, group: &str, size: u32, cases: Vec<Case>) {
        let source = self.watch.source().short();
        let mut g = c.benchmark_group(group);
        g.sampling_mode(SamplingMode::Flat).sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
        for case in cases {
            let mut runner = CaseRunner::new(&self.ctx.device, &self.ctx.queue, &self.pipelines, [size; 3], case.clone())
                .unwrap_or_else(|e| panic!("{} at {size}^3: {e}", case.name()));
            self.order.push((size, case.name()));
            let (device, queue, watch, totals) = (&self.ctx.device, &self.ctx.queue, &mut self.watch, &mut self.totals);
            // One untimed run before the first timed one (pipelines JIT-compile on first use),
            // done lazily so that cases a filter skips cost nothing; criterion's --test mode runs
            // each case once and needs none.
            let mut warm = self.smoke;
            let name = case.name();
            let variant = if name == group { "" } else { name.strip_prefix(&format!("{group}/")).unwrap_or(&name) };
            let variant = if variant.is_empty() { source.to_string() } else { format!("{variant}/{source}") };
            let id = BenchmarkId::new(variant, format!("{size}^3"));
            g.bench_function(id, |b| {
                b.iter_custom(|iters| {
                    if !warm {
                        runner.run(device, queue, watch).expect("warm-up");
                        warm = true;
                    }
                    let mut ms = 0.0;
                    for _ in 0..iters {
                        ms += runner.run(device, queue, watch).expect("run");
                    }
                    let e = totals.entry((size, case.name())).or_insert((0.0, 0, 0.0));
                    e.0 += ms;
                    e.1 += iters;
                    e.2 = runner.bytes_per_voxel();
                    Duration::from_secs_f64(ms / 1e3)
                })
            });
        }
        g.finish();
    }

    fn roofline(&self) {
        println!("\nroofline ({}; effective bandwidth = bytes/voxel x voxels / mean time, as a fraction of the copy's at the same size)", match self.watch.source() {
            TimeSource::GpuTimestamps => "GPU time from timestamps",
            TimeSource::WallClock => "wall time after waiting for the queue",
        });
        println!("adapter: {}", self.ctx.adapter_line());
        println!("{:>6}  {:<24} {:>10} {:>8} {:>8} {:>8}", "size", "case", "mean ms", "B/voxel", "GB/s", "of copy");
        for key in &self.order {
            let Some((ms, n, bpv)) = self.totals.get(key) else { continue };
            let (size, name) = key;
            let mean = ms / *n as f64;
            let voxels = (*size as f64).powi(3);
            let gbs = bpv * voxels / (mean * 1e6);
            let copy = self.totals.get(&(*size, "copy".to_string())).map(|(m, k, b)| b * voxels / (m / *k as f64 * 1e6));
            let frac = copy.map(|c| format!("{:.3}", gbs / c)).unwrap_or_else(|| "-".into());
            println!("{:>5}³  {:<24} {:>10.3} {:>8.1} {:>8.3} {:>8}", size, name, mean, bpv, gbs, frac);
        }
    }
}

fn sizes(smoke: bool) -> (Vec<u32>, bool) {
    match std::env::var("LOAM_BENCH_SIZES") {
        Ok(v) => {
            let s: Vec<u32> = v.split(',').map(|t| t.trim().parse().unwrap_or_else(|_| panic!("LOAM_BENCH_SIZES: '{t}' is not a size"))).collect();
            assert!(s.iter().all(|&n| (1..=1024).contains(&n)), "LOAM_BENCH_SIZES must hold sizes 1..=1024");
            (s, true)
        }
        Err(_) if smoke => (vec![16], false),
        Err(_) => (vec![32, 64], false),
    }
}

fn main() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", "/tmp");
    }
    let ctx = loam_core::create_device_from_env().expect("a GPU adapter (lavapipe will do)");
    eprintln!("loam bench: adapter {}", ctx.adapter_line());
    let pipelines = Arc::new(SimPipelines::new(&ctx.device));
    let watch = Stopwatch::new(&ctx.device, &ctx.queue, 64);
    let smoke = std::env::args().any(|a| a == "--test");
    let mut bench = Bench { ctx, pipelines, watch, totals: BTreeMap::new(), order: Vec::new(), smoke };
    let mut c = Criterion::default().configure_from_args();
    let (sizes, all_overflow) = sizes(smoke);
    for &n in &sizes {
        bench.group(&mut c, "copy", n, vec![Case::Copy]);
        bench.group(&mut c, "advect", n, loam_core::Reach::seed().map(|k| Case::Advect { k }).collect());
        if all_overflow || n == sizes[0] {
            let cases = Heuristic::ALL.iter().flat_map(|&h| [1, 5, 9, 13, 17].map(|passes| Case::Overflow { h, passes })).collect();
            bench.group(&mut c, "overflow", n, cases);
        }
        bench.group(&mut c, "marching_cubes", n, vec![Case::Extract]);
        bench.group(&mut c, "step", n, vec![Case::Step(SimParams::default()), Case::StepExtract]);
        let scenes = loam_bench::scene_states([n; 3]).expect("the scenes fit").iter().map(|s| Case::Scene(s.name)).collect();
        bench.group(&mut c, "scene", n, scenes);
    }
    c.final_summary();
    bench.roofline();
}
