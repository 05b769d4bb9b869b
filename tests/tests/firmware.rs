//! Host side of the firmware harness (docs/onboard.md, issue 6 §3). The firmware
//! (`core/firmware`, run under QEMU mps2-an386 by `.ci/run`, section "firmware") restores
//! `fixtures/onboard/onboard.state` on `fixtures/onboard/onboard.lut`, replays
//! `fixtures/onboard/replay.csv` through the onboard configuration of `expected.rs`
//! (`Estimator<136>` + `EstimatorWork<136, 131, 160, 96>`, a 1 mm wheel, coarse rails:
//! the 64 KiB budget of issue 6 §4) and compares the profile digest with
//! `core/firmware/src/expected.rs`. This test does the same on the build host, independently:
//! it includes the firmware's parser (`core/firmware/src/replay.rs`) and `expected.rs` verbatim
//! (`#[path]`), checks the parser against a plain std parse of the same file, runs the replay
//! through `Estimator` on x86_64 and asserts the digest and counters equal the firmware's
//! constants. Host and target each compute the digest; equality of both with the constant is
//! the bit-identity check (libm and plain IEEE arithmetic give the same bits on both). It also
//! rebuilds the onboard fixtures from `short.lut` and the S1002 file.

use crate::{fw_expected as expected, fw_replay as replay, fw_sensors as sensors};
use wearcore::onboard::rawlog::RawLog;
use wearcore::onboard::sensors::FrontEnd;

use expected::{C, F, GRID, M, N, R};
use wearcore::capacity::{OnboardEstimator, OnboardEstimatorWork, HOST_POINTS, HOST_WEAR_BINS};
use wearcore::onboard::estimator::{Estimator, EstimatorWork, UsageRecord};
use wearcore::profile::{Profile, ProfileKind};
use wearcore::wear::WearGrid;
use wearcore_host::setup::{self, LoadOptions};
use wearcore_host::wearloop::usage::read_usage;
use wearcore_tests::fixture;

/// Rails of `onboard.lut`: points at least 0.6 mm apart along the rail, head only (16 mm below
/// the top: the gauge point is 14 mm down).
const RAIL_STEP: f64 = 0.6e-3;
const RAIL_DEPTH: f64 = 16e-3;

/// `fixtures/onboard/onboard.lut` and `onboard.state` from `short.lut` and the CLI's S1002:
/// the table with its rails thinned to the head every 0.6 mm of arc
/// ([`wearcore_host::lut_build::with_coarse_rails`]), and the
/// state slot (seq 0) of a fresh `Estimator<N>` on it with the S1002 resampled every 1 mm on
/// the grid `k·1 mm` (`setup::resample_aligned`). Regenerated with `WEARCORE_REGEN_REPLAY=1`
/// (as the replay, fixtures/onboard/README.md); otherwise the files must equal them byte for
/// byte.
#[test]
fn onboard_fixtures_are_reproducible() {
    let short = std::fs::read(fixture("onboard/short.lut")).unwrap();
    let table = wearcore_host::lut_build::with_coarse_rails(&short, RAIL_STEP, RAIL_DEPTH).unwrap();
    let t = wearcore::table::format::Table::parse(&table).unwrap();
    for i in 0..t.rails() {
        assert!(t.rail_points(i).unwrap().len() <= R, "rail {i} exceeds R");
    }
    let fine = setup::load_profile(
        &fixture("profiles/s1002.prw"),
        Some(wearcore_host::formats::ProfileKind::Wheel),
        &LoadOptions::default(),
    )
    .unwrap()
    .profile;
    let wheel = onboard_wheel(&fine);
    let tb: &'static [u8] = Box::leak(table.clone().into_boxed_slice());
    let est = Estimator::new(tb, &wheel, expected::params()).unwrap();
    let mut slot = vec![0u8; 16_384];
    let n = est.save(0, &mut slot).unwrap();
    let (lut, st) = (
        fixture("onboard/onboard.lut"),
        fixture("onboard/onboard.state"),
    );
    if std::env::var_os("WEARCORE_REGEN_REPLAY").is_some() {
        std::fs::write(&lut, &table).unwrap();
        std::fs::write(&st, &slot[..n]).unwrap();
    }
    assert!(
        std::fs::read(&lut).unwrap() == table,
        "fixtures/onboard/onboard.lut differs"
    );
    assert!(
        std::fs::read(&st).unwrap() == slot[..n],
        "fixtures/onboard/onboard.state differs"
    );
    println!(
        "onboard.lut {} B (rails {:?} points), onboard.state {} B (wheel {} points)",
        table.len(),
        (0..t.rails())
            .map(|i| t.rail_points(i).unwrap().len())
            .collect::<Vec<_>>(),
        n,
        wheel.len()
    );
}

