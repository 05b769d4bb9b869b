//! Wheel–rail contact-point detection: rigid (every local minimum of the gap) and flexible
//! (a Winkler foundation that places each patch at its pressure-weighted centroid).
//!
//! This is the "contact-point detection program" of the source thesis (method.md §2), which
//! the modified wear method runs on the worn profile at every simplified wear step.
//!
//! # Geometry
//! Frames and signs are those of `docs/conventions.md`. Each side is treated in its own
//! *side frame*: lateral `Y'` toward that side's field side, `z` up. A wheelset pose
//! (lateral displacement `y`, roll `φ`, vertical position `h` of the axle relative to its nominal
//! height `r0` above the top of rail) becomes the side pose `(y_s, φ_s) = (±y, ±φ)` (+ for left).
//! With `D` the half spacing of the running circles, the wheel-profile point `(s, z_w(s))`
//! (lowest generatrix of the wheel, `Z_w = z_w − r0` below the axle) lies at
//!
//! ```text
//! Y'(s) = y_s + (D + s) cos φ_s − Z_w(s) sin φ_s
//! Z(s)  = h + r0 + (D + s) sin φ_s + Z_w(s) cos φ_s          (yaw neglected, as GENSYS KPF)
//! ```
//!
//! and above the rail-profile coordinate `u(s) = Y'(s) − g/2 + y_gauge` (gauge points at ±g/2).
//! The vertical gap is `g(s) = Z(s) − (z_r(u(s)) − z_top)`.
//!
//! # Rigid detection
//! `g` is evaluated on the wheel profile's knots (resample the wheel uniformly to choose the
//! grid). Contact candidates are the local minima (sign change of `dg/ds` between neighbouring
//! knots), refined to sub-grid precision by Newton's method on `g'(s) = 0` with the analytic
//! spline derivatives. The roll `φ` of the rigid wheelset is the root of
//! `min g_left(φ) − min g_right(φ) = 0` (secant iteration on the refined candidates, then a full
//! rescan), and `h` makes both minima zero. Every candidate whose gap is within
//! [`DetectionParams::separation`] of the wheel's minimum is reported (tread + flange, or the two
//! tread points of a contact jump).
//!
//! # Flexible (Winkler) detection
//! The wheel is pressed a further vertical approach `δ` into the rail. On the strip at `s` the
//! normal interpenetration is `d(s) = (δ − g(s)) cos γ(s)` (γ the local rail slope angle), the
//! pressure on the strip's centre line `p = k d`, and over the strip's longitudinal extent
//! (`x² A(s) ≤ d`, `A = cos γ/(2r)`) the Winkler layer carries the line load
//! `q(s) = (4/3) k d^{3/2} / √A` per unit surface length. `δ` is found such that the
//! patches carry the wheel's normal load; each connected interpenetration region is one patch,
//! located at the `q`-weighted centroid, with the integrated load.
//!
//! **Calibration of `k`.** For an elliptic-paraboloid gap `A x² + B t²` the Winkler load is
//! `F = k π d0² / (2 √(AB))` at approach `d0`; requiring `d0 = δ_Hertz(N)` for the wheel's load
//! `N` at its deepest rigid candidate gives `k = 2 N √(A B) / (π δ_H²)`. A single Hertzian contact
//! therefore gets exactly the Hertz approach (up to the grid quadrature and the departure of the
//! real profiles from quadratics), and several contacts share the load by their geometry.
//! `k ∝ N^{-1/3}`: the calibration is per wheel and per load.

pub mod sweep;
pub mod wheelset;

use crate::contact::wheelset::{Side, TrackGeometry, WheelsetGeometry};
use crate::math;
use crate::normal::hertz::{self, HertzLimits, Material};
use crate::profile::{Profile, ProfileError};

/// Maximum number of contact points reported per wheel.
pub const MAX_CONTACTS: usize = 4;
/// Maximum number of local-minimum candidates examined per wheel.
const MAX_CANDIDATES: usize = 16;
/// Coarse-gap window above the separation within which minima are refined \[m\]: far above the
/// coarse-grid error `g''·Δ²/8` (< 1 µm), and the margin that lets a small roll update skip
/// the verification rescan (see [`ROLL_RESCAN`]).
const CANDIDATE_SLACK: f64 = 50e-6;
/// A roll update smaller than this \[rad\] keeps the candidate set of the previous scan: a point
/// outside the window would have to approach the minimum by more than [`CANDIDATE_SLACK`], i.e.
/// have a gap sensitivity `|dg/dφ|` above 5 m/rad, which needs rail slopes above ~10 under the
/// wheel within 50 µm of contact (a near-vertical flank) — not a contact a wheel reaches.
const ROLL_RESCAN: f64 = 1e-5;
/// The roll iteration stops when the two wheels' minimum gaps agree within this \[m\]
/// (0.01 nm: a roll error below 1e-11 rad).
const ROLL_GAP_TOL: f64 = 1e-14;
/// After a rescan the fresh candidates must agree within this \[m\] (1 nm) for the pose to be
/// accepted; measured profiles refine to slightly different points from a new start.
const ROLL_ACCEPT: f64 = 1e-9;
/// Residual accepted from the full-scan fallback \[m\] (0.1 µm), limited by the sub-grid
/// refinement of minima on rough measured profiles.
const FALLBACK_ACCEPT: f64 = 1e-7;
/// Minimum and maximum number of fine Winkler samples per interpenetration region: narrow
/// (flange) regions get at least 16 samples, wide conformal tread regions at most 32. Against
/// 400 samples per region (S1002 / UIC60 1:40, 10 kN, y = 0…8 mm) the patch centroid moves by
/// < 4 µm, the width by < 0.5 % and the sampled maximum interpenetration by < 0.5 %.
const MIN_FINE_SAMPLES: usize = 16;
const MAX_FINE_SAMPLES: usize = 32;

/// Errors of the contact module.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum ContactError {
    /// A profile operation failed.
    Profile(ProfileError),
    /// The rail profile has no gauge point at the gauge depth on its gauge side.
    NoGaugePoint,
    /// A geometric or material parameter is invalid.
    InvalidParameter,
    /// The normal load is negative or not finite.
    InvalidLoad,
    /// The wheelset position is not finite.
    InvalidPosition,
    /// The Hertz calibration of the Winkler stiffness failed.
    Hertz(hertz::HertzError),
    /// An iteration did not converge.
    NoConvergence,
}

impl core::fmt::Display for ContactError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ContactError::Profile(_) => f.write_str("profile"),
            ContactError::NoGaugePoint => {
                write!(f, "rail profile has no gauge point at the gauge depth")
            }
            ContactError::InvalidParameter => write!(f, "invalid contact parameter"),
            ContactError::InvalidLoad => write!(f, "normal load must be finite and >= 0"),
            ContactError::InvalidPosition => write!(f, "wheelset position is not finite"),
            ContactError::Hertz(_) => f.write_str("Hertz calibration"),
            ContactError::NoConvergence => write!(f, "contact iteration did not converge"),
        }
    }
}

/// The wrapped error of a variant that wraps another core error is its
/// [`source`](core::error::Error::source), and the variant's `Display` names only the context:
/// print the whole chain with [`crate::error::chain`] (or anyhow's `{:#}`).
impl core::error::Error for ContactError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            ContactError::Profile(e) => Some(e),
            ContactError::Hertz(e) => Some(e),
            _ => None,
        }
    }
}

impl From<ProfileError> for ContactError {
    fn from(e: ProfileError) -> Self {
        ContactError::Profile(e)
    }
}

impl From<hertz::HertzError> for ContactError {
    fn from(e: hertz::HertzError) -> Self {
        ContactError::Hertz(e)
    }
}

/// A rail profile mounted in the track: inclined, with its top of rail and gauge point found.
#[derive(Clone, Debug)]
pub struct MountedRail<const N: usize> {
    profile: Profile<N>,
    /// Rail heights on a uniform lateral grid (`N` points over the profile's extent) for the
    /// coarse gap scan: linear interpolation, no search. Error ≤ h²·max|z''|/8 (≈ 1e-8 m for a
    /// 4096-point rail with an R13 gauge corner; the candidates are then refined on the spline).
    scan_z: [f64; N],
    scan_inv_h: f64,
    z_top: f64,
    y_top: f64,
    y_gauge: f64,
}

impl<const N: usize> MountedRail<N> {
    /// Mount `rail` rotated by `inclination` (rad toward the track centre, about the profile
    /// origin; 0 for a profile that already contains it) and locate the top of rail and the gauge
    /// point `gauge_depth` below it on the gauge side (negative `y`).
    pub fn new(
        rail: &Profile<N>,
        inclination: f64,
        gauge_depth: f64,
    ) -> Result<Self, ContactError> {
        let mut m = Self::empty();
        m.init(rail, inclination, gauge_depth)?;
        Ok(m)
    }

