//! Rail wear in the wear loop (issue 16 item 1; docs/rail_wear.md): the set's `[rail_wear]`
//! section, the worn rails per type-curve case and side, the wear step that wears the wheels,
//! the rails or both, and the rail outputs.
//!
//! Per step (mode `rail` or `both`; mode `wheel` does not use this module and is the wear loop
//! of before, bit for bit):
//! 1. the core's wear step is accumulated curve by curve on **that curve's worn rails**
//!    ([`wearstep::accumulate_curve_on_rails`]; the look-up table's rail indices only say which
//!    new rail a curve's copies started from), observed by the diagnostics and by the rail sink
//!    ([`wearstep::rail::RailSink`]: the rail-hardness wear of every patch on the rail profile);
//! 2. the rail rate per metre of the simulated vehicle's running: the depth per passage of the
//!    simulated vehicle times the equivalent passages per metre of its running (traffic);
//!    smoothed like the wheel's rate; `L_rail = max_depth / max rate`;
//! 3. the step distance is `min(L_wheel, L_rail, distance cap)` (mode `rail`: `L_rail` and the
//!    cap): the wheels are updated by the core with that cap (mode `rail`: not updated), the
//!    rails by [`wearstep::rail::RailWork::update_rail`] and mounted where the new rails were
//!    ([`wearcore::contact::MountedRail::init_worn`]).

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;
use std::str::FromStr;

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};
use wearcore::error::chain;
use wearcore::profile::ProfileKind;
use wearcore::table::records::CurveSamples;
use wearcore::wearstep::rail::{removed_area, BothSinks, RailSink, RailWear, RailWork};
use wearcore::wearstep::{self, Rig, StepReport, WearStepParams, WearWork, MAX_PROFILES};

use super::checkpoint::{write_atomic, write_atomic_with, Knots};
use super::diagnostics::{StepDiagnostics, StepSink};
use super::run::{WEAR_BINS, WEAR_DY, WEAR_Y0};
use crate::chart::{Chart, Plotter, Series};
use crate::formats;
use crate::setup::{self, CliProfile, CliRail, CAPACITY};
use crate::simset::{non_negative, positive, SimSet, Smoothing, StepLimits};
use crate::toml_read::Doc;

/// What wears (`[rail_wear] mode`, `wearcore-cli run --rail-wear`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RailMode {
    /// The wheels only, on new rails (the default; the wear loop of before).
    #[default]
    Wheel,
    /// The rails only; the wheel profiles stay new.
    Rail,
    /// Wheels and rails.
    Both,
}

impl RailMode {
    /// The wheels wear.
    pub fn wears_wheel(self) -> bool {
        matches!(self, RailMode::Wheel | RailMode::Both)
    }
    /// The rails wear.
    pub fn wears_rail(self) -> bool {
        matches!(self, RailMode::Rail | RailMode::Both)
    }
}

impl FromStr for RailMode {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "wheel" => Ok(RailMode::Wheel),
            "rail" => Ok(RailMode::Rail),
            "both" => Ok(RailMode::Both),
            _ => bail!("rail wear mode '{s}': expected \"wheel\", \"rail\" or \"both\""),
        }
    }
}

impl fmt::Display for RailMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            RailMode::Wheel => "wheel",
            RailMode::Rail => "rail",
            RailMode::Both => "both",
        })
    }
}

