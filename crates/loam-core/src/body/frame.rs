//! Each step's bodies as the kernels read them, built on the host and shared by the GPU world
//! and the CPU reference: the voxels each body covers, their masks and boxes, the surface
//! velocities as integer linear fields, and the solid with the bodies in it ([`BodyFrame`]),
//! from the bodies between steps ([`Bodies`]).

use glam::Vec3;

use super::{Body, MAX_BODIES};
use crate::solid::Solid;
use crate::units::{speed_to_units, VEL_ONE};
use crate::{Error, Result};

/// A box of voxels: first voxel and extent per axis (extent 0: empty).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct VoxelBox {
    pub lo: [i32; 3],
    pub extent: [u32; 3],
}

impl VoxelBox {
    pub fn is_empty(&self) -> bool {
        self.extent.contains(&0)
    }

    pub fn hi(&self) -> [i32; 3] {
        [0, 1, 2].map(|a| self.lo[a] + self.extent[a] as i32)
    }

    pub fn union(&self, o: &VoxelBox) -> VoxelBox {
        if self.is_empty() {
            return *o;
        }
        if o.is_empty() {
            return *self;
        }
        let lo = [0, 1, 2].map(|a| self.lo[a].min(o.lo[a]));
        let hi = [0, 1, 2].map(|a| self.hi()[a].max(o.hi()[a]));
        VoxelBox { lo, extent: [0, 1, 2].map(|a| (hi[a] - lo[a]) as u32) }
    }

    /// Grown by `by` voxels on every side, clipped to a `size` grid.
    pub fn grown(&self, by: i32, size: [u32; 3]) -> VoxelBox {
        if self.is_empty() {
            return *self;
        }
        let lo = [0, 1, 2].map(|a| (self.lo[a] - by).max(0));
        let hi = [0, 1, 2].map(|a| (self.hi()[a] + by).min(size[a] as i32));
        VoxelBox { lo, extent: [0, 1, 2].map(|a| (hi[a] - lo[a]).max(0) as u32) }
    }

    pub fn volume(&self) -> usize {
        self.extent.iter().map(|&e| e as usize).product()
    }

    /// Index of `p` (inside) in the box, x fastest.
    pub fn local(&self, p: [i32; 3]) -> usize {
        let q = [0, 1, 2].map(|a| (p[a] - self.lo[a]) as usize);
        q[0] + self.extent[0] as usize * (q[1] + self.extent[1] as usize * q[2])
    }
}

/// One body as the kernels read it (`BodyStep` in body.wgsl): its voxels' box and mask, the box
/// its step works on, and its surface velocity as an integer linear field.
#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct BodyStep {
    /// First voxel of the box of the body's voxels.
    pub mask_lo: [i32; 3],
    /// Where its mask starts in the masks (one u32 per voxel of the box, x fastest).
    pub mask_offset: u32,
    /// The box's extent.
    pub mask_extent: [u32; 3],
    /// Where its accumulators start (voxels of its work box, BODY_ACC_WORDS words each).
    pub acc_offset: u32,
    /// First voxel of its work box: its voxels' box now and the last step's, grown by one.
    pub work_lo: [i32; 3],
    /// 1 when its voxels differ from the last step's: its push runs and it wakes its box.
    pub moved: u32,
    /// The work box's extent.
    pub work_extent: [u32; 3],
    /// 1 when its surface moves: its contact runs.
    pub moving: u32,
    /// Surface velocity (velocity units) at voxel (0, 0, 0)'s centre ...
    pub base: [i32; 3],
    pub _pad0: u32,
    /// ... plus these per voxel along x, y and z (ω× in velocity units per voxel).
    pub per_x: [i32; 3],
    pub _pad1: u32,
    pub per_y: [i32; 3],
    pub _pad2: u32,
    pub per_z: [i32; 3],
    pub _pad3: u32,
    /// Its centre rounded down to a voxel: the origin of the push's outward direction and of
    /// the torque's arms.
    pub centre: [i32; 3],
    pub _pad4: u32,
}

/// The header of a step's bodies (`BodyHeader` in body.wgsl).
#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct BodyHeader {
    /// Bodies this step.
    pub count: u32,
    /// Workgroups along z of each body's slice of a dispatch.
    pub groups_z: u32,
    /// Coulomb friction coefficient, FRAC_ONE = 1.
    pub friction: u32,
    pub _pad: u32,
}

