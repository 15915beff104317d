//! Height fields: the surface height per column, resampling to a common grid, RMS differences.

use loam_core::State;

use super::DOMAIN;

/// Surface height of each column in metres: where the density, read from the top down, first
/// reaches 0.5 (the marching-cubes iso value), interpolated linearly between voxel centres;
/// 0 for a column without soil at or above 0.5. N×N, x fastest.
pub fn column_heights(s: &State) -> Vec<f64> {
    let [nx, ny, nz] = s.size();
    let h = DOMAIN as f64 / ny as f64;
    let d = s.densities();
    let mut out = vec![0.0; (nx * nz) as usize];
    for z in 0..nz {
        for x in 0..nx {
            let at = |y: u32| d[s.index([x, y, z])] as f64;
            if let Some(y) = (0..ny).rev().find(|&y| at(y) >= 0.5) {
                let above = if y + 1 < ny { at(y + 1) } else { 0.0 };
                let dy = at(y);
                // Crossing between centre y (density dy >= 0.5) and centre y + 1 (above < 0.5).
                let t = if dy > above { ((dy - 0.5) / (dy - above)).clamp(0.0, 1.0) } else { 0.0 };
                out[(x + nx * z) as usize] = (y as f64 + 0.5 + t) * h;
            }
        }
    }
    out
}

/// Area-weighted resampling of an n×n field over the domain to m×m (exact interval overlaps),
/// which keeps the mean (the soil volume).
pub fn resample(field: &[f64], n: u32, m: u32) -> Vec<f64> {
    // weights[j][i]: overlap of fine cell i with coarse cell j, over the coarse cell's width.
    let w: Vec<Vec<(usize, f64)>> = (0..m)
        .map(|j| {
            let (a, b) = (j as f64 / m as f64, (j + 1) as f64 / m as f64);
            (0..n)
                .filter_map(|i| {
                    let (c, d) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
                    let o = (b.min(d) - a.max(c)).max(0.0);
                    (o > 0.0).then_some((i as usize, o * m as f64))
                })
                .collect()
        })
        .collect();
    let mut out = vec![0.0; (m * m) as usize];
    for jz in 0..m as usize {
        for jx in 0..m as usize {
            let mut acc = 0.0;
            for &(iz, wz) in &w[jz] {
                for &(ix, wx) in &w[jx] {
                    acc += wx * wz * field[ix + n as usize * iz];
                }
            }
            out[jx + m as usize * jz] = acc;
        }
    }
    out
}

/// RMS difference of two m×m fields.
pub fn rms(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len().max(1) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resampling_keeps_the_mean_and_is_identity_at_equal_size() {
        let f: Vec<f64> = (0..24 * 24).map(|i| (i % 7) as f64 + 0.25 * (i / 24) as f64).collect();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        for m in [12, 16, 24] {
            let r = resample(&f, 24, m);
            assert!((mean(&r) - mean(&f)).abs() < 1e-9, "m = {m}");
        }
        assert!(rms(&resample(&f, 24, 24), &f) < 1e-12);
    }

    #[test]
    fn surface_height_interpolates_the_half_density_crossing() {
        let mut st = State::new([1, 16, 1]).unwrap();
        for y in 0..4 {
            st.mass[y] = loam_core::units::MASS_ONE;
        }
        // Full up to centre 3, empty at 4: the 0.5 crossing is half-way, at y = 3.5 (+ 0.5 to the
        // voxel's lower face) -> 4.0 voxels = 4 m on a 16 m column of 16 voxels.
        assert!((column_heights(&st)[0] - 4.0).abs() < 1e-9);
        assert_eq!(column_heights(&State::new([2, 16, 2]).unwrap()), vec![0.0; 4]);
    }
}
