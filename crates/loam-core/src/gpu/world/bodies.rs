//! Bodies on a world (`crate::body`): each step the host builds the bodies' frame (their voxels
//! as solid, their masks and surface velocities), uploads it into the step's own staging buffer
//! and records copies of it into the encoder, so a step sees its own poses however many steps
//! share an encoder. `loam.body.push` and `loam.body.settle` run before the step's plan,
//! `loam.body.contact` after its stages; the forces go to a ring of mapped buffers the host
//! reads a step or more late ([`World::poll_body_forces`]), or waits for
//! ([`World::read_body_forces`]).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use super::World;
use crate::body::{body_force, Body, BodyFrame, BodyHeader, BodyStep, StepForces, BODY_ACC_WORDS, FORCE_WORDS};
use crate::{Error, GpuTimer, Result};

/// Forces readbacks kept in flight.
const READBACK_SLOTS: usize = 3;

/// A world's bodies on the GPU: what their kernels bind.
#[derive(Debug)]
pub(super) struct GpuBodies {
    header: wgpu::Buffer,
    steps: wgpu::Buffer,
    masks: wgpu::Buffer,
    forces: wgpu::Buffer,
    /// group[(m * 2 + v) * 2 + last], as a brush stroke's.
    groups: Vec<wgpu::BindGroup>,
    readback: Vec<Readback>,
    count: usize,
}

#[derive(Debug)]
struct Readback {
    buffer: wgpu::Buffer,
    /// None when free; else the step and the poses it holds the forces of.
    holds: Option<(u64, Vec<Body>)>,
    /// Set by the map callback; `mapping` once map_async was called.
    ready: Arc<AtomicBool>,
    mapping: bool,
}

fn storage(device: &wgpu::Device, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size: size.max(16), usage, mapped_at_creation: false })
}

impl World {
    /// Sets the bodies of later steps, replacing any (an empty slice removes them). Each step
    /// moves every body by its velocity (see [`Body::held`] for the speed a step resolves);
    /// set them again to steer them. Call it between submissions. Fails, changing nothing, on a
    /// body outside the grid, with a non-finite pose or velocity, too large, or more than
    /// [`crate::body::MAX_BODIES`].
    pub fn set_bodies(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bodies: &[Body]) -> Result<()> {
        use wgpu::BufferUsages as U;
        let mut next = self.bodies.clone();
        next.set(self.size, bodies)?;
        let voxels: usize = next.capacity.iter().sum();
        let gpu = if bodies.is_empty() {
            None
        } else {
            let n = bodies.len() as u64;
            let header = storage(device, "loam.body.header", std::mem::size_of::<BodyHeader>() as u64, U::STORAGE | U::COPY_DST);
            let steps = storage(device, "loam.body.steps", n * std::mem::size_of::<BodyStep>() as u64, U::STORAGE | U::COPY_DST);
            let masks = storage(device, "loam.body.masks", voxels as u64 * 4, U::STORAGE | U::COPY_DST);
            let acc = storage(device, "loam.body.acc", voxels as u64 * BODY_ACC_WORDS as u64 * 4, U::STORAGE);
            let forces = storage(device, "loam.body.forces", n * FORCE_WORDS as u64 * 4, U::STORAGE | U::COPY_DST | U::COPY_SRC);
            let mut groups = Vec::with_capacity(8);
            for combo in 0..8 {
                let (m, v, last) = (combo >> 2, (combo >> 1) & 1, combo & 1);
                groups.push(self.body_group(device, [&header, &steps, &masks, &acc, &forces], (m, v, last))?);
            }
            let readback = (0..READBACK_SLOTS)
                .map(|_| Readback {
                    buffer: storage(device, "loam.body.forces.readback", n * FORCE_WORDS as u64 * 4, U::COPY_DST | U::MAP_READ),
                    holds: None,
                    ready: Arc::new(AtomicBool::new(false)),
                    mapping: false,
                })
                .collect();
            Some(GpuBodies { header, steps, masks, forces, groups, readback, count: bodies.len() })
        };
        self.bodies = next;
        self.gpu_bodies = gpu;
        let rock = u32::from(!self.solid.is_empty() || !bodies.is_empty());
        if rock != self.bricks.uniforms.rock {
            let uniforms = crate::tiling::BrickUniforms { rock, ..self.bricks.uniforms };
            self.bricks.write_uniforms(queue, uniforms);
            self.bricks.wake_all(queue);
        }
        if let Some(old) = self.bodies.pending_clear() {
            let hi = old.hi().map(|c| c as u32);
            self.bricks.wake_box(queue, old.lo.map(|c| c as u32), hi);
        }
        Ok(())
    }