/// The onboard wheel: the S1002 as the CLI loads it (0.05 mm), its heights on the edges of the
/// graded wear grid [`GRID`] (159 knots: 0.5 mm on −42 … +22 mm, 2 mm on the flange back,
/// 2.375 mm on the field side), so that its knot intervals are the wear bins.
pub(crate) fn onboard_wheel(fine: &wearcore_host::setup::CliProfile) -> Box<Profile<N>> {
    let ys: Vec<f64> = (0..=M).map(|k| GRID.edge(k)).collect();
    assert!(
        (ys[0] - fine.y_min()).abs() < 1e-9 && (ys[M] - fine.y_max()).abs() < 1e-9,
        "the grid spans the wheel"
    );
    let zs: Vec<f64> = ys.iter().map(|&y| fine.height(y).unwrap()).collect();
    Box::new(Profile::from_slices(ProfileKind::Wheel, &ys, &zs).unwrap())
}

/// The firmware embeds the fixture files themselves (not copies).
#[test]
fn firmware_embeds_the_fixtures() {
    let read = |p: &str| std::fs::read(fixture(p)).unwrap();
    assert!(replay::TABLE == read("onboard/onboard.lut").as_slice());
    assert!(replay::INITIAL_STATE == read("onboard/onboard.state").as_slice());
    assert!(replay::REPLAY_CSV.as_bytes() == read("onboard/replay.csv").as_slice());
}

/// Bit identity of two records (NaN == NaN).
fn same(a: &UsageRecord, b: &UsageRecord) -> bool {
    a.distance.to_bits() == b.distance.to_bits()
        && a.speed.to_bits() == b.speed.to_bits()
        && a.curvature.to_bits() == b.curvature.to_bits()
        && a.cant.to_bits() == b.cant.to_bits()
        && a.lubricated == b.lubricated
}

/// The firmware's parser gives the records of the CLI's std usage-log reader, bit for bit.
#[test]
fn firmware_parser_matches_a_std_parse() {
    let text = std::fs::read_to_string(fixture("onboard/replay.csv")).unwrap();
    assert_eq!(text.lines().next(), Some(replay::HEADER));
    let want = read_usage(&fixture("onboard/replay.csv")).unwrap();
    let got: Vec<UsageRecord> = replay::records(&text).map(|r| r.unwrap()).collect();
    assert_eq!(got.len(), want.len());
    assert_eq!(got.len(), 413);
    assert!(got.iter().zip(&want).all(|(a, b)| same(a, b)));
    // Errors, not panics, on malformed input.
    assert_eq!(
        replay::records("x\n1,2,3,4,0\n").next(),
        Some(Err(replay::ReplayError::Header))
    );
    let bad = format!(
        "{}\n1,2,3,4,0\n1,2,3\n1,2,x,4,0\n1,2,3,4,0,5\n",
        replay::HEADER
    );
    let r: Vec<_> = replay::records(&bad).collect();
    assert!(r[0].is_ok());
    assert_eq!(r[1], Err(replay::ReplayError::Fields(3)));
    assert_eq!(r[2], Err(replay::ReplayError::Number(4)));
    assert_eq!(r[3], Err(replay::ReplayError::Fields(5)));
}

