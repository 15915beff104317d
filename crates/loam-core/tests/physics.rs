//! The simulation against its references: the seed's equations (2.1, 2.2, 3.3 and the locking
//! rules) evaluated in f64, exact mass, the discrete ballistic path, rest, and mirror symmetry.
//! These run the CPU reference, which the GPU matches bit for bit (see gpu_matches_cpu.rs).

mod common;

use common::{random_state, run_to_rest};
use loam_core::cpu::CpuWorld;
use loam_core::units::{MASS_ONE, VEL_ONE};
use loam_core::{Heuristic, Model, Reach, SimParams, State};

/// Eq. 2.2.
fn omega(x1: f64, x2: f64) -> f64 {
    1.0 - (x1 - x2).abs().min(1.0)
}

/// One advection step exactly as the seed states it, in f64: every voxel is displaced by u*dt,
/// its density shared by overlap (eq. 2.1, 3.3); a locked (full) voxel accepts only its own
/// inflow; flow aimed at a locked voxel or outside returns to its origin with zero velocity;
/// velocity is the density-weighted mean of what arrived. Returns (density, velocity).
fn seed_advection(size: [u32; 3], rho: &[f64], u: &[[f64; 3]], dt: f64, k: i32) -> (Vec<f64>, Vec<[f64; 3]>) {
    let n = rho.len();
    let idx = |p: [i32; 3]| (p[0] + size[0] as i32 * (p[1] + size[1] as i32 * p[2])) as usize;
    let inside = |p: [i32; 3]| (0..3).all(|a| p[a] >= 0 && p[a] < size[a] as i32);
    let pos = |i: usize| {
        let (x, y) = (size[0] as usize, size[1] as usize);
        [(i % x) as i32, ((i / x) % y) as i32, (i / (x * y)) as i32]
    };
    let locked = |p: [i32; 3]| !inside(p) || rho[idx(p)] >= 1.0;
    let mut out = vec![0.0; n];
    let mut momentum = vec![[0.0; 3]; n];
    for s in 0..n {
        if rho[s] == 0.0 {
            continue;
        }
        let ps = pos(s);
        let target = [0, 1, 2].map(|a| ps[a] as f64 + u[s][a] * dt);
        for dz in -k..=k + 1 {
            for dy in -k..=k + 1 {
                for dx in -k..=k + 1 {
                    let t = [ps[0] + dx, ps[1] + dy, ps[2] + dz];
                    let lambda = omega(target[0], t[0] as f64) * omega(target[1], t[1] as f64) * omega(target[2], t[2] as f64);
                    if lambda == 0.0 {
                        continue;
                    }
                    let inflow = rho[s] * lambda;
                    if t == ps || !locked(t) {
                        let ti = idx(t);
                        out[ti] += inflow;
                        for a in 0..3 {
                            momentum[ti][a] += inflow * u[s][a];
                        }
                    } else {
                        out[s] += inflow; // backflow, zero velocity
                    }
                }
            }
        }
    }
    let vel = (0..n).map(|i| if out[i] > 0.0 { momentum[i].map(|m| m / out[i]) } else { [0.0; 3] }).collect();
    (out, vel)
}

