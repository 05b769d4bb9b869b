//! Wear diagnostics per type curve (issue 13, item 4): `DIR/diagnostics.csv` and the
//! `diagnostics` of `run.json` (docs/results.md, "Diagnostics").
//!
//! Every wear step (complete and simplified alike: both re-detect the contacts on the current
//! profile and solve every loaded patch; a simplified step's patches carry the stored forces and
//! creepages, shifted by flange-contact tracking if it is on) observes the core's wear step
//! ([`wearstep::accumulate_curve_observed`], the numbers of the step are unchanged) and keeps,
//! per type curve and wheel, over the curve's simulated samples:
//!
//! - the worn volume per wear-map region (`k1_seizure`, `k2_mild`, `k3_severe`,
//!   `k4_mild_oxidative`, [`WearRegion`]), summed element by element (`k p |w| ΔA / H` with the
//!   map of the side's lubrication) — the shares `share_*` sum to 1;
//! - the Hertz maximum pressure `p0` of every loaded patch, separately for tread and flange
//!   contacts, weighted by the patch's normal force × sample spacing (*load-weighted*) and by its
//!   worn volume (*wear-weighted*): 50th and 95th percentiles and the maximum, in MPa and as
//!   `p0/H`;
//! - the sliding velocity `v_s` of the slipping elements, weighted by the element's normal load
//!   `p ΔA` × sample spacing (*load-weighted over the slip area*; elements in adhesion have
//!   `v_s = 0` and are not counted) and by its worn volume (*wear-weighted*): 50th and 95th
//!   percentiles and the maximum \[m/s\];
//! - the angle of attack `|yaw|` of the wheelset (the stored wheelset yaw of the MBS samples,
//!   relative to the track): mean and maximum \[mrad\];
//! - the flange-contact share: of the normal force × sample spacing of the loaded patches
//!   (`flange_force_share`), and of the loaded wheel samples with at least one flange patch
//!   (`flange_sample_share`);
//! - the wear depth per 10 000 km of running **on that curve** at the tread and at the flange:
//!   the largest circumferential-mean wear depth (normal to the profile, the core's wear
//!   distribution before the step's smoothing and scaling) in the zone, divided by the curve's
//!   simulated distance, × 10⁷ m, in mm.
//!
//! **Tread and flange** are split once, by the lateral wheel-profile position of the contact
//! point ([`FLANGE_ZONE_Y`]): flange zone `y < −26 mm` (the EN 13715 S1002 joint of the tread
//! polynomial and the flange root, 44 mm from the flange back in the profile frame fixed to the
//! running circle, conventions.md), tread `y ≥ −26 mm`. A patch is a *flange contact* if its
//! contact point lies in the flange zone; the zone wear of the depth uses the bin centres.
//!
//! Rows: one per step × curve × wheel, `wheel` = `all` (every wheel of the curve: histograms and
//! sums over the wheels, the zone depth of the **mean** over the wheels — what one profile worn by
//! all wheels gets on this curve) or `1L` … `4R`. `run.json` has the rows of step 1 (the new
//! profile) and the run's aggregate (`run`): every step's values of a curve weighted by the
//! step's running distance (volumes and histograms scaled by `L_step / L_sim` of the step and
//! summed; angle-of-attack maximum and `p0`/`v_s` maxima over the steps). A curve of weight 0 is
//! not evaluated and has no rows. A per-wheel run writes, in each wheel directory, the rows of
//! that wheel; the top level has all rows.

use std::path::Path;

use anyhow::{anyhow, Context, Result};
use serde::{Deserialize, Serialize};
use wearcore::table::records::{CurveSamples, WheelRecord};
use wearcore::wear::{ElementSink, ElementWear, Lubrication, WearDistribution, WearRegion};
use wearcore::wearstep::{
    self, Location, PatchDone, PatchSink, PatchStart, Rig, StepReport, WearStepParams, WearWork,
};

use crate::record::WHEEL_NAMES;
use crate::setup::CAPACITY;

/// The wheel-profile lateral position dividing the tread (`y ≥`) from the flange zone (`y <`)
/// \[m\] (module docs).
pub const FLANGE_ZONE_Y: f64 = -0.026;
/// Bins of the `p0/H` histograms: `[0, 4)` every 0.01 (the last bin also holds `p0/H ≥ 4`).
pub const P_BINS: usize = 400;
/// Width of a `p0/H` bin.
pub const P_BIN: f64 = 0.01;
/// Bins of the `v_s` histograms: `[0, 3)` m/s every 0.01 m/s (the last also holds `≥ 3`).
pub const V_BINS: usize = 300;
/// Width of a `v_s` bin \[m/s\].
pub const V_BIN: f64 = 0.01;

const TREAD: usize = 0;
const FLANGE: usize = 1;

/// A weighted histogram on `[0, n·width)`, the last bin open to the right.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Hist {
    width: f64,
    w: Vec<f64>,
}