/// The firmware's run on the host: restore, replay, digest = the firmware's constant.
#[test]
fn host_replay_digest_equals_the_firmware_constant() {
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(|| {
            // As the firmware: const placeholders, initialised in place.
            let mut est: Box<OnboardEstimator<'static>> = Box::new(Estimator::empty());
            let mut work: Box<OnboardEstimatorWork> = Box::new(EstimatorWork::empty());
            work.init_grid(&GRID).unwrap();
            let seq = est
                .restore_into(
                    replay::TABLE,
                    replay::INITIAL_STATE,
                    &[],
                    expected::params(),
                    &mut work,
                )
                .unwrap();
            assert_eq!(seq, 0);
            let m0 = est.measures().unwrap();
            for r in replay::records(replay::REPLAY_CSV) {
                est.push(&r.unwrap(), &mut work).unwrap();
            }
            let digest = est.profile_digest();
            let m1 = est.measures().unwrap();
            println!(
                "host digest = 0x{digest:016x} ({} accepted, {} rejected, {} steps, max wear {:.4} mm; \
                 Sd {:.3} -> {:.3} mm, Sh {:.3} -> {:.3} mm, qR {:.3} -> {:.3} mm; size_of \
                 Estimator<{N}> {} B, EstimatorWork<{N}, {M}, {C}, {F}> {} B)",
                est.records(),
                est.rejected(),
                est.steps(),
                est.max_wear() * 1e3,
                m0.sd * 1e3,
                m1.sd * 1e3,
                m0.sh * 1e3,
                m1.sh * 1e3,
                m0.qr * 1e3,
                m1.qr * 1e3,
                std::mem::size_of::<OnboardEstimator<'static>>(),
                std::mem::size_of::<OnboardEstimatorWork>(),
            );
            assert_eq!((est.records(), est.rejected()), expected::EXPECTED_RECORDS);
            assert_eq!(est.steps(), expected::EXPECTED_STEPS);
            assert!(est.steps() >= 2, "issue 6 §3: at least two wear steps");
            assert_eq!(
                digest,
                expected::EXPECTED_DIGEST,
                "host digest 0x{digest:016x} differs from core/firmware/src/expected.rs: if the \
                 change of the fixtures or of the core's numerics is intended, update the \
                 constant and run the firmware under QEMU (.ci/run)"
            );
            // Then the sensor log through the front end into the same estimator, as the
            // firmware does after the replay (sensor_replay.rs).
            let log = RawLog::parse(sensors::SENSOR_LOG).unwrap();
            let mut fe = FrontEnd::new(&sensors::sensor_params(log.scales().sample_rate)).unwrap();
            let mut h = sensors::DIGEST_START;
            let mut n = 0u32;
            let steps = est.steps();
            for s in log.samples() {
                if let Some(r) = fe.push(&s.unwrap()).unwrap() {
                    h = sensors::digest_records(h, &r);
                    est.push(&r, &mut work).unwrap();
                    n += 1;
                }
            }
            if let Some(r) = fe.flush() {
                h = sensors::digest_records(h, &r);
                est.push(&r, &mut work).unwrap();
                n += 1;
            }
            let h = sensors::digest_estimator(h, &est);
            println!(
                "sensor replay: {} samples, {n} records, {} m, +{} steps; digest 0x{h:016x}",
                log.len(),
                fe.distance(),
                est.steps() - steps
            );
            assert_eq!((log.len(), n), sensors::EXPECTED_SENSOR_RECORDS);
            assert_eq!(
                h,
                sensors::EXPECTED_SENSOR_DIGEST,
                "host sensor digest 0x{h:016x} differs from core/firmware/src/sensor_replay.rs"
            );
        })
        .unwrap()
        .join()
        .unwrap();
}

