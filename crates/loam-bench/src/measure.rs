//! [`measure_kernels`]: the per-kernel table that `loam bench` prints and a plain test runs
//! once.

use std::sync::Arc;

use loam_core::plan::Stage;
use loam_core::surface::{Surface, SurfacePipelines, DEFAULT_ISO};
use loam_core::params::MAX_K;
use loam_core::{Advection, Heuristic, Reach, Result, Shape, SimParams, SimPipelines, State, World};

use crate::bytes::{bytes_per_voxel, copy_bytes_per_voxel, extract_bytes_per_voxel, step_bytes_per_voxel};
use crate::copy::{CopyGrid, CopyKernel};
use crate::stopwatch::{Recorder, Sample, Stopwatch, TimeSource};

/// The state the benchmarks and `loam bench` run on: a floor one eighth of the height deep and a
/// sphere of radius N/4 (N the smallest dimension) above the centre, both at density 1.0, so the
/// sphere falls, piles up and overflows.
pub fn bench_state(size: [u32; 3]) -> Result<State> {
    let mut s = State::new(size)?;
    let [x, y, z] = size.map(|d| d as f32);
    let floor = (y / 8.0).floor() - 1.0;
    if floor >= 0.0 {
        s.add_box([0.0, 0.0, 0.0], [x - 1.0, floor, z - 1.0], 1.0)?;
    }
    let n = x.min(y).min(z);
    s.add_sphere([(x - 1.0) / 2.0, (y - 1.0) * 0.625, (z - 1.0) / 2.0], (n / 4.0).max(0.5), 1.0)?;
    Ok(s)
}

/// One row of [`measure_kernels`].
#[derive(Clone, Debug, PartialEq)]
pub struct KernelRow {
    /// Kernel or composite name (`loam.copy`, `loam.advect.k2`, `step`, ...).
    pub name: String,
    /// Median milliseconds per dispatch (per pass for overflow).
    pub ms: f64,
    /// Minimal bytes per voxel (the byte model, [`crate::bytes`]).
    pub bytes_per_voxel: f64,
    /// Effective bandwidth in GB/s.
    pub gb_per_s: f64,
    /// Effective bandwidth over the copy's.
    pub fraction_of_copy: f64,
    /// Time over the copy's: how many copies of the grid this row costs.
    pub copies: f64,
    /// How `ms` was obtained, when it is not a plain timed dispatch.
    pub note: &'static str,
}

