//! CPU port of `shaders/common.wgsl`: the same functions under the same names, in the same order.

use crate::units::{FRAC_BITS, FRAC_HALF, FRAC_MASK, FRAC_ONE};
use crate::StepUniforms;

pub(crate) type V3 = [i32; 3];

pub(crate) fn in_grid(p: V3, size: [u32; 3]) -> bool {
    (0..3).all(|a| p[a] >= 0 && (p[a] as u32) < size[a])
}

/// `is_open` of brick_list.wgsl: a voxel sand may occupy, inside the grid and not rock.
pub(crate) fn is_open(solid: &crate::Solid, p: V3, size: [u32; 3]) -> bool {
    in_grid(p, size) && !solid.at(p)
}

/// floor(m * w / FRAC_ONE) for w <= FRAC_ONE, computed as the shader does.
pub(crate) fn mul_frac(m: u32, w: u32) -> u32 {
    (m >> FRAC_BITS).wrapping_mul(w).wrapping_add(((m & FRAC_MASK).wrapping_mul(w)) >> FRAC_BITS)
}

pub(crate) fn split_hi(m: u32, lo: i32, frac: u32) -> u32 {
    if frac == 0 {
        return 0;
    }
    if frac < FRAC_HALF {
        return mul_frac(m, frac);
    }
    if frac > FRAC_HALF {
        return m - mul_frac(m, FRAC_ONE as u32 - frac);
    }
    if lo >= 0 {
        return mul_frac(m, FRAC_HALF);
    }
    m - mul_frac(m, FRAC_HALF)
}

pub(crate) fn axis_share(m: u32, d: i32, o: i32) -> u32 {
    let lo = d >> FRAC_BITS;
    let frac = d as u32 & FRAC_MASK;
    let hi = split_hi(m, lo, frac);
    if o == lo {
        return m - hi;
    }
    if o == lo + 1 {
        return hi;
    }
    0
}

/// rho * lambda (eq. 2.1, 3.3) in integers for the cell at offset `o` from the source.
pub(crate) fn share(m: u32, d: V3, o: V3) -> u32 {
    axis_share(axis_share(axis_share(m, d[0], o[0]), d[1], o[1]), d[2], o[2])
}

/// `axis_weight` of common.wgsl.
pub(crate) fn axis_weight(d: i32, o: i32) -> u32 {
    let lo = d >> FRAC_BITS;
    let frac = d as u32 & FRAC_MASK;
    if o == lo {
        return FRAC_ONE as u32 - frac;
    }
    if o == lo + 1 {
        return frac;
    }
    0
}

pub(crate) fn nearest_cell(d: i32) -> i32 {
    let lo = d >> FRAC_BITS;
    let frac = d as u32 & FRAC_MASK;
    lo + i32::from(frac > FRAC_HALF || (frac == FRAC_HALF && lo < 0))
}

fn level_floor(m: u32, wx: u32, wz: u32) -> u32 {
    mul_wide(m, wx.wrapping_mul(wz))[1]
}

pub(crate) fn level_share(m: u32, d: V3, o: V3) -> u32 {
    let (wx, wz) = (axis_weight(d[0], o[0]), axis_weight(d[2], o[2]));
    if wx == 0 || wz == 0 {
        return 0;
    }
    let near = [nearest_cell(d[0]), nearest_cell(d[2])];
    if o[0] != near[0] || o[2] != near[1] {
        return level_floor(m, wx, wz);
    }
    let mut rest = m;
    let lo = [d[0] >> FRAC_BITS, d[2] >> FRAC_BITS];
    for c in 0..4 {
        let cell = [lo[0] + (c & 1), lo[1] + (c >> 1)];
        if cell != near {
            rest = rest.wrapping_sub(level_floor(m, axis_weight(d[0], cell[0]), axis_weight(d[2], cell[1])));
        }
    }
    rest
}

/// The sand model's split: y first, then x and z together (symmetric under x <-> z).
pub(crate) fn share_level(m: u32, d: V3, o: V3) -> u32 {
    level_share(axis_share(m, d[1], o[1]), d, o)
}

pub(crate) fn mul_wide(a: u32, b: u32) -> [u32; 2] {
    let p = a as u64 * b as u64;
    [p as u32, (p >> 32) as u32]
}

pub(crate) fn add_wide(a: [u32; 2], b: [u32; 2]) -> [u32; 2] {
    let lo = a[0].wrapping_add(b[0]);
    let carry = u32::from(lo < a[0]);
    [lo, a[1].wrapping_add(b[1]).wrapping_add(carry)]
}

pub(crate) fn ge_wide(a: [u32; 2], b: [u32; 2]) -> bool {
    a[1] > b[1] || (a[1] == b[1] && a[0] >= b[0])
}

pub(crate) fn sub_wide(a: [u32; 2], b: [u32; 2]) -> [u32; 2] {
    let lo = a[0].wrapping_sub(b[0]);
    let borrow = u32::from(a[0] < b[0]);
    [lo, a[1].wrapping_sub(b[1]).wrapping_sub(borrow)]
}

pub(crate) fn div_wide(n: [u32; 2], m: u32) -> u32 {
    let s = (16 - m.leading_zeros() as i32).max(0);
    let (mut nn, mut mm) = (n, m);
    if s > 0 {
        let su = s as u32;
        nn = [(n[0] >> su) | (n[1] << (32 - su)), n[1] >> su];
        mm = m >> su;
    }
    let h = (nn[1] << 16) | (nn[0] >> 16);
    let l = nn[0] & 0xFFFF;
    let q1 = h / mm;
    let r1 = h % mm;
    let q2 = ((r1 << 16) | l) / mm;
    (q1 << 16).wrapping_add(q2)
}

