//! Archard wear with Jendel's wear map, and its distribution on the wheel profile
//! (method.md §1.3, reference.md §4).
//!
//! # Wear map ([`WearMap`])
//! Dimensionless Archard coefficient `k` by contact pressure `p` and sliding velocity `v_s`
//! (Jendel 2002 after Olofsson/Telliskivi and Lewis/Olofsson; method.md §1.3):
//! - `p > 0.8 H`: `k1` (seizure), any `v_s`;
//! - `p ≤ 0.8 H` and `v_s < 0.2 m/s`: `k2` (mild);
//! - `p ≤ 0.8 H` and `0.2 ≤ v_s ≤ 0.7 m/s`: `k3` (severe);
//! - `p ≤ 0.8 H` and `v_s > 0.7 m/s`: `k4` (mild, oxidative).
//!
//! Dry `k = (350, 4, 35, 5)·10⁻⁴`; man-made lubrication = dry/11, natural lubrication =
//! dry/5.5 (computed exactly by division; the thesis' table shows the rounded quotients).
//! Borders, factors and `k` are **\[UNVERIFIED\]** against Jendel's paper (reference.md §4) and
//! are therefore an ordinary, user-replaceable value.
//!
//! # Hardness
//! The source gives no value. Default [`DEFAULT_HARDNESS`] = 2.5 GPa **\[UNVERIFIED\]**:
//! ER7/R7 wheel rims (EN 13262) are specified at roughly 235–255 HB; 255 HB = 255 kgf/mm² ≈
//! 2.50 GPa (the Brinell number times g = 9.807 N/kgf), i.e. HV ≈ 265. The same `H` enters both the
//! region border `0.8 H` and Archard's `p/H`. Override it per material.
//!
//! # Archard per element
//! Depth of a material point crossing element `e` once (normal to the surface):
//! `Δz_e = k p_e s_e / H`, `p_e` the **Hertz (elliptic) pressure** of the element (used for wear
//! whatever the FASTSIM traction bound), `s_e = |w_e| Δx_e` its sliding distance per passage
//! (rigid slip, fastsim.rs). Adhesion elements (`s = 0`) do not wear.
//!
//! # Distribution on the wheel (derivation)
//! A wheel point at patch-lateral position `y` crosses the strip at `y` once per revolution and
//! loses `d(y) = Σ_i k p_i s_i / H` per passage ([`StripWear::depth_per_passage`]). All points
//! of that circumference pass, so after a running distance `D` (`D/(2πr)` revolutions) the
//! circumferential mean depth is `D · d(y) / (2π r)` — equivalently, from the time view,
//! `(1/(2πr)) Σ_i k p v_s Δt Δx / H` with `V Δt = D` (reference.md §4). The removed volume is
//! `D · Σ_e k p_e |w_e| ΔA_e / H` = `Σ_e k p_e s_e(D) ΔA_e / H`, the Archard volume with
//! `s_e(D) = |w_e| D` the sliding distance of element `e` over the running distance.
//!
//! # Mapping onto the profile
//! The patch lies in the tangent plane at the contact point, inclined at the contact angle `γ`
//! (docs/conventions.md). Patch strip `y_patch` is mapped onto the wheel-profile lateral
//! coordinate by `y_profile = y_c + σ · y_patch · cos γ`, with `y_c` the contact point on the
//! wheel profile and `σ = +1` if the patch `+y` points toward the profile's field side (left
//! wheel in the patch frame of fastsim.rs), `σ = −1` otherwise (right wheel) —
//! [`PatchLateral`]. Each strip's volume is spread uniformly over its projected interval and
//! split between the bins of [`WearDistribution`] by overlap length (conservative binning:
//! the bin volumes plus the volume that fell outside the grid equal the strip volumes to
//! rounding). The depth of a bin is its volume over the ring area `2π r · dy / cos γ` (the
//! surface width of a bin of projected width `dy` at slope `γ`), with the contact's `r` and `γ`.

pub mod patch;

mod grid;

pub use grid::{WearGrid, MAX_SEGMENTS};

use crate::math;
use crate::normal::hertz::Material;
use crate::tangential::fastsim::{Fastsim, FastsimError, FastsimInput, FastsimStrips};

/// Default wheel-steel hardness \[Pa\] (≈ 255 HB, ER7 rim) — \[UNVERIFIED\], see module docs.
pub const DEFAULT_HARDNESS: f64 = 2.5e9;

/// Lubrication condition selecting a Jendel `k` set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Lubrication {
    /// Dry contact.
    Dry,
    /// Man-made (flange) lubrication: dry / 11.
    ManMade,
    /// Natural lubrication (moisture, contamination): dry / 5.5.
    Natural,
}