/// Default rail hardness \[Pa\]: 260 HBW, the lower bound of grade R260 (EN 13674-1: 260–300
/// HBW; docs/sources.md), with 1 HB = 9.807 MPa.
pub const DEFAULT_RAIL_HARDNESS: f64 = 260.0 * 9.807e6;
/// Default traffic per type curve \[MGT per year\] — our choice (a busy mixed line carries
/// 20–50 MGT/year; docs/rail_wear.md).
pub const DEFAULT_TRAFFIC_MGT: f64 = 25.0;
/// Default yearly running distance of the simulated vehicle \[km\] — our choice (docs/rail_wear.md).
pub const DEFAULT_VEHICLE_KM_PER_YEAR: f64 = 200_000.0;
/// Gauge-corner zone of the measures: rail-profile `y` below the new rail's gauge point + this
/// \[m\] — our choice (the R13 corner and the R80 shoulder start within ≈ 13–15 mm of the gauge
/// point of UIC60); the rest of the head is the head zone.
pub const GAUGE_ZONE: f64 = 15e-3;
/// Knot spacing of a worn rail along its arc \[m\] — our choice: the generated UIC60's 0.1 mm.
/// The worn copies start as the new rail re-knotted every 0.1 mm along its arc and are
/// re-knotted so after every update (`RailWork::update_rail`): the moved knots bunch on a worn
/// gauge face (0.0008 mm apart) and spread elsewhere; a uniform grid in `y` (the wheel's)
/// leaves 0.8 mm of arc between knots on a slope-8 face and turns the normal move into a
/// height change 8 times larger at fixed `y`.
pub const RAIL_RESAMPLE_STEP: f64 = 0.1e-3;

/// `[rail_wear]` of a simulation set (docs/simsets.md).
#[derive(Debug, Clone, PartialEq)]
pub struct RailWearSpec {
    /// What wears.
    pub mode: RailMode,
    /// Rail hardness \[Pa\].
    pub hardness: f64,
    /// Traffic per type curve \[MGT/year\], in curve order.
    pub traffic_mgt: Vec<f64>,
    /// Wear per gross tonne of the other traffic relative to the simulated vehicle's (1: every
    /// vehicle wears the rail like the simulated one).
    pub traffic_factor: f64,
    /// Yearly running distance of the simulated vehicle \[m\].
    pub vehicle_distance_per_year: f64,
    /// Mass of the simulated vehicle \[kg\] (`None`: from the vehicle file).
    pub vehicle_mass: Option<f64>,
    /// Largest rail depth per step \[m\].
    pub max_depth: f64,
    /// Smoothing of the rail's wear rate and of the worn rail \[m\].
    pub smoothing: Smoothing,
}

/// The file form of `[rail_wear]`.
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRailWear {
    mode: Option<String>,
    hardness_gpa: Option<f64>,
    traffic_mgt: Option<f64>,
    #[serde(default)]
    traffic_mgt_by_curve: BTreeMap<String, f64>,
    traffic_factor: Option<f64>,
    vehicle_km_per_year: Option<f64>,
    vehicle_mass_t: Option<f64>,
    max_depth_mm: Option<f64>,
    wear_smoothing_mm: Option<f64>,
    profile_smoothing_mm: Option<f64>,
}

