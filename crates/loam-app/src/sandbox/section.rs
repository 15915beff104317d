//! The cross-section: a plane across x, y or z, moved with a slider, that cuts the surfaces away
//! beyond it and shows one layer of voxels on it: the density, the speed, or which bricks are
//! awake (the bricks the last step ran on). The image is made on the host from the mass it
//! already holds (and, for speed, the velocity read back on the figures' refresh).

use loam_core::units::{MASS_ONE, VEL_ONE};
use loam_core::Solid;
use loam_render::Section;

/// Which axis the cross-section is across, or none.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum SectionAxis {
    /// No cross-section.
    #[default]
    Off,
    /// Across x.
    X,
    /// Across y.
    Y,
    /// Across z.
    Z,
}

impl SectionAxis {
    /// All, in the order V steps through them.
    pub const ALL: [SectionAxis; 4] = [SectionAxis::Off, SectionAxis::X, SectionAxis::Y, SectionAxis::Z];

    /// The next one (V): off, x, y, z, off.
    pub fn next(self) -> Self {
        Self::ALL[(self as usize + 1) % Self::ALL.len()]
    }

    /// The axis index, or `None` when off.
    pub fn index(self) -> Option<usize> {
        match self {
            Self::Off => None,
            Self::X => Some(0),
            Self::Y => Some(1),
            Self::Z => Some(2),
        }
    }

    /// The panel's label.
    pub fn name(self) -> &'static str {
        ["off", "x", "y", "z"][self as usize]
    }
}

/// What the cross-section shows on its plane.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum SectionShows {
    /// The density of each voxel (empty voxels are see-through).
    #[default]
    Density,
    /// The speed of each voxel holding sand.
    Speed,
    /// Which bricks the last step ran on (awake) and which slept.
    Awake,
}

impl SectionShows {
    /// All, as the panel offers them.
    pub const ALL: [SectionShows; 3] = [SectionShows::Density, SectionShows::Speed, SectionShows::Awake];

    /// The panel's label.
    pub fn name(self) -> &'static str {
        ["density", "speed", "awake bricks"][self as usize]
    }
}

/// Speed at the top of the speed ramp, voxels per second.
pub const SPEED_SCALE: f32 = 20.0;

/// The plane's layer along `axis` for the slider's fraction `at` (0 the lowest layer, 1 the
/// highest) in a grid of `size`.
pub fn layer(size: [u32; 3], axis: usize, at: f32) -> u32 {
    ((at.clamp(0.0, 1.0) * (size[axis] - 1) as f32).round() as u32).min(size[axis] - 1)
}

/// The plane for the renderer.
pub fn plane(size: [u32; 3], axis: usize, at: f32) -> Section {
    Section { axis, at: layer(size, axis, at) as f32 }
}

/// A ramp from dark blue through teal and yellow to white-hot (sRGB), for t in 0..=1.
fn ramp(t: f32) -> [u8; 3] {
    const STOPS: [[f32; 3]; 5] = [[30.0, 40.0, 110.0], [30.0, 140.0, 150.0], [120.0, 200.0, 90.0], [250.0, 220.0, 60.0], [255.0, 250.0, 235.0]];
    let t = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f32;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f32;
    [0, 1, 2].map(|c| (STOPS[i][c] + (STOPS[i + 1][c] - STOPS[i][c]) * f).round() as u8)
}

/// What the image is made from.
pub struct SectionData<'a> {
    /// The grid size.
    pub size: [u32; 3],
    /// Mass per voxel (x fastest).
    pub mass: &'a [u32],
    /// The rock.
    pub solid: &'a Solid,
    /// Velocity per voxel, when read back (speed).
    pub velocity: Option<&'a [[i32; 4]]>,
    /// The bricks the last step ran on and the brick edge (awake).
    pub awake: Option<(&'a [u32], u32)>,
}