    /// A rail that is not mounted (`const`: a placeholder for a `static` workspace; mount it in
    /// place with [`MountedRail::init`] or [`MountedRail::init_from_points`]).
    pub const fn empty() -> Self {
        Self {
            // (kind set when mounted; `Wheel` is the all-zero value, so a `static` holding an
            // empty rail needs no initialiser image in flash: it goes to `.bss`)
            profile: Profile::empty(crate::profile::ProfileKind::Wheel),
            scan_z: [0.0; N],
            scan_inv_h: 0.0,
            z_top: 0.0,
            y_top: 0.0,
            y_gauge: 0.0,
        }
    }

    /// In place: mount `rail` as [`MountedRail::new`] does (bit-identical), without the
    /// by-value temporaries. On error the rail is left unusable (empty profile).
    pub fn init(
        &mut self,
        rail: &Profile<N>,
        inclination: f64,
        gauge_depth: f64,
    ) -> Result<(), ContactError> {
        if !(inclination.is_finite() && gauge_depth.is_finite() && gauge_depth > 0.0) {
            return Err(ContactError::InvalidParameter);
        }
        if inclination == 0.0 {
            self.profile.copy_from(rail);
        } else {
            self.profile.fill_rotated(rail, inclination, 0.0, 0.0)?;
        }
        self.finish_mount(gauge_depth)
    }

    /// In place: mount the rail given by its points as loaded (e.g. straight from a look-up
    /// table in flash, [`crate::table::format::Table::rail_points`]); the same as
    /// [`Profile::from_points`] + [`MountedRail::new`], bit for bit, with no profile temporary.
    pub fn init_from_points<I>(
        &mut self,
        points: I,
        inclination: f64,
        gauge_depth: f64,
    ) -> Result<(), ContactError>
    where
        I: IntoIterator<Item = (f64, f64)>,
        I::IntoIter: ExactSizeIterator,
    {
        if !(inclination.is_finite() && gauge_depth.is_finite() && gauge_depth > 0.0) {
            return Err(ContactError::InvalidParameter);
        }
        self.profile
            .fill_from_points(crate::profile::ProfileKind::Rail, points)?;
        if inclination != 0.0 {
            self.profile.rotate(inclination, 0.0, 0.0)?;
        }
        self.finish_mount(gauge_depth)
    }

    /// Top of rail, gauge point and the scan table of the (already inclined) profile.
    fn finish_mount(&mut self, gauge_depth: f64) -> Result<(), ContactError> {
        let profile = &self.profile;
        let (i_top, _) = profile.highest_knot();
        let (y_top, z_top) = refine_extremum(profile, i_top, true);
        let y_gauge = profile
            .crossing(z_top - gauge_depth, y_top, profile.y_min())
            .ok_or(ContactError::NoGaugePoint)?;
        self.build_scan();
        self.z_top = z_top;
        self.y_top = y_top;
        self.y_gauge = y_gauge;
        Ok(())
    }

    /// In place: mount the worn rail `worn` (already in the mounted frame, as
    /// [`MountedRail::profile`] gives it) **where `new` is mounted**: `new`'s top of rail and
    /// gauge point are kept, so a worn head sits lower and a worn gauge face further from the
    /// track centre (a worn rail stays on its sleepers; locating the top and the gauge point on
    /// the worn profile would lift it back and close the gauge). Only the scan table is rebuilt
    /// (docs/rail_wear.md).
    pub fn init_worn(&mut self, worn: &Profile<N>, new: &MountedRail<N>) {
        self.profile.copy_from(worn);
        self.build_scan();
        self.z_top = new.z_top;
        self.y_top = new.y_top;
        self.y_gauge = new.y_gauge;
    }

    /// The scan table of the profile.
    fn build_scan(&mut self) {
        let profile = &self.profile;
        let (y0, y1) = (profile.y_min(), profile.y_max());
        let m = N.max(2);
        let h = (y1 - y0) / (m - 1) as f64;
        let mut cursor = 0usize;
        for (k, z) in self.scan_z.iter_mut().enumerate() {
            let t = if k + 1 == m { y1 } else { y0 + h * k as f64 };
            let ys = profile.y();
            while cursor + 2 < ys.len() && ys[cursor + 1] <= t {
                cursor += 1;
            }
            *z = profile.value_on(cursor, t).unwrap_or(f64::NEG_INFINITY);
        }
        self.scan_inv_h = if h > 0.0 { 1.0 / h } else { 0.0 };
    }

    /// The mounted (inclined) profile.
    pub fn profile(&self) -> &Profile<N> {
        &self.profile
    }
    /// Height of the top of rail in the mounted profile's coordinates \[m\].
    pub fn z_top(&self) -> f64 {
        self.z_top
    }
    /// Lateral position of the top of rail \[m\].
    pub fn y_top(&self) -> f64 {
        self.y_top
    }
    /// Lateral position of the gauge point \[m\].
    pub fn y_gauge(&self) -> f64 {
        self.y_gauge
    }
}

/// Highest (`max = true`) or lowest point of a profile near knot `i`, refined on the spline by
/// golden-section search over the two neighbouring intervals.
fn refine_extremum<const N: usize>(p: &Profile<N>, i: usize, max: bool) -> (f64, f64) {
    let y = p.y();
    let lo = y.get(i.saturating_sub(1)).copied().unwrap_or(p.y_min());
    let hi = y.get(i + 1).copied().unwrap_or(p.y_max());
    let sgn = if max { -1.0 } else { 1.0 };
    let f = |t: f64| {
        Ok::<f64, core::convert::Infallible>(p.height(t).map_or(f64::INFINITY, |v| sgn * v))
    };
    let Ok((t, _)) = math::golden_min(f, lo, hi, 0.0, 60);
    let knot = (
        y.get(i).copied().unwrap_or(t),
        p.z().get(i).copied().unwrap_or(0.0),
    );
    match p.height(t) {
        Some(z) if sgn * z <= sgn * knot.1 => (t, z),
        _ => knot,
    }
}

/// Root of a continuous increasing function `f` near `x0` (`slope`: an estimate of `f'`):
/// bracket by doubling steps from `x0` toward the root, then Illinois (regula falsi with the
/// stale end's value halved), which converges superlinearly and never leaves the bracket.
/// Returns `(x, f(x))` once `|f(x)| < tol` or the bracket is narrower than 1e-15; fails if no
/// bracket is found within |x| ≤ 0.2 or the iteration does not end.
fn increasing_root(
    mut f: impl FnMut(f64) -> Result<f64, ContactError>,
    x0: f64,
    slope: f64,
    tol: f64,
) -> Result<(f64, f64), ContactError> {
    let f0 = f(x0)?;
    if math::abs(f0) < tol {
        return Ok((x0, f0));
    }
    let dir = if f0 > 0.0 { -1.0 } else { 1.0 };
    let mut step = 1.5 * math::abs(f0) / slope + 1e-9;
    let (mut a, mut fa) = (x0, f0);
    let mut b = x0 + dir * step;
    let mut fb = f(b)?;
    let mut tries = 0;
    while (fb > 0.0) == (fa > 0.0) && fb != 0.0 {
        a = b;
        fa = fb;
        step *= 2.0;
        b = a + dir * step;
        fb = f(b)?;
        tries += 1;
        if tries > 40 || math::abs(b) > 0.2 {
            return Err(ContactError::NoConvergence);
        }
    }
    let mut kept_a = false;
    for _ in 0..200 {
        if math::abs(fb) < tol {
            return Ok((b, fb));
        }
        if math::abs(b - a) < 1e-15 {
            return Ok(if math::abs(fa) < math::abs(fb) {
                (a, fa)
            } else {
                (b, fb)
            });
        }
        let c = (a * fb - b * fa) / (fb - fa);
        let c = if c.is_finite() && (c - a) * (c - b) < 0.0 {
            c
        } else {
            0.5 * (a + b)
        };
        let fc = f(c)?;
        if (fc > 0.0) == (fb > 0.0) {
            // c replaces b and a is kept: halve fa if a was kept last time too (Illinois).
            b = c;
            fb = fc;
            if kept_a {
                fa *= 0.5;
            }
            kept_a = true;
        } else {
            a = b;
            fa = fb;
            b = c;
            fb = fc;
            kept_a = false;
        }
    }
    Err(ContactError::NoConvergence)
}

/// Tunable parameters of contact detection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectionParams {
    /// Step of the coarse scan of the gap along the wheel profile \[m\] (default 0.5 mm).
    /// Local minima closer than about two steps may merge; each minimum is then refined to
    /// sub-grid precision on the splines.
    pub grid_step: f64,
    /// Largest step of the fine sampling inside interpenetration regions for the Winkler
    /// integrals \[m\] (default 0.25 mm; midpoint rule with 16…32 samples per region, so narrow
    /// flange patches are sampled more finely and wide conformal ones not excessively). It is enlarged automatically if a region would exceed the workspace.
    pub fine_step: f64,
    /// Candidates whose rigid gap exceeds the wheel's minimum gap by at most this much are
    /// reported \[m\]. Default 0.1 mm, about the Hertz approach of a 10 kN wheel load.
    pub separation: f64,
    /// Elastic constants used to calibrate the Winkler stiffness.
    pub material: Material,
    /// Near-conformal bound of the Hertz calibration.
    pub hertz_limits: HertzLimits,
}

