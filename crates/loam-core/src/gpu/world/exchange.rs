//! Sources and sinks on a world ([`crate::exchange`]): strokes of `loam.brush` recorded after
//! every step, with their own counters of what they poured and drained. Nothing is read back
//! to step; [`World::exchanged`] reads the counters when asked.

use super::World;
use crate::exchange::{Exchange, Exchanged};
use crate::Result;

/// A world's sources and sinks on the GPU.
#[derive(Debug)]
pub(super) struct GpuExchange {
    pub exchange: Exchange,
    strokes: Vec<GpuStroke>,
    /// [poured lo, hi, drained lo, hi] since the exchange was set.
    counters: wgpu::Buffer,
    /// What was counted before it was set (a world file's counters, [`World::resume_exchange`]).
    before: Exchanged,
}

#[derive(Debug)]
struct GpuStroke {
    origin: [u32; 3],
    extent: [u32; 3],
    /// Mass units per voxel of the box (rewritten when dt changes).
    amounts: wgpu::Buffer,
    /// group[(m * 2 + v) * 2 + last]: for every copy of the state and of the change flags.
    groups: Vec<wgpu::BindGroup>,
}

impl World {
    /// Sets the sources and sinks applied after every later step (replacing any before) and
    /// zeroes their counters. Fails, changing nothing, on a negative rate, a source with no
    /// open voxel in the grid or a sink outside it.
    pub fn set_exchange(&mut self, device: &wgpu::Device, exchange: Exchange) -> Result<()> {
        use wgpu::util::DeviceExt;
        let strokes = exchange.strokes(self.size, &self.solid, &self.params)?;
        let counters = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("loam.exchange.counters"),
            contents: &[0; 16],
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        });
        let mut gpu = Vec::new();
        for stroke in &strokes {
            let uniforms = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("loam.exchange.stroke"),
                contents: bytemuck::bytes_of(&stroke.uniforms()),
                usage: wgpu::BufferUsages::STORAGE,
            });
            let amounts = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("loam.exchange.amounts"),
                contents: bytemuck::cast_slice(&stroke.amounts),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            });
            let mut groups = Vec::with_capacity(8);
            for combo in 0..8 {
                let (m, v, last) = (combo >> 2, (combo >> 1) & 1, combo & 1);
                groups.push(self.stroke_group(device, (&uniforms, &amounts, &counters), (m, v, last))?);
            }
            gpu.push(GpuStroke { origin: stroke.origin, extent: stroke.extent, amounts, groups });
        }
        self.exchange = (!exchange.is_empty()).then_some(GpuExchange { exchange, strokes: gpu, counters, before: Exchanged::default() });
        self.exchanged_without = Exchanged::default();
        Ok(())
    }

    /// [`World::set_exchange`], with counters that go on from `so_far` (a world file's).
    pub fn resume_exchange(&mut self, device: &wgpu::Device, exchange: Exchange, so_far: Exchanged) -> Result<()> {
        self.set_exchange(device, exchange)?;
        match &mut self.exchange {
            Some(ex) => ex.before = so_far,
            None => self.exchanged_without = so_far,
        }
        Ok(())
    }

    /// The sources' amounts under new parameters (a step's units follow dt). Fails, changing
    /// nothing, where a source would pour more than a voxel a step into each of its voxels.
    pub(super) fn rewrite_exchange(&self, queue: &wgpu::Queue, params: &crate::SimParams) -> Result<()> {
        let Some(ex) = &self.exchange else {
            return Ok(());
        };
        self.check_exchange(&ex.exchange, &self.solid, params)?;
        let strokes = ex.exchange.strokes(self.size, &self.solid, params)?;
        for (s, g) in strokes.iter().zip(&ex.strokes) {
            queue.write_buffer(&g.amounts, 0, bytemuck::cast_slice(&s.amounts));
        }
        Ok(())
    }

    /// Fails where the exchange's strokes under `solid` and `params` would not fit the boxes
    /// it was set with (the rock changed a source's region).
    pub(super) fn check_exchange(&self, exchange: &Exchange, solid: &crate::Solid, params: &crate::SimParams) -> Result<()> {
        let Some(ex) = &self.exchange else {
            return Ok(());
        };
        let strokes = exchange.strokes(self.size, solid, params)?;
        if strokes.iter().zip(&ex.strokes).any(|(s, g)| s.origin != g.origin || s.extent != g.extent) {
            return Err(crate::Error::OutOfRange("the new rock changes a source's open voxels: set the sources again (World::set_exchange)".into()));
        }
        Ok(())
    }

    /// Records the sources' and sinks' strokes (after a step, before the next one's plan).
    pub(super) fn encode_exchange(&self, encoder: &mut wgpu::CommandEncoder) {
        let Some(ex) = &self.exchange else {
            return;
        };
        let (m, v, last) = (self.current.mass, self.current.velocity, self.bricks.last());
        for s in &ex.strokes {
            self.record_stroke(encoder, &s.groups[(m * 2 + v) * 2 + last], s.origin, s.extent);
        }
    }

    /// The sources and sinks.
    pub fn exchange(&self) -> Option<&Exchange> {
        self.exchange.as_ref().map(|e| &e.exchange)
    }

    /// What the sources poured and the sinks drained since they were set (waits for the GPU
    /// when there are any; in a browser use [`World::exchanged_async`]).
    pub fn exchanged(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Exchanged> {
        if self.exchange.is_none() {
            return Ok(self.exchanged_without);
        }
        crate::gpu::resources::block_on_readback("World::exchanged", self.exchanged_async(device, queue))
    }

    /// Records a copy of the sources' and sinks' counters (16 bytes) into `dst` at `offset` (a
    /// COPY_DST buffer; nothing without sources and sinks): read back with a batch's other
    /// figures, [`World::exchanged_of`] turns them into what [`World::exchanged`] returns,
    /// without a wait of their own.
    pub fn encode_copy_exchanged(&self, encoder: &mut wgpu::CommandEncoder, dst: &wgpu::Buffer, offset: u64) {
        if let Some(ex) = &self.exchange {
            encoder.copy_buffer_to_buffer(&ex.counters, 0, dst, offset, 16);
        }
    }

    /// What the sources poured and the sinks drained, from the counters' four words that
    /// [`World::encode_copy_exchanged`] copied since the exchange was last set.
    pub fn exchanged_of(&self, words: [u32; 4]) -> Exchanged {
        let Some(ex) = &self.exchange else {
            return self.exchanged_without;
        };
        let wide = |lo: u32, hi: u32| lo as u64 | (hi as u64) << 32;
        Exchanged { poured: ex.before.poured + wide(words[0], words[1]), drained: ex.before.drained + wide(words[2], words[3]) }
    }

    /// [`World::exchanged`] without blocking.
    pub async fn exchanged_async(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Exchanged> {
        let Some(ex) = &self.exchange else {
            return Ok(self.exchanged_without);
        };
        let moved = super::brush::read_counters(device, queue, &ex.counters).await?;
        let base = ex.before;
        Ok(Exchanged { poured: base.poured + moved.poured, drained: base.drained + moved.dug })
    }
}
