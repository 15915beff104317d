//! States and scenes the tests share, with no device: also compiled for the browser's tests
//! (tests/browser.rs), where the device half of `common` cannot be (its static is not `Sync`
//! on wasm32).
#![allow(dead_code)]

use loam_core::State;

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

/// Sand on a rock floor with a blade pushed through it, a source above and a sink in a corner:
/// the scene both limit tests (webgpu_limits.rs natively, browser.rs in Chromium) step.
pub fn rock_blade_source_sink() -> (State, loam_core::Body, loam_core::Exchange) {
    use loam_core::{Body, BodyShape, Exchange, Shape, Sink, Source};
    let mut state = State::new([16, 12, 12]).unwrap();
    state.add_rock(&Shape::Box { min: [0.0, 0.0, 0.0], max: [15.0, 1.0, 11.0] }).unwrap();
    state.add_box([0.0, 2.0, 0.0], [15.0, 5.0, 11.0], 1.0).unwrap();
    let blade = Body::new(BodyShape::Box { half_extents: [1.0, 3.0, 4.0] }, [4.0, 6.0, 6.0]).moving([8.0, 0.0, 0.0]);
    let source = Source { region: Shape::Sphere { centre: [8.0, 10.0, 6.0], radius: 1.5 }, rate: 30.0, velocity: [0.0, -2.0, 0.0] };
    let sink = Sink { min: [13, 2, 0], max: [15, 4, 3] };
    (state, blade, Exchange { sources: vec![source], sinks: vec![sink] })
}
