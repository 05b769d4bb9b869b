//! The sensor-log replay (issue 17 §2, docs/onboard.md §6 "Firmware replay of a sensor log"),
//! shared by the firmware (`src/main.rs`) and the host test `tests/tests/firmware.rs` (which
//! includes this file with `#[path]`).
//!
//! `fixtures/onboard/sensors.wcsl` is a raw count log (`wearcore::onboard::rawlog`) written by
//! `wearcore-cli sensors simulate` from the built-in MBS's car-body states on the four cases
//! of fixtures/simsets/short.toml (fixtures/onboard/README.md). After the record replay, its
//! samples go through the core's sensor front end ([`sensor_params`]) and every record the
//! front end emits (and the flushed last one) into the same estimator. The digest
//! [`digest_records`] + [`digest_estimator`] covers every derived record bit for bit and the
//! estimator's counters and per-curve distances afterwards. No allocation, no panics.

use wearcore::onboard::estimator::{Estimator, UsageRecord};
use wearcore::onboard::sensors::SensorParams;

/// `fixtures/onboard/sensors.wcsl`.
pub const SENSOR_LOG: &[u8] = include_bytes!("../../../fixtures/onboard/sensors.wcsl");

/// Car-body roll coefficient of the coach model (fixtures/vehicles/coach.toml,
/// `wearcore_host::sim::sensorlog::roll_coefficient`, printed by `sensors simulate`; the host
/// test checks it against that function).
pub const ROLL_COEFFICIENT: f64 = 0.196545;
/// Record length of the front end \[m\].
pub const RECORD_LENGTH: f64 = 10.0;

/// The front end's parameters for a log sampled at `sample_rate`.
pub fn sensor_params(sample_rate: f64) -> SensorParams {
    SensorParams {
        sample_rate,
        record_length: RECORD_LENGTH,
        roll_coefficient: ROLL_COEFFICIENT,
        ..SensorParams::default()
    }
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

fn fold(h: u64, w: u64) -> u64 {
    (h ^ w).wrapping_mul(FNV_PRIME)
}

/// Start value of [`digest_records`].
pub const DIGEST_START: u64 = FNV_OFFSET;

/// Folds one record (every field's bits, in declaration order) into `h`.
pub fn digest_records(h: u64, r: &UsageRecord) -> u64 {
    let mut h = h;
    for w in [
        r.distance.to_bits(),
        r.speed.to_bits(),
        r.curvature.to_bits(),
        r.cant.to_bits(),
        u64::from(r.lubricated),
        r.braking.to_bits(),
    ] {
        h = fold(h, w);
    }
    h
}

/// Folds the estimator's state after the sensor replay into `h`: records, rejected, steps,
/// out-of-range count, distance, and per curve the total and the pending distance, then the
/// profile digest.
pub fn digest_estimator<const N: usize>(h: u64, est: &Estimator<'_, N>) -> u64 {
    let mut h = fold(h, u64::from(est.records()));
    h = fold(h, u64::from(est.rejected()));
    h = fold(h, u64::from(est.steps()));
    h = fold(h, u64::from(est.out_of_range()));
    h = fold(h, est.distance().to_bits());
    let mut i = 0;
    while let (Some(t), Some(p)) = (est.curve_distance(i), est.pending_distance(i)) {
        h = fold(fold(h, t.to_bits()), p.to_bits());
        i += 1;
    }
    fold(h, est.profile_digest())
}

/// Digest of the sensor replay after the record replay (host = target = this).
pub const EXPECTED_SENSOR_DIGEST: u64 = 0x9f72_739d_8991_c53d;
/// Samples of the log and records the front end derives from it (flush included).
pub const EXPECTED_SENSOR_RECORDS: (u32, u32) = (2964, 142);