impl Default for DetectionParams {
    fn default() -> Self {
        Self {
            grid_step: 0.5e-3,
            fine_step: 0.25e-3,
            separation: 0.1e-3,
            material: Material::default(),
            hertz_limits: HertzLimits::default(),
        }
    }
}

/// One contact point (rigid candidate or Winkler patch).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactPoint {
    /// Lateral position on the wheel profile (from the running circle, + toward field) \[m\].
    pub y_wheel: f64,
    /// Lateral position on the mounted rail profile \[m\].
    pub y_rail: f64,
    /// Contact angle γ = atan(dz_rail/dy) in the side frame \[rad\] (+ rises toward the field side).
    pub angle: f64,
    /// Rolling radius `r0 − z_wheel(y_wheel)` \[m\].
    pub rolling_radius: f64,
    /// Wheel profile curvature at the point (profile frame, z up) [1/m].
    pub curv_wheel: f64,
    /// Rail profile curvature at the point (profile frame, z up) [1/m].
    pub curv_rail: f64,
    /// Rigid: vertical gap at the point (≥ 0, 0 for the deepest) \[m\]. Flexible: maximum normal
    /// interpenetration of the patch (> 0) \[m\].
    pub penetration: f64,
    /// Flexible: normal load carried by the patch \[N\]. Rigid: 0.
    pub load: f64,
    /// Flexible: width of the patch along the surface (lateral, in the contact plane) \[m\].
    /// Rigid: 0.
    pub width: f64,
}

/// Contacts of one wheel.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WheelContacts {
    /// Rigid candidates within the separation of the minimum gap, ordered by `y_wheel`.
    pub rigid: heapless::Vec<ContactPoint, MAX_CONTACTS>,
    /// Winkler patches ordered by `y_wheel`; empty for an unloaded (lifted) wheel.
    pub flexible: heapless::Vec<ContactPoint, MAX_CONTACTS>,
    /// Vertical approach δ of the Winkler solution \[m\] (0 when unloaded).
    pub approach: f64,
    /// Calibrated Winkler stiffness `k` [Pa/m] (0 when unloaded).
    pub winkler_stiffness: f64,
}

impl WheelContacts {
    /// The rigid candidate with the smallest gap.
    pub fn main_rigid(&self) -> Option<&ContactPoint> {
        self.rigid
            .iter()
            .min_by(|a, b| a.penetration.total_cmp(&b.penetration))
    }

    /// `true` when the wheel has no contact at all (lifted, or no overlap with its rail).
    pub fn is_lifted(&self) -> bool {
        self.rigid.is_empty()
    }
}

/// Result for one wheelset position.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WheelsetContact {
    /// Lateral displacement of the wheelset \[m\].
    pub y: f64,
    /// Roll angle \[rad\] (+ lifts the left wheel).
    pub roll: f64,
    /// Vertical position of the axle relative to `r0` above the top of rail \[m\].
    pub height: f64,
    /// Left and right wheel (`[left, right]`).
    pub wheels: [WheelContacts; 2],
    /// Number of full rescans the roll iteration needed (diagnostic; 1 is typical in a sweep).
    pub rescans: u32,
}

impl WheelsetContact {
    /// Contacts of one side.
    pub fn wheel(&self, side: Side) -> &WheelContacts {
        match side {
            Side::Left => &self.wheels[0],
            Side::Right => &self.wheels[1],
        }
    }

    /// Rolling-radius difference `r_left − r_right` of the main rigid contacts \[m\].
    pub fn delta_r(&self) -> Option<f64> {
        let l = self.wheels[0].main_rigid()?.rolling_radius;
        let r = self.wheels[1].main_rigid()?.rolling_radius;
        Some(l - r)
    }
}

/// Per-wheel scratch arrays: `C` coarse scan points, `F` fine Winkler samples.
#[derive(Clone)]
struct WheelScan<const C: usize, const F: usize> {
    /// Coarse scan: wheel coordinate and gap.
    s: [f64; C],
    gap: [f64; C],
    n: usize,
    /// Fine samples: wheel coordinate, rail coordinate, gap, cos γ, strip coefficient
    /// `(4/3)·w/(√A·cos γ)`, and a run id (samples of different runs are not adjacent).
    fs: [f64; F],
    fu: [f64; F],
    fgap: [f64; F],
    fcos: [f64; F],
    fcoef: [f64; F],
    frun: [u16; F],
    nf: usize,
}

impl<const C: usize, const F: usize> WheelScan<C, F> {
    const fn new() -> Self {
        Self {
            s: [0.0; C],
            gap: [0.0; C],
            n: 0,
            fs: [0.0; F],
            fu: [0.0; F],
            fgap: [0.0; F],
            fcos: [0.0; F],
            fcoef: [0.0; F],
            frun: [0; F],
            nf: 0,
        }
    }
}

/// Caller-provided workspace of [`ContactGeometry::solve`]: `C` coarse scan points and `F` fine
/// Winkler samples per wheel (defaults 1024 and 1024: a 256 mm wheel at 0.25 mm, 51 mm of
/// interpenetration at 0.05 mm).
#[derive(Clone)]
pub struct ContactWork<const C: usize = 1024, const F: usize = 1024> {
    scans: [WheelScan<C, F>; 2],
}

impl<const C: usize, const F: usize> Default for ContactWork<C, F> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const C: usize, const F: usize> ContactWork<C, F> {
    /// Empty workspace.
    pub const fn new() -> Self {
        Self {
            scans: [WheelScan::new(), WheelScan::new()],
        }
    }
}

/// The contact problem of one wheelset on its track: profiles (borrowed), dimensions, parameters.
/// `N` is the capacity of the wheel profiles, `R` that of the mounted rails (the same by
/// default; an onboard unit stores its coarse rails in fewer points than its wheel).
#[derive(Clone, Copy)]
pub struct ContactGeometry<'a, const N: usize, const R: usize = N> {
    wheels: [&'a Profile<N>; 2],
    rails: [&'a MountedRail<R>; 2],
    /// Wheelset dimensions.
    pub wheelset: WheelsetGeometry,
    /// Track gauge (the rail inclination is already in the mounted rails).
    pub gauge: f64,
    /// Detection parameters.
    pub params: DetectionParams,
    /// Per wheel: knot stride of the coarse scan when the wheel profile is uniformly spaced
    /// with a spacing that divides the grid step (0 = evaluate the spline).
    strides: [usize; 2],
}

/// Knot stride that reproduces `step` on a uniformly spaced profile, or 0.
fn uniform_stride<const N: usize>(p: &Profile<N>, step: f64) -> usize {
    let y = p.y();
    let (Some(&a), Some(&b)) = (y.first(), y.get(1)) else {
        return 0;
    };
    let h = b - a;
    let uniform = y
        .windows(2)
        .all(|w| math::abs((w[1] - w[0]) - h) <= 1e-9 * h);
    let ratio = step / h;
    let k = math::round(ratio);
    if uniform && k >= 1.0 && math::abs(ratio - k) < 1e-6 {
        k as usize
    } else {
        0
    }
}

/// Side pose: lateral displacement and roll mapped to the side frame, and the axle height.
#[derive(Debug, Clone, Copy)]
struct SidePose {
    y: f64,
    sin_phi: f64,
    cos_phi: f64,
    h: f64,
}

/// A refined local minimum of the gap.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    s: f64,
    gap: f64,
}

/// Gap and its derivatives at one wheel coordinate.
#[derive(Debug, Clone, Copy)]
struct GapEval {
    gap: f64,
    dgap: f64,
    d2gap: f64,
    u: f64,
}

type Cands = heapless::Vec<Candidate, MAX_CANDIDATES>;

/// Sequential spline evaluator: keeps the interval of the last evaluation (fast for monotone
/// sweeps, correct for any order).
struct Cursor<'p, const N: usize> {
    p: &'p Profile<N>,
    i: usize,
}

impl<'p, const N: usize> Cursor<'p, N> {
    fn new(p: &'p Profile<N>) -> Self {
        Self { p, i: 0 }
    }
    /// Position the cursor on the interval containing `t`; `false` outside the profile.
    /// The same or the next interval is checked first (monotone sweeps); otherwise the
    /// profile's bucket index gives the interval in O(1) on average.
    #[inline]
    fn seek(&mut self, t: f64) -> bool {
        let y = self.p.y();
        if !self.p.contains(t) {
            return false;
        }
        let last = y.len().saturating_sub(2);
        let i = self.i.min(last);
        // Fast path: walk forward a few knots from the last interval (the common case of a
        // monotone sweep); otherwise the profile's bucket index.
        if y.get(i).is_some_and(|&v| v <= t) {
            let stop = (i + 8).min(last);
            let mut k = i;
            while k < stop && y.get(k + 1).is_some_and(|&v| v <= t) {
                k += 1;
            }
            if k < stop || y.get(k + 1).is_none_or(|&v| v > t) {
                self.i = k;
                return true;
            }
        }
        self.i = self.p.interval(t);
        true
    }