/// A region of the wear map (module docs), in the order of [`WearMap::k`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum WearRegion {
    /// `k1`: `p > ratio·H` (seizure), any sliding velocity.
    Seizure,
    /// `k2`: `p ≤ ratio·H`, `v_s < v_low` (mild).
    Mild,
    /// `k3`: `p ≤ ratio·H`, `v_low ≤ v_s ≤ v_high` (severe).
    Severe,
    /// `k4`: `p ≤ ratio·H`, `v_s > v_high` (mild, oxidative).
    MildOxidative,
}

impl WearRegion {
    /// All regions in the order of [`WearMap::k`].
    pub const ALL: [WearRegion; 4] = [
        WearRegion::Seizure,
        WearRegion::Mild,
        WearRegion::Severe,
        WearRegion::MildOxidative,
    ];
    /// Index into [`WearMap::k`] (0 = `k1` … 3 = `k4`).
    pub const fn index(self) -> usize {
        match self {
            WearRegion::Seizure => 0,
            WearRegion::Mild => 1,
            WearRegion::Severe => 2,
            WearRegion::MildOxidative => 3,
        }
    }
    /// Stable lower-case name for outputs (`k1_seizure`, `k2_mild`, `k3_severe`,
    /// `k4_mild_oxidative`).
    pub const fn name(self) -> &'static str {
        match self {
            WearRegion::Seizure => "k1_seizure",
            WearRegion::Mild => "k2_mild",
            WearRegion::Severe => "k3_severe",
            WearRegion::MildOxidative => "k4_mild_oxidative",
        }
    }
}

/// The wear of one slipping element, as [`streamed_patch_wear_observed`] reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementWear {
    /// Strip index `j` of the patch (lateral, patch frame).
    pub strip: usize,
    /// Elliptic (Hertz) element pressure `p` \[Pa\].
    pub pressure: f64,
    /// Slip velocity `v_s = V|w|` \[m/s\].
    pub slip_velocity: f64,
    /// Element area `Δx_j Δy` \[m²\] (the wear kernel's cell).
    pub area: f64,
    /// Region of the wear map.
    pub region: WearRegion,
    /// Worn volume per metre of running distance `k p |w| Δx_j Δy / H` \[m³/m\]. The sum over
    /// the elements of a patch equals the patch's volume to rounding (the patch sums per strip
    /// first, then over the strips).
    pub volume_rate: f64,
}

/// Observer of the slipping elements of [`streamed_patch_wear_observed`] (diagnostics). It only
/// sees the elements: the wear computed is the same, bit for bit, whatever it does. `()` is
/// the no-op observer.
pub trait ElementSink {
    /// One slipping element with `|w| > 0` (adhesion elements and zero slip do not wear and are
    /// not reported), in the order of [`FastsimStrips::solve_elements`] (row by row from the
    /// leading edge, strips ascending).
    fn element(&mut self, element: &ElementWear);
}

impl ElementSink for () {
    #[inline(always)]
    fn element(&mut self, _: &ElementWear) {}
}

/// A wear map: region borders and the four Archard coefficients (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WearMap {
    /// Pressure border as a fraction of the hardness (Jendel: 0.8).
    pub pressure_ratio: f64,
    /// Lower sliding-velocity border [m/s] (0.2).
    pub v_low: f64,
    /// Upper sliding-velocity border [m/s] (0.7).
    pub v_high: f64,
    /// `[k1, k2, k3, k4]`: seizure (`p > ratio·H`), mild (`v < v_low`),
    /// severe (`v_low ≤ v ≤ v_high`), mild (`v > v_high`).
    pub k: [f64; 4],
}

impl WearMap {
    /// Jendel's dry map.
    pub const DRY: WearMap = WearMap {
        pressure_ratio: 0.8,
        v_low: 0.2,
        v_high: 0.7,
        k: [350e-4, 4e-4, 35e-4, 5e-4],
    };

    /// Jendel's map for a lubrication condition (dry, dry/11, dry/5.5).
    pub fn jendel(lubrication: Lubrication) -> WearMap {
        let div = match lubrication {
            Lubrication::Dry => 1.0,
            Lubrication::ManMade => 11.0,
            Lubrication::Natural => 5.5,
        };
        let d = Self::DRY;
        WearMap {
            k: [d.k[0] / div, d.k[1] / div, d.k[2] / div, d.k[3] / div],
            ..d
        }
    }

    /// `k` for pressure `p` \[Pa\] and sliding velocity `v` [m/s] at hardness `H` \[Pa\].
    #[inline]
    pub fn coefficient(&self, pressure: f64, slip_velocity: f64, hardness: f64) -> f64 {
        let [k1, k2, k3, k4] = self.k;
        if pressure > self.pressure_ratio * hardness {
            k1
        } else if slip_velocity < self.v_low {
            k2
        } else if slip_velocity <= self.v_high {
            k3
        } else {
            k4
        }
    }