/// Validates `[rail_wear]` (absent: mode `wheel` with the defaults); `curves` are the set's
/// curve names in order.
pub(crate) fn rail_wear_spec(
    raw: Option<&RawRailWear>,
    step: &StepLimits,
    smoothing: &Smoothing,
    curves: &[String],
    doc: &Doc,
) -> Result<RailWearSpec> {
    let d = RawRailWear::default();
    let r = raw.unwrap_or(&d);
    let at = |k: &str| doc.at(&format!("rail_wear.{k}"));
    let mode = match &r.mode {
        Some(m) => m.parse().with_context(|| at("mode"))?,
        None => RailMode::Wheel,
    };
    let base = non_negative(
        r.traffic_mgt.unwrap_or(DEFAULT_TRAFFIC_MGT),
        &at("traffic_mgt"),
    )?;
    for name in r.traffic_mgt_by_curve.keys() {
        if !curves.contains(name) {
            bail!(
                "{}: no curve named '{name}' (curves: {})",
                at("traffic_mgt_by_curve"),
                curves.join(", ")
            );
        }
    }
    let traffic_mgt = curves
        .iter()
        .map(|c| {
            let v = r.traffic_mgt_by_curve.get(c).copied().unwrap_or(base);
            non_negative(v, &at(&format!("traffic_mgt_by_curve.{c}")))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(RailWearSpec {
        mode,
        hardness: positive(
            r.hardness_gpa.unwrap_or(DEFAULT_RAIL_HARDNESS * 1e-9),
            &at("hardness_gpa"),
        )? * 1e9,
        traffic_mgt,
        traffic_factor: non_negative(r.traffic_factor.unwrap_or(1.0), &at("traffic_factor"))?,
        vehicle_distance_per_year: positive(
            r.vehicle_km_per_year.unwrap_or(DEFAULT_VEHICLE_KM_PER_YEAR),
            &at("vehicle_km_per_year"),
        )? * 1e3,
        vehicle_mass: r
            .vehicle_mass_t
            .map(|t| positive(t, &at("vehicle_mass_t")).map(|t| t * 1e3))
            .transpose()?,
        max_depth: positive(
            r.max_depth_mm.unwrap_or(step.max_depth * 1e3),
            &at("max_depth_mm"),
        )? * 1e-3,
        smoothing: Smoothing {
            wear: non_negative(
                r.wear_smoothing_mm.unwrap_or(smoothing.wear * 1e3),
                &at("wear_smoothing_mm"),
            )? * 1e-3,
            profile: non_negative(
                r.profile_smoothing_mm.unwrap_or(smoothing.profile * 1e3),
                &at("profile_smoothing_mm"),
            )? * 1e-3,
        },
    })
}

/// Side names of a rail (`left`/`right`, as the curve key orders them).
const SIDES: [&str; 2] = ["left", "right"];

/// Measures of one rail after a step (`rails.csv`, `run.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RailRow {
    /// Wear step.
    pub step: u32,
    /// Running distance of the simulated vehicle at the end of the step \[km\].
    pub distance_km: f64,
    /// Rail: `<case>-<left|right>`.
    pub rail: String,
    /// `high`, `low` or `straight`.
    pub role: String,
    /// Largest accumulated normal depth \[mm\].
    pub max_depth_mm: f64,
    /// Area between the new and the worn rail \[mm²\].
    pub removed_area_mm2: f64,
    /// Accumulated worn area in the gauge-corner zone (y < gauge point + 15 mm) \[mm²\].
    pub gauge_corner_area_mm2: f64,
    /// Accumulated worn area on the rest of the head \[mm²\].
    pub head_area_mm2: f64,
    /// Height loss at the new rail's top-of-rail point \[mm\].
    pub vertical_wear_mm: f64,
    /// Gauge-face loss 14 mm below the new top of rail (lateral, toward the field side) \[mm\].
    pub gauge_face_wear_mm: f64,
    /// Largest depth of this step \[mm\].
    pub step_depth_mm: f64,
    /// The step's distance was the rails' (`max_depth_mm` on the deepest rail), not the wheel's
    /// or the cap.
    pub step_limited_by_rail: bool,
    /// Wheelset samples of the step (all curves) whose contact iteration did not converge on
    /// the worn pair: no wear from them (docs/rail_wear.md).
    #[serde(default)]
    pub step_unsolved_samples: u32,
    /// Area this step removed from the profile \[mm²\].
    pub step_removed_mm2: f64,
    /// The rail's share of the patches' wear over the step (`L · passages/m · Σ patch volume
    /// per passage`, before binning and smoothing) \[mm²\]: the conservation oracle of
    /// `step_removed_mm2`.
    pub step_oracle_mm2: f64,
}

/// What a checkpoint keeps of the rails.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RailCheckpoint {
    /// Worn rail profiles, `2·case + side`.
    pub profiles: Vec<Knots>,
    /// Accumulated normal depth on the grid, `2·case + side` \[m\].
    pub accumulated: Vec<Vec<f64>>,
    /// The rows so far.
    pub rows: Vec<RailRow>,
}