    #[inline]
    fn eval(&mut self, t: f64) -> Option<crate::profile::spline::SplineValue> {
        if self.seek(t) {
            self.p.eval_on(self.i, t)
        } else {
            None
        }
    }

    #[inline]
    fn value(&mut self, t: f64) -> Option<f64> {
        if self.seek(t) {
            self.p.value_on(self.i, t)
        } else {
            None
        }
    }
}

impl<'a, const N: usize, const R: usize> ContactGeometry<'a, N, R> {
    /// Set up the problem. `wheels` and `rails` are `[left, right]`; the same profile may be
    /// borrowed for both sides (profiles are stored side-agnostic, see docs/conventions.md).
    pub fn new(
        wheels: [&'a Profile<N>; 2],
        rails: [&'a MountedRail<R>; 2],
        wheelset: WheelsetGeometry,
        track: &TrackGeometry,
        params: DetectionParams,
    ) -> Result<Self, ContactError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !wheelset.is_valid()
            || !positive(track.gauge)
            || !positive(params.grid_step)
            || !positive(params.fine_step)
            || !params.separation.is_finite()
            || params.separation < 0.0
            || !params.material.is_valid()
        {
            return Err(ContactError::InvalidParameter);
        }
        let strides = [
            uniform_stride(wheels[0], params.grid_step),
            uniform_stride(wheels[1], params.grid_step),
        ];
        Ok(Self {
            wheels,
            rails,
            wheelset,
            gauge: track.gauge,
            params,
            strides,
        })
    }

    fn side_pose(&self, side: Side, y: f64, roll: f64, h: f64) -> SidePose {
        let phi = side.sign() * roll;
        SidePose {
            y: side.sign() * y,
            sin_phi: math::sin(phi),
            cos_phi: math::cos(phi),
            h,
        }
    }

    fn profiles(&self, side: Side) -> (&'a Profile<N>, &'a MountedRail<R>) {
        match side {
            Side::Left => (self.wheels[0], self.rails[0]),
            Side::Right => (self.wheels[1], self.rails[1]),
        }
    }

    /// Gap with derivatives at wheel coordinate `s`, using the two cursors.
    #[inline]
    fn gap_with(
        &self,
        pose: &SidePose,
        rail: &MountedRail<R>,
        wc: &mut Cursor<'_, N>,
        rc: &mut Cursor<'_, R>,
        s: f64,
    ) -> Option<GapEval> {
        let wv = wc.eval(s)?;
        let r0 = self.wheelset.nominal_radius;
        let x = self.wheelset.running_circle_half_spacing() + s;
        let zw = wv.value - r0;
        let (sp, cp) = (pose.sin_phi, pose.cos_phi);
        let u = pose.y + x * cp - zw * sp - 0.5 * self.gauge + rail.y_gauge;
        let z = pose.h + r0 + x * sp + zw * cp;
        let rv = rc.eval(u)?;
        let du = cp - wv.slope * sp;
        let d2u = -wv.second * sp;
        let dz = sp + wv.slope * cp;
        let d2z = wv.second * cp;
        Some(GapEval {
            gap: z - (rv.value - rail.z_top),
            dgap: dz - rv.slope * du,
            d2gap: d2z - rv.second * du * du - rv.slope * d2u,
            u,
        })
    }

    fn gap_at(&self, side: Side, pose: &SidePose, s: f64) -> Option<GapEval> {
        let (w, rail) = self.profiles(side);
        self.gap_with(
            pose,
            rail,
            &mut Cursor::new(w),
            &mut Cursor::new(&rail.profile),
            s,
        )
    }

    /// Wheel-coordinate range whose points can lie above the rail (with a margin for roll).
    fn scan_range(&self, side: Side, pose: &SidePose) -> (f64, f64) {
        let (w, rail) = self.profiles(side);
        let off =
            pose.y - 0.5 * self.gauge + rail.y_gauge + self.wheelset.running_circle_half_spacing();
        let margin = 2.0 * self.params.grid_step + 0.05 * math::abs(pose.sin_phi) * 10.0;
        let lo = (rail.profile.y_min() - off - margin).max(w.y_min());
        let hi = (rail.profile.y_max() - off + margin).min(w.y_max());
        (lo, hi)
    }

    /// Coarse scan of the gap (wheel coordinates with no rail below are skipped). On a uniformly
    /// resampled wheel whose spacing divides the grid step, the scan visits the wheel's knots
    /// directly (no wheel spline evaluation).
    fn scan<const C: usize, const F: usize>(
        &self,
        side: Side,
        pose: &SidePose,
        scan: &mut WheelScan<C, F>,
    ) {
        let (w, rail) = self.profiles(side);
        let (lo, hi) = self.scan_range(side, pose);
        scan.n = 0;
        if hi <= lo {
            return;
        }
        let r0 = self.wheelset.nominal_radius;
        let dhalf = self.wheelset.running_circle_half_spacing();
        let (sp, cp) = (pose.sin_phi, pose.cos_phi);
        let off = pose.y - 0.5 * self.gauge + rail.y_gauge;
        let base = pose.h + r0 + rail.z_top;
        let (umin, umax) = (rail.profile.y_min(), rail.profile.y_max());
        let last = N.saturating_sub(2);
        let mut n = 0;
        let mut push = |s: f64, zwheel: f64| {
            let zw = zwheel - r0;
            let x = dhalf + s;
            let u = off + x * cp - zw * sp;
            if !(u >= umin && u <= umax) {
                return;
            }
            // Uniform rail grid: index by division, interpolate linearly.
            let f = (u - umin) * rail.scan_inv_h;
            let k = (f as usize).min(last);
            let w = f - k as f64;
            let (Some(&z0), Some(&z1)) = (rail.scan_z.get(k), rail.scan_z.get(k + 1)) else {
                return;
            };
            let zr = z0 + w * (z1 - z0);
            if let (Some(ss), Some(gg)) = (scan.s.get_mut(n), scan.gap.get_mut(n)) {
                *ss = s;
                *gg = base + x * sp + zw * cp - zr;
                n += 1;
            }
        };
        let stride = match side {
            Side::Left => self.strides[0],
            Side::Right => self.strides[1],
        };
        let (ys, zs) = (w.y(), w.z());
        let span = hi - lo;
        if stride > 0 && span / self.params.grid_step < C as f64 {
            // Knots in [lo, hi], on a grid anchored at the first knot (pose independent).
            let h = ys.get(1).copied().unwrap_or(1.0) - w.y_min();
            let first =
                math::ceil((lo - w.y_min()) / (h * stride as f64)).max(0.0) as usize * stride;
            let mut i = first;
            while let (Some(&s), Some(&z)) = (ys.get(i), zs.get(i)) {
                if s > hi {
                    break;
                }
                push(s, z);
                i += stride;
            }
        } else {
            let mut step = self.params.grid_step;
            if span / step + 1.0 > C as f64 {
                step = span / (C.saturating_sub(1).max(1) as f64);
            }
            let count = ((span / step) as usize + 1).min(C);
            let mut wc = Cursor::new(w);
            for k in 0..count {
                let s = lo + step * k as f64;
                if let Some(zw) = wc.value(s) {
                    push(s, zw);
                }
            }
        }
        scan.n = n;
    }

    /// Local minima of the coarse gap, refined on the splines; sorted by gap.
    ///
    /// Only minima that can matter are refined: those whose coarse gap is within the separation
    /// (plus a slack far larger than the coarse-grid error `g''·Δ²/8`) of the coarse minimum.
    fn candidates<const C: usize, const F: usize>(
        &self,
        side: Side,
        pose: &SidePose,
        scan: &WheelScan<C, F>,
        edges: bool,
        out: &mut Cands,
    ) {
        out.clear();
        let n = scan.n.min(C);
        let (s, gap) = (&scan.s[..n], &scan.gap[..n]);
        let is_min = |i: usize| {
            let g = gap[i];
            let gl = if i > 0 { gap[i - 1] } else { f64::INFINITY };
            let gr = if i + 1 < n { gap[i + 1] } else { f64::INFINITY };
            // dg/ds changes sign from − to + (a plateau counts once, at its left end).
            g < gl && g <= gr
        };
        let gmin = gap.iter().copied().fold(f64::INFINITY, f64::min);
        let keep = gmin + self.params.separation + CANDIDATE_SLACK;
        for i in 0..n {
            if gap[i] > keep || !is_min(i) {
                continue;
            }
            let cand = if i > 0 && i + 1 < n {
                self.refine(
                    side,
                    pose,
                    [s[i - 1], s[i], s[i + 1]],
                    [gap[i - 1], gap[i], gap[i + 1]],
                )
            } else if edges && n > 1 {
                // A minimum at the end of the scanned points: the gap decreases toward the end
                // of the rail (or wheel) below, where the true minimum lies between grid points.
                let (inner, end) = if i == 0 {
                    (s[1], s[0] - self.params.grid_step)
                } else {
                    (s[i - 1], s[i] + self.params.grid_step)
                };
                self.refine_edge(side, pose, s[i], inner, end, gap[i])
            } else {
                Candidate {
                    s: s[i],
                    gap: gap[i],
                }
            };
            if out.push(cand).is_err() {
                // Full: keep the deepest candidates.
                let worst = out
                    .iter()
                    .enumerate()
                    .max_by(|x, y| x.1.gap.total_cmp(&y.1.gap))
                    .map(|(k, c)| (k, c.gap));
                if let Some((k, wg)) = worst {
                    if cand.gap < wg {
                        if let Some(slot) = out.get_mut(k) {
                            *slot = cand;
                        }
                    }
                }
            }
        }
        out.sort_unstable_by(|x, y| x.gap.total_cmp(&y.gap));
    }

    /// Sub-grid refinement of the minimum bracketed by three scan points: parabola, then Newton
    /// on `g'(s) = 0` with the analytic spline derivatives, kept inside the bracket.
    fn refine(&self, side: Side, pose: &SidePose, s: [f64; 3], g: [f64; 3]) -> Candidate {
        let d1 = (g[1] - g[0]) / (s[1] - s[0]);
        let d2 = (g[2] - g[1]) / (s[2] - s[1]);
        let curv = (d2 - d1) / (s[2] - s[0]);
        let mut t = if curv > 0.0 {
            (0.5 * (s[0] + s[1]) - d1 / (2.0 * curv)).clamp(s[0], s[2])
        } else {
            s[1]
        };
        let mut best = Candidate { s: s[1], gap: g[1] };
        let (w, rail) = self.profiles(side);
        let mut wc = Cursor::new(w);
        let mut rc = Cursor::new(&rail.profile);
        let mut converged = false;
        for _ in 0..8 {
            let Some(e) = self.gap_with(pose, rail, &mut wc, &mut rc, t) else {
                break;
            };
            if e.gap < best.gap {
                best = Candidate { s: t, gap: e.gap };
            }
            if e.d2gap <= 0.0 {
                break;
            }
            let next = (t - e.dgap / e.d2gap).clamp(s[0], s[2]);
            if math::abs(next - t) < 1e-13 {
                converged = true;
                break;
            }
            t = next;
        }
        if !converged {
            // Newton failed (non-convex spot of a rough profile, or it left the bracket): the
            // bracket [s0, s2] holds a minimum not above g(s1); golden-section search finds it
            // to well below a nanometre.
            let f = |x: f64| {
                Ok::<f64, core::convert::Infallible>(
                    self.gap_with(pose, rail, &mut wc, &mut rc, x)
                        .map_or(f64::INFINITY, |e| e.gap),
                )
            };
            let Ok((x, fx)) = math::golden_min(f, s[0], s[2], 0.0, 40);
            if fx < best.gap {
                best = Candidate { s: x, gap: fx };
            }
        }
        best
    }

    /// Minimum of the gap at an end of the scanned points (`last`, with neighbour `inner` inside
    /// and `end` the next grid point outside): the end `s_b` of the region where the wheel has
    /// rail below it is found by bisection between `last` and `end` (if `end` still has rail
    /// below, the scan range ended there and `last` is kept with its coarse gap), then the
    /// minimum over `[inner, s_b]` by golden-section search on the splines. Unlike the coarse
    /// point, its gap is continuous in the pose (the edge moves continuously with the roll).
    fn refine_edge(
        &self,
        side: Side,
        pose: &SidePose,
        last: f64,
        inner: f64,
        end: f64,
        coarse: f64,
    ) -> Candidate {
        let keep = Candidate {
            s: last,
            gap: coarse,
        };
        let g = |x: f64| self.gap_at(side, pose, x).map(|e| e.gap);
        if g(end).is_some() {
            return keep;
        }
        let Some(mut best_gap) = g(last) else {
            return keep;
        };
        let mut best = Candidate {
            s: last,
            gap: best_gap,
        };
        let (mut a, mut b) = (last, end);
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if g(m).is_some() {
                a = m;
            } else {
                b = m;
            }
        }
        if let Some(ge) = g(a) {
            if ge < best_gap {
                best_gap = ge;
                best = Candidate { s: a, gap: ge };
            }
        }
        let (lo, hi) = if inner < a { (inner, a) } else { (a, inner) };
        let f = |x: f64| Ok::<f64, core::convert::Infallible>(g(x).unwrap_or(f64::INFINITY));
        let Ok((x, fx)) = math::golden_min(f, lo, hi, 0.0, 60);
        if fx < best_gap {
            best = Candidate { s: x, gap: fx };
        }
        best
    }

