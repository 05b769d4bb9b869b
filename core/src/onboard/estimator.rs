//! The onboard streaming wear estimator (issue 6 §1; docs/onboard.md, section "Estimator").
//!
//! An onboard monitoring unit sees a stream of [`UsageRecord`]s: running-distance increments
//! with the speed, the track curvature (yaw-rate gyro or GNSS), the cant if known, the flange
//! lubrication flag and the braking deceleration if known. The [`Estimator`] borrows a look-up table (bytes in flash, [`crate::table::format`]),
//! owns the wheel profile and its accumulated state in fixed memory, and
//!
//! 1. **classifies** every record to the nearest type curve of the table ([`classify`]) and adds
//!    its distance to that curve's *measured* running distance `D_i` (instead of the table's
//!    design weights, method.md §1.5);
//! 2. when the **step criterion** is met, performs the simplified wear step of the fast method
//!    (method.md §2, docs/wearstep.md) with the measured weights `D_i`: contact re-detection on
//!    the current profile, Hertz, FASTSIM, Archard/Jendel, weighting, step scaling (method.md
//!    §1.6) and the profile update (§1.7–§1.8);
//! 3. answers queries: the profile, the accumulated wear depth, Sd/Sh/qR (EN 15313,
//!    [`crate::gauge::measures`]), the EN 15302 conicity at 3 mm ([`crate::gauge::conicity`]), distances.
//!
//! # Classification metric
//! For a record with curvature `κ`, speed `v`, cant `c` (NaN = unknown), lubrication flag `l`
//! and braking deceleration `a` (NaN = unknown = 0), and type curve `i` with key
//! `(κ_i, v_i, c_i, a_i)` and lubrication `l_i` (`true` if either side of the curve is
//! [`Lubrication::ManMade`](crate::wear::Lubrication::ManMade)):
//!
//! ```text
//! d_i² = ((|κ| − |κ_i|)/s_κ)² + ((v − v_i)/s_v)² + [(|c| − |c_i|)/s_c]² + [l ≠ l_i]·p_l
//!        + ((a − a_i)/s_a)²
//! ```
//!
//! with the scales `s_κ = 1/1000 m⁻¹`, `s_v = 10 m/s`, `s_c = 50 mm`, `s_a = 0.25 m/s²` and the
//! lubrication penalty `p_l = 1` ([`ClassifyParams`]); the cant term is left out when the cant
//! is unknown. **Braking**: `a` is the measured longitudinal deceleration (≥ 0); an unknown
//! (NaN) or negative value (traction: the table's coach is unpowered and has no traction
//! curves) counts as `a = 0`. With otherwise equal keys a record goes to the nearest braking
//! level of the table (the boundary halfway between two levels); `s_a = 0.25 m/s²` weighs a
//! difference of 0.25 m/s² like 1/1000 m⁻¹ of curvature or 10 m/s of speed. For a table without
//! braking curves (every `a_i = 0`, e.g. a version-1 table) the term is the same for all curves
//! and the classification is the one without braking (bit for bit when `a = 0`).
//! The record goes to the curve of smallest `d_i`. **Curve direction**: the metric uses
//! `|κ|` (and `|c|`): a right-hand curve is classified like the left-hand type curve of the same
//! radius. The estimator keeps *one* profile for all wheels and averages the wear over them
//! (docs/wearstep.md, "Profiles shared by wheels"); a right curve wears the mirrored wheels as a
//! left curve wears the others, so for a mirror-symmetric vehicle the mean over all wheels is
//! the same: the table is treated as a symmetric network (method.md §1.1).
//!
//! **Ties** (several curves at exactly the same smallest `d_i`, e.g. the same curve on a rail
//! mix or a friction mix, which differ only in the rail index or friction): the record's
//! distance `s` is split over the tied curves in proportion to their design weights,
//! `D_i += s · (ω_i / Σ_tied ω_j)` (equal shares if the tied weights sum to 0); the tied curves
//! are returned as the bit mask [`Classified::members`].
//!
//! **Outside the table's range**: the nearest curve is still used; the record is counted in
//! [`Estimator::out_of_range`] if its `|κ|`, `v` or (known) `|c|` lies outside the range
//! `[min_i − m·s, max_i + m·s]` spanned by the table's curves, with the margin `m = 0.5` scale
//! units ([`ClassifyParams::range_margin`]), or its braking `a` outside the same range of the
//! curves' braking (so a record with `a > 0.125 m/s²` on a table without braking curves counts
//! as out of range).
//!
//! # Bad records
//! A record is rejected — counted in [`Estimator::rejected`], nothing else changes (checked bit
//! for bit on the saved state) — if a value is non-finite (the cant may be NaN = unknown, not
//! ±∞), the distance is negative or above 10⁹ m, the speed is `≤ 0` or `> 150 m/s`, `|κ| > 1/50 m⁻¹`,
//! `|cant| > 0.2 m`, the lubrication flag is not 0 or 1, or the braking deceleration is ±∞ or
//! above [`MAX_BRAKING`] (NaN = unknown and negative values are valid and count as 0).
//!
//! # Step criterion
//! `D_i` is the measured running distance of curve `i` not yet worn into the profile, `ΣD` its
//! sum. `L_pred` is the predicted depth-limited step distance:
//! - at the first accepted record it is computed once with the table's **design** weights: a
//!   wear step (on a copy of the profile) with [`WearStepParams`] as given; `L_pred = L` if the
//!   step was depth-limited, `L · depth_limit / max_depth` if it was distance-limited;
//! - after every step, the same rule on that step's [`StepReport`].
//!
//! When `ΣD ≥ min(L_pred, distance_limit)` (and `ΣD > 0`) after adding a record, the estimator
//! runs one wear step with the weights `D_i` ([`wearstep::accumulate_curve`] for every curve in
//! table order, then [`wearstep::apply_step`], i.e. exactly [`wearstep::wear_step_weighted`])
//! and `distance_limit = min(params.distance_limit, ΣD)`. The step covers `L = report.distance`
//! metres: if `L < ΣD` (depth-limited earlier than predicted, or a record longer than the
//! distance limit) the remainder is carried over, every `D_i ← D_i · (ΣD − L)/ΣD`; otherwise all
//! `D_i ← 0`. Nothing measured is lost. At most one step runs per [`Estimator::push`]; a
//! remainder that still meets the criterion steps at the next record (a record of distance 0 is
//! valid and may be used to flush).
//!
//! A failed push (`Err`: a wear-step, contact or table error) leaves the estimator unchanged
//! bit for bit (the wear step stores the profile only on success); the record is not counted.
//!
//! # Accumulated wear
//! [`Estimator::max_wear`] is the sum of the steps' largest depths `Σ max_depth`: an upper
//! bound of the deepest accumulated wear, equal to it while every step's deepest point is at the
//! same place (the accumulated distribution itself is not kept: it would need the wear grid's
//! size in the estimator).
//!
//! # Memory, determinism
//! No heap, no recursion, no panics. The estimator holds the parsed table (a borrow), one
//! [`Profile<N>`], `2 × MAX_CURVES` distances and counters. The caller owns the scratch
//! [`EstimatorWork`] (the one-profile wear-step workspace, whose contact workspace also serves
//! the conicity, and the one lazily mounted rail). All arithmetic is in a fixed order with
//! [`crate::math`], so host and Cortex-M agree bit for bit; [`Estimator::save`] /
//! [`Estimator::restore`] (A/B slots of [`crate::onboard::state`]) continue a run bit-identically.
//! For a microcontroller both have `const` placeholders ([`Estimator::empty`],
//! [`EstimatorWork::empty`]) for `static`s, initialised in place ([`EstimatorWork::init`],
//! [`Estimator::restore_into`]): no by-value temporary on the stack (docs/onboard.md §5: the
//! 64 KiB budget).

