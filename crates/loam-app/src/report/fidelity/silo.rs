//! The rock experiments of `loam report fidelity`: silo discharge against Beverloo's law, and
//! rest and symmetry with rock (a shelf in mid-air, an hourglass).

use loam_core::{Exchange, Heuristic, Model, Shape, SimParams, Sink, State, World};

use crate::error::AppResult;
use crate::sim::Gpu;

/// Steps between the readbacks that time a discharge.
const READ_EVERY: u32 = 10;
/// Voxels of catch chamber under a silo's floor (its bottom two layers drain).
const CATCH: u32 = 6;
/// The silo's wall thickness, voxels.
const WALL: f32 = 2.0;

/// One discharge: a flat-bottomed silo of inner width `width` with a round orifice of diameter
/// `d` in its floor, filled `fill` voxels high with full sand, drained by a sink below.
#[derive(Clone, Debug)]
pub struct Discharge {
    pub d: f64,
    pub width: f64,
    pub fill: f64,
    pub gravity: f64,
    /// Voxels of sand in the silo at the start.
    pub start: f64,
    /// The discharge rate while 95% to 70% of the sand remains, voxels/s; None if it never got there.
    pub rate: Option<f64>,
    /// Seconds at which 95% and 70% remained.
    pub t95: Option<f64>,
    pub t70: Option<f64>,
    pub steps: u32,
    /// start + poured − drained = now at every readback.
    pub books_exact: bool,
}

/// The state of a silo and its sink; the first level above its floor.
pub fn silo(d: f64, width: f64, fill: f64) -> AppResult<(State, Exchange, u32)> {
    let side = (width as f32 + 2.0 * WALL + 1.0).ceil() as u32 | 1;
    // An odd side: the silo is symmetric about its centre voxel.
    let c = (side / 2) as f32;
    let floor = CATCH + 2;
    let height = floor + fill.ceil() as u32 + 4;
    let mut s = State::new([side, height, side])?;
    let top = side as f32;
    s.add_rock(&Shape::Plate { min: [0.0, CATCH as f32, 0.0], max: [top, CATCH as f32 + 1.0, top], hole_centre: [c, c], hole_radius: d as f32 / 2.0 })?;
    let r = width as f32 / 2.0;
    s.add_rock(&Shape::Cylinder { centre: [c, floor as f32, c], radius: r, height: height as f32, wall: WALL })?;
    s.fill(&Shape::Cylinder { centre: [c, floor as f32, c], radius: r, height: fill as f32 - 1.0, wall: 0.0 }, 1.0)?;
    let sink = Sink { min: [0, 0, 0], max: [side - 1, 1, side - 1] };
    Ok((s, Exchange { sources: vec![], sinks: vec![sink] }, floor))
}

/// The sand model's parameters for the silos: heuristic 2 (sand spreads sideways from an
/// overfull voxel, as it does through an orifice), gravity `g`.
pub fn silo_params(g: f64) -> SimParams {
    SimParams { model: Model::Sand, gravity: g as f32, heuristics: vec![Heuristic::Spread], ..SimParams::default() }
}