    /// Re-refine known candidates at a new pose (Newton from their last position); returns the
    /// smallest gap.
    fn min_gap(&self, side: Side, pose: &SidePose, cands: &mut Cands) -> Option<f64> {
        let (w, rail) = self.profiles(side);
        let mut wc = Cursor::new(w);
        let mut rc = Cursor::new(&rail.profile);
        let mut best = f64::INFINITY;
        let lim = self.params.grid_step;
        for c in cands.iter_mut() {
            let s0 = c.s;
            let mut t = s0;
            for _ in 0..5 {
                let Some(e) = self.gap_with(pose, rail, &mut wc, &mut rc, t) else {
                    break;
                };
                c.gap = e.gap;
                c.s = t;
                if e.d2gap <= 0.0 {
                    break;
                }
                let next = (t - e.dgap / e.d2gap).clamp(s0 - lim, s0 + lim);
                if math::abs(next - t) < 1e-13 {
                    break;
                }
                t = next;
            }
            best = best.min(c.gap);
        }
        best.is_finite().then_some(best)
    }

    /// Roll that equalises the two wheels' minimum gaps for fixed candidate sets (secant).
    fn solve_roll(&self, y: f64, roll: f64, cands: &mut [Cands; 2]) -> Result<f64, ContactError> {
        let [cl, cr] = cands;
        let f = |phi: f64| -> Result<f64, ContactError> {
            let l = self.min_gap(Side::Left, &self.side_pose(Side::Left, y, phi, 0.0), cl);
            let r = self.min_gap(Side::Right, &self.side_pose(Side::Right, y, phi, 0.0), cr);
            match (l, r) {
                (Some(l), Some(r)) => Ok(l - r),
                _ => Err(ContactError::NoConvergence),
            }
        };
        // f is increasing in φ (raising the left wheel opens its gap and closes the right one's):
        // df/dφ ≈ 2D.
        let slope0 = 2.0 * self.wheelset.running_circle_half_spacing();
        let (x, fx) = increasing_root(f, roll, slope0, ROLL_GAP_TOL)?;
        // A bracket that closed on a step of f (a refinement that switched branches) is accepted
        // only with a negligible residual; otherwise the caller falls back to full scans.
        if math::abs(fx) < ROLL_ACCEPT {
            Ok(x)
        } else {
            Err(ContactError::NoConvergence)
        }
    }