/// The result of [`measure_kernels`].
#[derive(Clone, Debug)]
pub struct KernelReport {
    /// Grid size.
    pub size: [u32; 3],
    /// Where the times come from.
    pub source: TimeSource,
    /// Timed repetitions per row (after warm-up).
    pub reps: u32,
    /// One row per kernel, the copy first.
    pub rows: Vec<KernelRow>,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Times the copy, advection for K = 1, 2, 3, wind, each overflow heuristic (per pass, from a
/// step of four passes), a default step (K = 1, four passes of heuristic 1), marching cubes
/// (iso 0.5, after an untimed step) and a step followed by the extraction, on a
/// [`bench_state`] grid of `size`, `reps` times each after one warm-up run, and reports each
/// one's effective bandwidth as a fraction of the copy's.
///
/// With timestamps every row is the GPU time of its own passes. Without, rows are wall times:
/// wind, overflow and extraction are then differences to a run without them (noisier).
pub fn measure_kernels(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    pipelines: &Arc<SimPipelines>,
    size: [u32; 3],
    reps: u32,
) -> Result<KernelReport> {
    measure_kernels_with(device, queue, pipelines, size, reps, Stopwatch::new(device, queue, 64))
}

/// What every row of [`measure_kernels_with`] shares: the device, the stopwatch, the grid and
/// the copy's rate.
struct Meter<'a> {
    device: &'a wgpu::Device,
    queue: &'a wgpu::Queue,
    pipelines: &'a Arc<SimPipelines>,
    state: State,
    /// Every voxel moving: the per-kernel rows run on it, all bricks active.
    moving: State,
    reps: u32,
    watch: Stopwatch,
    gpu: bool,
    voxels: f64,
    /// Copy bytes per millisecond (set by the first row).
    copy_rate: f64,
    rows: Vec<KernelRow>,
}

impl Meter<'_> {
    /// Runs `f` once untimed (warm-up) and then `reps` times; the median of `gpu_time(sample)`
    /// with timestamps, of the wall time without.
    fn timed(&mut self, f: &mut dyn FnMut(&mut Recorder<'_>), gpu_time: &dyn Fn(&Sample) -> f64) -> Result<f64> {
        let mut v = Vec::new();
        for i in 0..self.reps + 1 {
            let s = self.watch.run(self.device, self.queue, |r| f(r))?;
            if i >= 1 {
                v.push(if self.gpu { gpu_time(&s) } else { s.wall_ms });
            }
        }
        Ok(median(&mut v))
    }

    /// Times one step of a world with `params` on the every-voxel-moving state (all bricks
    /// active), picking the GPU time of labels with `prefix`.
    fn step(&mut self, params: SimParams, advection: Advection, prefix: &str) -> Result<f64> {
        let mut w = World::new(self.device, self.queue, self.pipelines.clone(), &self.moving, params)?;
        w.set_advection(advection);
        self.timed(&mut |r| w.encode_step_timed(r.encoder, r.timer.as_deref_mut()), &|s| s.gpu_ms(prefix))
    }

    fn row(&mut self, name: String, ms: f64, bpv: f64, note: &'static str) {
        let rate = bpv * self.voxels / ms;
        let copies = self.copy_rate * ms / (copy_bytes_per_voxel() as f64 * self.voxels);
        self.rows.push(KernelRow { name, ms, bytes_per_voxel: bpv, gb_per_s: rate / 1e6, fraction_of_copy: rate / self.copy_rate, copies, note });
    }

    fn copy(&mut self, size: [u32; 3]) -> Result<()> {
        let kernel = CopyKernel::new(self.device, self.pipelines.layout());
        let mut grid = CopyGrid::new(self.device, self.queue, &kernel, size, Some(&self.state))?;
        let ms = self.timed(&mut |r| grid.encode(&kernel, r.encoder, r.timer.as_deref_mut()), &|s| s.gpu_ms("loam.copy"))?;
        let bpv = copy_bytes_per_voxel() as f64;
        self.copy_rate = bpv * self.voxels / ms;
        self.row("loam.copy".into(), ms, bpv, "");
        Ok(())
    }

    /// Advection, wind and overflow rows, on a grid in which every voxel moves (without
    /// timestamps, wind and overflow are differences to the K = 1 advection's wall time).
    fn kernels(&mut self) -> Result<()> {
        let base = SimParams { passes: 0, ..SimParams::default() };
        let mut advect1 = 0.0;
        let large = Reach::new(MAX_K).expect("MAX_K is a valid K");
        for k in Reach::seed().chain([large]) {
            let ms = self.step(SimParams { k, ..base.clone() }, Advection::default_for(k), "loam.advect")?;
            if k == Reach::ONE {
                advect1 = ms;
            }
            self.row(Stage::Advect { k }.label().into(), ms, bytes_per_voxel(Stage::Advect { k }) as f64, "");
        }
        for k in Reach::seed() {
            let ms = self.step(SimParams { k, ..base.clone() }, Advection::Gather, "loam.advect")?;
            self.row(format!("{} gather", Stage::Advect { k }.label()), ms, bytes_per_voxel(Stage::Advect { k }) as f64, "");
        }
        let ms = self.step(SimParams { wind: [20.0, 0.0, 0.0], ..base.clone() }, Advection::Scatter, "loam.wind")?;
        let (ms, note) = if self.gpu { (ms, "") } else { ((ms - advect1).max(1e-6), "wall(step with wind) - wall(advect)") };
        self.row(Stage::Wind.label().into(), ms, bytes_per_voxel(Stage::Wind) as f64, note);
        // Overflow on a grid in which every voxel moves and is above capacity: each pass runs
        // everywhere (with nothing above capacity a pass dispatches nothing; see the scenes).
        let overfull = moving_state_of(self.moving.size(), 1.5)?;
        for h in Heuristic::ALL {
            let passes = 4;
            let mut w = World::new(self.device, self.queue, self.pipelines.clone(), &overfull, SimParams { heuristics: vec![h], passes, ..base.clone() })?;
            // A pass: its list, the heuristic and the copy back.
            let per_pass = |s: &Sample| s.gpu_ms("loam.overflow") / passes as f64;
            let ms = self.timed(&mut |r| w.encode_step_timed(r.encoder, r.timer.as_deref_mut()), &per_pass)?;
            let (ms, note) = if self.gpu { (ms, "per pass") } else { (((ms - advect1) / passes as f64).max(1e-6), "per pass, (wall(step) - wall(advect)) / 4") };
            let kernel = Stage::Overflow(h);
            self.row(kernel.label().into(), ms, bytes_per_voxel(kernel) as f64, note);
        }
        Ok(())
    }

    /// The step, marching cubes and step + extraction rows.
    fn step_and_surface(&mut self, size: [u32; 3]) -> Result<()> {
        let (device, queue) = (self.device, self.queue);
        let step_params = SimParams::default();
        let step_bpv = step_bytes_per_voxel(&step_params) as f64;
        let mut w = World::new(device, queue, self.pipelines.clone(), &self.state, step_params)?;
        let step_ms = self.timed(&mut |r| w.encode_step_timed(r.encoder, r.timer.as_deref_mut()), &|s| s.gpu_ms("loam."))?;
        self.row("step (K=1, 4 x h1)".into(), step_ms, step_bpv, "sum of its passes");

        // Marching cubes on the same world: sized once so that the timed runs do not overflow.
        let sp = SurfacePipelines::new(device, self.pipelines.layout());
        let mut surface = Surface::new(device, size, 1024)?;
        let counts = surface.extract_checked(&sp, device, queue, w.mass_view(), DEFAULT_ISO)?;
        surface.reserve(device, counts.active_cells.saturating_mul(2).max(1024), counts.triangles.saturating_mul(2).max(1024))?;
        let mut extract = |r: &mut Recorder<'_>, time_step: bool| {
            w.encode_step_timed(r.encoder, if time_step { r.timer.as_deref_mut() } else { None });
            surface.encode_extract_timed(&sp, device, r.encoder, w.mass_view(), DEFAULT_ISO, r.timer.as_deref_mut());
        };
        let extract_ms = self.timed(&mut |r| extract(r, false), &|s| s.gpu_ms("loam.surface"))?;
        let both_ms = self.timed(&mut |r| extract(r, true), &|s| s.gpu_ms("loam."))?;
        let counts = surface.read_counts(device, queue)?;
        let mc_bpv = extract_bytes_per_voxel(&counts, self.voxels);
        let (mc_ms, mc_note) = if self.gpu { (extract_ms, "4 passes; bytes from this run's counts") } else { ((extract_ms - step_ms).max(1e-6), "wall(step + extract) - wall(step)") };
        self.row("loam.surface (MC)".into(), mc_ms, mc_bpv, mc_note);
        self.row("step + extract".into(), both_ms, step_bpv + mc_bpv, "sum of its passes");
        Ok(())
    }
}