impl Hist {
    fn new(n: usize, width: f64) -> Self {
        Hist {
            width,
            w: vec![0.0; n],
        }
    }
    fn add(&mut self, x: f64, weight: f64) {
        if !x.is_finite() {
            return;
        }
        let k = self.bin(x);
        self.add_at(k, weight);
    }
    /// The bin of a finite `x` (the last one holds everything beyond).
    #[inline]
    fn bin(&self, x: f64) -> usize {
        let last = self.w.len().saturating_sub(1);
        ((x.max(0.0) / self.width) as usize).min(last)
    }
    /// Adds a finite, positive `weight` to bin `k` (of [`Self::bin`]); others are ignored.
    #[inline]
    fn add_at(&mut self, k: usize, weight: f64) {
        if !(weight.is_finite() && weight > 0.0) {
            return;
        }
        if let Some(b) = self.w.get_mut(k) {
            *b += weight;
        }
    }
    fn add_scaled(&mut self, o: &Hist, s: f64) {
        for (a, b) in self.w.iter_mut().zip(&o.w) {
            *a += s * b;
        }
    }
    /// The `q`-quantile, linear within its bin; `None` for an empty histogram.
    fn quantile(&self, q: f64) -> Option<f64> {
        let total: f64 = self.w.iter().sum();
        if total <= 0.0 {
            return None;
        }
        let target = q * total;
        let mut cum = 0.0;
        for (k, &b) in self.w.iter().enumerate() {
            if b > 0.0 && cum + b >= target {
                let f = ((target - cum) / b).clamp(0.0, 1.0);
                return Some((k as f64 + f) * self.width);
            }
            cum += b;
        }
        Some(self.w.len() as f64 * self.width)
    }
}

/// What one (curve, wheel) collects over a step (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Acc {
    patches: f64,
    /// Worn volume per region over the simulated distance \[m³\].
    region: [f64; 4],
    /// The kernels' patch volumes over the simulated distance \[m³\] (the check of the split).
    volume: f64,
    /// `[zone][load, wear]` histograms of `p0/H`.
    p0: [[Hist; 2]; 2],
    p0_max: [f64; 2],
    /// `[load, wear]` histograms of `v_s`.
    vs: [Hist; 2],
    vs_max: f64,
    /// Σ N Δs per zone \[N m\].
    force: [f64; 2],
    loaded_samples: f64,
    flange_samples: f64,
    aoa_sum: f64,
    aoa_n: f64,
    aoa_max: f64,
    /// Σ over the row's wheels of the wear depth per bin \[m\], and the number of wheels.
    depth: Vec<f64>,
    wheels: f64,
    /// Simulated distance \[m\] (scaled in aggregates).
    simulated: f64,
    hardness: f64,
}

impl Acc {
    fn new() -> Self {
        let p = || Hist::new(P_BINS, P_BIN);
        let v = || Hist::new(V_BINS, V_BIN);
        Acc {
            patches: 0.0,
            region: [0.0; 4],
            volume: 0.0,
            p0: [[p(), p()], [p(), p()]],
            p0_max: [0.0; 2],
            vs: [v(), v()],
            vs_max: 0.0,
            force: [0.0; 2],
            loaded_samples: 0.0,
            flange_samples: 0.0,
            aoa_sum: 0.0,
            aoa_n: 0.0,
            aoa_max: 0.0,
            depth: Vec::new(),
            wheels: 0.0,
            simulated: 0.0,
            hardness: 0.0,
        }
    }

    /// `self += s · o` (maxima: the larger; the patch count is summed unscaled).
    fn add_scaled(&mut self, o: &Acc, s: f64) {
        self.patches += o.patches;
        for (a, b) in self.region.iter_mut().zip(&o.region) {
            *a += s * b;
        }
        self.volume += s * o.volume;
        for (za, zb) in self.p0.iter_mut().zip(&o.p0) {
            for (a, b) in za.iter_mut().zip(zb) {
                a.add_scaled(b, s);
            }
        }
        for (a, b) in self.p0_max.iter_mut().zip(&o.p0_max) {
            *a = a.max(*b);
        }
        for (a, b) in self.vs.iter_mut().zip(&o.vs) {
            a.add_scaled(b, s);
        }
        self.vs_max = self.vs_max.max(o.vs_max);
        for (a, b) in self.force.iter_mut().zip(&o.force) {
            *a += s * b;
        }
        self.loaded_samples += s * o.loaded_samples;
        self.flange_samples += s * o.flange_samples;
        self.aoa_sum += s * o.aoa_sum;
        self.aoa_n += s * o.aoa_n;
        self.aoa_max = self.aoa_max.max(o.aoa_max);
        if self.depth.len() < o.depth.len() {
            self.depth.resize(o.depth.len(), 0.0);
        }
        for (a, b) in self.depth.iter_mut().zip(&o.depth) {
            *a += s * b;
        }
        self.simulated += s * o.simulated;
        if self.hardness == 0.0 {
            self.hardness = o.hardness;
        }
    }
}

/// Identity of a curve in the rows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct CurveId {
    radius_m: Option<f64>,
    speed_kmh: f64,
    weight: f64,
    lubrication: [Lubrication; 2],
}

