//! Simulation sets (docs/simsets.md): the TOML file that describes a wear calculation — vehicle,
//! wheel and rail profiles, material, wear map, step limits, smoothing, sample length, target
//! distance, the MBS (built-in or external) and the **type curves** of the network
//! (method.md §1.1).
//!
//! Paths in the file are relative to the file. Every table rejects unknown keys; parse errors
//! name the file, the line and the key (`toml` spans). After parsing the set is validated
//! (radii, speeds, lengths > 0, weights ≥ 0 …) and the type-curve weights are normalised to
//! Σ = 1 with a warning on stderr if they do not already sum to 1 (also kept in
//! [`SimSet::warnings`]).
//!
//! A type curve may run on a mix of rail profiles (`rail = [{ rail = 0, p = 0.6 }, …]`);
//! [`SimSet::cases`] expands it into one simulation case per rail with weight `w · p`
//! (method.md §1.1: "rail profile (one or a mix with probabilities)").
//!
//! Curve direction: every curve is simulated as a **left** curve (positive curvature,
//! docs/conventions.md), so the high (outer) rail is the **right** rail and the low (inner)
//! rail the left one; `lubrication = { high = …, low = … }` becomes
//! [`TypeCurveKey::lubrication`] `= [low, high]` (`[left, right]`).
//!
//! Braking (method.md §1.1 "braking/acceleration", §1.3): a curve's `braking_ms2` is the
//! vehicle's deceleration by its own disc brakes \[m/s²\] (default 0), key
//! [`TypeCurveKey::braking`]. The built-in MBS applies it as a brake torque on every wheelset at
//! the curve's (constant) speed (docs/simulation.md, "Braking"); an external MBS gets it as
//! `{braking}`. The fixture coach is unpowered: there is no traction (acceleration) curve.

use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{anyhow, bail, Context, Result};
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use wearcore::normal::hertz::Material;
use wearcore::table::records::TypeCurveKey;
use wearcore::wear::{Lubrication, WearMap, DEFAULT_HARDNESS};

use crate::record::mapping::ColumnMapping;
use crate::sim::track::{
    default_transition_length, TypeCurve, DEFAULT_ENTRY_LENGTH, DEFAULT_EXIT_LENGTH, MAX_CANT,
};
use crate::toml_read::{from_toml, Doc};

/// Default maximum wear depth per wear step \[m\] (method.md §1.6: 0.1 mm).
pub const DEFAULT_MAX_DEPTH: f64 = 0.1e-3;
/// Default maximum running distance per wear step \[m\] (method.md §1.6: 1500 km).
pub const DEFAULT_MAX_DISTANCE: f64 = 1500e3;
/// Default smoothing cut-off wavelength of the wear distribution \[m\] — our choice
/// (method.md §1.8 gives no value) \[UNVERIFIED\].
pub const DEFAULT_SMOOTH_WEAR: f64 = 4e-3;
/// Default smoothing cut-off wavelength of the worn profile \[m\] — our choice \[UNVERIFIED\].
pub const DEFAULT_SMOOTH_PROFILE: f64 = 2e-3;
/// Default timeout of one external MBS run \[s\].
pub const DEFAULT_TIMEOUT: f64 = 3600.0;
pub use crate::record::WHEELS;
/// Largest braking deceleration of a type curve \[m/s²\] (`braking_ms2`; full service braking
/// of a passenger coach is ≈ 1 m/s², emergency braking ≈ 1.5–2.5 m/s²).
pub const MAX_BRAKING: f64 = 3.0;

// -------------------------------------------------------------------------------------------
// Public, validated form
// -------------------------------------------------------------------------------------------

/// A validated simulation set (SI units; docs/simsets.md lists the file keys).
#[derive(Debug, Clone)]
pub struct SimSet {
    /// Name (`name` key, default the file stem).
    pub name: String,
    /// The file it was read from (empty for [`SimSet::from_toml_str`]).
    pub path: PathBuf,
    /// Vehicle parameter file (`fixtures/vehicles/coach.toml` format).
    pub vehicle: PathBuf,
    /// Wheel profile(s).
    pub wheel: WheelSpec,
    /// Rail profiles, referenced by index from the type curves.
    pub rails: Vec<RailSpec>,
    /// Wheel and rail material.
    pub material: MaterialSpec,
    /// Wear maps per lubrication condition.
    pub wear: WearSpec,
    /// Wear-step limits.
    pub step: StepLimits,
    /// Wear limits that end a run.
    pub limits: WearLimits,
    /// Smoothing of the wear distribution and of the profile.
    pub smoothing: Smoothing,
    /// Sample length \[m\] (`None`: one wheel revolution `2π r0`).
    pub sample_length: Option<f64>,
    /// Target running distance \[m\].
    pub target_distance: f64,
    /// Symmetric network: one curve direction is simulated and the wear of the two wheels of a
    /// wheelset is averaged (method.md §1.1).
    pub symmetric: bool,
    /// Track dimensions used to mount the rails.
    pub track: TrackSpec,
    /// The multibody simulation.
    pub mbs: MbsSpec,
    /// Rail wear (`[rail_wear]`; default: the wheels wear, the rails do not).
    pub rail_wear: crate::wearloop::rail::RailWearSpec,
    /// Type curves in file order (weights normalised).
    pub curves: Vec<CurveSpec>,
    /// Warnings of the validation (also printed on stderr), e.g. the weight normalisation.
    pub warnings: Vec<String>,
}

/// The wheel profile(s).
#[derive(Debug, Clone, PartialEq)]
pub enum WheelSpec {
    /// One profile for all wheels (`profile = "…"`).
    One(PathBuf),
    /// One profile per wheel in the order `1L, 1R, 2L, … 4R` (`profiles = [8 paths]`, or
    /// `profile` with `per_wheel = true`: the same file eight times). The wear loop wears each
    /// wheel's profile separately.
    PerWheel(Vec<PathBuf>),
}

impl WheelSpec {
    /// The profile of all wheels, or an error for per-wheel profiles (for the parts that wear
    /// one profile, e.g. the onboard estimator).
    pub fn single(&self) -> Result<&Path> {
        match self {
            WheelSpec::One(p) => Ok(p),
            WheelSpec::PerWheel(_) => bail!(
                "this command wears one profile for all wheels, but the set has per-wheel \
                 profiles (`profiles = [...]` or `per_wheel = true`); use `profile = \"...\"`"
            ),
        }
    }

    /// `true` for per-wheel profiles.
    pub fn is_per_wheel(&self) -> bool {
        matches!(self, WheelSpec::PerWheel(_))
    }
}

/// One rail profile of the set.
#[derive(Debug, Clone, PartialEq)]
pub struct RailSpec {
    /// Name (`name`, default the file stem).
    pub name: String,
    /// Profile file.
    pub path: PathBuf,
    /// Inclination applied when mounting \[rad\] (0 for a file that already contains it).
    pub inclination: f64,
    /// The file already contains the inclination (`canted = true`).
    pub canted: bool,
}

