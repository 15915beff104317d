//! Shared test support: one device per test binary, handed out under a lock so GPU tests run
//! one at a time (lavapipe and wgpu have had concurrency bugs).
#![allow(dead_code)]

use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use loam_core::{GpuContext, SimPipelines};

pub struct Gpu {
    pub ctx: GpuContext,
    pub pipelines: Arc<SimPipelines>,
}

static GPU: OnceLock<Option<Gpu>> = OnceLock::new();
static LOCK: Mutex<()> = Mutex::new(());

/// The test device, or `None` when `LOAM_SKIP_GPU_TESTS=1` and no adapter exists.
/// Without that variable a missing adapter fails the test.
pub fn gpu() -> Option<(&'static Gpu, MutexGuard<'static, ()>)> {
    let gpu = GPU.get_or_init(|| {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()));
        match loam_core::create_device_from_env() {
            Ok(ctx) => {
                eprintln!("loam-bench tests: adapter {}", ctx.adapter_line());
                let pipelines = Arc::new(SimPipelines::new(&ctx.device));
                Some(Gpu { ctx, pipelines })
            }
            Err(e) if std::env::var("LOAM_SKIP_GPU_TESTS").as_deref() == Ok("1") => {
                eprintln!("loam-bench tests: skipping GPU tests ({e}) because LOAM_SKIP_GPU_TESTS=1");
                None
            }
            Err(e) => panic!("no GPU adapter for the GPU tests: {e}. Install mesa-vulkan-drivers, or set LOAM_SKIP_GPU_TESTS=1 to skip them."),
        }
    });
    let guard = LOCK.lock().unwrap_or_else(|p| p.into_inner());
    gpu.as_ref().map(|g| (g, guard))
}
