//! The onboard configuration and the digest both sides must reproduce (docs/onboard.md §2–§3),
//! shared by the firmware (`src/main.rs`) and the host test `tests/tests/firmware.rs` (which
//! includes this file with `#[path]`): `Estimator::profile_digest` after restoring
//! `fixtures/onboard/onboard.state` on `fixtures/onboard/onboard.lut` and pushing
//! `fixtures/onboard/replay.csv` with [`params`], `Estimator<N>` and
//! `EstimatorWork<N, M, C, F, R>` on the wear grid [`GRID`]. The host test recomputes it on x86_64 from the same inputs (with
//! the firmware's own parser) and asserts it equals [`EXPECTED_DIGEST`]; the firmware computes
//! it on the Cortex-M4F under QEMU and exits 0 only if it equals [`EXPECTED_DIGEST`].
//!
//! The digest depends on the capacities (a mounted rail tabulates its scan heights on `N`
//! samples; docs/onboard.md §2), so it is the digest of this configuration, not of the host's
//! `Estimator<4096>` on `short.lut` (`EXPECTED_DIGEST` of `tests/tests/estimator.rs`).

use wearcore::capacity;
use wearcore::onboard::estimator::EstimatorParams;
use wearcore::wear::WearGrid;

/// Wheel-profile capacity ([`capacity::ONBOARD_POINTS`]): the S1002 on the knots of
/// [`GRID`] (its 159 edges: 0.5 mm on −42 … +22 mm, 2–2.4 mm outside).
pub const N: usize = capacity::ONBOARD_POINTS;
/// Rail-profile capacity ([`capacity::ONBOARD_RAIL_POINTS`]; the table's rails: the head every
/// 0.6 mm of arc, 129 points).
pub const R: usize = capacity::ONBOARD_RAIL_POINTS;
/// Wear-grid bins ([`GRID`]).
pub const M: usize = capacity::ONBOARD_WEAR_BINS;
/// The graded wear grid ([`capacity::ONBOARD_WEAR_GRID`]; its edges are the wheel's knots).
pub const GRID: WearGrid = capacity::ONBOARD_WEAR_GRID;
/// Coarse scan points of the contact workspace (a rail head of ≈ 64 mm at the 0.5 mm scan
/// step: ≈ 137 points).
pub const C: usize = capacity::ONBOARD_CONTACT_COARSE;
/// Fine Winkler samples of the contact workspace (16…32 per interpenetration region).
pub const F: usize = capacity::ONBOARD_CONTACT_FINE;
/// The wheel's finest knot spacing \[m\] (sets the tracking resolution, 1 % of it).
pub const FINE_STEP: f64 = 0.5e-3;

/// The estimator parameters of the onboard configuration: [`EstimatorParams::onboard`] at the
/// wheel's finest spacing [`FINE_STEP`] (flange-contact tracking on with warm starts, the
/// shift resolved to 5 µm), and the moved knots kept (`profile_step = 0`): the graded wheel is
/// not resampled on a uniform grid (docs/onboard.md §3, "Onboard accuracy").
pub fn params() -> EstimatorParams {
    let mut p = EstimatorParams::onboard(FINE_STEP);
    p.step.profile_step = 0.0;
    p
}

/// Profile digest after the replay.
pub const EXPECTED_DIGEST: u64 = 0x5c94_aa23_8592_69a0;
/// Wear steps the replay makes.
pub const EXPECTED_STEPS: u32 = 3;
/// Records of the replay the estimator accepts (`Estimator::records`) and rejects.
pub const EXPECTED_RECORDS: (u32, u32) = (403, 10);