/// The scenes `loam bench` times a whole default step of (ms per step and multiples of a copy):
/// a settled layer (half the grid full, at rest after 120 untimed steps), a grid in which every
/// voxel moves (density 0.5 everywhere, moving diagonally), [`bench_state`]'s drop while the
/// ball is still in the air ([`DROP_SETTLE`] steps after the release) and
/// [`small_drop_state`]'s (issue 8's scene), the same with a floor of rock, and an hourglass
/// draining ([`hourglass_state`]), and a blade pushed through a sand bed ([`blade`]).
pub fn scene_states(size: [u32; 3]) -> Result<Vec<Scene>> {
    let [x, y, z] = size.map(|d| d as f32);
    let mut settled = State::new(size)?;
    settled.add_box([0.0, 0.0, 0.0], [x - 1.0, (y / 2.0).ceil() - 1.0, z - 1.0], 1.0)?;
    let moving = moving_state(size)?;
    let k3 = SimParams { k: Reach::new(3)?, ..SimParams::default() };
    Ok(vec![
        Scene { name: "scene: settled", state: settled, settle: 120, params: SimParams::default(), bodies: vec![] },
        Scene { name: "scene: all moving", state: moving.clone(), settle: 0, params: SimParams::default(), bodies: vec![] },
        Scene { name: "scene: all moving, K=3", state: moving, settle: 0, params: k3, bodies: vec![] },
        // Ten steps after the release: the ball still falls (it lands after about a hundred at
        // 64³), and the first steps' transients (every brick woken by the new state, the
        // floor settling) are behind.
        Scene { name: "scene: drop, falling", state: bench_state(size)?, settle: DROP_SETTLE, params: SimParams::default(), bodies: vec![] },
        Scene { name: "scene: drop r10, falling", state: small_drop_state(size)?, settle: DROP_SETTLE, params: SimParams::default(), bodies: vec![] },
        Scene { name: "scene: drop r10 on rock, falling", state: rock_drop_state(size)?, settle: DROP_SETTLE, params: SimParams::default(), bodies: vec![] },
        Scene { name: "scene: hourglass, draining", state: hourglass_state(size)?, settle: HOURGLASS_SETTLE, params: SimParams::default(), bodies: vec![] },
        Scene { name: "scene: blade through a bed", state: blade_bed(size)?, settle: BLADE_SETTLE, params: SimParams::default(), bodies: vec![blade(size)] },
    ])
}