    /// The region of the map for `p`, `v` at `H` (the same comparisons as
    /// [`Self::coefficient`]: `coefficient` returns `k[region.index()]`).
    #[inline]
    pub fn region(&self, pressure: f64, slip_velocity: f64, hardness: f64) -> WearRegion {
        if pressure > self.pressure_ratio * hardness {
            WearRegion::Seizure
        } else if slip_velocity < self.v_low {
            WearRegion::Mild
        } else if slip_velocity <= self.v_high {
            WearRegion::Severe
        } else {
            WearRegion::MildOxidative
        }
    }

    /// Check finiteness, `k ≥ 0`, `ratio > 0`, `0 ≤ v_low ≤ v_high`.
    pub fn validate(&self) -> Result<(), WearError> {
        let ok = self.pressure_ratio.is_finite()
            && self.pressure_ratio > 0.0
            && self.v_low.is_finite()
            && self.v_high.is_finite()
            && self.v_low >= 0.0
            && self.v_low <= self.v_high
            && self.k.iter().all(|k| k.is_finite() && *k >= 0.0);
        if ok {
            Ok(())
        } else {
            Err(WearError::InvalidMap)
        }
    }
}

impl Default for WearMap {
    fn default() -> Self {
        Self::DRY
    }
}

/// Wear map plus hardness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WearModel {
    /// The wear map.
    pub map: WearMap,
    /// Hardness H \[Pa\].
    pub hardness: f64,
}

impl Default for WearModel {
    /// Dry Jendel map, [`DEFAULT_HARDNESS`].
    fn default() -> Self {
        WearModel {
            map: WearMap::DRY,
            hardness: DEFAULT_HARDNESS,
        }
    }
}

/// Invalid wear input.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum WearError {
    /// The FASTSIM workspace holds no solution.
    NotSolved,
    /// Wear map invalid (see [`WearMap::validate`]).
    InvalidMap,
    /// Hardness not positive and finite.
    InvalidHardness,
    /// Grid spacing not positive, or origin not finite.
    InvalidGrid,
    /// Contact position, radius, angle or distance invalid (`r > 0`, `|γ| < π/2`, `D ≥ 0`).
    InvalidContact,
}

impl core::fmt::Display for WearError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            WearError::NotSolved => "wear: FASTSIM workspace not solved",
            WearError::InvalidMap => "wear: invalid wear map",
            WearError::InvalidHardness => "wear: hardness must be positive and finite",
            WearError::InvalidGrid => "wear: invalid distribution grid",
            WearError::InvalidContact => "wear: invalid contact position/angle/radius/distance",
        })
    }
}

impl core::error::Error for WearError {}

/// Archard depth `k p s / H` \[m\] of one element passage.
#[inline]
pub fn element_depth(k: f64, pressure: f64, sliding_distance: f64, hardness: f64) -> f64 {
    k * pressure * sliding_distance / hardness
}

/// Wear of one patch per lateral strip (patch frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StripWear<const NY: usize> {
    /// Strip centres `y` in the patch frame \[m\].
    pub y: [f64; NY],
    /// Strip width Δy \[m\].
    pub width: f64,
    /// Depth lost per passage, `Σ_i k p_i s_i / H` \[m\].
    pub depth_per_passage: [f64; NY],
    /// Worn volume per metre of running distance, `Σ_e k p |w| ΔA / H` [m³/m].
    pub volume_per_distance: f64,
}

impl<const NY: usize> StripWear<NY> {
    /// All zero.
    pub const fn new() -> Self {
        StripWear {
            y: [0.0; NY],
            width: 0.0,
            depth_per_passage: [0.0; NY],
            volume_per_distance: 0.0,
        }
    }
}

impl<const NY: usize> Default for StripWear<NY> {
    fn default() -> Self {
        Self::new()
    }
}

/// Evaluate Archard/Jendel wear on the last FASTSIM solution into `out`; returns the worn
/// volume per metre of running distance [m³/m].
pub fn patch_wear<const NX: usize, const NY: usize>(
    fastsim: &Fastsim<NX, NY>,
    model: &WearModel,
    out: &mut StripWear<NY>,
) -> Result<f64, WearError> {
    model.map.validate()?;
    let h = model.hardness;
    if !(h.is_finite() && h > 0.0) {
        return Err(WearError::InvalidHardness);
    }
    let view = fastsim.wear_view().ok_or(WearError::NotSolved)?;
    // acc_j = Σ_i k p_i |w_i| (pressure without the strip factor: p_i = p_strip_j q_i).
    let mut acc = [0.0f64; NY];
    let map = &model.map;
    for ((row, &q), &nslip) in view
        .w2
        .iter()
        .zip(view.q_ell.iter())
        .zip(view.row_slips.iter())
    {
        if nslip == 0 {
            continue; // whole row in adhesion
        }
        for ((a, &w2), &hj) in acc.iter_mut().zip(row.iter()).zip(view.hs.iter()) {
            // adhesion elements carry w² < 0; slip at zero rigid slip does not wear either
            if w2 > 0.0 {
                let w = math::sqrt(w2);
                let p = view.p_scale * hj * q;
                let k = map.coefficient(p, view.speed * w, h);
                *a += k * p * w;
            }
        }
    }
    let mut vol = 0.0;
    for (((d, y), a), st) in out
        .depth_per_passage
        .iter_mut()
        .zip(out.y.iter_mut())
        .zip(acc.iter())
        .zip(view.strips.iter())
    {
        *d = a * st.dx / h;
        *y = st.y;
        vol += *d * view.dy;
    }
    out.width = view.dy;
    out.volume_per_distance = vol;
    Ok(vol)
}

