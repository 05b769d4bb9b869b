//! Rail wear from the wear step's contact patches (issue 16 item 1; docs/rail_wear.md).
//!
//! The rail sees the same patch as the wheel: the same pressure, the same sliding (the slip is
//! relative), so the same Archard/Jendel depth per passage through the patch, with the rail's
//! own hardness `H_r` (in the wear map's pressure border `ratio·H_r` and in `p/H_r`). What differs
//! is how often a material point passes the patch:
//! - a **wheel** point passes once per revolution: after a running distance `D` the
//!   circumferential mean depth is `D·d(y)/(2πr)` ([`crate::wear`]);
//! - a **rail** point passes each wheel once: per wheel passage a rail cross-section loses
//!   `d(y) = Σ_i k p_i s_i / H_r` at the strip's lateral position, i.e. the area
//!   `Σ_j d_j Δy` = the patch's worn volume per metre of rolling `Σ_e k p |w| ΔA / H_r` [m³/m = m²].
//!
//! A stored sample stands for `Δs` metres of the type curve; the curve's simulated length is
//! `L = n Δs`. The mean (along the curve) area a rail cross-section loses per passage of the
//! simulated vehicle is `Σ_wheelsets Σ_samples Δs·A_s / L` — every wheel of the rail's side
//! passes it once. [`RailSink`] accumulates it per rail (curve, side) on a lateral grid of the
//! rail profile, from the elements the wear step reports ([`PatchSink`]); [`RailWear`] holds it.
//! The traffic (vehicle passages per metre of the simulated vehicle's running) turns it into a
//! rate, which the caller scales to a step ([`RailWork::smooth_rate`]) and applies with
//! [`RailWork::update_rail`] (the wheel's material-removing update, with the material *below*
//! the rail's curve). [`MountedRail::init_worn`] mounts the worn rail where the new one was.
//!
//! Element volume with the rail's hardness: the step reports the wheel's element volume
//! `k_w p |w| ΔA / H_w` with `k_w = map.k(p, v_s, H_w)`; the rail's is that times
//! `(k_r / k_w)(H_w / H_r)`, `k_r = map.k(p, v_s, H_r)` (the same map: the lubrication of the
//! side). An element with `k_w = 0` (a map with a zero coefficient) has no reported volume and
//! gives the rail none either.
//!
//! Lateral mapping: the rail profile of a side is placed like the wheel of that side (both
//! with their `y` toward the field side, docs/conventions.md), so patch strip `y_p` lies at
//! `y_rail,c + σ·y_p·cos γ` on the rail profile, with the same `σ` as on the wheel
//! ([`crate::wear::PatchLateral`]) and the rail-profile contact point `y_rail,c` of the
//! mounted (as stored) rail. Strip centres `y_p = b(−1 + (j + ½)·2/NY)`, width `2b/NY`
//! (FASTSIM's strips, `b` the Hertz lateral semi-axis).

use super::observe::{PatchDone, PatchSink, PatchStart};
use super::update::{depth_at, updated_profile, Scratch};
use super::{Location, WearStepError, WearStepParams};
use crate::contact::wheelset::Side;
use crate::math;
use crate::profile::spline::{self, SmoothingWork};
use crate::profile::Profile;
use crate::table::records::WheelRecord;
use crate::wear::{ElementSink, ElementWear, WearDistribution, WearGrid, WearMap};

/// Accumulated rail wear of one rail (type curve, side) over the curve's stored samples.
#[derive(Debug, Clone, PartialEq)]
pub struct RailWear<const M: usize> {
    /// `Σ Δs · v` per bin [m³] (rail-hardness volume per metre of rolling × sample spacing).
    volume: [f64; M],
    /// `Σ Δs · v · cos γ / dy` per bin [m²] (normal depth × metres).
    depth: [f64; M],
    outside: f64,
    /// `Σ Δs · V_patch` [m³]: the patches' volumes (the conservation oracle).
    patches: f64,
    /// Simulated length `L = n Δs` of the curve \[m\] (0 until the curve's first wheelset).
    simulated: f64,
}

