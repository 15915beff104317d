//! The simulation's batches of steps: on a device of their own, launched on a fixed step,
//! collected without waiting. Each batch brings the mass after it back to the host, and what the
//! world's sources and sinks poured and drained so far. Edits of the rock and of the sources
//! rewrite the world between batches.
//!
//! What reads the whole world back (a snapshot for undo, a world file, a rock edit) waits for the
//! GPU natively. A page cannot wait: there such a read is started, the batches are held until it
//! lands, and the caller asks again on a later tick (`None` until then), when it gets the
//! world's state as it still stands (`reads`).

use std::collections::BTreeMap;
use std::sync::mpsc;
use std::sync::Arc;
use web_time::{Duration, Instant};

use loam_core::wgpu;
use loam_core::{Exchange, Exchanged, FixedStep, GpuTimer, Shape, SimParams, SimPipelines, State, World, WorldFile};

mod reads;

use self::reads::Reading;
use super::MAX_STEPS_PER_BATCH;
use crate::error::{AppError, AppResult};

/// A batch of steps slower than this per step is followed by half as long without steps, and
/// batches become single steps. (With as long, the sand model's sliding pile ran 3.7 steps/s
/// at 37 fps on lavapipe; with half, 5.3 at 33: the frames keep 30 fps, the sand moves faster.)
pub const SLOW_BATCH: Duration = Duration::from_millis(40);
/// Most timed passes of one step: loam-core's count for the sand model with wind, the panel's
/// most overflow passes and a body.
fn passes_per_step() -> u32 {
    let most = loam_core::SimParams { wind: [1.0, 0.0, 0.0], passes: super::ui::MAX_PASSES, model: loam_core::Model::Sand, ..Default::default() };
    World::passes_per_step(&most) + World::BODY_PASSES
}

/// A batch that landed.
#[derive(Debug)]
pub struct Landed {
    /// Steps it ran.
    pub steps: u32,
    /// The mass after it (x fastest).
    pub mass: Vec<u32>,
    /// GPU time per pass label, summed over its steps, ms, when the device has timestamps.
    pub passes_ms: Option<Vec<(&'static str, f64)>>,
    /// Bricks its last step ran on: 0 when the world fell asleep.
    pub active_bricks: u32,
    /// What the sources poured and the sinks drained since the world was made, as of this
    /// batch's mass.
    pub exchanged: Exchanged,
}

/// What an edit of the rock did.
#[derive(Debug)]
pub enum RockEdit {
    /// In a page: the world's state is being read back; ask again on a later tick.
    Waiting,
    /// The rock was already as asked there: nothing was rewritten.
    Unchanged,
    /// The state cannot take it (a column with no open voxel left for its sand); nothing changed.
    Refused(String),
    /// The world holds `state` now (its sand moved up out of the new rock, none lost).
    Done {
        /// The world's new state.
        state: State,
        /// Sources dropped because the rock left them no open voxel.
        dropped_sources: usize,
    },
}

/// A batch submitted, and the mass readback that follows it (made on a thread of its own, which
/// waits for the simulation's device so the frames never do).
struct InFlight {
    steps: u32,
    submitted: Instant,
    mass: mpsc::Receiver<loam_core::Result<(Vec<u32>, [u32; 5])>>,
}

/// The simulation's world on its own device, and the batches of steps it runs.
pub struct Batches {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipelines: Arc<SimPipelines>,
    world: World,
    timer: Option<GpuTimer>,
    fixed: FixedStep,
    in_flight: Option<InFlight>,
    /// Steps asked for and not launched yet.
    pending: u32,
    single_step: bool,
    /// No batch is launched before this: after a slow batch, half as long again is left to the
    /// frames (on a software adapter the two share the same CPU cores).
    next_launch: Instant,
    /// Wall time per step, smoothed over batches, ms.
    step_wall_ms: f64,
    /// The last batch's last step ran on no brick and nothing woke the world since: later
    /// steps would leave the state as it is, so none is launched.
    asleep: bool,
    /// Where each batch copies the count of bricks its last step ran on and the sources' and
    /// sinks' counters, for the readback (one batch in flight at a time, and the readback
    /// unmaps it).
    active_count: wgpu::Buffer,
    /// No batch runs past this step (a recording's next frame), when set.
    step_limit: Option<u64>,
    /// The sources' and sinks' counters as the last batch left them (zero once they are set
    /// again or the world is replaced): only batches move them, so between batches this is
    /// what they moved, without a readback of its own.
    exchange_words: [u32; 4],
    /// Whether reads of the whole world are started and landed on later ticks instead of
    /// waited for: in a page (and in the tests of that path natively).
    defer_reads: bool,
    /// Counts the changes of the world's state on the GPU (a batch, a stroke, a state written,
    /// a new world): a state read back is the world's while this has not moved.
    version: u64,
    /// In a page: the world's state being read back (batches are held meanwhile) …
    state_read: Option<Reading<State>>,
    /// … and the state it brought, kept while the world has not changed since.
    kept_state: Option<(u64, State)>,
    /// In a page: the velocity and the awake bricks being read back for the cross-section, and
    /// the last that landed (the views show the latest; nothing is held for them).
    velocity_read: Option<mpsc::Receiver<loam_core::Result<Vec<[i32; 4]>>>>,
    awake_read: Option<mpsc::Receiver<loam_core::Result<Vec<u32>>>>,
}

impl Batches {
    /// A world of `state` with `params` on `device`, at most `max_steps` steps a batch.
    pub fn new(device: wgpu::Device, queue: wgpu::Queue, state: &State, params: SimParams, max_steps: u32) -> AppResult<Self> {
        let pipelines = Arc::new(SimPipelines::new(&device));
        let world = World::new(&device, &queue, pipelines.clone(), state, params.clone())?;
        // Timestamps are read back blocking: not in a browser.
        let timer = if cfg!(target_arch = "wasm32") { None } else { GpuTimer::new(&device, &queue, 4 + MAX_STEPS_PER_BATCH * passes_per_step()) };
        let active_count = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loam.sandbox.active_count"),
            size: 4 + 16,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Ok(Self {
            device,
            queue,
            pipelines,
            world,
            timer,
            fixed: FixedStep::new(params.dt as f64, max_steps.clamp(1, MAX_STEPS_PER_BATCH)),
            in_flight: None,
            pending: 0,
            single_step: false,
            next_launch: Instant::now(),
            step_wall_ms: 0.0,
            asleep: false,
            active_count,
            step_limit: None,
            exchange_words: [0; 4],
            defer_reads: cfg!(target_arch = "wasm32"),
            version: 0,
            state_read: None,
            kept_state: None,
            velocity_read: None,
            awake_read: None,
        })
    }