use serde::{Deserialize, Serialize};

use crate::contact::sweep::{self, LateralGrid};
use crate::contact::{ContactError, ContactGeometry, DetectionParams, MountedRail};
use crate::gauge::conicity::{self, ConicityError, DeltaR};
use crate::gauge::measures::{self, MeasureError, WheelMeasures};
use crate::onboard::state::{self, StateError};
use crate::profile::{Profile, ProfileError, ProfileKind};
use crate::table::format::{LutError, Table};
use crate::table::records::CurveSamples;
use crate::wear::WearGrid;
use crate::wearstep::{self, Rig, StepReport, WearStepError, WearStepParams, WearWork};

pub use super::classify::{
    classify, split_distance, validate_record, Classified, ClassifyParams, RecordError,
    UsageRecord, MAX_BRAKING, MAX_CANT, MAX_CURVATURE, MAX_RECORD_DISTANCE, MAX_SPEED,
};

/// Largest number of type curves of a table the estimator accepts.
pub const MAX_CURVES: usize = 32;
/// Largest number of rail profiles of a table the estimator accepts.
pub const MAX_RAILS: usize = 4;
/// Largest number of wheels per sample of a table (as [`crate::table::format`] allows).
pub const MAX_WHEELS: usize = 64;
/// Amplitude of [`Estimator::conicity`] \[m\] (EN 15302's usual 3 mm).
pub const CONICITY_AMPLITUDE: f64 = 3e-3;
/// Lateral grid of the Δr function of [`Estimator::conicity`]: ±10 mm every 0.1 mm (as the CLI).
pub const DR_GRID: LateralGrid = LateralGrid {
    from: -10e-3,
    to: 10e-3,
    step: 0.1e-3,
};
/// Number of positions of [`DR_GRID`].
const DR_LEN: usize = 201;
/// Version of the estimator's state payload (inside a [`crate::onboard::state`] slot).
pub const STATE_VERSION: u8 = 1;

/// Parameters of the estimator.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EstimatorParams {
    /// Wear-step parameters (depth and distance limits, smoothing, material, wear maps, …).
    pub step: WearStepParams,
    /// Classification metric.
    pub classify: ClassifyParams,
}

impl EstimatorParams {
    /// The parameters of an onboard unit's configuration (docs/onboard.md §2, issue 17 §4): the
    /// defaults, the updated profile resampled every `profile_step` (the wheel's own knot
    /// spacing, e.g. 1 mm), and flange-contact tracking **on**, with warm starts from the
    /// previous sample's shift (`FlangeTracking::warm_start`) and the shift resolved to 1 % of
    /// `profile_step` (`tolerance`; the host's 1 µm is 1/1000 of a 1 mm grid: three more
    /// contact solves per tracked sample for no change at the grid's resolution). The host's
    /// [`EstimatorParams::default`] keeps tracking off (its digests).
    pub fn onboard(profile_step: f64) -> Self {
        let mut p = Self::default();
        p.step.profile_step = profile_step;
        let t = crate::wearstep::FlangeTracking::default();
        p.step.tracking = Some(crate::wearstep::FlangeTracking {
            warm_start: true,
            tolerance: (0.01 * profile_step).clamp(t.tolerance, t.first_shift),
            ..t
        });
        p
    }
}

/// Why an estimator operation failed.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum EstimatorError {
    /// The look-up table does not parse, or a rail of it does not fit `Profile<N>`.
    Table(LutError),
    /// The table has more than [`MAX_CURVES`] type curves.
    TooManyCurves {
        /// Curves in the table.
        curves: usize,
    },
    /// The table has more than [`MAX_RAILS`] rails.
    TooManyRails {
        /// Rails in the table.
        rails: usize,
    },
    /// A type curve of the table runs on a different rail profile per side (e.g. a worn high
    /// and low rail, look-up table version 3): the estimator mounts one rail (RAM budget) and
    /// does not support it.
    RailPerSide {
        /// The first such curve.
        curve: usize,
        /// Its rail indices `[left, right]`.
        rails: [u16; 2],
    },
    /// The table has more than [`MAX_WHEELS`] wheels.
    TooManyWheels {
        /// Wheels in the table.
        wheels: usize,
    },
    /// Invalid parameters (classification scales, depth or distance limit).
    InvalidParams,
    /// The profile is not a wheel profile, or could not be rebuilt.
    InvalidProfile(Option<ProfileError>),
    /// The wear step (or the workspace set-up) failed.
    Step(WearStepError),
    /// Mounting a rail or the contact solution of the conicity failed.
    Contact(ContactError),
    /// Sd/Sh/qR could not be evaluated.
    Measures(MeasureError),
    /// The conicity could not be evaluated.
    Conicity(ConicityError),
    /// Saving or restoring the state slots failed.
    State(StateError),
    /// The restored state was saved with another table (length or payload CRC differ).
    TableMismatch,
    /// The restored state decodes but is inconsistent (version, counts, non-finite values).
    BadState,
}

