//! The digest both sides must reproduce (docs/onboard.md). The host test
//! `tests/tests/firmware.rs` computes the workload on x86_64 and asserts it equals this
//! constant; the firmware computes it on the Cortex-M4F under QEMU and exits 0 only if it
//! equals this constant. Neither side reads the other's result: change the workload or the
//! core's numerics and both must be re-confirmed (the host test prints the new value).

/// Digest of `workload::run` with `workload::LOADS`.
pub const EXPECTED_DIGEST: u64 = 0xcf23_4067_53e8_1224;