#[test]
fn one_step_matches_the_seed_equations() {
    let dt = 1.0 / 60.0;
    for seed in 0..6u64 {
        let size = [10, 9, 8];
        // Speeds below K/dt so no displacement reaches past the neighbourhood.
        let state = random_state(size, seed, 0.55, 0.95 / dt);
        let rho: Vec<f64> = state.mass.iter().map(|&m| m as f64 / MASS_ONE as f64).collect();
        let u: Vec<[f64; 3]> = state.velocity.iter().map(|v| [0, 1, 2].map(|a| v[a] as f64 / VEL_ONE as f64)).collect();
        assert!(rho.iter().filter(|&&r| r >= 1.0).count() > 20, "the state has locked voxels");
        let (want_rho, want_u) = seed_advection(size, &rho, &u, dt as f64, 1);
        let max_speed = u.iter().flat_map(|v| v.iter().map(|c| c.abs())).fold(1.0, f64::max);

        let params = SimParams { k: Reach::new(1).unwrap(), gravity: 0.0, passes: 0, wind: [0.0; 3], dt, ..SimParams::seed() };
        let mut world = CpuWorld::new(state.clone(), params).unwrap();
        world.step();
        let got = world.state();
        let mut worst = 0f64;
        for i in 0..state.len() {
            let d = got.mass[i] as f64 / MASS_ONE as f64;
            worst = worst.max((d - want_rho[i]).abs());
            assert!((d - want_rho[i]).abs() <= 2e-3, "seed {seed} voxel {:?}: density {d} vs seed {}", got.position(i), want_rho[i]);
            // Velocity is compared as momentum (density x velocity): a voxel holding a sliver of
            // soil has a velocity resolved only to the quantum of its mass.
            for (a, want_axis) in want_u[i].iter().enumerate() {
                let p = d * got.velocity[i][a] as f64 / VEL_ONE as f64;
                let want = want_rho[i] * want_axis;
                assert!((p - want).abs() <= 2e-3 * max_speed, "seed {seed} voxel {:?} axis {a}: momentum {p} vs seed {want}", got.position(i));
            }
        }
        assert!(worst < 2e-3);
        let total: f64 = want_rho.iter().sum();
        assert!((total - rho.iter().sum::<f64>()).abs() < 1e-9, "the f64 reference conserves mass too");
    }
}

#[test]
fn mass_is_exact_over_thousands_of_violent_steps() {
    let mut state = random_state([14, 14, 14], 7, 0.4, 20_000.0);
    let i = state.index([7, 7, 7]);
    state.mass[i] = 50 * MASS_ONE;
    let start = state.total_mass();
    // The sand model where K is 3 and, with flow, where K is 2 a second time (the seed's
    // elsewhere): its rules keep mass exact too.
    for (k, heuristics, model, flow) in [(1, "1", Model::Seed, false), (2, "2,1,2,1", Model::Seed, false), (3, "4,3", Model::Sand, false), (2, "2", Model::Sand, true)] {
        let params = SimParams {
            k: Reach::new(k).unwrap(),
            dt: 0.05,
            gravity: 9.81 * 50.0,
            wind: [600.0, 0.0, -450.0],
            heuristics: Heuristic::parse_sequence(heuristics).unwrap(),
            passes: 4,
            model,
            repose: loam_core::params::DEFAULT_REPOSE,
            flow,
        };
        let mut world = CpuWorld::new(state.clone(), params).unwrap();
        for chunk in 0..(if k == 1 { 20 } else { 4 }) {
            world.step_n(100);
            let s = world.state();
            assert_eq!(s.total_mass(), start, "K={k} after {} steps", (chunk + 1) * 100);
            let bound = world.params().uniforms(s.size()).max_speed;
            assert!(s.velocity.iter().all(|v| v[..3].iter().all(|c| c.abs() <= bound)), "speed bounded by K/dt");
        }
    }
}

/// How far (voxels) the blob's centre of mass may lie from the documented step order's ballistic
/// path: about a ninth of the 0.46 voxel that separates the two step orders at the last step
/// checked (measured: at most 0.031 in both models).
const BALLISTIC_TOLERANCE: f64 = 0.05;

/// The centre of mass with the fraction of a voxel each one carries in its velocity's w (the sand
/// model moves falling sand by whole voxels vertically and keeps the rest there: contact.wgsl;
/// w is 0 in the seed model, where this is the plain centre of mass).
fn carried_centre_of_mass(s: &State) -> [f64; 3] {
    use loam_core::units::{FRAC_HALF, FRAC_ONE};
    let mut c = [0f64; 3];
    let mut total = 0f64;
    for (i, &m) in s.mass.iter().enumerate() {
        if m == 0 {
            continue;
        }
        let p = s.position(i);
        let w = s.velocity[i][3];
        let lift = if w > 0 { ((w - 1).min(FRAC_ONE - 1) - FRAC_HALF as i32) as f64 / FRAC_ONE as f64 } else { 0.0 };
        let q = [p[0] as f64, p[1] as f64 + lift, p[2] as f64];
        for a in 0..3 {
            c[a] += m as f64 * q[a];
        }
        total += m as f64;
    }
    c.map(|v| v / total)
}