impl<const M: usize> Default for RailWear<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const M: usize> RailWear<M> {
    /// Nothing accumulated.
    pub const fn new() -> Self {
        Self {
            volume: [0.0; M],
            depth: [0.0; M],
            outside: 0.0,
            patches: 0.0,
            simulated: 0.0,
        }
    }

    /// Forget everything.
    pub fn clear(&mut self) {
        *self = Self::new();
    }

    /// Mean normal depth per passage of the simulated vehicle in bin `k` \[m\] (0 before
    /// anything was accumulated).
    pub fn depth_per_passage(&self, k: usize) -> f64 {
        match self.depth.get(k) {
            Some(d) if self.simulated > 0.0 => d / self.simulated,
            _ => 0.0,
        }
    }

    /// Cross-section area lost per passage of the simulated vehicle in bin `k` \[m²\]. Divided
    /// by `dy` it is an area density along `y` that a smoothing in `y` conserves; divided by the
    /// rail's surface width in the bin, `dy·√(1 + z'²)`, it is the normal depth whose area is
    /// the binned area exactly. ([`Self::depth_per_passage`] uses the patch's tangent plane,
    /// `dy / cos γ`, as the wheel's distribution does; on the rail's gauge corner the surface
    /// under a patch is much steeper than the patch plane, docs/rail_wear.md.)
    pub fn volume_per_passage(&self, k: usize) -> f64 {
        match self.volume.get(k) {
            Some(v) if self.simulated > 0.0 => v / self.simulated,
            _ => 0.0,
        }
    }

    /// Cross-section area lost per vehicle passage on the grid [m²] (bins only).
    pub fn area_per_passage(&self) -> f64 {
        if self.simulated > 0.0 {
            self.volume.iter().sum::<f64>() / self.simulated
        } else {
            0.0
        }
    }

    /// The patches' rail volume per metre of rolling, summed as the patch kernel reports it
    /// (before the binning) and per vehicle passage [m²]: the oracle of
    /// [`Self::area_per_passage`] + [`Self::outside_per_passage`].
    pub fn patch_area_per_passage(&self) -> f64 {
        if self.simulated > 0.0 {
            self.patches / self.simulated
        } else {
            0.0
        }
    }

    /// Area per passage that fell outside the grid [m²] (lost).
    pub fn outside_per_passage(&self) -> f64 {
        if self.simulated > 0.0 {
            self.outside / self.simulated
        } else {
            0.0
        }
    }

    /// Simulated length of the curve \[m\].
    pub fn simulated(&self) -> f64 {
        self.simulated
    }
}

/// The patch being solved.
#[derive(Debug, Clone, Copy)]
struct Current {
    rail: usize,
    y_rail: f64,
    cos_g: f64,
    sigma: f64,
    distance: f64,
    map: WearMap,
    hardness: f64,
}

/// Index of the rail of `curve`, `side` in the [`RailSink`]'s slice: `2·curve + side` (left 0,
/// right 1).
pub fn rail_index(curve: usize, side: Side) -> usize {
    2 * curve
        + match side {
            Side::Left => 0,
            Side::Right => 1,
        }
}

/// Observer of the wear step that accumulates the rail wear of every patch (module docs) into
/// `rails[rail_index(curve, side)]` (a rail beyond the slice is skipped and counted in
/// [`Self::missed`]). The wheel's wear is computed exactly as without it.
pub struct RailSink<'a, const M: usize, const NY: usize = 50> {
    rails: &'a mut [RailWear<M>],
    y0: f64,
    dy: f64,
    hardness: f64,
    current: Option<Current>,
    strip: [f64; NY],
    patch: f64,
    missed: u32,
}

impl<'a, const M: usize, const NY: usize> RailSink<'a, M, NY> {
    /// Rails on the grid `y0 + k·dy` (rail-profile lateral coordinate, `k = 0..M`), rail
    /// hardness `hardness` \[Pa\]. `None` for an invalid grid or hardness.
    pub fn new(rails: &'a mut [RailWear<M>], y0: f64, dy: f64, hardness: f64) -> Option<Self> {
        let ok = M > 0
            && NY > 0
            && y0.is_finite()
            && dy.is_finite()
            && dy > 0.0
            && hardness.is_finite()
            && hardness > 0.0;
        ok.then_some(Self {
            rails,
            y0,
            dy,
            hardness,
            current: None,
            strip: [0.0; NY],
            patch: 0.0,
            missed: 0,
        })
    }