    /// The world (its state as of the last batch launched).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Whether the device has GPU timestamps.
    pub fn timestamps(&self) -> bool {
        self.timer.is_some()
    }

    /// Wall time of one step, smoothed, ms (0 before the first batch).
    pub fn step_wall_ms(&self) -> f64 {
        self.step_wall_ms
    }

    /// Waits for the batch in flight (and drops it), then starts a new world of `state`.
    pub fn restart(&mut self, state: &State, params: SimParams) -> AppResult<()> {
        self.wait()?;
        self.world = World::new(&self.device, &self.queue, self.pipelines.clone(), state, params)?;
        self.state_changed();
        self.exchange_words = [0; 4];
        self.pending = 0;
        self.asleep = false;
        Ok(())
    }

    /// Starts again from a world file's world (waits for the batch in flight, and drops it).
    /// Fails, changing nothing, where the file's world cannot be made here.
    pub fn load(&mut self, file: &WorldFile) -> AppResult<()> {
        let world = file.gpu_world(&self.device, &self.queue, self.pipelines.clone())?;
        self.wait()?;
        self.world = world;
        self.state_changed();
        self.exchange_words = [0; 4];
        self.pending = 0;
        self.asleep = false;
        Ok(())
    }

    /// What the world's sources poured and its sinks drained since it was made, as of the last
    /// batch that landed (between batches, it matches that batch's mass; nothing is read back).
    pub fn exchanged(&self) -> Exchanged {
        // The world keeps what earlier sources and sinks moved (World::resume_exchange), and a
        // world from a file what its file counted: asked even without sources and sinks.
        self.world.exchanged_of(self.exchange_words)
    }

    /// The world's sources and sinks (none when it has none).
    pub fn exchange(&self) -> Exchange {
        self.world.exchange().cloned().unwrap_or_default()
    }

    /// Sets the world's sources and sinks, keeping the account of what earlier ones moved;
    /// only between batches. Fails, changing nothing, where the world refuses them.
    pub fn set_exchange(&mut self, exchange: Exchange) -> AppResult<()> {
        debug_assert!(self.idle());
        let so_far = self.exchanged();
        self.world.resume_exchange(&self.device, exchange, so_far)?;
        self.exchange_words = [0; 4];
        self.asleep = false;
        Ok(())
    }