/// The image of layer `layer` across `axis`: its size and sRGB RGBA texels (columns and rows
/// along [`Section::image_axes`]). Rock is grey; empty voxels are see-through, except inside
/// awake bricks when those are shown.
pub fn image(d: &SectionData, axis: usize, layer: u32, shows: SectionShows) -> ([u32; 2], Vec<u8>) {
    let [u, v] = Section::image_axes(axis);
    let (w, h) = (d.size[u], d.size[v]);
    let [bx, by, _] = d.size;
    let edge = d.awake.map_or(1, |(_, e)| e.max(1));
    let bricks = d.size.map(|s| s.div_ceil(edge));
    let awake_set: Vec<bool> = match d.awake {
        Some((list, _)) => {
            let mut set = vec![false; (bricks[0] * bricks[1] * bricks[2]) as usize];
            for &b in list {
                if let Some(s) = set.get_mut(b as usize) {
                    *s = true;
                }
            }
            set
        }
        None => Vec::new(),
    };
    let mut rgba = Vec::with_capacity((4 * w * h) as usize);
    for row in 0..h {
        for col in 0..w {
            let mut p = [0u32; 3];
            (p[axis], p[u], p[v]) = (layer, col, row);
            let i = (p[0] + bx * (p[1] + by * p[2])) as usize;
            let m = d.mass[i];
            let texel: [u8; 4] = if d.solid.contains(i) {
                [110, 108, 104, 255]
            } else {
                match shows {
                    SectionShows::Density if m > 0 => {
                        let density = m as f32 / MASS_ONE as f32;
                        // Over capacity shows red: overflow the heuristics have not spread yet.
                        let [r, g, b] = if density > 1.0 { [230, 60, 40] } else { ramp(density) };
                        [r, g, b, 255]
                    }
                    SectionShows::Speed if m > 0 => {
                        // A velocity of another grid (read before a load) is not this one's.
                        let speed = d.velocity.filter(|vel| vel.len() == d.mass.len()).map_or(0.0, |vel| {
                            let c = vel[i];
                            ((c[0] as f32).powi(2) + (c[1] as f32).powi(2) + (c[2] as f32).powi(2)).sqrt() / VEL_ONE as f32
                        });
                        let [r, g, b] = ramp(speed / SPEED_SCALE);
                        [r, g, b, 255]
                    }
                    SectionShows::Awake => {
                        let brick = (p[0] / edge + bricks[0] * (p[1] / edge + bricks[1] * (p[2] / edge))) as usize;
                        match (awake_set.get(brick).copied().unwrap_or(false), m > 0) {
                            (true, true) => [245, 150, 40, 255],
                            (true, false) => [90, 60, 30, 255],
                            (false, true) => [60, 90, 170, 255],
                            (false, false) => [0, 0, 0, 0],
                        }
                    }
                    _ => [0, 0, 0, 0],
                }
            };
            rgba.extend_from_slice(&texel);
        }
    }
    ([w, h], rgba)
}