    /// Patches whose rail was not in the slice.
    pub fn missed(&self) -> u32 {
        self.missed
    }

    fn deposit(&mut self, rail: usize, lo: f64, hi: f64, v: f64, cos_g: f64) {
        let Some(r) = self.rails.get_mut(rail) else {
            return;
        };
        let len = hi - lo;
        let depth_factor = cos_g / self.dy;
        let mut placed = 0.0;
        if len > 0.0 {
            let u_lo = (lo - self.y0) / self.dy;
            let u_hi = (hi - self.y0) / self.dy;
            let k_lo = math::floor(u_lo).max(0.0);
            let k_hi = math::floor(u_hi).min(M as f64 - 1.0);
            if k_lo <= k_hi {
                for k in (k_lo as usize)..=(k_hi as usize) {
                    let b_lo = self.y0 + k as f64 * self.dy;
                    let ov = hi.min(b_lo + self.dy) - lo.max(b_lo);
                    if ov > 0.0 {
                        let dv = v * (ov / len);
                        if let (Some(vb), Some(db)) = (r.volume.get_mut(k), r.depth.get_mut(k)) {
                            *vb += dv;
                            *db += dv * depth_factor;
                            placed += dv;
                        }
                    }
                }
            }
        } else {
            let u = math::floor((lo - self.y0) / self.dy);
            if u >= 0.0 && u < M as f64 {
                let k = u as usize;
                if let (Some(vb), Some(db)) = (r.volume.get_mut(k), r.depth.get_mut(k)) {
                    *vb += v;
                    *db += v * depth_factor;
                    placed = v;
                }
            }
        }
        r.outside += v - placed;
    }
}

impl<const M: usize, const NY: usize> ElementSink for RailSink<'_, M, NY> {
    fn element(&mut self, e: &ElementWear) {
        let Some(c) = self.current else {
            return;
        };
        let kw = c.map.coefficient(e.pressure, e.slip_velocity, c.hardness);
        let kr = c
            .map
            .coefficient(e.pressure, e.slip_velocity, self.hardness);
        if kw.is_nan() || kw <= 0.0 {
            return;
        }
        let v = e.volume_rate * (kr / kw) * (c.hardness / self.hardness);
        if let Some(s) = self.strip.get_mut(e.strip) {
            *s += v;
            self.patch += v;
        }
    }
}

impl<const M: usize, const NY: usize> PatchSink for RailSink<'_, M, NY> {
    fn sample(&mut self, _at: Location, _records: [&WheelRecord; 2], _distance: f64) {}

    fn begin_patch(&mut self, p: &PatchStart) {
        let rail = rail_index(p.at.curve, p.side);
        if rail >= self.rails.len() {
            self.missed += 1;
            self.current = None;
            return;
        }
        self.strip = [0.0; NY];
        self.patch = 0.0;
        self.current = Some(Current {
            rail,
            y_rail: p.y_rail,
            cos_g: math::cos(p.contact_angle),
            sigma: match p.side {
                Side::Left => 1.0,
                Side::Right => -1.0,
            },
            distance: p.distance,
            map: p.map,
            hardness: p.hardness,
        });
    }

    fn end_patch(&mut self, done: &PatchDone) {
        let Some(c) = self.current.take() else {
            return;
        };
        let b = done.hertz.b;
        let width = 2.0 * b / NY as f64;
        let half = 0.5 * width * c.cos_g;
        let strips = self.strip;
        for (j, s) in strips.iter().enumerate() {
            let v = c.distance * s;
            if v == 0.0 {
                continue;
            }
            let yp = b * (-1.0 + (j as f64 + 0.5) * 2.0 / NY as f64);
            let yc = c.y_rail + c.sigma * yp * c.cos_g;
            self.deposit(c.rail, yc - half, yc + half, v, c.cos_g);
        }
        if let Some(r) = self.rails.get_mut(c.rail) {
            r.patches += c.distance * self.patch;
        }
    }

    fn wheelset<const W: usize>(
        &mut self,
        curve: usize,
        _wheel: usize,
        _wear: &[WearDistribution<W>; 2],
        simulated: f64,
    ) {
        for side in Side::BOTH {
            if let Some(r) = self.rails.get_mut(rail_index(curve, side)) {
                r.simulated = simulated;
            }
        }
    }
}

