//! The named capacities of the two configurations the project builds, in one place.
//!
//! - **Host** (the CLI, the C API, the tests and benches): 4096-point profiles (a 0.05 mm wheel
//!   and the table's rails), a wear grid of 1301 bins of 0.1 mm from −70 mm (−70 … +60.1 mm),
//!   the default contact workspace of 1024 × 1024.
//! - **Onboard** (`core/firmware`, docs/onboard.md §2–§3): a 160-point wheel (the S1002 on a
//!   graded grid: 0.5 mm on −42 … +22 mm, 2–2.4 mm outside, 159 points), 130-point rails (the
//!   table's rails every 0.6 mm of arc: 129 points), a graded wear grid of 158 bins whose edges
//!   are the wheel's knots, a contact workspace of 160 coarse × 96 fine samples.
//!
//! The relations that must hold between them are checked at compile time (`const` asserts
//! below): the wear step needs `4 ≤ M ≤ N` (its smoothing scratch of `N` points serves the
//! `M`-bin wear rate), both grids cover the S1002's worn range −70 … +60 mm, and the
//! estimator's table limits stay within what the table format and its curve bit mask allow.

use crate::contact::MountedRail;
use crate::onboard::estimator::{self, Estimator, EstimatorWork};
use crate::profile::Profile;
use crate::table::format::limits;
use crate::wear::WearGrid;
use crate::wearstep::WearWork;

// ---------------------------------------------------------------------------------------------
// Host

/// Profile capacity of the host (wheel and rail profiles) \[points\].
pub const HOST_POINTS: usize = 4096;
/// Bins of the host wear grid.
pub const HOST_WEAR_BINS: usize = 1301;
/// Origin (first bin edge) of the host wear grid \[m\], profile frame.
pub const HOST_WEAR_Y0: f64 = -0.070;
/// Bin width of the host wear grid \[m\].
pub const HOST_WEAR_DY: f64 = 0.1e-3;
/// Coarse scan points of the host contact workspace (the [`crate::contact::ContactWork`]
/// default).
pub const HOST_CONTACT_COARSE: usize = 1024;
/// Fine Winkler samples of the host contact workspace (the default).
pub const HOST_CONTACT_FINE: usize = 1024;

/// A host profile.
pub type HostProfile = Profile<HOST_POINTS>;
/// A host mounted rail.
pub type HostRail = MountedRail<HOST_POINTS>;
/// The host wear-step workspace (up to [`crate::wearstep::MAX_PROFILES`] profiles).
pub type HostWearWork = WearWork<
    HOST_POINTS,
    HOST_WEAR_BINS,
    { crate::wearstep::MAX_PROFILES },
    HOST_CONTACT_COARSE,
    HOST_CONTACT_FINE,
>;
/// The host estimator (C API, tests).
pub type HostEstimator<'t> = Estimator<'t, HOST_POINTS>;
/// The host estimator's workspace.
pub type HostEstimatorWork =
    EstimatorWork<HOST_POINTS, HOST_WEAR_BINS, HOST_CONTACT_COARSE, HOST_CONTACT_FINE>;

// ---------------------------------------------------------------------------------------------
// Onboard

/// Wheel-profile capacity of the onboard unit \[points\]: the S1002 on the knots of
/// [`ONBOARD_WEAR_GRID`] (its 159 bin edges; issue 17 §3).
pub const ONBOARD_POINTS: usize = 160;
/// Rail-profile capacity of the onboard unit \[points\] (the table's rails every 0.6 mm of
/// arc: 129 points), separate from the wheel's so that a finer wheel does not enlarge the
/// mounted rail.
pub const ONBOARD_RAIL_POINTS: usize = 130;
/// Bins of the onboard wear grid ([`ONBOARD_WEAR_GRID`]).
pub const ONBOARD_WEAR_BINS: usize = 158;
/// The onboard wear grid, graded: 2 mm bins on the flange back (−70 … −42 mm), 0.5 mm where
/// the wheel wears (the flange flank and root, the tread's running band: −42 … +22 mm),
/// 2.375 mm on the field side (+22 … +60 mm). The onboard wheel's knots are its bin edges
/// (docs/onboard.md §3, "Onboard accuracy").
pub const ONBOARD_WEAR_GRID: WearGrid =
    match WearGrid::graded(-0.070, &[(2e-3, 14), (0.5e-3, 128), (2.375e-3, 16)]) {
        Some(g) => g,
        None => panic!("invalid onboard wear grid"),
    };