/// Untimed steps of the blade before it is timed: it has cut into the bed and pushes a berm.
pub const BLADE_SETTLE: u32 = 60;

/// A sand bed 8 voxels deep (or half the grid, if lower) filling the grid's floor.
pub fn blade_bed(size: [u32; 3]) -> Result<State> {
    let mut s = State::new(size)?;
    let [x, y, z] = size.map(|d| d as f32);
    s.add_box([0.0; 3], [x - 1.0, (8.0f32).min(y / 2.0) - 1.0, z - 1.0], 1.0)?;
    Ok(s)
}

/// A blade across half of [`blade_bed`]'s width, 2 voxels thick, cutting its top 3 voxels and
/// standing 6 above it, pushed along x at 8 voxels/s from a sixth of the grid.
pub fn blade(size: [u32; 3]) -> loam_core::Body {
    let [x, y, z] = size.map(|d| d as f32);
    let top = (8.0f32).min(y / 2.0);
    loam_core::Body::new(loam_core::BodyShape::Box { half_extents: [1.0, 4.5, z / 4.0] }, [x / 6.0, top + 1.5, z / 2.0]).moving([8.0, 0.0, 0.0])
}

/// Untimed steps of the hourglass before it is timed: its sand is running through the neck.
pub const HOURGLASS_SETTLE: u32 = 60;

/// [`small_drop_state`] with its floor made of rock.
pub fn rock_drop_state(size: [u32; 3]) -> Result<State> {
    let mut s = State::new(size)?;
    let [x, y, z] = size.map(|d| d as f32);
    s.add_rock(&Shape::Box { min: [0.0; 3], max: [x - 1.0, 3.0_f32.min(y - 1.0), z - 1.0] })?;
    let n = x.min(y).min(z);
    s.fill(&Shape::Sphere { centre: [(x - 1.0) / 2.0, (y - 1.0) * 0.45, (z - 1.0) / 2.0], radius: (n * 10.0 / 64.0).max(0.5) }, 1.0)?;
    Ok(s)
}

/// An hourglass filling the grid: rock everywhere but two upright chambers of radius 0.4 of the
/// width, joined by funnels to a neck of a sixteenth of the width at half height; the upper
/// chamber half full.
pub fn hourglass_state(size: [u32; 3]) -> Result<State> {
    let mut s = State::new(size)?;
    let [x, y, z] = size.map(|d| d as f32);
    let (cx, cz) = ((x - 1.0) / 2.0, (z - 1.0) / 2.0);
    let (r, neck, mid) = (0.4 * x.min(z), (x.min(z) / 16.0).max(1.0), (y / 2.0).floor());
    let funnel = (y / 8.0).max(1.0);
    s.add_rock(&Shape::Box { min: [0.0; 3], max: [x - 1.0, y - 1.0, z - 1.0] })?;
    let chamber = |y0: f32, h: f32| Shape::Cylinder { centre: [cx, y0, cz], radius: r, height: h, wall: 0.0 };
    let hopper = |y0: f32, bottom: f32, top: f32| Shape::Hopper { centre: [cx, y0, cz], bottom_radius: bottom, top_radius: top, height: funnel, wall: 0.0 };
    for open in [chamber(1.0, mid - funnel - 1.0), hopper(mid - funnel, r, neck), hopper(mid, neck, r), chamber(mid + funnel, y - mid - funnel - 2.0)] {
        s.clear_rock(&open)?;
    }
    s.fill(&hopper(mid, neck, r), 1.0)?;
    s.fill(&chamber(mid + funnel, (y - mid - funnel - 2.0) / 2.0), 1.0)?;
    Ok(s)
}

