//! Braking in the look-up table and the onboard estimator (docs/lut.md "Versions",
//! docs/onboard.md "Braking").
//!
//! Oracles:
//! - a stored version-1 table (`fixtures/onboard/onboard.v1.lut`: `onboard.lut` as the
//!   version-1 writer produced it before braking existed) reads with braking 0 and equals the
//!   version-2 `onboard.lut` in every key, weight, rail point and record, bit for bit;
//! - the onboard estimator on the version-1 and on the version-2 table reaches the firmware's
//!   digest (`core/firmware/src/expected.rs`, recorded before braking existed): braking 0 and
//!   the format change leave the physics unchanged;
//! - hand-computed classifications against a table with two braking levels.

use crate::{fw_expected as expected, fw_replay as replay};

use expected::{C, F, GRID, M, N, R};
use wearcore::contact::wheelset::{TrackGeometry, WheelsetGeometry};
use wearcore::onboard::estimator::{
    classify, ClassifyParams, Estimator, EstimatorWork, UsageRecord,
};
use wearcore::table::format::{self, Quantisation, RailPoints, Table, TableSpec};
use wearcore::table::records::{CurveInfo, CurveSamples, SliceSamples, TypeCurveKey, WheelRecord};
use wearcore::wear::Lubrication;
use wearcore_host::setup::{self, LoadOptions};
use wearcore_tests::fixture;

fn read(rel: &str) -> Vec<u8> {
    std::fs::read(fixture(rel)).unwrap()
}

#[test]
fn stored_version_1_table_reads_with_braking_zero() {
    let (b1, b2) = (read("onboard/onboard.v1.lut"), read("onboard/onboard.lut"));
    let (t1, t2) = (Table::parse(&b1).unwrap(), Table::parse(&b2).unwrap());
    // onboard.lut has one rail per curve: written as version 2 also since version 3 exists
    assert_eq!(
        (t1.version(), t2.version()),
        (1, format::VERSION_SAME_RAILS)
    );
    assert_eq!((format::VERSION_SAME_RAILS, format::VERSION), (2, 3));
    // Version 2 adds 8 bytes per curve-directory entry and nothing else.
    assert_eq!(b2.len(), b1.len() + 8 * t1.curves());
    assert_eq!(
        (t1.curves(), t1.rails(), t1.wheels()),
        (t2.curves(), t2.rails(), t2.wheels())
    );
    assert_eq!(t1.quantisation(), t2.quantisation());
    assert_eq!(t1.wheelset(), t2.wheelset());
    assert_eq!(t1.track(), t2.track());
    for i in 0..t1.rails() {
        assert!(t1.rail_points(i).unwrap().eq(t2.rail_points(i).unwrap()));
    }
    for i in 0..t1.curves() {
        let (a, b) = (t1.curve(i).unwrap(), t2.curve(i).unwrap());
        assert_eq!(a.info().key.braking, 0.0);
        assert_eq!(a.info(), b.info());
        assert_eq!(t2.find(&a.info().key), Some(i));
        assert_eq!(a.samples(), b.samples());
        for s in 0..a.samples() {
            for w in 0..a.wheels() {
                assert_eq!(a.record(w, s), b.record(w, s));
            }
        }
    }
    // Truncated or corrupted version-1 tables are errors.
    assert!(Table::parse(&b1[..b1.len() - 1]).is_err());
    let mut bad = b1.clone();
    let last = bad.len() - 3;
    bad[last] ^= 0x40;
    assert!(matches!(
        Table::parse(&bad),
        Err(format::LutError::PayloadCrc { .. })
    ));
}

/// The onboard configuration replayed from a fresh estimator on `table` (the state
/// `onboard.state` is a fresh estimator's save, so this is the firmware's run).
fn replay_digest(table: &'static [u8]) -> (u64, u32, (u32, u32)) {
    let fine = setup::load_profile(
        &fixture("profiles/s1002.prw"),
        Some(wearcore_host::formats::ProfileKind::Wheel),
        &LoadOptions::default(),
    )
    .unwrap()
    .profile;
    let wheel = crate::firmware::onboard_wheel(&fine);
    let mut est = Box::new(Estimator::<N>::new(table, &wheel, expected::params()).unwrap());
    let mut work: Box<EstimatorWork<N, M, C, F, R>> = Box::new(EstimatorWork::empty());
    work.init_grid(&GRID).unwrap();
    for r in replay::records(replay::REPLAY_CSV) {
        est.push(&r.unwrap(), &mut work).unwrap();
    }
    (
        est.profile_digest(),
        est.steps(),
        (est.records(), est.rejected()),
    )
}