/// The rails of a run (module docs).
pub struct RailRun {
    /// The set's `[rail_wear]`.
    pub spec: RailWearSpec,
    /// Equivalent passages of the simulated vehicle per metre of its running, per case.
    passages_per_m: Vec<f64>,
    names: Vec<String>,
    roles: Vec<[&'static str; 2]>,
    /// New rails as mounted (the placement of the worn ones), `2·case + side`.
    new: Vec<Box<CliRail>>,
    /// The new rails resampled (the worn copies' start), `2·case + side`.
    initial: Vec<Box<CliProfile>>,
    worn: Vec<Box<CliProfile>>,
    mounted: Vec<Box<CliRail>>,
    acc: Vec<RailWear<WEAR_BINS>>,
    work: Box<RailWork<CAPACITY, WEAR_BINS>>,
    rates: Vec<Vec<f64>>,
    accumulated: Vec<Vec<f64>>,
    rows: Vec<RailRow>,
    /// The last step's per-rail (depth, removed, oracle) \[m, m², m²\].
    last: Vec<(f64, f64, f64)>,
    /// The last step's distance \[m\].
    last_distance: f64,
    /// The last step's distance was the rails' `L_rail`.
    rail_limited: bool,
    /// Wheelset samples of the last step whose contact iteration did not converge (no wear).
    unsolved: u32,
}

/// The traffic of every case: equivalent vehicle passages per metre of the simulated vehicle's
/// running (`traffic · 10⁹ kg / m_vehicle · factor / D_year`).
fn passages(set: &SimSet, spec: &RailWearSpec) -> Result<Vec<f64>> {
    let mass = match spec.vehicle_mass {
        Some(m) => m,
        None => {
            let v = crate::sim::vehicle::VehicleParams::read(&set.vehicle)?;
            v.mass.car_body + 2.0 * v.mass.bogie + 4.0 * v.mass.wheelset
        }
    };
    let mut out = Vec::new();
    for (c, t) in set.curves.iter().zip(&spec.traffic_mgt) {
        let n = t * 1e9 / mass * spec.traffic_factor / spec.vehicle_distance_per_year;
        // one case per rail of the curve's mix (SimSet::cases): every part carries the
        // curve's traffic (a rail point of a curve sees all of its traffic)
        for _ in &c.rails {
            out.push(n);
        }
    }
    if out.len() != set.cases().len() {
        bail!(
            "rail wear: {} cases, {} traffic values",
            set.cases().len(),
            out.len()
        );
    }
    Ok(out)
}

fn knots(p: &CliProfile) -> Knots {
    Knots {
        y: p.y().to_vec(),
        z: p.z().to_vec(),
    }
}

impl RailRun {
    /// The rails of `set` as the look-up table's rails `table_rails` mount them (`keys[i]`: the
    /// rail indices and the curvature of case `i`), worn in `mode` (the set's or
    /// `--rail-wear`); from a checkpoint's state if given.
    pub fn new(
        set: &SimSet,
        mode: RailMode,
        table_rails: &[CliRail],
        keys: &[([u16; 2], f64)],
        saved: Option<&RailCheckpoint>,
    ) -> Result<Self> {
        let spec = RailWearSpec {
            mode,
            ..set.rail_wear.clone()
        };
        let passages_per_m = passages(set, &spec)?;
        let cases = set.cases();
        if keys.len() != cases.len() {
            bail!(
                "rail wear: the table has {} curves, the set {} cases",
                keys.len(),
                cases.len()
            );
        }
        let mut new = Vec::new();
        for (rails, _) in keys {
            for r in rails {
                let m = table_rails
                    .get(usize::from(*r))
                    .ok_or_else(|| anyhow!("rail wear: no rail {r} in the table"))?;
                new.push(Box::new(m.clone()));
            }
        }
        let roles = keys
            .iter()
            .map(|(_, curvature)| {
                if *curvature > 0.0 {
                    ["low", "high"]
                } else if *curvature < 0.0 {
                    ["high", "low"]
                } else {
                    ["straight", "straight"]
                }
            })
            .collect();
        let mut work = Box::new(RailWork::empty());
        work.init(WEAR_Y0, WEAR_DY)
            .map_err(|e| anyhow!("rail wear grid: {}", chain(&e)))?;
        let initial = new
            .iter()
            .map(|m| {
                work.reknot(m.profile(), RAIL_RESAMPLE_STEP)
                    .map(|p| Box::new(p.clone()))
                    .map_err(|e| {
                        anyhow!(
                            "rail wear: re-knotting a rail: {}",
                            crate::error::wear_step_message(&e)
                        )
                    })
            })
            .collect::<Result<Vec<_>>>()?;
        let mut worn = initial.clone();
        let mut accumulated = vec![vec![0.0; WEAR_BINS]; new.len()];
        let mut rows = Vec::new();
        if let Some(ck) = saved {
            if ck.profiles.len() != new.len() || ck.accumulated.len() != new.len() {
                bail!(
                    "checkpoint: {} rails, the set has {}",
                    ck.profiles.len(),
                    new.len()
                );
            }
            for (w, k) in worn.iter_mut().zip(&ck.profiles) {
                **w = CliProfile::from_slices(ProfileKind::Rail, &k.y, &k.z)
                    .map_err(|e| anyhow!("checkpoint rail: {}", chain(&e)))?;
            }
            accumulated.clone_from(&ck.accumulated);
            rows.clone_from(&ck.rows);
        }
        let mut mounted = Vec::new();
        for (w, n) in worn.iter().zip(&new) {
            let mut m = Box::new((**n).clone());
            m.init_worn(w, n);
            mounted.push(m);
        }
        let n = new.len();
        Ok(RailRun {
            spec,
            passages_per_m,
            names: cases.iter().map(|c| c.name.clone()).collect(),
            roles,
            new,
            initial,
            worn,
            mounted,
            acc: (0..n).map(|_| RailWear::new()).collect(),
            work,
            rates: vec![vec![0.0; WEAR_BINS]; n],
            accumulated,
            rows,
            last: vec![(0.0, 0.0, 0.0); n],
            last_distance: 0.0,
            rail_limited: false,
            unsolved: 0,
        })
    }

