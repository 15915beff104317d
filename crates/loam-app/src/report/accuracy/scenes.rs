//! The four scenes of the accuracy sweep, rasterised on an N³ grid over the domain.

use loam_core::State;

use super::DOMAIN;
use crate::error::AppResult;

/// The scenes.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum SceneKind {
    /// A 0.6-density sphere falling freely: centre of mass against the discrete ballistic path.
    FreeFall,
    /// A 0.9-density column collapsing on the floor.
    Column,
    /// A 0.9-density cone on the floor under a sideways wind.
    WindPile,
    /// A 0.9-density sphere dropped on a 1.0-density floor.
    Drop,
}

impl SceneKind {
    /// All scenes.
    pub const ALL: [SceneKind; 4] = [Self::FreeFall, Self::Column, Self::WindPile, Self::Drop];

    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            Self::FreeFall => "free_fall",
            Self::Column => "column",
            Self::WindPile => "wind_pile",
            Self::Drop => "drop",
        }
    }

    /// What it is and how its error is measured.
    pub fn describe(self) -> &'static str {
        match self {
            Self::FreeFall => {
                "sphere r = 3 m, density 0.6, centre at (8, 11, 8) m, falling freely; error: RMS over all steps of the \
                 centre of mass's height minus the analytic discrete ballistic path y_n = y_0 - g dt² n(n-1)/2 (m)"
            }
            Self::Column => {
                "column 4 × 10 × 4 m (x, y, z) of density 0.9 standing on the floor at the centre; error: RMS \
                 difference of the final surface height per column to the reference run (m)"
            }
            Self::WindPile => {
                "cone of radius 6 m and height 5 m, density 0.9, on the floor, wind 15 m/s² along +x; error: RMS \
                 difference of final column heights to the reference run (m)"
            }
            Self::Drop => {
                "floor 2 m deep (density 1.0) and a sphere r = 3 m (density 0.9) centred 5.5 m up, 0.5 m above the \
                 floor, so it lands after about 0.3 s; error: RMS difference of the final surface height per column to \
                 the reference run (m)"
            }
        }
    }

    /// The initial state on an N³ grid, and the wind in m/s². Shapes are rasterised with 4×4×4
    /// samples per voxel (density × covered fraction), so every resolution holds nearly the same
    /// soil in nearly the same place.
    pub fn build(self, n: u32) -> AppResult<(State, [f32; 3])> {
        let sphere = |c: [f32; 3], r: f32| move |p: [f32; 3]| (0..3).map(|a| (p[a] - c[a]).powi(2)).sum::<f32>() <= r * r;
        let boxed = |lo: [f32; 3], hi: [f32; 3]| move |p: [f32; 3]| (0..3).all(|a| p[a] >= lo[a] && p[a] <= hi[a]);
        let (density, wind) = match self {
            Self::FreeFall => (raster(n, |p| if sphere([8.0, 11.0, 8.0], 3.0)(p) { 0.6 } else { 0.0 }), [0.0; 3]),
            Self::Column => (raster(n, |p| if boxed([6.0, 0.0, 6.0], [10.0, 10.0, 10.0])(p) { 0.9 } else { 0.0 }), [0.0; 3]),
            Self::WindPile => (
                raster(n, |p| {
                    let r = ((p[0] - 8.0).powi(2) + (p[2] - 8.0).powi(2)).sqrt();
                    if p[1] <= 5.0 * (1.0 - r / 6.0) {
                        0.9
                    } else {
                        0.0
                    }
                }),
                [15.0, 0.0, 0.0],
            ),
            Self::Drop => (
                raster(n, |p| {
                    if boxed([0.0, 0.0, 0.0], [16.0, 2.0, 16.0])(p) {
                        1.0
                    } else if sphere([8.0, 5.5, 8.0], 3.0)(p) {
                        0.9
                    } else {
                        0.0
                    }
                }),
                [0.0; 3],
            ),
        };
        Ok((State::from_densities([n; 3], &density)?, wind))
    }
}

/// Densities of an N³ grid over the domain from a density at a point (metres), averaged over
/// 4×4×4 samples per voxel.
pub fn raster(n: u32, f: impl Fn([f32; 3]) -> f32) -> Vec<f32> {
    const S: u32 = 4;
    let h = DOMAIN / n as f32;
    let mut out = Vec::with_capacity((n * n * n) as usize);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let mut acc = 0.0;
                for sz in 0..S {
                    for sy in 0..S {
                        for sx in 0..S {
                            let at = |i: u32, si: u32| (i as f32 + (si as f32 + 0.5) / S as f32) * h;
                            acc += f([at(x, sx), at(y, sy), at(z, sz)]);
                        }
                    }
                }
                out.push(acc / (S * S * S) as f32);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenes_hold_the_same_soil_at_every_resolution() {
        for scene in SceneKind::ALL {
            let vol = |n: u32| {
                let (s, _) = scene.build(n).unwrap();
                s.total_mass() as f64 / loam_core::units::MASS_ONE as f64 * (DOMAIN as f64 / n as f64).powi(3)
            };
            let (a, b, c) = (vol(12), vol(16), vol(48));
            assert!(a > 0.0 && (a - c).abs() / c < 0.03 && (b - c).abs() / c < 0.03, "{scene:?}: {a}, {b} vs {c} m³");
        }
    }
}