/// Error of [`streamed_patch_wear`]: the FASTSIM solve or the wear model failed.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum PatchWearError {
    /// The tangential problem was refused.
    Fastsim(FastsimError),
    /// The wear model was refused.
    Wear(WearError),
}

impl core::fmt::Display for PatchWearError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PatchWearError::Fastsim(_) => f.write_str("patch wear"),
            PatchWearError::Wear(_) => f.write_str("patch wear"),
        }
    }
}

/// The wrapped error of a variant that wraps another core error is its
/// [`source`](core::error::Error::source), and the variant's `Display` names only the context:
/// print the whole chain with [`crate::error::chain`] (or anyhow's `{:#}`).
impl core::error::Error for PatchWearError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            PatchWearError::Fastsim(e) => Some(e),
            PatchWearError::Wear(e) => Some(e),
        }
    }
}

/// Solve FASTSIM with `input` on the streaming workspace `fastsim` and evaluate Archard/Jendel
/// wear into `out` without storing the element field: the same result, bit for bit, as
/// [`Fastsim::solve`] followed by [`patch_wear`] (the same operations in the same order), in
/// `O(NX + NY)` memory. Returns the worn volume per metre of running distance [m³/m]. The
/// FASTSIM input is checked first ([`PatchWearError::Fastsim`]), then the model
/// ([`PatchWearError::Wear`]), as the two-call sequence reports them.
pub fn streamed_patch_wear<const NX: usize, const NY: usize>(
    fastsim: &mut FastsimStrips<NX, NY>,
    input: &FastsimInput,
    material: &Material,
    model: &WearModel,
    out: &mut StripWear<NY>,
) -> Result<f64, PatchWearError> {
    streamed_patch_wear_observed(fastsim, input, material, model, out, &mut ())
}

/// [`streamed_patch_wear`] that also hands every slipping element's wear to `sink`
/// ([`ElementWear`]); the result is that of [`streamed_patch_wear`], bit for bit (the sink only
/// observes; [`streamed_patch_wear`] is this function with the no-op sink `()`). Elements are
/// reported while FASTSIM marches: on a FASTSIM error the sink has seen none (the input is
/// checked first); on a wear-model error after the march it may have seen all of them.
pub fn streamed_patch_wear_observed<const NX: usize, const NY: usize, E: ElementSink + ?Sized>(
    fastsim: &mut FastsimStrips<NX, NY>,
    input: &FastsimInput,
    material: &Material,
    model: &WearModel,
    out: &mut StripWear<NY>,
    sink: &mut E,
) -> Result<f64, PatchWearError> {
    let h = model.hardness;
    let map = &model.map;
    let dy_cell = 2.0 * input.b / NY as f64;
    // `WearMap::region` / `coefficient` with the pressure border `ratio · H` formed once (the
    // same product, so the same comparisons), and `k` picked by the region.
    let seizure = map.pressure_ratio * h;
    fastsim
        .solve_elements(input, material, |e| {
            let region = if e.pressure > seizure {
                WearRegion::Seizure
            } else if e.slip_velocity < map.v_low {
                WearRegion::Mild
            } else if e.slip_velocity <= map.v_high {
                WearRegion::Severe
            } else {
                WearRegion::MildOxidative
            };
            let [k1, k2, k3, k4] = map.k;
            let k = match region {
                WearRegion::Seizure => k1,
                WearRegion::Mild => k2,
                WearRegion::Severe => k3,
                WearRegion::MildOxidative => k4,
            };
            sink.element(&ElementWear {
                strip: e.strip,
                pressure: e.pressure,
                slip_velocity: e.slip_velocity,
                area: e.dx * dy_cell,
                region,
                volume_rate: k * e.pressure * e.slip * e.dx / h * dy_cell,
            });
            k
        })
        .map_err(PatchWearError::Fastsim)?;
    map.validate().map_err(PatchWearError::Wear)?;
    if !(h.is_finite() && h > 0.0) {
        return Err(PatchWearError::Wear(WearError::InvalidHardness));
    }
    let dy = fastsim.strip_width();
    let mut vol = 0.0;
    for (j, (d, y)) in out
        .depth_per_passage
        .iter_mut()
        .zip(out.y.iter_mut())
        .enumerate()
    {
        let (yc, dx, a) = fastsim
            .strip(j)
            .ok_or(PatchWearError::Wear(WearError::NotSolved))?;
        *d = a * dx / h;
        *y = yc;
        vol += *d * dy;
    }
    out.width = dy;
    out.volume_per_distance = vol;
    Ok(vol)
}