    /// Name of rail `r` (`2·case + side`): `<case>-<left|right>`.
    pub fn name(&self, r: usize) -> String {
        format!(
            "{}-{}",
            self.names.get(r / 2).map_or("?", |s| s.as_str()),
            SIDES[r % 2]
        )
    }

    /// The worn rail profiles (`2·case + side`).
    pub fn worn(&self) -> &[Box<CliProfile>] {
        &self.worn
    }

    /// One wear step (module docs). `profiles` are updated in mode `both`, not in mode `rail`
    /// (the report's wheel depth and areas are then 0).
    #[allow(clippy::too_many_arguments)]
    pub fn step<S: CurveSamples, const P: usize>(
        &mut self,
        profiles: &mut [CliProfile],
        wheel_map: &[usize],
        curves: &[S],
        rig: &Rig<'_, CAPACITY>,
        params: &WearStepParams,
        work: &mut WearWork<CAPACITY, WEAR_BINS, P>,
    ) -> Result<(StepReport, StepDiagnostics)> {
        if curves.len() * 2 != self.mounted.len() {
            bail!(
                "rail wear: {} curves for {} rails",
                curves.len(),
                self.mounted.len()
            );
        }
        let msg = |e: &wearstep::WearStepError| anyhow!("{}", crate::error::wear_step_message(e));
        work.clear();
        self.unsolved = 0;
        for a in &mut self.acc {
            a.clear();
        }
        let mut diag = StepSink::new();
        {
            let mut rs =
                RailSink::<WEAR_BINS>::new(&mut self.acc, WEAR_Y0, WEAR_DY, self.spec.hardness)
                    .ok_or_else(|| anyhow!("rail wear: invalid grid or hardness"))?;
            for (i, c) in curves.iter().enumerate() {
                let (Some(l), Some(r)) = (self.mounted.get(2 * i), self.mounted.get(2 * i + 1))
                else {
                    bail!("rail wear: no rails for curve {i}");
                };
                let w = c.info().weight;
                let mut both = BothSinks(&mut diag, &mut rs);
                wearstep::accumulate_curve_on_rails(
                    profiles,
                    wheel_map,
                    i,
                    c,
                    w,
                    [&**l, &**r],
                    rig,
                    params,
                    work,
                    &mut both,
                    Some(&mut self.unsolved),
                )
                .map_err(|e| msg(&e))?;
            }
        }
        // rail rates per metre of the simulated vehicle's running, smoothed (core: RailWork::rate)
        let mut r_max = 0.0f64;
        let mut out = Box::new([0.0; WEAR_BINS]);
        for (r, ((a, rate), worn)) in self
            .acc
            .iter()
            .zip(self.rates.iter_mut())
            .zip(&self.worn)
            .enumerate()
        {
            let n = self.passages_per_m.get(r / 2).copied().unwrap_or(0.0);
            let top = self
                .work
                .rate(a, n, worn, self.spec.smoothing.wear, &mut out)
                .map_err(|e| msg(&e))?;
            rate.copy_from_slice(&out[..]);
            r_max = r_max.max(top);
        }
        let rail_distance = if r_max > 0.0 {
            self.spec.max_depth / r_max
        } else {
            f64::INFINITY
        };
        let cap = params.distance_limit.min(rail_distance);
        let report = if self.spec.mode.wears_wheel() {
            let p = WearStepParams {
                distance_limit: cap,
                ..*params
            };
            wearstep::apply_step(profiles, &p, work).map_err(|e| msg(&e))?
        } else {
            // the wheels do not wear: the step is the rails' (the wheel's update is built on
            // copies, for the step's counters, and dropped)
            let p = WearStepParams {
                depth_limit: f64::MAX,
                distance_limit: cap,
                ..*params
            };
            let mut copies = profiles.to_vec();
            let mut rep = wearstep::apply_step(&mut copies, &p, work).map_err(|e| msg(&e))?;
            rep.max_depth = 0.0;
            rep.worn_area = [0.0; MAX_PROFILES];
            rep
        };
        let mut report = report;
        // "limited by distance" is the set's cap (or the target), not a step the rails limited
        report.limited_by_distance = report.distance >= params.distance_limit;
        self.rail_limited =
            rail_distance < params.distance_limit && report.distance >= rail_distance;
        let distance = report.distance;
        self.last_distance = distance;
        let up = WearStepParams {
            profile_smoothing: self.spec.smoothing.profile,
            profile_step: 0.0,
            ..*params
        };
        let mut depth = Box::new([0.0; WEAR_BINS]);
        for r in 0..self.mounted.len() {
            let (Some(rate), Some(a)) = (self.rates.get(r), self.acc.get(r)) else {
                continue;
            };
            let n = self.passages_per_m.get(r / 2).copied().unwrap_or(0.0);
            let oracle = distance * n * a.patch_area_per_passage();
            let mut top = 0.0f64;
            for (d, v) in depth.iter_mut().zip(rate) {
                *d = v * distance;
                top = top.max(*d);
            }
            let Some(worn) = self.worn.get_mut(r) else {
                continue;
            };
            if top <= 0.0 {
                self.last[r] = (0.0, 0.0, oracle);
                continue;
            }
            let old = (**worn).clone();
            let newp = self
                .work
                .update_rail(r, &old, &depth, &up, RAIL_RESAMPLE_STEP)
                .map_err(|e| anyhow!("rail {}: {}", r, crate::error::wear_step_message(&e)))?;
            **worn = newp.clone();
            let removed = removed_area(&old, worn);
            if let Some(acc) = self.accumulated.get_mut(r) {
                for (s, d) in acc.iter_mut().zip(depth.iter()) {
                    *s += d;
                }
            }
            if let (Some(m), Some(n)) = (self.mounted.get_mut(r), self.new.get(r)) {
                m.init_worn(worn, n);
            }
            self.last[r] = (top, removed, oracle);
        }
        Ok((report, diag.finish(curves)))
    }

