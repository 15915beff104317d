//! An orbit camera around a target point, in voxel units (y up).

use glam::{Mat4, Vec2, Vec3};

/// A camera on a sphere around `target`: `yaw` turns around the vertical axis, `pitch` lifts it
/// above the horizon, `distance` is the sphere's radius. Angles in radians.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct OrbitCamera {
    /// Rotation around +y, radians; 0 looks along -z (the camera sits on +z of the target).
    pub yaw: f32,
    /// Elevation above the horizon, radians, kept within (-89°, 89°).
    pub pitch: f32,
    /// Distance from the target, voxels.
    pub distance: f32,
    /// The point looked at.
    pub target: Vec3,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Lens shift in normalised device coordinates (a viewport spans 2): moves the picture's
    /// centre, e.g. right of a side panel drawn over the frame. Zero by default.
    pub shift: Vec2,
}

/// Largest |pitch| the camera accepts, radians (just under 90°, so the view never flips).
pub const MAX_PITCH: f32 = 89.0 * std::f32::consts::PI / 180.0;

impl OrbitCamera {
    /// A framing of a grid of `size` voxels: looking at the lower middle of the domain from
    /// 35° to the side and 28° above, far enough that the whole domain fits a 45° field of view.
    pub fn framing(size: [u32; 3]) -> Self {
        let s = Vec3::new(size[0] as f32, size[1] as f32, size[2] as f32);
        let target = Vec3::new(s.x * 0.5 - 0.5, s.y * 0.3 - 0.5, s.z * 0.5 - 0.5);
        let fov_y = 45f32.to_radians();
        let radius = 0.5 * s.length();
        let distance = radius / (fov_y * 0.5).sin() * 1.05;
        Self { yaw: 35f32.to_radians(), pitch: 28f32.to_radians(), distance, target, fov_y, shift: Vec2::ZERO }
    }

    /// Camera position.
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + self.distance * Vec3::new(sy * cp, sp, cy * cp)
    }

    /// Near and far planes for the current distance.
    pub fn clip_planes(&self) -> (f32, f32) {
        let near = (self.distance * 0.01).max(0.05);
        (near, self.distance * 8.0 + 100.0)
    }

    /// World-to-view matrix.
    pub fn view(&self) -> Mat4 {
        Mat4::look_at_rh(self.eye(), self.target, Vec3::Y)
    }

    /// View-to-clip matrix for an aspect ratio width/height (wgpu depth range 0..1).
    pub fn projection(&self, aspect: f32) -> Mat4 {
        let (near, far) = self.clip_planes();
        Mat4::from_translation(self.shift.extend(0.0)) * Mat4::perspective_rh(self.fov_y, aspect.max(1e-3), near, far)
    }

    /// World-to-clip matrix.
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// Turns the camera by `d_yaw` and `d_pitch` radians (pitch clamped).
    pub fn orbit(&mut self, d_yaw: f32, d_pitch: f32) {
        self.yaw = (self.yaw + d_yaw).rem_euclid(std::f32::consts::TAU);
        self.pitch = (self.pitch + d_pitch).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// Multiplies the distance by `factor`, kept within [1, 10000] voxels.
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance * factor).clamp(1.0, 10_000.0);
        }
    }

    /// The ray through pixel `(x, y)` of a `width` x `height` viewport (y down, pixel centres at
    /// +0.5): origin on the near plane and unit direction.
    pub fn ray(&self, x: f32, y: f32, width: f32, height: f32) -> (Vec3, Vec3) {
        let ndc_x = 2.0 * x / width.max(1.0) - 1.0;
        let ndc_y = 1.0 - 2.0 * y / height.max(1.0);
        let inv = self.view_proj(width / height.max(1.0)).inverse();
        let near = inv.project_point3(Vec3::new(ndc_x, ndc_y, 0.0));
        let far = inv.project_point3(Vec3::new(ndc_x, ndc_y, 1.0));
        (near, (far - near).normalize())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn framing_keeps_the_whole_domain_in_view() {
        let cam = OrbitCamera::framing([64, 64, 64]);
        let vp = cam.view_proj(16.0 / 10.0);
        for c in 0..8u32 {
            let p = Vec3::new(
                if c & 1 == 1 { 63.5 } else { -0.5 },
                if c & 2 == 2 { 63.5 } else { -0.5 },
                if c & 4 == 4 { 63.5 } else { -0.5 },
            );
            let clip = vp * p.extend(1.0);
            let ndc = clip.truncate() / clip.w;
            assert!(clip.w > 0.0, "corner {p} behind the camera");
            assert!(ndc.x.abs() <= 1.0 && ndc.y.abs() <= 1.0, "corner {p} off screen at {ndc}");
            assert!((0.0..=1.0).contains(&ndc.z), "corner {p} clipped in depth ({})", ndc.z);
        }
    }

    #[test]
    fn centre_ray_hits_the_target_and_pitch_is_clamped() {
        let mut cam = OrbitCamera::framing([32, 16, 32]);
        let (o, d) = cam.ray(50.0, 40.0, 100.0, 80.0);
        let to_target = (cam.target - o).normalize();
        assert!(d.dot(to_target) > 0.9999, "{d} vs {to_target}");
        cam.orbit(0.0, 10.0);
        assert!((cam.pitch - MAX_PITCH).abs() < 1e-6);
        cam.zoom(1e-9);
        assert_eq!(cam.distance, 1.0);
        cam.zoom(f32::NAN);
        assert_eq!(cam.distance, 1.0);
        // A lens shift moves the target's pixel, and the ray through that pixel still hits it.
        cam.shift = glam::Vec2::new(0.25, 0.0);
        let ndc = cam.view_proj(1.25).project_point3(cam.target);
        assert!((ndc.x - 0.25).abs() < 1e-4 && ndc.y.abs() < 1e-4, "{ndc}");
        let (o, d) = cam.ray(62.5, 40.0, 100.0, 80.0);
        assert!(d.dot((cam.target - o).normalize()) > 0.9999);
    }
}