/// Orientation of the patch `y` axis relative to the profile's lateral axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PatchLateral {
    /// Patch `+y` points toward the profile's field side (`σ = +1`; left wheel).
    TowardField,
    /// Patch `+y` points toward the flange / track centre (`σ = −1`; right wheel).
    TowardFlange,
}

/// Where a patch sits on the wheel profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactOnProfile {
    /// Lateral wheel-profile coordinate of the contact point `y_c` \[m\].
    pub y_contact: f64,
    /// Contact angle γ \[rad\], `|γ| < π/2`.
    pub contact_angle: f64,
    /// Rolling radius `r` at the contact \[m\].
    pub rolling_radius: f64,
    /// Orientation of the patch lateral axis.
    pub lateral: PatchLateral,
}

/// Circumferentially averaged wear depth on a lateral grid of the wheel profile: uniform
/// (bin `k` covers `[y0 + k·dy, y0 + (k+1)·dy)`) or piecewise uniform ([`WearGrid`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WearDistribution<const M: usize> {
    grid: WearGrid,
    depth: [f64; M],
    volume: [f64; M],
    volume_outside: f64,
    distance: f64,
}

impl<const M: usize> WearDistribution<M> {
    /// An empty distribution without a grid (`const`, e.g. inside a `static` workspace); give
    /// it its grid with [`Self::init`] before use.
    pub const fn empty() -> Self {
        WearDistribution {
            grid: WearGrid::EMPTY,
            depth: [0.0; M],
            volume: [0.0; M],
            volume_outside: 0.0,
            distance: 0.0,
        }
    }

    /// In place: empty and on the grid `y0 + k·dy` (as [`Self::new`], without a temporary).
    pub fn init(&mut self, y0: f64, dy: f64) -> Result<(), WearError> {
        let g = WearGrid::uniform(y0, dy, M).ok_or(WearError::InvalidGrid)?;
        self.init_grid(&g)
    }

    /// In place: empty and on `grid`, which must have `M` bins.
    pub fn init_grid(&mut self, grid: &WearGrid) -> Result<(), WearError> {
        if M == 0 || grid.bins() != M {
            return Err(WearError::InvalidGrid);
        }
        self.grid = *grid;
        self.clear();
        Ok(())
    }

    /// Empty distribution on the grid `y0 + k·dy`, `k = 0..M`.
    pub fn new(y0: f64, dy: f64) -> Result<Self, WearError> {
        let mut d = Self::empty();
        d.init(y0, dy)?;
        Ok(d)
    }

    /// Reset to zero wear (grid kept).
    pub fn clear(&mut self) {
        self.depth = [0.0; M];
        self.volume = [0.0; M];
        self.volume_outside = 0.0;
        self.distance = 0.0;
    }

    /// Add the wear of one patch over a running distance `distance` \[m\].
    pub fn accumulate<const NY: usize>(
        &mut self,
        strips: &StripWear<NY>,
        contact: &ContactOnProfile,
        distance: f64,
    ) -> Result<(), WearError> {
        let ContactOnProfile {
            y_contact,
            contact_angle,
            rolling_radius,
            lateral,
        } = *contact;
        let half_pi = 0.5 * math::PI;
        if !(y_contact.is_finite()
            && contact_angle.is_finite()
            && contact_angle.abs() < half_pi
            && rolling_radius.is_finite()
            && rolling_radius > 0.0
            && distance.is_finite()
            && distance >= 0.0)
        {
            return Err(WearError::InvalidContact);
        }
        let cg = math::cos(contact_angle);
        let sigma = match lateral {
            PatchLateral::TowardField => 1.0,
            PatchLateral::TowardFlange => -1.0,
        };
        // Depth per volume of a bin, per segment of the grid (one on a uniform grid).
        let mut depth_factor = [0.0; MAX_SEGMENTS];
        for (j, f) in depth_factor.iter_mut().enumerate() {
            let w = self.grid.segment_width(j);
            if w > 0.0 {
                *f = cg / (2.0 * math::PI * rolling_radius * w);
            }
        }
        let half = 0.5 * strips.width * cg;
        let len = 2.0 * half;
        for (&yp, &d) in strips.y.iter().zip(strips.depth_per_passage.iter()) {
            let v = distance * d * strips.width;
            if v == 0.0 {
                continue;
            }
            let yc = y_contact + sigma * yp * cg;
            let (lo, hi) = (yc - half, yc + half);
            if len <= 0.0 || len.is_nan() {
                // degenerate strip width: everything into the bin containing yc
                self.deposit_point(yc, v, &depth_factor);
                continue;
            }
            let mut placed = 0.0;
            let u_lo = self.grid.locate(lo);
            let u_hi = self.grid.locate(hi);
            let k_lo = math::floor(u_lo).max(0.0);
            let k_hi = math::floor(u_hi).min(M as f64 - 1.0);
            if k_lo <= k_hi {
                let (k0, k1) = (k_lo as usize, k_hi as usize);
                for k in k0..=k1 {
                    let b_lo = self.grid.lower_edge(k);
                    let b_hi = b_lo + self.grid.width(k);
                    let ov = hi.min(b_hi) - lo.max(b_lo);
                    if ov > 0.0 {
                        let dv = v * (ov / len);
                        let df = depth_factor
                            .get(self.grid.segment(k))
                            .copied()
                            .unwrap_or(0.0);
                        if let (Some(vb), Some(db)) =
                            (self.volume.get_mut(k), self.depth.get_mut(k))
                        {
                            *vb += dv;
                            *db += dv * df;
                            placed += dv;
                        }
                    }
                }
            }
            self.volume_outside += v - placed;
        }
        self.distance += distance;
        Ok(())
    }