    /// Records the rails after `step` (rows; profiles and wear files under `dir/rails/`;
    /// `rails.svg` with a plotter).
    pub fn record(
        &mut self,
        dir: &Path,
        step: u32,
        distance: f64,
        set_name: &str,
        plotter: Option<&dyn Plotter>,
    ) -> Result<()> {
        for r in 0..self.worn.len() {
            let row = self.measure(r, step, distance);
            let name = self.name(r);
            let rdir = dir.join("rails").join(&name);
            let pts: Vec<[f64; 2]> = self.worn[r]
                .points()
                .map(|(y, z)| [y * 1e3, z * 1e3])
                .collect();
            let comment = format!(
                "wearcore run of simulation set '{set_name}': rail {name} ({}), step {step}, {:.1} km of the simulated vehicle, rail wear mode {}",
                row.role,
                distance * 1e-3,
                self.spec.mode
            );
            write_rail_profile(&rdir, step, &pts, &comment)?;
            let y_mm: Vec<f64> = (0..WEAR_BINS)
                .map(|k| (WEAR_Y0 + (k as f64 + 0.5) * WEAR_DY) * 1e3)
                .collect();
            let acc_mm: Vec<f64> = self.accumulated[r].iter().map(|d| d * 1e3).collect();
            let step_mm: Vec<f64> = self.rates[r]
                .iter()
                .map(|v| v * 1e3 * self.last_distance)
                .collect();
            super::output::write_wear(&rdir, step, &y_mm, &step_mm, &acc_mm)?;
            self.rows.push(row);
        }
        self.write_rows(dir)?;
        match plotter {
            Some(p) => self.write_plot(p, dir, set_name),
            None => Ok(()),
        }
    }