    /// Rigid and flexible contact of the wheelset at lateral displacement `y` with normal loads
    /// `loads = [left, right]` (N; 0 gives rigid points only, no Winkler patch). `roll_guess`
    /// seeds the roll iteration (the previous position's roll in a sweep, or 0).
    ///
    /// A wheel without any rail below it (no overlap) is reported lifted (empty lists); the roll
    /// then keeps its guess.
    pub fn solve<const C: usize, const F: usize>(
        &self,
        y: f64,
        loads: [f64; 2],
        roll_guess: f64,
        work: &mut ContactWork<C, F>,
    ) -> Result<WheelsetContact, ContactError> {
        if !y.is_finite() || !roll_guess.is_finite() {
            return Err(ContactError::InvalidPosition);
        }
        if loads.iter().any(|l| !(l.is_finite() && *l >= 0.0)) {
            return Err(ContactError::InvalidLoad);
        }
        let mut roll = roll_guess;
        let mut cands: [Cands; 2] = [Cands::new(), Cands::new()];
        let scan_both =
            |roll: f64, cands: &mut [Cands; 2], work: &mut ContactWork<C, F>, edges: bool| {
                for (k, side) in Side::BOTH.into_iter().enumerate() {
                    let pose = self.side_pose(side, y, roll, 0.0);
                    if let (Some(sc), Some(cd)) = (work.scans.get_mut(k), cands.get_mut(k)) {
                        self.scan(side, &pose, sc);
                        self.candidates(side, &pose, sc, edges, cd);
                    }
                }
            };
        scan_both(roll, &mut cands, work, false);
        let mut lifted = cands.iter().any(|c| c.is_empty());
        let mut converged = lifted;
        let mut rescans = 0u32;
        let mut last_residual = f64::INFINITY;
        for _round in 0..6 {
            if lifted {
                break;
            }
            let scanned_at = roll;
            roll = match self.solve_roll(y, roll, &mut cands) {
                Ok(r) => r,
                Err(_) => break,
            };
            if math::abs(roll - scanned_at) < ROLL_RESCAN {
                // The refined candidates already hold their gaps at the new roll.
                cands
                    .iter_mut()
                    .for_each(|c| c.sort_unstable_by(|x, y| x.gap.total_cmp(&y.gap)));
                converged = true;
                break;
            }
            let before = [cands[0].first().map(|c| c.s), cands[1].first().map(|c| c.s)];
            // Rescan at the new roll: candidates may appear or vanish.
            scan_both(roll, &mut cands, work, false);
            rescans += 1;
            lifted = cands.iter().any(|c| c.is_empty());
            let mins = [
                cands[0].first().map_or(f64::INFINITY, |c| c.gap),
                cands[1].first().map_or(f64::INFINITY, |c| c.gap),
            ];
            let after = [cands[0].first().map(|c| c.s), cands[1].first().map(|c| c.s)];
            let same = before.iter().zip(&after).all(|(b, a)| match (b, a) {
                (Some(b), Some(a)) => math::abs(b - a) < 1e-9,
                _ => false,
            });
            if math::abs(mins[0] - mins[1]) < 1e-12
                || (same && math::abs(mins[0] - mins[1]) < ROLL_ACCEPT)
            {
                converged = true;
                break;
            }
            last_residual = math::abs(mins[0] - mins[1]);
        }
        if !converged && last_residual < ROLL_ACCEPT {
            converged = true;
        }
        if converged && !lifted {
            // The roll iteration re-refines the candidates by Newton steps from their previous
            // position at every trial roll, and the returned roll need not be the last one tried:
            // a minimum at the end of the rail below a wheel (the gap still falling where the
            // rail profile ends) can be left just past that end at the returned pose, where the
            // gap is undefined. Such a pose is solved again by full scans.
            converged = Side::BOTH.into_iter().zip(&cands).all(|(side, cd)| {
                cd.first().is_some_and(|c| {
                    self.gap_at(side, &self.side_pose(side, y, roll, 0.0), c.s)
                        .is_some()
                })
            });
        }
        if !converged {
            // Robust fallback: the candidate sets changed from scan to scan (shallow minima of a
            // measured profile appearing and vanishing with the roll). Solve
            // F(φ) = min g_L(φ) − min g_R(φ) with every evaluation a full scan (F is continuous
            // and increasing), by bracketing and Illinois. If that leaves a residual, F had a
            // step at the root: a minimum at the end of the rail below the wheel (a worn wheel
            // overhanging a rail measured only over its head), whose unrefined grid point jumps
            // with the roll; the second pass refines such end minima to the rail's edge, which
            // makes F continuous ([`Self::refine_edge`]). The first pass alone is kept where it
            // succeeds, so poses it solved are unchanged.
            let slope0 = 2.0 * self.wheelset.running_circle_half_spacing();
            let mut failed = ContactError::NoConvergence;
            let mut solved = false;
            for edges in [false, true] {
                let f = |phi: f64| {
                    scan_both(phi, &mut cands, work, edges);
                    rescans += 1;
                    match (cands[0].first(), cands[1].first()) {
                        (Some(l), Some(r)) => Ok(l.gap - r.gap),
                        _ => Err(ContactError::NoConvergence),
                    }
                };
                let b = match increasing_root(f, roll_guess, slope0, ROLL_ACCEPT) {
                    Ok((b, _)) => b,
                    Err(e) => {
                        failed = e;
                        continue;
                    }
                };
                // The candidates must belong to the returned roll.
                roll = b;
                scan_both(roll, &mut cands, work, edges);
                lifted = cands.iter().any(|c| c.is_empty());
                let mins = [
                    cands[0].first().map_or(f64::INFINITY, |c| c.gap),
                    cands[1].first().map_or(f64::INFINITY, |c| c.gap),
                ];
                // F is continuous (a minimum over s of a function continuous in (s, φ)), up to
                // the accuracy of the sub-grid refinement on rough measured profiles.
                if lifted || math::abs(mins[0] - mins[1]) <= FALLBACK_ACCEPT {
                    solved = true;
                    break;
                }
                failed = ContactError::NoConvergence;
            }
            if !solved {
                return Err(failed);
            }
        }
        let mins = [
            cands[0].first().map_or(f64::INFINITY, |c| c.gap),
            cands[1].first().map_or(f64::INFINITY, |c| c.gap),
        ];
        // Height: lower the axle until the deepest point of each wheel just touches.
        let h = if lifted {
            -mins[0].min(mins[1])
        } else {
            -0.5 * (mins[0] + mins[1])
        };
        let h = if h.is_finite() { h } else { 0.0 };
        let mut result = WheelsetContact {
            y,
            roll,
            height: h,
            wheels: [WheelContacts::default(), WheelContacts::default()],
            rescans,
        };
        for (k, side) in Side::BOTH.into_iter().enumerate() {
            let pose = self.side_pose(side, y, roll, h);
            let (Some(cd), Some(wheel), Some(sc), Some(&load)) = (
                cands.get(k),
                result.wheels.get_mut(k),
                work.scans.get_mut(k),
                loads.get(k),
            ) else {
                continue;
            };
            let gmin = cd.first().map_or(f64::INFINITY, |c| c.gap + h);
            for c in cd.iter() {
                if c.gap + h - gmin > self.params.separation {
                    continue;
                }
                let Some(e) = self.gap_at(side, &pose, c.s) else {
                    continue;
                };
                let mut p = self.point_at(side, c.s, e.u)?;
                p.penetration = e.gap.max(0.0);
                let _ = wheel.rigid.push(p);
            }
            wheel
                .rigid
                .sort_unstable_by(|a, b| a.y_wheel.total_cmp(&b.y_wheel));
            if load > 0.0 {
                if let Some(main) = cd.first().copied() {
                    self.winkler(side, &pose, main, load, sc, wheel)?;
                }
            }
        }
        Ok(result)
    }

    /// Place the contact of one wheel by an elastic half-space normal solve instead of the Winkler
    /// layer ([`crate::normal::halfspace`]: Boussinesq/Love influence coefficients, Polonsky–Keer conjugate
    /// gradients on an `nx × ny` grid) — the exact normal problem for conformal patches, at about
    /// 10⁴ times the cost of the Winkler solve (a validation and reference mode, not the wear loop's).
    ///
    /// `c` is a solved position ([`ContactGeometry::solve`]); its pose (y, roll, height) is kept.
    /// The grid spans the lateral region where the rigid vertical gap is below `cap` (default
    /// 1.5 × the wheel's Winkler approach if `c` has one, else 3 × the Hertz approach of the main
    /// contact) and, longitudinally, `x² A ≤ cap` (`A = cos γ/(2r)`); the separation is the
    /// vertical gap × cos γ(s) plus `x² cos γ/(2r)`. Lateral grid coordinates run along one contact
    /// plane at the main contact's angle. Returns the contact point at the pressure centroid (a
    /// region holding several separated patches gives their common centroid) with `load`,
    /// `penetration` = the half-space approach and `width` = the loaded lateral extent, and the
    /// solver's result (peak pressure, area, iterations).
    #[allow(clippy::too_many_arguments)]
    pub fn solve_half_space<const HN: usize, const HK: usize>(
        &self,
        c: &WheelsetContact,
        side: Side,
        load: f64,
        nx: usize,
        ny: usize,
        cap: Option<f64>,
        work: &mut crate::normal::halfspace::HalfSpaceWork<HN, HK>,
    ) -> Result<(ContactPoint, crate::normal::halfspace::HalfSpaceResult), ContactError> {
        if !(load.is_finite() && load > 0.0) {
            return Err(ContactError::InvalidLoad);
        }
        let pose = self.side_pose(side, c.y, c.roll, c.height);
        let wc = c.wheel(side);
        let main = *wc.main_rigid().ok_or(ContactError::NoConvergence)?;
        let cap = match cap {
            Some(v) if v.is_finite() && v > 0.0 => v,
            Some(_) => return Err(ContactError::InvalidParameter),
            None if wc.approach > 0.0 => 1.5 * wc.approach,
            None => {
                let a_long = math::cos(main.angle) / (2.0 * main.rolling_radius);
                let b_lat = 0.5 * (main.curv_wheel - main.curv_rail);
                let hz = hertz::solve(
                    a_long,
                    b_lat,
                    load,
                    &self.params.material,
                    &self.params.hertz_limits,
                )?;
                3.0 * hz.approach / math::cos(main.angle).max(0.05)
            }
        };
        // Lateral region: walk out from the main point while the vertical gap stays below cap.
        let step = 0.05e-3;
        let gap = |s: f64| self.gap_at(side, &pose, s).map(|e| e.gap);
        let mut lo = main.y_wheel;
        while gap(lo - step).is_some_and(|g| g < cap) {
            lo -= step;
        }
        let mut hi = main.y_wheel;
        while gap(hi + step).is_some_and(|g| g < cap) {
            hi += step;
        }
        let (lo, hi) = (lo - step, hi + step);
        let cg = math::cos(main.angle);
        let a_long = cg / (2.0 * main.rolling_radius);
        let x_max = 1.05 * math::sqrt(cap * cg / a_long);
        let width_surface = (hi - lo) / cg;
        let grid = crate::normal::halfspace::Grid {
            nx,
            ny,
            dx: 2.0 * x_max / nx as f64,
            dy: width_surface / ny as f64,
            x0: -x_max + x_max / nx as f64,
            y0: 0.5 * width_surface / ny as f64,
        };
        let (w, rail) = self.profiles(side);
        let r0 = self.wheelset.nominal_radius;
        // Separation along the normal: vertical gap × cos γ(s) plus the circumferential term.
        let sep = |x: f64, t: f64| -> f64 {
            let s = lo + t * cg;
            match self.gap_at(side, &pose, s) {
                Some(e) => {
                    let slope = rail.profile.slope(e.u).unwrap_or(0.0);
                    let cgs = 1.0 / math::sqrt(1.0 + slope * slope);
                    let r = r0 - w.height(s).unwrap_or(0.0);
                    e.gap.max(0.0) * cgs + x * x * cgs / (2.0 * r)
                }
                None => f64::INFINITY,
            }
        };
        let res = crate::normal::halfspace::solve(
            &grid,
            sep,
            load,
            self.params.material.e_star(),
            1e-8,
            2000,
            work,
        )
        .map_err(|_| ContactError::NoConvergence)?;
        let s_c = lo + res.centroid.1 * cg;
        let e = self
            .gap_at(side, &pose, s_c)
            .ok_or(ContactError::NoConvergence)?;
        let mut p = self.point_at(side, s_c, e.u)?;
        p.penetration = res.approach;
        p.load = load;
        p.width = res.width;
        Ok((p, res))
    }