/// `Estimator::restore_into` (the firmware's in-place restore, its own state decoder) gives
/// `Estimator::restore`'s estimator bit for bit (the saved state of both is identical byte for
/// byte, before and after pushing records) and the same errors, slot choice included.
#[test]
fn restore_into_equals_restore() {
    fn check<const K: usize, const W: usize, const RR: usize>(
        table: &'static [u8],
        slot: &[u8],
        grid: &WearGrid,
    ) {
        let p = expected::params();
        let (want, seq) = Estimator::<K>::restore(table, slot, &[], p).unwrap();
        let mut work: Box<EstimatorWork<K, W, 1024, 1024, RR>> = Box::new(EstimatorWork::empty());
        work.init_grid(grid).unwrap();
        let mut got: Box<Estimator<'static, K>> = Box::new(Estimator::empty());
        assert_eq!(got.restore_into(table, slot, &[], p, &mut work), Ok(seq));
        let save = |e: &Estimator<'static, K>| {
            let mut b = vec![0u8; 100_000];
            let n = e.save(7, &mut b).unwrap();
            b.truncate(n);
            b
        };
        assert_eq!(save(&got), save(&want));
        assert_eq!(
            got.profile().second_derivatives(),
            want.profile().second_derivatives()
        );
        // Slot choice: a newer record of another state in B wins in both; a newer record in B
        // that does not decode (valid CRC, wrong payload) falls back to A in both.
        let mut b = vec![0u8; 100_000];
        let mut recs = replay::records(replay::REPLAY_CSV);
        let mut want = Box::new(want);
        for _ in 0..5 {
            let _ = want.push(&recs.next().unwrap().unwrap(), &mut work);
        }
        let nb = want.save(seq + 1, &mut b).unwrap();
        let (r, s2) = Estimator::<K>::restore(table, slot, &b[..nb], p).unwrap();
        assert_eq!(
            got.restore_into(table, slot, &b[..nb], p, &mut work),
            Ok(s2)
        );
        assert_eq!(save(&got), save(&r));
        let mut junk = vec![0u8; 64];
        let nj = wearcore::onboard::state::save_bytes(&[1, 2, 3], seq + 2, &mut junk).unwrap();
        let (r, s3) = Estimator::<K>::restore(table, &junk[..nj], slot, p).unwrap();
        assert_eq!(
            got.restore_into(table, &junk[..nj], slot, p, &mut work),
            Ok(s3)
        );
        assert_eq!(save(&got), save(&r));
        // Errors are the same, and leave the estimator unchanged.
        let before = save(&got);
        let torn = &slot[..slot.len() - 3];
        for (x, y) in [
            (torn, &[][..]),
            (&junk[..nj], &[0xFF; 64][..]),
            (&[][..], &[][..]),
        ] {
            let e1 = Estimator::<K>::restore(table, x, y, p)
                .map(|_| ())
                .unwrap_err();
            let e2 = got
                .restore_into(table, x, y, p, &mut work)
                .map(|_| ())
                .unwrap_err();
            assert_eq!(e1, e2);
            assert_eq!(save(&got), before);
        }
        let other: &'static [u8] = Box::leak(
            std::fs::read(fixture("onboard/short.lut"))
                .unwrap()
                .into_boxed_slice(),
        );
        if other != table {
            let e1 = Estimator::<K>::restore(other, slot, &[], p)
                .map(|_| ())
                .unwrap_err();
            let e2 = got
                .restore_into(other, slot, &[], p, &mut work)
                .map(|_| ())
                .unwrap_err();
            assert_eq!(e1, e2);
            assert_eq!(save(&got), before);
        }
    }
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(|| {
            check::<N, M, R>(replay::TABLE, replay::INITIAL_STATE, &GRID);
            let t: &'static [u8] = Box::leak(
                std::fs::read(fixture("onboard/short.lut"))
                    .unwrap()
                    .into_boxed_slice(),
            );
            let st = std::fs::read(fixture("onboard/initial.state")).unwrap();
            let host = WearGrid::uniform(-0.070, 0.1e-3, HOST_WEAR_BINS).unwrap();
            check::<HOST_POINTS, HOST_WEAR_BINS, HOST_POINTS>(t, &st, &host);
        })
        .unwrap()
        .join()
        .unwrap();
}

/// The firmware's roll coefficient is the coach model's (`sensorlog::roll_coefficient`;
/// fixtures/onboard/sensors.wcsl itself is checked against the command that wrote it by the
/// CLI test `sensors_cli::`).
#[test]
fn firmware_roll_coefficient_is_the_coach_models() {
    let set = wearcore_host::simset::SimSet::read(&fixture("simsets/short.toml")).unwrap();
    let k = wearcore_host::sim::sensorlog::roll_coefficient(
        &wearcore_host::sim::vehicle::VehicleParams::read(&set.vehicle).unwrap(),
    );
    assert!(
        (k - sensors::ROLL_COEFFICIENT).abs() < 1e-6,
        "roll coefficient {k}"
    );
}

