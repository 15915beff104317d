//! Shared test support: one device per test binary, handed out under a lock so GPU tests run
//! one at a time (lavapipe and wgpu have had concurrency bugs), random states, and the report
//! of skipped GPU tests ([`skip`]).
#![allow(dead_code)]

#[path = "skip.rs"]
pub mod skip;
#[path = "states.rs"]
mod states;

#[allow(unused_imports)] // not every test binary uses them
pub use states::*;

use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use loam_core::{GpuContext, SimPipelines};

pub struct Gpu {
    pub ctx: GpuContext,
    pub pipelines: Arc<SimPipelines>,
}

/// The test device, or why there is none.
static GPU: OnceLock<Result<Gpu, String>> = OnceLock::new();
static LOCK: Mutex<()> = Mutex::new(());

/// The test device and this test's turn with it; `None` (the test reported as skipped, see
/// [`skip`]) when `LOAM_SKIP_GPU_TESTS=1` or no adapter opens.
pub fn gpu() -> Option<(&'static Gpu, MutexGuard<'static, ()>)> {
    if let Some(why) = skip::skip_requested() {
        skip::skipped(&why);
        return None;
    }
    let gpu = GPU.get_or_init(|| {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()));
        match loam_core::create_device_from_env() {
            Ok(ctx) => {
                eprintln!("loam tests: adapter {}", ctx.adapter_line());
                let pipelines = Arc::new(SimPipelines::new(&ctx.device));
                Ok(Gpu { ctx, pipelines })
            }
            Err(e) => Err(e.to_string()),
        }
    });
    match gpu {
        Ok(g) => Some((g, LOCK.lock().unwrap_or_else(|p| p.into_inner()))),
        Err(why) => {
            skip::skipped(why);
            None
        }
    }
}

/// Steps `world` until it is a fixed point (checked every 30 steps), at most `max` steps;
/// returns the steps taken.
pub fn run_to_rest(world: &mut loam_core::cpu::CpuWorld, max: u32) -> u32 {
    let mut steps = 0;
    while steps < max {
        let before = world.state().clone();
        world.step_n(30);
        steps += 30;
        if *world.state() == before {
            return steps;
        }
    }
    panic!("not at rest after {max} steps");
}