/// The observer of one wear step ([`PatchSink`]): an [`Acc`] per curve and wheel.
pub(super) struct StepSink {
    curves: Vec<Option<CurveId>>,
    /// `acc[curve][wheel]`.
    acc: Vec<Vec<Acc>>,
    /// Grid of the wear distributions: bin centres \[m\].
    centres: Vec<f64>,
    /// The patch being solved: curve, wheel, Δs, zone, force.
    current: Option<(usize, usize, f64, usize, f64)>,
    /// What the elements of the patch being solved add to, moved out of its [`Acc`] by
    /// `begin_patch` and put back by `end_patch` (no per-element look-up of the accumulator).
    hot: Option<Hot>,
    /// The last (curve, wheel, sample) counted as loaded / as flange.
    last_loaded: Option<(usize, usize, usize)>,
    last_flange: Option<(usize, usize, usize)>,
}

/// The element sums of the patch being solved: the region volumes and the two `v_s`
/// histograms of its [`Acc`] (moved, not copied: the same sums in the same order as adding to
/// the [`Acc`] itself), and the patch's Δs.
struct Hot {
    curve: usize,
    wheel: usize,
    ds: f64,
    region: [f64; 4],
    /// `[load, wear]` bins of `v_s` (the [`Acc`]'s `vs[0].w`, `vs[1].w`) and their width.
    load: Vec<f64>,
    wear: Vec<f64>,
    width: f64,
    /// The last bin of both (`Hist::bin`), also as a float.
    last: usize,
    last_f: f64,
    vs_max: f64,
}

impl StepSink {
    fn acc(&mut self, curve: usize, wheel: usize) -> Option<&mut Acc> {
        if self.acc.len() <= curve {
            self.acc.resize_with(curve + 1, Vec::new);
        }
        let row = self.acc.get_mut(curve)?;
        if row.len() <= wheel {
            row.resize_with(wheel + 1, Acc::new);
        }
        row.get_mut(wheel)
    }
}

impl ElementSink for StepSink {
    /// The hot path of the diagnostics (every slipping element of every patch): the sums of
    /// `Acc` (`region`, `Hist::add` on both `v_s` histograms, which have the same bins, so the
    /// bin is found once) on the patch's [`Hot`] copy, in the same order.
    #[inline]
    fn element(&mut self, e: &ElementWear) {
        let Some(h) = self.hot.as_mut() else {
            return;
        };
        let ds = h.ds;
        if let Some(r) = h.region.get_mut(e.region.index()) {
            *r += e.volume_rate * ds;
        }
        let v = e.slip_velocity;
        if !v.is_finite() {
            h.vs_max = h.vs_max.max(v);
            return;
        }
        // `v.max(0.0)` and `vs_max.max(v)` for a finite `v` (`vs_max` is never NaN): the same
        // values without `max`'s NaN handling (±0 give the same bin 0).
        if v > h.vs_max {
            h.vs_max = v;
        }
        let x = (if v > 0.0 { v } else { 0.0 }) / h.width;
        // `(x as usize).min(last)` (`Hist::bin`): the same bin for x ≥ 0 or NaN (→ 0);
        // below `last < 2³²` the narrower conversion is the same floor and cheaper.
        let k = if x < h.last_f && h.last <= u32::MAX as usize {
            x as u32 as usize
        } else {
            (x as usize).min(h.last)
        };
        let load = e.pressure * e.area * ds;
        let wear = e.volume_rate * ds;
        if let (Some(bl), Some(bw)) = (h.load.get_mut(k), h.wear.get_mut(k)) {
            // `Hist::add_at` on each: only finite, positive weights. Both are, except in a
            // step that fails (e.g. an invalid hardness): one test for the common case.
            if load > 0.0 && wear > 0.0 && load + wear < f64::INFINITY {
                *bl += load;
                *bw += wear;
            } else {
                if load.is_finite() && load > 0.0 {
                    *bl += load;
                }
                if wear.is_finite() && wear > 0.0 {
                    *bw += wear;
                }
            }
        }
    }
}

impl StepSink {
    /// Put the element sums of the patch being solved back into its [`Acc`].
    fn put_back(&mut self) {
        let Some(h) = self.hot.take() else {
            return;
        };
        if let Some(a) = self.acc.get_mut(h.curve).and_then(|r| r.get_mut(h.wheel)) {
            a.region = h.region;
            a.vs[0].w = h.load;
            a.vs[1].w = h.wear;
            a.vs_max = h.vs_max;
        }
    }
}

impl PatchSink for StepSink {
    fn sample(&mut self, at: Location, records: [&WheelRecord; 2], _distance: f64) {
        let aoa = records[0].yaw.abs();
        for k in 0..2 {
            if let Some(a) = self.acc(at.curve, at.wheel + k) {
                if aoa.is_finite() {
                    a.aoa_sum += aoa;
                    a.aoa_n += 1.0;
                    a.aoa_max = a.aoa_max.max(aoa);
                }
            }
        }
    }