#[test]
fn estimator_digest_is_unchanged_on_both_versions() {
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(|| {
            let v1: &'static [u8] = Box::leak(read("onboard/onboard.v1.lut").into_boxed_slice());
            let v2: &'static [u8] = Box::leak(read("onboard/onboard.lut").into_boxed_slice());
            let want = (
                expected::EXPECTED_DIGEST,
                expected::EXPECTED_STEPS,
                expected::EXPECTED_RECORDS,
            );
            assert_eq!(replay_digest(v1), want, "version-1 table");
            assert_eq!(replay_digest(v2), want, "version-2 table");
        })
        .unwrap()
        .join()
        .unwrap();
}

/// A table of straight 30 m/s curves, one per braking level in `levels` (else equal keys).
fn braking_table(levels: &[f64]) -> Vec<u8> {
    let y: Vec<f64> = (0..12).map(|i| -0.035 + i as f64 * 0.006).collect();
    let z: Vec<f64> = y.iter().map(|y| -3.3 * y * y).collect();
    let rails = [RailPoints { y: &y, z: &z }];
    let spec = TableSpec {
        wheelset: WheelsetGeometry::default(),
        track: TrackGeometry::default(),
        rails: &rails,
        wheels: 2,
        quantisation: Quantisation::F64,
    };
    let recs = [WheelRecord::default(); 2];
    let views: Vec<SliceSamples> = levels
        .iter()
        .map(|&braking| SliceSamples {
            info: CurveInfo {
                key: TypeCurveKey {
                    curvature: 0.0,
                    speed: 30.0,
                    cant: 0.0,
                    rail: [0, 0],
                    friction: 0.3,
                    lubrication: [Lubrication::Natural; 2],
                    braking,
                },
                weight: 1.0 / levels.len() as f64,
                sample_spacing: 2.9,
            },
            wheels: 2,
            records: &recs,
        })
        .collect();
    let dyns: Vec<&dyn CurveSamples> = views.iter().map(|v| v as &dyn CurveSamples).collect();
    let mut buf = vec![0u8; format::encoded_len(&spec, &dyns).unwrap()];
    format::write(&mut buf, &spec, &dyns).unwrap();
    buf
}

fn rec(braking: f64) -> UsageRecord {
    UsageRecord {
        distance: 100.0,
        speed: 30.0,
        curvature: 0.0,
        cant: 0.0,
        lubricated: 0,
        braking,
    }
}

#[test]
fn classification_picks_the_nearest_braking_level() {
    let bytes = braking_table(&[0.0, 0.5, 1.0]);
    let t = Table::parse(&bytes).unwrap();
    let p = ClassifyParams::default();
    assert_eq!(p.braking_scale, 0.25);
    for (b, curve) in [
        (f64::NAN, 0),
        (-0.4, 0),
        (0.0, 0),
        (0.24, 0),
        (0.26, 1),
        (0.5, 1),
        (0.74, 1),
        (0.76, 2),
        (2.0, 2),
    ] {
        let c = classify(&t, &rec(b), &p).unwrap();
        assert_eq!(c.curve, curve, "braking {b}");
        assert_eq!(c.members, 1 << curve, "braking {b}");
        // Metric: the braking term ((a − a_i)/s_a)² alone.
        let a = rec(b).braking_or_zero();
        let want = (a - [0.0, 0.5, 1.0][curve]).abs() / 0.25;
        assert!(
            (c.metric - want).abs() < 1e-12,
            "{b}: {} vs {want}",
            c.metric
        );
        // The range box spans 0 … 1 m/s² + 0.5 · 0.25.
        assert_eq!(c.out_of_range, a > 1.125, "braking {b}");
    }
    // Exactly halfway: a tie, split by design weight (equal here).
    let c = classify(&t, &rec(0.25), &p).unwrap();
    assert_eq!((c.curve, c.members), (0, 0b11));
    // A table without braking curves: every record goes to the braking-0 curve; braking
    // above half a scale unit is outside the table's range.
    let bytes = braking_table(&[0.0]);
    let t = Table::parse(&bytes).unwrap();
    for (b, out) in [(f64::NAN, false), (0.1, false), (0.2, true), (1.5, true)] {
        let c = classify(&t, &rec(b), &p).unwrap();
        assert_eq!((c.curve, c.out_of_range), (0, out), "braking {b}");
    }
    // Invalid: above 5 m/s² or infinite.
    assert!(classify(&t, &rec(5.5), &p).is_err());
    assert!(classify(&t, &rec(f64::INFINITY), &p).is_err());
}