/// Track dimensions (`[track]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackSpec {
    /// Track gauge \[m\] (default 1.435).
    pub gauge: f64,
    /// Flange-back distance of the wheelsets \[m\] (default 1.360).
    pub flange_back: f64,
    /// Index of the rail on which the per-step measures are evaluated (equivalent conicity:
    /// EN 15302 measures on the nominal rail), `measure_rail` (default 0).
    pub measure_rail: u16,
}

/// Material of wheel and rail (`[material]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaterialSpec {
    /// Young's modulus E \[Pa\] (default 209.92 GPa, i.e. G = 82 GPa with ν = 0.28).
    pub young: f64,
    /// Poisson's ratio ν (default 0.28).
    pub poisson: f64,
    /// Hardness H of the wheel steel \[Pa\] (default [`DEFAULT_HARDNESS`]).
    pub hardness: f64,
}

impl MaterialSpec {
    /// The elastic constants for Hertz/Kalker: `G = E / (2 (1 + ν))`.
    pub fn material(&self) -> Material {
        Material {
            shear_modulus: self.young / (2.0 * (1.0 + self.poisson)),
            poisson: self.poisson,
        }
    }
}

/// Wear maps (`[wear]`): one per lubrication condition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WearSpec {
    /// Maps for `[Dry, ManMade, Natural]`.
    pub maps: [WearMap; 3],
}

impl WearSpec {
    /// The map of a lubrication condition.
    pub fn map(&self, lubrication: Lubrication) -> WearMap {
        self.maps[lub_index(lubrication)]
    }
}

fn lub_index(l: Lubrication) -> usize {
    match l {
        Lubrication::Dry => 0,
        Lubrication::ManMade => 1,
        Lubrication::Natural => 2,
    }
}

/// Wear-step limits (`[step]`, method.md §1.6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLimits {
    /// Maximum wear depth per step \[m\] (default 0.1 mm).
    pub max_depth: f64,
    /// Maximum running distance per step \[m\] (default 1500 km).
    pub max_distance: f64,
    /// Flange-contact tracking in simplified steps (`flange_tracking`, default `true`;
    /// docs/wearstep.md "Flange-contact tracking").
    pub flange_tracking: bool,
}

/// Wear limits that end a run (`[limits]`): the wheel must be reprofiled (EN 15313 / UIC 510-2
/// measures, reference.md §7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WearLimits {
    /// Smallest flange-flank measure qR \[m\] (default 6.5 mm, EBO §21; reference.md §7).
    pub qr_min: f64,
    /// Smallest flange thickness Sd \[m\] (default 22 mm \[UNVERIFIED\]).
    pub sd_min: f64,
    /// Largest flange height Sh \[m\] (default 36 mm \[UNVERIFIED\]).
    pub sh_max: f64,
    /// Whether reaching a limit ends the run (default `true`).
    pub stop: bool,
}

impl Default for WearLimits {
    fn default() -> Self {
        Self {
            qr_min: 6.5e-3,
            sd_min: 22e-3,
            sh_max: 36e-3,
            stop: true,
        }
    }
}

impl WearLimits {
    /// Every limit against the measures `(sd, sh, qr)` \[m\]: `(name, value mm, limit mm,
    /// margin m)`, the margin > 0 when the limit is violated; in the order qR, Sd, Sh.
    pub fn margins(&self, sd: f64, sh: f64, qr: f64) -> [(&'static str, f64, f64, f64); 3] {
        [
            ("qR", qr * 1e3, self.qr_min * 1e3, self.qr_min - qr),
            ("Sd", sd * 1e3, self.sd_min * 1e3, self.sd_min - sd),
            ("Sh", sh * 1e3, self.sh_max * 1e3, sh - self.sh_max),
        ]
    }
}

/// Smoothing cut-off wavelengths (`[smoothing]`, method.md §1.8) \[m\]; 0 = none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Smoothing {
    /// Of the wear distribution.
    pub wear: f64,
    /// Of the updated profile.
    pub profile: f64,
}

/// The multibody simulation of the type curves (`[mbs]`).
#[derive(Debug, Clone)]
pub enum MbsSpec {
    /// The built-in coach model (`cli/host/src/sim`).
    Builtin(BuiltinMbs),
    /// An external command.
    External(Box<ExternalMbs>),
}

/// Options of the built-in model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuiltinMbs {
    /// Integration step \[s\] (default [`crate::sim::vehicle::DEFAULT_STEP`]).
    pub step: f64,
    /// Step while a wheel is in or near flange contact \[s\] (`flange_step_ms`; `None` = `step`
    /// throughout; [`crate::sim::vehicle::SimOptions::flange_step`]).
    pub flange_step: Option<f64>,
    /// Default seed of the irregularity realisations (a curve's `seed` overrides it).
    pub seed: u64,
    /// Creep-force table grid.
    pub creep_grid: CreepGridChoice,
    /// Lateral step of the contact-geometry table \[m\] (default 0.1 mm).
    pub contact_step: f64,
}

/// Creep-table grid of the built-in model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CreepGridChoice {
    /// [`crate::sim::tables::CreepGrid::default`].
    Default,
    /// [`crate::sim::tables::CreepGrid::coarse`] (tests).
    Coarse,
}

/// Profile file format written for an external MBS.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProfileFormat {
    /// SIMPACK `.prw` (Manchester-benchmark convention, docs/formats.md).
    Prw,
    /// Plain two-column `y z` in mm, our profile frame.
    TwoColumn,
}

/// Options of an external MBS command (docs/simsets.md, "External MBS").
#[derive(Debug, Clone)]
pub struct ExternalMbs {
    /// The command template as written in the file.
    pub command: String,
    /// The template split into arguments (shell-words rules, no shell is run).
    pub argv: Vec<String>,
    /// Timeout of one run.
    pub timeout: Duration,
    /// Format of the wheel profile file wearcore writes for `{wheel}`.
    pub profile_format: ProfileFormat,
    /// How the command's CSV maps onto the MBS output schema.
    pub mapping: ColumnMapping,
}

/// Track irregularity of a type curve.
#[derive(Debug, Clone, PartialEq)]
pub enum IrregularitySpec {
    /// Ideal track.
    None,
    /// ERRI B176 low level, seeded realisation.
    Low,
    /// ERRI B176 high level, seeded realisation.
    High,
    /// A measured irregularity file (distance m, lateral mm, vertical mm).
    File(PathBuf),
}

/// One `[[curve]]` of the set (validated, SI).
#[derive(Debug, Clone, PartialEq)]
pub struct CurveSpec {
    /// Name (unique; letters, digits, `-`, `_`, `.`; used in output file names).
    pub name: String,
    /// Geometry and speed.
    pub curve: TypeCurve,
    /// Rail profiles `[left, right]` with probabilities (Σ p = 1; one entry with p = 1 for a
    /// single choice). A left curve's low rail is the left one, its high rail the right one.
    pub rails: Vec<([u16; 2], f64)>,
    /// Wheel–rail friction coefficient.
    pub friction: f64,
    /// Track irregularity.
    pub irregularity: IrregularitySpec,
    /// Seed of the irregularity realisation.
    pub seed: u64,
    /// Lubrication `[left, right]` (left curve: `[low rail, high rail]`).
    pub lubrication: [Lubrication; 2],
    /// Braking deceleration by the vehicle's disc brakes \[m/s²\] (`braking_ms2`, 0 ..=
    /// [`MAX_BRAKING`], default 0).
    pub braking: f64,
    /// Network weight, normalised (Σ over curves = 1).
    pub weight: f64,
    /// RK4 step of the built-in MBS for this curve \[s\] (`step_ms`; `None` = the set's
    /// `[mbs] step_ms`).
    pub step: Option<f64>,
}