/// The speed volume the surface is coloured by: a byte a voxel, 0 at rest to 255 at
/// [`SPEED_SCALE`]; an empty voxel beside sand takes the fastest of its six neighbours', so the
/// surface between them shows the sand's speed.
pub fn speed_volume(size: [u32; 3], mass: &[u32], velocity: &[[i32; 4]]) -> Vec<u8> {
    let [x, y, z] = size.map(|s| s as usize);
    let byte = |c: [i32; 4]| {
        let speed = ((c[0] as f32).powi(2) + (c[1] as f32).powi(2) + (c[2] as f32).powi(2)).sqrt() / VEL_ONE as f32;
        (speed / SPEED_SCALE * 255.0).round().clamp(0.0, 255.0) as u8
    };
    let own: Vec<u8> = mass.iter().zip(velocity).map(|(&m, &v)| if m > 0 { byte(v) } else { 0 }).collect();
    let mut out = own.clone();
    for k in 0..z {
        for j in 0..y {
            for i in 0..x {
                let at = i + x * (j + y * k);
                if mass[at] > 0 {
                    continue;
                }
                let mut best = 0;
                for (di, dj, dk) in [(-1i64, 0i64, 0i64), (1, 0, 0), (0, -1, 0), (0, 1, 0), (0, 0, -1), (0, 0, 1)] {
                    let (a, b, c) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
                    if a >= 0 && b >= 0 && c >= 0 && (a as usize) < x && (b as usize) < y && (c as usize) < z {
                        best = best.max(own[a as usize + x * (b as usize + y * c as usize)]);
                    }
                }
                out[at] = best;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_image_shows_the_layer_asked_for_along_the_image_axes() {
        let size = [4, 3, 5];
        let n = 60;
        let mut mass = vec![0u32; n];
        let at = |p: [u32; 3]| (p[0] + 4 * (p[1] + 3 * p[2])) as usize;
        mass[at([1, 2, 3])] = MASS_ONE; // full, in the layer x = 1
        mass[at([2, 0, 0])] = MASS_ONE * 2; // overflowing, elsewhere
        let mut solid = Solid::empty(size);
        solid.set(at([1, 0, 4]), true).unwrap();
        let d = SectionData { size, mass: &mass, solid: &solid, velocity: None, awake: None };
        let ([w, h], rgba) = image(&d, 0, 1, SectionShows::Density);
        assert_eq!([w, h], [5, 3], "across x: columns along z, rows along y");
        let texel = |col: u32, row: u32| &rgba[(4 * (col + w * row)) as usize..][..4];
        assert_eq!(texel(3, 2)[3], 255, "the full voxel at z 3, y 2");
        assert_eq!(texel(4, 0), &[110, 108, 104, 255], "rock is grey");
        assert_eq!(texel(0, 0)[3], 0, "empty is see-through");
        let ([_, _], other) = image(&d, 0, 2, SectionShows::Density);
        assert_eq!(&other[0..4], &[230, 60, 40, 255], "over capacity is red");
        assert_eq!(layer(size, 0, 1.0), 3);
        assert_eq!(layer(size, 2, 0.5), 2);
        assert_eq!(SectionAxis::Z.next(), SectionAxis::Off);
    }

    #[test]
    fn speed_and_awake_bricks_colour_the_sand_by_what_they_show() {
        let size = [8, 8, 1];
        let mut mass = vec![0u32; 64];
        mass[0] = MASS_ONE;
        mass[7] = MASS_ONE;
        let mut vel = vec![[0i32; 4]; 64];
        vel[7] = [0, -20 * VEL_ONE, 0, 0];
        let solid = Solid::empty(size);
        let d = SectionData { size, mass: &mass, solid: &solid, velocity: Some(&vel), awake: Some((&[1], 4)) };
        let (_, speed) = image(&d, 2, 0, SectionShows::Speed);
        assert_eq!(&speed[0..3], &ramp(0.0), "at rest");
        assert_eq!(&speed[28..31], &ramp(1.0), "at the top of the ramp");
        let (_, awake) = image(&d, 2, 0, SectionShows::Awake);
        assert_eq!(&awake[0..4], &[60, 90, 170, 255], "sand in a sleeping brick");
        assert_eq!(&awake[28..32], &[245, 150, 40, 255], "sand in the awake brick 1 (x 4..8)");
        assert_eq!(&awake[4 * 5..4 * 5 + 4], &[90, 60, 30, 255], "empty voxel of the awake brick");
    }

    #[test]
    fn the_speed_volume_gives_the_empty_voxels_beside_sand_its_speed() {
        let size = [3, 3, 1];
        let mut mass = vec![0u32; 9];
        let mut vel = vec![[0i32; 4]; 9];
        mass[4] = MASS_ONE;
        vel[4] = [0, -10 * VEL_ONE, 0, 0];
        let v = speed_volume(size, &mass, &vel);
        assert_eq!(v[4], 128, "half the ramp: 10 of 20 voxels/s");
        assert_eq!((v[1], v[3], v[5], v[7]), (128, 128, 128, 128), "its empty neighbours");
        assert_eq!((v[0], v[8]), (0, 0), "diagonals are not neighbours");
    }
}
