//! Bodies: kinematic boxes, spheres and capsules that move through the sand.
//!
//! The host gives each body a pose and a linear and angular velocity ([`Body`]); a world moves
//! it by its velocity every step. Each step the body's voxels (the voxels whose centre lies
//! inside it) are rock to every kernel, so sand locks against it, rests on it and slides off
//! it; around that, three kernels (`shaders/body.wgsl`, CPU port `cpu/body.rs`):
//! - `body_push`, at the start of a step: sand in a voxel the body now covers moves to the first
//!   voxel out of the body along the body's surface velocity there, else horizontally outward
//!   from its centre, else up, else along the other axes, and from there up through full sand to
//!   the first voxel with room (the surface by the body; where no way leads to room, the first
//!   free voxel takes it over capacity), and takes the body's surface velocity;
//! - `body_settle`: each voxel adds what was pushed into it (mass exact; velocity the
//!   density-weighted mean);
//! - `body_contact`, at the end of a step: sand touching the body loses its velocity into the
//!   body relative to the body's surface, and Coulomb friction (μ = tan of the angle of repose,
//!   at most 1) takes its sliding relative speed, up to μ times the normal speed it lost.
//!
//! Every change of momentum is summed per body in exact 64-bit integers (two u32 atomics each,
//! on the GPU): the force and torque the sand exerts on the body ([`BodyForce`]).
//!
//! A body's surface may move at most one voxel a step ([`Body::held`]): a faster body has its
//! velocities scaled down to that, so it never passes through sand without pushing it.
//!
//! All of this file is host code shared by the GPU world and the CPU reference, so the voxels a
//! body covers and the integers its kernels read are the same bits for both.

use glam::{Quat, Vec3};

use crate::solid::Solid;
use crate::units::{speed_to_units, MASS_ONE, VEL_ONE};
use crate::{Error, Result};

/// Most bodies a world holds.
pub const MAX_BODIES: usize = 8;
/// Largest radius of a body's bounding sphere, voxels.
pub const MAX_BODY_RADIUS: f32 = 32.0;
/// Words of one body's force sums: force x, y, z then torque x, y, z, each 64-bit (lo, hi).
pub const FORCE_WORDS: usize = 12;
/// Words per voxel of the push's accumulators: [mass, momentum x lo, hi, y lo, hi, z lo, hi,
/// pushed out] (`body_acc` in body.wgsl).
pub const BODY_ACC_WORDS: usize = 8;

/// The shape of a body, in its own frame (centred on its centre; a capsule's axis is y).
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum BodyShape {
    /// A box of these half extents.
    Box {
        /// Half its size along its own x, y, z.
        half_extents: [f32; 3],
    },
    /// A sphere.
    Sphere {
        /// Its radius.
        radius: f32,
    },
    /// A capsule along its own y axis: a segment of half length `half_height`, swept by a
    /// sphere of `radius`.
    Capsule {
        /// Its radius.
        radius: f32,
        /// Half the length of its axis segment.
        half_height: f32,
    },
}

impl BodyShape {
    /// The kind's name: "box", "sphere" or "capsule".
    pub fn kind(&self) -> &'static str {
        match self {
            BodyShape::Box { .. } => "box",
            BodyShape::Sphere { .. } => "sphere",
            BodyShape::Capsule { .. } => "capsule",
        }
    }

    /// The radius of the smallest sphere about the centre that holds the shape.
    pub fn bound_radius(&self) -> f32 {
        match *self {
            BodyShape::Box { half_extents: h } => Vec3::from(h).length(),
            BodyShape::Sphere { radius } => radius,
            BodyShape::Capsule { radius, half_height } => radius + half_height,
        }
    }

    /// Whether point `p` of the body's own frame lies inside it.
    pub fn contains_local(&self, p: Vec3) -> bool {
        match *self {
            BodyShape::Box { half_extents: h } => p.abs().cmple(Vec3::from(h)).all(),
            BodyShape::Sphere { radius } => p.length_squared() <= radius * radius,
            BodyShape::Capsule { radius, half_height } => {
                let q = Vec3::new(p.x, p.y - p.y.clamp(-half_height, half_height), p.z);
                q.length_squared() <= radius * radius
            }
        }
    }
}

/// A kinematic body: where it is and how it moves (voxels, voxels per second, radians per
/// second; its rotation as a unit quaternion [x, y, z, w]).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Body {
    /// Its shape.
    pub shape: BodyShape,
    /// Its centre, in voxel units (voxel i spans i..i + 1).
    pub centre: [f32; 3],
    /// Its rotation, [x, y, z, w] (normalised when set).
    pub rotation: [f32; 4],
    /// Velocity of its centre.
    pub velocity: [f32; 3],
    /// Angular velocity about its centre, radians per second, in the world frame.
    pub angular_velocity: [f32; 3],
}

impl Body {
    /// A body of `shape` at `centre`, unrotated and at rest.
    pub fn new(shape: BodyShape, centre: [f32; 3]) -> Self {
        Self { shape, centre, rotation: [0.0, 0.0, 0.0, 1.0], velocity: [0.0; 3], angular_velocity: [0.0; 3] }
    }

    /// The same body moving at `velocity`.
    pub fn moving(self, velocity: [f32; 3]) -> Self {
        Self { velocity, ..self }
    }