    fn begin_patch(&mut self, p: &PatchStart) {
        let zone = if p.y_contact < FLANGE_ZONE_Y {
            FLANGE
        } else {
            TREAD
        };
        let key = (p.at.curve, p.at.wheel, p.at.sample);
        self.put_back();
        self.current = Some((p.at.curve, p.at.wheel, p.distance, zone, p.normal_force));
        let new_loaded = self.last_loaded != Some(key);
        let new_flange = zone == FLANGE && self.last_flange != Some(key);
        if new_flange {
            self.last_flange = Some(key);
        }
        if new_loaded {
            self.last_loaded = Some(key);
        }
        let Some(a) = self.acc(p.at.curve, p.at.wheel) else {
            return;
        };
        a.hardness = p.hardness;
        a.loaded_samples += f64::from(u8::from(new_loaded));
        a.flange_samples += f64::from(u8::from(new_flange));
        debug_assert!(a.vs[0].width == a.vs[1].width && a.vs[0].w.len() == a.vs[1].w.len());
        let last = a.vs[0].w.len().min(a.vs[1].w.len()).saturating_sub(1);
        self.hot = Some(Hot {
            curve: p.at.curve,
            wheel: p.at.wheel,
            ds: p.distance,
            region: a.region,
            load: std::mem::take(&mut a.vs[0].w),
            wear: std::mem::take(&mut a.vs[1].w),
            width: a.vs[0].width,
            last,
            last_f: last as f64,
            vs_max: a.vs_max,
        });
    }

    fn end_patch(&mut self, d: &PatchDone) {
        self.put_back();
        let Some((c, w, ds, zone, force)) = self.current.take() else {
            return;
        };
        let Some(a) = self.acc(c, w) else { return };
        let h = a.hardness;
        let p0h = d.hertz.p0 / h;
        a.patches += 1.0;
        a.volume += d.volume_rate * ds;
        if let (Some(z), Some(fz), Some(m)) = (
            a.p0.get_mut(zone),
            a.force.get_mut(zone),
            a.p0_max.get_mut(zone),
        ) {
            z[0].add(p0h, force * ds);
            z[1].add(p0h, d.volume_rate * ds);
            *fz += force * ds;
            *m = m.max(p0h);
        }
    }

    fn wheelset<const M: usize>(
        &mut self,
        curve: usize,
        wheel: usize,
        wear: &[WearDistribution<M>; 2],
        simulated: f64,
    ) {
        if self.centres.len() != M {
            self.centres = (0..M).map(|k| wear[0].bin_centre(k)).collect();
        }
        for (k, d) in wear.iter().enumerate() {
            if let Some(a) = self.acc(curve, wheel + k) {
                a.depth = d.depth().to_vec();
                a.wheels = 1.0;
                a.simulated = simulated;
            }
        }
    }
}