    /// The bodies as the next step will place them.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies.bodies
    }

    fn body_group(&self, device: &wgpu::Device, [header, steps, masks, acc, forces]: [&wgpu::Buffer; 5], (m, v, last): (usize, usize, usize)) -> Result<wgpu::BindGroup> {
        use crate::kernels::Resource::Buffer as B;
        let (changed, occupied) = self.bricks.next_flags_after(last);
        let mut resources = self.resources.state_pair(m, v);
        resources.extend([
            ("header", B("header", header)),
            ("bodies", B("bodies", steps)),
            ("masks", B("masks", masks)),
            ("body_acc", B("body_acc", acc)),
            ("forces", B("forces", forces)),
            ("solid", B("solid", self.bricks.solid_buffer())),
            ("changed_next", B("changed", changed)),
            ("occupied", B("occupied", occupied)),
            ("bricks", B("bricks", self.bricks.uniform_buffer())),
        ]);
        crate::kernels::BODY.bind_group(device, &self.pipelines.body.layout, 0, &resources)
    }

    /// The start of a step with bodies: this step's frame, uploaded, and their push. Returns the
    /// frame for the step's end.
    pub(super) fn begin_bodies(&mut self, encoder: &mut wgpu::CommandEncoder, mut timer: Option<&mut GpuTimer>) -> Option<BodyFrame> {
        if self.bodies.is_idle() {
            return None;
        }
        let frame = self.bodies.frame(&self.solid, self.params.dt, crate::body::friction(&self.params));
        self.upload_frame(encoder, &frame);
        if let Some(gpu) = &self.gpu_bodies {
            encoder.clear_buffer(&gpu.forces, 0, None);
            if frame.pushes() {
                let group = &gpu.groups[self.group_index()];
                let p = &self.pipelines.body;
                self.dispatch_bodies(encoder, &p.push, group, &frame, timer.as_deref_mut());
                self.dispatch_bodies(encoder, &p.settle, group, &frame, timer);
                self.copy_back(encoder, &frame, true);
            }
        }
        Some(frame)
    }

    /// The end of a step with bodies: the contact, and the forces into a free readback.
    pub(super) fn end_bodies(&mut self, encoder: &mut wgpu::CommandEncoder, frame: Option<BodyFrame>, timer: Option<&mut GpuTimer>) {
        let (Some(frame), Some(gpu)) = (frame, &self.gpu_bodies) else {
            return;
        };
        if frame.contacts() {
            let group = &gpu.groups[self.group_index()];
            self.dispatch_bodies(encoder, &self.pipelines.body.contact, group, &frame, timer);
            self.copy_back(encoder, &frame, false);
        }
        let step = self.steps + 1;
        self.last_body_poses = Some(frame.bodies.clone());
        let gpu = self.gpu_bodies.as_mut().expect("checked above");
        if let Some(slot) = gpu.readback.iter_mut().find(|r| r.holds.is_none()) {
            encoder.copy_buffer_to_buffer(&gpu.forces, 0, &slot.buffer, 0, (gpu.count * FORCE_WORDS * 4) as u64);
            slot.holds = Some((step, frame.bodies));
        }
    }

    fn group_index(&self) -> usize {
        (self.current.mass * 2 + self.current.velocity) * 2 + self.bricks.last()
    }

    fn dispatch_bodies(&self, encoder: &mut wgpu::CommandEncoder, kernel: &crate::kernels::ComputeKernel, group: &wgpu::BindGroup, frame: &BodyFrame, timer: Option<&mut GpuTimer>) {
        let timestamp_writes = timer.and_then(|t| t.pass_writes(kernel.label));
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(kernel.label), timestamp_writes });
        pass.set_pipeline(&kernel.pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.dispatch_workgroups(frame.groups[0], frame.groups[1], frame.groups[2]);
    }

    /// The body kernels wrote their work boxes into the other copies: copy them back so both
    /// copies agree there and the current ones hold the change (the mass too with `mass`).
    fn copy_back(&self, encoder: &mut wgpu::CommandEncoder, frame: &BodyFrame, mass: bool) {
        let (m, v) = (self.current.mass, self.current.velocity);
        for s in frame.steps.iter().filter(|s| !s.work_extent.contains(&0)) {
            let origin = s.work_lo.map(|c| c as u32);
            if mass {
                self.copy_box(encoder, &self.mass[1 - m], &self.mass[m], origin, s.work_extent);
            }
            self.copy_box(encoder, &self.velocity[1 - v], &self.velocity[v], origin, s.work_extent);
        }
    }

    /// This step's frame into the world's buffers, through a staging buffer of its own: the
    /// header, bodies and masks, the bricks near the solid, and the solid's words that changed.
    fn upload_frame(&mut self, encoder: &mut wgpu::CommandEncoder, frame: &BodyFrame) {
        use wgpu::util::DeviceExt;
        if !frame.runs && frame.dirty_words.is_empty() {
            return;
        }
        let reach = crate::tiling::rock_reach(&self.params);
        let tiling = self.bricks.uniforms;
        let near_static = self.rock_near_static.get_or_insert_with(|| self.solid.bricks_near(&tiling, reach));
        let mut near = near_static.clone();
        let g = tiling.grid.map(|c| c as i32);
        for s in frame.steps.iter().filter(|s| !s.mask_extent.contains(&0)) {
            let r = reach as i32;
            let lo = [0, 1, 2].map(|a| ((s.mask_lo[a] - r).max(0) / tiling.edge as i32).min(g[a] - 1));
            let hi = [0, 1, 2].map(|a| ((s.mask_lo[a] + s.mask_extent[a] as i32 - 1 + r) / tiling.edge as i32).min(g[a] - 1));
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for x in lo[0]..=hi[0] {
                        near[(x + g[0] * (y + g[1] * z)) as usize] = 1;
                    }
                }
            }
        }
        // Without rock or any body voxel the solid holds no words: the changed ones are zeros.
        // Borrowed, not copied: only the changed range goes into the staging buffer.
        let zeros;
        let words = if frame.solid.is_empty() {
            zeros = vec![0; frame.dirty_words.len()];
            &zeros[..]
        } else {
            &frame.solid.words()[frame.dirty_words.clone()]
        };
        let mut bytes: Vec<u8> = Vec::new();
        let mut part = |b: &[u8]| {
            let at = bytes.len() as u64;
            bytes.extend_from_slice(b);
            (at, b.len() as u64)
        };
        let header = part(bytemuck::bytes_of(&frame.header));
        let steps = part(bytemuck::cast_slice(&frame.steps));
        let masks = part(bytemuck::cast_slice(&frame.masks));
        let near_at = part(bytemuck::cast_slice(&near));
        let solid_at = part(bytemuck::cast_slice(words));
        let staging = self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some("loam.body.frame"), contents: &bytes, usage: wgpu::BufferUsages::COPY_SRC });
        let mut copy = |(from, size): (u64, u64), to: &wgpu::Buffer, offset: u64| {
            if size > 0 {
                encoder.copy_buffer_to_buffer(&staging, from, to, offset, size);
            }
        };
        if let Some(gpu) = &self.gpu_bodies {
            copy(header, &gpu.header, 0);
            copy(steps, &gpu.steps, 0);
            copy(masks, &gpu.masks, 0);
        }
        copy(near_at, self.bricks.rock_near_buffer(), 0);
        copy(solid_at, self.bricks.solid_buffer(), frame.dirty_words.start as u64 * 4);
    }

    /// The newest forces that have reached the host, without waiting: each step's forces are
    /// copied into a free one of a few readback buffers, mapped here once the step was
    /// submitted. Call it after submitting steps (a step recorded but not submitted is not
    /// read); None when no new step's forces have arrived. A step that found no free buffer is
    /// not read back.
    pub fn poll_body_forces(&mut self, device: &wgpu::Device) -> Option<StepForces> {
        let dt = self.params.dt;
        let gpu = self.gpu_bodies.as_mut()?;
        for slot in gpu.readback.iter_mut().filter(|r| r.holds.is_some() && !r.mapping) {
            let ready = slot.ready.clone();
            slot.buffer.map_async(wgpu::MapMode::Read, .., move |r| ready.store(r.is_ok(), Ordering::Release));
            slot.mapping = true;
        }
        let _ = device.poll(wgpu::PollType::Poll);
        let mut newest: Option<StepForces> = None;
        for slot in gpu.readback.iter_mut().filter(|r| r.mapping && r.ready.load(Ordering::Acquire)) {
            let (step, bodies) = slot.holds.take().expect("a mapped slot holds a step");
            let forces = slot.buffer.get_mapped_range(..).ok().map(|range| {
                let words: Vec<u32> = bytemuck::pod_collect_to_vec(&range);
                bodies.iter().enumerate().map(|(j, b)| body_force(&words[j * FORCE_WORDS..], b, dt)).collect::<Vec<_>>()
            });
            slot.buffer.unmap();
            slot.mapping = false;
            slot.ready.store(false, Ordering::Release);
            if let Some(forces) = forces {
                if newest.as_ref().is_none_or(|n| n.step < step) {
                    newest = Some(StepForces { step, bodies: forces });
                }
            }
        }
        newest
    }

    /// The forces of the last step recorded, waiting for the GPU (for tests and tools; a host
    /// in a frame loop polls with [`World::poll_body_forces`]). Submits what it needs itself.
    pub fn read_body_forces(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<StepForces> {
        let step = self.steps;
        let Some(gpu) = &self.gpu_bodies else {
            return Ok(StepForces { step, bodies: Vec::new() });
        };
        let size = (gpu.count * FORCE_WORDS * 4) as u64;
        let staging = storage(device, "loam.body.forces.read", size, wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.body.forces.read") });
        encoder.copy_buffer_to_buffer(&gpu.forces, 0, &staging, 0, size);
        queue.submit([encoder.finish()]);
        let bytes = crate::gpu::resources::map_and_read(device, &staging)?;
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes[..size as usize]);
        let poses = self.last_body_poses.as_ref().ok_or_else(|| Error::OutOfRange("no step with bodies has run yet".into()))?;
        let bodies = poses.iter().enumerate().map(|(j, b)| body_force(&words[j * FORCE_WORDS..], b, self.params.dt)).collect();
        Ok(StepForces { step, bodies })
    }
}
