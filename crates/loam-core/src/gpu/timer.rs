//! GPU time per kernel from timestamp queries, when the device has `TIMESTAMP_QUERY`.

use crate::Result;

/// Collects a begin/end timestamp pair per compute pass, then reads them back as durations.
/// Made with [`GpuTimer::new`], which returns `None` when the device lacks timestamp queries.
#[derive(Debug)]
pub struct GpuTimer {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    capacity: u32,
    labels: Vec<&'static str>,
    period_ns: f64,
}

impl GpuTimer {
    /// A timer for up to `passes` passes; `None` without `TIMESTAMP_QUERY`.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, passes: u32) -> Option<Self> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let count = passes.max(1) * 2;
        let queries = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("loam.timer"),
            ty: wgpu::QueryType::Timestamp,
            count,
        });
        let bytes = count as u64 * 8;
        let resolve = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loam.timer.resolve"),
            size: bytes,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loam.timer.readback"),
            size: bytes,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Some(Self { queries, resolve, readback, capacity: passes.max(1), labels: Vec::new(), period_ns: queue.get_timestamp_period() as f64 })
    }

    /// Timestamp writes for the next pass, or `None` once the timer is full.
    pub fn pass_writes(&mut self, label: &'static str) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        let i = self.labels.len() as u32;
        if i >= self.capacity {
            return None;
        }
        self.labels.push(label);
        Some(wgpu::ComputePassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(2 * i),
            end_of_pass_write_index: Some(2 * i + 1),
        })
    }

    /// Records the query resolution; call after the timed passes, in the same or a later encoder.
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        let n = self.labels.len() as u32 * 2;
        if n == 0 {
            return;
        }
        encoder.resolve_query_set(&self.queries, 0..n, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, n as u64 * 8);
    }

    /// Waits for the GPU and returns (label, milliseconds) per timed pass, then empties the timer.
    pub fn read(&mut self, device: &wgpu::Device) -> Result<Vec<(&'static str, f64)>> {
        if self.labels.is_empty() {
            return Ok(Vec::new());
        }
        let bytes = super::resources::map_and_read(device, &self.readback)?;
        let stamps: Vec<u64> = bytemuck::pod_collect_to_vec(&bytes);
        let out = self
            .labels
            .iter()
            .enumerate()
            .map(|(i, l)| (*l, stamps[2 * i + 1].saturating_sub(stamps[2 * i]) as f64 * self.period_ns / 1e6))
            .collect();
        self.labels.clear();
        Ok(out)
    }

    /// Passes this timer can hold.
    pub fn capacity(&self) -> u32 {
        self.capacity
    }
}