/// One simulation case: a type curve on one rail profile ([`SimSet::cases`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Name: the curve's name, with `-<rail name>` appended for the parts of a rail mix.
    pub name: String,
    /// Geometry and speed.
    pub curve: TypeCurve,
    /// Look-up-table keys (left curve: curvature `+1/R`).
    pub key: TypeCurveKey,
    /// Weight = curve weight × rail probability (Σ over cases = 1).
    pub weight: f64,
    /// Track irregularity.
    pub irregularity: IrregularitySpec,
    /// Seed of the irregularity realisation.
    pub seed: u64,
    /// RK4 step of the built-in MBS \[s\] (the curve's `step_ms`; `None` = `[mbs] step_ms`).
    pub step: Option<f64>,
}

impl Case {
    /// Indices of the rail profiles `[left, right]` in [`SimSet::rails`] (a left curve: `[low
    /// rail, high rail]`).
    pub fn rails(&self) -> [usize; 2] {
        self.key.rail.map(usize::from)
    }

    /// Braking deceleration of the case \[m/s²\] ([`TypeCurveKey::braking`]; 0 = none).
    pub fn braking(&self) -> f64 {
        self.key.braking
    }
}

impl SimSet {
    /// Reads and validates a simulation set file.
    pub fn read(path: &Path) -> Result<SimSet> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        let name = path.display().to_string();
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "simset".into());
        let mut set = parse(&text, &name, &base, &stem)?;
        set.path = path.to_path_buf();
        Ok(set)
    }

    /// Parses and validates a set from text; `name` is used in messages and as the default set
    /// name; relative paths stay relative to the current directory.
    pub fn from_toml_str(text: &str, name: &str) -> Result<SimSet> {
        parse(text, name, Path::new(""), name)
    }

    /// The simulation cases: every curve, rail mixes expanded into one case per rail (weight
    /// × p), in file order; the weights sum to 1.
    pub fn cases(&self) -> Vec<Case> {
        let mut out = Vec::new();
        for c in &self.curves {
            for &(rail, p) in &c.rails {
                let name = if c.rails.len() == 1 {
                    c.name.clone()
                } else {
                    let rn = |i: u16| {
                        self.rails
                            .get(usize::from(i))
                            .map_or_else(|| format!("rail{i}"), |r| r.name.clone())
                    };
                    if rail[0] == rail[1] {
                        format!("{}-{}", c.name, rn(rail[0]))
                    } else {
                        format!("{}-{}-{}", c.name, rn(rail[0]), rn(rail[1]))
                    }
                };
                out.push(Case {
                    name,
                    curve: c.curve,
                    key: TypeCurveKey {
                        curvature: c.curve.radius.map_or(0.0, |r| 1.0 / r),
                        speed: c.curve.speed,
                        cant: c.curve.cant,
                        rail,
                        friction: c.friction,
                        lubrication: c.lubrication,
                        braking: c.braking,
                    },
                    weight: c.weight * p,
                    irregularity: c.irregularity.clone(),
                    seed: c.seed,
                    step: c.step,
                });
            }
        }
        out
    }

    /// The case named `name`.
    pub fn case(&self, name: &str) -> Option<Case> {
        self.cases().into_iter().find(|c| c.name == name)
    }
}