#[test]
fn a_blob_in_free_fall_follows_the_discrete_ballistic_path() {
    let (g, dt) = (9.81f64, 1.0f64 / 60.0);
    let mut state = State::new([24, 64, 24]).unwrap();
    state.add_sphere([11.5, 52.0, 11.5], 5.0, 0.6).unwrap();
    let y0 = state.centre_of_mass().unwrap()[1];
    // The same in both models: sand's contact rules act only where sand rests.
    for model in Model::ALL {
        let params = SimParams { k: Reach::new(2).unwrap(), dt: dt as f32, gravity: g as f32, passes: 4, model, ..Default::default() };
        let mut world = CpuWorld::new(state.clone(), params).unwrap();
        let mut checked = 0;
        let (mut worst, mut last) = (0f64, (0u32, 0f64, 0f64));
        for n in 1..=200u32 {
            world.step();
            // The documented order (shaders/advect.wgsl, cpu/advect.rs): a step advects, then
            // adds this step's gravity, so step n moves with the velocity of n - 1 kicks:
            //   y_n = y0 - g dt^2 n(n-1)/2.
            // Gravity before the move would give y0 - g dt^2 n(n+1)/2, lower by g dt^2 n: 0.46
            // voxel at the last step checked (n = 169), more than 0.05 voxel from n = 19 on.
            let analytic = y0 - g * dt * dt * (n as f64) * (n as f64 - 1.0) / 2.0;
            let other_order = y0 - g * dt * dt * (n as f64) * (n as f64 + 1.0) / 2.0;
            if analytic < 5.0 + 8.0 {
                break; // the blob (radius 5, plus its numerical spread) reaches the floor
            }
            let com = carried_centre_of_mass(world.state());
            worst = worst.max((com[1] - analytic).abs());
            last = (n, com[1] - analytic, com[1] - other_order);
            assert!((com[1] - analytic).abs() < BALLISTIC_TOLERANCE, "{model}, step {n}: centre of mass y {} vs ballistic {analytic}", com[1]);
            assert!((com[0] - 11.5).abs() < 1e-9 && (com[2] - 11.5).abs() < 1e-9, "{model}: no sideways drift");
            checked += 1;
        }
        eprintln!("{model}: {checked} steps, worst |y - documented| {worst:.4}; at step {}: {:+.4} from the documented order, {:+.4} from the other", last.0, last.1, last.2);
        // The tolerance tells the orders apart: by the last step the other order lies outside it.
        assert!(last.2.abs() > BALLISTIC_TOLERANCE, "{model}, step {}: the other step order fits too ({:+.4})", last.0, last.2);
        assert!(checked > 80, "{model}: followed the fall for {checked} steps");
        assert_eq!(world.state().total_mass(), state.total_mass());
    }
}

#[test]
fn a_settled_layer_stays_at_rest_bit_for_bit() {
    let mut state = State::new([16, 16, 16]).unwrap();
    state.add_box([0.0, 0.0, 0.0], [15.0, 3.0, 15.0], 1.0).unwrap();
    state.add_box([0.0, 4.0, 0.0], [15.0, 4.0, 15.0], 0.6).unwrap();
    for (heuristic, model) in Heuristic::ALL.into_iter().flat_map(|h| Model::ALL.map(|m| (h, m))) {
        let params = SimParams { heuristics: vec![heuristic], model, ..Default::default() };
        let mut world = CpuWorld::new(state.clone(), params).unwrap();
        for _ in 0..10 {
            world.step_n(50);
            assert_eq!(world.state().mass, state.mass, "{heuristic:?}: density changed after {} steps", 50);
        }
    }
}