/// Runs one discharge on the GPU until 70% of the sand remains in the silo, or `max_steps`.
pub fn discharge(gpu: &Gpu, d: f64, width: f64, fill: f64, g: f64, max_steps: u32) -> AppResult<Discharge> {
    let (state, exchange, floor) = silo(d, width, fill)?;
    let params = silo_params(g);
    let dt = params.dt as f64;
    let (device, queue) = (&gpu.ctx.device, &gpu.ctx.queue);
    let mut world = World::new(device, queue, gpu.pipelines.clone(), &state, params)?;
    world.set_exchange(device, exchange)?;
    let in_silo = |s: &State| -> u64 { (0..s.len()).filter(|&i| s.position(i)[1] >= floor).map(|i| s.mass[i] as u64).sum() };
    let start = in_silo(&state) as f64;
    let (mut t95, mut t70) = (None, None);
    let (mut steps, mut books_exact) = (0, true);
    let mut last = (0.0, 1.0);
    while steps < max_steps && t70.is_none() {
        world.step(device, queue, READ_EVERY);
        steps += READ_EVERY;
        let now = world.read_state(device, queue)?;
        let ex = world.exchanged(device, queue)?;
        books_exact &= state.total_mass() + ex.poured - ex.drained == now.total_mass();
        let (t, f) = (steps as f64 * dt, in_silo(&now) as f64 / start);
        // The time each fraction was crossed, interpolated between readbacks.
        let cross = |level: f64| last.0 + (t - last.0) * (last.1 - level) / (last.1 - f);
        if t95.is_none() && f <= 0.95 {
            t95 = Some(cross(0.95));
        }
        if f <= 0.70 {
            t70 = Some(cross(0.70));
        }
        last = (t, f);
    }
    let rate = t95.zip(t70).map(|(a, b)| 0.25 * start / loam_core::units::MASS_ONE as f64 / (b - a));
    Ok(Discharge { d, width, fill, gravity: g, start: start / loam_core::units::MASS_ONE as f64, rate, t95, t70, steps, books_exact })
}

/// W = C (D − k)^n with k ≥ 0 free: the k (to 0.01 voxel, below the smallest D) whose power-law
/// fit of W against D − k has the least squared error in logs. Returns (C, k, n, rms error in
/// log W).
pub fn beverloo_fit(points: &[(f64, f64)]) -> Option<(f64, f64, f64, f64)> {
    if points.len() < 3 {
        return None;
    }
    let d_min = points.iter().map(|p| p.0).fold(f64::MAX, f64::min);
    let mut best: Option<(f64, f64, f64, f64)> = None;
    let mut k = 0.0;
    while k < d_min - 0.5 {
        let shifted: Vec<(f64, f64)> = points.iter().map(|&(d, w)| (d - k, w)).collect();
        if let Some((c, n)) = loam_core::analysis::power_law_fit(&shifted) {
            let err = (shifted.iter().map(|&(x, w)| (w.ln() - (c * x.powf(n)).ln()).powi(2)).sum::<f64>() / shifted.len() as f64).sqrt();
            if best.is_none_or(|b| err < b.3) {
                best = Some((c, k, n, err));
            }
        }
        k += 0.01;
    }
    best
}

/// Rest and symmetry with rock.
#[derive(Clone, Debug)]
pub struct RestAndSymmetry {
    /// Sand dropped on a rock shelf in mid-air: voxels still moving, active bricks, after `shelf_steps`.
    pub shelf_moving: usize,
    pub shelf_active: usize,
    pub shelf_steps: u32,
    /// An hourglass symmetric under x ↔ −x, z ↔ −z and x ↔ z: voxels breaking each symmetry,
    /// at the end, after `hourglass_steps`; the voxels of sand that drained into the lower chamber.
    pub hourglass_broken: [usize; 3],
    pub hourglass_steps: u32,
    pub hourglass_drained: f64,
    pub mass_exact: bool,
}

/// A small hourglass: chambers of radius 7 joined by a neck of radius 1.5, symmetric about the
/// grid's centre column; the first level of its upper chamber's funnel.
pub fn hourglass() -> AppResult<(State, u32)> {
    let mut s = State::new([17, 40, 17])?;
    s.add_rock(&Shape::Box { min: [0.0; 3], max: [16.0, 39.0, 16.0] })?;
    let chamber = |y: f32, h: f32| Shape::Cylinder { centre: [8.0, y, 8.0], radius: 7.0, height: h, wall: 0.0 };
    let funnel = |y: f32, bottom: f32, top: f32| Shape::Hopper { centre: [8.0, y, 8.0], bottom_radius: bottom, top_radius: top, height: 4.0, wall: 0.0 };
    for open in [chamber(2.0, 14.0), funnel(16.0, 7.0, 1.5), funnel(20.0, 1.5, 7.0), chamber(24.0, 13.0)] {
        s.clear_rock(&open)?;
    }
    s.fill(&funnel(20.0, 1.5, 7.0), 1.0)?;
    s.fill(&chamber(24.0, 8.0), 1.0)?;
    Ok((s, 20))
}