/// Two observers of one wear step: every call goes to `0`, then to `1`.
pub struct BothSinks<'a, A, B>(pub &'a mut A, pub &'a mut B);

impl<A: ElementSink, B: ElementSink> ElementSink for BothSinks<'_, A, B> {
    fn element(&mut self, e: &ElementWear) {
        self.0.element(e);
        self.1.element(e);
    }
}

impl<A: PatchSink, B: PatchSink> PatchSink for BothSinks<'_, A, B> {
    fn sample(&mut self, at: Location, records: [&WheelRecord; 2], distance: f64) {
        self.0.sample(at, records, distance);
        self.1.sample(at, records, distance);
    }
    fn begin_patch(&mut self, patch: &PatchStart) {
        self.0.begin_patch(patch);
        self.1.begin_patch(patch);
    }
    fn end_patch(&mut self, patch: &PatchDone) {
        self.0.end_patch(patch);
        self.1.end_patch(patch);
    }
    fn wheelset<const W: usize>(
        &mut self,
        curve: usize,
        wheel: usize,
        wear: &[WearDistribution<W>; 2],
        simulated: f64,
    ) {
        self.0.wheelset(curve, wheel, wear, simulated);
        self.1.wheelset(curve, wheel, wear, simulated);
    }
}

/// Workspace of the rail smoothing and update (`N` profile points, `M` bins, `N ≥ M`). Box it on
/// the host (≈ `8·(6N + 2M)` bytes plus a profile and the smoothing scratch).
pub struct RailWork<const N: usize, const M: usize> {
    x: [f64; M],
    sm_m: [f64; M],
    smooth: SmoothingWork<N>,
    py: [f64; N],
    pz: [f64; N],
    fz: [f64; N],
    fm: [f64; N],
    prof: Profile<N>,
    flipped: Profile<N>,
    scaled: [f64; M],
    /// The uniform wear grid (`WearGrid::EMPTY` until [`Self::init`]).
    grid: WearGrid,
}

impl<const N: usize, const M: usize> RailWork<N, M> {
    /// An all-zero workspace without a grid (`const`: box it or make it a `static` without a
    /// large temporary); [`Self::init`] it before use.
    pub const fn empty() -> Self {
        Self {
            x: [0.0; M],
            sm_m: [0.0; M],
            smooth: SmoothingWork::new(),
            py: [0.0; N],
            pz: [0.0; N],
            fz: [0.0; N],
            fm: [0.0; N],
            prof: Profile::empty(crate::profile::ProfileKind::Rail),
            flipped: Profile::empty(crate::profile::ProfileKind::Rail),
            scaled: [0.0; M],
            grid: WearGrid::EMPTY,
        }
    }

    /// In place: the grid `y0 + k·dy`, `k = 0..M`. Needs `4 ≤ M ≤ N`.
    pub fn init(&mut self, y0: f64, dy: f64) -> Result<(), WearStepError> {
        if M < 4 || M > N || !(y0.is_finite() && dy.is_finite() && dy > 0.0) {
            return Err(WearStepError::InvalidGrid);
        }
        let grid = WearGrid::uniform(y0, dy, M).ok_or(WearStepError::InvalidGrid)?;
        for (k, v) in self.x.iter_mut().enumerate() {
            *v = grid.centre(k);
        }
        self.grid = grid;
        Ok(())
    }

    /// The grid `(y0, dy)`.
    pub fn grid(&self) -> (f64, f64) {
        (self.grid.start(), self.dy())
    }

    /// The bin width (0 before [`Self::init`]).
    fn dy(&self) -> f64 {
        self.grid.width(0)
    }