/// Pushes `recs` `passes` times, then flushes the pending distance (`Estimator::flush`, so
/// every configuration has worn in the same distance); returns `(worn distance [m], ΔSd [m])`
/// after every step, the final ΔSd and ΔqR.
fn wear_replay<
    const K: usize,
    const W: usize,
    const CC: usize,
    const FF: usize,
    const RR: usize,
>(
    est: &mut Estimator<'_, K>,
    work: &mut EstimatorWork<K, W, CC, FF, RR>,
    recs: &[UsageRecord],
    passes: usize,
) -> (Vec<(f64, f64)>, f64, f64) {
    use wearcore::onboard::estimator::Event;
    let m0 = est.measures().unwrap();
    let mut path = Vec::new();
    let mut worn = 0.0;
    for _ in 0..passes {
        for r in recs {
            if let Event::WearStep { report } = est.push(r, work).unwrap() {
                worn += report.distance;
                path.push((worn, est.measures().unwrap().sd - m0.sd));
            }
        }
    }
    while let Some(report) = est.flush(work).unwrap() {
        worn += report.distance;
        path.push((worn, est.measures().unwrap().sd - m0.sd));
    }
    let m1 = est.measures().unwrap();
    assert!(
        (worn - est.distance()).abs() < 1e-6 * est.distance(),
        "flushed: all distance worn in"
    );
    (path, m1.sd - m0.sd, m1.qr - m0.qr)
}

/// ΔSd of a step path at the worn distance `s` (the value after the last step up to `s`).
fn sd_at(path: &[(f64, f64)], s: f64) -> f64 {
    path.iter()
        .take_while(|p| p.0 <= s + 1.0)
        .last()
        .map_or(0.0, |p| p.1)
}

