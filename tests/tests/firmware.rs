//! Host side of the firmware harness (docs/onboard.md, issue 6 §3). The firmware
//! (`core/firmware`, run under QEMU mps2-an386 by `.ci/run`, section "firmware") restores
//! `fixtures/onboard/initial.state` on `fixtures/onboard/short.lut`, replays
//! `fixtures/onboard/replay.csv` through `Estimator<4096>` and compares the profile digest with
//! `core/firmware/src/expected.rs`. This test does the same on the build host, independently:
//! it includes the firmware's parser (`core/firmware/src/replay.rs`) and `expected.rs` verbatim
//! (`#[path]`), checks the parser against a plain std parse of the same file, runs the replay
//! through `Estimator` on x86_64 and asserts the digest and counters equal the firmware's
//! constants. Host and target each compute the digest; equality of both with the constant is
//! the bit-identity check (libm and plain IEEE arithmetic give the same bits on both).

#[allow(dead_code)]
#[path = "../../core/firmware/src/expected.rs"]
mod expected;
#[allow(dead_code)]
#[path = "../../core/firmware/src/replay.rs"]
mod replay;

use wearcore::estimator::{Estimator, EstimatorParams, EstimatorWork, UsageRecord};
use wearcore_cli::wearloop::usage::read_usage;
use wearcore_tests::fixture;

/// As the firmware (`core/firmware/src/main.rs`).
const N: usize = 4096;
const M: usize = 1301;
const WEAR_Y0: f64 = -0.070;
const WEAR_DY: f64 = 0.1e-3;

/// The firmware embeds the fixture files themselves (not copies).
#[test]
fn firmware_embeds_the_fixtures() {
    let read = |p: &str| std::fs::read(fixture(p)).unwrap();
    assert!(replay::TABLE == read("onboard/short.lut").as_slice());
    assert!(replay::INITIAL_STATE == read("onboard/initial.state").as_slice());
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
        .stack_size(64 << 20)
        .spawn(|| {
            let (est, seq) = Estimator::<N>::restore(
                replay::TABLE,
                replay::INITIAL_STATE,
                &[],
                EstimatorParams::default(),
            )
            .unwrap();
            assert_eq!(seq, 0);
            let mut est = Box::new(est);
            let mut work: Box<EstimatorWork<N, M>> =
                Box::new(EstimatorWork::new(WEAR_Y0, WEAR_DY).unwrap());
            for r in replay::records(replay::REPLAY_CSV) {
                est.push(&r.unwrap(), &mut work).unwrap();
            }
            let digest = est.profile_digest();
            println!(
                "host digest = 0x{digest:016x} ({} accepted, {} rejected, {} steps)",
                est.records(),
                est.rejected(),
                est.steps()
            );
            assert_eq!((est.records(), est.rejected()), expected::EXPECTED_RECORDS);
            assert_eq!(est.steps(), expected::EXPECTED_STEPS);
            assert!(est.steps() >= 2, "issue 6 §3: at least two wear steps");
            assert_eq!(
                digest,
                expected::EXPECTED_DIGEST,
                "host digest 0x{digest:016x} differs from core/firmware/src/expected.rs: if the \
                 change of the fixtures or of the core's numerics is intended, update the \
                 constant (and EXPECTED_DIGEST of tests/tests/estimator.rs) and run the firmware \
                 under QEMU (.ci/run)"
            );
        })
        .unwrap()
        .join()
        .unwrap();
}
