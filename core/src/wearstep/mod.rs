//! The wear step of the KTH method: from stored MBS samples to an updated wheel profile
//! (method.md §1.3–§1.8 and §2; docs/wearstep.md).
//!
//! # Chain (per type curve, per wheelset, per sample)
//! 1. **Contact detection** on the *current* profiles at the stored lateral displacement `eta`
//!    ([`ContactGeometry::solve`], rigid + Winkler, both wheels of the wheelset at once, the rail
//!    `rails[key.rail[0]]` mounted on the left and `rails[key.rail[1]]` on the right, e.g. the low
//!    and the high rail of a left curve; wheelset yaw ignored as GENSYS KPF does). The
//!    wheel loads are the stored totals of the two wheels. The roll of the previous sample of the
//!    same wheelset seeds the roll iteration (deterministic: samples run in order).
//!    With `params.tracking` ([`FlangeTracking`], *flange-contact tracking*, our addition for
//!    samples simulated on another profile) the wheelset is first shifted laterally until the
//!    flange patches of the controlling wheel carry the share of its load that its stored flange
//!    contacts carried: on a worn flange the MBS would have pressed the wheelset further out
//!    than the stored `eta` (docs/wearstep.md, "Flange-contact tracking").
//! 2. **Matching** of the detected Winkler patches to the stored contacts
//!    ([`crate::table::records::WheelRecord::contacts`], [`match_contacts`]): the wheel's stored
//!    total normal force is shared among the detected patches in proportion to their Winkler
//!    loads (the current geometry decides where the load goes); the creepages come from the
//!    stored contacts: every detected patch belongs to the loaded stored contact nearest in
//!    `y_wheel`, a stored contact weights its patches by their Winkler loads, a stored contact
//!    that owns no patch weights the patch nearest to it, and a patch's creepages are the
//!    weighted mean of what it received. The stored total normal force of the wheel is
//!    conserved exactly. (Giving each stored contact's force to its own patches instead put a
//!    stored 61 kN flange-root force on a 0.4 N flange-root sliver of a worn profile — p0 ≈ 9 GPa
//!    and seizure wear; docs/wearstep.md, "Matching".) A stored wheel without load
//!    (`n = 0` or all forces 0) is *lifted*: no wear, counted in [`StepReport::lifted`]. A loaded
//!    wheel for which detection finds no Winkler patch (no rail below it) is *undetected*: no
//!    wear, counted in [`StepReport::undetected`] (the caller decides whether that is
//!    acceptable).
//! 3. Per loaded patch: **Hertz** ([`hertz::solve`]) with `A = cos γ/(2r)` and the patch's
//!    equivalent lateral curvature `B = 4 d_max / w²` (see [`lateral_curvature`]; bounded by the
//!    detection's [`hertz::HertzLimits`]) and the matched force;
//!    **FASTSIM 50 × 50** with the matched creepages, the key's friction and speed;
//!    **Archard/Jendel** wear with the wear map of the side's lubrication
//!    (`params.wear_maps[key.lubrication[side]]`); and [`WearDistribution::accumulate`] over the
//!    sample's running distance `info.sample_spacing` (the patch `+y` points to the field side
//!    on a left wheel, to the flange on a right wheel, fastsim.rs). Hertz, FASTSIM and the wear
//!    of a patch are the patch kernel [`crate::wear::patch::solve_patch`] (streaming FASTSIM).
//!
//! # Weighting (method.md eq. §1.5)
//! Curve `i` has `n_i` samples of spacing `Δs_i`; its simulated distance is `L_i = n_i Δs_i`
//! and `w_{j,i}(y) = Σ_k w_{j,i,k}(y)` the wear of wheel `j` over that distance. The type curve
//! represents the share `ω_i / Σω` of the network's running distance, so a vehicle that runs
//! `L` metres of network runs `L ω_i/Σω` metres of curve `i` and wears
//! `L ω_i/Σω · w_{j,i}/L_i` there. The wear **per metre of network running** is
//!
//! ```text
//! r_j(y) = Σ_i (ω_i / Σ_k ω_k) · w_{j,i}(y) / L_i          [m of depth per m of running]
//! ```
//!
//! (method.md's `Σ_i w_{j,i} L_tot,i / L_tot,nw` with `L_tot,i = L_tot,m ω_i/Σω` and the
//! simulated distance divided out). The weights are normalised by their sum, so they may be
//! shares (`info.weight`, Σ = 1) or measured running distances ([`wear_step_weighted`]).
//!
//! # Profiles shared by wheels
//! `wheel_profile[j]` is the profile wheel `j` wears. The rate of a profile is the mean of the
//! rates of the wheels mapped to it (per curve: `1/n_p` with `n_p` the number of the curve's
//! wheels mapped to `p`). With `params.symmetric` the two wheels of each wheelset are first
//! replaced by their mean (profiles are side-agnostic, method.md §1.1).
//!
//! # Step scaling (method.md §1.6)
//! The profile rate is smoothed (`params.wear_smoothing`, a cut-off wavelength of the Reinsch
//! smoothing spline, negative values from the smoother's ringing clamped to 0). With `r_max` the
//! largest smoothed rate over all profiles, the step distance is
//! `L_step = depth_limit / r_max`, capped at `distance_limit`; the step wear is
//! `w_step(y) = L_step · r(y)` (max depth `depth_limit`, or less when the cap applies).
//!
//! # Profile update (method.md §1.7–§1.8)
//! The wheel material lies above its profile curve (`r = r0 − z`): wear moves each knot along
//! the **inward** normal `(−sin Γ, cos Γ)`, `Γ = atan(dz/dy)`:
//! `y_new = y − w sin Γ`, `z_new = z + w cos Γ` (radius reduced: `z` grows; on the flange face,
//! `dz/dy > 0`, the face moves toward the flange back — the flange thins). method.md writes
//! `y + w sin Γ` in a frame whose angle has the opposite sign; docs/wearstep.md. The moved knots
//! must stay strictly increasing in `y` (otherwise the offset curve has **folded**:
//! [`WearStepError::Fold`]). The update **only removes material**: the profile smoothing
//! (`params.profile_smoothing`) smooths the step's normal depth along the arc before the move
//! (clamped to `≥ 0`, re-scaled to the unsmoothed area), not the heights `z(y)` (whose
//! smoothing moved the profile outward where it is concave: 0.056 mm on the thesis set's
//! front flank in one step); the moved knots are resampled on the old profile's uniform grid
//! (`params.profile_step`) over the **old** range (the extent is kept), each height clamped to
//! `≥` the old one (docs/wearstep.md, "Profile update"). On any error
//! no profile of the caller is changed (all updates are checked before the first is stored).
//!
//! # Sizes
//! [`WearWork`] holds the contact workspace (`ContactWork<C, F>`, ≈ `2 (16 C + 42 F)` bytes:
//! ≈ 118 KB for the default 1024 × 1024), the streaming FASTSIM 50 × 50 (≈ 6 KB), two patch
//! distributions and `2 · P` rate arrays of `M` bins, one smoothing scratch of `N` points, four
//! `N`-point buffers and a scratch `Profile<N>` for the in-place profile update: roughly
//! `2(16C + 42F) + 6 KB + (48 + 16P)·M + 100·N` bytes; see
//! `core::mem::size_of::<WearWork<N, M, P, C, F>>()`. Box it on the host, or make it a `static`
//! with [`WearWork::empty`] + [`WearWork::init`]. No recursion; the step keeps no profile on the
//! stack (the update is built in the workspace).

