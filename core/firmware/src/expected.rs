//! The digest both sides must reproduce (docs/onboard.md): `Estimator::profile_digest` after
//! restoring `fixtures/onboard/initial.state` on `fixtures/onboard/short.lut` and pushing
//! `fixtures/onboard/replay.csv`. It equals `EXPECTED_DIGEST` of `tests/tests/estimator.rs`;
//! the host test `tests/tests/firmware.rs` recomputes it on x86_64 from the same inputs (with
//! the firmware's own parser) and asserts it equals this constant; the firmware computes it on
//! the Cortex-M4F under QEMU and exits 0 only if it equals this constant.

/// Profile digest after the replay (3 wear steps).
pub const EXPECTED_DIGEST: u64 = 0xd717_4580_f5e2_da46;
/// Wear steps the replay makes.
pub const EXPECTED_STEPS: u32 = 3;
/// Records of the replay the estimator accepts (`Estimator::records`) and rejects.
pub const EXPECTED_RECORDS: (u32, u32) = (403, 10);