    /// Sets the bodies moving through the sand; only between batches.
    pub fn set_bodies(&mut self, bodies: &[loam_core::Body]) -> AppResult<()> {
        debug_assert!(self.idle());
        self.world.set_bodies(&self.device, &self.queue, bodies)?;
        self.asleep = false;
        Ok(())
    }

    /// Makes rock of `shape` (`add`) or clears it, on the world's state read back and written
    /// again; only between batches. Sources the new rock leaves no open voxel are dropped, the
    /// others kept, with the account of what they moved.
    pub fn edit_rock(&mut self, shape: &Shape, add: bool) -> AppResult<RockEdit> {
        let Some(mut state) = self.state_now()? else { return Ok(RockEdit::Waiting) };
        let edited = if add { state.add_rock(shape) } else { state.clear_rock(shape) };
        if let Err(e) = edited {
            return Ok(RockEdit::Refused(e.to_string()));
        }
        if state.solid() == self.world.solid() {
            return Ok(RockEdit::Unchanged);
        }
        // The sources' regions follow the rock: unset them, write the state, set those that
        // still have an open voxel again.
        let exchange = self.exchange();
        self.set_exchange(Exchange::default())?;
        self.world.set_state(&self.queue, &state)?;
        self.state_changed();
        let (size, params) = (state.size(), self.world.params().clone());
        let open = |s: &&loam_core::Source| Exchange { sources: vec![(*s).clone()], sinks: vec![] }.strokes(size, state.solid(), &params).is_ok();
        let sources: Vec<_> = exchange.sources.iter().filter(open).cloned().collect();
        let dropped_sources = exchange.sources.len() - sources.len();
        self.set_exchange(Exchange { sources, sinks: exchange.sinks })?;
        Ok(RockEdit::Done { state, dropped_sources })
    }

    /// New parameters and fixed step, kept for the world's later batches.
    pub fn set_params(&mut self, params: SimParams, max_steps: u32) -> AppResult<()> {
        if params != *self.world.params() {
            self.world.set_params(&self.queue, params.clone())?;
            self.asleep = false;
        }
        self.fixed = FixedStep::new(params.dt as f64, max_steps.clamp(1, MAX_STEPS_PER_BATCH));
        Ok(())
    }

    /// Holds batches at step `limit` (none past it) until it is moved or cleared: a recording
    /// draws a frame at each of its steps, however fast the machine is.
    pub fn set_step_limit(&mut self, limit: Option<u64>) {
        self.step_limit = limit;
    }

    /// Asks for one step with the next frame.
    pub fn single_step(&mut self) {
        self.single_step = true;
    }

    /// Adds the steps a frame of `frame_s` seconds asks for (one after a single-step request,
    /// none while paused), at most `max_steps` pending; a single step when steps are slow.
    pub fn schedule(&mut self, frame_s: f64, paused: bool, max_steps: u32) {
        let steps = if std::mem::take(&mut self.single_step) {
            1
        } else if paused {
            0
        } else {
            self.fixed.advance(frame_s)
        };
        // When one step is slower than a batch may be, batches are single steps, so the
        // stretches where frames share the cores with the simulation stay short.
        let slow = self.step_wall_ms > SLOW_BATCH.as_secs_f64() * 1e3;
        let cap = if slow { 1 } else { max_steps.clamp(1, MAX_STEPS_PER_BATCH) };
        self.pending = (self.pending + steps).min(cap);
    }

    /// Whether no batch is in flight (the world can be read and edited).
    pub fn idle(&self) -> bool {
        self.in_flight.is_none()
    }

    /// Whether the world is asleep: its last step ran on no brick and nothing woke it since, so
    /// steps are not launched (they would change nothing) until an edit or new parameters.
    pub fn asleep(&self) -> bool {
        self.asleep
    }

    /// Whether steps are pending or in flight (the world is moving).
    pub fn busy(&self) -> bool {
        self.in_flight.is_some() || self.pending > 0
    }

    /// Launches the pending steps when nothing is in flight and the pause after a slow batch
    /// is over; drops them while the world is asleep.
    pub fn launch_due(&mut self) {
        // A read of the state holds the batches until it lands (it reads the state as it is).
        self.take_state_read();
        if self.state_read.is_some() {
            return;
        }
        if self.asleep {
            self.pending = 0;
            return;
        }
        if self.in_flight.is_none() && self.pending > 0 && Instant::now() >= self.next_launch {
            let room = self.step_limit.map_or(u32::MAX, |l| l.saturating_sub(self.world.steps()).min(u64::from(u32::MAX)) as u32);
            let n = self.pending.min(room);
            if n > 0 {
                self.pending -= n;
                self.launch(n);
            }
        }
    }