mod error;
mod matching;
mod observe;
mod params;
pub mod rail;
mod tracking;
mod update;

#[cfg(test)]
mod tests;

pub use error::{Location, WearStepError};
pub use matching::{lateral_curvature, match_contacts};
pub use observe::{PatchDone, PatchSink, PatchStart};
pub use params::{FlangeTracking, WearStepParams};

use crate::contact::wheelset::{Side, TrackGeometry, WheelsetGeometry};
use crate::contact::{ContactError, ContactGeometry, ContactWork, MountedRail, MAX_CONTACTS};
use crate::math;
use crate::profile::spline::{self, SmoothingWork};
use crate::profile::Profile;
use crate::table::records::{CurveSamples, WheelRecord};
use crate::tangential::fastsim::{Bound, FastsimStrips};
use crate::wear::patch::{self, NormalProblem, PatchError, PatchInput, PatchWork, TangentialLoad};
use crate::wear::{
    ContactOnProfile, Lubrication, PatchLateral, WearDistribution, WearGrid, WearModel,
};
use tracking::{track, Tracked};
use update::{updated_profile, Scratch};

/// Largest number of distinct wheel profiles one step updates.
pub const MAX_PROFILES: usize = 8;

/// FASTSIM grid of the KTH method (method.md §1.3).
const GRID: usize = 50;

/// The track and vehicle the samples were simulated on.
#[derive(Debug, Clone, Copy)]
pub struct Rig<'a, const N: usize> {
    /// Mounted rails, indexed by [`crate::table::records::TypeCurveKey::rail`].
    pub rails: &'a [MountedRail<N>],
    /// Wheelset dimensions.
    pub wheelset: WheelsetGeometry,
    /// Track dimensions.
    pub track: TrackGeometry,
}

/// Outcome of one wear step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// Running distance of the step `L_step` \[m\].
    pub distance: f64,
    /// Largest applied wear depth over all profiles \[m\] (= `depth_limit` unless capped).
    pub max_depth: f64,
    /// `true` when the distance cap `distance_limit` applied.
    pub limited_by_distance: bool,
    /// Worn cross-section area per profile `Σ w dy √(1 + z'²)` \[m²\] (0 for unused slots).
    pub worn_area: [f64; MAX_PROFILES],
    /// Loaded patches evaluated (over all curves, wheels, samples).
    pub patches: u32,
    /// Loaded wheel samples without any detected patch (no wear).
    pub undetected: u32,
    /// Wheelset samples re-detected at a shifted `eta` by flange-contact tracking.
    pub tracked: u32,
    /// Wheelset samples whose flange contact tracking could not restore (kept at the stored
    /// `eta`): no shift within `max_shift`, or the two wheels asked for opposite shifts.
    pub untracked: u32,
    /// Wheel samples stored as lifted (no load, no wear).
    pub lifted: u32,
    /// Fraction of the worn volume that fell outside the wear grid (lost) [-].
    pub outside_fraction: f64,
}

/// Workspace of the wear step: contact work, FASTSIM, distributions, smoothing scratch.
/// `N` is the profile capacity, `M` the number of bins of the wear grid, `P` the number of
/// profiles one step can update (at most [`MAX_PROFILES`]; 1 for an onboard unit), `C` and `F`
/// the coarse and fine capacities of the contact workspace ([`ContactWork`]; the defaults
/// 1024 × 1024 are the host's). See the module docs for its size.
#[derive(Clone)]
pub struct WearWork<
    const N: usize,
    const M: usize,
    const P: usize = MAX_PROFILES,
    const C: usize = 1024,
    const F: usize = 1024,