/// Issue 17 §3, measured (not met; docs/onboard.md §3 "Onboard accuracy"): the onboard
/// configuration (this harness: 1 mm wheel, coarse rails, 1 mm wear grid, tracking on) against
/// the desktop configuration (`Estimator<4096>` on `short.lut` with the CLI's 0.05 mm S1002,
/// the host wear grid, the defaults with the CLI's flange tracking) on the same records, both
/// flushed at the end (same worn-in distance): the short replay (`replay.csv`, 1 203 km) and
/// the long one (`long.csv` pushed 100 times: 20 259 km). For scale, the desktop itself with
/// numerical parameters changed one at a time (tracking resolution 0.5 and 10 µm instead of
/// 1 µm, wear bins 0.05 mm, a 0.1 mm wheel) and the onboard tables with uniform 0.5 and 0.25 mm
/// wheels. Prints ΔSd, ΔqR, the mean ΔSd difference along the way (every 1000 km) and the
/// largest difference of the worn depth. `cargo test --release -p wearcore-tests --test suite
/// firmware::onboard_wear_against -- --ignored --nocapture` (≈ 1.5 min release; debug is
/// ≈ 20× slower). Checks only that every flange wore.
#[test]
#[ignore = "12 s release / minutes in debug; fails today: onboard 7.4 % > the desktop's own 7.0 % (docs/onboard.md §3)"]
fn onboard_wear_against_desktop() {
    use wearcore::capacity::{HOST_WEAR_DY, HOST_WEAR_Y0 as WEAR_Y0};
    use wearcore::onboard::estimator::EstimatorParams;
    use wearcore::wearstep::FlangeTracking;
    std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(|| {
            let short: &'static [u8] = Box::leak(
                std::fs::read(fixture("onboard/short.lut"))
                    .unwrap()
                    .into_boxed_slice(),
            );
            let wheel = setup::load_profile(
                &fixture("profiles/s1002.prw"),
                Some(wearcore_host::formats::ProfileKind::Wheel),
                &LoadOptions::default(),
            )
            .unwrap()
            .profile;
            let replay: Vec<UsageRecord> = replay::records(replay::REPLAY_CSV)
                .map(|r| r.unwrap())
                .collect();
            let long = read_usage(&fixture("onboard/long.csv")).unwrap();
            let mut desk = EstimatorParams::default();
            desk.step.tracking = Some(FlangeTracking::default());
            struct Run {
                label: String,
                short: f64,
                long: (Vec<(f64, f64)>, f64, f64),
                p0: Vec<(f64, f64)>,
                p1: Vec<(f64, f64)>,
            }
            // One configuration on both replays: a table, a wheel (0 = the CLI's 0.05 mm),
            // parameters, the wear grid.
            #[allow(clippy::too_many_arguments)]
            fn run<
                const K: usize,
                const W: usize,
                const CC: usize,
                const FF: usize,
                const RR: usize,
            >(
                label: &str,
                table: &'static [u8],
                wheel: &Profile<K>,
                p: EstimatorParams,
                grid: &WearGrid,
                replay: &[UsageRecord],
                long: &[UsageRecord],
            ) -> Run {
                let mut work: Box<EstimatorWork<K, W, CC, FF, RR>> =
                    Box::new(EstimatorWork::empty());
                work.init_grid(grid).unwrap();
                let mut e: Box<Estimator<'static, K>> =
                    Box::new(Estimator::new(table, wheel, p).unwrap());
                let (_, short, _) = wear_replay(&mut e, &mut work, replay, 1);
                let mut e: Box<Estimator<'static, K>> =
                    Box::new(Estimator::new(table, wheel, p).unwrap());
                let long = wear_replay(&mut e, &mut work, long, 100);
                assert!(short < 0.0 && long.1 < 0.0, "{label}: the flange must wear");
                Run {
                    label: label.into(),
                    short,
                    long,
                    p0: wheel.points().collect(),
                    p1: e.profile().points().collect(),
                }
            }
            fn uniform<const K: usize>(
                w: &wearcore_host::setup::CliProfile,
                step: f64,
            ) -> Box<Profile<K>> {
                let c = setup::resample_aligned(w, step).unwrap();
                Box::new(Profile::from_slices(ProfileKind::Wheel, c.y(), c.z()).unwrap())
            }
            let with = |f: &dyn Fn(&mut EstimatorParams)| {
                let mut p = desk;
                f(&mut p);
                p
            };
            let tol = |t: f64| {
                with(&|p| {
                    p.step.tracking = Some(FlangeTracking {
                        tolerance: t,
                        ..FlangeTracking::default()
                    })
                })
            };
            let u = |dy: f64, bins: usize| WearGrid::uniform(WEAR_Y0, dy, bins).unwrap();
            let (d, d05) = (u(HOST_WEAR_DY, 1301), u(0.05e-3, 2601));
            let (r, l) = (&replay[..], &long[..]);
            let onboard = onboard_wheel(&wheel);
            let runs = [
                run::<4096, 1301, 1024, 1024, 4096>("desktop", short, &wheel, desk, &d, r, l),
                run::<N, M, C, F, R>(
                    "onboard",
                    replay::TABLE,
                    &onboard,
                    expected::params(),
                    &GRID,
                    r,
                    l,
                ),
                run::<4096, 1301, 1024, 1024, 4096>(
                    "desktop, tracking to 0.5 µm",
                    short,
                    &wheel,
                    tol(0.5e-6),
                    &d,
                    r,
                    l,
                ),
                run::<4096, 1301, 1024, 1024, 4096>(
                    "desktop, tracking to 10 µm",
                    short,
                    &wheel,
                    tol(10e-6),
                    &d,
                    r,
                    l,
                ),
                run::<4096, 2601, 1024, 1024, 4096>(
                    "desktop, wear bins 0.05 mm",
                    short,
                    &wheel,
                    desk,
                    &d05,
                    r,
                    l,
                ),
                run::<4096, 1301, 1024, 1024, 4096>(
                    "desktop, 0.1 mm wheel",
                    short,
                    &uniform::<4096>(&wheel, 0.1e-3),
                    with(&|p| p.step.profile_step = 0.1e-3),
                    &d,
                    r,
                    l,
                ),
            ];
            let desk = &runs[0];
            let (dp0, dp1) = (
                Box::new(Profile::<4096>::from_points(ProfileKind::Wheel, &desk.p0).unwrap()),
                Box::new(Profile::<4096>::from_points(ProfileKind::Wheel, &desk.p1).unwrap()),
            );
            let mut along = Vec::new();
            for x in &runs {
                let (a0, a1) = (
                    Box::new(Profile::<4096>::from_points(ProfileKind::Wheel, &x.p0).unwrap()),
                    Box::new(Profile::<4096>::from_points(ProfileKind::Wheel, &x.p1).unwrap()),
                );
                // Worn depth (vertical) on [-60, 40] mm every 0.5 mm against the desktop's.
                let (mut worst, mut peak) = (0.0f64, 0.0f64);
                for i in 0..=200 {
                    let y = -0.060 + i as f64 * 0.5e-3;
                    if let (Some(u0), Some(u1), Some(v0), Some(v1)) =
                        (a0.height(y), a1.height(y), dp0.height(y), dp1.height(y))
                    {
                        worst = worst.max(((u1 - u0) - (v1 - v0)).abs());
                        peak = peak.max((v1 - v0).abs());
                    }
                }
                let (dl, dd) = (x.long.1, desk.long.1);
                let (mut acc, mut n, mut s) = (0.0, 0, 1000e3);
                while let Some(&(end, _)) = desk.long.0.last() {
                    if s > end {
                        break;
                    }
                    acc += (sd_at(&x.long.0, s) - sd_at(&desk.long.0, s)).abs();
                    n += 1;
                    s += 1000e3;
                }
                let pct = |a: f64, b: f64| 100.0 * (a - b) / b.abs();
                along.push(100.0 * acc / n as f64 / dd.abs());
                println!(
                    "{:<30} replay ΔSd {:.4} mm ({:+.1} %) | 20 259 km: {} steps, ΔSd {:.4} mm \
                     ({:+.1} %), ΔqR {:.4} mm ({:+.1} %), mean |ΔSd − desktop's| every \
                     1000 km {:.4} mm ({:.1} %), worn depth: largest difference {:.4} mm \
                     ({:.1} % of the desktop's largest {:.4} mm)",
                    x.label,
                    x.short * 1e3,
                    pct(x.short, desk.short),
                    x.long.0.len(),
                    dl * 1e3,
                    pct(dl, dd),
                    x.long.2 * 1e3,
                    pct(x.long.2, desk.long.2),
                    acc / n as f64 * 1e3,
                    100.0 * acc / n as f64 / dd.abs(),
                    worst * 1e3,
                    100.0 * worst / peak,
                    peak * 1e3
                );
            }
            let path: Vec<String> = desk
                .long
                .0
                .iter()
                .map(|(s, v)| format!("{:.0}:{:.3}", s / 1e3, v * 1e3))
                .collect();
            println!("desktop ΔSd path (km:mm): {}", path.join(" "));
            let path: Vec<String> = runs[1]
                .long
                .0
                .iter()
                .map(|(s, v)| format!("{:.0}:{:.3}", s / 1e3, v * 1e3))
                .collect();
            println!("onboard ΔSd path (km:mm): {}", path.join(" "));
            // The criterion (docs/onboard.md §3): the mean |ΔSd − the desktop's| sampled every
            // 1000 km along the long run, relative to the desktop's final |ΔSd|, must not exceed
            // the largest such deviation of the desktop from itself under its own numerical
            // perturbations (runs 2..: tracking resolution, bins, wheel grid), measured here.
            let own = along[2..].iter().fold(0.0f64, |a, b| a.max(*b));
            println!(
                "criterion: onboard {:.1} % against the desktop's own {own:.1} %",
                along[1]
            );
            assert!(along[1] <= own, "onboard {:.1} % > {own:.1} %", along[1]);
        })
        .unwrap()
        .join()
        .unwrap();
}