#[test]
fn a_full_block_in_the_air_peels_layer_by_layer() {
    // Under the seed's locking rule every full voxel is locked, so only the bottom layer of a
    // full block can leave at first; the block falls apart from below (docs/ARCHITECTURE.md, "What you see").
    let mut state = State::new([8, 32, 8]).unwrap();
    state.add_box([2.0, 20.0, 2.0], [5.0, 27.0, 5.0], 1.0).unwrap();
    let mut world = CpuWorld::new(state.clone(), SimParams { passes: 0, ..SimParams::seed() }).unwrap();
    world.step_n(4);
    let s = world.state();
    let layer = |y: u32| -> u64 { (0..8).flat_map(|x| (0..8).map(move |z| (x, z))).map(|(x, z)| s.mass[s.index([x, y, z])] as u64).sum() };
    // Step 1 only gains speed; from step 2 on, one more layer unlocks per step.
    let full = 16 * MASS_ONE as u64;
    assert!(layer(19) > 0 && layer(20) < full, "the bottom layer has started to fall");
    assert!(layer(22) < full, "the layers just above it follow");
    for y in 24..=27 {
        assert_eq!(layer(y), full, "layer {y} is still locked in place");
    }
    assert_eq!(s.total_mass(), state.total_mass());
}

fn mirrored(s: &State, axis: usize) -> bool {
    let size = s.size();
    (0..s.len()).all(|i| {
        let p = s.position(i);
        let mut q = p;
        q[axis] = size[axis] - 1 - p[axis];
        let j = s.index(q);
        s.mass[i] == s.mass[j] && s.velocity[i][axis] == -s.velocity[j][axis] && (0..3).filter(|&a| a != axis).all(|a| s.velocity[i][a] == s.velocity[j][a])
    })
}

#[test]
fn mirror_symmetric_scenes_stay_symmetric() {
    let size = [20u32, 24, 20];
    let mut state = State::new(size).unwrap();
    state.add_box([0.0, 0.0, 0.0], [19.0, 2.0, 19.0], 1.0).unwrap();
    state.add_sphere([9.5, 12.0, 9.5], 6.0, 1.0).unwrap();
    state.add_sphere([9.5, 14.0, 9.5], 3.0, 0.7).unwrap(); // > 1 in the core: overflow from the start
    // Outward radial velocity in x and z, mirror-symmetric about the centre planes.
    for i in 0..state.len() {
        let p = state.position(i).map(|c| c as f32);
        let v = [(p[0] - 9.5) * 3.0, -2.0, (p[2] - 9.5) * 2.0].map(loam_core::units::speed_to_units);
        state.velocity[i] = [v[0], v[1], v[2], 0];
    }
    assert!(mirrored(&state, 0) && mirrored(&state, 2));
    for model in Model::ALL {
        for (k, seq) in [(1, "1"), (2, "2"), (1, "3"), (3, "4"), (2, "2,1,2,1")] {
            let params = SimParams { k: Reach::new(k).unwrap(), heuristics: Heuristic::parse_sequence(seq).unwrap(), model, ..Default::default() };
            let mut world = CpuWorld::new(state.clone(), params).unwrap();
            world.step_n(60);
            assert!(mirrored(world.state(), 0), "{model} K={k} heuristics {seq}: x mirror broken");
            assert!(mirrored(world.state(), 2), "{model} K={k} heuristics {seq}: z mirror broken");
        }
    }
}