/// Untimed steps of the drop scenes before they are timed.
pub const DROP_SETTLE: u32 = 10;

/// Issue 8's drop scene: a floor four voxels deep and a ball of radius 10/64 of the smallest
/// dimension (10 at 64³) above the centre, both at density 1.0; a quarter of [`bench_state`]'s
/// ball by volume. (The sandbox opens on the same layout with a ball of radius N/7, 9.1 at 64³.)
pub fn small_drop_state(size: [u32; 3]) -> Result<State> {
    let mut s = State::new(size)?;
    let [x, y, z] = size.map(|d| d as f32);
    s.add_box([0.0, 0.0, 0.0], [x - 1.0, 3.0_f32.min(y - 1.0), z - 1.0], 1.0)?;
    let n = x.min(y).min(z);
    s.add_sphere([(x - 1.0) / 2.0, (y - 1.0) * 0.45, (z - 1.0) / 2.0], (n * 10.0 / 64.0).max(0.5), 1.0)?;
    Ok(s)
}

/// One scene of [`scene_states`]: a state, steps run untimed before timing, and parameters.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Row name (`scene: settled`).
    pub name: &'static str,
    /// The starting state.
    pub state: State,
    /// Untimed steps before timing (to let the scene come to rest).
    pub settle: u32,
    /// Parameters of its steps.
    pub params: SimParams,
    /// Bodies moving through it.
    pub bodies: Vec<loam_core::Body>,
}

/// A grid in which every voxel moves: density 0.5 everywhere, moving diagonally.
pub fn moving_state(size: [u32; 3]) -> Result<State> {
    moving_state_of(size, 0.5)
}

/// [`moving_state`] at `density` everywhere.
fn moving_state_of(size: [u32; 3], density: f32) -> Result<State> {
    let n = size.iter().map(|&d| d as usize).product();
    let mut moving = State::from_densities(size, &vec![density; n])?;
    moving.set_velocities(&vec![[3.0, 2.0, -1.5]; n])?;
    Ok(moving)
}

impl Meter<'_> {
    /// One row per [`scene_states`] scene: a default step, all its passes timed.
    fn scenes(&mut self, size: [u32; 3]) -> Result<()> {
        for scene in scene_states(size)? {
            let bpv = step_bytes_per_voxel(&scene.params) as f64;
            let mut w = World::new(self.device, self.queue, self.pipelines.clone(), &scene.state, scene.params.clone())?;
            w.set_bodies(self.device, self.queue, &scene.bodies)?;
            w.step(self.device, self.queue, scene.settle);
            let ms = self.timed(&mut |r| w.encode_step_timed(r.encoder, r.timer.as_deref_mut()), &|s| s.gpu_ms("loam."))?;
            let note = if scene.params.k == Reach::ONE { "a default step" } else { "a default step but K" };
            self.row(scene.name.into(), ms, bpv, note);
        }
        Ok(())
    }
}

/// [`measure_kernels`] with a given stopwatch (e.g. [`Stopwatch::wall_clock`]).
pub fn measure_kernels_with(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    pipelines: &Arc<SimPipelines>,
    size: [u32; 3],
    reps: u32,
    watch: Stopwatch,
) -> Result<KernelReport> {
    let reps = reps.max(1);
    let source = watch.source();
    let voxels = size.iter().map(|&d| d as f64).product::<f64>();
    let state = bench_state(size)?;
    let moving = moving_state(size)?;
    let gpu = source == TimeSource::GpuTimestamps;
    let mut m = Meter { device, queue, pipelines, state, moving, reps, watch, gpu, voxels, copy_rate: 0.0, rows: Vec::new() };
    m.copy(size)?;
    m.kernels()?;
    m.step_and_surface(size)?;
    m.scenes(size)?;
    Ok(KernelReport { size, source, reps, rows: m.rows })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_state_holds_a_floor_and_a_sphere() {
        let s = bench_state([32, 32, 32]).unwrap();
        assert!(s.total_mass() > 32 * 32 * 4 * loam_core::units::MASS_ONE as u64);
        assert!(bench_state([1, 1, 1]).unwrap().total_mass() > 0);
    }
}