pub(crate) fn weighted_mean(pos: [u32; 2], neg: [u32; 2], total: u32) -> i32 {
    if total == 0 {
        return 0;
    }
    if ge_wide(pos, neg) {
        return div_wide(sub_wide(pos, neg), total) as i32;
    }
    -(div_wide(sub_wide(neg, pos), total) as i32)
}

/// `part * v` as a 64-bit two's-complement pair (lo, hi).
pub(crate) fn momentum(part: u32, v: i32) -> [u32; 2] {
    let p = mul_wide(part, v.unsigned_abs());
    if v >= 0 {
        return p;
    }
    let lo = (!p[0]).wrapping_add(1);
    [lo, (!p[1]).wrapping_add(u32::from(lo == 0))]
}

/// `(lo, hi) / total` truncated toward zero, for a 64-bit two's-complement sum.
pub(crate) fn mean_of(lo: u32, hi: u32, total: u32) -> i32 {
    if total == 0 {
        return 0;
    }
    if hi >> 31 == 0 {
        return div_wide([lo, hi], total) as i32;
    }
    let nlo = (!lo).wrapping_add(1);
    let nhi = (!hi).wrapping_add(u32::from(nlo == 0));
    -(div_wide([nlo, nhi], total) as i32)
}

/// Row-major voxel index, x fastest: the layout of every CPU field and of texture readbacks.
pub(crate) fn index(p: V3, size: [u32; 3]) -> usize {
    (p[0] as usize) + size[0] as usize * ((p[1] as usize) + size[1] as usize * p[2] as usize)
}

/// Runs `f` on every voxel, the way a dispatch covers the grid.
pub(crate) fn for_each_voxel(u: &StepUniforms, mut f: impl FnMut(V3)) {
    for z in 0..u.size[2] as i32 {
        for y in 0..u.size[1] as i32 {
            for x in 0..u.size[0] as i32 {
                f([x, y, z]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mul_frac_matches_wide_arithmetic() {
        let samples = [0u32, 1, 2, 65535, 65536, 65537, 1 << 20, 0xFFFF_FFFF, 123_456_789];
        for &m in &samples {
            for &w in &[0u32, 1, 2, 32768, 65535, 65536] {
                let exact = ((m as u64 * w as u64) >> 16) as u32;
                assert_eq!(mul_frac(m, w), exact, "m={m} w={w}");
            }
        }
    }

    #[test]
    fn parts_of_a_source_sum_to_its_mass() {
        for &m in &[1u32, 7, 65535, 65536, 3_276_800, 0xFFFF_FFFF] {
            for &d in &[[0, 0, 0], [32768, -32768, 1], [-1, 65535, -196608], [12345, -54321, 98765]] {
                let lo = [d[0] >> 16, d[1] >> 16, d[2] >> 16];
                let mut sum = 0u64;
                for k in 0..8 {
                    let o = [lo[0] + (k & 1), lo[1] + ((k >> 1) & 1), lo[2] + ((k >> 2) & 1)];
                    sum += share(m, d, o) as u64;
                }
                assert_eq!(sum, m as u64, "m={m} d={d:?}");
            }
        }
    }

    #[test]
    fn the_level_split_sums_to_the_mass_and_is_symmetric_in_x_and_z() {
        for &m in &[1u32, 7, 65535, 65536, 3_276_800, 0xFFFF_FFFF] {
            for &d in &[[0, 0, 0], [32768, -32768, 1], [-1, 65535, -196608], [12345, -54321, 98765], [65536, 0, 40000], [-32768, 5, 32768]] {
                let lo = [d[0] >> 16, d[1] >> 16, d[2] >> 16];
                let mut sum = 0u64;
                for k in 0..8 {
                    let o = [lo[0] + (k & 1), lo[1] + ((k >> 1) & 1), lo[2] + ((k >> 2) & 1)];
                    let part = share_level(m, d, o);
                    sum += part as u64;
                    assert_eq!(part, share_level(m, [d[2], d[1], d[0]], [o[2], o[1], o[0]]), "m={m} d={d:?} o={o:?}: x <-> z");
                    assert_eq!(part, share_level(m, [-d[0], d[1], d[2]], [-o[0], o[1], o[2]]), "m={m} d={d:?} o={o:?}: x mirror");
                }
                assert_eq!(sum, m as u64, "m={m} d={d:?}");
            }
        }
    }

    #[test]
    fn mirrored_displacement_gives_mirrored_parts() {
        for &m in &[1u32, 3, 65535, 99_999] {
            for &d in &[1i32, 32768, 40000, 65536 + 32768, 131071] {
                for o in -3..=3 {
                    assert_eq!(axis_share(m, d, o), axis_share(m, -d, -o), "m={m} d={d} o={o}");
                }
            }
        }
    }

    #[test]
    fn div_wide_is_close_to_exact_division() {
        // Every case keeps the quotient below 2^31, the precondition.
        let cases = [(5u64, 2u32), (1 << 40, 1000), (((1u64 << 31) - 1) * 7, 7), (123_456_789_012, 65_537), (1 << 46, 1 << 16), (999, 1_000_000)];
        for &(n, m) in &cases {
            let got = div_wide([n as u32, (n >> 32) as u32], m) as u64;
            let exact = n / m as u64;
            let tol = exact / 16_000 + 1;
            assert!(got.abs_diff(exact) <= tol, "n={n} m={m} got={got} exact={exact}");
        }
    }
}