#[test]
fn each_heuristic_sends_excess_where_the_seed_says() {
    // One overfull voxel in the middle of an empty grid, one pass, no motion.
    let size = [5u32, 5, 5];
    let mut state = State::new(size).unwrap();
    let c = state.index([2, 2, 2]);
    state.mass[c] = MASS_ONE + 1600;
    let at = |s: &State, p: [u32; 3]| s.mass[s.index(p)];
    for (h, expect) in [
        (Heuristic::PushUp, vec![([2, 3, 2], 1600)]),
        (Heuristic::Spread, vec![([2, 3, 2], 1600 / 6 + 1600 % 6), ([2, 1, 2], 266), ([1, 2, 2], 266), ([3, 2, 2], 266), ([2, 2, 1], 266), ([2, 2, 3], 266)]),
        (Heuristic::SpreadAbove, vec![([2, 3, 2], 400), ([1, 3, 2], 200), ([3, 3, 2], 200), ([2, 3, 1], 200), ([2, 3, 3], 200), ([1, 3, 1], 100), ([3, 3, 3], 100), ([1, 3, 3], 100), ([3, 3, 1], 100)]),
        (Heuristic::SpreadLevel, vec![([1, 2, 2], 400), ([3, 2, 2], 400), ([2, 2, 1], 400), ([2, 2, 3], 400)]),
    ] {
        let params = SimParams { gravity: 0.0, passes: 1, heuristics: vec![h], ..Default::default() };
        let mut world = CpuWorld::new(state.clone(), params).unwrap();
        world.step();
        let s = world.state();
        assert_eq!(at(s, [2, 2, 2]), MASS_ONE, "{h:?}: the overfull voxel keeps its capacity");
        for (p, m) in &expect {
            assert_eq!(at(s, *p), *m, "{h:?}: receiver {p:?}");
        }
        assert_eq!(s.total_mass(), state.total_mass());
        assert_eq!(s.mass.iter().filter(|&&m| m != 0).count(), expect.len() + 1, "{h:?}: no other receivers");
    }
}

#[test]
fn in_the_sand_model_sand_at_rest_is_still() {
    // A layer on the floor: the seed leaves it a steady downward speed (sqrt g); the sand model
    // stops it dead, so the settled state is a fixed point with every velocity exactly 0.
    let mut state = State::new([12, 12, 12]).unwrap();
    state.add_box([0.0, 0.0, 0.0], [11.0, 3.0, 11.0], 1.0).unwrap();
    state.add_box([0.0, 4.0, 0.0], [11.0, 4.0, 11.0], 0.6).unwrap();
    let params = SimParams { model: Model::Sand, ..Default::default() };
    let mut world = CpuWorld::new(state.clone(), params).unwrap();
    world.step_n(20);
    let settled = world.state().clone();
    assert!(settled.velocity.iter().all(|v| *v == [0; 4]), "every velocity 0 at rest");
    assert_eq!(settled.mass, state.mass, "the layer stays as it is");
    world.step_n(50);
    assert_eq!(world.state(), &settled, "a fixed point in mass and velocity");
    let mut seed = CpuWorld::new(state, SimParams::seed()).unwrap();
    seed.step_n(20);
    assert!(seed.state().velocity.iter().any(|v| v[1] < 0), "the seed keeps a downward speed");
}

/// Whether `s` is unchanged by swapping x and z (its velocity's x and z swapped too).
fn transposed(s: &State) -> bool {
    (0..s.len()).all(|i| {
        let p = s.position(i);
        let j = s.index([p[2], p[1], p[0]]);
        s.mass[i] == s.mass[j] && s.velocity[i][0] == s.velocity[j][2] && s.velocity[i][1] == s.velocity[j][1]
    })
}

#[test]
fn the_sand_model_has_no_directional_bias() {
    // A square column collapsing, and a ball falling beside it onto a floor: symmetric under
    // x -> -x, z -> -z and x <-> z, and so at every step after, to the last bit.
    let size = [26u32, 20, 26];
    let mut state = State::new(size).unwrap();
    state.add_box([0.0, 0.0, 0.0], [25.0, 1.0, 25.0], 1.0).unwrap();
    state.add_box([10.0, 2.0, 10.0], [15.0, 15.0, 15.0], 1.0).unwrap();
    state.add_sphere([12.5, 17.0, 12.5], 2.5, 0.8).unwrap();
    assert!(mirrored(&state, 0) && mirrored(&state, 2) && transposed(&state));
    for (repose, seq) in [(33.0, "1"), (25.0, "2"), (45.0, "2,1")] {
        let params = SimParams { repose, heuristics: Heuristic::parse_sequence(seq).unwrap(), ..Default::default() };
        let mut world = CpuWorld::new(state.clone(), params).unwrap();
        for round in 1..=6 {
            world.step_n(25);
            let s = world.state();
            let what = format!("repose {repose}, heuristics {seq}, after {} steps", 25 * round);
            assert!(mirrored(s, 0) && mirrored(s, 2), "{what}: a mirror broken");
            assert!(transposed(s), "{what}: x <-> z broken");
            assert_eq!(s.total_mass(), state.total_mass(), "{what}: mass");
        }
        assert!(world.state().mass != state.mass, "repose {repose}: the column collapsed");
    }
}

