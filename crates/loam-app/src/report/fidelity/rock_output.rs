//! The report's sections on rock: silo discharge against Beverloo, rest and symmetry with rock,
//! and what rock costs (fidelity.md and fidelity.csv).

use super::output::opt;

/// The rock experiments' figures, for fidelity.md and fidelity.csv.
pub struct RockFigures<'a> {
    pub silos: &'a super::silo::SiloSet,
    pub rest: &'a super::silo::RestAndSymmetry,
    pub cost: &'a super::RockCost,
}

/// Beverloo et al. (1961) in 3D: W = C ρ √g (D − k d)^2.5, C ≈ 0.58, k ≈ 1.5 grain diameters;
/// here ρ = 1 (a voxel of sand per voxel) and d = 1 voxel.
pub fn beverloo(d: f64, g: f64) -> f64 {
    0.58 * g.sqrt() * (d - 1.5).max(0.0).powf(2.5)
}

fn ratio(a: &super::silo::Discharge, b: &super::silo::Discharge) -> Option<f64> {
    a.rate.zip(b.rate).map(|(x, y)| x / y)
}

/// The section of fidelity.md on rock: silos, rest and symmetry, and the cost of rock.
pub fn rock_section(r: &RockFigures) -> String {
    let mut s = silo_section(r.silos);
    s.push_str("\nNo target is set on these figures in this release: they measure how the sand model drains, for the work on inertia that follows.\n");
    rest_and_cost(&mut s, r);
    s
}

/// The silo table and its fits, against Beverloo (fidelity.md and silo.md).
pub fn silo_section(set: &super::silo::SiloSet) -> String {
    let model = if set.flow { "sand model with flow" } else { "sand model" };
    let until = format!("{:.0}", set.until * 100.0);
    let mut s = String::from("\n## Silo discharge (rock)\n\nA flat-bottomed silo of rock (inner width 2.5 D, at least 10 voxels; a 2-voxel wall) with a round orifice of diameter D in its 2-voxel floor, filled 1.5 widths high with full sand and drained by a sink under a 6-voxel catch chamber; MODEL, heuristic 2, dt = 1/60 s. W is the mass flow while 95% to UNTIL% of the sand remains in the silo (crossings interpolated between readbacks every 10 steps), in voxels of sand per second. Beverloo et al. (1961): W = 0.58 √g (D − 1.5)^2.5 for ρ = 1 and a grain of one voxel. Books: start + poured − drained = now at every readback.\n\n| D | width | fill | sand (voxels) | W (voxels/s) | Beverloo | W / Beverloo | t95 → tUNTIL (s) | steps | books exact |\n|---|---|---|---|---|---|---|---|---|---|\n").replace("MODEL", model).replace("UNTIL", &until);
    for d in &set.silos {
        let bev = beverloo(d.d, d.gravity);
        s.push_str(&format!(
            "| {} | {:.1} | {:.1} | {:.0} | {} | {:.1} | {} | {} → {} | {} | {} |\n",
            d.d,
            d.width,
            d.fill,
            d.start,
            opt(d.rate, 1),
            bev,
            opt(d.rate.map(|w| w / bev), 2),
            opt(d.t95, 2),
            opt(d.t_until, 2),
            d.steps,
            if d.books_exact { "yes" } else { "**no**" }
        ));
    }
    let points: Vec<(f64, f64)> = set.silos.iter().filter_map(|d| d.rate.map(|w| (d.d, w))).collect();
    s.push_str("\n| figure | measured | published |\n|---|---|---|\n");
    match super::silo::beverloo_fit(&points) {
        Some((c, k, n, err)) => s.push_str(&format!("| W ∝ (D − k)^n: n (k = {k:.2}, C = {c:.3}, rms log error {err:.3}) | {n:.2} | 2.5 (Beverloo 1961, 3D) |\n")),
        None => s.push_str("| W ∝ (D − k)^n | — (fewer than 3 silos drained) | 2.5 |\n"),
    }
    if let Some((c, n)) = loam_core::analysis::power_law_fit(&points) {
        s.push_str(&format!("| W ∝ D^n (k = 0): n (C = {c:.3}) | {n:.2} | 2.5 with k ≈ 1.5 |\n"));
    }
    let b = &set.base;
    s.push_str(&format!("| W with 3× the fill ({:.0} voxels) / W (D = {}) | {} | 1 (independent of the head, within 5–10%) |\n", set.tall.fill, b.d, opt(ratio(&set.tall, b), 3)));
    s.push_str(&format!("| W at g/4 / W at g (D = {}) | {} | 0.5 (W ∝ √g) |\n", b.d, opt(ratio(&set.weak, b), 3)));
    if points.len() == 3 {
        s.push_str("\n(Three silos fit three parameters exactly: the full run's six orifices are the measurement.)\n");
    }
    for (what, d) in [("3× the fill", &set.tall), ("g / 4", &set.weak)] {
        s.push_str(&format!("\nD = {}, {what}: {:.0} voxels of sand, W {} voxels/s, t95 → t{until} {} → {} s, {} steps, books exact: {}.\n", d.d, d.start, opt(d.rate, 1), opt(d.t95, 2), opt(d.t_until, 2), d.steps, if d.books_exact { "yes" } else { "**no**" }));
    }
    s
}

