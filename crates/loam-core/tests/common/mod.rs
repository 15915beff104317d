//! Shared test support: one device per test binary, handed out under a lock so GPU tests run
//! one at a time (lavapipe and wgpu have had concurrency bugs), random states, and the report
//! of skipped GPU tests ([`skip`]).
#![allow(dead_code)]

#[path = "skip.rs"]
pub mod skip;

use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use loam_core::{GpuContext, SimPipelines, State};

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

/// A small deterministic generator (xorshift64*), so failures reproduce.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
}

/// A random state: about `fill` of the voxels hold soil, some of them at or above capacity
/// (locked), with random velocities up to `speed` voxels per second.
pub fn random_state(size: [u32; 3], seed: u64, fill: f32, speed: f32) -> State {
    let mut rng = Rng::new(seed);
    let n = (size[0] * size[1] * size[2]) as usize;
    let density: Vec<f32> = (0..n)
        .map(|_| {
            if rng.unit() >= fill {
                0.0
            } else if rng.unit() < 0.3 {
                rng.range(1.0, 1.6)
            } else {
                rng.range(0.05, 1.0)
            }
        })
        .collect();
    let mut state = State::from_densities(size, &density).unwrap();
    let velocity: Vec<[f32; 3]> = (0..n).map(|_| [rng.range(-speed, speed), rng.range(-speed, speed), rng.range(-speed, speed)]).collect();
    state.set_velocities(&velocity).unwrap();
    state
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