/// What one step's body kernels read, built on the host.
#[derive(Clone, Debug)]
pub(crate) struct BodyFrame {
    pub header: BodyHeader,
    pub steps: Vec<BodyStep>,
    pub masks: Vec<u32>,
    /// The rock with the bodies' voxels added: what every kernel of the step treats as solid.
    pub solid: Solid,
    /// Words of `solid` that differ from the last step's may lie only in this range.
    pub dirty_words: std::ops::Range<usize>,
    /// Workgroups of a dispatch over every body's work box.
    pub groups: [u32; 3],
    /// Whether any body's push or contact runs this step.
    pub runs: bool,
    /// The bodies' poses this step (after holding their speed), for the forces' torque.
    pub bodies: Vec<Body>,
}

impl BodyFrame {
    /// Whether a body's voxels changed: its push (and settle) runs.
    pub fn pushes(&self) -> bool {
        self.runs && self.steps.iter().any(|s| s.moved != 0)
    }

    /// Whether a body's surface moves: its contact runs.
    pub fn contacts(&self) -> bool {
        self.runs && self.steps.iter().any(|s| s.moving != 0)
    }
}

/// A world's bodies between steps: their poses for the next step and the voxels of the last,
/// shared by the GPU world and the CPU reference.
#[derive(Clone, Debug, Default)]
pub(crate) struct Bodies {
    pub bodies: Vec<Body>,
    /// The box of each body's voxels in the last step (empty before the first).
    last_boxes: Vec<VoxelBox>,
    /// Each body's voxels in the last step (indices, ascending).
    last_voxels: Vec<Vec<usize>>,
    /// Where bodies replaced by [`Bodies::set`] were: cleared and woken in the next step.
    pending_clear: Option<VoxelBox>,
    /// Accumulator voxels reserved per body: its work box never exceeds this.
    pub capacity: Vec<usize>,
}

/// Side of the cube that holds a body's work box in any step: its bounding sphere's box now and
/// a step ago (a voxel apart at most), grown by one.
fn work_side(body: &Body) -> usize {
    2 * body.shape.bound_radius().ceil() as usize + 6
}

impl Bodies {
    /// New bodies for a `size` grid (checked), replacing any; the next step clears the voxels
    /// the old ones covered. Fails, changing nothing, on a body [`Body::check`] refuses or more
    /// than [`MAX_BODIES`].
    pub fn set(&mut self, size: [u32; 3], bodies: &[Body]) -> Result<()> {
        if bodies.len() > MAX_BODIES {
            return Err(Error::OutOfRange(format!("{} bodies: a world holds at most {MAX_BODIES}", bodies.len())));
        }
        for (i, b) in bodies.iter().enumerate() {
            b.check(size).map_err(|e| match e {
                Error::OutOfRange(m) => Error::OutOfRange(format!("body {}: {m}", i + 1)),
                e => e,
            })?;
        }
        // A body set again near where it was (a host steering it) keeps its last voxels, so its
        // next step pushes and wakes as a moving body's does; one that jumped, or is gone, is
        // cleared and woken where it was.
        let mut old = self.pending_clear.unwrap_or_default();
        let mut last_boxes = vec![VoxelBox::default(); bodies.len()];
        let mut last_voxels = vec![Vec::new(); bodies.len()];
        for j in 0..self.last_boxes.len() {
            let kept = bodies.get(j).zip(self.bodies.get(j)).is_some_and(|(new, was)| {
                new.shape == was.shape && (0..3).all(|a| (new.centre[a] - was.centre[a]).abs() <= 1.0)
            });
            if kept {
                last_boxes[j] = self.last_boxes[j];
                last_voxels[j] = std::mem::take(&mut self.last_voxels[j]);
            } else {
                old = old.union(&self.last_boxes[j]);
            }
        }
        self.bodies = bodies.iter().map(|b| Body { rotation: b.quat().to_array(), ..*b }).collect();
        self.capacity = self.bodies.iter().map(|b| work_side(b).pow(3)).collect();
        self.last_boxes = last_boxes;
        self.last_voxels = last_voxels;
        self.pending_clear = (!old.is_empty()).then_some(old);
        Ok(())
    }

    /// Whether a step has nothing to do for bodies: none now, none to clear.
    pub fn is_idle(&self) -> bool {
        self.bodies.is_empty() && self.pending_clear.is_none()
    }

    /// Where replaced bodies were, to be cleared and woken in the next step.
    pub fn pending_clear(&self) -> Option<VoxelBox> {
        self.pending_clear
    }

    /// Forgets the last step's voxels: the next step writes every body's voxels into the solid
    /// again and pushes (after the world rewrote its solid from the rock alone).
    pub fn invalidate(&mut self) {
        self.last_voxels.iter_mut().for_each(Vec::clear);
        let old = self.last_boxes.iter().fold(self.pending_clear.unwrap_or_default(), |a, b| a.union(b));
        self.pending_clear = (!old.is_empty()).then_some(old);
    }