    fn deposit_point(&mut self, y: f64, v: f64, depth_factor: &[f64; MAX_SEGMENTS]) {
        let u = math::floor(self.grid.locate(y));
        if u >= 0.0 && u < M as f64 {
            let k = u as usize;
            let df = depth_factor
                .get(self.grid.segment(k))
                .copied()
                .unwrap_or(0.0);
            if let (Some(vb), Some(db)) = (self.volume.get_mut(k), self.depth.get_mut(k)) {
                *vb += v;
                *db += v * df;
                return;
            }
        }
        self.volume_outside += v;
    }

    /// Mean wear depth per bin (normal to the surface) \[m\].
    pub fn depth(&self) -> &[f64; M] {
        &self.depth
    }
    /// Worn volume per bin \[m³\].
    pub fn volume(&self) -> &[f64; M] {
        &self.volume
    }
    /// Volume that fell outside the grid \[m³\].
    pub fn volume_outside(&self) -> f64 {
        self.volume_outside
    }
    /// Total worn volume, inside and outside the grid \[m³\].
    pub fn total_volume(&self) -> f64 {
        self.volume.iter().sum::<f64>() + self.volume_outside
    }
    /// Accumulated running distance \[m\].
    pub fn distance(&self) -> f64 {
        self.distance
    }
    /// Lateral centre of bin `k` \[m\].
    pub fn bin_centre(&self, k: usize) -> f64 {
        self.grid.centre(k)
    }
    /// Width of the first bin \[m\] (of every bin on a uniform grid; [`Self::grid`]).
    pub fn bin_width(&self) -> f64 {
        self.grid.width(0)
    }
    /// The grid of the bins.
    pub fn grid(&self) -> &WearGrid {
        &self.grid
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::normal::hertz::{self, HertzLimits, Material};
    use crate::tangential::fastsim::{
        Bound, Fastsim, Fastsim50, FastsimError, FastsimInput, FastsimStrips,
    };
    use std::boxed::Box;

    fn solved(xi: f64, eta: f64, phi: f64) -> (Box<Fastsim50>, FastsimInput) {
        let m = Material::default();
        let p = hertz::solve(1.087, 4.0, 60_000.0, &m, &HertzLimits::default()).unwrap();
        let inp = FastsimInput::from_hertz(&p, xi, eta, phi, 0.4, 30.0);
        let mut fs = Box::new(Fastsim50::new().unwrap());
        fs.solve(&inp, &m).unwrap();
        (fs, inp)
    }

    /// The streaming FASTSIM + wear kernel equals `Fastsim::solve` + `patch_wear` bit for bit
    /// (the wear step relies on it: the host's golden results did not change), on random
    /// creepages, both bounds, zero and tiny loads, a wet map and two grids.
    #[test]
    fn streamed_patch_wear_is_bit_identical() {
        fn check<const NX: usize, const NY: usize>(cases: usize) {
            let m = Material::default();
            let mut fs = Box::new(Fastsim::<NX, NY>::new().unwrap());
            let mut st = Box::new(FastsimStrips::<NX, NY>::new().unwrap());
            let mut state = 0x5eed_u64;
            let mut r = || {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((state >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
            };
            for c in 0..cases {
                let load = match c % 7 {
                    0 => 0.0,
                    1 => 1e-3,
                    _ => 60_000.0 * (1.0 + r()),
                };
                let p = hertz::solve(
                    1.087,
                    4.0 + 3.0 * r(),
                    load.max(1.0),
                    &m,
                    &HertzLimits::default(),
                )
                .unwrap();
                let mut inp =
                    FastsimInput::from_hertz(&p, 3e-3 * r(), 3e-3 * r(), 2.0 * r(), 0.4, 30.0);
                inp.normal_force = load;
                if c % 3 == 0 {
                    inp.bound = Bound::Parabolic;
                }
                let model = WearModel {
                    map: if c % 2 == 0 {
                        WearMap::DRY
                    } else {
                        WearMap::jendel(Lubrication::ManMade)
                    },
                    hardness: DEFAULT_HARDNESS,
                };
                fs.solve(&inp, &m).unwrap();
                let (mut a, mut b) = (StripWear::<NY>::new(), StripWear::<NY>::new());
                let va = patch_wear(&*fs, &model, &mut a).unwrap();
                let vb = streamed_patch_wear(&mut st, &inp, &m, &model, &mut b).unwrap();
                assert_eq!(va.to_bits(), vb.to_bits(), "case {c}");
                // The observer sees the slipping elements row by row, strips ascending (the
                // stored field's order), with the stored field's pressure and slip velocity.
                struct Order(std::vec::Vec<(usize, u64, u64)>);
                impl ElementSink for Order {
                    fn element(&mut self, e: &ElementWear) {
                        self.0
                            .push((e.strip, e.pressure.to_bits(), e.slip_velocity.to_bits()));
                    }
                }
                let mut seen = Order(std::vec::Vec::new());
                let mut o = StripWear::<NY>::new();
                let vo = streamed_patch_wear_observed(&mut st, &inp, &m, &model, &mut o, &mut seen)
                    .unwrap();
                assert_eq!(vo.to_bits(), vb.to_bits(), "case {c}");
                let mut want = std::vec::Vec::new();
                if load > 0.0 {
                    for i in 0..NX {
                        for j in 0..NY {
                            let e = fs.element(i, j).unwrap();
                            if e.slip && e.slip_velocity > 0.0 {
                                want.push((j, e.pressure.to_bits(), e.slip_velocity.to_bits()));
                            }
                        }
                    }
                }
                if NY > 64 {
                    // per block of 64 strips: the same elements, block after block
                    seen.0.sort_unstable();
                    want.sort_unstable();
                }
                assert_eq!(seen.0, want, "case {c}: element order");
                assert_eq!(a.width.to_bits(), b.width.to_bits());
                for j in 0..NY {
                    assert_eq!(a.y[j].to_bits(), b.y[j].to_bits(), "case {c} strip {j}");
                    assert_eq!(
                        a.depth_per_passage[j].to_bits(),
                        b.depth_per_passage[j].to_bits(),
                        "case {c} strip {j}"
                    );
                }
            }
            // Errors in the order of the two calls: FASTSIM input first, then the model.
            let bad = FastsimInput {
                normal_force: -1.0,
                ..FastsimInput::from_hertz(
                    &hertz::solve(1.0, 4.0, 1e4, &m, &HertzLimits::default()).unwrap(),
                    0.0,
                    0.0,
                    0.0,
                    0.3,
                    10.0,
                )
            };
            let model = WearModel {
                map: WearMap::DRY,
                hardness: -1.0,
            };
            let mut out = StripWear::<NY>::new();
            assert_eq!(
                streamed_patch_wear(&mut st, &bad, &m, &model, &mut out),
                Err(PatchWearError::Fastsim(FastsimError::NegativeForce))
            );
            let ok = FastsimInput {
                normal_force: 1e4,
                ..bad
            };
            assert_eq!(
                streamed_patch_wear(&mut st, &ok, &m, &model, &mut out),
                Err(PatchWearError::Wear(WearError::InvalidHardness))
            );
            let mut empty = FastsimStrips::<NX, NY>::empty();
            assert_eq!(
                streamed_patch_wear(
                    &mut empty,
                    &ok,
                    &m,
                    &WearModel {
                        hardness: DEFAULT_HARDNESS,
                        ..model
                    },
                    &mut out
                ),
                Err(PatchWearError::Fastsim(FastsimError::EmptyGrid))
            );
        }
        check::<50, 50>(60);
        check::<7, 5>(200);
        // An odd number of strips (pairs and a single one), and two blocks of strips (64 + 3).
        check::<9, 61>(30);
        check::<6, 67>(30);
    }

    #[test]
    fn map_regions_and_lubrication() {
        let m = WearMap::DRY;
        let h = DEFAULT_HARDNESS;
        assert_eq!(m.coefficient(0.81 * h, 0.1, h), 350e-4);
        assert_eq!(m.coefficient(0.8 * h, 0.1, h), 4e-4);
        assert_eq!(m.coefficient(1e9, 0.2, h), 35e-4);
        assert_eq!(m.coefficient(1e9, 0.7, h), 35e-4);
        assert_eq!(m.coefficient(1e9, 0.71, h), 5e-4);
        let l = WearMap::jendel(Lubrication::ManMade);
        assert!((l.k[0] - 31.82e-4).abs() < 5e-7 && (l.k[2] - 3.18e-4).abs() < 5e-7);
        let n = WearMap::jendel(Lubrication::Natural);
        assert!((n.k[0] - 63.64e-4).abs() < 5e-7 && (n.k[3] - 0.91e-4).abs() < 5e-7);
        assert!(WearMap { v_low: 1.0, ..m }.validate().is_err());
    }

    /// Distribution volume = Σ k p s(D) ΔA / H computed element by element (public API).
    #[test]
    fn volume_conservation_and_linearity() {
        let (fs, inp) = solved(2e-3, -1e-3, 0.5);
        let model = WearModel::default();
        let mut sw = StripWear::<50>::new();
        let rate = patch_wear(&*fs, &model, &mut sw).unwrap();
        assert!(rate > 0.0);
        let d = 1000.0;
        // independent element-wise Archard volume over running distance D
        let mut archard = 0.0;
        for i in 0..50 {
            for j in 0..50 {
                let e = fs.element(i, j).unwrap();
                if e.slip {
                    let k = model
                        .map
                        .coefficient(e.pressure, e.slip_velocity, model.hardness);
                    let s_d = e.sliding_distance / e.dx * d;
                    archard += k * e.pressure * s_d * e.dx * e.dy / model.hardness;
                    assert!((e.slip_velocity - inp.speed * e.sliding_distance / e.dx).abs() < 1e-9);
                }
            }
        }
        let contact = ContactOnProfile {
            y_contact: 0.0021,
            contact_angle: 0.6,
            rolling_radius: 0.46,
            lateral: PatchLateral::TowardFlange,
        };
        let mut wd = WearDistribution::<200>::new(-0.02, 0.2e-3).unwrap();
        wd.accumulate(&sw, &contact, d).unwrap();
        assert!(
            (wd.total_volume() / archard - 1.0).abs() < 1e-9,
            "{} {}",
            wd.total_volume(),
            archard
        );
        assert!(wd.volume_outside().abs() < 1e-12 * archard);
        // depth integral over profile arc and circumference gives the volume back
        let cg = 0.6f64.cos();
        let int: f64 = wd
            .depth()
            .iter()
            .map(|z| z * 2.0 * core::f64::consts::PI * 0.46 * wd.bin_width() / cg)
            .sum();
        assert!((int / archard - 1.0).abs() < 1e-9);
        // linear in running distance
        let mut w2 = WearDistribution::<200>::new(-0.02, 0.2e-3).unwrap();
        w2.accumulate(&sw, &contact, 2.0 * d).unwrap();
        for (a, b) in wd.depth().iter().zip(w2.depth().iter()) {
            assert!((b - 2.0 * a).abs() <= 1e-12 * b.abs());
        }
        // partially outside: still conserved
        let mut w3 = WearDistribution::<10>::new(0.0, 0.2e-3).unwrap();
        w3.accumulate(&sw, &contact, d).unwrap();
        assert!(w3.volume_outside() > 0.0);
        assert!((w3.total_volume() / archard - 1.0).abs() < 1e-9);
    }

    #[test]
    fn adhesion_gives_no_wear() {
        let (fs, _) = solved(1e-8, 0.0, 0.0);
        let mut sw = StripWear::<50>::new();
        // full adhesion at this creepage
        for i in 0..50 {
            for j in 0..50 {
                assert!(!fs.element(i, j).unwrap().slip);
            }
        }
        assert_eq!(
            patch_wear(&*fs, &WearModel::default(), &mut sw).unwrap(),
            0.0
        );
        let (fs, _) = solved(0.0, 0.0, 0.0);
        assert_eq!(
            patch_wear(&*fs, &WearModel::default(), &mut sw).unwrap(),
            0.0
        );
        assert!(sw.depth_per_passage.iter().all(|d| *d == 0.0));
        let fresh = Box::new(Fastsim50::new().unwrap());
        assert_eq!(
            patch_wear(&*fresh, &WearModel::default(), &mut sw),
            Err(WearError::NotSolved)
        );
        let _ = Bound::Elliptic;
    }

    #[test]
    fn mapping_orientation() {
        let (fs, _) = solved(0.0, 0.0, 2.0); // spin: asymmetric lateral wear
        let mut sw = StripWear::<50>::new();
        patch_wear(&*fs, &WearModel::default(), &mut sw).unwrap();
        let mk = |lat| {
            let mut w = WearDistribution::<100>::new(-0.01, 0.2e-3).unwrap();
            let c = ContactOnProfile {
                y_contact: 0.0,
                contact_angle: 0.0,
                rolling_radius: 0.46,
                lateral: lat,
            };
            w.accumulate(&sw, &c, 1.0).unwrap();
            w
        };
        let f = mk(PatchLateral::TowardField);
        let g = mk(PatchLateral::TowardFlange);
        for k in 0..100 {
            let a = f.depth()[k];
            let b = g.depth()[99 - k];
            assert!((a - b).abs() <= 1e-9 * a.abs().max(1e-30), "{k}: {a} {b}");
        }
        let bad = ContactOnProfile {
            y_contact: 0.0,
            contact_angle: 2.0,
            rolling_radius: 0.46,
            lateral: PatchLateral::TowardField,
        };
        let mut w = WearDistribution::<4>::new(0.0, 1e-3).unwrap();
        assert_eq!(w.accumulate(&sw, &bad, 1.0), Err(WearError::InvalidContact));
        assert!(WearDistribution::<4>::new(0.0, 0.0).is_err());
    }
}