// -------------------------------------------------------------------------------------------
// Raw (file) form
// -------------------------------------------------------------------------------------------

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSet {
    name: Option<String>,
    vehicle: String,
    profile: Option<String>,
    profiles: Option<Vec<String>>,
    #[serde(default)]
    per_wheel: bool,
    #[serde(default)]
    rail: Vec<RawRail>,
    #[serde(default)]
    track: RawTrack,
    #[serde(default)]
    material: RawMaterial,
    #[serde(default)]
    wear: RawWear,
    #[serde(default)]
    step: RawStep,
    #[serde(default)]
    smoothing: RawSmoothing,
    #[serde(default)]
    limits: RawLimits,
    sample_length: Option<f64>,
    target_distance_km: f64,
    #[serde(default)]
    symmetric: bool,
    #[serde(default)]
    mbs: RawMbs,
    rail_wear: Option<crate::wearloop::rail::RawRailWear>,
    #[serde(default)]
    curve: Vec<toml::Spanned<RawCurve>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRail {
    name: Option<String>,
    file: String,
    inclination: Option<String>,
    #[serde(default)]
    canted: bool,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawTrack {
    gauge_mm: Option<f64>,
    flange_back_mm: Option<f64>,
    measure_rail: Option<u64>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    young_gpa: Option<f64>,
    poisson: Option<f64>,
    hardness_gpa: Option<f64>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawWear {
    map: Option<String>,
    pressure_ratio: Option<f64>,
    v_low: Option<f64>,
    v_high: Option<f64>,
    k_dry: Option<[f64; 4]>,
    k_man_made: Option<[f64; 4]>,
    k_natural: Option<[f64; 4]>,
    scale: Option<f64>,
    scale_k1: Option<f64>,
    scale_k2: Option<f64>,
    scale_k3: Option<f64>,
    scale_k4: Option<f64>,
    man_made_divisor: Option<f64>,
    natural_divisor: Option<f64>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawStep {
    max_depth_mm: Option<f64>,
    max_distance_km: Option<f64>,
    flange_tracking: Option<bool>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    qr_min_mm: Option<f64>,
    sd_min_mm: Option<f64>,
    sh_max_mm: Option<f64>,
    stop: Option<bool>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawSmoothing {
    wear_mm: Option<f64>,
    profile_mm: Option<f64>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawMbs {
    kind: Option<String>,
    step_ms: Option<f64>,
    flange_step_ms: Option<f64>,
    seed: Option<u64>,
    creep_grid: Option<String>,
    contact_step_mm: Option<f64>,
    command: Option<String>,
    timeout_s: Option<f64>,
    profile_format: Option<String>,
    mapping: Option<MappingRef>,
}

/// `mapping = "file.toml"` or an inline `[mbs.mapping]` table.
#[derive(Debug)]
enum MappingRef {
    File(String),
    Inline(Box<crate::record::mapping::RawMapping>),
}

impl<'de> Deserialize<'de> for MappingRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = MappingRef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a mapping file name or a mapping table")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<MappingRef, E> {
                Ok(MappingRef::File(v.to_string()))
            }
            fn visit_map<A: MapAccess<'de>>(self, m: A) -> Result<MappingRef, A::Error> {
                Deserialize::deserialize(de::value::MapAccessDeserializer::new(m))
                    .map(|m| MappingRef::Inline(Box::new(m)))
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCurve {
    name: String,
    radius: Radius,
    speed_kmh: f64,
    #[serde(default)]
    cant_mm: f64,
    length: f64,
    transition: Option<f64>,
    entry: Option<f64>,
    exit: Option<f64>,
    #[serde(default)]
    rail: RailChoice,
    friction: Option<f64>,
    irregularity: Option<String>,
    seed: Option<u64>,
    lubrication: Option<RawLubrication>,
    braking_ms2: Option<f64>,
    step_ms: Option<f64>,
    weight: f64,
}

/// `radius = 600` (m) or `radius = "straight"`.
#[derive(Debug, Clone, Copy)]
struct Radius(Option<f64>);

impl<'de> Deserialize<'de> for Radius {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Radius;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a curve radius in m or \"straight\"")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Radius, E> {
                Ok(Radius(Some(v)))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Radius, E> {
                Ok(Radius(Some(v as f64)))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Radius, E> {
                Ok(Radius(Some(v as f64)))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Radius, E> {
                if v.eq_ignore_ascii_case("straight") {
                    Ok(Radius(None))
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// `rail = 0`, `rail = { high = 1, low = 2 }` / `{ left = 1, right = 2 }`, or a mix
/// `rail = [{ rail = 0, p = 0.6 }, { high = 1, low = 2, p = 0.4 }, …]`.
#[derive(Debug)]
enum RailChoice {
    One(u64),
    Sides(RawRailSides),
    Mix(Vec<RawMix>),
}

/// One rail for both sides (`rail`) or one per side (`high`/`low` on curves, `left`/`right`).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRailSides {
    rail: Option<u64>,
    high: Option<u64>,
    low: Option<u64>,
    left: Option<u64>,
    right: Option<u64>,
}

impl Default for RailChoice {
    fn default() -> Self {
        RailChoice::One(0)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMix {
    rail: Option<u64>,
    high: Option<u64>,
    low: Option<u64>,
    left: Option<u64>,
    right: Option<u64>,
    p: f64,
}

impl RawMix {
    fn sides(&self) -> RawRailSides {
        RawRailSides {
            rail: self.rail,
            high: self.high,
            low: self.low,
            left: self.left,
            right: self.right,
        }
    }
}

impl<'de> Deserialize<'de> for RailChoice {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RailChoice;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a rail index, { high = INDEX, low = INDEX } / { left = INDEX, right = INDEX }, \
                     or a list of { rail = INDEX, p = PROBABILITY } / { high = …, low = …, p = … }",
                )
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RailChoice, E> {
                u64::try_from(v)
                    .map(RailChoice::One)
                    .map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RailChoice, E> {
                Ok(RailChoice::One(v))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, s: A) -> Result<RailChoice, A::Error> {
                Deserialize::deserialize(de::value::SeqAccessDeserializer::new(s))
                    .map(RailChoice::Mix)
            }
            fn visit_map<A: MapAccess<'de>>(self, m: A) -> Result<RailChoice, A::Error> {
                Deserialize::deserialize(de::value::MapAccessDeserializer::new(m))
                    .map(RailChoice::Sides)
            }
        }
        d.deserialize_any(V)
    }
}

/// `lubrication = "natural"` (both rails) or `{ high = …, low = … }` / `{ left = …, right = … }`.
#[derive(Debug)]
enum RawLubrication {
    Both(String),
    Sides(RawLubSides),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLubSides {
    high: Option<String>,
    low: Option<String>,
    left: Option<String>,
    right: Option<String>,
}

impl<'de> Deserialize<'de> for RawLubrication {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawLubrication;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a lubrication (dry, man-made, natural) or a table { high = …, low = … }",
                )
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<RawLubrication, E> {
                Ok(RawLubrication::Both(v.to_string()))
            }
            fn visit_map<A: MapAccess<'de>>(self, m: A) -> Result<RawLubrication, A::Error> {
                Deserialize::deserialize(de::value::MapAccessDeserializer::new(m))
                    .map(RawLubrication::Sides)
            }
        }
        d.deserialize_any(V)
    }
}

// -------------------------------------------------------------------------------------------
// Parsing and validation
// -------------------------------------------------------------------------------------------

/// The placeholders a command template of an external MBS may use (substituted by
/// [`crate::mbs::external`]).
pub const PLACEHOLDERS: [&str; 23] = [
    "wheel",
    "wheel_1L",
    "wheel_1R",
    "wheel_2L",
    "wheel_2R",
    "wheel_3L",
    "wheel_3R",
    "wheel_4L",
    "wheel_4R",
    "braking",
    "rail",
    "rail_left",
    "rail_right",
    "inclination",
    "radius",
    "speed",
    "cant",
    "friction",
    "length",
    "curve",
    "out",
    "seed",
    "irregularity",
];

/// Checks that every `{…}` in the arguments is a known placeholder.
pub fn check_placeholders(argv: &[String]) -> Result<()> {
    for a in argv {
        let mut rest = a.as_str();
        while let Some(i) = rest.find('{') {
            let after = &rest[i + 1..];
            let Some(j) = after.find('}') else {
                bail!("mbs.command: unclosed '{{' in argument '{a}'");
            };
            let name = &after[..j];
            if !PLACEHOLDERS.contains(&name) {
                bail!(
                    "mbs.command: unknown placeholder {{{name}}} in argument '{a}' (known: {})",
                    PLACEHOLDERS.map(|p| format!("{{{p}}}")).join(", ")
                );
            }
            rest = &after[j + 1..];
        }
    }
    Ok(())
}

fn parse_lub(s: &str, what: &str) -> Result<Lubrication> {
    match s.trim().to_ascii_lowercase().as_str() {
        "dry" => Ok(Lubrication::Dry),
        "man-made" | "manmade" | "man_made" => Ok(Lubrication::ManMade),
        "natural" => Ok(Lubrication::Natural),
        _ => bail!("{what}: expected dry, man-made or natural, found '{s}'"),
    }
}

/// Largest running distance of a set or of one wear step \[km\]: 10⁷ km (250 000 times round
/// the earth, far beyond any wheel's life), so the distance in metres and every distance sum of
/// the wear loop stay finite.
pub const MAX_DISTANCE_KM: f64 = 1e7;
/// Smallest RK4 step of the built-in MBS \[ms\] (0.01 ms; a finer step gives no more accuracy
/// and a run of any length would need more steps than fit in a counter).
pub const MIN_STEP_MS: f64 = 0.01;
/// Largest RK4 step of the built-in MBS \[ms\].
pub const MAX_STEP_MS: f64 = 5.0;
/// Smallest lateral step of the built-in MBS's contact-geometry table \[mm\] (1 µm: its
/// −12 … 12 mm range then has 24 001 positions; finer would be below the profiles' resolution).
pub const MIN_CONTACT_STEP_MM: f64 = 1e-3;
/// Largest lateral step of the contact-geometry table \[mm\].
pub const MAX_CONTACT_STEP_MM: f64 = 1.0;

/// `v` (in the unit of the field `what`, e.g. km) within `[lo, hi]`, converted by `factor` to
/// SI; the converted value is checked to be finite too (the bounds are stated in the error).
/// `lo = 0` is an open bound (`> 0`).
fn in_range_si(v: f64, what: &str, unit: &str, lo: f64, hi: f64, factor: f64) -> Result<f64> {
    let si = v * factor;
    let above = if lo == 0.0 { v > 0.0 } else { v >= lo };
    if v.is_finite() && above && v <= hi && si.is_finite() && si > 0.0 {
        Ok(si)
    } else {
        let open = if lo == 0.0 { "(" } else { "[" };
        bail!("{what} must lie in {open}{lo}, {hi}] {unit}, got {v:e}")
    }
}

/// `v` if finite and > 0, else an error naming `what` (the set loaders' and `[rail_wear]`'s).
pub(crate) fn positive(v: f64, what: &str) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        bail!("{what} must be a finite value > 0, got {v}")
    }
}

/// `v` if finite and >= 0, else an error naming `what`.
pub(crate) fn non_negative(v: f64, what: &str) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        bail!("{what} must be a finite value >= 0, got {v}")
    }
}

fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        && !s.starts_with('.')
}