    /// Builds this step's frame from the bodies' poses (each held to one voxel a step), then
    /// advances them to the next step's.
    pub fn frame(&mut self, rock: &Solid, dt: f32, friction: u32) -> BodyFrame {
        let size = rock.size();
        let mut solid = rock.clone();
        let (mut steps, mut masks) = (Vec::new(), Vec::new());
        let held: Vec<Body> = self.bodies.iter().map(|b| b.held(dt)).collect();
        let mut acc_offset = 0usize;
        let mut dirty = self.pending_clear.take().unwrap_or_default();
        let mut runs = dirty.volume() > 0;
        let index = |p: [i32; 3]| p[0] as usize + size[0] as usize * (p[1] as usize + size[1] as usize * p[2] as usize);
        let mut voxel_sets = Vec::with_capacity(held.len());
        for (j, body) in held.iter().enumerate() {
            let r = body.shape.bound_radius() + 1.0;
            let lo = [0, 1, 2].map(|a| ((body.centre[a] - r).floor() as i32).max(0));
            let hi = [0, 1, 2].map(|a| ((body.centre[a] + r).ceil() as i32).min(size[a] as i32 - 1));
            let (mut voxels, mut bx) = (Vec::new(), VoxelBox::default());
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for x in lo[0]..=hi[0] {
                        let c = [x as f32 + 0.5, y as f32 + 0.5, z as f32 + 0.5];
                        // Rock stays rock; a voxel of two bodies is the first's.
                        if body.contains(c) && !rock.at([x, y, z]) && !held[..j].iter().any(|b| b.contains(c)) {
                            voxels.push(index([x, y, z]));
                            bx = bx.union(&VoxelBox { lo: [x, y, z], extent: [1, 1, 1] });
                        }
                    }
                }
            }
            let mut mask = vec![0u32; bx.volume()];
            for &i in &voxels {
                let p = [0, 1, 2].map(|a| [i % size[0] as usize, (i / size[0] as usize) % size[1] as usize, i / (size[0] as usize * size[1] as usize)][a] as i32);
                mask[bx.local(p)] = 1;
                let _ = solid.set(i, true);
            }
            let last = self.last_boxes.get(j).copied().unwrap_or_default();
            let moved = self.last_voxels.get(j).is_none_or(|l| *l != voxels || l.is_empty());
            let mut work = bx.union(&last).grown(1, size);
            if work.volume() > self.capacity[j] {
                work = bx.grown(1, size);
            }
            if moved {
                dirty = dirty.union(&bx).union(&last);
            }
            let vs0 = body.surface_velocity([0.5, 0.5, 0.5]).map(speed_to_units);
            let w = Vec3::from(body.angular_velocity);
            let per = |e: Vec3| w.cross(e).to_array().map(speed_to_units);
            let moving = body.surface_speed() * VEL_ONE as f32 >= 1.0 && !bx.is_empty();
            runs |= moved || moving;
            steps.push(BodyStep {
                mask_lo: bx.lo,
                mask_offset: masks.len() as u32,
                mask_extent: bx.extent,
                acc_offset: acc_offset as u32,
                work_lo: work.lo,
                moved: u32::from(moved),
                work_extent: work.extent,
                moving: u32::from(moving),
                base: vs0,
                per_x: per(Vec3::X),
                per_y: per(Vec3::Y),
                per_z: per(Vec3::Z),
                centre: body.centre.map(|c| c.floor() as i32),
                ..Default::default()
            });
            masks.extend_from_slice(&mask);
            acc_offset += self.capacity[j];
            self.last_boxes.resize(j + 1, VoxelBox::default());
            self.last_boxes[j] = bx;
            voxel_sets.push(voxels);
        }
        self.last_voxels = voxel_sets;
        let plane = size[0] as usize * size[1] as usize;
        let dirty_words = if dirty.is_empty() { 0..0 } else { (dirty.lo[2] as usize * plane / 32)..(dirty.hi()[2] as usize * plane).div_ceil(32) };
        let side = steps.iter().fold([0u32; 3], |m, s| [0, 1, 2].map(|a| m[a].max(s.work_extent[a])));
        let edge = crate::model::WORKGROUP_EDGE;
        let groups_z = side[2].div_ceil(edge);
        let header = BodyHeader { count: steps.len() as u32, groups_z, friction, _pad: 0 };
        let groups = [side[0].div_ceil(edge), side[1].div_ceil(edge), groups_z * steps.len() as u32];
        let runs = runs && groups.iter().all(|&g| g > 0);
        self.bodies = held.iter().map(|b| b.advanced(dt)).collect();
        BodyFrame { header, steps, masks, solid, dirty_words, groups, runs, bodies: held }
    }
}
