//! Tests of the quasi-static re-equilibration of stored samples (`wearcore_host::wearloop::requil`,
//! strategy `qs`, docs/wearstep.md "Re-equilibration").
//!
//! Oracles: a sample recorded by the coach model's own wheelset contact (the MBS's force laws,
//! with lateral and yaw velocities) and re-equilibrated with zero shift on the same profile is
//! the stored sample again (velocities recovered from the creepages); with a shift it is the
//! model's contact at the shifted state; a centred sample on straight track stays centred with
//! zero yaw, zero lateral creepage and equal wheel loads.
//!
//! Debug builds use the coarse creep grid and a 0.2 mm contact grid (as `sim_vehicle`).

use wearcore::table::records::{ContactRecord, WheelRecord, MAX_RECORD_CONTACTS};
use wearcore_host::sim::track::{TrackLayout, TypeCurve};
use wearcore_host::sim::vehicle::*;
use wearcore_host::wearloop::requil::{correct_wheelset, sample_rates};

fn fixture(rel: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures")).join(rel)
}

/// The coach model's tables on the standard pair (shared with the other model tests: one build
/// per test binary).
fn tables() -> SimTables<'static> {
    crate::standard_setup::sim_tables()
}

fn coach() -> VehicleParams {
    VehicleParams::read(&fixture("vehicles/coach.toml")).unwrap()
}

fn layout(radius: Option<f64>, cant: f64) -> TrackLayout {
    TrackLayout::new(&TypeCurve {
        radius,
        speed: 80.0 / 3.6,
        cant,
        curve_length: 100.0,
        transition_length: if radius.is_some() { 40.0 } else { 0.0 },
        entry_length: 30.0,
        exit_length: 30.0,
    })
    .unwrap()
}

/// The records the MBS stores for a wheelset state (`mbs::to_wheel_records`: the largest
/// contacts by normal force, ordered by `y_wheel`).
fn record(r: &WheelsetResult) -> [WheelRecord; 2] {
    core::array::from_fn(|k| {
        let mut list: Vec<_> = r.wheels[k].contacts().to_vec();
        list.sort_by(|a, b| b.normal.total_cmp(&a.normal));
        list.truncate(MAX_RECORD_CONTACTS);
        list.sort_by(|a, b| a.y_wheel.total_cmp(&b.y_wheel));
        let mut rec = WheelRecord {
            eta: r.y_rel,
            n: list.len() as u8,
            ..WheelRecord::default()
        };
        for (slot, c) in rec.contacts.iter_mut().zip(&list) {
            *slot = ContactRecord {
                normal_force: c.normal,
                creepage: c.creep,
                y_wheel: c.y_wheel,
                angle: c.angle,
            };
        }
        rec
    })
}

fn with_yaw(mut r: [WheelRecord; 2], psi: f64) -> [WheelRecord; 2] {
    for w in &mut r {
        w.yaw = psi;
    }
    r
}

/// Largest difference of the creepages (ξ, η scaled as they are; φ × r0) and of the relative
/// normal forces between two records of the same contact set.
fn difference(a: &[WheelRecord; 2], b: &[WheelRecord; 2], r0: f64) -> f64 {
    let mut d = 0.0_f64;
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.n, y.n, "contact count");
        for (p, q) in x.contacts().iter().zip(y.contacts()) {
            d = d.max((p.creepage[0] - q.creepage[0]).abs());
            d = d.max((p.creepage[1] - q.creepage[1]).abs());
            d = d.max(((p.creepage[2] - q.creepage[2]) * r0).abs());
            d = d.max((p.normal_force - q.normal_force).abs() / q.normal_force);
            assert!((p.y_wheel - q.y_wheel).abs() < 1e-12);
        }
    }
    d
}

#[test]
fn zero_shift_returns_the_stored_sample_and_a_shift_the_models_contact() {
    let lay = layout(Some(500.0), 0.09);
    let veh = Vehicle::new(&coach(), &lay, None, tables()).unwrap();
    let b = lay.boundaries();
    let s = 0.5 * (b[1] + b[2]) + veh.offsets()[0];
    let r0 = veh.params().geometry.nominal_radius;
    let kappa = lay.curvature(s);
    let v = lay.speed();
    // a dynamic sample of the leading wheelset: outward, yawed, moving
    let (y, psi, dy, dpsi) = (5.0e-3, 3.0e-3, 0.02, 0.01);
    let stored = with_yaw(
        record(&veh.wheelset_contact(0, s, y, psi, dy, dpsi).unwrap()),
        psi,
    );
    // the velocities from the creepages (r_s ≈ r0 on the tread: a small error in ψ̇)
    let (dy_r, dpsi_r) = sample_rates(&stored, v, kappa, r0);
    eprintln!("recovered ẏ {dy_r:.6} (set {dy}), ψ̇ {dpsi_r:.6} (set {dpsi})");
    assert!((dy_r - dy).abs() < 1e-9 * v, "ẏ {dy_r} vs {dy}");
    assert!((dpsi_r - dpsi).abs() < 2e-4 * v, "ψ̇ {dpsi_r} vs {dpsi}");
    let same = correct_wheelset(&veh, 0, s, stored, [0.0, 0.0]).unwrap();
    assert_eq!((same[0].eta, same[0].yaw), (y, psi));
    let d = difference(&same, &stored, r0);
    eprintln!("zero shift: largest creepage / relative force difference {d:.2e}");
    assert!(d < 2e-4, "zero shift changed the sample by {d:.2e}");
    // a shift: the model's contact at the shifted state (same velocities)
    let (sy, spsi) = (-1.5e-3, -1.0e-3);
    let moved = correct_wheelset(&veh, 0, s, stored, [sy, spsi]).unwrap();
    let direct = with_yaw(
        record(
            &veh.wheelset_contact(0, s, y + sy, psi + spsi, dy, dpsi)
                .unwrap(),
        ),
        psi + spsi,
    );
    // normal forces are scaled to the stored wheel totals
    let mut scaled = direct;
    for (k, rec) in scaled.iter_mut().enumerate() {
        let total: f64 = stored[k].contacts().iter().map(|c| c.normal_force).sum();
        let now: f64 = rec.contacts().iter().map(|c| c.normal_force).sum();
        let n = rec.n as usize;
        for c in rec.contacts.iter_mut().take(n) {
            c.normal_force *= total / now;
        }
    }
    assert!((moved[0].eta - (y + sy)).abs() < 1e-15);
    assert!((moved[1].yaw - (psi + spsi)).abs() < 1e-15);
    let d = difference(&moved, &scaled, r0);
    eprintln!("shifted: largest difference to the model's contact {d:.2e}");
    assert!(d < 2e-4, "shifted sample differs from the model by {d:.2e}");
    // and the shift changes the contact (the test can fail)
    assert!(
        moved.iter().zip(&stored).any(|(m, s)| m.n != s.n)
            || difference(&moved, &stored, r0) > 1e-3
    );
}

