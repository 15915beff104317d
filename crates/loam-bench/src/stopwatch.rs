//! Timing GPU work: GPU time from timestamp queries when the device has them, wall time from
//! submission until the queue is idle otherwise.

use std::time::Instant;

use loam_core::{Error, GpuTimer, Result};

/// Where a measured time comes from.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum TimeSource {
    /// GPU timestamp queries around each compute pass (or around encoded work).
    GpuTimestamps,
    /// Host wall clock from submission until the queue is idle (includes submission overhead).
    WallClock,
}

impl TimeSource {
    /// A short name for tables and benchmark ids: `gpu` or `wall`.
    pub fn short(self) -> &'static str {
        match self {
            Self::GpuTimestamps => "gpu",
            Self::WallClock => "wall",
        }
    }

    /// A phrase for report headers.
    pub fn describe(self) -> &'static str {
        match self {
            Self::GpuTimestamps => "GPU time from timestamp queries",
            Self::WallClock => "wall time from submission until the queue is idle (no timestamp queries)",
        }
    }
}

/// What [`Stopwatch::run`] hands the work it times: the encoder and the pass timer (when the
/// device has timestamp queries).
pub struct Recorder<'a> {
    /// The encoder to record into.
    pub encoder: &'a mut wgpu::CommandEncoder,
    /// Give to [`loam_core::World::encode_step_timed`], [`crate::CopyGrid::encode`] or
    /// [`loam_core::surface::Surface::encode_extract_timed`].
    pub timer: Option<&'a mut GpuTimer>,
}

/// One timed submission: GPU milliseconds per labelled pass (empty without timestamps) and
/// the wall time until the queue was idle.
#[derive(Clone, Debug, Default)]
pub struct Sample {
    /// (label, GPU ms) per timed pass, in recording order.
    pub labels: Vec<(&'static str, f64)>,
    /// Wall milliseconds from submission until the device was idle.
    pub wall_ms: f64,
}

impl Sample {
    /// GPU ms summed over labels starting with `prefix` (`""`: all).
    pub fn gpu_ms(&self, prefix: &str) -> f64 {
        self.labels.iter().filter(|(l, _)| l.starts_with(prefix)).map(|(_, t)| t).sum()
    }

    /// Number of labels starting with `prefix`.
    pub fn count(&self, prefix: &str) -> usize {
        self.labels.iter().filter(|(l, _)| l.starts_with(prefix)).count()
    }
}

/// Times submissions of GPU work, from timestamps when the device has `TIMESTAMP_QUERY`.
#[derive(Debug)]
pub struct Stopwatch {
    timer: Option<GpuTimer>,
}

impl Stopwatch {
    /// A stopwatch for submissions of up to `passes` timed passes: GPU timestamps when the
    /// device has them, unless `LOAM_WALL_CLOCK=1` asks for wall time.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, passes: u32) -> Self {
        if std::env::var("LOAM_WALL_CLOCK").as_deref() == Ok("1") {
            return Self::wall_clock();
        }
        Self { timer: GpuTimer::new(device, queue, passes) }
    }

    /// A stopwatch that always takes wall time (what a device without timestamps gets).
    pub fn wall_clock() -> Self {
        Self { timer: None }
    }

    /// Where this stopwatch's times come from.
    pub fn source(&self) -> TimeSource {
        if self.timer.is_some() {
            TimeSource::GpuTimestamps
        } else {
            TimeSource::WallClock
        }
    }

    /// Records `work` into a new encoder, submits it, waits until the device is idle and returns
    /// the times. Wall time starts at submission.
    pub fn run(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, work: impl FnOnce(&mut Recorder<'_>)) -> Result<Sample> {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.stopwatch") });
        work(&mut Recorder { encoder: &mut encoder, timer: self.timer.as_mut() });
        if let Some(t) = &self.timer {
            t.resolve(&mut encoder);
        }
        let start = Instant::now();
        queue.submit([encoder.finish()]);
        device.poll(wgpu::PollType::wait_indefinitely()).map_err(Error::Poll)?;
        let wall_ms = start.elapsed().as_secs_f64() * 1e3;
        let labels = match self.timer.as_mut() {
            Some(t) => t.read(device)?,
            None => Vec::new(),
        };
        Ok(Sample { labels, wall_ms })
    }
}