/// Coarse scan points of the onboard contact workspace (a rail head of ≈ 64 mm at the 0.5 mm
/// scan step: ≈ 137 points).
pub const ONBOARD_CONTACT_COARSE: usize = 160;
/// Fine Winkler samples of the onboard contact workspace (16…32 per interpenetration region).
pub const ONBOARD_CONTACT_FINE: usize = 96;

/// An onboard wheel profile.
pub type OnboardProfile = Profile<ONBOARD_POINTS>;
/// The onboard estimator (`core/firmware`).
pub type OnboardEstimator<'t> = Estimator<'t, ONBOARD_POINTS>;
/// The onboard estimator's workspace.
pub type OnboardEstimatorWork = EstimatorWork<
    ONBOARD_POINTS,
    ONBOARD_WEAR_BINS,
    ONBOARD_CONTACT_COARSE,
    ONBOARD_CONTACT_FINE,
    ONBOARD_RAIL_POINTS,
>;

// ---------------------------------------------------------------------------------------------
// Relations

/// The worn range of the S1002 wheel both wear grids must cover \[m\].
const WORN_RANGE: (f64, f64) = (-0.070, 0.060);

/// `WearWork::init`: `4 ≤ M ≤ N` and a grid that covers the worn range.
const fn wear_grid_ok(points: usize, bins: usize, y0: f64, dy: f64) -> bool {
    4 <= bins && bins <= points && dy > 0.0 && y0 <= WORN_RANGE.0 && {
        y0 + bins as f64 * dy >= WORN_RANGE.1
    }
}

const _: () = assert!(wear_grid_ok(
    HOST_POINTS,
    HOST_WEAR_BINS,
    HOST_WEAR_Y0,
    HOST_WEAR_DY
));
const _: () = assert!(
    ONBOARD_WEAR_GRID.bins() == ONBOARD_WEAR_BINS
        && 4 <= ONBOARD_WEAR_BINS
        && ONBOARD_WEAR_BINS <= ONBOARD_POINTS
        && ONBOARD_WEAR_GRID.start() <= WORN_RANGE.0
        && ONBOARD_WEAR_GRID.end() >= WORN_RANGE.1 - 1e-12
        // the wheel's knots are the grid's edges
        && ONBOARD_WEAR_BINS < ONBOARD_POINTS
);
// The onboard unit is a reduced host: it never needs more memory per profile or grid.
const _: () = assert!(
    ONBOARD_POINTS <= HOST_POINTS
        && ONBOARD_RAIL_POINTS <= HOST_POINTS
        && ONBOARD_WEAR_BINS <= HOST_WEAR_BINS
);
const _: () = assert!(
    ONBOARD_CONTACT_COARSE <= HOST_CONTACT_COARSE && ONBOARD_CONTACT_FINE <= HOST_CONTACT_FINE
);
// The estimator's table limits vs the table format: a tie of curves is a `u32` bit mask, and no
// limit exceeds what a table may hold.
const _: () = assert!(estimator::MAX_CURVES <= u32::BITS as usize);
const _: () = assert!(estimator::MAX_CURVES <= limits::MAX_CURVES);
const _: () = assert!(estimator::MAX_RAILS <= limits::MAX_RAILS);
const _: () = assert!(estimator::MAX_WHEELS <= limits::MAX_WHEELS);
// Every profile capacity is a valid rail size of a table.
const _: () = assert!(HOST_POINTS <= limits::MAX_RAIL_POINTS);