/// Runs the shelf and the hourglass on the GPU in the sand model.
pub fn rest_and_symmetry(gpu: &Gpu) -> AppResult<RestAndSymmetry> {
    let (device, queue) = (&gpu.ctx.device, &gpu.ctx.queue);
    let mut shelf = State::new([24, 32, 24])?;
    shelf.add_rock(&Shape::Box { min: [0.0, 8.0, 0.0], max: [23.0, 9.0, 23.0] })?;
    shelf.fill(&Shape::Box { min: [8.0, 14.0, 8.0], max: [15.0, 17.0, 15.0] }, 1.0)?;
    let shelf_steps = 420;
    let mut world = World::new(device, queue, gpu.pipelines.clone(), &shelf, SimParams::default())?;
    world.step(device, queue, shelf_steps);
    let end = world.read_state(device, queue)?;
    world.step(device, queue, 2);
    let shelf_active = world.active_bricks(device, queue)?.len();
    let shelf_moving = (0..end.len()).filter(|&i| end.mass[i] != 0 && end.velocity[i] != [0; 4]).count();
    let (glass, neck) = hourglass()?;
    let hourglass_steps = 300;
    let mut world = World::new(device, queue, gpu.pipelines.clone(), &glass, silo_params(9.81))?;
    world.step(device, queue, hourglass_steps);
    let drained_state = world.read_state(device, queue)?;
    let below: u64 = (0..drained_state.len()).filter(|&i| drained_state.position(i)[1] < neck - 2).map(|i| drained_state.mass[i] as u64).sum();
    Ok(RestAndSymmetry {
        shelf_moving,
        shelf_active,
        shelf_steps,
        hourglass_broken: loam_core::analysis::mirror_asymmetry(&drained_state),
        hourglass_steps,
        hourglass_drained: below as f64 / loam_core::units::MASS_ONE as f64,
        mass_exact: end.total_mass() == shelf.total_mass() && drained_state.total_mass() == glass.total_mass(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_beverloo_fit_finds_a_known_law() {
        let pts: Vec<(f64, f64)> = [4.0, 6.0, 8.0, 12.0, 16.0].iter().map(|&d: &f64| (d, 0.6 * (d - 1.4).powf(2.5))).collect();
        let (c, k, n, err) = beverloo_fit(&pts).unwrap();
        assert!((k - 1.4).abs() < 0.02 && (n - 2.5).abs() < 0.02 && (c - 0.6).abs() < 0.02 && err < 1e-2, "{c} {k} {n} {err}");
        assert!(beverloo_fit(&pts[..2]).is_none());
    }

    #[test]
    fn the_hourglass_and_the_silo_are_symmetric() {
        let (glass, _) = hourglass().unwrap();
        assert_eq!(loam_core::analysis::mirror_asymmetry(&glass), [0; 3]);
        assert!(glass.total_mass() > 0 && glass.solid().count() > 0);
        let (silo, exchange, floor) = silo(6.0, 15.0, 22.5).unwrap();
        assert_eq!(loam_core::analysis::mirror_asymmetry(&silo), [0; 3]);
        assert!(exchange.strokes(silo.size(), silo.solid(), &SimParams::default()).is_ok());
        // The orifice: open voxels of the floor plate, about π (D/2)².
        let c = silo.size()[0] / 2;
        let open = (0..silo.size()[0]).flat_map(|x| (0..silo.size()[2]).map(move |z| [x, CATCH, z])).filter(|&p| !silo.solid().contains(silo.index(p))).count();
        assert!((20..=36).contains(&open), "orifice of {open} voxels");
        assert!(!silo.solid().contains(silo.index([c, CATCH, c])) && silo.mass[silo.index([c, floor, c])] > 0);
    }
}