#[test]
fn a_column_collapses_to_its_angle_of_repose_and_rests() {
    // A cylinder of radius 7 and height 7 (a = 1) on the floor: in the sand model it collapses
    // into a cone whose flank lies at the angle of repose (within 2°), every velocity 0 at rest;
    // in the seed's it stands.
    use loam_core::analysis::Deposit;
    let size = [40u32, 10, 40];
    let mut state = State::new(size).unwrap();
    state.add_height_field(1.0, |x, z| if ((x - 19.5).powi(2) + (z - 19.5).powi(2)).sqrt() <= 7.0 { 7.0 } else { 0.0 }).unwrap();
    let r0 = Deposit::of(&state).radius(0.25);
    for repose in [25.0, 33.0, 40.0] {
        let mut world = CpuWorld::new(state.clone(), SimParams { repose, ..Default::default() }).unwrap();
        let steps = run_to_rest(&mut world, 3000);
        let s = world.state();
        let deposit = Deposit::of(s);
        let angle = deposit.flank_angle(0.2, 0.8).unwrap();
        eprintln!("repose {repose}: flank {angle:.2}° after {steps} steps, radius {r0:.2} -> {:.2}", deposit.radius(0.25));
        assert!((angle - repose as f64).abs() <= 2.0, "repose {repose}: flank at {angle:.2}°");
        assert!(deposit.radius(0.25) > r0 + 1.0, "repose {repose}: it ran out");
        assert!(s.velocity.iter().all(|v| *v == [0; 4]), "repose {repose}: at rest, velocity exactly 0");
        assert_eq!(s.total_mass(), state.total_mass());
    }
    let mut seed = CpuWorld::new(state.clone(), SimParams::seed()).unwrap();
    seed.step_n(300);
    assert_eq!(seed.state().mass, state.mass, "the seed's column stands as a pillar");
}

#[test]
fn in_the_sand_model_sand_below_capacity_falls_whole_and_leaves_no_trail() {
    // Issue 18: a 6³ cube of density 0.6, and a ball of density 0.8 (the drop scene's kind),
    // released in the air keep at least 90% of their mass inside their ballistic box (±1 voxel),
    // spread over at most 1.5× their height, and leave nothing above the box (no trail of flakes)
    // until they land; then they come to rest. Measured: 100% inside, no spread (the seed model:
    // 66% and 4.3×, the fidelity report).
    use loam_core::analysis::{mass_share_in_box, vertical_extent};
    let (g, dt) = (9.81f64, 1.0f64 / 60.0);
    let mut cube = State::new([14, 28, 14]).unwrap();
    cube.add_box([4.0, 20.0, 4.0], [9.0, 25.0, 9.0], 0.6).unwrap();
    let mut ball = State::new([14, 28, 14]).unwrap();
    ball.add_sphere([6.5, 22.5, 6.5], 3.5, 0.8).unwrap();
    for (what, state) in [("0.6-density cube", cube), ("0.8-density ball", ball)] {
        let (lo0, hi0, _) = vertical_extent(&state).unwrap();
        let mut world = CpuWorld::new(state.clone(), SimParams::default()).unwrap();
        for n in 1..=200u32 {
            world.step();
            let drop = g * dt * dt * (n as f64) * (n as f64 - 1.0) / 2.0;
            if drop > lo0 as f64 - 2.0 {
                break; // within two voxels of the floor
            }
            let s = world.state();
            let d = drop.round() as i64;
            let (bottom, top) = (lo0 as i64 - d - 1, hi0 as i64 - d + 1);
            let inside = mass_share_in_box(s, [0, bottom, 0], [13, top, 13]);
            let (lo, hi, _) = vertical_extent(s).unwrap();
            assert!(inside >= 0.9, "{what}, step {n}: {:.1}% inside the ballistic box", 100.0 * inside);
            assert!((hi - lo + 1) as f64 <= 1.5 * (hi0 - lo0 + 1) as f64, "{what}, step {n}: spread over {} levels", hi - lo + 1);
            assert!((hi as i64) <= top, "{what}, step {n}: sand left behind at y = {hi}, above the box's top {top}");
        }
        let steps = run_to_rest(&mut world, 3000);
        let s = world.state();
        assert_eq!(s.total_mass(), state.total_mass(), "{what}: mass exact");
        assert!(s.velocity.iter().all(|v| *v == [0; 4]), "{what}: at rest after {steps} steps, velocity exactly 0");
    }
}