> {
    /// The scratch of the two phases of a step, time-shared ([`Phase`]): the contact solves
    /// and patches of the accumulation, or the rate smoothing and profile update of the apply.
    phase: Phase<N, M, P, C, F>,
    side: [WearDistribution<M>; 2],
    /// Σ ω_i w_i / (L_i n_p) per profile (not yet divided by Σω).
    rate: [[f64; M]; P],
    /// Worn volume rate per profile, same weighting [m³/m · Σω].
    volume_rate: [f64; P],
    grid: WearGrid,
    weight_sum: f64,
    volume_in: f64,
    volume_outside: f64,
    patches: u32,
    undetected: u32,
    lifted: u32,
    tracked: u32,
    untracked: u32,
    applied: bool,
}

impl<const N: usize, const M: usize, const P: usize, const C: usize, const F: usize>
    WearWork<N, M, P, C, F>
{
    /// An all-zero workspace without a grid (`const`: a `static` gets it without any temporary
    /// on the stack). [`Self::init`] it before use; until then every step fails.
    pub const fn empty() -> Self {
        Self {
            phase: Phase::Update(UpdateScratch::new()),
            side: [WearDistribution::empty(), WearDistribution::empty()],
            rate: [[0.0; M]; P],
            volume_rate: [0.0; P],
            grid: WearGrid::EMPTY,
            weight_sum: 0.0,
            volume_in: 0.0,
            volume_outside: 0.0,
            patches: 0,
            undetected: 0,
            lifted: 0,
            tracked: 0,
            untracked: 0,
            applied: false,
        }
    }

    /// In place: the wear grid `y0 + k·dy`, `k = 0..M`, everything accumulated forgotten (as
    /// [`Self::new`], without a temporary). Needs `4 ≤ M ≤ N` (the smoothing scratch is
    /// shared) and `P ≥ 1`.
    pub fn init(&mut self, y0: f64, dy: f64) -> Result<(), WearStepError> {
        let grid = WearGrid::uniform(y0, dy, M).ok_or(WearStepError::InvalidGrid)?;
        self.init_grid(&grid)
    }

    /// In place: the wear grid `grid` (uniform or piecewise uniform, [`WearGrid`]; `M` bins),
    /// everything accumulated forgotten. Needs `4 ≤ M ≤ N` and `P ≥ 1`.
    pub fn init_grid(&mut self, grid: &WearGrid) -> Result<(), WearStepError> {
        if M < 4 || M > N || P == 0 || grid.bins() != M {
            return Err(WearStepError::InvalidGrid);
        }
        for d in self.side.iter_mut() {
            d.init_grid(grid).map_err(|_| WearStepError::InvalidGrid)?;
        }
        self.phase
            .solve()
            .ok_or(WearStepError::InvalidGrid)?
            .patch
            .tangential
            .init()
            .map_err(|_| WearStepError::InvalidGrid)?;
        // (the phase is the accumulation's now: the apply's bin centres are rebuilt from this
        // grid when it next starts)
        self.grid = *grid;
        self.clear();
        Ok(())
    }

    /// Workspace with the wear grid `y0 + k·dy`, `k = 0..M` (profile lateral coordinate \[m\]);
    /// it must cover the worn part of the profile (e.g. `y0 = −0.070`, `dy = 0.1 mm`, `M = 1301`
    /// for S1002). Volume outside the grid is lost and reported. By value: box it on the host,
    /// or use [`Self::empty`] + [`Self::init`] for a `static`.
    pub fn new(y0: f64, dy: f64) -> Result<Self, WearStepError> {
        let mut w = Self::empty();
        w.init(y0, dy)?;
        Ok(w)
    }

    /// Two `N`-point buffers and the scratch profile, free between steps (lent to the
    /// estimator's in-place restore; they share memory with the contact workspace).
    pub(crate) fn point_buffers(
        &mut self,
    ) -> Option<(&mut [f64; N], &mut [f64; N], &mut Profile<N>)> {
        self.phase
            .update(&self.grid)
            .map(|u| (&mut u.py, &mut u.pz, &mut u.prof))
    }

    /// The contact workspace (lent to other contact evaluations between steps, e.g. the
    /// estimator's conicity; it holds no state between calls and shares memory with the
    /// update's buffers).
    pub(crate) fn contact_work(&mut self) -> Option<&mut ContactWork<C, F>> {
        self.phase.solve().map(|s| &mut s.contact)
    }

    /// Forget everything accumulated (grid kept). [`wear_step`] calls it first.
    pub fn clear(&mut self) {
        for s in self.side.iter_mut() {
            s.clear();
        }
        self.rate = [[0.0; M]; P];
        self.volume_rate = [0.0; P];
        if let Phase::Update(u) = &mut self.phase {
            u.step = [[0.0; M]; P];
        }
        self.weight_sum = 0.0;
        self.volume_in = 0.0;
        self.volume_outside = 0.0;
        self.patches = 0;
        self.undetected = 0;
        self.lifted = 0;
        self.tracked = 0;
        self.untracked = 0;
        self.applied = false;
    }

    /// Origin and (first) bin width of the wear grid: on a uniform grid bin `k` covers
    /// `[y0 + k dy, y0 + (k+1) dy)` ([`Self::wear_grid`] for a graded one).
    pub fn grid(&self) -> (f64, f64) {
        (self.grid.start(), self.grid.width(0))
    }

    /// The wear grid.
    pub fn wear_grid(&self) -> &WearGrid {
        &self.grid
    }

    /// Centre of bin `k` \[m\].
    pub fn bin_centre(&self, k: usize) -> f64 {
        self.grid.centre(k)
    }

    /// Sum of the weights accumulated so far.
    pub fn weight_sum(&self) -> f64 {
        self.weight_sum
    }

    /// Unsmoothed wear rate of `profile` per metre of network running (normal depth \[m/m\]),
    /// written into `out` (`r_p(y)` of the module docs). `None` for a profile out of range or
    /// before any weight was accumulated.
    pub fn rate(&self, profile: usize, out: &mut [f64; M]) -> Option<()> {
        let r = self.rate.get(profile)?;
        if self.weight_sum <= 0.0 {
            return None;
        }
        for (o, v) in out.iter_mut().zip(r.iter()) {
            *o = v / self.weight_sum;
        }
        Some(())
    }

    /// Worn volume of `profile` per metre of network running [m³/m] (before smoothing, including
    /// the volume outside the grid).
    pub fn volume_rate(&self, profile: usize) -> Option<f64> {
        if self.weight_sum <= 0.0 {
            return None;
        }
        self.volume_rate.get(profile).map(|v| v / self.weight_sum)
    }

    /// The scaled, smoothed step wear (normal depth \[m\] per bin) that the last successful
    /// [`apply_step`] applied to `profile`; `None` before that or out of range.
    pub fn distribution(&self, profile: usize) -> Option<&[f64; M]> {
        if !self.applied {
            return None;
        }
        match &self.phase {
            Phase::Update(u) => u.step.get(profile),
            Phase::Solve(_) => None,
        }
    }

    /// Move `profile` along its inward normals by the depth `depth` given on this workspace's
    /// grid, rebuild, resample and smooth it (module docs, "Profile update"). Fold and
    /// validity checks as in [`apply_step`]; `index` only labels errors.
    pub fn update_profile(
        &mut self,
        index: usize,
        profile: &Profile<N>,
        depth: &[f64; M],
        params: &WearStepParams,
    ) -> Result<Profile<N>, WearStepError> {
        params.validate()?;
        let grid = self.grid;
        let u = self
            .phase
            .update(&self.grid)
            .ok_or(WearStepError::InvalidGrid)?;
        let mut scratch = u.scratch();
        let top = depth.iter().fold(0.0f64, |a, b| a.max(*b));
        updated_profile(index, profile, depth, &grid, params, top, &mut scratch)?;
        Ok(u.prof.clone())
    }
}