/// One row of `diagnostics.csv` / of `run.json`'s `diagnostics` (module docs; `None` = no data,
/// an empty CSV field / JSON null).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiagRow {
    /// Wear step (`None` in the run's aggregate).
    pub step: Option<u32>,
    /// Whether the step ran the MBS (`None` in the aggregate).
    pub mbs_run: Option<bool>,
    /// Running distance of the step (the aggregate: of the run) \[km\].
    pub step_km: f64,
    /// Type-curve index in the look-up table.
    pub curve: usize,
    /// Curve radius \[m\] (`None` on straight track; negative: curve to the right).
    pub radius_m: Option<f64>,
    /// Speed \[km/h\].
    pub speed_kmh: f64,
    /// Network weight of the curve.
    pub weight: f64,
    /// Lubrication of the left / right rail side (`Dry`, `ManMade`, `Natural`).
    pub lubrication_left: String,
    /// Lubrication of the right rail side.
    pub lubrication_right: String,
    /// `all` or the wheel (`1L` … `4R`).
    pub wheel: String,
    /// Loaded patches evaluated (the aggregate: over all steps).
    pub patches: f64,
    /// Worn volume per metre of running on the curve \[mm³/m\].
    pub wear_mm3_per_m: f64,
    /// Share of the worn volume in region `k1` (seizure, `p > 0.8 H`).
    pub share_k1_seizure: Option<f64>,
    /// Share in `k2` (mild, `v_s < 0.2 m/s`).
    pub share_k2_mild: Option<f64>,
    /// Share in `k3` (severe, `0.2 ≤ v_s ≤ 0.7 m/s`).
    pub share_k3_severe: Option<f64>,
    /// Share in `k4` (mild, oxidative, `v_s > 0.7 m/s`).
    pub share_k4_mild_oxidative: Option<f64>,
    /// Hardness `H` \[MPa\] (`p0/H` below).
    pub hardness_mpa: Option<f64>,
    /// Tread `p0`, load-weighted median \[MPa\].
    pub p0_tread_load_p50_mpa: Option<f64>,
    /// Tread `p0`, load-weighted 95th percentile \[MPa\].
    pub p0_tread_load_p95_mpa: Option<f64>,
    /// Tread `p0`, wear-weighted median \[MPa\].
    pub p0_tread_wear_p50_mpa: Option<f64>,
    /// Tread `p0`, wear-weighted 95th percentile \[MPa\].
    pub p0_tread_wear_p95_mpa: Option<f64>,
    /// Tread `p0`, maximum \[MPa\].
    pub p0_tread_max_mpa: Option<f64>,
    /// Flange `p0`, load-weighted median \[MPa\].
    pub p0_flange_load_p50_mpa: Option<f64>,
    /// Flange `p0`, load-weighted 95th percentile \[MPa\].
    pub p0_flange_load_p95_mpa: Option<f64>,
    /// Flange `p0`, wear-weighted median \[MPa\].
    pub p0_flange_wear_p50_mpa: Option<f64>,
    /// Flange `p0`, wear-weighted 95th percentile \[MPa\].
    pub p0_flange_wear_p95_mpa: Option<f64>,
    /// Flange `p0`, maximum \[MPa\].
    pub p0_flange_max_mpa: Option<f64>,
    /// The same ten as `p0/H`, same order.
    pub p0h_tread_load_p50: Option<f64>,
    /// Tread load-weighted 95th percentile of `p0/H`.
    pub p0h_tread_load_p95: Option<f64>,
    /// Tread wear-weighted median of `p0/H`.
    pub p0h_tread_wear_p50: Option<f64>,
    /// Tread wear-weighted 95th percentile of `p0/H`.
    pub p0h_tread_wear_p95: Option<f64>,
    /// Tread maximum of `p0/H`.
    pub p0h_tread_max: Option<f64>,
    /// Flange load-weighted median of `p0/H`.
    pub p0h_flange_load_p50: Option<f64>,
    /// Flange load-weighted 95th percentile of `p0/H`.
    pub p0h_flange_load_p95: Option<f64>,
    /// Flange wear-weighted median of `p0/H`.
    pub p0h_flange_wear_p50: Option<f64>,
    /// Flange wear-weighted 95th percentile of `p0/H`.
    pub p0h_flange_wear_p95: Option<f64>,
    /// Flange maximum of `p0/H`.
    pub p0h_flange_max: Option<f64>,
    /// Sliding velocity, load-weighted (slip area) median \[m/s\].
    pub vs_load_p50_mps: Option<f64>,
    /// Sliding velocity, load-weighted 95th percentile \[m/s\].
    pub vs_load_p95_mps: Option<f64>,
    /// Sliding velocity, wear-weighted median \[m/s\].
    pub vs_wear_p50_mps: Option<f64>,
    /// Sliding velocity, wear-weighted 95th percentile \[m/s\].
    pub vs_wear_p95_mps: Option<f64>,
    /// Sliding velocity, maximum \[m/s\].
    pub vs_max_mps: Option<f64>,
    /// Angle of attack `|yaw|`, mean over the samples \[mrad\].
    pub aoa_mean_mrad: Option<f64>,
    /// Angle of attack `|yaw|`, maximum \[mrad\].
    pub aoa_max_mrad: Option<f64>,
    /// Share of the patches' normal force × distance in flange contact.
    pub flange_force_share: Option<f64>,
    /// Share of the loaded wheel samples with a flange contact.
    pub flange_sample_share: Option<f64>,
    /// Largest wear depth in the tread zone per 10 000 km on this curve \[mm\].
    pub tread_mm_per_10k_km: Option<f64>,
    /// Largest wear depth in the flange zone per 10 000 km on this curve \[mm\].
    pub flange_mm_per_10k_km: Option<f64>,
}

/// The header of `diagnostics.csv` (the field names of [`DiagRow`], in order).
pub const CSV_HEADER: &str = "step,mbs_run,step_km,curve,radius_m,speed_kmh,weight,\
lubrication_left,lubrication_right,wheel,patches,wear_mm3_per_m,share_k1_seizure,share_k2_mild,\
share_k3_severe,share_k4_mild_oxidative,hardness_mpa,p0_tread_load_p50_mpa,p0_tread_load_p95_mpa,\
p0_tread_wear_p50_mpa,p0_tread_wear_p95_mpa,p0_tread_max_mpa,p0_flange_load_p50_mpa,\
p0_flange_load_p95_mpa,p0_flange_wear_p50_mpa,p0_flange_wear_p95_mpa,p0_flange_max_mpa,\
p0h_tread_load_p50,p0h_tread_load_p95,p0h_tread_wear_p50,p0h_tread_wear_p95,p0h_tread_max,\
p0h_flange_load_p50,p0h_flange_load_p95,p0h_flange_wear_p50,p0h_flange_wear_p95,p0h_flange_max,\
vs_load_p50_mps,vs_load_p95_mps,vs_wear_p50_mps,vs_wear_p95_mps,vs_max_mps,aoa_mean_mrad,\
aoa_max_mrad,flange_force_share,flange_sample_share,tread_mm_per_10k_km,flange_mm_per_10k_km";