    /// The rail's wear rate `out` (normal depth per metre of the simulated vehicle's running,
    /// per bin \[m/m\]) from the accumulated wear `acc` and `passages` (equivalent vehicle
    /// passages per metre of running), on the rail profile `rail`; returns its largest value:
    /// 1. the area density along `y`, `a_k = V_k · passages / dy` (`V_k` =
    ///    [`RailWear::volume_per_passage`]);
    /// 2. smoothed by the Reinsch spline of cut-off wavelength `wavelength` (0: none), negative
    ///    ringing clamped to 0, bins off the rail (`rail.slope` undefined) emptied, re-scaled to
    ///    the unsmoothed `Σ a_k` (the smoother spreads a gauge-corner peak beyond the end of a
    ///    rail whose gauge side ends 1 mm further, and its clamped ringing adds area);
    /// 3. the normal depth on the rail's surface width `d_k = a_k / √(1 + z'(y_k)²)`, so that
    ///    `Σ d_k dy √(1 + z'²)` is the wear's area.
    pub fn rate(
        &mut self,
        acc: &RailWear<M>,
        passages: f64,
        rail: &Profile<N>,
        wavelength: f64,
        out: &mut [f64; M],
    ) -> Result<f64, WearStepError> {
        if !(passages.is_finite() && passages >= 0.0) {
            return Err(WearStepError::InvalidGrid);
        }
        // the raw density in `fz` (N ≥ M), the smoothed one in `out`
        let dy = self.dy();
        let raw = self.fz.get_mut(..M).ok_or(WearStepError::InvalidGrid)?;
        for (k, v) in raw.iter_mut().enumerate() {
            *v = acc.volume_per_passage(k) * passages / dy;
        }
        let raw = self.fz.get(..M).ok_or(WearStepError::InvalidGrid)?;
        if wavelength > 0.0 {
            let lambda = spline::lambda_for_wavelength(wavelength);
            spline::smoothing_spline(&self.x, raw, lambda, out, &mut self.sm_m, &mut self.smooth)
                .map_err(|_| WearStepError::InvalidGrid)?;
        } else {
            out.copy_from_slice(raw);
        }
        let mut a1 = 0.0;
        for (v, y) in out.iter_mut().zip(self.x.iter()) {
            if !v.is_finite() {
                return Err(WearStepError::NoWear);
            }
            if rail.slope(*y).is_none() {
                *v = 0.0;
            }
            *v = v.max(0.0);
            a1 += *v;
        }
        let a0: f64 = raw.iter().sum();
        let scale = if a1 > 0.0 { a0 / a1 } else { 0.0 };
        let mut top = 0.0f64;
        for (v, y) in out.iter_mut().zip(self.x.iter()) {
            *v = rail
                .slope(*y)
                .map_or(0.0, |s| *v * scale / math::sqrt(1.0 + s * s));
            top = top.max(*v);
        }
        Ok(top)
    }