/// Scratch of the accumulation: the contact workspace and the patch kernel's (the streaming
/// FASTSIM 50 × 50 and the strip wear).
#[derive(Clone)]
struct SolveScratch<const C: usize, const F: usize> {
    contact: ContactWork<C, F>,
    patch: PatchWork<FastsimStrips<GRID, GRID>, GRID>,
}

impl<const C: usize, const F: usize> SolveScratch<C, F> {
    const fn new() -> Self {
        Self {
            contact: ContactWork::new(),
            patch: PatchWork::new(FastsimStrips::empty()),
        }
    }
}

/// Scratch of the apply: the rate smoothing (`M` bins) and the profile update (`N` points),
/// and the applied step wear per profile (valid after [`apply_step`] until the next
/// accumulation).
#[derive(Clone)]
struct UpdateScratch<const N: usize, const M: usize, const P: usize> {
    step: [[f64; M]; P],
    /// Bin centres of the wear grid (set when the phase starts).
    x: [f64; M],
    sm_m: [f64; M],
    /// Smoothing scratch of the wear rate (`M` bins) and of the updated profile (`N` points):
    /// one workspace of `N ≥ M` points serves both.
    smooth: SmoothingWork<N>,
    /// The updated profile's points and the smoothed heights / second derivatives.
    py: [f64; N],
    pz: [f64; N],
    fz: [f64; N],
    fm: [f64; N],
    /// The moved / resampled / checked profile of the update (in place, no stack temporaries).
    prof: Profile<N>,
}

impl<const N: usize, const M: usize, const P: usize> UpdateScratch<N, M, P> {
    const fn new() -> Self {
        Self {
            step: [[0.0; M]; P],
            x: [0.0; M],
            sm_m: [0.0; M],
            smooth: SmoothingWork::new(),
            py: [0.0; N],
            pz: [0.0; N],
            fz: [0.0; N],
            fm: [0.0; N],
            prof: Profile::empty(crate::profile::ProfileKind::Wheel),
        }
    }

    fn scratch(&mut self) -> Scratch<'_, N> {
        Scratch {
            py: &mut self.py,
            pz: &mut self.pz,
            fz: &mut self.fz,
            fm: &mut self.fm,
            prof: &mut self.prof,
            smooth: &mut self.smooth,
        }
    }
}

/// The time-shared scratch of [`WearWork`]: the accumulation (contact solves, patches) and the
/// apply (smoothing, profile update) never run at once, so their buffers share one memory
/// (an onboard unit's RAM: issue 17 §5, docs/onboard.md). Switching re-initialises the other
/// phase's scratch in place; neither holds state across a switch (the contact workspace is
/// scratch of each solve, the FASTSIM strips are set up per patch, the update's buffers are
/// filled by each update). Results do not depend on it (the digests are unchanged).
///
/// Layout: rustc stores the tag in a niche of `Update`'s scratch, so `Solve` is a non-zero byte
/// and [`WearWork::empty`] starts in `Update` (all zero bits: a `static` workspace lands in
/// `.bss`, not in `.data` and flash; `init`/`init_grid` switch to `Solve`). An explicit
/// `repr(u8)` tag would also give zero bits but makes rustc build each switch's 17 KB scratch
/// as a stack temporary (firmware peak stack 11.9 → 29.4 KB, measured).
#[derive(Clone)]
#[allow(clippy::large_enum_variant)]
enum Phase<const N: usize, const M: usize, const P: usize, const C: usize, const F: usize> {
    Solve(SolveScratch<C, F>),
    Update(UpdateScratch<N, M, P>),
}