    /// Contact properties at wheel coordinate `s` above rail coordinate `u`.
    fn point_at(&self, side: Side, s: f64, u: f64) -> Result<ContactPoint, ContactError> {
        let (w, rail) = self.profiles(side);
        let out = ContactError::Profile(ProfileError::OutOfRange);
        let wv = w.eval(s).ok_or(out)?;
        let rv = rail.profile.eval(u).ok_or(out)?;
        Ok(ContactPoint {
            y_wheel: s,
            y_rail: u,
            angle: math::atan(rv.slope),
            rolling_radius: self.wheelset.nominal_radius - wv.value,
            curv_wheel: crate::profile::curvature_of(wv.slope, wv.second),
            curv_rail: crate::profile::curvature_of(rv.slope, rv.second),
            penetration: 0.0,
            load: 0.0,
            width: 0.0,
        })
    }

    /// Sample the gap finely in every coarse region whose gap is below `cap` (the scan's gap is
    /// at height 0; `h` shifts it). Returns `false` if the workspace had to coarsen the step.
    fn sample_fine<const C: usize, const F: usize>(
        &self,
        side: Side,
        pose: &SidePose,
        h: f64,
        cap: f64,
        scan: &mut WheelScan<C, F>,
    ) {
        let (w, rail) = self.profiles(side);
        let n = scan.n.min(C);
        // Coarse index ranges [i0, i1] with gap < cap, extended by one point each side.
        let mut total = 0.0;
        let mut i = 0;
        let mut ranges: heapless::Vec<(usize, usize), 8> = heapless::Vec::new();
        while i < n {
            if scan.gap[i] + h >= cap {
                i += 1;
                continue;
            }
            let start = i.saturating_sub(1);
            while i < n && scan.gap[i] + h < cap {
                i += 1;
            }
            let stop = i.min(n - 1);
            if let Some(last) = ranges.last_mut() {
                if start <= last.1 {
                    last.1 = stop;
                    continue;
                }
            }
            if ranges.push((start, stop)).is_err() {
                if let Some(last) = ranges.last_mut() {
                    last.1 = stop;
                }
            }
        }
        for &(a, b) in ranges.iter() {
            total += scan.s[b] - scan.s[a];
        }
        let mut step = self.params.fine_step;
        let cap_pts = F.saturating_sub(2 * ranges.len() + 2) as f64;
        if total / step > cap_pts && cap_pts > 0.0 {
            step = total / cap_pts;
        }
        let mut wc = Cursor::new(w);
        let mut rc = Cursor::new(&rail.profile);
        let r0 = self.wheelset.nominal_radius;
        let dhalf = self.wheelset.running_circle_half_spacing();
        let (sp, cp) = (pose.sin_phi, pose.cos_phi);
        let off = pose.y - 0.5 * self.gauge + rail.y_gauge;
        let base = pose.h + r0 + rail.z_top;
        let mut nf = 0usize;
        for (run, &(a, b)) in ranges.iter().enumerate() {
            let (s0, s1) = (scan.s[a], scan.s[b]);
            // At most `step` apart, and at least MIN_FINE_SAMPLES cells per region, so narrow
            // (flange) patches are resolved as finely as wide (tread) ones relative to their size.
            let m = (((s1 - s0) / step) as usize + 1).clamp(MIN_FINE_SAMPLES, MAX_FINE_SAMPLES);
            let ds = (s1 - s0) / m as f64;
            // Midpoint samples of m cells: each carries a strip of width ds.
            for j in 0..m {
                if nf >= F {
                    break;
                }
                let s = s0 + ds * (j as f64 + 0.5);
                // Gap, rail slope and wheel height (no second derivatives needed here).
                let Some(zwv) = wc.value(s) else { continue };
                let x = dhalf + s;
                let zw = zwv - r0;
                let u = off + x * cp - zw * sp;
                let Some(rv) = rc.eval(u) else { continue };
                let gap = base + x * sp + zw * cp - rv.value;
                let cg = 1.0 / math::sqrt(1.0 + rv.slope * rv.slope);
                let r = r0 - zwv;
                let a_long = cg / (2.0 * r);
                scan.fs[nf] = s;
                scan.fu[nf] = u;
                scan.fgap[nf] = gap;
                scan.fcos[nf] = cg;
                scan.fcoef[nf] = (4.0 / 3.0) * ds / (math::sqrt(a_long) * cg);
                scan.frun[nf] = run as u16;
                nf += 1;
            }
        }
        scan.nf = nf;
    }