fn parse(text: &str, name: &str, base: &Path, stem: &str) -> Result<SimSet> {
    let raw: RawSet = from_toml(text, name)?;
    // Errors found after deserialising name the file, the key's line and the key.
    let doc = Doc::new(text, name);
    let at = |k: &str| doc.at(k);
    let rel = |p: &str| -> PathBuf {
        let p = Path::new(p);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        }
    };
    let mut warnings = Vec::new();
    let wheel = match (&raw.profile, &raw.profiles) {
        (Some(p), None) if raw.per_wheel => WheelSpec::PerWheel(vec![rel(p); WHEELS]),
        (Some(p), None) => WheelSpec::One(rel(p)),
        (None, Some(v)) => {
            if v.len() != WHEELS {
                bail!(
                    "{}: needs {WHEELS} wheel profiles (1L, 1R, … 4R), found {}",
                    at("profiles"),
                    v.len()
                );
            }
            WheelSpec::PerWheel(v.iter().map(|p| rel(p)).collect())
        }
        (Some(_), Some(_)) => bail!(
            "{}: give either `profile` or `profiles`, not both",
            at("profiles")
        ),
        (None, None) => bail!("{name}: missing the wheel profile (`profile = \"FILE\"`)"),
    };
    if raw.rail.is_empty() {
        bail!("{name}: at least one `[[rail]]` profile is needed");
    }
    if raw.rail.len() > usize::from(u16::MAX) {
        bail!("{}: too many rail profiles", doc.loc("rail"));
    }
    let mut rails = Vec::new();
    for (i, r) in raw.rail.iter().enumerate() {
        let path = rel(&r.file);
        let inclination = crate::setup::effective_inclination(r.canted, r.inclination.as_deref())
            .with_context(|| {
            let k = if r.inclination.is_some() {
                "inclination"
            } else {
                "canted"
            };
            format!("{}: rail {i}: {k}", doc.loc(&format!("rail.{i}.{k}")))
        })?;
        let rname = r.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map_or_else(|| format!("rail{i}"), |s| s.to_string_lossy().into_owned())
        });
        if !valid_name(&rname) {
            let k = if r.name.is_some() { "name" } else { "file" };
            bail!(
                "{}: rail {i}: name '{rname}' may only contain letters, digits, '-', '_', '.'",
                doc.loc(&format!("rail.{i}.{k}"))
            );
        }
        rails.push(RailSpec {
            name: rname,
            path,
            inclination,
            canted: r.canted,
        });
    }
    let track = TrackSpec {
        gauge: positive(raw.track.gauge_mm.unwrap_or(1435.0), &at("track.gauge_mm"))? * 1e-3,
        flange_back: positive(
            raw.track.flange_back_mm.unwrap_or(1360.0),
            &at("track.flange_back_mm"),
        )? * 1e-3,
        measure_rail: rail_index(raw.track.measure_rail.unwrap_or(0), &rails)
            .with_context(|| at("track.measure_rail"))?,
    };
    let d = Material::default();
    let material = MaterialSpec {
        young: positive(
            raw.material.young_gpa.unwrap_or(d.young() * 1e-9),
            &at("material.young_gpa"),
        )? * 1e9,
        poisson: raw.material.poisson.unwrap_or(d.poisson),
        hardness: positive(
            raw.material.hardness_gpa.unwrap_or(DEFAULT_HARDNESS * 1e-9),
            &at("material.hardness_gpa"),
        )? * 1e9,
    };
    if !(material.poisson.is_finite() && (0.0..0.5).contains(&material.poisson)) {
        bail!(
            "{} must lie in [0, 0.5), got {}",
            at("material.poisson"),
            material.poisson
        );
    }
    let wear = wear_spec(&raw.wear, &doc)?;
    let step = StepLimits {
        max_depth: positive(
            raw.step.max_depth_mm.unwrap_or(0.1),
            &at("step.max_depth_mm"),
        )? * 1e-3,
        max_distance: in_range_si(
            raw.step.max_distance_km.unwrap_or(1500.0),
            &at("step.max_distance_km"),
            "km",
            0.0,
            MAX_DISTANCE_KM,
            1e3,
        )?,
        flange_tracking: raw.step.flange_tracking.unwrap_or(true),
    };
    let d = WearLimits::default();
    let limits = WearLimits {
        qr_min: positive(
            raw.limits.qr_min_mm.unwrap_or(d.qr_min * 1e3),
            &at("limits.qr_min_mm"),
        )? * 1e-3,
        sd_min: positive(
            raw.limits.sd_min_mm.unwrap_or(d.sd_min * 1e3),
            &at("limits.sd_min_mm"),
        )? * 1e-3,
        sh_max: positive(
            raw.limits.sh_max_mm.unwrap_or(d.sh_max * 1e3),
            &at("limits.sh_max_mm"),
        )? * 1e-3,
        stop: raw.limits.stop.unwrap_or(d.stop),
    };
    let smoothing = Smoothing {
        wear: non_negative(
            raw.smoothing.wear_mm.unwrap_or(DEFAULT_SMOOTH_WEAR * 1e3),
            &at("smoothing.wear_mm"),
        )? * 1e-3,
        profile: non_negative(
            raw.smoothing
                .profile_mm
                .unwrap_or(DEFAULT_SMOOTH_PROFILE * 1e3),
            &at("smoothing.profile_mm"),
        )? * 1e-3,
    };
    let sample_length = raw
        .sample_length
        .map(|v| positive(v, &at("sample_length")))
        .transpose()?;
    let target_distance = in_range_si(
        raw.target_distance_km,
        &at("target_distance_km"),
        "km",
        0.0,
        MAX_DISTANCE_KM,
        1e3,
    )?;
    let (mbs, default_seed) = mbs_spec(&raw.mbs, &rel, &doc)?;
    if let (MbsSpec::External(x), WheelSpec::PerWheel(_)) = (&mbs, &wheel) {
        if x.argv.iter().any(|a| a.contains("{wheel}")) {
            bail!(
                "{} uses {{wheel}}, but the set has per-wheel profiles: pass {{wheel_1L}} … \
                 {{wheel_4R}} (one file per wheel) instead",
                at("mbs.command")
            );
        }
    }
    if raw.curve.is_empty() {
        bail!("{name}: no `[[curve]]` type curves");
    }
    let mut curves = Vec::new();
    for (i, sc) in raw.curve.iter().enumerate() {
        let c = sc.get_ref();
        let cs = curve_spec(c, i, &rails, default_seed, &rel, &mut warnings, &doc)?;
        if curves.iter().any(|o: &CurveSpec| o.name == cs.name) {
            bail!(
                "{}: curve '{}': duplicate curve name",
                doc.loc(&format!("curve.{i}.name")),
                c.name
            );
        }
        if cs.step.is_some() && !matches!(mbs, MbsSpec::Builtin(_)) {
            bail!(
                "{}: curve '{}': step_ms is an option of the built-in MBS, not of `kind = \"external\"`",
                doc.loc(&format!("curve.{i}.step_ms")),
                c.name
            );
        }
        curves.push(cs);
    }
    let sum: f64 = curves.iter().map(|c| c.weight).sum();
    if !(sum > 0.0 && sum.is_finite()) {
        bail!("{name}: the curve weights sum to {sum}, need > 0");
    }
    if (sum - 1.0).abs() > 1e-9 {
        warnings.push(format!(
            "{name}: the curve weights sum to {sum}, not 1: normalised (each divided by {sum})"
        ));
        for c in &mut curves {
            c.weight /= sum;
        }
    }
    let curve_names: Vec<String> = curves.iter().map(|c| c.name.clone()).collect();
    let rail_wear = crate::wearloop::rail::rail_wear_spec(
        raw.rail_wear.as_ref(),
        &step,
        &smoothing,
        &curve_names,
        &doc,
    )?;
    let set = SimSet {
        name: raw.name.clone().unwrap_or_else(|| stem.to_string()),
        path: PathBuf::new(),
        vehicle: rel(&raw.vehicle),
        wheel,
        rails,
        material,
        wear,
        step,
        limits,
        smoothing,
        sample_length,
        target_distance,
        symmetric: raw.symmetric,
        track,
        mbs,
        rail_wear,
        curves,
        warnings,
    };
    let mut names = std::collections::BTreeSet::new();
    for c in set.cases() {
        if !names.insert(c.name.clone()) {
            bail!(
                "{name}: two simulation cases are named '{}' (rename a curve)",
                c.name
            );
        }
    }
    for w in &set.warnings {
        eprintln!("warning: {w}");
    }
    Ok(set)
}