    /// The rail `rail` (mounted frame, material **below** the curve) worn by the normal depth
    /// `depth` on this workspace's grid: the wheel's update ([`WearStepParams::profile_smoothing`]
    /// of the depth along the arc, area conserving; move along the inward normal; fold check;
    /// resampled with `profile_step` over the old range, never outside the old rail) applied to
    /// the rail mirrored in `z` (`z → −z` puts the material above the curve, as on a wheel),
    /// mirrored back. With `arc_step > 0` the worn rail is then re-knotted every `arc_step`
    /// along its arc ([`Self::reknot`]): without, the knots move with the wear — on a gauge face
    /// (slope 8) knots 0.1 mm apart whose depths differ by 0.1 mm end up 0.001 mm apart, and
    /// spread to 0.3 mm elsewhere (the thesis set's measured high rail, docs/rail_wear.md).
    /// `index` labels errors.
    pub fn update_rail(
        &mut self,
        index: usize,
        rail: &Profile<N>,
        depth: &[f64; M],
        params: &WearStepParams,
        arc_step: f64,
    ) -> Result<&Profile<N>, WearStepError> {
        params.validate()?;
        let bad = |error| WearStepError::InvalidProfile {
            profile: index,
            error,
        };
        let n = rail.len().min(N);
        for ((y, z), (oy, oz)) in rail
            .y()
            .iter()
            .zip(rail.z().iter())
            .zip(self.py.iter_mut().zip(self.pz.iter_mut()))
        {
            *oy = *y;
            *oz = -*z;
        }
        {
            let (py, pz) = (
                self.py.get(..n).unwrap_or(&[]),
                self.pz.get(..n).unwrap_or(&[]),
            );
            self.flipped
                .fill_from_slices(rail.kind(), py, pz)
                .map_err(bad)?;
        }
        if self.grid.bins() != M {
            return Err(WearStepError::InvalidGrid); // not initialised
        }
        let grid = self.grid;
        let dy = self.dy();
        // The area the update removes is `∫ d ds` on the knots (linear interpolation of the
        // bins, chords); the wear's is `Σ d_k dy √(1 + z'(y_k)²)` on the bins. Where the slope
        // changes by 10 within a bin (a new R13 gauge corner running into the 1:20 face) the two
        // quadratures differ by up to 1.1 %: the depth is re-scaled so that the update removes
        // the wear's area (the profile smoothing then conserves it).
        let mut bins = 0.0;
        for (d, x) in depth.iter().zip(self.x.iter()) {
            if *d > 0.0 {
                if let Some(s) = rail.slope(*x) {
                    bins += d * dy * math::sqrt(1.0 + s * s);
                }
            }
        }
        let mut knots = 0.0;
        let mut last: Option<(f64, f64, f64)> = None;
        for (&y, &z) in rail.y().iter().zip(rail.z().iter()) {
            let d = depth_at(depth, &grid, y);
            if let Some((y0, z0, d0)) = last {
                let (a, b) = (y - y0, z - z0);
                knots += 0.5 * (d + d0) * math::sqrt(a * a + b * b);
            }
            last = Some((y, z, d));
        }
        let scale = if bins > 0.0 && knots > 0.0 {
            bins / knots
        } else {
            1.0
        };
        for (o, d) in self.scaled.iter_mut().zip(depth.iter()) {
            *o = d * scale;
        }
        let top = self.scaled.iter().fold(0.0f64, |a, b| a.max(*b));
        let mut scratch = Scratch {
            py: &mut self.py,
            pz: &mut self.pz,
            fz: &mut self.fz,
            fm: &mut self.fm,
            prof: &mut self.prof,
            smooth: &mut self.smooth,
        };
        updated_profile(
            index,
            &self.flipped,
            &self.scaled,
            &grid,
            params,
            top,
            &mut scratch,
        )?;
        let m = self.prof.len().min(N);
        for ((y, z), (oy, oz)) in self
            .prof
            .y()
            .iter()
            .zip(self.prof.z().iter())
            .zip(self.py.iter_mut().zip(self.pz.iter_mut()))
        {
            *oy = *y;
            *oz = -*z;
        }
        let (py, pz) = (
            self.py.get(..m).unwrap_or(&[]),
            self.pz.get(..m).unwrap_or(&[]),
        );
        self.prof
            .fill_from_slices(rail.kind(), py, pz)
            .map_err(bad)?;
        if arc_step > 0.0 {
            self.reknot_prof(index, arc_step, Some(rail))?;
        }
        Ok(&self.prof)
    }

    /// `rail` with its knots every `arc_step` along the arc (chords of its knots; both ends
    /// kept, heights on its spline): [`Self::update_rail`]'s re-knotting, for a new rail.
    pub fn reknot(
        &mut self,
        rail: &Profile<N>,
        arc_step: f64,
    ) -> Result<&Profile<N>, WearStepError> {
        self.prof.copy_from(rail);
        self.reknot_prof(0, arc_step, None)?;
        Ok(&self.prof)
    }