impl core::fmt::Display for EstimatorError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        use EstimatorError as E;
        match self {
            E::Table(_) => write!(f, "estimator: look-up table"),
            E::TooManyCurves { curves } => write!(
                f,
                "estimator: table has {curves} type curves, at most {MAX_CURVES} supported"
            ),
            E::TooManyRails { rails } => write!(
                f,
                "estimator: table has {rails} rails, at most {MAX_RAILS} supported"
            ),
            E::RailPerSide { curve, rails } => write!(
                f,
                "estimator: type curve {curve} runs on rail {} on the left and rail {} on the \
                 right; the onboard estimator mounts one rail for both sides (a limitation, \
                 docs/onboard.md): build its table from a set with one rail per curve",
                rails[0], rails[1]
            ),
            E::TooManyWheels { wheels } => write!(
                f,
                "estimator: table has {wheels} wheels, at most {MAX_WHEELS} supported"
            ),
            E::InvalidParams => write!(f, "estimator: invalid parameters"),
            E::InvalidProfile(Some(_)) => write!(f, "estimator: invalid profile"),
            E::InvalidProfile(None) => write!(f, "estimator: not a wheel profile"),
            E::Step(_) => write!(f, "estimator"),
            E::Contact(_) => write!(f, "estimator: contact"),
            E::Measures(_) => write!(f, "estimator: Sd/Sh/qR"),
            E::Conicity(_) => write!(f, "estimator: conicity"),
            E::State(_) => write!(f, "estimator: state"),
            E::TableMismatch => write!(f, "estimator: state was saved with another table"),
            E::BadState => write!(f, "estimator: restored state is inconsistent"),
        }
    }
}

/// The wrapped error of a variant that wraps another core error is its
/// [`source`](core::error::Error::source), and the variant's `Display` names only the context:
/// print the whole chain with [`crate::error::chain`] (or anyhow's `{:#}`).
impl core::error::Error for EstimatorError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            EstimatorError::Table(e) => Some(e),
            EstimatorError::InvalidProfile(Some(e)) => Some(e),
            EstimatorError::Step(e) => Some(e),
            EstimatorError::Contact(e) => Some(e),
            EstimatorError::Measures(e) => Some(e),
            EstimatorError::Conicity(e) => Some(e),
            EstimatorError::State(e) => Some(e),
            _ => None,
        }
    }
}

/// What one [`Estimator::push`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// The record was classified and accumulated (no wear step).
    Accumulated {
        /// Nearest type curve.
        curve: usize,
    },
    /// The record was accumulated and a wear step ran.
    WearStep {
        /// The step's report.
        report: StepReport,
    },
    /// The record was rejected (counted; nothing else changed).
    Rejected(RecordError),
}

/// Caller-provided scratch of the estimator: the wear-step workspace (for one profile) and the
/// one mounted rail. Holds no state that must be saved.
///
/// `N` is the profile capacity (wheel and rails), `M` the number of wear bins, `C` and `F` the
/// coarse and fine capacities of the contact workspace ([`crate::contact::ContactWork`]; the host defaults
/// 1024 × 1024; an onboard unit sizes them to its profile, e.g. `C = 160`, `F = 96` for a
/// 1 mm wheel). The contact workspace of the wear step is also lent to [`Estimator::conicity`].
/// The table's rails are mounted **lazily, one at a time**, straight from the table's points
/// (in flash): before each type curve the rail of that curve is mounted in place if it is not
/// the mounted one, so the work holds one [`MountedRail`] instead of one per table rail (the
/// same rails, so bit-identical results; the remount costs ≈ 1e-4 of a wear step).
#[derive(Clone)]
pub struct EstimatorWork<
    const N: usize,
    const M: usize,
    const C: usize = 1024,
    const F: usize = 1024,
    const R: usize = N,
> {
    wear: WearWork<N, M, 1, C, F>,
    rail: MountedRail<R>,
    /// `(payload CRC, header CRC, length, rail index)` of the mounted rail.
    mounted: Option<(u32, u32, usize, usize)>,
}

impl<const N: usize, const M: usize, const C: usize, const F: usize, const R: usize>
    EstimatorWork<N, M, C, F, R>
{
    /// An all-zero workspace without a grid (`const`: a `static` gets it without a temporary on
    /// the stack, e.g. in firmware). [`Self::init`] it before use.
    pub const fn empty() -> Self {
        Self {
            wear: WearWork::empty(),
            rail: MountedRail::empty(),
            mounted: None,
        }
    }

    /// In place: the wear grid `y0 + k·dy`, `k = 0..M` (see [`WearWork::new`]; the CLI uses
    /// `y0 = −0.070`, `dy = 0.1 mm`, `M = 1301`); forgets the mounted rail.
    pub fn init(&mut self, y0: f64, dy: f64) -> Result<(), EstimatorError> {
        self.mounted = None;
        self.wear.init(y0, dy).map_err(EstimatorError::Step)
    }

    /// In place: the wear grid `grid` (uniform or piecewise uniform, `M` bins, e.g. fine where
    /// the wheel wears: [`crate::capacity::ONBOARD_WEAR_GRID`]); forgets the mounted rail.
    pub fn init_grid(&mut self, grid: &WearGrid) -> Result<(), EstimatorError> {
        self.mounted = None;
        self.wear.init_grid(grid).map_err(EstimatorError::Step)
    }

    /// Workspace with the wear grid `y0 + k·dy`, `k = 0..M` (by value: box it on the host, or
    /// use [`Self::empty`] + [`Self::init`]).
    pub fn new(y0: f64, dy: f64) -> Result<Self, EstimatorError> {
        let mut w = Self::empty();
        w.init(y0, dy)?;
        Ok(w)
    }

    /// The wear-step workspace (e.g. [`WearWork::distribution`] of the last step).
    pub fn wear(&self) -> &WearWork<N, M, 1, C, F> {
        &self.wear
    }

    /// Mount rail `i` of `table` in place unless it is the mounted one.
    fn mount(&mut self, table: &Table<'_>, i: usize) -> Result<(), EstimatorError> {
        let key = (table.payload_crc(), table.header_crc(), table.len(), i);
        if self.mounted == Some(key) {
            return Ok(());
        }
        self.mounted = None;
        let points = table
            .rail_points(i)
            .ok_or(EstimatorError::Table(LutError::Count {
                what: "rail index",
                value: i,
            }))?;
        if points.len() > R {
            return Err(EstimatorError::Table(LutError::Profile(
                ProfileError::Capacity {
                    capacity: R,
                    needed: points.len(),
                },
            )));
        }
        let tr = table.track();
        self.rail
            .init_from_points(points, tr.rail_inclination, tr.gauge_depth)
            .map_err(|e| match e {
                ContactError::Profile(p) => EstimatorError::Table(LutError::Profile(p)),
                e => EstimatorError::Contact(e),
            })?;
        self.mounted = Some(key);
        Ok(())
    }
}