fn wear_spec(w: &RawWear, doc: &Doc) -> Result<WearSpec> {
    match w.map.as_deref().unwrap_or("jendel") {
        "jendel" => {
            if let Some(k) = [
                ("k_dry", &w.k_dry),
                ("k_man_made", &w.k_man_made),
                ("k_natural", &w.k_natural),
            ]
            .iter()
            .find_map(|(k, v)| v.is_some().then_some(k))
            {
                bail!(
                    "{}: `map = \"jendel\"` takes no k values (use `map = \"custom\"`)",
                    doc.at(&format!("wear.{k}"))
                );
            }
        }
        "custom" => {
            if w.k_dry.is_none() || w.k_man_made.is_none() || w.k_natural.is_none() {
                bail!(
                    "{}: `map = \"custom\"` needs k_dry, k_man_made and k_natural (4 values each)",
                    doc.at("wear.map")
                );
            }
        }
        other => bail!(
            "{}: expected \"jendel\" or \"custom\", found '{other}'",
            doc.at("wear.map")
        ),
    }
    let d = WearMap::DRY;
    let mut maps = [
        WearMap::jendel(Lubrication::Dry),
        WearMap::jendel(Lubrication::ManMade),
        WearMap::jendel(Lubrication::Natural),
    ];
    // Lubrication factors of Jendel's map (dry/11, dry/5.5 by default; the same division, so
    // the default maps are bit-identical to `WearMap::jendel`).
    for (i, div, key) in [
        (1, w.man_made_divisor, "man_made_divisor"),
        (2, w.natural_divisor, "natural_divisor"),
    ] {
        if let Some(div) = div {
            if w.k_dry.is_some() {
                bail!(
                    "{}: `map = \"custom\"` gives k per lubrication, a divisor does not apply",
                    doc.at(&format!("wear.{key}"))
                );
            }
            let div = positive(div, &doc.at(&format!("wear.{key}")))?;
            maps[i].k = [d.k[0] / div, d.k[1] / div, d.k[2] / div, d.k[3] / div];
        }
    }
    // Scale of the map (calibration, sensitivity): every k × `scale` × `scale_kR`; ×1.0 is exact,
    // so the default (all 1) leaves the maps bit-identical.
    let scale = non_negative(w.scale.unwrap_or(1.0), &doc.at("wear.scale"))?;
    let mut region = [1.0; 4];
    for (r, (v, key)) in region.iter_mut().zip([
        (w.scale_k1, "scale_k1"),
        (w.scale_k2, "scale_k2"),
        (w.scale_k3, "scale_k3"),
        (w.scale_k4, "scale_k4"),
    ]) {
        *r = non_negative(v.unwrap_or(1.0), &doc.at(&format!("wear.{key}")))?;
    }
    for ((m, k), kname) in maps
        .iter_mut()
        .zip([w.k_dry, w.k_man_made, w.k_natural])
        .zip(["k_dry", "k_man_made", "k_natural"])
    {
        m.pressure_ratio = w.pressure_ratio.unwrap_or(d.pressure_ratio);
        m.v_low = w.v_low.unwrap_or(d.v_low);
        m.v_high = w.v_high.unwrap_or(d.v_high);
        if let Some(k) = k {
            m.k = k;
        }
        for (k, r) in m.k.iter_mut().zip(region) {
            *k *= scale * r;
        }
        m.validate().map_err(|e| {
            // The first key given of those the map is made of (the section when none is).
            let key = [
                (kname, k.is_some()),
                ("pressure_ratio", w.pressure_ratio.is_some()),
                ("v_low", w.v_low.is_some()),
                ("v_high", w.v_high.is_some()),
            ]
            .iter()
            .find(|(_, given)| *given)
            .map_or("wear".to_string(), |(k, _)| format!("wear.{k}"));
            anyhow!(
                "{}: wear: invalid map {m:?}: {e} (need k >= 0, pressure_ratio > 0, 0 <= v_low <= v_high)",
                doc.loc(&key)
            )
        })?;
    }
    Ok(WearSpec { maps })
}

