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

mod frame;

pub(crate) use frame::{BodyFrame, BodyHeader, BodyStep, Bodies};

use glam::{Quat, Vec3};

use crate::units::{MASS_ONE, VEL_ONE};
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
