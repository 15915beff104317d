//! The Body tool's grip: a ball (or, with Shift, a box) body that the held button pulls toward
//! the soil under the cursor, and that drops when let go, falling until it rests pressed into
//! the sand. The world moves a body by its velocity each step, so the grip only steers: between
//! batches it sets the velocity that brings the body to its target (the world holds any body to
//! a voxel a step, [`loam_core::Body::held`]).

use glam::Vec3;
use loam_core::{Body, BodyShape};

/// Seconds in which a dragged body would close the distance to its target.
const LEAD: f32 = 0.2;
/// Fastest a dragged body moves, voxels/s.
const MAX_DRAG: f32 = 30.0;
/// How deep a dropped body settles into the sand, in radii below the surface's height.
const SINK: f32 = 0.35;

/// The body the Body tool holds or dropped.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Grip {
    /// Its shape.
    pub shape: BodyShape,
    /// Held by the button (dragged) or let go (falling, then at rest).
    pub held: bool,
}

impl Grip {
    /// A ball of `radius`, or a box as wide, half as high and a third as deep.
    pub fn new(radius: f32, boxed: bool) -> Self {
        let r = radius.clamp(2.0, 10.0);
        let shape = if boxed { BodyShape::Box { half_extents: [r, r * 0.5, r / 3.0] } } else { BodyShape::Sphere { radius: r } };
        Self { shape, held: true }
    }

    fn half_height(&self) -> f32 {
        match self.shape {
            BodyShape::Box { half_extents } => half_extents[1],
            BodyShape::Sphere { radius } => radius,
            BodyShape::Capsule { radius, half_height } => radius + half_height,
        }
    }

    /// The body as it starts at the soil point `hit`: its bottom a little into the sand.
    pub fn place(&self, hit: Vec3, size: [u32; 3]) -> Body {
        Body::new(self.shape, clamp_inside(hit + Vec3::Y * self.half_height() * (1.0 - SINK), size).to_array())
    }

    /// `body` (the grip's, as the world moved it) with the velocity for the next `ahead`
    /// seconds: toward the cursor's soil point `hit` while held; while let go, falling under
    /// `gravity` until its bottom is `SINK` radii into the sand at `surface` (the soil's height
    /// under it), then still.
    pub fn steer(&self, body: &Body, hit: Option<Vec3>, surface: Option<f32>, ahead: f32, gravity: f32, size: [u32; 3]) -> Body {
        let c = Vec3::from(body.centre);
        let v = if self.held {
            match hit {
                Some(h) => {
                    let target = clamp_inside(h + Vec3::Y * self.half_height() * (1.0 - SINK), size);
                    ((target - c) / LEAD).clamp_length_max(MAX_DRAG)
                }
                None => Vec3::ZERO,
            }
        } else {
            let rest = surface.unwrap_or(0.0) + self.half_height() * (1.0 - SINK);
            if c.y <= rest {
                Vec3::ZERO
            } else {
                let vy = (body.velocity[1] - gravity * ahead).max(-(c.y - rest) / ahead.max(1e-3));
                Vec3::new(0.0, vy, 0.0)
            }
        };
        Body { velocity: v.to_array(), angular_velocity: [0.0; 3], ..*body }
    }
}

/// `p` kept inside a grid of `size`, half a voxel from its faces.
fn clamp_inside(p: Vec3, size: [u32; 3]) -> Vec3 {
    p.clamp(Vec3::splat(0.5), Vec3::new(size[0] as f32, size[1] as f32, size[2] as f32) - 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_body_follows_the_cursor_and_a_dropped_one_comes_to_rest() {
        let size = [32, 32, 32];
        let grip = Grip::new(3.0, false);
        let body = grip.place(Vec3::new(10.0, 4.0, 10.0), size);
        assert!((body.centre[1] - (4.0 + 3.0 * 0.65)).abs() < 1e-5);
        let pulled = grip.steer(&body, Some(Vec3::new(20.0, 4.0, 10.0)), None, 0.1, 9.81, size);
        assert!(pulled.velocity[0] > 0.0 && pulled.velocity[0] <= MAX_DRAG && pulled.velocity[1].abs() < 1e-4);
        let still = grip.steer(&body, None, None, 0.1, 9.81, size);
        assert_eq!(still.velocity, [0.0; 3], "no cursor over the soil: it stops");
        let dropped = Grip { held: false, ..grip };
        let high = Body { centre: [10.0, 20.0, 10.0], ..body };
        let falling = dropped.steer(&high, None, Some(4.0), 0.1, 9.81, size);
        assert!(falling.velocity[1] < 0.0);
        let resting = dropped.steer(&body, None, Some(4.0), 0.1, 9.81, size);
        assert_eq!(resting.velocity, [0.0; 3], "in its dent it stays");
        // It never overshoots its resting height within a step.
        let near = Body { centre: [10.0, 6.2, 10.0], velocity: [0.0, -50.0, 0.0], ..body };
        let v = dropped.steer(&near, None, Some(4.0), 0.1, 9.81, size).velocity[1];
        assert!(6.2 + v * 0.1 >= 4.0 + 3.0 * 0.65 - 1e-4, "{v}");
        assert!(matches!(Grip::new(50.0, true).shape, BodyShape::Box { half_extents } if half_extents[0] == 10.0));
    }
}