#[test]
fn in_the_sand_model_dust_falls_onto_sand_at_rest_instead_of_hovering() {
    // Three mass units (5e-5 of a voxel) dropped from rest just above a resting layer of density
    // 0.5. Split into fractions, their parts round to nothing: before model::DUST_MASS they stayed
    // in mid-air until gravity's speed in them passed a third of a voxel a step (about 120
    // steps; the dust a dragged body throws hovered so for seconds). Moved by whole voxels, they
    // fall the half voxel their centre needs (about 19 steps) and join the layer; then all rests.
    let size = [8, 8, 8];
    let mut state = State::new(size).unwrap();
    state.add_box([0.0; 3], [7.0, 3.0, 7.0], 1.0).unwrap();
    state.add_box([0.0, 4.0, 0.0], [7.0, 4.0, 7.0], 0.5).unwrap();
    let (dust, below) = (state.index([4, 5, 4]), state.index([4, 4, 4]));
    let mut mass = state.mass.clone();
    mass[dust] = 3;
    let state = State::from_fields(size, mass, state.velocity.clone()).unwrap();
    let layer = state.mass[below];
    let mut world = CpuWorld::new(state.clone(), SimParams::default()).unwrap();
    let mut fell = None;
    for n in 1..=40u32 {
        world.step();
        if world.state().mass[dust] == 0 {
            fell = Some(n);
            break;
        }
    }
    let n = fell.expect("the dust has fallen within 40 steps");
    assert!(n >= 15, "it falls as gravity moves it, not at once: step {n}");
    assert_eq!(world.state().mass[below], layer + 3, "it joined the layer below");
    let steps = run_to_rest(&mut world, 600);
    let s = world.state();
    assert_eq!(s.total_mass(), state.total_mass(), "mass exact");
    assert!(s.velocity.iter().all(|v| *v == [0; 4]), "at rest after {steps} steps, velocity exactly 0");
}

