//! Tests of the simulation lookup tables (`wearcore_cli::sim::tables`, docs/simulation_tables.md).
//!
//! Oracles: the core's rigid contact solve (`ContactGeometry::solve`) at and between the grid
//! points on S1002 / UIC60 1:40 (fixtures), mirror symmetry, Hertz's single-contact approach and
//! the core's Winkler split for two-point contact; direct FASTSIM (`Fastsim<NX, NY>`) at
//! pseudo-random inputs, Kalker's linear theory (`Fx = −G c² C11 ξ`, `Fy = −G c² C22 η`), and the
//! exact properties `F(0) = 0`, `|F| ≤ μN`, `|F| → μN` at large translational creepage, and the
//! CONTACT sign (positive ξ gives negative Fx on the wheel).
//!
//! Debug builds use a coarse creep grid and a 0.2 mm contact grid to stay fast; release builds the
//! default tables (the figures quoted in docs/simulation_tables.md are from release runs).

use std::sync::OnceLock;

use wearcore::contact::{ContactGeometry, ContactWork, WheelsetContact};
use wearcore::fastsim::{Bound, Fastsim, FastsimInput};
use wearcore::geometry::LateralGrid;
use wearcore::hertz::{self, HertzLimits, Material};
use wearcore::kalker;
use wearcore_cli::commands::geometry::Setup;
use wearcore_cli::commands::TrackArgs;
use wearcore_cli::setup::CAPACITY;
use wearcore_cli::sim::tables::*;

const RELEASE: bool = !cfg!(debug_assertions);

/// xorshift64 in [0, 1).
fn rng(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

fn setup() -> &'static Setup {
    static S: OnceLock<Setup> = OnceLock::new();
    S.get_or_init(|| {
        let fx = |r: &str| {
            std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/profiles"))
                .join(r)
        };
        let t = TrackArgs {
            rail_canted: false,
            inclination: None, // 1:40
            gauge: 1435.0,
            flange_back: 1360.0,
            radius: 460.0,
            smooth: None,
        };
        Setup::load(&fx("s1002.prw"), &fx("uic60.prr"), None, None, &t).unwrap()
    })
}

fn geo() -> ContactGeometry<'static, CAPACITY> {
    setup().geometry().unwrap()
}

fn contact_params() -> ContactTableParams {
    let mut p = ContactTableParams::default();
    if !RELEASE {
        p.grid.step = 0.2e-3;
    }
    p
}

fn contact_table() -> &'static ContactTable {
    static T: OnceLock<ContactTable> = OnceLock::new();
    T.get_or_init(|| {
        let t0 = std::time::Instant::now();
        let t = ContactTable::build(&geo(), &contact_params()).unwrap();
        eprintln!(
            "contact table: {} positions, built in {:?}, {} bytes",
            t.len(),
            t.elapsed_since(t0),
            t.memory_bytes()
        );
        t
    })
}

trait Elapsed {
    fn elapsed_since(&self, t0: std::time::Instant) -> std::time::Duration;
}
impl Elapsed for ContactTable {
    fn elapsed_since(&self, t0: std::time::Instant) -> std::time::Duration {
        t0.elapsed()
    }
}

/// Core rigid solves on `ys` (warm-started in order).
fn core_solves(ys: &[f64]) -> Vec<WheelsetContact> {
    let g = geo();
    let mut work = Box::new(ContactWork::<1024, 1024>::new());
    let mut prev = 0.0;
    ys.iter()
        .map(|&y| {
            let c = g.solve(y, [0.0, 0.0], prev, &mut work).unwrap();
            prev = c.roll;
            c
        })
        .collect()
}