fn rest_and_cost(s: &mut String, r: &RockFigures) {
    let rest = r.rest;
    s.push_str(&format!(
        "\n## Rest and symmetry with rock\n\n| check | result |\n|---|---|\n| a 8×4×8 block dropped on a rock shelf 8 voxels above the floor, after {} steps: sand voxels still moving | {} |\n| the same: bricks active two steps later (asleep: 0) | {} |\n| an hourglass (chambers of radius 7, a neck of radius 1.5, 17×40×17) after {} steps: voxels breaking x ↔ −x, z ↔ −z, x ↔ z | {}, {}, {} |\n| the same: sand drained through the neck (voxels) | {:.1} |\n| mass exact in both | {} |\n",
        rest.shelf_steps,
        rest.shelf_moving,
        rest.shelf_active,
        rest.hourglass_steps,
        rest.hourglass_broken[0],
        rest.hourglass_broken[1],
        rest.hourglass_broken[2],
        rest.hourglass_drained,
        if rest.mass_exact { "yes" } else { "**no**" }
    ));
    let c = r.cost;
    s.push_str(&format!(
        "\n## Cost of rock\n\nThe fastest of 5 steps after the untimed steps of `loam bench`'s scenes (10 for the drops, 60 for the hourglass), same run, sand model, 64³. Rock is read only from bricks within the rock checks' reach of it (`rock_near`), and not at all in a grid without rock.\n\n| scene | ms/step | against the floor of sand | times |\n|---|---|---|---|\n| drop r10, a floor of sand | {:.2} | 1.00 | {} |\n| drop r10, a floor of rock | {:.2} | {:.2} | {} |\n| hourglass, draining | {:.2} | — | {} |\n",
        c.sand_floor_ms, c.source, c.rock_floor_ms, c.rock_floor_ms / c.sand_floor_ms, c.source, c.hourglass_ms, c.source
    ));
}

/// fidelity.csv rows of the rock experiments.
pub fn rock_csv(r: &RockFigures) -> String {
    silo_csv(r.silos)
}

/// The csv rows of a set of silos: `silo_discharge,D/fill/g,...,W,Beverloo,steps`.
pub fn silo_csv(set: &super::silo::SiloSet) -> String {
    let mut s = String::new();
    for d in set.silos.iter().chain([&set.tall, &set.weak]) {
        s.push_str(&format!("silo_discharge,D/fill/g,{}/{:.1}/{:.3},{},{:.4},{}\n", d.d, d.fill, d.gravity, opt(d.rate, 4), beverloo(d.d, d.gravity), d.steps));
    }
    s
}