    /// Winkler solution for one wheel: calibrate `k`, find δ, split into patches.
    fn winkler<const C: usize, const F: usize>(
        &self,
        side: Side,
        pose: &SidePose,
        main: Candidate,
        load: f64,
        scan: &mut WheelScan<C, F>,
        out: &mut WheelContacts,
    ) -> Result<(), ContactError> {
        let e = self
            .gap_at(side, pose, main.s)
            .ok_or(ContactError::NoConvergence)?;
        let p = self.point_at(side, main.s, e.u)?;
        let cg = math::cos(p.angle);
        let a_long = cg / (2.0 * p.rolling_radius);
        let b_lat = 0.5 * (p.curv_wheel - p.curv_rail);
        let hz = hertz::solve(
            a_long,
            b_lat,
            load,
            &self.params.material,
            &self.params.hertz_limits,
        )?;
        let k =
            2.0 * load * math::sqrt(hz.curv_a * hz.curv_b) / (math::PI * hz.approach * hz.approach);
        let force = |delta: f64, sc: &WheelScan<C, F>| -> (f64, f64) {
            let mut f = 0.0;
            let mut df = 0.0;
            let nf = sc.nf.min(F);
            for i in 0..nf {
                let d = delta - sc.fgap[i];
                if d > 0.0 {
                    let dn = d * sc.fcos[i];
                    let sq = math::sqrt(dn);
                    f += sc.fcoef[i] * dn * sq;
                    df += sc.fcoef[i] * 1.5 * sq * sc.fcos[i];
                }
            }
            (k * f, k * df)
        };
        // The vertical approach of a single Hertzian contact is δ_H / cos γ; sample up to a cap
        // above that and grow the cap until it brackets the solution.
        let h = pose.h;
        let mut cap = 1.25 * hz.approach / cg.max(0.05) + 0.2e-6;
        let mut grow = 0;
        let f_cap = loop {
            self.sample_fine(side, pose, h, cap, scan);
            let f = force(cap, scan).0;
            if f >= load {
                break f;
            }
            cap *= 1.5;
            grow += 1;
            if grow > 40 {
                return Err(ContactError::NoConvergence);
            }
        };
        let (mut lo, mut hi) = (0.0f64, cap);
        // Start from the paraboloid scaling F ∝ δ² through the bracket end: exact for a single
        // Hertzian contact, close otherwise, so Newton needs two or three steps.
        let mut delta = if f_cap > 0.0 {
            cap * math::sqrt(load / f_cap)
        } else {
            0.5 * cap
        };
        for _ in 0..100 {
            let (f, df) = force(delta, scan);
            let r = f - load;
            if r > 0.0 {
                hi = delta;
            } else {
                lo = delta;
            }
            if math::abs(r) <= 1e-10 * load || hi - lo < 1e-17 {
                break;
            }
            let newton = if df > 0.0 { delta - r / df } else { f64::NAN };
            delta = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
        }
        out.approach = delta;
        out.winkler_stiffness = k;
        // Patches: connected runs of interpenetrating fine samples.
        let nf = scan.nf.min(F);
        let mut i = 0;
        while i < nf {
            if delta - scan.fgap[i] <= 0.0 {
                i += 1;
                continue;
            }
            let start = i;
            let run = scan.frun[i];
            let (mut sum_q, mut sum_qs, mut sum_qu, mut dmax) = (0.0, 0.0, 0.0, 0.0f64);
            while i < nf && scan.frun[i] == run && delta - scan.fgap[i] > 0.0 {
                let dn = (delta - scan.fgap[i]) * scan.fcos[i];
                let q = k * scan.fcoef[i] * dn * math::sqrt(dn);
                sum_q += q;
                sum_qs += q * scan.fs[i];
                sum_qu += q * scan.fu[i];
                dmax = dmax.max(dn);
                i += 1;
            }
            let stop = i; // exclusive
            if sum_q <= 0.0 {
                continue;
            }
            // Lateral extent: zero crossings interpolated linearly between samples.
            let cross = |j0: usize, j1: usize| -> f64 {
                let (d0, d1) = (delta - scan.fgap[j0], delta - scan.fgap[j1]);
                if d0 != d1 && scan.frun[j0] == scan.frun[j1] {
                    scan.fs[j0] + (scan.fs[j1] - scan.fs[j0]) * d0 / (d0 - d1)
                } else {
                    scan.fs[j1]
                }
            };
            let left = if start > 0 {
                cross(start - 1, start)
            } else {
                scan.fs[start]
            };
            let right = if stop < nf {
                cross(stop - 1, stop)
            } else {
                scan.fs[stop - 1]
            };
            let mut cp = self.point_at(side, sum_qs / sum_q, sum_qu / sum_q)?;
            cp.penetration = dmax;
            cp.load = sum_q;
            cp.width = (right - left) / math::cos(cp.angle).max(1e-6);
            if out.flexible.push(cp).is_err() {
                // More patches than capacity: the surplus load joins the last patch.
                if let Some(last) = out.flexible.last_mut() {
                    last.load += cp.load;
                }
            }
        }
        // Remove the residual of the δ iteration so the patch loads sum exactly to the load.
        let total: f64 = out.flexible.iter().map(|c| c.load).sum();
        if total > 0.0 {
            for c in out.flexible.iter_mut() {
                c.load *= load / total;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::ProfileKind;

    type P = Profile<1024>;

    /// Mounting in place (`init`, `init_from_points`, over a previously mounted rail) gives
    /// `new`'s rail bit for bit.
    #[test]
    fn in_place_mounting_matches_new() {
        let mut pts = [(0.0, 0.0); 300];
        for (i, p) in pts.iter_mut().enumerate() {
            let y = -0.035 + 0.07 * i as f64 / 299.0;
            *p = (
                y,
                math::sqrt(0.3 * 0.3 - y * y) - 0.3 - 40.0 * y * y * y * y,
            );
        }
        let rail = P::from_points(ProfileKind::Rail, &pts).unwrap();
        for incl in [0.0, 0.025] {
            let want = MountedRail::new(&rail, incl, 0.001).unwrap();
            let mut a = MountedRail::<1024>::empty();
            a.init(&rail, 0.01, 0.001).unwrap();
            a.init(&rail, incl, 0.001).unwrap();
            let mut b = MountedRail::<1024>::empty();
            b.init_from_points(pts.iter().rev().copied(), incl, 0.001)
                .unwrap();
            for m in [&a, &b] {
                assert_eq!(m.profile().y(), want.profile().y());
                assert_eq!(m.profile().z(), want.profile().z());
                assert_eq!(
                    m.profile().second_derivatives(),
                    want.profile().second_derivatives()
                );
                assert_eq!(m.profile().kind(), ProfileKind::Rail);
                assert_eq!(m.scan_z, want.scan_z);
                assert_eq!(
                    (m.scan_inv_h, m.z_top, m.y_top, m.y_gauge),
                    (want.scan_inv_h, want.z_top, want.y_top, want.y_gauge)
                );
            }
        }
        let mut c = MountedRail::<1024>::empty();
        assert_eq!(
            c.init_from_points(pts.iter().copied(), f64::NAN, 0.001),
            Err(ContactError::InvalidParameter)
        );
    }

    /// Cylindrical wheel on a rail with a circular crown of radius R: a single Hertzian contact
    /// with A = 1/(2 r0), B = 1/(2R). The Winkler solution must reproduce Hertz's approach (its
    /// calibration) and put the patch at the crown; the patch width must exceed the Hertz
    /// ellipse's 2b (a Winkler layer has no lateral spreading: width = 2b·√2 for a circle
    /// analogue, 2√(δ/B) in general).
    #[test]
    fn increasing_root_brackets_and_converges() {
        // x³ + x − 1 = 0 at x = 0.682327803828019…, from either side.
        let f = |x: f64| Ok(x * x * x + x - 1.0);
        for x0 in [-0.15, 0.0, 0.19] {
            let (x, fx) = increasing_root(f, x0, 1.0, 1e-15).unwrap();
            assert!(
                (x - 0.682_327_803_828_019_3).abs() < 1e-12 && fx.abs() < 1e-14,
                "{x}"
            );
        }
        // A step (discontinuous increasing f): the bracket closes on the jump.
        let step = |x: f64| Ok(if x < 0.01 { -1.0 } else { 1.0 });
        let (x, fx) = increasing_root(step, 0.0, 1.0, 1e-12).unwrap();
        assert!((x - 0.01).abs() < 1e-13 && fx.abs() == 1.0);
        // No root within |x| <= 0.2.
        assert!(increasing_root(|_| Ok(1.0), 0.0, 1.0, 1e-12).is_err());
    }

    #[test]
    fn single_hertz_contact_gets_the_hertz_approach() {
        let mut w = [(0.0, 0.0); 601];
        for (i, p) in w.iter_mut().enumerate() {
            *p = (-0.03 + 1e-4 * i as f64, 0.0);
        }
        let wheel = P::from_points(ProfileKind::Wheel, &w).unwrap();
        let radius = 0.3;
        let mut r = [(0.0, 0.0); 801];
        for (i, p) in r.iter_mut().enumerate() {
            let u = -0.04 + 1e-4 * i as f64;
            *p = (u, math::sqrt(radius * radius - u * u) - radius);
        }
        let rail = P::from_points(ProfileKind::Rail, &r).unwrap();
        let mr = MountedRail::new(&rail, 0.0, 0.002).unwrap();
        // Put the crown under the running circle: gauge point at y_g, so choose the gauge so
        // that u(s = 0) = 0: 0.75 − g/2 + y_g = 0.
        let track = TrackGeometry {
            gauge: 2.0 * (0.75 + mr.y_gauge()),
            rail_inclination: 0.0,
            gauge_depth: 0.002,
        };
        let params = DetectionParams::default();
        let g = ContactGeometry::new(
            [&wheel, &wheel],
            [&mr, &mr],
            WheelsetGeometry::default(),
            &track,
            params,
        )
        .unwrap();
        let mut work: ContactWork<1024, 1024> = ContactWork::new();
        let load = 50e3;
        let c = g.solve(0.0, [load, load], 0.0, &mut work).unwrap();
        let hz = hertz::solve(
            1.0 / (2.0 * 0.46),
            1.0 / (2.0 * radius),
            load,
            &params.material,
            &params.hertz_limits,
        )
        .unwrap();
        for side in Side::BOTH {
            let wc = c.wheel(side);
            assert_eq!(wc.rigid.len(), 1);
            let p = wc.rigid[0];
            assert!(p.y_wheel.abs() < 1e-9 && p.y_rail.abs() < 1e-9, "{p:?}");
            assert!(p.angle.abs() < 1e-9);
            assert_eq!(wc.flexible.len(), 1);
            let f = wc.flexible[0];
            assert!(
                (wc.approach / hz.approach - 1.0).abs() < 2e-3,
                "{} {}",
                wc.approach,
                hz.approach
            );
            assert!((f.load - load).abs() < 1e-6 * load);
            assert!(f.y_wheel.abs() < 1e-7, "{f:?}");
            let width = 2.0 * math::sqrt(wc.approach / hz.curv_b);
            assert!(
                (f.width / width - 1.0).abs() < 0.02,
                "{} {}",
                f.width,
                width
            );
            assert!(f.width > 2.0 * hz.b);
        }
    }
}