#[test]
fn centred_sample_on_straight_track_stays_centred() {
    let lay = layout(None, 0.0);
    let veh = Vehicle::new(&coach(), &lay, None, tables()).unwrap();
    let s = 0.5 * (lay.boundaries()[1] + lay.boundaries()[2]);
    let stored = with_yaw(
        record(&veh.wheelset_contact(1, s, 0.0, 0.0, 0.0, 0.0).unwrap()),
        0.0,
    );
    let c = correct_wheelset(&veh, 1, s, stored, [0.0, 0.0]).unwrap();
    assert_eq!((c[0].eta, c[0].yaw, c[1].yaw), (0.0, 0.0, 0.0));
    let n: Vec<f64> = c
        .iter()
        .map(|r| r.contacts().iter().map(|p| p.normal_force).sum())
        .collect();
    assert!((n[0] - n[1]).abs() < 1e-9 * n[0], "wheel loads {n:?}");
    for r in &c {
        for p in r.contacts() {
            assert!(
                p.creepage[1].abs() < 1e-12,
                "lateral creepage {}",
                p.creepage[1]
            );
        }
    }
}

/// The grouped-difference Jacobian (`requil::Jacobian`) equals the column-by-column one at
/// another state and on another curve, and the modified Newton from a neighbouring curve's
/// steady state reaches the oracle's steady state.
#[test]
fn grouped_jacobian_and_modified_newton_match_the_oracle() {
    use wearcore_host::sim::oracle::{circular_curve_equilibrium, OracleOptions};
    use wearcore_host::wearloop::requil::{full_jacobian, solve_from, Jacobian, TOLERANCE};
    let opts = OracleOptions::default();
    let (la, lb) = (layout(Some(500.0), 0.09), layout(Some(420.0), 0.09));
    let (va, vb) = (
        Vehicle::new(&coach(), &la, None, tables()).unwrap(),
        Vehicle::new(&coach(), &lb, None, tables()).unwrap(),
    );
    let mid = |l: &TrackLayout| 0.5 * (l.boundaries()[1] + l.boundaries()[2]);
    let qa = circular_curve_equilibrium(&va, &opts).unwrap();
    let jac = Jacobian::at(&va, mid(&la), &qa.q).unwrap();
    // the coach's wheelset columns fall into 4 groups (front / rear bogie pairs)
    assert_eq!(jac.colours(), 4);
    let mut q = qa.q;
    for (i, d) in [0.4e-3, 0.3e-3, -0.2e-3, 0.5e-3].iter().enumerate() {
        q[2 * i] += d;
        q[2 * i + 1] += 0.1 * d;
    }
    let (g, f) = (
        jac.refresh(&vb, mid(&lb), &q).unwrap(),
        full_jacobian(&vb, mid(&lb), &q).unwrap(),
    );
    let big = f.amax();
    let d = (g - f).amax();
    eprintln!("grouped vs full Jacobian: {d:.2e} of {big:.2e}");
    assert!(
        d <= 1e-7 * big,
        "grouped Jacobian differs by {d:.2e} (of {big:.2e})"
    );
    let qb = circular_curve_equilibrium(&vb, &opts).unwrap();
    let (qn, res, st) = solve_from(&vb, mid(&lb), qa.q, &jac).unwrap();
    let diff = qn
        .iter()
        .zip(&qb.q)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    eprintln!(
        "modified Newton R500 -> R420: {} iterations, {} refreshes, {} evaluations; \
         |q - q_oracle| {diff:.2e}, residual {res:.1e}",
        st.iterations, st.refreshes, st.evaluations
    );
    assert!(res < 1e-6);
    assert!(
        diff < 100.0 * TOLERANCE,
        "steady states differ by {diff:.2e}"
    );
    // the start was not the solution (the test can fail)
    assert!(qa.q.iter().zip(&qb.q).any(|(a, b)| (a - b).abs() > 1e-5));
}