impl<const N: usize, const M: usize, const P: usize, const C: usize, const F: usize>
    Phase<N, M, P, C, F>
{
    /// The accumulation's scratch (switching to it if needed; `None` never happens).
    fn solve(&mut self) -> Option<&mut SolveScratch<C, F>> {
        if !matches!(self, Phase::Solve(_)) {
            *self = Phase::Solve(SolveScratch::new());
            if let Phase::Solve(s) = self {
                s.patch.tangential.init().ok()?;
            }
        }
        match self {
            Phase::Solve(s) => Some(s),
            Phase::Update(_) => None,
        }
    }

    /// The apply's scratch (switching to it if needed, with the bin centres of `grid`,
    /// `y0 + (k + ½) dy` on a uniform one; `None` never happens).
    fn update(&mut self, grid: &WearGrid) -> Option<&mut UpdateScratch<N, M, P>> {
        if !matches!(self, Phase::Update(_)) {
            *self = Phase::Update(UpdateScratch::new());
            if let Phase::Update(u) = self {
                for (k, v) in u.x.iter_mut().enumerate() {
                    *v = grid.centre(k);
                }
            }
        }
        match self {
            Phase::Update(u) => Some(u),
            Phase::Solve(_) => None,
        }
    }
}

fn lub_side(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

/// Check a record and return its stored total normal force.
fn record_load(r: &WheelRecord) -> Option<f64> {
    if !r.eta.is_finite() {
        return None;
    }
    let mut total = 0.0;
    for c in r.contacts() {
        let ok = c.normal_force.is_finite()
            && c.normal_force >= 0.0
            && c.y_wheel.is_finite()
            && c.creepage.iter().all(|v| v.is_finite());
        if !ok {
            return None;
        }
        total += c.normal_force;
    }
    Some(total)
}

/// Accumulate the wear of one type curve with network weight `weight` (a share or a running
/// distance; weights are normalised by their sum in [`apply_step`]). `curve_index` labels
/// errors. Profiles are only read.
///
/// On error the workspace holds a partial accumulation: [`WearWork::clear`] it before reuse
/// ([`wear_step`] does).
#[allow(clippy::too_many_arguments)]
pub fn accumulate_curve<
    const N: usize,
    const M: usize,
    const P: usize,
    const C: usize,
    const F: usize,
    const R: usize,
    S: CurveSamples,
>(
    profiles: &[Profile<N>],
    wheel_profile: &[usize],
    curve_index: usize,
    curve: &S,
    weight: f64,
    rig: &Rig<'_, R>,
    params: &WearStepParams,
    work: &mut WearWork<N, M, P, C, F>,
) -> Result<(), WearStepError> {
    accumulate_curve_observed(
        profiles,
        wheel_profile,
        curve_index,
        curve,
        weight,
        rig,
        params,
        work,
        &mut (),
    )
}

/// [`accumulate_curve`] reporting every wheelset sample and loaded patch to `sink`
/// ([`PatchSink`], diagnostics). The accumulated wear is that of [`accumulate_curve`], bit for
/// bit ([`accumulate_curve`] is this function with the no-op sink `()`). A curve of weight 0
/// is not evaluated and reports nothing.
#[allow(clippy::too_many_arguments)]
pub fn accumulate_curve_observed<
    const N: usize,
    const M: usize,
    const P: usize,
    const C: usize,
    const F: usize,
    const R: usize,
    S: CurveSamples,
    K: PatchSink,
>(
    profiles: &[Profile<N>],
    wheel_profile: &[usize],
    curve_index: usize,
    curve: &S,
    weight: f64,
    rig: &Rig<'_, R>,
    params: &WearStepParams,
    work: &mut WearWork<N, M, P, C, F>,
    sink: &mut K,
) -> Result<(), WearStepError> {
    let key = curve.info().key;
    let ci = curve_index;
    let rail_of = |r: u16| {
        rig.rails
            .get(usize::from(r))
            .ok_or(WearStepError::RailIndex { curve: ci, rail: r })
    };
    let (rail_l, rail_r) = (rail_of(key.rail[0])?, rail_of(key.rail[1])?);
    accumulate_curve_on_rails(
        profiles,
        wheel_profile,
        curve_index,
        curve,
        weight,
        [rail_l, rail_r],
        rig,
        params,
        work,
        sink,
        None,
    )
}

/// [`accumulate_curve_observed`] on the given rails `[left, right]` instead of the rig's rails
/// `rig.rails[key.rail[side]]` (`rig.rails` is not used): e.g. the worn rails of this type curve
/// (rail wear, [`rail`]). With the rig's rails and `unsolved = None` it is
/// [`accumulate_curve_observed`], bit for bit. With `unsolved = Some(n)`, a wheelset sample
/// whose contact iteration does not converge at its stored `eta` gives no wear and is counted
/// in `n` (its wheels also in [`StepReport::undetected`]) instead of failing the curve: the
/// rail-wear loop's choice on worn wheel–rail pairs (docs/rail_wear.md).
#[allow(clippy::too_many_arguments)]
pub fn accumulate_curve_on_rails<
    const N: usize,
    const M: usize,
    const P: usize,
    const C: usize,
    const F: usize,
    const R: usize,
    S: CurveSamples,
    K: PatchSink,
>(
    profiles: &[Profile<N>],
    wheel_profile: &[usize],
    curve_index: usize,
    curve: &S,
    weight: f64,
    rails: [&MountedRail<R>; 2],
    rig: &Rig<'_, R>,
    params: &WearStepParams,
    work: &mut WearWork<N, M, P, C, F>,
    sink: &mut K,
    mut unsolved: Option<&mut u32>,
) -> Result<(), WearStepError> {
    params.validate()?;
    if profiles.is_empty() || profiles.len() > P.min(MAX_PROFILES) {
        return Err(WearStepError::ProfileCount {
            count: profiles.len(),
        });
    }
    let ci = curve_index;
    let info = curve.info();
    let key = info.key;
    let samples = curve.samples();
    let wheels = curve.wheels();
    let curve_ok = samples > 0
        && weight.is_finite()
        && weight >= 0.0
        && info.sample_spacing.is_finite()
        && info.sample_spacing > 0.0
        && key.speed.is_finite()
        && key.speed > 0.0
        && key.friction.is_finite()
        && key.friction > 0.0;
    if !curve_ok {
        return Err(WearStepError::InvalidCurve { curve: ci });
    }
    if wheels == 0 || !wheels.is_multiple_of(2) {
        return Err(WearStepError::WheelCount { curve: ci });
    }
    let [rail_l, rail_r] = rails;
    // Profile of every wheel, and the number of wheels per profile.
    let mut count = [0usize; MAX_PROFILES];
    for j in 0..wheels {
        let p = wheel_profile
            .get(j)
            .copied()
            .filter(|&p| p < profiles.len())
            .ok_or(WearStepError::WheelMap { wheel: j })?;
        if let Some(c) = count.get_mut(p) {
            *c += 1;
        }
    }
    let simulated = samples as f64 * info.sample_spacing;
    work.weight_sum += weight;
    work.applied = false;
    if weight == 0.0 {
        // Contributes nothing (a type curve not run, issue 6); not evaluated, not counted.
        return Ok(());
    }
    let mut wh = 0usize;
    while wh + 1 < wheels {
        let (jl, jr) = (wh, wh + 1);
        wh += 2;
        let (pl, pr) = match (wheel_profile.get(jl), wheel_profile.get(jr)) {
            (Some(&a), Some(&b)) => (a, b),
            _ => return Err(WearStepError::WheelMap { wheel: jl }),
        };
        let (prof_l, prof_r) = match (profiles.get(pl), profiles.get(pr)) {
            (Some(a), Some(b)) => (a, b),
            _ => return Err(WearStepError::WheelMap { wheel: jl }),
        };
        let cerr = |sample, error| WearStepError::Contact {
            at: Location {
                curve: ci,
                wheel: jl,
                sample,
            },
            error,
        };
        let geo = ContactGeometry::new(
            [prof_l, prof_r],
            [rail_l, rail_r],
            rig.wheelset,
            &rig.track,
            params.detection,
        )
        .map_err(|e| cerr(0, e))?;
        for d in work.side.iter_mut() {
            d.clear();
        }
        let mut roll = 0.0;
        let mut last_shift: Option<f64> = None;
        for s in 0..samples {
            let rec = |j: usize| {
                curve
                    .record(j, s)
                    .filter(|r| record_load(r).is_some())
                    .ok_or(WearStepError::Record {
                        at: Location {
                            curve: ci,
                            wheel: j,
                            sample: s,
                        },
                    })
            };
            let recs = [rec(jl)?, rec(jr)?];
            sink.sample(
                Location {
                    curve: ci,
                    wheel: jl,
                    sample: s,
                },
                [&recs[0], &recs[1]],
                info.sample_spacing,
            );
            let loads = [
                record_load(&recs[0]).unwrap_or(0.0),
                record_load(&recs[1]).unwrap_or(0.0),
            ];
            let eta = recs[0].eta;
            let sc = work.phase.solve().ok_or(WearStepError::InvalidGrid)?;
            // Used in place in the result (no second copy of the contact on the stack).
            let mut solved = geo.solve(eta, loads, roll, &mut sc.contact);
            let contact = match &mut solved {
                Ok(c) => c,
                Err(e) => {
                    if let (ContactError::NoConvergence, Some(n)) = (*e, unsolved.as_deref_mut()) {
                        *n += 1;
                        work.undetected += 2;
                        continue;
                    }
                    return Err(cerr(s, *e));
                }
            };
            if let Some(t) = params.tracking.as_ref() {
                let pair = [&recs[0], &recs[1]];
                let hint = if t.warm_start { last_shift } else { None };
                let (outcome, shift) = track(
                    &geo,
                    eta,
                    loads,
                    roll,
                    pair,
                    t,
                    contact,
                    &mut sc.contact,
                    hint,
                )
                .map_err(|e| cerr(s, e))?;
                last_shift = (outcome == Tracked::Shifted).then_some(shift);
                match outcome {
                    Tracked::Kept => {}
                    Tracked::Shifted => work.tracked += 1,
                    Tracked::Failed => work.untracked += 1,
                }
            }
            roll = contact.roll;
            for (k, side) in Side::BOTH.into_iter().enumerate() {
                let j = jl + k;
                let (Some(r), Some(&load)) = (recs.get(k), loads.get(k)) else {
                    continue;
                };
                if load <= 0.0 {
                    work.lifted += 1;
                    continue;
                }
                let detected = &contact.wheel(side).flexible;
                if detected.is_empty() {
                    work.undetected += 1;
                    continue;
                }
                let mut force = [0.0f64; MAX_CONTACTS];
                let mut creep = [[0.0f64; 3]; MAX_CONTACTS];
                match_contacts(r.contacts(), detected, &mut force, &mut creep);
                let map = params.map(
                    key.lubrication
                        .get(lub_side(side))
                        .copied()
                        .unwrap_or(Lubrication::Dry),
                );
                let model = WearModel {
                    map,
                    hardness: params.hardness,
                };
                let lateral = match side {
                    Side::Left => PatchLateral::TowardField,
                    Side::Right => PatchLateral::TowardFlange,
                };
                for ((p, &f), cr) in detected.iter().zip(force.iter()).zip(creep.iter()) {
                    if f <= 0.0 {
                        continue;
                    }
                    let at = Location {
                        curve: ci,
                        wheel: j,
                        sample: s,
                    };
                    // Hertz, FASTSIM and Archard/Jendel in one pass (no stored element field).
                    let input = PatchInput {
                        normal: NormalProblem::Curvatures {
                            curv_a: math::cos(p.angle) / (2.0 * p.rolling_radius),
                            curv_b: lateral_curvature(p),
                            limits: params.detection.hertz_limits,
                        },
                        normal_force: f,
                        creepage: *cr,
                        friction: key.friction,
                        speed: key.speed,
                        bound: Bound::Elliptic,
                        load: TangentialLoad::HertzPatch,
                    };
                    let werr = |error| WearStepError::Wear { at, error };
                    sink.begin_patch(&PatchStart {
                        at,
                        side,
                        normal_force: f,
                        y_contact: p.y_wheel,
                        y_rail: p.y_rail,
                        contact_angle: p.angle,
                        rolling_radius: p.rolling_radius,
                        distance: info.sample_spacing,
                        map,
                        hardness: params.hardness,
                    });
                    let solved = patch::solve_patch_observed(
                        &input,
                        &params.material,
                        &model,
                        &mut sc.patch,
                        sink,
                    )
                    .map_err(|e| match e {
                        PatchError::Hertz(error) => WearStepError::Hertz { at, error },
                        PatchError::Fastsim(error) => WearStepError::Fastsim { at, error },
                        PatchError::Wear(error) => werr(error),
                    })?;
                    let on = ContactOnProfile {
                        y_contact: p.y_wheel,
                        contact_angle: p.angle,
                        rolling_radius: p.rolling_radius,
                        lateral,
                    };
                    if let Some(d) = work.side.get_mut(k) {
                        d.accumulate(&sc.patch.strips, &on, info.sample_spacing)
                            .map_err(werr)?;
                    }
                    sink.end_patch(&PatchDone {
                        hertz: solved.hertz,
                        volume_rate: solved.volume_per_distance,
                    });
                    work.patches += 1;
                }
            }
        }
        sink.wheelset(ci, jl, &work.side, simulated);
        // Fold the wheelset's two distributions into the profile rates.
        let [dl, dr] = &work.side;
        let nl = count.get(pl).copied().unwrap_or(1).max(1) as f64;
        let nr = count.get(pr).copied().unwrap_or(1).max(1) as f64;
        let base = weight / simulated;
        let targets = [(pl, nl, 0usize), (pr, nr, 1usize)];
        for (p, np, k) in targets {
            let f = base / np;
            let (Some(rate), Some(vr)) = (work.rate.get_mut(p), work.volume_rate.get_mut(p)) else {
                continue;
            };
            let own = if k == 0 { dl } else { dr };
            if params.symmetric {
                for ((r, a), b) in rate
                    .iter_mut()
                    .zip(dl.depth().iter())
                    .zip(dr.depth().iter())
                {
                    *r += f * 0.5 * (a + b);
                }
                *vr += f * 0.5 * (dl.total_volume() + dr.total_volume());
            } else {
                for (r, a) in rate.iter_mut().zip(own.depth().iter()) {
                    *r += f * a;
                }
                *vr += f * own.total_volume();
            }
        }
        let inside = |d: &WearDistribution<M>| d.volume().iter().sum::<f64>();
        work.volume_in += base * (inside(dl) + inside(dr));
        work.volume_outside += base * (dl.volume_outside() + dr.volume_outside());
    }
    work.applied = false;
    Ok(())
}

/// Scale the accumulated wear to one step, smooth it, and update the profiles (module docs).
/// On error no profile is changed.
pub fn apply_step<
    const N: usize,
    const M: usize,
    const P: usize,
    const C: usize,
    const F: usize,
>(
    profiles: &mut [Profile<N>],
    params: &WearStepParams,
    work: &mut WearWork<N, M, P, C, F>,
) -> Result<StepReport, WearStepError> {
    step_inner(profiles, params, work, true)
}

/// [`apply_step`] without storing the updated profiles (`profiles` is not changed; every update
/// is still built and checked, so the report and the errors are those of [`apply_step`]): the
/// estimator's prediction of the step distance, without a copy of the profile.
pub(crate) fn trial_step<
    const N: usize,
    const M: usize,
    const P: usize,
    const C: usize,
    const F: usize,
>(
    profiles: &mut [Profile<N>],
    params: &WearStepParams,
    work: &mut WearWork<N, M, P, C, F>,
) -> Result<StepReport, WearStepError> {
    step_inner(profiles, params, work, false)
}

fn step_inner<const N: usize, const M: usize, const P: usize, const C: usize, const F: usize>(
    profiles: &mut [Profile<N>],
    params: &WearStepParams,
    work: &mut WearWork<N, M, P, C, F>,
    store: bool,
) -> Result<StepReport, WearStepError> {
    params.validate()?;
    if profiles.is_empty() || profiles.len() > P.min(MAX_PROFILES) {
        return Err(WearStepError::ProfileCount {
            count: profiles.len(),
        });
    }
    if !(work.weight_sum.is_finite() && work.weight_sum > 0.0) {
        return Err(WearStepError::NoWeight);
    }
    let np = profiles.len();
    let lambda = spline::lambda_for_wavelength(params.wear_smoothing);
    let u = work
        .phase
        .update(&work.grid)
        .ok_or(WearStepError::InvalidGrid)?;
    // Smoothed per-metre rates into `step`.
    let mut r_max = 0.0f64;
    for p in 0..np {
        let (Some(rate), Some(out)) = (work.rate.get(p), u.step.get_mut(p)) else {
            continue;
        };
        // The unsmoothed rate in the (N ≥ M) scratch `fz`: no `[f64; M]` on the stack.
        let raw = u.fz.get_mut(..M).ok_or(WearStepError::InvalidGrid)?;
        for (o, r) in raw.iter_mut().zip(rate.iter()) {
            *o = r / work.weight_sum;
        }
        if params.wear_smoothing > 0.0 {
            spline::smoothing_spline(&u.x, raw, lambda, out, &mut u.sm_m, &mut u.smooth)
                .map_err(|_| WearStepError::InvalidGrid)?;
        } else {
            out.copy_from_slice(raw);
        }
        for v in out.iter_mut() {
            if !v.is_finite() {
                return Err(WearStepError::NoWear);
            }
            *v = v.max(0.0);
            r_max = r_max.max(*v);
        }
    }
    if r_max <= 0.0 {
        return Err(WearStepError::NoWear);
    }
    let mut distance = params.depth_limit / r_max;
    let limited = distance > params.distance_limit;
    if limited {
        distance = params.distance_limit;
    }
    let mut max_depth = 0.0f64;
    let mut worn_area = [0.0; MAX_PROFILES];
    for p in 0..np {
        let (Some(st), Some(prof), Some(area)) =
            (u.step.get_mut(p), profiles.get(p), worn_area.get_mut(p))
        else {
            continue;
        };
        let mut a = 0.0;
        for (k, v) in st.iter_mut().enumerate() {
            *v *= distance;
            max_depth = max_depth.max(*v);
            let y = work.grid.centre(k);
            if *v > 0.0 {
                if let Some(sl) = prof.slope(y) {
                    a += *v * work.grid.width(k) * math::sqrt(1.0 + sl * sl);
                }
            }
        }
        *area = a;
    }
    // Two passes: check every update first, then store (deterministic, so identical). Each
    // update is built in place in the workspace and copied into the caller's profile.
    for commit in [false, true] {
        for p in 0..np {
            let grid = work.grid;
            let UpdateScratch {
                step,
                smooth,
                py,
                pz,
                fz,
                fm,
                prof: updated,
                ..
            } = &mut *u;
            let (Some(depth), Some(prof)) = (step.get(p), profiles.get_mut(p)) else {
                continue;
            };
            if depth.iter().all(|v| *v == 0.0) {
                continue;
            }
            if commit && !store {
                continue;
            }
            let mut scratch = Scratch {
                py,
                pz,
                fz,
                fm,
                prof: updated,
                smooth,
            };
            updated_profile(p, prof, depth, &grid, params, max_depth, &mut scratch)?;
            if commit {
                prof.copy_from(updated);
            }
        }
    }
    work.applied = true;
    let total = work.volume_in + work.volume_outside;
    Ok(StepReport {
        distance,
        max_depth,
        limited_by_distance: limited,
        worn_area,
        patches: work.patches,
        undetected: work.undetected,
        tracked: work.tracked,
        untracked: work.untracked,
        lifted: work.lifted,
        // (rounding can leave a −1e-14 "outside" volume when everything was placed)
        outside_fraction: if total > 0.0 {
            (work.volume_outside / total).max(0.0)
        } else {
            0.0
        },
    })
}

/// One complete (simplified) wear step with the curves' own weights `info.weight`:
/// [`WearWork::clear`], [`accumulate_curve`] for every curve, [`apply_step`].
pub fn wear_step<
    const N: usize,
    const M: usize,
    const P: usize,
    const C: usize,
    const F: usize,
    const R: usize,
    S: CurveSamples,
>(
    profiles: &mut [Profile<N>],
    wheel_profile: &[usize],
    curves: &[S],
    rig: &Rig<'_, R>,
    params: &WearStepParams,
    work: &mut WearWork<N, M, P, C, F>,
) -> Result<StepReport, WearStepError> {
    wear_step_observed(profiles, wheel_profile, curves, rig, params, work, &mut ())
}

/// [`wear_step`] reporting every wheelset sample and loaded patch of every curve to `sink`
/// ([`PatchSink`], diagnostics), as [`accumulate_curve_observed`] does: the same report and
/// profiles, bit for bit ([`wear_step`] is this function with the no-op sink `()`).
#[allow(clippy::too_many_arguments)]
pub fn wear_step_observed<
    const N: usize,
    const M: usize,
    const P: usize,
    const C: usize,
    const F: usize,
    const R: usize,
    S: CurveSamples,
    K: PatchSink,
>(
    profiles: &mut [Profile<N>],
    wheel_profile: &[usize],
    curves: &[S],
    rig: &Rig<'_, R>,
    params: &WearStepParams,
    work: &mut WearWork<N, M, P, C, F>,
    sink: &mut K,
) -> Result<StepReport, WearStepError> {
    work.clear();
    for (i, c) in curves.iter().enumerate() {
        let w = c.info().weight;
        accumulate_curve_observed(profiles, wheel_profile, i, c, w, rig, params, work, sink)?;
    }
    apply_step(profiles, params, work)
}

/// As [`wear_step`] with the weights `weights[i]` instead of `info.weight` (e.g. measured
/// running distances per type curve, issue 6); normalised by their sum.
pub fn wear_step_weighted<
    const N: usize,
    const M: usize,
    const P: usize,
    const C: usize,
    const F: usize,
    const R: usize,
    S: CurveSamples,
>(
    profiles: &mut [Profile<N>],
    wheel_profile: &[usize],
    curves: &[S],
    weights: &[f64],
    rig: &Rig<'_, R>,
    params: &WearStepParams,
    work: &mut WearWork<N, M, P, C, F>,
) -> Result<StepReport, WearStepError> {
    work.clear();
    for (i, c) in curves.iter().enumerate() {
        let w = *weights
            .get(i)
            .ok_or(WearStepError::InvalidCurve { curve: i })?;
        accumulate_curve(profiles, wheel_profile, i, c, w, rig, params, work)?;
    }
    apply_step(profiles, params, work)
}