fn ratio(a: f64, b: f64) -> Option<f64> {
    (b > 0.0 && a.is_finite()).then(|| a / b)
}

/// Largest `depth / wheels / simulated` in the zone, per 10 000 km, in mm.
fn zone_rate(a: &Acc, centres: &[f64], zone: usize) -> Option<f64> {
    if a.wheels <= 0.0 || a.simulated <= 0.0 || a.depth.is_empty() {
        return None;
    }
    let m = a
        .depth
        .iter()
        .zip(centres)
        .filter(|(_, &y)| (y < FLANGE_ZONE_Y) == (zone == FLANGE))
        .map(|(d, _)| *d)
        .fold(0.0, f64::max);
    Some(m / a.wheels / a.simulated * 1e7 * 1e3)
}

fn row(
    step: Option<(u32, bool)>,
    step_km: f64,
    curve: usize,
    id: &CurveId,
    wheel: &str,
    a: &Acc,
    centres: &[f64],
) -> DiagRow {
    let total: f64 = a.region.iter().sum();
    let share = |r: WearRegion| a.region.get(r.index()).and_then(|v| ratio(*v, total));
    let h = (a.hardness > 0.0).then_some(a.hardness);
    // (percentiles interpolated within a bin, never above the observed maximum)
    let q = |zone: usize, kind: usize, qq: f64| {
        let max = a.p0_max.get(zone).copied().unwrap_or(f64::INFINITY);
        a.p0.get(zone)
            .and_then(|z| z.get(kind))
            .and_then(|hh| hh.quantile(qq))
            .map(|v| v.min(max))
    };
    let vq = |kind: usize, qq: f64| a.vs[kind].quantile(qq).map(|v| v.min(a.vs_max));
    let pmax = |zone: usize| {
        let has =
            a.p0.get(zone)
                .is_some_and(|z| z[0].w.iter().any(|w| *w > 0.0));
        has.then(|| a.p0_max.get(zone).copied().unwrap_or(0.0))
    };
    let mpa = |x: Option<f64>| x.zip(h).map(|(v, h)| v * h * 1e-6);
    let pq = [
        q(TREAD, 0, 0.5),
        q(TREAD, 0, 0.95),
        q(TREAD, 1, 0.5),
        q(TREAD, 1, 0.95),
        pmax(TREAD),
        q(FLANGE, 0, 0.5),
        q(FLANGE, 0, 0.95),
        q(FLANGE, 1, 0.5),
        q(FLANGE, 1, 0.95),
        pmax(FLANGE),
    ];
    let has_vs = a.vs[0].w.iter().any(|w| *w > 0.0);
    let force: f64 = a.force.iter().sum();
    DiagRow {
        step: step.map(|s| s.0),
        mbs_run: step.map(|s| s.1),
        step_km,
        curve,
        radius_m: id.radius_m,
        speed_kmh: id.speed_kmh,
        weight: id.weight,
        lubrication_left: format!("{:?}", id.lubrication[0]),
        lubrication_right: format!("{:?}", id.lubrication[1]),
        wheel: wheel.to_string(),
        patches: a.patches,
        wear_mm3_per_m: ratio(a.volume, a.simulated).map_or(0.0, |v| v * 1e9),
        share_k1_seizure: share(WearRegion::Seizure),
        share_k2_mild: share(WearRegion::Mild),
        share_k3_severe: share(WearRegion::Severe),
        share_k4_mild_oxidative: share(WearRegion::MildOxidative),
        hardness_mpa: h.map(|h| h * 1e-6),
        p0_tread_load_p50_mpa: mpa(pq[0]),
        p0_tread_load_p95_mpa: mpa(pq[1]),
        p0_tread_wear_p50_mpa: mpa(pq[2]),
        p0_tread_wear_p95_mpa: mpa(pq[3]),
        p0_tread_max_mpa: mpa(pq[4]),
        p0_flange_load_p50_mpa: mpa(pq[5]),
        p0_flange_load_p95_mpa: mpa(pq[6]),
        p0_flange_wear_p50_mpa: mpa(pq[7]),
        p0_flange_wear_p95_mpa: mpa(pq[8]),
        p0_flange_max_mpa: mpa(pq[9]),
        p0h_tread_load_p50: pq[0],
        p0h_tread_load_p95: pq[1],
        p0h_tread_wear_p50: pq[2],
        p0h_tread_wear_p95: pq[3],
        p0h_tread_max: pq[4],
        p0h_flange_load_p50: pq[5],
        p0h_flange_load_p95: pq[6],
        p0h_flange_wear_p50: pq[7],
        p0h_flange_wear_p95: pq[8],
        p0h_flange_max: pq[9],
        vs_load_p50_mps: vq(0, 0.5),
        vs_load_p95_mps: vq(0, 0.95),
        vs_wear_p50_mps: vq(1, 0.5),
        vs_wear_p95_mps: vq(1, 0.95),
        vs_max_mps: has_vs.then_some(a.vs_max),
        aoa_mean_mrad: ratio(a.aoa_sum, a.aoa_n).map(|v| v * 1e3),
        aoa_max_mrad: (a.aoa_n > 0.0).then_some(a.aoa_max * 1e3),
        flange_force_share: ratio(a.force[FLANGE], force),
        flange_sample_share: ratio(a.flange_samples, a.loaded_samples),
        tread_mm_per_10k_km: zone_rate(a, centres, TREAD),
        flange_mm_per_10k_km: zone_rate(a, centres, FLANGE),
    }
}

