//! Shapes a scene or a host fills with sand ([`crate::State::fill`]) or makes rock
//! ([`crate::State::add_rock`]): a voxel belongs to a shape when its centre (integer
//! coordinates) lies inside. y is up; the round shapes stand on the y axis.

use crate::{Error, Result};

/// A region of the grid, in voxel coordinates. Sizes are in voxels; `wall` > 0 makes a round
/// shape its wall only, that thick, outside its radius.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A ball.
    Sphere {
        /// Its centre.
        centre: [f32; 3],
        /// Its radius.
        radius: f32,
    },
    /// A box, `min..=max` per axis.
    Box {
        /// The lowest corner.
        min: [f32; 3],
        /// The highest corner (inclusive).
        max: [f32; 3],
    },
    /// An upright cylinder, or with `wall` > 0 its wall only (a tube open at both ends).
    Cylinder {
        /// The centre of its bottom face.
        centre: [f32; 3],
        /// Its radius (the tube's inner face).
        radius: f32,
        /// Its height.
        height: f32,
        /// The tube's wall thickness; 0 for a solid cylinder.
        wall: f32,
    },
    /// A box with an upright round hole through it (an orifice plate).
    Plate {
        /// The lowest corner.
        min: [f32; 3],
        /// The highest corner (inclusive).
        max: [f32; 3],
        /// The hole's axis, (x, z).
        hole_centre: [f32; 2],
        /// The hole's radius.
        hole_radius: f32,
    },
    /// An upright truncated cone (a funnel): its wall with `wall` > 0, else the solid cone
    /// (what fills a funnel). The radii are the wall's inner face.
    Hopper {
        /// The centre of its bottom face.
        centre: [f32; 3],
        /// The radius at the bottom.
        bottom_radius: f32,
        /// The radius at the top, `height` voxels higher.
        top_radius: f32,
        /// Its height.
        height: f32,
        /// The wall's thickness; 0 for the solid cone.
        wall: f32,
    },
}

impl Shape {
    /// The shape's name in a scene file.
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Sphere { .. } => "sphere",
            Shape::Box { .. } => "box",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Plate { .. } => "plate",
            Shape::Hopper { .. } => "hopper",
        }
    }

    /// Fails on a non-finite value or a negative size.
    pub fn check(&self) -> Result<()> {
        let values: Vec<f32> = match self {
            Shape::Sphere { centre, radius } => [&centre[..], &[*radius]].concat(),
            Shape::Box { min, max } => [&min[..], &max[..]].concat(),
            Shape::Cylinder { centre, radius, height, wall } => [&centre[..], &[*radius, *height, *wall]].concat(),
            Shape::Plate { min, max, hole_centre, hole_radius } => [&min[..], &max[..], &hole_centre[..], &[*hole_radius]].concat(),
            Shape::Hopper { centre, bottom_radius, top_radius, height, wall } => [&centre[..], &[*bottom_radius, *top_radius, *height, *wall]].concat(),
        };
        if values.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite(format!("{} parameters", self.kind())));
        }
        let sizes: Vec<f32> = match self {
            Shape::Sphere { radius, .. } => vec![*radius],
            Shape::Box { .. } => vec![],
            Shape::Cylinder { radius, height, wall, .. } => vec![*radius, *height, *wall],
            Shape::Plate { hole_radius, .. } => vec![*hole_radius],
            Shape::Hopper { bottom_radius, top_radius, height, wall, .. } => vec![*bottom_radius, *top_radius, *height, *wall],
        };
        if sizes.iter().any(|&v| v < 0.0) {
            return Err(Error::OutOfRange(format!("{} sizes must not be negative", self.kind())));
        }
        Ok(())
    }

    /// Whether point `p` lies inside.
    pub fn contains(&self, p: [f32; 3]) -> bool {
        let radial = |c: [f32; 2]| ((p[0] - c[0]).powi(2) + (p[2] - c[1]).powi(2)).sqrt();
        match *self {
            Shape::Sphere { centre, radius } => (0..3).map(|a| (p[a] - centre[a]).powi(2)).sum::<f32>() <= radius * radius,
            Shape::Box { min, max } => (0..3).all(|a| p[a] >= min[a] && p[a] <= max[a]),
            Shape::Cylinder { centre, radius, height, wall } => {
                let r = radial([centre[0], centre[2]]);
                let level = p[1] >= centre[1] && p[1] <= centre[1] + height;
                level && if wall > 0.0 { r > radius && r <= radius + wall } else { r <= radius }
            }
            Shape::Plate { min, max, hole_centre, hole_radius } => {
                (0..3).all(|a| p[a] >= min[a] && p[a] <= max[a]) && radial(hole_centre) > hole_radius
            }
            Shape::Hopper { centre, bottom_radius, top_radius, height, wall } => {
                if p[1] < centre[1] || p[1] > centre[1] + height {
                    return false;
                }
                let t = if height > 0.0 { (p[1] - centre[1]) / height } else { 0.0 };
                let inner = bottom_radius + (top_radius - bottom_radius) * t;
                let r = radial([centre[0], centre[2]]);
                if wall > 0.0 {
                    r > inner && r <= inner + wall
                } else {
                    r <= inner
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_hold_what_they_say() {
        let tube = Shape::Cylinder { centre: [5.0, 0.0, 5.0], radius: 3.0, height: 4.0, wall: 1.5 };
        assert!(tube.contains([9.0, 2.0, 5.0]) && !tube.contains([5.0, 2.0, 5.0]) && !tube.contains([9.0, 5.0, 5.0]));
        let plate = Shape::Plate { min: [0.0, 2.0, 0.0], max: [10.0, 3.0, 10.0], hole_centre: [5.0, 5.0], hole_radius: 2.0 };
        assert!(plate.contains([0.0, 2.0, 0.0]) && !plate.contains([5.0, 2.0, 6.0]) && !plate.contains([0.0, 4.0, 0.0]));
        let funnel = Shape::Hopper { centre: [8.0, 4.0, 8.0], bottom_radius: 2.0, top_radius: 6.0, height: 8.0, wall: 2.0 };
        assert!(funnel.contains([11.0, 4.0, 8.0]) && !funnel.contains([9.0, 4.0, 8.0]) && funnel.contains([15.0, 12.0, 8.0]));
        let fill = Shape::Hopper { centre: [8.0, 4.0, 8.0], bottom_radius: 2.0, top_radius: 6.0, height: 8.0, wall: 0.0 };
        assert!(fill.contains([9.0, 4.0, 8.0]) && !fill.contains([11.0, 4.0, 8.0]));
        assert!(Shape::Sphere { centre: [0.0; 3], radius: f32::NAN }.check().is_err());
        assert!(Shape::Cylinder { centre: [0.0; 3], radius: -1.0, height: 1.0, wall: 0.0 }.check().is_err());
    }
}