fn mbs_spec(m: &RawMbs, rel: &dyn Fn(&str) -> PathBuf, doc: &Doc) -> Result<(MbsSpec, u64)> {
    let at = |k: &str| doc.at(&format!("mbs.{k}"));
    let seed = m.seed.unwrap_or(1);
    let kind = m.kind.as_deref().unwrap_or("builtin");
    let builtin_only = [
        ("step_ms", m.step_ms.is_some()),
        ("flange_step_ms", m.flange_step_ms.is_some()),
        ("creep_grid", m.creep_grid.is_some()),
        ("contact_step_mm", m.contact_step_mm.is_some()),
    ];
    let external_only = [
        ("command", m.command.is_some()),
        ("timeout_s", m.timeout_s.is_some()),
        ("profile_format", m.profile_format.is_some()),
        ("mapping", m.mapping.is_some()),
    ];
    match kind {
        "builtin" => {
            if let Some((k, _)) = external_only.iter().find(|(_, s)| *s) {
                bail!(
                    "{} is an option of `kind = \"external\"`, not of the built-in MBS",
                    at(k)
                );
            }
            let step = m.step_ms.unwrap_or(crate::sim::vehicle::DEFAULT_STEP * 1e3);
            let step_s = in_range_si(step, &at("step_ms"), "ms", MIN_STEP_MS, MAX_STEP_MS, 1e-3)?;
            let flange_step = m
                .flange_step_ms
                .map(|f| {
                    in_range_si(
                        f,
                        &at("flange_step_ms"),
                        "ms",
                        MIN_STEP_MS,
                        MAX_STEP_MS,
                        1e-3,
                    )
                })
                .transpose()?;
            let creep_grid = match m.creep_grid.as_deref().unwrap_or("default") {
                "default" => CreepGridChoice::Default,
                "coarse" => CreepGridChoice::Coarse,
                o => bail!(
                    "{}: expected \"default\" or \"coarse\", found '{o}'",
                    at("creep_grid")
                ),
            };
            let contact_step = in_range_si(
                m.contact_step_mm.unwrap_or(0.1),
                &at("contact_step_mm"),
                "mm",
                MIN_CONTACT_STEP_MM,
                MAX_CONTACT_STEP_MM,
                1e-3,
            )?;
            Ok((
                MbsSpec::Builtin(BuiltinMbs {
                    step: step_s,
                    flange_step,
                    seed,
                    creep_grid,
                    contact_step,
                }),
                seed,
            ))
        }
        "external" => {
            if let Some((k, _)) = builtin_only.iter().find(|(_, s)| *s) {
                bail!(
                    "{} is an option of the built-in MBS, not of `kind = \"external\"`",
                    at(k)
                );
            }
            let command = m.command.clone().ok_or_else(|| {
                anyhow!(
                    "{}: `kind = \"external\"` needs `command = \"...\"`",
                    at("kind")
                )
            })?;
            let argv = shell_words::split(&command).map_err(|e| {
                anyhow!(
                    "{}: cannot split '{command}' into arguments: {}",
                    at("command"),
                    wearcore::error::chain(&e)
                )
            })?;
            if argv.is_empty() {
                bail!("{} is empty", at("command"));
            }
            check_placeholders(&argv).with_context(|| doc.loc("mbs.command"))?;
            let timeout = positive(m.timeout_s.unwrap_or(DEFAULT_TIMEOUT), &at("timeout_s"))?;
            let profile_format = match m.profile_format.as_deref().unwrap_or("prw") {
                "prw" => ProfileFormat::Prw,
                "two-column" => ProfileFormat::TwoColumn,
                o => bail!(
                    "{}: expected \"prw\" or \"two-column\", found '{o}'",
                    at("profile_format")
                ),
            };
            let mapping = match &m.mapping {
                None => ColumnMapping::identity(),
                Some(MappingRef::File(f)) => {
                    ColumnMapping::read(&rel(f)).with_context(|| doc.at("mbs.mapping"))?
                }
                Some(MappingRef::Inline(raw)) => {
                    ColumnMapping::from_raw(raw, &format!("{}: [mbs.mapping]", doc.name()))?
                }
            };
            Ok((
                MbsSpec::External(Box::new(ExternalMbs {
                    command,
                    argv,
                    timeout: Duration::from_secs_f64(timeout),
                    profile_format,
                    mapping,
                })),
                seed,
            ))
        }
        o => bail!(
            "{}: expected \"builtin\" or \"external\", found '{o}'",
            at("kind")
        ),
    }
}

/// Highest speed of a type curve \[km/h\] (`speed_kmh`): 540 km/h = 150 m/s, the largest speed a
/// look-up table stores (`wearcore::table::format::limits::SPEED`); it lies below the 600 km/h
/// of the front ends ([`crate::bounds::MAX_SPEED_KMH`]), so a set's speed is refused when the
/// set is read, not when its table is built.
pub const MAX_CURVE_SPEED_KMH: f64 = 540.0;
const _: () = assert!(MAX_CURVE_SPEED_KMH <= crate::bounds::MAX_SPEED_KMH);
/// Smallest radius of a type curve \[m\]: 10 m, the look-up table's largest curvature 0.1 1/m
/// (`wearcore::table::format::limits::CURVATURE`).
pub const MIN_RADIUS_M: f64 = 10.0;

