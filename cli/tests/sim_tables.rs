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
#[ignore]
fn dbg_worst() {
    let tab = contact_table();
    let ys: Vec<f64> = (0..2400).map(|i| -12e-3 + (i as f64 + 0.5) * 0.01e-3).collect();
    let core = core_solves(&ys);
    for (y, c) in ys.iter().zip(&core) {
        let s = tab.lookup(*y);
        for k in 0..2 {
            let p = s.wheels[k].main().unwrap();
            let q = c.wheels[k].main_rigid().unwrap();
            if (p.rolling_radius - q.rolling_radius).abs() > 2e-6 || (s.roll - c.roll).abs() > 2e-5 {
                let tp: Vec<String> = s.wheels[k].points().iter().map(|p| format!("{:.2}/{:.4}", p.y_wheel*1e3, p.gap*1e3)).collect();
                let cp: Vec<String> = c.wheels[k].rigid.iter().map(|p| format!("{:.2}/{:.4}", p.y_wheel*1e3, p.penetration*1e3)).collect();
                eprintln!("y {:.3} k {k} droll {:.2e} dr {:.3e} tab {tp:?} core {cp:?}", y*1e3, s.roll-c.roll, p.rolling_radius-q.rolling_radius);
            }
        }
    }
    let grid = tab.params().grid;
    let g = (0..tab.len()).map(|i| grid.at(i)).collect::<Vec<_>>();
    for (y, c) in g.iter().zip(core_solves(&g)) {
        let s = tab.lookup(*y);
        if (s.delta_r - c.delta_r().unwrap()).abs() > 1e-12 { eprintln!("dr at {:.2}: {} vs {}", y*1e3, s.delta_r, c.delta_r().unwrap()); }
    }
}