    /// `rails.svg`: the accumulated depth over the rail profile of every rail that wore, and
    /// every rail's removed area over the simulated vehicle's running distance.
    fn write_plot(&self, plotter: &dyn Plotter, dir: &Path, set_name: &str) -> Result<()> {
        let mut depth = Vec::new();
        let mut area = Vec::new();
        for r in 0..self.worn.len() {
            let name = self.name(r);
            let role = self.roles.get(r / 2).map_or("?", |x| x[r % 2]);
            let label = format!("{name} ({role})");
            let acc = &self.accumulated[r];
            if acc.iter().any(|d| *d > 0.0) {
                depth.push(Series {
                    label: label.clone(),
                    points: acc
                        .iter()
                        .enumerate()
                        .filter(|(k, _)| {
                            self.initial[r]
                                .slope(WEAR_Y0 + (*k as f64 + 0.5) * WEAR_DY)
                                .is_some()
                        })
                        .map(|(k, d)| ((WEAR_Y0 + (k as f64 + 0.5) * WEAR_DY) * 1e3, d * 1e3))
                        .collect(),
                });
            }
            area.push(Series {
                label,
                points: self
                    .rows
                    .iter()
                    .filter(|row| row.rail == name)
                    .map(|row| (row.distance_km, row.removed_area_mm2))
                    .collect(),
            });
        }
        let doc = plotter.draw(
            &format!("{set_name}: rail wear, mode {}", self.spec.mode),
            &[
                Chart {
                    xlabel: "lateral position on the rail y [mm] (gauge side at y < 0)".into(),
                    ylabel: "accumulated wear depth normal to the rail [mm]".into(),
                    series: depth,
                    markers: false,
                    hlines: Vec::new(),
                },
                Chart {
                    xlabel: "running distance of the simulated vehicle [km]".into(),
                    ylabel: "removed area [mm²]".into(),
                    series: area,
                    markers: false,
                    hlines: Vec::new(),
                },
            ],
        );
        write_atomic(&dir.join("rails.svg"), doc.as_bytes(), false)
    }