/// A curve of the table seen on rail 0: the estimator mounts the curve's own rail as the only
/// rail of the rig ([`EstimatorWork`]).
struct OnMountedRail<'v, S>(&'v S);

impl<S: CurveSamples> CurveSamples for OnMountedRail<'_, S> {
    fn info(&self) -> crate::table::records::CurveInfo {
        let mut info = self.0.info();
        info.key.rail = [0, 0];
        info
    }
    fn wheels(&self) -> usize {
        self.0.wheels()
    }
    fn samples(&self) -> usize {
        self.0.samples()
    }
    fn record(&self, wheel: usize, sample: usize) -> Option<crate::table::records::WheelRecord> {
        self.0.record(wheel, sample)
    }
}

/// The streaming estimator (module docs). `N` is the profile capacity (also of the table's
/// rails).
#[derive(Clone)]
pub struct Estimator<'t, const N: usize> {
    bytes: &'t [u8],
    table: Table<'t>,
    params: EstimatorParams,
    profile: Profile<N>,
    /// `D_i`: measured distance per curve not yet worn into the profile \[m\].
    pending: [f64; MAX_CURVES],
    /// Measured distance per curve since the start \[m\].
    total: [f64; MAX_CURVES],
    distance: f64,
    l_pred: Option<f64>,
    max_wear: f64,
    steps: u32,
    records: u32,
    out_of_range: u32,
    rejected: u32,
}

impl<const N: usize> core::fmt::Debug for Estimator<'_, N> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Estimator")
            .field("steps", &self.steps)
            .field("distance", &self.distance)
            .field("records", &self.records)
            .field("rejected", &self.rejected)
            .finish()
    }
}

/// Serialised state (borrowing, for [`Estimator::save`]).
#[derive(Serialize)]
struct StateRef<'a> {
    version: u8,
    table_len: u32,
    table_crc: u32,
    kind: ProfileKind,
    y: &'a [f64],
    z: &'a [f64],
    pending: &'a [f64],
    total: &'a [f64],
    distance: f64,
    l_pred: Option<f64>,
    max_wear: f64,
    steps: u32,
    records: u32,
    out_of_range: u32,
    rejected: u32,
}

/// Serialised state (owned, for [`Estimator::restore`]); same encoding as [`StateRef`].
#[derive(Deserialize)]
struct StateOwned<const N: usize> {
    version: u8,
    table_len: u32,
    table_crc: u32,
    kind: ProfileKind,
    y: heapless::Vec<f64, N>,
    z: heapless::Vec<f64, N>,
    pending: heapless::Vec<f64, MAX_CURVES>,
    total: heapless::Vec<f64, MAX_CURVES>,
    distance: f64,
    l_pred: Option<f64>,
    max_wear: f64,
    steps: u32,
    records: u32,
    out_of_range: u32,
    rejected: u32,
}

fn parse_table(bytes: &[u8]) -> Result<Table<'_>, EstimatorError> {
    let table = Table::parse(bytes).map_err(EstimatorError::Table)?;
    if table.curves() > MAX_CURVES {
        return Err(EstimatorError::TooManyCurves {
            curves: table.curves(),
        });
    }
    if table.rails() > MAX_RAILS {
        return Err(EstimatorError::TooManyRails {
            rails: table.rails(),
        });
    }
    if let Some((curve, rails)) = (0..table.curves())
        .filter_map(|i| table.curve_info(i).map(|c| (i, c.key.rail)))
        .find(|(_, r)| r[0] != r[1])
    {
        return Err(EstimatorError::RailPerSide { curve, rails });
    }
    if table.wheels() > MAX_WHEELS {
        return Err(EstimatorError::TooManyWheels {
            wheels: table.wheels(),
        });
    }
    Ok(table)
}

fn check_params(p: &EstimatorParams) -> Result<(), EstimatorError> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    if p.classify.is_valid() && pos(p.step.depth_limit) && pos(p.step.distance_limit) {
        Ok(())
    } else {
        Err(EstimatorError::InvalidParams)
    }
}

/// All wheels on profile 0.
const WHEEL_MAP: [usize; MAX_WHEELS] = [0; MAX_WHEELS];

/// All-zero parameters of the placeholder [`Estimator::empty`] (invalid: every wear step of a
/// placeholder fails with `InvalidParams`).
const ZERO_PARAMS: EstimatorParams = {
    let material = crate::normal::hertz::Material {
        shear_modulus: 0.0,
        poisson: 0.0,
    };
    let map = crate::wear::WearMap {
        pressure_ratio: 0.0,
        v_low: 0.0,
        v_high: 0.0,
        k: [0.0; 4],
    };
    EstimatorParams {
        step: WearStepParams {
            depth_limit: 0.0,
            distance_limit: 0.0,
            wear_smoothing: 0.0,
            profile_smoothing: 0.0,
            material,
            hardness: 0.0,
            wear_maps: [map; 3],
            detection: DetectionParams {
                grid_step: 0.0,
                fine_step: 0.0,
                separation: 0.0,
                material,
                hertz_limits: crate::normal::hertz::HertzLimits {
                    min_curvature_ratio: 0.0,
                },
            },
            symmetric: false,
            profile_step: 0.0,
            tracking: None,
        },
        classify: ClassifyParams {
            curvature_scale: 0.0,
            speed_scale: 0.0,
            cant_scale: 0.0,
            lubrication_penalty: 0.0,
            range_margin: 0.0,
            braking_scale: 0.0,
        },
    }
};

/// The decoded state's fields that [`check_state`] checks (both restore paths).
struct StateCheck<'a> {
    version: u8,
    table_len: u32,
    table_crc: u32,
    kind: ProfileKind,
    pending: &'a [f64],
    total: &'a [f64],
    distance: f64,
    max_wear: f64,
    l_pred: Option<f64>,
}