    /// Records `steps` steps, submits them, and starts the readback of the mass after them.
    fn launch(&mut self, steps: u32) {
        // Timed from before the submission: on GL, submitting runs the work.
        let submitted = Instant::now();
        let mut enc = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.sandbox.steps") });
        let mut timer = self.timer.as_mut();
        for _ in 0..steps {
            self.world.encode_step_timed(&mut enc, timer.as_deref_mut());
        }
        if let Some(t) = timer {
            t.resolve(&mut enc);
        }
        self.world.encode_copy_active_count(&mut enc, &self.active_count, 0);
        self.world.encode_copy_exchanged(&mut enc, &self.active_count, 4);
        let count = self.active_count.clone();
        self.queue.submit([enc.finish()]);
        self.state_changed();
        let (device, queue) = (self.device.clone(), self.queue.clone());
        let (texture, size) = (self.world.mass_texture().clone(), self.world.size());
        let read = async move {
            let mass = loam_core::gpu::resources::read_texture_async::<u32>(&device, &queue, &texture, size, 4).await?;
            let words: Vec<u32> = bytemuck::pod_collect_to_vec(&loam_core::gpu::resources::map_and_read_async(&device, &count).await?);
            Ok((mass, [words[0], words[1], words[2], words[3], words[4]]))
        };
        self.in_flight = Some(InFlight { steps, submitted, mass: reads::spawn_readback(read) });
    }

    /// The batch in flight, if it has landed; never waits.
    pub fn collect(&mut self) -> AppResult<Option<Landed>> {
        let Some(f) = &self.in_flight else { return Ok(None) };
        match reads::arrived(&f.mass) {
            Ok(mass) => self.landed(mass),
            Err(_) => Ok(None),
        }
    }

    /// Waits for the batch in flight, if any, and collects it.
    pub fn wait(&mut self) -> AppResult<Option<Landed>> {
        let Some(f) = &self.in_flight else { return Ok(None) };
        #[cfg(target_arch = "wasm32")]
        let Ok(mass) = reads::arrived(&f.mass) else { return Err(loam_core::Error::WouldBlock("waiting for the batch of steps in flight").into()) };
        #[cfg(not(target_arch = "wasm32"))]
        let mass = f.mass.recv().unwrap_or(Err(loam_core::Error::Map(wgpu::BufferAsyncError)));
        self.landed(mass)
    }

    fn landed(&mut self, read: loam_core::Result<(Vec<u32>, [u32; 5])>) -> AppResult<Option<Landed>> {
        let f = self.in_flight.take().expect("a batch in flight");
        let (mass, words) = read.map_err(|e| AppError::run(format!("mass readback: {e}")))?;
        let active_bricks = words[0];
        // An edit made while the batch ran would have cleared `asleep` after this launch; edits
        // wait for an idle world, so the count read is the world's latest.
        self.asleep = active_bricks == 0;
        let wall = f.submitted.elapsed();
        if wall > SLOW_BATCH {
            self.next_launch = Instant::now() + wall / 2;
        }
        let ms = wall.as_secs_f64() * 1e3 / f.steps.max(1) as f64;
        self.step_wall_ms = if self.step_wall_ms > 0.0 { 0.5 * (self.step_wall_ms + ms) } else { ms };
        let passes_ms = match self.timer.as_mut() {
            Some(t) => {
                let mut by_label: BTreeMap<&'static str, f64> = BTreeMap::new();
                for (label, ms) in t.read(&self.device)? {
                    *by_label.entry(label).or_default() += ms;
                }
                Some(by_label.into_iter().collect())
            }
            None => None,
        };
        self.exchange_words = [words[1], words[2], words[3], words[4]];
        let exchanged = self.world.exchanged_of(self.exchange_words);
        Ok(Some(Landed { steps: f.steps, mass, passes_ms, active_bricks, exchanged }))
    }

    /// The world's state (waits for the GPU); only between batches.
    #[cfg(test)]
    pub fn read_state(&self) -> AppResult<State> {
        debug_assert!(self.idle());
        Ok(self.world.read_state(&self.device, &self.queue)?)
    }

    /// Records a brush stroke on the GPU (no readback; it wakes the bricks it changes); only
    /// between batches.
    pub fn brush(&mut self, stroke: &loam_core::Stroke) -> AppResult<()> {
        debug_assert!(self.idle());
        let mut enc = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.sandbox.brush") });
        self.world.encode_brush(&self.device, &mut enc, stroke)?;
        self.queue.submit([enc.finish()]);
        self.state_changed();
        self.asleep = false;
        Ok(())
    }
}