#[test]
fn contact_table_reproduces_core_at_grid_points() {
    let tab = contact_table();
    let grid = tab.params().grid;
    let ys: Vec<f64> = (0..tab.len()).map(|i| grid.at(i)).collect();
    let core = core_solves(&ys);
    let sep = tab.detection_separation();
    let mut max_dev = 0.0f64;
    for (y, c) in ys.iter().zip(&core) {
        let s = tab.lookup(*y);
        assert!(!s.out_of_range);
        max_dev = max_dev.max((s.roll - c.roll).abs());
        max_dev = max_dev.max((s.height - c.height).abs());
        max_dev = max_dev.max((s.delta_r - c.delta_r().unwrap()).abs());
        for k in 0..2 {
            let act: Vec<&TablePoint> = s.wheels[k].active(sep).collect();
            let rig = &c.wheels[k].rigid;
            assert_eq!(act.len(), rig.len(), "contact count at y = {y}, wheel {k}");
            for (p, q) in act.iter().zip(rig.iter()) {
                for (a, b) in [
                    (p.y_wheel, q.y_wheel),
                    (p.y_rail, q.y_rail),
                    (p.angle, q.angle),
                    (p.rolling_radius, q.rolling_radius),
                    (p.gap, q.penetration),
                    (p.curv_wheel * 1e-3, q.curv_wheel * 1e-3),
                    (p.curv_rail * 1e-3, q.curv_rail * 1e-3),
                ] {
                    max_dev = max_dev.max((a - b).abs());
                }
            }
        }
    }
    eprintln!("grid points: max deviation from independent core solves {max_dev:.3e}");
    // Independent warm starts converge within the core's solver tolerances.
    assert!(max_dev < 2e-7);
    // Bitwise against the core's own sweep at the table's tracking separation.
    let mut g = geo();
    g.params.separation = tab.params().separation;
    let mut work = Box::new(ContactWork::<1024, 1024>::new());
    let mut sweep = Vec::new();
    wearcore::geometry::sweep(&g, &grid, [0.0, 0.0], &mut work, |_, c| sweep.push(c.clone())).unwrap();
    for (y, c) in ys.iter().zip(&sweep) {
        let s = tab.lookup(*y);
        assert_eq!((s.roll, s.height), (c.roll, c.height));
        for k in 0..2 {
            // Gaps are shifted so that the smallest is exactly 0 (the core's is ~1e-12).
            let gmin = c.wheels[k].main_rigid().unwrap().penetration;
            let act: Vec<_> = s.wheels[k]
                .active(sep)
                .map(|p| (p.y_wheel, p.y_rail, p.angle, p.rolling_radius, p.curv_wheel, p.curv_rail))
                .collect();
            let rig: Vec<_> = c.wheels[k]
                .rigid
                .iter()
                .filter(|p| p.penetration - gmin <= sep)
                .map(|p| (p.y_wheel, p.y_rail, p.angle, p.rolling_radius, p.curv_wheel, p.curv_rail))
                .collect();
            assert_eq!(act, rig, "y = {y}");
            let rig_pts = c.wheels[k].rigid.iter().filter(|p| p.penetration - gmin <= sep);
            for (p, q) in s.wheels[k].active(sep).zip(rig_pts) {
                assert!((p.gap - (q.penetration - gmin)).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn contact_table_between_grid_points() {
    let tab = contact_table();
    let grid = tab.params().grid;
    let n = tab.len() - 1;
    // Midpoints and quarter points of every interval.
    let ys: Vec<f64> = (0..n)
        .flat_map(|i| [0.25, 0.5, 0.75].map(|l| grid.at(i) + l * grid.step))
        .collect();
    let core = core_solves(&ys);
    let ends = core_solves(&(0..=n).map(|i| grid.at(i)).collect::<Vec<_>>());
    let (mut e_roll, mut e_yw, mut e_ang, mut e_r, mut e_h) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut skipped = 0;
    for (j, (y, c)) in ys.iter().zip(&core).enumerate() {
        let i = j / 3;
        // Skip intervals where the core's main contact of a wheel jumps (a contact jump lies
        // inside: rigid geometry is discontinuous there, the table resolves it to one step).
        let jumps = (0..2).any(|k| {
            let a = ends[i].wheels[k].main_rigid().unwrap().y_wheel;
            let b = ends[i + 1].wheels[k].main_rigid().unwrap().y_wheel;
            let m = c.wheels[k].main_rigid().unwrap().y_wheel;
            (a - b).abs() > 0.5e-3 || (a - m).abs() > 0.5e-3 || (b - m).abs() > 0.5e-3
        });
        if jumps {
            skipped += 1;
            continue;
        }
        let s = tab.lookup(*y);
        e_roll = e_roll.max((s.roll - c.roll).abs());
        e_h = e_h.max((s.height - c.height).abs());
        for k in 0..2 {
            let p = s.wheels[k].main().unwrap();
            let q = c.wheels[k].main_rigid().unwrap();
            e_yw = e_yw.max((p.y_wheel - q.y_wheel).abs());
            e_ang = e_ang.max((p.angle - q.angle).abs());
            e_r = e_r.max((p.rolling_radius - q.rolling_radius).abs());
        }
    }
    eprintln!(
        "between grid points ({} of {} samples in jump intervals skipped): roll {e_roll:.2e} rad, height {e_h:.2e} m, y_wheel {:.4} mm, angle {e_ang:.2e} rad, radius {:.2e} mm",
        skipped,
        ys.len(),
        e_yw * 1e3,
        e_r * 1e3
    );
    let f = if RELEASE { 1.0 } else { 4.0 }; // errors grow with the step squared
    assert!(e_roll < 4e-5 * f);
    assert!(e_yw < 0.03e-3 * f);
    assert!(e_ang < 2e-3 * f);
    assert!(e_r < 0.04e-3 * f);
    assert!(e_h < 3e-5 * f);
    assert!(skipped < ys.len() / 10);
}

#[test]
fn contact_table_mirror_symmetry_and_range() {
    let tab = contact_table();
    let mut st = 7u64;
    let mut dev = 0.0f64;
    for _ in 0..400 {
        let y = (rng(&mut st) - 0.5) * 24e-3;
        let (a, b) = (tab.lookup(y), tab.lookup(-y));
        assert!((a.roll + b.roll).abs() < 1e-8, "roll at {y}");
        assert!((a.height - b.height).abs() < 1e-9);
        assert!((a.delta_r + b.delta_r).abs() < 1e-8);
        for k in 0..2 {
            let (p, q) = (a.wheels[k].points(), b.wheels[1 - k].points());
            assert_eq!(p.len(), q.len(), "point count at y = {y}");
            for (p, q) in p.iter().zip(q) {
                for (u, v) in [
                    (p.y_wheel, q.y_wheel),
                    (p.y_rail, q.y_rail),
                    (p.angle, q.angle),
                    (p.rolling_radius, q.rolling_radius),
                    (p.gap, q.gap),
                ] {
                    dev = dev.max((u - v).abs());
                }
            }
        }
    }
    // The core is mirror-symmetric to its solver tolerance (independent warm starts of the
    // left-to-right sweep at y and −y).
    eprintln!("mirror symmetry: max deviation {dev:.2e}");
    assert!(dev < 1e-6);
    // Clamped beyond the table, flagged.
    let grid = tab.params().grid;
    let end = tab.lookup(grid.at(tab.len() - 1));
    let out = tab.lookup(20e-3);
    assert!(out.out_of_range && !end.out_of_range);
    assert_eq!((out.roll, out.wheels), (end.roll, end.wheels));
    assert!(tab.lookup(-20e-3).out_of_range);
}

/// Left wheel: a contact on the flange side of the wheel (y_wheel < −25 mm: flange root/flange).
fn is_flange(y_wheel: f64) -> bool {
    y_wheel < -25e-3
}

#[test]
fn flange_contact_appears_where_the_core_finds_it_and_does_not_flicker() {
    let tab = contact_table();
    let sep = tab.detection_separation();
    let grid = tab.params().grid;
    let ys: Vec<f64> = (0..tab.len()).map(|i| grid.at(i)).filter(|y| *y >= 0.0).collect();
    let core = core_solves(&ys);
    let first_core = ys
        .iter()
        .zip(&core)
        .find(|(_, c)| c.wheels[0].rigid.iter().any(|p| is_flange(p.y_wheel)))
        .map(|(y, _)| *y)
        .unwrap();
    let first_tab = ys
        .iter()
        .find(|&&y| tab.lookup(y).wheels[0].active(sep).any(|p| is_flange(p.y_wheel)))
        .copied()
        .unwrap();
    eprintln!("flange-side contact first at y = {:.2} mm (core), {:.2} mm (table)", first_core * 1e3, first_tab * 1e3);
    assert_eq!(first_core, first_tab);
    // Fine sweep 0 … 12 mm, 50 kN: the flange-side load share is continuous and switches on once.
    let (mut prev, mut max_jump, mut switches) = (0.0f64, 0.0f64, 0);
    let mut on = false;
    let mut first_loaded = None;
    for j in 0..=2400 {
        let y = j as f64 * 0.005e-3;
        let w = tab.lookup(y).wheels[0];
        let sp = split_load(&w, 50e3, LoadBasis::Normal).unwrap();
        let flange: f64 = w
            .points()
            .iter()
            .zip(sp.loads())
            .filter(|(p, _)| is_flange(p.y_wheel))
            .map(|(_, l)| *l)
            .sum::<f64>()
            / 50e3;
        let now = flange > 0.0;
        if now != on {
            switches += 1;
            on = now;
            first_loaded.get_or_insert(y);
        }
        max_jump = max_jump.max((flange - prev).abs());
        prev = flange;
    }
    eprintln!(
        "flange load share: loaded from y = {:.3} mm, {switches} switch(es), largest change per 5 µm step {:.4}",
        first_loaded.unwrap() * 1e3,
        max_jump
    );
    assert_eq!(switches, 1, "flange contact flickers");
    assert!(max_jump < if RELEASE { 0.02 } else { 0.05 });
    assert!(prev > 0.99, "flange carries the load at 12 mm");
}

#[test]
fn load_split_single_contact_is_hertz() {
    let tab = contact_table();
    let g = geo();
    let (m, lim) = (g.params.material, g.params.hertz_limits);
    let w = tab.lookup(1.0e-3).wheels[0];
    assert_eq!(w.points().len(), 1);
    let p = w.points()[0];
    for n in [1e3, 50e3, 150e3] {
        let sp = split_load(&w, n, LoadBasis::Normal).unwrap();
        let cg = p.angle.cos();
        let dh = hertz::approach_for(cg / (2.0 * p.rolling_radius), 0.5 * (p.curv_wheel - p.curv_rail), n, &m, &lim).unwrap();
        assert!((sp.approach * cg - dh).abs() < 1e-9 * dh);
        assert!((sp.loads()[0] - n).abs() < 1e-9 * n);
        let sv = split_load(&w, n, LoadBasis::Vertical).unwrap();
        assert!((sv.loads()[0] * cg - n).abs() < 1e-9 * n);
    }
    // Semi-axes scale as N^{1/3}.
    let h = hertz::solve(p.angle.cos() / (2.0 * p.rolling_radius), 0.5 * (p.curv_wheel - p.curv_rail), 8e3, &m, &lim).unwrap();
    assert!((p.hertz_a1 * 20.0 - h.a).abs() < 1e-12 && (p.hertz_b1 * 20.0 - h.b).abs() < 1e-12);
    // Two-point helper: equal contacts, equal gaps share equally; a gap beyond δ carries nothing.
    let (d, l) = hertz_load_split(&[0.0, 0.0], &[1.0, 1.0], &[1e-7, 1e-7], 2e3, LoadBasis::Normal).unwrap();
    assert!((l[0] - 1e3).abs() < 1e-9 && (l[1] - 1e3).abs() < 1e-9);
    assert!((d - 1e-7 * 1e3f64.powf(2.0 / 3.0)).abs() < 1e-15);
    let (d, l) = hertz_load_split(&[0.0, 1.0], &[1.0, 1.0], &[1e-7, 1e-7], 2e3, LoadBasis::Normal).unwrap();
    assert!(l[1] == 0.0 && d < 1.0);
}

#[test]
fn load_split_vs_core_winkler() {
    // Tread / flange-root two-point contact of the left wheel (S1002 / UIC60 1:40, 50 kN). Where
    // the gap between the two rigid points stays below δ the core's Winkler layer makes one wide
    // patch; the comparable quantity is the load-weighted lateral position of the contact
    // (Winkler: the patch centroids; table: the Hertz split over the rigid points) and δ.
    let tab = contact_table();
    let g = geo();
    let mut work = Box::new(ContactWork::<1024, 1024>::new());
    let load = 50e3;
    let (mut worst_pos, mut worst_delta) = (0.0f64, 0.0f64);
    for y in [4.0e-3, 4.6e-3, 4.8e-3, 5.0e-3, 5.2e-3, 5.4e-3, 6.0e-3] {
        let w = tab.lookup(y).wheels[0];
        let sp = split_load(&w, load, LoadBasis::Normal).unwrap();
        let c = g.solve(y, [load, load], 0.0, &mut work).unwrap();
        let fl = &c.wheels[0].flexible;
        let core_pos: f64 = fl.iter().map(|p| p.load * p.y_wheel).sum::<f64>() / load;
        let tab_pos: f64 = w.points().iter().zip(sp.loads()).map(|(p, l)| l * p.y_wheel).sum::<f64>() / load;
        let flange_share: f64 = w
            .points()
            .iter()
            .zip(sp.loads())
            .filter(|(p, _)| is_flange(p.y_wheel))
            .map(|(_, l)| *l)
            .sum::<f64>()
            / load;
        eprintln!(
            "y = {:.1} mm: table {} point(s), flange-root share {:.3}, mean y_wheel {:.2} mm, δ {:.4} mm; core Winkler {} patch(es), mean y_wheel {:.2} mm, δ {:.4} mm",
            y * 1e3,
            w.points().len(),
            flange_share,
            tab_pos * 1e3,
            sp.approach * 1e3,
            fl.len(),
            core_pos * 1e3,
            c.wheels[0].approach * 1e3
        );
        worst_pos = worst_pos.max((tab_pos - core_pos).abs());
        worst_delta = worst_delta.max((sp.approach / c.wheels[0].approach - 1.0).abs());
        // Each Hertz contact carries the Hertz load of its own normal approach.
        for (p, l) in w.points().iter().zip(sp.loads()) {
            let d = (sp.approach - p.gap) * p.angle.cos();
            if *l > 0.0 {
                assert!((p.hertz_delta1 * l.powf(2.0 / 3.0) - d).abs() < 1e-9 * d);
            } else {
                assert!(d <= 0.0);
            }
        }
    }
    eprintln!("table (Hertz) vs core (Winkler): mean position within {:.2} mm, δ within {:.1} %", worst_pos * 1e3, worst_delta * 100.0);
    assert!(worst_pos < 1.5e-3);
    assert!(worst_delta < 0.2);
}