/// A decoded state belongs to `table` (length and payload CRC) and is plausible: this format
/// version, a wheel, one pending and one total distance per curve, all finite and ≥ 0, a positive
/// predicted step if any.
fn check_state(table: &Table<'_>, s: StateCheck<'_>) -> Result<(), EstimatorError> {
    if s.table_len as usize != table.len() || s.table_crc != table.payload_crc() {
        return Err(EstimatorError::TableMismatch);
    }
    let n = table.curves();
    let good = |v: f64| v.is_finite() && v >= 0.0;
    let ok = s.version == STATE_VERSION
        && s.kind == ProfileKind::Wheel
        && s.pending.len() == n
        && s.total.len() == n
        && s.pending.iter().chain(s.total.iter()).all(|v| good(*v))
        && good(s.distance)
        && good(s.max_wear)
        && s.l_pred.is_none_or(|l| l.is_finite() && l > 0.0);
    if ok {
        Ok(())
    } else {
        Err(EstimatorError::BadState)
    }
}

/// The fixed fields of a saved state ([`StateOwned`] without the profile points), decoded in
/// place by [`StateSeed`].
struct StateHead {
    version: u8,
    table_len: u32,
    table_crc: u32,
    kind: ProfileKind,
    ny: usize,
    nz: usize,
    pending: heapless::Vec<f64, MAX_CURVES>,
    total: heapless::Vec<f64, MAX_CURVES>,
    distance: f64,
    l_pred: Option<f64>,
    max_wear: f64,
    steps: u32,
    records: u32,
    out_of_range: u32,
    rejected: u32,
}

/// Decodes the [`StateOwned`] encoding with the profile points written straight into caller
/// buffers (at most their length, as `heapless::Vec<f64, N>` refuses more than `N`): the same
/// accepted inputs and values, without the decoded state on the stack.
struct StateSeed<'b> {
    y: &'b mut [f64],
    z: &'b mut [f64],
}

/// Field names of [`StateOwned`] (postcard encodes a struct as the sequence of its fields).
const STATE_FIELDS: [&str; 15] = [
    "version",
    "table_len",
    "table_crc",
    "kind",
    "y",
    "z",
    "pending",
    "total",
    "distance",
    "l_pred",
    "max_wear",
    "steps",
    "records",
    "out_of_range",
    "rejected",
];

impl<'de> serde::de::DeserializeSeed<'de> for StateSeed<'_> {
    type Value = StateHead;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<StateHead, D::Error> {
        d.deserialize_struct("StateOwned", &STATE_FIELDS, self)
    }
}

impl<'de> serde::de::Visitor<'de> for StateSeed<'_> {
    type Value = StateHead;
    fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("an estimator state")
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<StateHead, A::Error> {
        use serde::de::Error;
        let short = |i: usize| A::Error::invalid_length(i, &"15 fields");
        let version = seq.next_element()?.ok_or_else(|| short(0))?;
        let table_len = seq.next_element()?.ok_or_else(|| short(1))?;
        let table_crc = seq.next_element()?.ok_or_else(|| short(2))?;
        let kind = seq.next_element()?.ok_or_else(|| short(3))?;
        let ny = seq
            .next_element_seed(PointsSeed(self.y))?
            .ok_or_else(|| short(4))?;
        let nz = seq
            .next_element_seed(PointsSeed(self.z))?
            .ok_or_else(|| short(5))?;
        let pending = seq.next_element()?.ok_or_else(|| short(6))?;
        let total = seq.next_element()?.ok_or_else(|| short(7))?;
        let distance = seq.next_element()?.ok_or_else(|| short(8))?;
        let l_pred = seq.next_element()?.ok_or_else(|| short(9))?;
        let max_wear = seq.next_element()?.ok_or_else(|| short(10))?;
        let steps = seq.next_element()?.ok_or_else(|| short(11))?;
        let records = seq.next_element()?.ok_or_else(|| short(12))?;
        let out_of_range = seq.next_element()?.ok_or_else(|| short(13))?;
        let rejected = seq.next_element()?.ok_or_else(|| short(14))?;
        Ok(StateHead {
            version,
            table_len,
            table_crc,
            kind,
            ny,
            nz,
            pending,
            total,
            distance,
            l_pred,
            max_wear,
            steps,
            records,
            out_of_range,
            rejected,
        })
    }
}

/// A sequence of `f64` into a caller buffer; the value is the count.
struct PointsSeed<'b>(&'b mut [f64]);

impl<'de> serde::de::DeserializeSeed<'de> for PointsSeed<'_> {
    type Value = usize;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<usize, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> serde::de::Visitor<'de> for PointsSeed<'_> {
    type Value = usize;
    fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("a sequence of profile coordinates")
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<usize, A::Error> {
        let mut n = 0usize;
        while let Some(v) = seq.next_element::<f64>()? {
            let slot = self.0.get_mut(n).ok_or_else(|| {
                <A::Error as serde::de::Error>::invalid_length(n + 1, &"at most N points")
            })?;
            *slot = v;
            n += 1;
        }
        Ok(n)
    }
}

/// Decode one slot payload in place: `Some` only if it is exactly one state (no byte left).
fn decode_state(payload: &[u8], y: &mut [f64], z: &mut [f64]) -> Option<StateHead> {
    use serde::de::DeserializeSeed;
    let mut de = postcard::Deserializer::from_bytes(payload);
    let head = StateSeed { y, z }.deserialize(&mut de).ok()?;
    match de.finalize() {
        Ok([]) => Some(head),
        _ => None,
    }
}

/// The predicted depth-limited distance of a step (module docs, "Step criterion").
fn predicted(report: &StepReport, depth_limit: f64) -> f64 {
    if report.limited_by_distance && report.max_depth > 0.0 {
        report.distance * depth_limit / report.max_depth
    } else {
        report.distance
    }
}

impl<'t, const N: usize> Estimator<'t, N> {
    /// A placeholder estimator without a table, a profile or valid parameters (`const`: a
    /// `static` gets it without a temporary on the stack); give it its state in place with
    /// [`Estimator::restore_into`]. Until then every wear step fails (`InvalidParams`).
    pub const fn empty() -> Self {
        Self {
            bytes: &[],
            table: Table::empty(),
            params: ZERO_PARAMS,
            profile: Profile::empty(ProfileKind::Wheel),
            pending: [0.0; MAX_CURVES],
            total: [0.0; MAX_CURVES],
            distance: 0.0,
            l_pred: None,
            max_wear: 0.0,
            steps: 0,
            records: 0,
            out_of_range: 0,
            rejected: 0,
        }
    }