    /// Re-knots `self.prof` every `step` along its arc (module docs of [`Self::update_rail`]);
    /// with `below`, every new height is clamped to `≤` that rail's there (the spline between
    /// moved knots can rise above the old rail by a hair at a sharp corner, e.g. the new
    /// UIC60's flank–R13 junction; the update never adds material).
    fn reknot_prof(
        &mut self,
        index: usize,
        step: f64,
        below: Option<&Profile<N>>,
    ) -> Result<(), WearStepError> {
        let bad = |error| WearStepError::InvalidProfile {
            profile: index,
            error,
        };
        if !(step.is_finite() && step > 0.0) {
            return Err(bad(crate::profile::ProfileError::InvalidArgument));
        }
        let prof = &self.prof;
        let (ys, zs) = (prof.y(), prof.z());
        // arc (chords) at the knots into `fm`
        let mut arc = 0.0;
        let mut last: Option<(f64, f64)> = None;
        for ((&y, &z), o) in ys.iter().zip(zs.iter()).zip(self.fm.iter_mut()) {
            if let Some((y0, z0)) = last {
                let (a, b) = (y - y0, z - z0);
                arc += math::sqrt(a * a + b * b);
            }
            last = Some((y, z));
            *o = arc;
        }
        let whole = math::floor(arc / step);
        let count = whole as usize + 2;
        if arc.is_nan() || arc <= 0.0 || count > N {
            return Err(bad(crate::profile::ProfileError::Capacity {
                capacity: N,
                needed: count,
            }));
        }
        // targets k·step (k = 0 … whole) and the end; the last interior target is dropped if
        // it lies within step/4 of the end (no near-duplicate knot)
        let mut out = 0usize;
        let mut seg = 0usize;
        let n = ys.len();
        for k in 0..count {
            let s = if k + 1 == count { arc } else { k as f64 * step };
            if k + 1 < count && k > 0 && arc - s < 0.25 * step {
                continue;
            }
            while seg + 2 < n && self.fm.get(seg + 1).is_some_and(|v| *v < s) {
                seg += 1;
            }
            let (Some(&s0), Some(&s1), Some(&y0), Some(&y1)) = (
                self.fm.get(seg),
                self.fm.get(seg + 1),
                ys.get(seg),
                ys.get(seg + 1),
            ) else {
                return Err(bad(crate::profile::ProfileError::OutOfRange));
            };
            let t = if s1 > s0 {
                math::clamp((s - s0) / (s1 - s0), 0.0, 1.0)
            } else {
                0.0
            };
            let y = if k == 0 {
                y0
            } else if k + 1 == count {
                prof.y_max()
            } else {
                y0 + t * (y1 - y0)
            };
            let z = if k == 0 {
                zs.first().copied().unwrap_or(0.0)
            } else if k + 1 == count {
                zs.last().copied().unwrap_or(0.0)
            } else {
                prof.value_on(seg, y)
                    .ok_or(bad(crate::profile::ProfileError::OutOfRange))?
            };
            let z = match below.and_then(|b| b.height(y)) {
                Some(zb) => z.min(zb),
                None => z,
            };
            let (Some(oy), Some(oz)) = (self.py.get_mut(out), self.pz.get_mut(out)) else {
                return Err(bad(crate::profile::ProfileError::OutOfRange));
            };
            *oy = y;
            *oz = z;
            out += 1;
        }
        let kind = prof.kind();
        let (py, pz) = (
            self.py.get(..out).unwrap_or(&[]),
            self.pz.get(..out).unwrap_or(&[]),
        );
        self.prof.fill_from_slices(kind, py, pz).map_err(bad)
    }
}

/// Cross-section area between the rail `old` and the worn `new` (mounted frame) \[m²\]: the
/// area of the polygon `old` forward, `new` backward (shoelace; `new` = the moved knots,
/// nowhere above `old` for a removal-only update). Exact for the two polylines, and it needs
/// no height of one profile at the other's `y` (on the rail's 1:20 gauge face a height
/// difference at fixed `y` is 20 times the normal one, and a spline's error with it).
pub fn removed_area<const N: usize>(old: &Profile<N>, new: &Profile<N>) -> f64 {
    let mut twice = 0.0;
    let mut first: Option<(f64, f64)> = None;
    let mut last: Option<(f64, f64)> = None;
    let forward = old.y().iter().zip(old.z().iter());
    let backward = new.y().iter().zip(new.z().iter()).rev();
    for (&y, &z) in forward.chain(backward) {
        if let Some((y0, z0)) = last {
            twice += y0 * z - y * z0;
        } else {
            first = Some((y, z));
        }
        last = Some((y, z));
    }
    if let (Some((y0, z0)), Some((y1, z1))) = (last, first) {
        twice += y0 * z1 - y1 * z0;
    }
    // old runs left to right on top, new back below it: the loop is clockwise
    -0.5 * twice
}

#[cfg(test)]
#[path = "rail_tests.rs"]
mod tests;