/// The diagnostics of one wear step: per curve, the wheels' accumulations.
#[derive(Debug, Clone)]
pub struct StepDiagnostics {
    curves: Vec<Option<CurveId>>,
    acc: Vec<Vec<Acc>>,
    centres: Vec<f64>,
}

impl StepDiagnostics {
    /// Sum over the curve's wheels (the `all` row; zone depth of the wheels' mean).
    fn all(&self, curve: usize) -> Option<Acc> {
        let wheels = self.acc.get(curve)?;
        let first = wheels.first()?;
        let mut a = Acc::new();
        for w in wheels {
            a.add_scaled(w, 1.0);
            a.wheels += w.wheels;
        }
        a.simulated = first.simulated;
        Some(a)
    }

    /// The worn volume per region of curve `curve` and the kernels' total \[m³\], over all its
    /// wheels and its simulated distance (the split's check).
    pub fn region_volumes(&self, curve: usize) -> Option<([f64; 4], f64)> {
        self.all(curve).map(|a| (a.region, a.volume))
    }

    /// The rows of the step (`all` and every wheel of every evaluated curve).
    pub fn rows(&self, step: u32, mbs_run: bool, step_km: f64) -> Vec<DiagRow> {
        let mut out = Vec::new();
        for (c, id) in self.curves.iter().enumerate() {
            let (Some(id), Some(wheels), Some(all)) = (id, self.acc.get(c), self.all(c)) else {
                continue;
            };
            let s = Some((step, mbs_run));
            out.push(row(s, step_km, c, id, "all", &all, &self.centres));
            for (w, a) in wheels.iter().enumerate() {
                let name = WHEEL_NAMES.get(w).copied().unwrap_or("?");
                out.push(row(s, step_km, c, id, name, a, &self.centres));
            }
        }
        out
    }
}

/// One wear step, [`wearstep::wear_step_observed`]: the report and profiles of
/// [`wearstep::wear_step`], bit for bit, and the step's diagnostics.
pub fn wear_step_observed<S: CurveSamples, const P: usize>(
    profiles: &mut [wearcore::profile::Profile<CAPACITY>],
    wheel_map: &[usize],
    curves: &[S],
    rig: &Rig<'_, CAPACITY>,
    params: &WearStepParams,
    work: &mut WearWork<CAPACITY, { super::run::WEAR_BINS }, P>,
) -> Result<(StepReport, StepDiagnostics)> {
    let mut sink = StepSink::new();
    let report =
        wearstep::wear_step_observed(profiles, wheel_map, curves, rig, params, work, &mut sink)
            .map_err(|e| anyhow!("{}", crate::error::wear_step_message(&e)))?;
    Ok((report, sink.finish(curves)))
}

impl StepSink {
    /// An empty observer (the rail-wear step, `super::rail`, drives the core itself).
    pub(super) fn new() -> Self {
        StepSink {
            curves: Vec::new(),
            acc: Vec::new(),
            centres: Vec::new(),
            current: None,
            hot: None,
            last_loaded: None,
            last_flange: None,
        }
    }

    /// The step's diagnostics, curves named.
    pub(super) fn finish<S: CurveSamples>(mut self, curves: &[S]) -> StepDiagnostics {
        self.put_back();
        // curves of weight 0 are not evaluated and have no id
        self.curves = curves
            .iter()
            .map(|c| {
                let info = c.info();
                let key = info.key;
                let w = info.weight;
                (w > 0.0).then(|| CurveId {
                    radius_m: (key.curvature != 0.0).then(|| 1.0 / key.curvature),
                    speed_kmh: key.speed * 3.6,
                    weight: w,
                    lubrication: key.lubrication,
                })
            })
            .collect();
        StepDiagnostics {
            curves: self.curves,
            acc: self.acc,
            centres: self.centres,
        }
    }
}

/// The diagnostics of a run: every step's rows, step 1's rows and the distance-weighted
/// aggregate (module docs).
///
/// Serialised (without the rows, which `diagnostics.csv` holds) in a run's checkpoint
/// ([`super::checkpoint`]); [`Self::restore_rows`] puts the rows back on resume.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct RunDiagnostics {
    #[serde(skip)]
    rows: Vec<DiagRow>,
    first: Vec<DiagRow>,
    /// Aggregate per curve: id, per wheel.
    agg: Vec<Option<(CurveId, Vec<Acc>)>>,
    centres: Vec<f64>,
    distance: f64,
}