    /// Fails on a non-finite or non-positive size, a bounding radius over
    /// [`MAX_BODY_RADIUS`], a non-finite pose or velocity, a zero rotation or a centre outside
    /// a `size` grid.
    pub fn check(&self, size: [u32; 3]) -> Result<()> {
        let sizes: Vec<f32> = match self.shape {
            BodyShape::Box { half_extents } => half_extents.to_vec(),
            BodyShape::Sphere { radius } => vec![radius],
            BodyShape::Capsule { radius, half_height } => vec![radius, half_height + 1.0],
        };
        let kind = self.shape.kind();
        if sizes.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(Error::OutOfRange(format!("a {kind} body's size must be finite and above 0 (got {:?})", self.shape)));
        }
        if self.shape.bound_radius() > MAX_BODY_RADIUS {
            return Err(Error::OutOfRange(format!("a {kind} body must fit in a sphere of radius {MAX_BODY_RADIUS} voxels (its radius is {})", self.shape.bound_radius())));
        }
        let all = self.centre.iter().chain(&self.rotation).chain(&self.velocity).chain(&self.angular_velocity);
        if all.clone().any(|c| !c.is_finite()) {
            return Err(Error::OutOfRange(format!("a {kind} body's pose and velocity must be finite")));
        }
        if Quat::from_array(self.rotation).length_squared() < 1e-12 {
            return Err(Error::OutOfRange(format!("a {kind} body's rotation must not be zero")));
        }
        if (0..3).any(|a| !(0.0..size[a] as f32).contains(&self.centre[a])) {
            return Err(Error::OutOfRange(format!("a {kind} body's centre {:?} is outside the {size:?} grid", self.centre)));
        }
        Ok(())
    }

    fn quat(&self) -> Quat {
        Quat::from_array(self.rotation).normalize()
    }

    /// The fastest its surface moves: |v| + |ω| × its bounding radius, voxels per second.
    pub fn surface_speed(&self) -> f32 {
        Vec3::from(self.velocity).length() + Vec3::from(self.angular_velocity).length() * self.shape.bound_radius()
    }

    /// The body with its velocities scaled down, where needed, so that no point of its surface
    /// moves more than one voxel in a step of `dt` seconds: the fastest a step resolves (sand
    /// ahead of a faster body would be skipped over rather than pushed).
    pub fn held(&self, dt: f32) -> Self {
        let s = self.surface_speed() * dt;
        if s <= 1.0 {
            return *self;
        }
        let k = 1.0 / s;
        Self { velocity: self.velocity.map(|c| c * k), angular_velocity: self.angular_velocity.map(|c| c * k), ..*self }
    }

    /// The body one step of `dt` later: its centre moved by its velocity, its rotation turned by
    /// its angular velocity.
    pub fn advanced(&self, dt: f32) -> Self {
        let c = Vec3::from(self.centre) + Vec3::from(self.velocity) * dt;
        let turn = Quat::from_scaled_axis(Vec3::from(self.angular_velocity) * dt);
        Self { centre: c.to_array(), rotation: (turn * self.quat()).normalize().to_array(), ..*self }
    }

    /// Whether the point `p` (voxel units) lies inside the body.
    pub fn contains(&self, p: [f32; 3]) -> bool {
        let local = self.quat().conjugate() * (Vec3::from(p) - Vec3::from(self.centre));
        self.shape.contains_local(local)
    }

    /// The velocity of the body's material at point `p`: v + ω × (p − centre).
    pub fn surface_velocity(&self, p: [f32; 3]) -> [f32; 3] {
        (Vec3::from(self.velocity) + Vec3::from(self.angular_velocity).cross(Vec3::from(p) - Vec3::from(self.centre))).to_array()
    }
}

/// The force and torque the sand exerted on a body over one step: voxel-mass units (one
/// voxel's capacity of sand) × voxels per second², the torque about the body's centre
/// (× voxels). Minus the sand's change of momentum from the body, divided by dt.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct BodyForce {
    /// Force on the body.
    pub force: [f64; 3],
    /// Torque on the body about its centre.
    pub torque: [f64; 3],
}

/// The forces of one step: which step (counted from the world's creation, 1 for the first) and
/// one entry per body, in the order they were set.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepForces {
    /// The step they were exerted in.
    pub step: u64,
    /// Per body.
    pub bodies: Vec<BodyForce>,
}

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

/// The friction coefficient of the body contact for `params`: tan of the angle of repose, at
/// most 1, as a FRAC_ONE fraction.
pub(crate) fn friction(params: &crate::SimParams) -> u32 {
    let tan = (params.repose as f64).to_radians().tan().clamp(0.0, 1.0);
    (tan * crate::units::FRAC_ONE as f64).round() as u32
}

/// The force and torque of exact sums `w` (FORCE_WORDS words, as the kernels leave them) on
/// `body` over a step of `dt`.
pub(crate) fn body_force(w: &[u32], body: &Body, dt: f32) -> BodyForce {
    let wide = |i: usize| (w[2 * i] as u64 | (w[2 * i + 1] as u64) << 32) as i64;
    let scale = -1.0 / (MASS_ONE as f64 * VEL_ONE as f64 * dt as f64);
    let dp = [0, 1, 2].map(|a| wide(a) as f64);
    // The kernels' arms are twice (voxel centre − floor(centre)): shift to the true centre.
    let arm = [0, 1, 2].map(|a| body.centre[a].floor() as f64 - body.centre[a] as f64);
    let shift = [arm[1] * dp[2] - arm[2] * dp[1], arm[2] * dp[0] - arm[0] * dp[2], arm[0] * dp[1] - arm[1] * dp[0]];
    BodyForce {
        force: dp.map(|c| c * scale),
        torque: [0, 1, 2].map(|a| (wide(3 + a) as f64 / 2.0 + shift[a]) * scale),
    }
}