    /// `rails.csv`.
    fn write_rows(&self, dir: &Path) -> Result<()> {
        let mut t = String::from(
            "step,distance_km,rail,role,max_depth_mm,removed_area_mm2,gauge_corner_area_mm2,\
             head_area_mm2,vertical_wear_mm,gauge_face_wear_mm,step_depth_mm,step_limited_by_rail,\
             step_unsolved_samples,step_removed_mm2,step_oracle_mm2\n",
        );
        for r in &self.rows {
            t.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                r.step,
                r.distance_km,
                r.rail,
                r.role,
                r.max_depth_mm,
                r.removed_area_mm2,
                r.gauge_corner_area_mm2,
                r.head_area_mm2,
                r.vertical_wear_mm,
                r.gauge_face_wear_mm,
                r.step_depth_mm,
                r.step_limited_by_rail,
                r.step_unsolved_samples,
                r.step_removed_mm2,
                r.step_oracle_mm2
            ));
        }
        write_atomic(&dir.join("rails.csv"), t.as_bytes(), true)
    }

    fn measure(&self, r: usize, step: u32, distance: f64) -> RailRow {
        let new = &*self.initial[r];
        let worn = &self.worn[r];
        let acc = &self.accumulated[r];
        let y_g = self.new[r].y_gauge();
        let (mut gauge, mut head) = (0.0, 0.0);
        for (k, d) in acc.iter().enumerate() {
            if *d <= 0.0 {
                continue;
            }
            let y = WEAR_Y0 + (k as f64 + 0.5) * WEAR_DY;
            let a = new
                .slope(y)
                .map_or(0.0, |s| d * WEAR_DY * (1.0 + s * s).sqrt());
            if y < y_g + GAUGE_ZONE {
                gauge += a;
            } else {
                head += a;
            }
        }
        let y_top = self.new[r].y_top();
        let vertical = match (new.height(y_top), worn.height(y_top)) {
            (Some(a), Some(b)) => a - b,
            _ => f64::NAN,
        };
        let level = self.new[r].z_top() - setup::GAUGE_DEPTH;
        let face = match (
            worn.crossing(level, y_top, worn.y_min()),
            new.crossing(level, y_top, new.y_min()),
        ) {
            (Some(a), Some(b)) => a - b,
            _ => f64::NAN,
        };
        let (depth, removed, oracle) = self.last.get(r).copied().unwrap_or_default();
        RailRow {
            step,
            distance_km: distance * 1e-3,
            rail: self.name(r),
            role: self.roles.get(r / 2).map_or("?", |x| x[r % 2]).to_string(),
            max_depth_mm: acc.iter().copied().fold(0.0, f64::max) * 1e3,
            removed_area_mm2: removed_area(new, worn) * 1e6,
            gauge_corner_area_mm2: gauge * 1e6,
            head_area_mm2: head * 1e6,
            vertical_wear_mm: vertical * 1e3,
            gauge_face_wear_mm: face * 1e3,
            step_depth_mm: depth * 1e3,
            step_limited_by_rail: self.rail_limited,
            step_unsolved_samples: self.unsolved,
            step_removed_mm2: removed * 1e6,
            step_oracle_mm2: oracle * 1e6,
        }
    }

    /// The rails' state for a checkpoint.
    pub fn checkpoint(&self) -> RailCheckpoint {
        RailCheckpoint {
            profiles: self.worn.iter().map(|p| knots(p)).collect(),
            accumulated: self.accumulated.clone(),
            rows: self.rows.clone(),
        }
    }

    /// The last row of every rail (`run.json`).
    pub fn last_rows(&self) -> Vec<RailRow> {
        let n = self.worn.len();
        let k = self.rows.len().saturating_sub(n);
        self.rows.get(k..).map(|s| s.to_vec()).unwrap_or_default()
    }
}

/// Writes a rail profile of `step` as two-column text and SIMPACK `.prr` (mm) into
/// `dir/profiles/`.
fn write_rail_profile(dir: &Path, step: u32, points_mm: &[[f64; 2]], comment: &str) -> Result<()> {
    let txt = dir.join("profiles").join(format!("step_{step:03}.txt"));
    write_atomic_with(&txt, true, |tmp| {
        Ok(formats::write_plain(tmp, points_mm, comment)?)
    })?;
    let prr = dir.join("profiles").join(format!("step_{step:03}.prr"));
    write_atomic_with(&prr, true, |tmp| {
        Ok(formats::write_simpack(
            tmp,
            formats::ProfileKind::Rail,
            points_mm,
            comment,
        )?)
    })
}

/// The rail indices and curvature of every curve of a look-up table's curves.
pub fn curve_keys<S: CurveSamples>(curves: &[S]) -> Vec<([u16; 2], f64)> {
    curves
        .iter()
        .map(|c| {
            let k = c.info().key;
            (k.rail, k.curvature)
        })
        .collect()
}