    /// A new estimator on the table `table` (parsed and validated here) starting from `profile`
    /// (a wheel profile, copied).
    pub fn new(
        table: &'t [u8],
        profile: &Profile<N>,
        params: EstimatorParams,
    ) -> Result<Self, EstimatorError> {
        let bytes = table;
        let table = parse_table(bytes)?;
        check_params(&params)?;
        if profile.kind() != ProfileKind::Wheel {
            return Err(EstimatorError::InvalidProfile(None));
        }
        Ok(Self {
            bytes,
            table,
            params,
            profile: profile.clone(),
            pending: [0.0; MAX_CURVES],
            total: [0.0; MAX_CURVES],
            distance: 0.0,
            l_pred: None,
            max_wear: 0.0,
            steps: 0,
            records: 0,
            out_of_range: 0,
            rejected: 0,
        })
    }

    /// The parsed table.
    pub fn table(&self) -> &Table<'t> {
        &self.table
    }

    /// The table bytes (as given to [`Estimator::new`] / [`Estimator::restore`]).
    pub fn table_bytes(&self) -> &'t [u8] {
        self.bytes
    }

    /// The parameters.
    pub fn params(&self) -> &EstimatorParams {
        &self.params
    }

    fn wheels(&self) -> &'static [usize] {
        WHEEL_MAP.get(..self.table.wheels()).unwrap_or(&[])
    }

    /// Accumulate every curve with the weights `w` into `work` (curve order of the table).
    fn accumulate<const M: usize, const C: usize, const F: usize, const R: usize>(
        &self,
        w: &[f64; MAX_CURVES],
        work: &mut EstimatorWork<N, M, C, F, R>,
        params: &WearStepParams,
    ) -> Result<(), EstimatorError> {
        work.wear.clear();
        for (i, &wi) in w.iter().enumerate().take(self.table.curves()) {
            let view = self
                .table
                .curve(i)
                .ok_or(EstimatorError::Table(LutError::Count {
                    what: "curve index",
                    value: i,
                }))?;
            if wi != 0.0 {
                // (a curve of weight 0 is not evaluated: no rail needed)
                // (both sides: `parse_table` refused tables with a rail per side)
                work.mount(&self.table, usize::from(view.info().key.rail[0]))?;
            }
            let rig = Rig {
                rails: core::slice::from_ref(&work.rail),
                wheelset: self.table.wheelset(),
                track: self.table.track(),
            };
            wearstep::accumulate_curve(
                core::slice::from_ref(&self.profile),
                self.wheels(),
                i,
                &OnMountedRail(&view),
                wi,
                &rig,
                params,
                &mut work.wear,
            )
            .map_err(EstimatorError::Step)?;
        }
        Ok(())
    }

    /// `L_pred` from a wear step with the design weights on a copy of the profile.
    fn predict<const M: usize, const C: usize, const F: usize, const R: usize>(
        &mut self,
        work: &mut EstimatorWork<N, M, C, F, R>,
    ) -> Result<f64, EstimatorError> {
        let mut w = [0.0; MAX_CURVES];
        for (i, o) in w.iter_mut().enumerate().take(self.table.curves()) {
            *o = self.table.curve(i).map(|c| c.info().weight).unwrap_or(0.0);
        }
        let params = self.params.step;
        self.accumulate(&w, work, &params)?;
        // A trial step: the update is built and checked in the workspace, not stored (no copy
        // of the profile on the stack).
        let report = wearstep::trial_step(
            core::slice::from_mut(&mut self.profile),
            &params,
            &mut work.wear,
        )
        .map_err(EstimatorError::Step)?;
        Ok(predicted(&report, params.depth_limit))
    }

    /// Feed one record: reject it, or classify and accumulate it and run a wear step if the
    /// criterion is met (module docs). On `Err` nothing changed.
    pub fn push<const M: usize, const C: usize, const F: usize, const R: usize>(
        &mut self,
        rec: &UsageRecord,
        work: &mut EstimatorWork<N, M, C, F, R>,
    ) -> Result<Event, EstimatorError> {
        let c = match classify(&self.table, rec, &self.params.classify) {
            Ok(c) => c,
            Err(e) => {
                self.rejected = self.rejected.saturating_add(1);
                return Ok(Event::Rejected(e));
            }
        };
        let l_pred = match self.l_pred {
            Some(l) => l,
            None => self.predict(work)?,
        };
        let mut share = [0.0; MAX_CURVES];
        split_distance(&self.table, &c, rec.distance, &mut share);
        let mut pending = self.pending;
        for (p, s) in pending.iter_mut().zip(share.iter()) {
            *p += s;
        }
        let sum: f64 = pending.iter().sum();
        let limit = self.params.step.distance_limit;
        let mut event = Event::Accumulated { curve: c.curve };
        let mut new_l_pred = l_pred;
        let mut new_wear = self.max_wear;
        let mut new_steps = self.steps;
        if sum > 0.0 && sum >= l_pred.min(limit) {
            let report = self.wear_in(&mut pending, sum, work)?;
            // (the profile is stored: nothing below can fail)
            new_l_pred = predicted(&report, self.params.step.depth_limit);
            new_wear += report.max_depth;
            new_steps = new_steps.saturating_add(1);
            event = Event::WearStep { report };
        }
        self.pending = pending;
        for (t, s) in self.total.iter_mut().zip(share.iter()) {
            *t += s;
        }
        self.distance += rec.distance;
        self.l_pred = Some(new_l_pred);
        self.max_wear = new_wear;
        self.steps = new_steps;
        self.records = self.records.saturating_add(1);
        if c.out_of_range {
            self.out_of_range = self.out_of_range.saturating_add(1);
        }
        Ok(event)
    }

    /// One wear step of `pending` (per-curve distances, `sum` = their sum > 0) with
    /// `distance_limit = min(params, sum)`; on success the profile is updated and `pending`
    /// keeps what the step did not wear in (a depth-limited step scales it by the rest). The
    /// step of [`Self::push`] and [`Self::flush`]. On `Err` the profile is unchanged.
    fn wear_in<const M: usize, const C: usize, const F: usize, const R: usize>(
        &mut self,
        pending: &mut [f64; MAX_CURVES],
        sum: f64,
        work: &mut EstimatorWork<N, M, C, F, R>,
    ) -> Result<StepReport, EstimatorError> {
        let params = WearStepParams {
            distance_limit: self.params.step.distance_limit.min(sum),
            ..self.params.step
        };
        self.accumulate(pending, work, &params)?;
        let report = wearstep::apply_step(
            core::slice::from_mut(&mut self.profile),
            &params,
            &mut work.wear,
        )
        .map_err(EstimatorError::Step)?;
        let l = report.distance;
        if l < sum {
            let f = (sum - l) / sum;
            for p in pending.iter_mut() {
                *p *= f;
            }
        } else {
            *pending = [0.0; MAX_CURVES];
        }
        Ok(report)
    }

    /// Wear the pending distance into the profile now: one wear step with the pending
    /// per-curve distances as weights and `distance_limit = min(params, ΣD)`, as [`push`]
    /// makes when its criterion is met, whether or not `ΣD` reached the predicted step. A
    /// depth-limited step carries the rest over as `push` does (call again). `Ok(None)` if
    /// nothing is pending. For comparing two estimators at the same worn-in distance (the
    /// end of a replay) and for a unit that reports its profile before a reprofiling. On `Err`
    /// nothing changed.
    ///
    /// [`push`]: Estimator::push
    pub fn flush<const M: usize, const C: usize, const F: usize, const R: usize>(
        &mut self,
        work: &mut EstimatorWork<N, M, C, F, R>,
    ) -> Result<Option<StepReport>, EstimatorError> {
        let mut pending = self.pending;
        let sum: f64 = pending.iter().sum();
        if sum.is_nan() || sum <= 0.0 {
            return Ok(None);
        }
        let report = self.wear_in(&mut pending, sum, work)?;
        self.pending = pending;
        self.l_pred = Some(predicted(&report, self.params.step.depth_limit));
        self.max_wear += report.max_depth;
        self.steps = self.steps.saturating_add(1);
        Ok(Some(report))
    }

    /// The current wheel profile.
    pub fn profile(&self) -> &Profile<N> {
        &self.profile
    }
    /// Wear steps performed.
    pub fn steps(&self) -> u32 {
        self.steps
    }
    /// Accepted records.
    pub fn records(&self) -> u32 {
        self.records
    }
    /// Total running distance of the accepted records \[m\].
    pub fn distance(&self) -> f64 {
        self.distance
    }
    /// Measured distance not yet worn into the profile, `ΣD_i` \[m\] (the distance since the
    /// last step plus any carried-over remainder).
    pub fn distance_since_step(&self) -> f64 {
        self.pending.iter().sum()
    }
    /// Accumulated wear depth `Σ max_depth` of the steps \[m\] (module docs).
    pub fn max_wear(&self) -> f64 {
        self.max_wear
    }
    /// Rejected records.
    pub fn rejected(&self) -> u32 {
        self.rejected
    }
    /// Accepted records outside the table's range.
    pub fn out_of_range(&self) -> u32 {
        self.out_of_range
    }
    /// Measured running distance classified to curve `i` since the start \[m\].
    pub fn curve_distance(&self, i: usize) -> Option<f64> {
        if i < self.table.curves() {
            self.total.get(i).copied()
        } else {
            None
        }
    }
    /// `D_i`: measured distance of curve `i` not yet worn into the profile \[m\].
    pub fn pending_distance(&self, i: usize) -> Option<f64> {
        if i < self.table.curves() {
            self.pending.get(i).copied()
        } else {
            None
        }
    }
    /// The predicted depth-limited step distance `L_pred` \[m\] (`None` before the first
    /// accepted record).
    pub fn predicted_step(&self) -> Option<f64> {
        self.l_pred
    }

    /// FNV-1a-style 64-bit digest of the profile: for every point in order, `y.to_bits()` then
    /// `z.to_bits()` folded as one word each, `h = (h ^ w) · 0x100000001b3` from the offset
    /// `0xcbf29ce484222325` (the digest the firmware harness and the host tests compare).
    pub fn profile_digest(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for (y, z) in self.profile.y().iter().zip(self.profile.z().iter()) {
            for w in [y.to_bits(), z.to_bits()] {
                h = (h ^ w).wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
        h
    }

    /// Sd, Sh, qR of the current profile (EN 15313, [`measures::wheel_measures`]).
    pub fn measures(&self) -> Result<WheelMeasures, EstimatorError> {
        let p = &self.profile;
        measures::wheel_measures(|y| p.height(y).unwrap_or(f64::NAN), p.y_min(), p.y_max())
            .map_err(EstimatorError::Measures)
    }

    /// EN 15302 equivalent conicity at 3 mm of the current profile (both wheels) on the table's
    /// rail 0, Δr on [`DR_GRID`], default contact detection (as `wearcore-cli run` reports it).
    pub fn conicity<const M: usize, const C: usize, const F: usize, const R: usize>(
        &self,
        work: &mut EstimatorWork<N, M, C, F, R>,
    ) -> Result<f64, EstimatorError> {
        if self.table.rails() == 0 {
            return Err(EstimatorError::TooManyRails { rails: 0 });
        }
        work.mount(&self.table, 0)?;
        let EstimatorWork { rail, wear, .. } = work;
        let contact = wear
            .contact_work()
            .ok_or(EstimatorError::Step(WearStepError::InvalidGrid))?;
        let rail = &*rail;
        let p = &self.profile;
        let track = self.table.track();
        let geo = ContactGeometry::new(
            [p, p],
            [rail, rail],
            self.table.wheelset(),
            &track,
            DetectionParams::default(),
        )
        .map_err(EstimatorError::Contact)?;
        let mut dr = [0.0; DR_LEN];
        let n = sweep::delta_r_table(&geo, &DR_GRID, contact, &mut dr)
            .map_err(|(_, e)| EstimatorError::Contact(e))?;
        let d = DeltaR::new(dr.get(..n).unwrap_or(&[]), DR_GRID.from, DR_GRID.step)
            .map_err(EstimatorError::Conicity)?;
        conicity::equivalent_conicity(&d, CONICITY_AMPLITUDE)
            .map(|c| c.tan_gamma_e)
            .map_err(EstimatorError::Conicity)
    }

    /// Serialise the state into `slot` with sequence number `seq` ([`state::save`]); returns the
    /// record length. Saved: table identity, profile points, `D_i`, per-curve totals, distance,
    /// `L_pred`, accumulated wear, counters. Not saved: the parameters (pass the same ones to
    /// [`Estimator::restore`]).
    pub fn save(&self, seq: u32, slot: &mut [u8]) -> Result<usize, EstimatorError> {
        let n = self.table.curves();
        let s = StateRef {
            version: STATE_VERSION,
            table_len: self.table.len() as u32,
            table_crc: self.table.payload_crc(),
            kind: self.profile.kind(),
            y: self.profile.y(),
            z: self.profile.z(),
            pending: self.pending.get(..n).unwrap_or(&[]),
            total: self.total.get(..n).unwrap_or(&[]),
            distance: self.distance,
            l_pred: self.l_pred,
            max_wear: self.max_wear,
            steps: self.steps,
            records: self.records,
            out_of_range: self.out_of_range,
            rejected: self.rejected,
        };
        state::save(&s, seq, slot).map_err(EstimatorError::State)
    }

    /// Restore the newest valid state of the slots `a`, `b` ([`state::restore`]) on `table`
    /// (must be the table it was saved with) with `params`; returns the estimator and the
    /// sequence number of the restored record.
    pub fn restore(
        table: &'t [u8],
        a: &[u8],
        b: &[u8],
        params: EstimatorParams,
    ) -> Result<(Self, u32), EstimatorError> {
        let bytes = table;
        let table = parse_table(bytes)?;
        check_params(&params)?;
        let r = state::restore::<StateOwned<N>>(a, b).map_err(EstimatorError::State)?;
        let s = &r.value;
        check_state(
            &table,
            StateCheck {
                version: s.version,
                table_len: s.table_len,
                table_crc: s.table_crc,
                kind: s.kind,
                pending: &s.pending,
                total: &s.total,
                distance: s.distance,
                max_wear: s.max_wear,
                l_pred: s.l_pred,
            },
        )?;
        let profile = Profile::from_slices(s.kind, &s.y, &s.z)
            .map_err(|e| EstimatorError::InvalidProfile(Some(e)))?;
        let mut pending = [0.0; MAX_CURVES];
        let mut total = [0.0; MAX_CURVES];
        for (o, v) in pending.iter_mut().zip(s.pending.iter()) {
            *o = *v;
        }
        for (o, v) in total.iter_mut().zip(s.total.iter()) {
            *o = *v;
        }
        Ok((
            Self {
                bytes,
                table,
                params,
                profile,
                pending,
                total,
                distance: s.distance,
                l_pred: s.l_pred,
                max_wear: s.max_wear,
                steps: s.steps,
                records: s.records,
                out_of_range: s.out_of_range,
                rejected: s.rejected,
            },
            r.seq,
        ))
    }

    /// [`Estimator::restore`] in place: the newest valid state of the slots `a`, `b` on `table`
    /// with `params` replaces this estimator's state; returns the sequence number. The same
    /// slot choice (a slot is valid if its record checks and its payload decodes into exactly
    /// one state; the newer valid one wins), the same checks, errors and resulting estimator,
    /// bit for bit, but the state is decoded straight into `work`'s buffers (the profile points)
    /// instead of a decoded copy and a by-value estimator on the stack. On error `self` is
    /// unchanged.
    pub fn restore_into<const M: usize, const C: usize, const F: usize, const R: usize>(
        &mut self,
        table: &'t [u8],
        a: &[u8],
        b: &[u8],
        params: EstimatorParams,
        work: &mut EstimatorWork<N, M, C, F, R>,
    ) -> Result<u32, EstimatorError> {
        let bytes = table;
        let table = parse_table(bytes)?;
        check_params(&params)?;
        let (ia, ib) = (state::inspect(a), state::inspect(b));
        let b_first =
            matches!((&ia, &ib), (Ok((ha, _)), Ok((hb, _))) if state::is_newer(hb.seq, ha.seq));
        let order = if b_first { [1, 0] } else { [0, 1] };
        let (y, z, prof) = work
            .wear
            .point_buffers()
            .ok_or(EstimatorError::Step(WearStepError::InvalidGrid))?;
        let mut faults = [state::SlotFault::Decode; 2];
        let mut found = None;
        for k in order {
            let (insp, fault) = match k {
                0 => (&ia, &mut faults[0]),
                _ => (&ib, &mut faults[1]),
            };
            match insp {
                Err(f) => *fault = *f,
                Ok((h, payload)) => match decode_state(payload, &mut y[..], &mut z[..]) {
                    Some(head) => {
                        found = Some((h.seq, head));
                        break;
                    }
                    None => *fault = state::SlotFault::Decode,
                },
            }
        }
        let (seq, s) = found.ok_or(EstimatorError::State(StateError::NoValidSlot {
            a: faults[0],
            b: faults[1],
        }))?;
        check_state(
            &table,
            StateCheck {
                version: s.version,
                table_len: s.table_len,
                table_crc: s.table_crc,
                kind: s.kind,
                pending: &s.pending,
                total: &s.total,
                distance: s.distance,
                max_wear: s.max_wear,
                l_pred: s.l_pred,
            },
        )?;
        let (py, pz) = (y.get(..s.ny).unwrap_or(&[]), z.get(..s.nz).unwrap_or(&[]));
        prof.fill_from_slices(s.kind, py, pz)
            .map_err(|e| EstimatorError::InvalidProfile(Some(e)))?;
        // (nothing below can fail)
        self.bytes = bytes;
        self.table = table;
        self.params = params;
        self.profile.copy_from(prof);
        self.pending = [0.0; MAX_CURVES];
        self.total = [0.0; MAX_CURVES];
        for (o, v) in self.pending.iter_mut().zip(s.pending.iter()) {
            *o = *v;
        }
        for (o, v) in self.total.iter_mut().zip(s.total.iter()) {
            *o = *v;
        }
        self.distance = s.distance;
        self.l_pred = s.l_pred;
        self.max_wear = s.max_wear;
        self.steps = s.steps;
        self.records = s.records;
        self.out_of_range = s.out_of_range;
        self.rejected = s.rejected;
        Ok(seq)
    }
}