/// `run.json`'s `diagnostics`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunDiagnosticsJson {
    /// The definitions (module docs of the host, docs/results.md "Diagnostics").
    pub flange_zone_y_mm: f64,
    /// Rows of step 1 (the new profile).
    pub step1: Vec<DiagRow>,
    /// The run's distance-weighted aggregate (`step` and `mbs_run` null).
    pub run: Vec<DiagRow>,
}

impl RunDiagnostics {
    /// Adds a finished step of running distance `step_m` \[m\].
    pub fn push(&mut self, step: u32, mbs_run: bool, step_m: f64, d: &StepDiagnostics) {
        let rows = d.rows(step, mbs_run, step_m * 1e-3);
        if step == 1 {
            self.first = rows.clone();
        }
        self.rows.extend(rows);
        if self.centres.is_empty() {
            self.centres = d.centres.clone();
        }
        self.distance += step_m;
        if self.agg.len() < d.curves.len() {
            self.agg.resize(d.curves.len(), None);
        }
        for (c, id) in d.curves.iter().enumerate() {
            let (Some(id), Some(wheels), Some(slot)) = (id, d.acc.get(c), self.agg.get_mut(c))
            else {
                continue;
            };
            let agg = slot.get_or_insert_with(|| (*id, Vec::new()));
            if agg.1.len() < wheels.len() {
                agg.1.resize_with(wheels.len(), Acc::new);
            }
            for (a, w) in agg.1.iter_mut().zip(wheels) {
                if w.simulated > 0.0 {
                    let s = step_m / w.simulated;
                    a.add_scaled(w, s);
                    a.wheels = 1.0;
                }
            }
        }
    }

    /// The rows of the aggregate.
    fn aggregate(&self) -> Vec<DiagRow> {
        let mut out = Vec::new();
        let d = StepDiagnostics {
            curves: self.agg.iter().map(|a| a.as_ref().map(|x| x.0)).collect(),
            acc: self
                .agg
                .iter()
                .map(|a| a.as_ref().map(|x| x.1.clone()).unwrap_or_default())
                .collect(),
            centres: self.centres.clone(),
        };
        for mut r in d.rows(0, false, self.distance * 1e-3) {
            r.step = None;
            r.mbs_run = None;
            out.push(r);
        }
        out
    }

    /// `run.json`'s `diagnostics`, all rows or those of `wheel` only.
    pub fn json(&self, wheel: Option<&str>) -> RunDiagnosticsJson {
        let keep = |r: &DiagRow| wheel.is_none_or(|w| r.wheel == w);
        RunDiagnosticsJson {
            flange_zone_y_mm: FLANGE_ZONE_Y * 1e3,
            step1: self.first.iter().filter(|r| keep(r)).cloned().collect(),
            run: self.aggregate().into_iter().filter(|r| keep(r)).collect(),
        }
    }

    /// Rows recorded so far (for [`Self::write_csv`]'s `from`).
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Puts back the rows of a resumed run (read from its `diagnostics.csv`, the state
    /// itself from the checkpoint).
    pub fn restore_rows(&mut self, rows: Vec<DiagRow>) {
        self.rows = rows;
    }

    /// `true` before the first step.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Writes `DIR/diagnostics.csv`: every step's rows, or those of `wheel` only. With
    /// `from > 0` the rows `from..` are appended to the file written before (a long run does
    /// not rewrite the whole file at every step); `from = 0` writes it anew with its header.
    pub fn write_csv(&self, dir: &Path, wheel: Option<&str>, from: usize) -> Result<()> {
        let rows = self.rows.get(from..).unwrap_or(&[]);
        write_csv(
            dir,
            rows.iter().filter(|r| wheel.is_none_or(|w| r.wheel == w)),
            from > 0,
        )
    }
}

/// Writes `rows` to `DIR/diagnostics.csv` (header [`CSV_HEADER`], also when there are none),
/// or appends them to the existing file (`append`).
pub fn write_csv<'a>(
    dir: &Path,
    rows: impl Iterator<Item = &'a DiagRow>,
    append: bool,
) -> Result<()> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| anyhow!("diagnostics.csv: {e}"))?;
    let p = dir.join("diagnostics.csv");
    if append {
        return super::checkpoint::append(&p, &bytes);
    }
    let text = format!("{CSV_HEADER}\n{}", String::from_utf8(bytes)?);
    super::checkpoint::write_atomic(&p, text.as_bytes(), false)
}

/// Reads `DIR/diagnostics.csv` (errors name the file and the line).
pub fn read_csv(dir: &Path) -> Result<Vec<DiagRow>> {
    let p = dir.join("diagnostics.csv");
    let text =
        std::fs::read_to_string(&p).with_context(|| format!("{}: cannot read", p.display()))?;
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let mut rows = Vec::new();
    for (i, r) in rd.deserialize().enumerate() {
        let row: DiagRow = r.with_context(|| {
            format!(
                "{}: line {}: not a diagnostics row (header: {CSV_HEADER})",
                p.display(),
                i + 2
            )
        })?;
        rows.push(row);
    }
    Ok(rows)
}