#[test]
fn in_the_sand_model_a_full_ball_taller_than_the_support_window_falls_whole() {
    // The drop scene's ball: full sand, radius 8, 17 levels, more than SUPPORT_DEPTH (8). In the
    // first step its upper half has eight full, still levels under it and rests while the lower
    // half falls; it falls from the second step (`supported` asks the levels to be still), and
    // the slope rule leaves it alone meanwhile (`rests` asks the full sand under it to be still
    // as deep). Until it lands its full sand follows the ballistic path within 1.5 voxels, and
    // what lies above it is dust, at most 0.1% of the ball. Not yet met: the ball's top voxel,
    // whose sixteen full levels below all rest in the first step, slides off in that step (0.85
    // of it stays, 0.04 goes to each side) and then falls one step behind the ball, by the
    // fractional split of sand below capacity on falling full sand: it rides up to two levels
    // above the full sand for ten steps (1 voxel of mass in 2,109; before this change 15.7
    // voxels of flakes, up to 0.38 a voxel, trailed up to seven levels above the drop scene's
    // ball after 90 steps).
    let (g, dt) = (9.81f64, 1.0f64 / 60.0);
    let mut state = State::new([20, 44, 20]).unwrap();
    state.add_sphere([10.0, 32.0, 10.0], 8.0, 1.0).unwrap();
    let total = state.total_mass();
    let top0 = (0..state.len()).filter(|&i| state.mass[i] != 0).map(|i| state.position(i)[1]).max().unwrap() as f64;
    let bottom0 = (0..state.len()).filter(|&i| state.mass[i] != 0).map(|i| state.position(i)[1]).min().unwrap() as f64;
    let mut world = CpuWorld::new(state, SimParams::default()).unwrap();
    for n in 1..=200u32 {
        world.step();
        let drop = g * dt * dt * (n as f64) * (n as f64 - 1.0) / 2.0;
        if drop > bottom0 - 2.0 {
            break; // within two voxels of the floor
        }
        let s = world.state();
        let full_top = (0..s.len()).filter(|&i| s.mass[i] >= MASS_ONE).map(|i| s.position(i)[1]).max().unwrap();
        let drawn_top = (0..s.len()).filter(|&i| 2 * s.mass[i] >= MASS_ONE).map(|i| s.position(i)[1]).max().unwrap();
        let dust: u64 = (0..s.len()).filter(|&i| s.position(i)[1] > full_top).map(|i| s.mass[i] as u64).sum();
        assert!(drawn_top <= full_top + 2, "step {n}: the surface reaches y = {drawn_top}, the full sand {full_top}");
        assert!(dust * 1000 <= total, "step {n}: {:.3} voxels of mass above the ball's full top", dust as f64 / MASS_ONE as f64);
        assert!((full_top as f64 - (top0 - drop)).abs() <= 1.5, "step {n}: the ball's full top at y = {full_top}, the ballistic top at {:.1}", top0 - drop);
    }
    assert_eq!(world.state().total_mass(), total, "mass exact");
}

#[test]
fn in_the_sand_model_a_full_block_falls_whole_then_piles() {
    // A 6³ block of full sand released 20 voxels above the floor: it keeps at least 90% of its
    // mass inside its ballistic box (±1 voxel) and its height until it lands (the seed's peels:
    // `a_full_block_in_the_air_peels_layer_by_layer`), then lands, locks and comes to rest.
    use loam_core::analysis::{mass_share_in_box, vertical_extent};
    let (g, dt) = (9.81f64, 1.0f64 / 60.0);
    let mut state = State::new([14, 28, 14]).unwrap();
    state.add_box([4.0, 20.0, 4.0], [9.0, 25.0, 9.0], 1.0).unwrap();
    let mut world = CpuWorld::new(state.clone(), SimParams::default()).unwrap();
    for n in 1..=200u32 {
        world.step();
        // Step n advects with the velocity after n - 1 gravity kicks.
        let drop = g * dt * dt * (n as f64) * (n as f64 - 1.0) / 2.0;
        if drop > 18.0 {
            break; // within two voxels of the floor
        }
        let s = world.state();
        let d = drop.round() as i64;
        let inside = mass_share_in_box(s, [3, 19 - d, 3], [10, 26 - d, 10]);
        let (lo, hi, peak) = vertical_extent(s).unwrap();
        assert!(inside >= 0.9, "step {n}: {:.1}% inside the ballistic box", 100.0 * inside);
        assert!((hi - lo + 1) as f64 <= 6.0 * 1.25, "step {n}: spread over {} levels", hi - lo + 1);
        assert!(peak >= 1.0, "step {n}: still full ({peak})");
    }
    let steps = run_to_rest(&mut world, 3000);
    let s = world.state();
    assert_eq!(s.total_mass(), state.total_mass());
    assert!(s.velocity.iter().all(|v| *v == [0; 4]), "at rest after {steps} steps, velocity exactly 0");
    assert!(vertical_extent(s).unwrap().0 == 0, "it landed on the floor");
}