#[allow(clippy::too_many_arguments)]
fn curve_spec(
    c: &RawCurve,
    i: usize,
    rails: &[RailSpec],
    default_seed: u64,
    rel: &dyn Fn(&str) -> PathBuf,
    warnings: &mut Vec<String>,
    doc: &Doc,
) -> Result<CurveSpec> {
    // `FILE: line L: curve 'NAME': KEY`, the line of the key in this curve (of its `[[curve]]`
    // header when the key is absent).
    let at = |k: &str| {
        format!(
            "{}: curve '{}': {k}",
            doc.loc(&format!("curve.{i}.{k}")),
            c.name
        )
    };
    if !valid_name(&c.name) {
        bail!(
            "{}: the name may only contain letters, digits, '-', '_', '.' (it names output files)",
            at("name")
        );
    }
    let radius = match c.radius.0 {
        Some(r) if r.is_finite() && r >= MIN_RADIUS_M => Some(r),
        Some(r) => bail!(
            "{} (m) must be a finite value >= {MIN_RADIUS_M} m (the look-up table's largest \
             curvature is 0.1 1/m), got {r}",
            at("radius")
        ),
        None => None,
    };
    in_range_si(
        c.speed_kmh,
        &at("speed_kmh"),
        "km/h (the look-up table's largest speed is 150 m/s)",
        0.0,
        MAX_CURVE_SPEED_KMH,
        1.0 / 3.6,
    )?;
    // `/ 3.6`, not `· (1/3.6)`: the two differ in the last bit for some speeds (70 km/h), and the
    // keys of tables written before the bound was added must stay bit-identical
    let speed = c.speed_kmh / 3.6;
    let cant_mm = non_negative(c.cant_mm, &at("cant_mm"))?;
    if radius.is_none() && cant_mm != 0.0 {
        bail!(
            "{} must be 0 on straight track, got {cant_mm}",
            at("cant_mm")
        );
    }
    if cant_mm >= MAX_CANT * 1e3 {
        bail!(
            "{} must be < {} mm, got {cant_mm}",
            at("cant_mm"),
            MAX_CANT * 1e3
        );
    }
    let cant = cant_mm * 1e-3;
    if radius.is_none() && c.transition.is_some() {
        bail!("{}: no transition on straight track", at("transition"));
    }
    let length = positive(c.length, &format!("{} (m)", at("length")))?;
    let curve = TypeCurve {
        radius,
        speed,
        cant,
        curve_length: length,
        transition_length: match c.transition {
            Some(t) => positive(t, &format!("{} (m)", at("transition")))?,
            None => default_transition_length(radius, speed, cant),
        },
        entry_length: positive(
            c.entry.unwrap_or(DEFAULT_ENTRY_LENGTH),
            &format!("{} (m)", at("entry")),
        )?,
        exit_length: positive(
            c.exit.unwrap_or(DEFAULT_EXIT_LENGTH),
            &format!("{} (m)", at("exit")),
        )?,
    };
    curve.validate().map_err(|e| {
        let key = match &e {
            crate::sim::track::TrackError::BadValue { key, .. } => match key.as_str() {
                "speed" => "speed_kmh",
                "cant" => "cant_mm",
                k => k,
            },
            _ => "name",
        };
        anyhow!("{}: {}", at(key), wearcore::error::chain(&e))
    })?;
    let mut mix: Vec<([u16; 2], f64)> = match &c.rail {
        RailChoice::One(r) => {
            let r = rail_index(*r, rails).with_context(|| at("rail"))?;
            vec![([r, r], 1.0)]
        }
        RailChoice::Sides(s) => vec![(
            rail_sides(s, radius.is_some(), rails, "rail").with_context(|| at("rail"))?,
            1.0,
        )],
        RailChoice::Mix(v) => {
            if v.is_empty() {
                bail!("{}: the mix is empty", at("rail"));
            }
            let mut out = Vec::new();
            for (k, m) in v.iter().enumerate() {
                let what = format!("rail mix entry {}", k + 1);
                let loc = || {
                    format!(
                        "{}: curve '{}'",
                        doc.loc(&format!("curve.{i}.rail.{k}")),
                        c.name
                    )
                };
                let r = rail_sides(&m.sides(), radius.is_some(), rails, &what).with_context(loc)?;
                if out.iter().any(|&(j, _)| j == r) {
                    bail!(
                        "{}: {what}: rails [left {}, right {}] appear twice in the mix",
                        loc(),
                        r[0],
                        r[1]
                    );
                }
                out.push((r, positive(m.p, &format!("{}: {what}: p", loc()))?));
            }
            out
        }
    };
    let psum: f64 = mix.iter().map(|m| m.1).sum();
    if (psum - 1.0).abs() > 1e-9 {
        warnings.push(format!(
            "{}: the rail probabilities sum to {psum}, not 1: normalised",
            at("rail")
        ));
        for m in &mut mix {
            m.1 /= psum;
        }
    }
    let friction = positive(c.friction.unwrap_or(0.3), &at("friction"))?;
    if friction > 1.0 {
        bail!("{} must be <= 1, got {friction}", at("friction"));
    }
    let irregularity = match c.irregularity.as_deref().unwrap_or("none") {
        "none" => IrregularitySpec::None,
        "low" => IrregularitySpec::Low,
        "high" => IrregularitySpec::High,
        f => IrregularitySpec::File(rel(f)),
    };
    let lubrication = match &c.lubrication {
        None => [Lubrication::Natural; 2],
        Some(RawLubrication::Both(s)) => [parse_lub(s, &at("lubrication"))?; 2],
        Some(RawLubrication::Sides(s)) => {
            let hl = s.high.is_some() || s.low.is_some();
            let lr = s.left.is_some() || s.right.is_some();
            if hl && lr {
                bail!(
                    "{}: give high/low or left/right, not both",
                    at("lubrication")
                );
            }
            let get = |v: &Option<String>, k: &str| -> Result<Lubrication> {
                match v {
                    Some(v) => parse_lub(v, &at(&format!("lubrication.{k}"))),
                    None => bail!("{}: `{k}` is missing", at("lubrication")),
                }
            };
            if hl {
                if radius.is_none() {
                    bail!(
                        "{}: straight track has no high/low rail; use left/right or one value",
                        at("lubrication")
                    );
                }
                // Left curve: low (inner) rail = left, high (outer) rail = right.
                [get(&s.low, "low")?, get(&s.high, "high")?]
            } else {
                [get(&s.left, "left")?, get(&s.right, "right")?]
            }
        }
    };
    let braking = non_negative(c.braking_ms2.unwrap_or(0.0), &at("braking_ms2"))?;
    if braking > MAX_BRAKING {
        bail!(
            "{} must be <= {MAX_BRAKING} m/s², got {braking}",
            at("braking_ms2")
        );
    }
    let weight = non_negative(c.weight, &at("weight"))?;
    let step = match c.step_ms {
        Some(v) => Some(in_range_si(
            v,
            &at("step_ms"),
            "ms",
            MIN_STEP_MS,
            MAX_STEP_MS,
            1e-3,
        )?),
        None => None,
    };
    Ok(CurveSpec {
        name: c.name.clone(),
        curve,
        rails: mix,
        friction,
        irregularity,
        seed: c.seed.unwrap_or(default_seed),
        lubrication,
        braking,
        weight,
        step,
    })
}

/// `[left, right]` rail indices of `{ rail }`, `{ high, low }` (curves only: a left curve's
/// low rail is the left one) or `{ left, right }`.
fn rail_sides(s: &RawRailSides, curve: bool, rails: &[RailSpec], what: &str) -> Result<[u16; 2]> {
    let idx = |v: Option<u64>, k: &str| -> Result<u16> {
        match v {
            Some(i) => rail_index(i, rails).with_context(|| format!("{what}.{k}")),
            None => bail!("{what}: `{k}` is missing"),
        }
    };
    let one = s.rail.is_some();
    let hl = s.high.is_some() || s.low.is_some();
    let lr = s.left.is_some() || s.right.is_some();
    match (one, hl, lr) {
        (true, false, false) => {
            let i = idx(s.rail, "rail")?;
            Ok([i, i])
        }
        (false, true, false) => {
            if !curve {
                bail!("{what}: straight track has no high/low rail; use left/right or `rail`");
            }
            Ok([idx(s.low, "low")?, idx(s.high, "high")?])
        }
        (false, false, true) => Ok([idx(s.left, "left")?, idx(s.right, "right")?]),
        (false, false, false) => {
            bail!("{what}: expected `rail = INDEX`, `high`/`low` or `left`/`right` rail indices")
        }
        _ => bail!("{what}: give one of `rail`, `high`/`low` or `left`/`right`, not several"),
    }
}

fn rail_index(i: u64, rails: &[RailSpec]) -> Result<u16> {
    if (i as usize) < rails.len() {
        Ok(i as u16)
    } else {
        bail!(
            "rail {i} does not exist: the set has {} rail profile(s) (index 0..{})",
            rails.len(),
            rails.len() - 1
        )
    }
}
