//! Passenger-coach model of the built-in vehicle–track simulation (docs/simulation.md, "Vehicle
//! model"): a car body on two two-axle bogies, 15 lateral degrees of freedom plus 18 track and
//! vertical ones, tabulated wheel–rail contact ([`ContactTable`], [`CreepTable`]), RK4
//! integration (default step 2 ms; steps end on the samples and on the kinks of the
//! right-hand side, multirate sub-steps of the wheelsets near flange contact on request;
//! [`simulate`]).
//!
//! # Degrees of freedom and frames
//! Track frame of docs/conventions.md (x forward, y left, z up). Every body is described in the
//! track-following frame at its **own** track coordinate: body `i` sits at `s_c + x_i`, where
//! `s_c` is the car-body centre and `x_i` its fixed longitudinal offset (wheelsets
//! `L + a, L − a, −L + a, −L − a`, bogies `±L`, car body 0; `L` bogie semi-distance, `a`
//! semi-wheelbase). State (index in brackets): wheelset `i = 0..4` lateral `y` \[2i\] and yaw `ψ`
//! \[2i+1\]; bogie `j = 0..2` lateral \[8+2j\] and yaw \[9+2j\]; car body lateral \[12\], yaw \[13\] and
//! roll \[14\] (roll about +x lifts the left side). Positions are relative to the track centre
//! line; yaw is relative to the local track tangent. Wheelset roll and vertical position follow
//! from the contact constraint (the table's geometry functions) and carry no inertia; the
//! wheelset's vertical position follows the vertical level (and the rail on a flexible track).
//! Extra DOFs ([`NEXTRA`], index `15 + i`): rail lateral, track-piece lateral and rail vertical
//! per wheelset (flexible track, [`TrackParams`]; frozen on a rigid track), bogie bounce and
//! pitch, car-body bounce and pitch (vertical model: the primary/secondary vertical suspension
//! turns the vertical level into dynamic wheel loads). Bogie roll is not modelled.
//!
//! # Relative kinematics
//! With `H(s)` the track heading, the track centre line at `s + x` seen from the frame at `s` is
//! displaced laterally by `o = x (H(s+x) − H(s))/2` (exact on a circle, `κx²/2`) and rotated by
//! `ΔH = H(s+x) − H(s)`. A body at `x` relative to its supporting body (lateral `y_b`, yaw `ψ_b`)
//! is displaced by `d_y = y + o − (y_b + ψ_b x)` and rotated by `d_ψ = ψ + ΔH − ψ_b`; for the
//! secondary suspension the car body's roll adds `h_cs φ_c` to its lateral position at the
//! secondary plane (`h_cs` height of the car-body centre of gravity above the secondary plane).
//!
//! # Forces
//! Quasi-static pseudo-force `−m a_u(s_i)` on every body (`a_u = V²κ − g sin φ_cant`,
//! track.rs). Wheel loads `Q = m_tot g/8 ∓ ΔQ + N_dyn/2` with `ΔQ = a_u Σ(m h)/(8 b0)` (outer
//! wheel loaded) and the dynamic wheelset load `N_dyn = m_w z̈_w + P` of the vertical model. Contact geometry by [`ContactTable::lookup`] at the wheelset's displacement relative
//! to the rails (minus the lateral alignment irregularity), normal loads by [`split_load`]
//! (vertical basis), creepages (field-side patch frame of every wheel, σ = +1 left, −1 right):
//!
//! * `ξ = 1 − r/r_s − σ b (ψ̇/V + κ)`,
//! * `η = σ (ẏ − V ψ)/(V cos γ)`,
//! * `φ = −sin γ / r_s + σ (ψ̇/V + κ) cos γ`,
//!
//! with the lateral arm `b = b0 + y_wheel` and the spin radius `r_s = V/Ω` of the freely rolling
//! wheelset (pitch equilibrium `Σ r_i Fx_i = 0` over its contacts, solved per evaluation; with
//! braking, [`SimOptions::braking`], the braked wheelset's spin solves `Σ Fx_i = −m_tot a/4`
//! instead, docs/simulation.md "Braking"); creep forces by [`CreepTable::lookup`] with the Hertz
//! semi-axes `a = a1 N^{1/3}`, `b = b1 N^{1/3}`. Derivation and sign checks: docs/simulation.md.
//! Track-frame forces on the wheelset: lateral `−σ N sin γ + σ F_y cos γ`, yaw moment
//! `−σ b F_x + σ M_z cos γ`.

use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};
use serde::Deserialize;
use wearcore::math;
use wearcore::normal::hertz::Material;

use super::tables::{
    split_load, ContactTable, CreepPatch, CreepTable, LoadBasis, TablePoint, STATE_POINTS,
};
use super::track::{Irregularity, TrackFlexibility, TrackLayout, GRAVITY};
use crate::record::{ContactResult, SampleRecord, WHEEL_NAMES};

/// Number of lateral vehicle degrees of freedom (the state of [`Vehicle::generalized_forces`]
/// and of the quasi-static oracle).
pub const NDOF: usize = 15;
/// Number of additional degrees of freedom of the time integration (track flexibility and the
/// vertical model): rail lateral \[0..4\], track-piece lateral \[4..8\], rail vertical \[8..12\] per
/// wheelset; bogie bounce \[12, 13\], bogie pitch \[14, 15\], car-body bounce \[16\] and pitch
/// \[17\]. Their index in the full position vector is `NDOF + i`.
pub const NEXTRA: usize = 18;
/// Positions of the full model (`NDOF + NEXTRA`).
pub const NQ: usize = NDOF + NEXTRA;
/// Track coordinate step of the central differences of the vertical level (slope and
/// curvature, for the wheelset's vertical velocity and acceleration) \[m\].
pub const LEVEL_DIFF_STEP: f64 = 0.25;
/// Contact angle above which a contact counts as a flange contact \[rad\] (≈ 29°;
/// [`Vehicle::near_flange`]).
pub const FLANGE_ANGLE: f64 = 0.5;
/// Default integration step \[s\] (classical RK4).
pub const DEFAULT_STEP: f64 = 2e-3;
/// Speed-proportional cap of the step \[s²/m\]: the step used is at most `STEP_PER_SPEED · V`
/// (2 ms at 65 km/h). The creep damping of the wheelsets (`≈ 2 f22/(V m_w)`, the stiffest
/// modes) grows as `1/V`, so the stable RK4 step shrinks ∝ `V` at low speed.
pub const STEP_PER_SPEED: f64 = 1.1e-4;
/// Every wheelset's wheel–rail forces evaluated.
const ALL: [bool; 4] = [true; 4];
/// Masses \[kg\].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Masses {
    /// Car body.
    pub car_body: f64,
    /// One bogie frame.
    pub bogie: f64,
    /// One wheelset.
    pub wheelset: f64,
}

/// Moments of inertia \[kg·m²\] about the body's centre of gravity.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inertias {
    /// Car body roll (about x).
    pub car_body_roll: f64,
    /// Car body yaw (about z).
    pub car_body_yaw: f64,
    /// Bogie frame yaw.
    pub bogie_yaw: f64,
    /// Wheelset yaw.
    pub wheelset_yaw: f64,
    /// Car body pitch (about y; vertical model). Default 1.97e6 (reference.md §10, Manchester
    /// benchmark vehicle 1).
    #[serde(default = "default_car_body_pitch")]
    pub car_body_pitch: f64,
    /// Bogie frame pitch (vertical model). Default 1476 (reference.md §10, benchmark bogie).
    #[serde(default = "default_bogie_pitch")]
    pub bogie_pitch: f64,
}

fn default_car_body_pitch() -> f64 {
    1.97e6
}
fn default_bogie_pitch() -> f64 {
    1476.0
}

/// Track flexibility of the model (section `[track]`, optional; docs/simulation.md "Track
/// flexibility"). GENSYS-style moving track pieces, one under every wheelset: the two rails move
/// together laterally (`y_r`, mass `rail_lateral_mass`) on the rail–track springs/dampers
/// (`kyrt`, `cyrt` per rail, two in parallel) to a track piece (`y_t`, mass `track_mass`) on the
/// track–ground spring/damper (`kytg`, `cytg`); vertically the rails (`z_r`, mass
/// `rail_vertical_mass`, carrying the wheelset) sit on `kzrt`, `czrt` per rail to a fixed base.
/// An absent section or infinite stiffnesses mean a rigid track (the default).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackParams {
    /// Rail–track lateral stiffness per rail \[N/m\] (`inf` = rigid).
    pub kyrt: f64,
    /// Rail–track lateral damping per rail \[N·s/m\].
    pub cyrt: f64,
    /// Rail–track vertical stiffness per rail \[N/m\] (`inf` = rigid).
    pub kzrt: f64,
    /// Rail–track vertical damping per rail \[N·s/m\].
    pub czrt: f64,
    /// Track–ground lateral stiffness per track piece \[N/m\] (`inf` = rigid).
    pub kytg: f64,
    /// Track–ground lateral damping per track piece \[N·s/m\].
    pub cytg: f64,
    /// Lateral mass of the two rails moving with one wheelset \[kg\].
    pub rail_lateral_mass: f64,
    /// Lateral mass of one track piece (sleepers, ballast share) \[kg\].
    pub track_mass: f64,
    /// Vertical mass of the two rails under one wheelset \[kg\] (moves with the wheelset).
    pub rail_vertical_mass: f64,
}

impl Default for TrackParams {
    fn default() -> Self {
        let r = TrackFlexibility::rigid();
        Self {
            kyrt: r.kyrt,
            cyrt: r.cyrt,
            kzrt: r.kzrt,
            czrt: r.czrt,
            kytg: r.kytg,
            cytg: r.cytg,
            rail_lateral_mass: 200.0,
            track_mass: 1000.0,
            rail_vertical_mass: 200.0,
        }
    }
}

impl TrackParams {
    /// The spring–damper parameters.
    pub fn flexibility(&self) -> TrackFlexibility {
        TrackFlexibility {
            kyrt: self.kyrt,
            cyrt: self.cyrt,
            kzrt: self.kzrt,
            czrt: self.czrt,
            kytg: self.kytg,
            cytg: self.cytg,
        }
    }

    /// Track lateral degrees of freedom active (`kyrt` and `kytg` finite).
    pub fn lateral_flexible(&self) -> bool {
        self.kyrt.is_finite()
    }

    /// Rail vertical degrees of freedom active (`kzrt` finite).
    pub fn vertical_flexible(&self) -> bool {
        self.kzrt.is_finite()
    }

    /// Static lateral rail deflection per newton of lateral wheelset force on the rails
    /// (series springs `1/(2 kyrt) + 1/kytg`) \[m/N\].
    pub fn lateral_compliance(&self) -> f64 {
        1.0 / (2.0 * self.kyrt) + 1.0 / self.kytg
    }
}

/// Primary suspension, per axle box (two per wheelset).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Primary {
    /// Longitudinal stiffness \[N/m\].
    pub kx: f64,
    /// Lateral stiffness \[N/m\].
    pub ky: f64,
    /// Vertical stiffness \[N/m\] (vertical model).
    pub kz: f64,
    /// Longitudinal damping \[N·s/m\].
    pub cx: f64,
    /// Lateral damping \[N·s/m\].
    pub cy: f64,
    /// Vertical damping \[N·s/m\] (vertical model).
    pub cz: f64,
    /// Lateral semi-spacing of the axle boxes \[m\].
    pub semi_spacing: f64,
}

/// Secondary suspension, per bogie.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Secondary {
    /// Longitudinal stiffness per side \[N/m\].
    pub kx: f64,
    /// Lateral stiffness per side \[N/m\].
    pub ky: f64,
    /// Vertical stiffness per side \[N/m\] (car-body roll, bounce and pitch).
    pub kz: f64,
    /// Vertical damping per side \[N·s/m\] (car-body roll, bounce and pitch).
    pub cz: f64,
    /// Lateral damper, one per bogie \[N·s/m\].
    pub lateral_damper: f64,
    /// Yaw damper, one per side \[N·s/m\].
    pub yaw_damper: f64,
    /// Lateral semi-spacing of the yaw dampers \[m\].
    pub yaw_damper_semi_spacing: f64,
    /// Lateral semi-spacing of the secondary springs \[m\].
    pub semi_spacing: f64,
}

/// Dimensions \[m\].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dimensions {
    /// Bogie-centre semi-distance `L`.
    pub bogie_semi_distance: f64,
    /// Bogie semi-wheelbase `a`.
    pub semi_wheelbase: f64,
    /// Half the lateral distance of the nominal contact points `b0`.
    pub contact_semi_spacing: f64,
    /// Nominal rolling radius `r0`.
    pub nominal_radius: f64,
    /// Height of the car-body centre of gravity above the top of rail.
    pub car_body_cog_height: f64,
    /// Height of the bogie-frame centre of gravity above the top of rail.
    pub bogie_cog_height: f64,
    /// Height of the secondary suspension plane (lateral force line) above the top of rail.
    pub secondary_height: f64,
}

/// Vehicle parameters (file `fixtures/vehicles/coach.toml`; SI units).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleParams {
    /// Wheel–rail friction coefficient μ.
    pub friction: f64,
    /// Masses.
    pub mass: Masses,
    /// Inertias.
    pub inertia: Inertias,
    /// Primary suspension.
    pub primary: Primary,
    /// Secondary suspension.
    pub secondary: Secondary,
    /// Dimensions.
    pub geometry: Dimensions,
    /// Track flexibility (optional section; default rigid).
    #[serde(default)]
    pub track: TrackParams,
}

/// An invalid vehicle value: its key (dotted, as in the file) and the message.
struct Invalid {
    key: &'static str,
    message: String,
}

/// The keys of the `[track]` section whose values [`TrackParams::flexibility`] checks.
const TRACK_KEYS: [&str; 6] = [
    "track.kyrt",
    "track.kzrt",
    "track.kytg",
    "track.cyrt",
    "track.czrt",
    "track.cytg",
];

impl VehicleParams {
    /// Parses and validates TOML text (`name` is used in error messages). Errors name the file,
    /// the line and the key: `NAME: line L: invalid vehicle: `KEY` must be …, got VALUE`.
    pub fn from_toml_str(text: &str, name: &str) -> Result<Self> {
        let p: Self = crate::toml_read::from_toml(text, name)
            .map_err(|e| anyhow::anyhow!("{e} (invalid vehicle)"))?;
        p.check().map_err(|e| {
            let doc = crate::toml_read::Doc::new(text, name);
            anyhow::anyhow!("{}: invalid vehicle: {}", doc.loc(e.key), e.message)
        })?;
        Ok(p)
    }

    /// Reads and validates a TOML file.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Checks every value (finite; masses, inertias, stiffnesses and dimensions > 0; dampings
    /// ≥ 0; geometric consistency). Errors name the key.
    pub fn validate(&self) -> Result<()> {
        self.check().map_err(|e| anyhow::anyhow!("{}", e.message))
    }

    /// [`Self::validate`] with the key (dotted, as in the file) of the first invalid value.
    fn check(&self) -> std::result::Result<(), Invalid> {
        let bail = |key: &'static str, message: String| Err(Invalid { key, message });
        let pos = |k: &'static str, v: f64| -> std::result::Result<(), Invalid> {
            if !(v.is_finite() && v > 0.0) {
                return bail(k, format!("`{k}` must be a finite number > 0, got {v}"));
            }
            Ok(())
        };
        let nonneg = |k: &'static str, v: f64| -> std::result::Result<(), Invalid> {
            if !(v.is_finite() && v >= 0.0) {
                return bail(k, format!("`{k}` must be a finite number >= 0, got {v}"));
            }
            Ok(())
        };
        pos("friction", self.friction)?;
        let (m, i, p, s, g) = (
            &self.mass,
            &self.inertia,
            &self.primary,
            &self.secondary,
            &self.geometry,
        );
        pos("mass.car_body", m.car_body)?;
        pos("mass.bogie", m.bogie)?;
        pos("mass.wheelset", m.wheelset)?;
        pos("inertia.car_body_roll", i.car_body_roll)?;
        pos("inertia.car_body_yaw", i.car_body_yaw)?;
        pos("inertia.bogie_yaw", i.bogie_yaw)?;
        pos("inertia.wheelset_yaw", i.wheelset_yaw)?;
        pos("inertia.car_body_pitch", i.car_body_pitch)?;
        pos("inertia.bogie_pitch", i.bogie_pitch)?;
        let t = &self.track;
        t.flexibility().validate().map_err(|e| {
            let key = match &e {
                crate::sim::track::TrackError::BadValue { key, .. } => {
                    TRACK_KEYS.iter().find(|k| k[6..] == **key).copied()
                }
                _ => None,
            };
            Invalid {
                key: key.unwrap_or("track"),
                message: format!("track.{}", wearcore::error::chain(&e)),
            }
        })?;
        if t.kyrt.is_finite() != t.kytg.is_finite() {
            return bail(
                if t.kyrt.is_finite() {
                    "track.kyrt"
                } else {
                    "track.kytg"
                },
                "`track.kyrt` and `track.kytg` must both be finite (flexible) or both infinite"
                    .into(),
            );
        }
        pos("track.rail_lateral_mass", t.rail_lateral_mass)?;
        pos("track.track_mass", t.track_mass)?;
        pos("track.rail_vertical_mass", t.rail_vertical_mass)?;
        pos("primary.kx", p.kx)?;
        pos("primary.ky", p.ky)?;
        pos("primary.kz", p.kz)?;
        nonneg("primary.cx", p.cx)?;
        nonneg("primary.cy", p.cy)?;
        nonneg("primary.cz", p.cz)?;
        pos("primary.semi_spacing", p.semi_spacing)?;
        pos("secondary.kx", s.kx)?;
        pos("secondary.ky", s.ky)?;
        pos("secondary.kz", s.kz)?;
        nonneg("secondary.cz", s.cz)?;
        nonneg("secondary.lateral_damper", s.lateral_damper)?;
        nonneg("secondary.yaw_damper", s.yaw_damper)?;
        pos(
            "secondary.yaw_damper_semi_spacing",
            s.yaw_damper_semi_spacing,
        )?;
        pos("secondary.semi_spacing", s.semi_spacing)?;
        pos("geometry.bogie_semi_distance", g.bogie_semi_distance)?;
        pos("geometry.semi_wheelbase", g.semi_wheelbase)?;
        pos("geometry.contact_semi_spacing", g.contact_semi_spacing)?;
        pos("geometry.nominal_radius", g.nominal_radius)?;
        pos("geometry.car_body_cog_height", g.car_body_cog_height)?;
        pos("geometry.bogie_cog_height", g.bogie_cog_height)?;
        pos("geometry.secondary_height", g.secondary_height)?;
        if g.semi_wheelbase >= g.bogie_semi_distance {
            return bail(
                "geometry.semi_wheelbase",
                "`geometry.semi_wheelbase` must be smaller than `geometry.bogie_semi_distance`"
                    .into(),
            );
        }
        if g.secondary_height >= g.car_body_cog_height {
            return bail(
                "geometry.secondary_height",
                "`geometry.secondary_height` must lie below `geometry.car_body_cog_height`".into(),
            );
        }
        let roll_stiffness = 4.0 * s.kz * s.semi_spacing * s.semi_spacing;
        let overturn = m.car_body * GRAVITY * (g.car_body_cog_height - g.secondary_height);
        if roll_stiffness <= overturn {
            return bail(
                "secondary.kz",
                format!(
                    "`secondary.kz`: car-body roll unstable (roll stiffness {roll_stiffness:.4e} \
                     N·m/rad <= m g h = {overturn:.4e} N·m/rad)"
                ),
            );
        }
        Ok(())
    }

    /// Total mass \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.mass.car_body + 2.0 * self.mass.bogie + 4.0 * self.mass.wheelset
    }
}

/// Lookup tables and material of a run.
#[derive(Debug, Clone, Copy)]
pub struct SimTables<'a> {
    /// Contact geometry of each wheelset's wheel pair on the rails (wheelsets 1…4; the same
    /// table four times when all wheels have one profile). The tables must share one lateral
    /// grid ([`ContactTableParams`]).
    pub contact: [&'a ContactTable; 4],
    /// Creep forces.
    pub creep: &'a CreepTable,
    /// Elastic material of wheel and rail (Kalker coefficients).
    pub material: Material,
}

/// Options of [`simulate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimOptions {
    /// Integration step \[s\] (default [`DEFAULT_STEP`]): the largest step.
    pub step: f64,
    /// Sub-step \[s\] of the wheelsets in or near flange contact ([`Vehicle::flange_mask`])
    /// inside a multirate step of `step` (`None` = plain RK4 steps of `step` throughout). The
    /// loaded flange makes the wheelset's lateral motion a stiff oscillation (≈ 150 Hz on the
    /// worn high rail) that RK4 at 2 ms damps (docs/simulation.md "Time integration and
    /// output").
    pub flange_step: Option<f64>,
    /// Track coordinate of the car-body centre at `t = 0` \[m\] (default 0).
    pub start: f64,
    /// Track coordinate of the car-body centre at the end \[m\] (default: the layout's length).
    pub end: Option<f64>,
    /// Running distance between samples \[m\] (default: one wheel revolution `2π r0`).
    pub sample_spacing: Option<f64>,
    /// Initial lateral displacement of the wheelsets 1…4 \[m\] (default 0; a disturbance for
    /// stability runs, [`critical_speed`](super::stability::critical_speed)).
    pub initial_lateral: [f64; 4],
    /// Braking deceleration by the coach's disc brakes \[m/s²\] (default 0 = free rolling;
    /// [`Vehicle::with_braking`]). Quasi-steady: the speed stays the layout's.
    pub braking: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            step: DEFAULT_STEP,
            flange_step: None,
            start: 0.0,
            end: None,
            sample_spacing: None,
            initial_lateral: [0.0; 4],
            braking: 0.0,
        }
    }
}

/// Loaded contacts of one wheel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelResult {
    /// Number of loaded contacts.
    pub n: usize,
    /// Contacts (first `n` used), ordered by `y_wheel`.
    pub contacts: [ContactResult; STATE_POINTS],
}

impl WheelResult {
    /// The loaded contacts.
    pub fn contacts(&self) -> &[ContactResult] {
        &self.contacts[..self.n]
    }
}

/// Wheel–rail state of one wheelset.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetResult {
    /// Track coordinate \[m\].
    pub s: f64,
    /// `[left, right]`.
    pub wheels: [WheelResult; 2],
    /// Total lateral wheel–rail force on the wheelset (track frame) \[N\].
    pub force_y: f64,
    /// Total wheel–rail yaw moment on the wheelset \[N·m\].
    pub moment_z: f64,
    /// `true` if the contact table was evaluated outside its grid.
    pub out_of_range: bool,
    /// Spin radius `r_s = V/Ω` of the freely rolling wheelset \[m\] (pitch equilibrium).
    pub spin_radius: f64,
    /// Secant slope `dΣrFx/du` of the last free-rolling iteration (`u = r0/r_s − 1`; NaN if
    /// none was taken) \[N·m\]; with braking the slope of `r0 (Σ Fx + F_b)`.
    pub spin_slope: f64,
    /// Sum of the longitudinal creep forces on the wheels `Σ Fx_i` (patch frames) \[N\]:
    /// ≈ 0 when free rolling, `−m_tot a/4` when braked.
    pub force_x: f64,
    /// Brake torque on the wheelset `T = −Σ r_i Fx_i` (pitch equilibrium; 0 when free rolling,
    /// positive when braking) \[N·m\].
    pub brake_torque: f64,
    /// Vertical wheel loads `[left, right]` used for the load split \[N\].
    pub wheel_loads: [f64; 2],
    /// Lateral rail displacement under the wheelset (0 on rigid track) \[m\].
    pub rail_y: f64,
    /// Wheel–rail relative lateral displacement `y − y_rail − alignment(s)` \[m\]: the argument
    /// of the contact geometry, reported as `eta` (method.md: "relative wheel–rail lateral
    /// displacement").
    pub y_rel: f64,
}

/// Error of a force evaluation whose wheelset left the contact table (flange climbing, or an
/// unstable step); [`critical_speed`](super::stability::critical_speed) counts it as unstable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutOfContactTable {
    /// Wheelset (1-based, leading first).
    pub wheelset: usize,
    /// Its track coordinate \[m\].
    pub s: f64,
    /// Its lateral displacement relative to the rails \[m\].
    pub y: f64,
}

impl std::fmt::Display for OutOfContactTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "wheelset {} at s = {:.3} m: lateral displacement {:.2} mm relative to the rails \
             lies outside the contact table (flange climbing, or an unstable step)",
            self.wheelset,
            self.s,
            self.y * 1e3
        )
    }
}

impl std::error::Error for OutOfContactTable {}

/// Track and vertical state seen by one wheelset's contact.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct RailState {
    /// Lateral rail displacement.
    y: f64,
    /// Dynamic part of the wheelset's vertical load (both wheels) \[N\].
    load: f64,
}

/// The assembled model: parameters, track, tables. See the module docs.
#[derive(Debug, Clone)]
pub struct Vehicle<'a> {
    params: VehicleParams,
    layout: &'a TrackLayout,
    irregularity: Option<&'a Irregularity>,
    tables: SimTables<'a>,
    /// Longitudinal offsets: wheelsets 0..4, bogies 4..6, car body 6.
    x: [f64; 7],
    mass: [f64; NDOF],
    /// Generalised masses of the extra DOFs (rail vertical: rail + wheelset).
    xmass: [f64; NEXTRA],
    /// Extra DOFs that are frozen (rigid track).
    frozen: [bool; NEXTRA],
    wheel_load: f64,
    mass_height: f64,
    /// Brake force per wheelset `F_b = m_tot a / 4` \[N\] (0: free rolling).
    brake_force: f64,
}

/// Offsets of the bodies: wheelsets, bogies, car body.
fn offsets(p: &VehicleParams) -> [f64; 7] {
    let (l, a) = (p.geometry.bogie_semi_distance, p.geometry.semi_wheelbase);
    [l + a, l - a, -l + a, -l - a, l, -l, 0.0]
}

impl<'a> Vehicle<'a> {
    /// Assembles the model (validates the parameters).
    pub fn new(
        params: &VehicleParams,
        layout: &'a TrackLayout,
        irregularity: Option<&'a Irregularity>,
        tables: SimTables<'a>,
    ) -> Result<Self> {
        params.validate()?;
        let (m, i) = (&params.mass, &params.inertia);
        let mut mass = [0.0; NDOF];
        for w in 0..4 {
            mass[2 * w] = m.wheelset;
            mass[2 * w + 1] = i.wheelset_yaw;
        }
        for b in 0..2 {
            mass[8 + 2 * b] = m.bogie;
            mass[9 + 2 * b] = i.bogie_yaw;
        }
        mass[12] = m.car_body;
        mass[13] = i.car_body_yaw;
        mass[14] = i.car_body_roll;
        let t = &params.track;
        let mut xmass = [0.0; NEXTRA];
        let mut frozen = [false; NEXTRA];
        for w in 0..4 {
            xmass[w] = t.rail_lateral_mass;
            xmass[4 + w] = t.track_mass;
            xmass[8 + w] = t.rail_vertical_mass + m.wheelset;
            frozen[w] = !t.lateral_flexible();
            frozen[4 + w] = !t.lateral_flexible();
            frozen[8 + w] = !t.vertical_flexible();
        }
        xmass[12] = m.bogie;
        xmass[13] = m.bogie;
        xmass[14] = i.bogie_pitch;
        xmass[15] = i.bogie_pitch;
        xmass[16] = m.car_body;
        xmass[17] = i.car_body_pitch;
        let g = &params.geometry;
        Ok(Self {
            params: params.clone(),
            layout,
            irregularity,
            tables,
            x: offsets(params),
            mass,
            xmass,
            frozen,
            wheel_load: params.total_mass() * GRAVITY / 8.0,
            mass_height: m.car_body * g.car_body_cog_height
                + 2.0 * m.bogie * g.bogie_cog_height
                + 4.0 * m.wheelset * g.nominal_radius,
            brake_force: 0.0,
        })
    }

    /// The model braked at the deceleration `a` \[m/s²\] (docs/simulation.md, "Braking"): every
    /// wheelset carries the brake torque that makes its longitudinal creep forces sum to
    /// `−F_b = −m_tot a / 4` (disc brakes on all four axles, equal shares). Quasi-steady: the
    /// speed stays the layout's; the longitudinal inertia of the bodies and the pitch load
    /// transfer (front wheelsets loaded, rear ones unloaded) are not modelled. `a = 0` is the
    /// free-rolling model, bit for bit. Errors: `a` negative or not finite, or
    /// `a ≥ μ g` (the adhesion needed, `a/g`, reaches the friction coefficient).
    pub fn with_braking(mut self, a: f64) -> Result<Self> {
        if !(a.is_finite() && a >= 0.0) {
            bail!("braking deceleration must be a finite value >= 0 m/s², got {a}");
        }
        if a >= self.params.friction * GRAVITY {
            bail!(
                "braking {a} m/s² needs an adhesion a/g = {:.3} that reaches the friction \
                 coefficient {} (no steady braking)",
                a / GRAVITY,
                self.params.friction
            );
        }
        self.brake_force = self.params.total_mass() * a / 4.0;
        Ok(self)
    }

    /// Brake force per wheelset `F_b = m_tot a / 4` \[N\] (0 when free rolling).
    pub fn brake_force(&self) -> f64 {
        self.brake_force
    }

    /// Parameters.
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// Track layout.
    pub fn layout(&self) -> &TrackLayout {
        self.layout
    }

    /// Generalised masses (mass or inertia of every DOF, state order).
    pub fn masses(&self) -> [f64; NDOF] {
        self.mass
    }

    /// Longitudinal offsets of wheelsets (0..4), bogies (4..6) and car body (6) \[m\].
    pub fn offsets(&self) -> [f64; 7] {
        self.x
    }

    /// Lateral range `(from, to)` common to the wheelsets' contact tables \[m\].
    pub fn contact_grid(&self) -> (f64, f64) {
        self.tables
            .contact
            .iter()
            .map(|t| {
                let g = t.params().grid;
                (g.from, g.at(t.len().saturating_sub(1)))
            })
            .fold((f64::NEG_INFINITY, f64::INFINITY), |(a, b), (f, t)| {
                (a.max(f), b.min(t))
            })
    }

    /// Static wheel load `m_tot g / 8` \[N\].
    pub fn static_wheel_load(&self) -> f64 {
        self.wheel_load
    }

    /// Lateral alignment at `s` \[m\] (0 without irregularity).
    fn alignment(&self, s: f64) -> f64 {
        self.irregularity.map_or(0.0, |r| r.at(s).0)
    }

    /// Vertical level at `s`, its slope and curvature along the track (central differences
    /// with [`LEVEL_DIFF_STEP`]); zeros without irregularity.
    fn level(&self, s: f64) -> (f64, f64, f64) {
        match self.irregularity {
            None => (0.0, 0.0, 0.0),
            Some(r) => {
                let d = LEVEL_DIFF_STEP;
                let (z0, zm, zp) = (r.at(s).1, r.at(s - d).1, r.at(s + d).1);
                (z0, (zp - zm) / (2.0 * d), (zp - 2.0 * z0 + zm) / (d * d))
            }
        }
    }

    /// `true` if a wheel of any wheelset is in or near flange contact at car-body position
    /// `s_c` and state `x` (the `(q, v)` of the integration): its contact table tracks a point
    /// with a contact angle above [`FLANGE_ANGLE`] (i.e. within the table's tracking separation,
    /// 0.5 mm of vertical gap, of the contact; [`ContactTableParams::separation`]).
    pub fn near_flange(&self, s_c: f64, x: &[f64; 2 * NQ]) -> bool {
        self.flange_mask(s_c, x).iter().any(|&b| b)
    }

    /// Per wheelset: `true` if a wheel of wheelset `w` is in or near flange contact
    /// ([`Self::near_flange`]).
    pub fn flange_mask(&self, s_c: f64, x: &[f64; 2 * NQ]) -> [bool; 4] {
        core::array::from_fn(|w| {
            let s = s_c + self.x[w];
            let rail_y = if self.frozen[w] { 0.0 } else { x[NDOF + w] };
            let y_rel = x[2 * w] - rail_y - self.alignment(s);
            self.tables.contact.get(w).is_some_and(|t| {
                t.lookup(y_rel)
                    .wheels
                    .iter()
                    .any(|ws| ws.points().iter().any(|p| p.angle.abs() > FLANGE_ANGLE))
            })
        })
    }

    /// Largest step \[s\] for which the explicit RK4 integration of the track DOFs is safely
    /// stable (`1/ω_max` of the stiffest track mode: `|λh| ≤ 1` against RK4's limit 2.8);
    /// infinite on rigid track.
    pub fn track_step_limit(&self) -> f64 {
        let t = &self.params.track;
        let pr = &self.params.primary;
        let mut w2 = 0.0_f64;
        if t.lateral_flexible() {
            w2 = w2.max(2.0 * t.kyrt / t.rail_lateral_mass);
            w2 = w2.max((2.0 * t.kyrt + t.kytg) / t.track_mass);
        }
        if t.vertical_flexible() {
            w2 = w2.max((2.0 * t.kzrt + 2.0 * pr.kz) / self.xmass[8]);
        }
        if w2 > 0.0 {
            1.0 / math::sqrt(w2)
        } else {
            f64::INFINITY
        }
    }

    /// Wheel–rail forces of wheelset `w` at track coordinate `s` with lateral displacement `y`,
    /// yaw `psi` and their rates.
    pub fn wheelset_contact(
        &self,
        w: usize,
        s: f64,
        y: f64,
        psi: f64,
        dy: f64,
        dpsi: f64,
    ) -> Result<WheelsetResult> {
        self.wheelset_contact_from(w, s, y, psi, dy, dpsi, RailState::default(), None)
    }

    /// [`Self::wheelset_contact`] with the free-rolling iteration started at `hint` =
    /// `(u, slope)` of a previous solution (`u = r0/r_s − 1`, `slope = dΣrFx/du`).
    #[allow(clippy::too_many_arguments)]
    fn wheelset_contact_from(
        &self,
        w: usize,
        s: f64,
        y: f64,
        psi: f64,
        dy: f64,
        dpsi: f64,
        rail: RailState,
        hint: Option<(f64, f64)>,
    ) -> Result<WheelsetResult> {
        let p = &self.params;
        let v = self.layout.speed();
        let kappa = self.layout.curvature(s);
        let au = self.layout.uncompensated_lateral_acceleration(s);
        let r0 = p.geometry.nominal_radius;
        let b0 = p.geometry.contact_semi_spacing;
        let dq = au * self.mass_height / (8.0 * b0);
        let y_rel = y - rail.y - self.alignment(s);
        let table = self
            .tables
            .contact
            .get(w)
            .ok_or_else(|| anyhow!("wheelset {w} does not exist (4 wheelsets)"))?;
        let state = table.lookup(y_rel);
        // The lateral creepage refers to the nominal track: the rail's lateral velocity is not
        // subtracted (with the light rail body the creep damping 2 f22/(V m_r) would be a mode of
        // ≈ 5000 /s, far beyond the explicit step; docs/simulation.md "Track flexibility").
        let mut out = WheelsetResult {
            s,
            out_of_range: state.out_of_range,
            rail_y: rail.y,
            y_rel,
            ..WheelsetResult::default()
        };
        // Loaded contacts of both wheels: (wheel, point, load, a, b).
        let mut list = [(0usize, TablePoint::default(), 0.0, 0.0, 0.0); 2 * STATE_POINTS];
        let mut cnt = 0;
        for (k, ws) in state.wheels.iter().enumerate() {
            let sigma = if k == 0 { 1.0 } else { -1.0 };
            let q = self.wheel_load - sigma * dq + 0.5 * rail.load;
            if q <= 0.0 {
                bail!(
                    "wheel {} unloaded (load transfer or dynamic unloading exceeds the static load) at s = {s:.3} m",
                    if k == 0 { "left" } else { "right" }
                );
            }
            out.wheel_loads[k] = q;
            let split = split_load(ws, q, LoadBasis::Vertical)?;
            for ((pt, &n), &c3) in ws.points().iter().zip(split.loads()).zip(&split.load_cbrt) {
                if n > 0.0 {
                    if let Some(slot) = list.get_mut(cnt) {
                        *slot = (k, *pt, n, pt.hertz_a1 * c3, pt.hertz_b1 * c3);
                        cnt += 1;
                    }
                }
            }
        }
        let list = &list[..cnt];
        // Per contact, once per evaluation: the prepared creep patch, sin/cos γ and the
        // creepage parts that do not depend on the spin.
        let yaw_rate = dpsi / v + kappa;
        let mut prep = [(CreepPatch::default(), 0.0, 0.0, 0.0, 0.0, 0.0); 2 * STATE_POINTS];
        for (slot, &(k, pt, n, a, b)) in prep.iter_mut().zip(list) {
            let sigma = if k == 0 { 1.0 } else { -1.0 };
            let (sg, cg) = (math::sin(pt.angle), math::cos(pt.angle));
            let patch = self
                .tables
                .creep
                .patch(a, b, n, p.friction, &self.tables.material)?;
            let eta = sigma * (dy - v * psi) / (v * cg);
            *slot = (
                patch,
                sigma * (b0 + pt.y_wheel) * yaw_rate,
                eta,
                sg,
                sigma * yaw_rate * cg,
                cg,
            );
        }
        // Creep forces for the wheelset spin Ω = V/r_s; returns Σ r_i Fx_i (the pitch moment)
        // when free rolling, r0 (Σ Fx_i + F_b) when braked (docs/simulation.md "Braking": the
        // brake torque is whatever makes the creep forces sum to −F_b; r0 keeps the units and
        // the tolerance of the free-rolling case).
        // Creepages as `creepages()`: ξ = 1 − r/r_s − σ b (ψ̇/V + κ), η = σ(ẏ − Vψ)/(V cos γ),
        // φ = −sin γ/r_s + σ (ψ̇/V + κ) cos γ.
        let brake = self.brake_force;
        let mut forces = [[0.0; 3]; 2 * STATE_POINTS];
        let mut creeps = [[0.0; 3]; 2 * STATE_POINTS];
        let eval = |r_s: f64,
                    forces: &mut [[f64; 3]; 2 * STATE_POINTS],
                    creeps: &mut [[f64; 3]; 2 * STATE_POINTS]|
         -> Result<f64> {
            let mut m = 0.0;
            let mut fx = 0.0;
            for (i, (&(_, pt, _, _, _), &(patch, xi_yaw, eta, sg, phi_yaw, _))) in
                list.iter().zip(prep.iter()).enumerate()
            {
                let c = [
                    1.0 - pt.rolling_radius / r_s - xi_yaw,
                    eta,
                    -sg / r_s + phi_yaw,
                ];
                let f = self.tables.creep.eval(&patch, c)?;
                forces[i] = [f.fx, f.fy, f.mz];
                creeps[i] = c;
                m += pt.rolling_radius * f.fx;
                fx += f.fx;
            }
            Ok(if brake == 0.0 { m } else { r0 * (fx + brake) })
        };
        // Free rolling (docs/simulation.md): the spin radius r_s solves Σ r_i Fx_i = 0; Σ r Fx
        // increases monotonically with Ω = V/r_s. Illinois regula falsi on u = r0/r_s − 1.
        let mut slope_out = f64::NAN;
        let r_s = {
            let tol = 1e-6 * self.wheel_load * r0;
            let mut g = |u: f64| eval(r0 / (1.0 + u), &mut forces, &mut creeps);
            // Start at the previous solution of this wheelset (warm start) or at u = 0.
            let u_start = hint.map_or(0.0, |h| h.0);
            let (mut ua, mut ga) = (u_start, g(u_start)?);
            if ga.abs() <= tol || list.is_empty() {
                r0 / (1.0 + u_start)
            } else {
                // Linear-theory slope dΣrFx/du ≈ Σ r² G a b C11 / r0 (C11 ≈ 4.5) as first step.
                let gm = self.tables.material.shear_modulus;
                let slope: f64 = list
                    .iter()
                    .map(|&(_, pt, _, a, b)| {
                        pt.rolling_radius * pt.rolling_radius * gm * a * b * 4.5
                    })
                    .sum::<f64>()
                    / r0;
                // The previous secant slope is a better first step when warm-starting.
                let slope = match hint {
                    Some((_, sl)) if sl.is_finite() && sl > 0.0 => sl,
                    _ => slope,
                };
                // Fast path: plain secant from (0, g0) and the linear-theory step (ξ and φ are
                // exactly linear in u, so g is smooth and monotone); usually 2–3 evaluations.
                let mut fast = None;
                {
                    let (mut u0, mut g0) = (ua, ga);
                    let mut u1 = ua - ga / slope;
                    let mut g1 = g(u1)?;
                    for _ in 0..8 {
                        if g1.abs() <= tol {
                            fast = Some(u1);
                            if g1 != g0 && u1 != u0 {
                                slope_out = (g1 - g0) / (u1 - u0);
                            }
                            break;
                        }
                        if g1 == g0 || !u1.is_finite() || u1.abs() > 0.1 {
                            break;
                        }
                        let u2 = u1 - g1 * (u1 - u0) / (g1 - g0);
                        (u0, g0) = (u1, g1);
                        u1 = u2;
                        g1 = g(u1)?;
                    }
                }
                if let Some(u) = fast {
                    r0 / (1.0 + u)
                } else {
                    let mut ub = ua - ga / slope;
                    let mut gb = g(ub)?;
                    let mut guard = 0;
                    // Secant steps (limited) until the root is bracketed.
                    while gb * ga > 0.0 && gb.abs() > tol {
                        let sec = if gb != ga {
                            ub - gb * (ub - ua) / (gb - ga)
                        } else {
                            f64::NAN
                        };
                        let dir = ub - ua;
                        let un = if sec.is_finite() && (sec - ub) * dir > 0.0 {
                            ub + (sec - ub).clamp(-4.0 * dir.abs(), 4.0 * dir.abs())
                        } else {
                            ub + 2.0 * dir
                        };
                        ua = ub;
                        ga = gb;
                        ub = un;
                        gb = g(ub)?;
                        guard += 1;
                        if guard > 60 || ub.abs() > 0.5 {
                            if brake != 0.0 {
                                bail!(
                                    "wheelset spin: the brake force {brake:.0} N exceeds the \
                                     adhesion of wheelset {} at s = {s:.3} m",
                                    w + 1
                                );
                            }
                            bail!("wheelset spin: no pitch equilibrium at s = {s:.3} m");
                        }
                    }
                    // Illinois regula falsi in the bracket.
                    let mut side = 0;
                    let mut u = ub;
                    let mut g_u = gb;
                    for _ in 0..100 {
                        if g_u.abs() <= tol || (ub - ua).abs() < 1e-15 {
                            break;
                        }
                        u = ub - gb * (ub - ua) / (gb - ga);
                        g_u = g(u)?;
                        if g_u * gb < 0.0 {
                            ua = ub;
                            ga = gb;
                            side = 0;
                        } else {
                            if side == 1 {
                                ga *= 0.5;
                            }
                            side = 1;
                        }
                        ub = u;
                        gb = g_u;
                    }
                    r0 / (1.0 + u)
                }
            }
        };
        // `forces`/`creeps` hold the last evaluation, which is the one at `r_s`.
        out.spin_radius = r_s;
        out.spin_slope = slope_out;
        for (i, (&(k, pt, n, a, b), &(_, _, _, sg, _, cg))) in
            list.iter().zip(prep.iter()).enumerate()
        {
            let sigma = if k == 0 { 1.0 } else { -1.0 };
            let f = forces[i];
            out.force_y += -sigma * n * sg + sigma * f[1] * cg;
            out.force_x += f[0];
            out.brake_torque -= pt.rolling_radius * f[0];
            out.moment_z += -sigma * (b0 + pt.y_wheel) * f[0] + sigma * f[2] * cg;
            let wr = &mut out.wheels[k];
            if let Some(c) = wr.contacts.get_mut(wr.n) {
                *c = ContactResult {
                    normal: n,
                    creep: creeps[i],
                    force: f,
                    y_wheel: pt.y_wheel,
                    angle: pt.angle,
                    rolling_radius: pt.rolling_radius,
                    a,
                    b,
                };
                wr.n += 1;
            }
        }
        Ok(out)
    }

    /// Generalised forces (state order) at car-body position `s_c` for positions `q` and
    /// velocities `v`; optionally the wheel–rail state of the four wheelsets.
    pub fn generalized_forces(
        &self,
        s_c: f64,
        q: &[f64; NDOF],
        v: &[f64; NDOF],
        contacts: Option<&mut [WheelsetResult; 4]>,
    ) -> Result<[f64; NDOF]> {
        let qa: [f64; NQ] = core::array::from_fn(|i| if i < NDOF { q[i] } else { 0.0 });
        let va: [f64; NQ] = core::array::from_fn(|i| if i < NDOF { v[i] } else { 0.0 });
        let f = self.forces_full(s_c, &qa, &va, contacts, None, ALL)?;
        Ok(core::array::from_fn(|i| f[i]))
    }

    /// Generalised forces of the full model (`NQ` positions `q` and velocities `v`: the lateral
    /// vehicle DOFs followed by the extra DOFs of [`NEXTRA`]); frozen extra DOFs (rigid track)
    /// get zero force.
    pub fn full_forces(
        &self,
        s_c: f64,
        q: &[f64; NQ],
        v: &[f64; NQ],
        contacts: Option<&mut [WheelsetResult; 4]>,
    ) -> Result<[f64; NQ]> {
        self.forces_full(s_c, q, v, contacts, None, ALL)
    }

    /// [`Self::full_forces`]; `hints[w]` holds `(u, slope)` of the free-rolling iteration of
    /// wheelset `w` (NaN `u` = none; warm start) and is updated. Only the wheelsets with
    /// `active[w]` get their wheel–rail forces (the others' wheelset and rail lateral forces lack
    /// them; used by the multirate step, [`multirate_step`]).
    fn forces_full(
        &self,
        s_c: f64,
        q: &[f64; NQ],
        v: &[f64; NQ],
        mut contacts: Option<&mut [WheelsetResult; 4]>,
        mut hints: Option<&mut [(f64, f64); 4]>,
        active: [bool; 4],
    ) -> Result<[f64; NQ]> {
        let p = &self.params;
        let speed = self.layout.speed();
        let mut f = [0.0; NQ];
        let s: [f64; 7] = core::array::from_fn(|i| s_c + self.x[i]);
        // Vertical model (before the wheel–rail forces, which need the dynamic loads).
        let (e, ev) = (NDOF, NDOF);
        let tr = &p.track;
        let pr = &p.primary;
        let se = &p.secondary;
        let mut rail = [RailState::default(); 4];
        for w in 0..4 {
            let b = w / 2;
            let xr = self.x[w] - self.x[4 + b];
            let (zl, zl1, zl2) = self.level(s[w]);
            let (zr, vzr) = (q[e + 8 + w], v[ev + 8 + w]);
            let (zw, vzw) = (zl + zr, speed * zl1 + vzr);
            // Primary compression (wheelset up relative to the bogie point above it; pitch
            // θ positive about +y lowers the front: z(x) = z_b − θ x).
            let comp = zw - (q[e + 12 + b] - q[e + 14 + b] * xr);
            let vcomp = vzw - (v[ev + 12 + b] - v[ev + 14 + b] * xr);
            let pf = 2.0 * pr.kz * comp + 2.0 * pr.cz * vcomp;
            f[e + 12 + b] += pf;
            f[e + 14 + b] -= xr * pf;
            // Rail (+ wheelset) vertical body; the level's acceleration V² z'' drives the
            // wheelset's inertia.
            let acc_l = speed * speed * zl2;
            let mut acc_r = 0.0;
            if !self.frozen[8 + w] {
                let fr = -p.mass.wheelset * acc_l - pf - 2.0 * tr.kzrt * zr - 2.0 * tr.czrt * vzr;
                f[e + 8 + w] = fr;
                acc_r = fr / self.xmass[8 + w];
            }
            rail[w].load = p.mass.wheelset * (acc_l + acc_r) + pf;
            if !self.frozen[w] {
                rail[w].y = q[e + w];
            }
        }
        for b in 0..2 {
            let xb = self.x[4 + b];
            let comp = q[e + 12 + b] - (q[e + 16] - q[e + 17] * xb);
            let vcomp = v[ev + 12 + b] - (v[ev + 16] - v[ev + 17] * xb);
            let ps = 2.0 * se.kz * comp + 2.0 * se.cz * vcomp;
            f[e + 12 + b] -= ps;
            f[e + 16] += ps;
            f[e + 17] -= xb * ps;
        }
        let head: [f64; 7] = core::array::from_fn(|i| self.layout.heading(s[i]));
        let kap: [f64; 7] = core::array::from_fn(|i| self.layout.curvature(s[i]));
        let au: [f64; 7] =
            core::array::from_fn(|i| self.layout.uncompensated_lateral_acceleration(s[i]));
        // Quasi-static pseudo-forces.
        for w in 0..4 {
            f[2 * w] -= self.mass[2 * w] * au[w];
        }
        for b in 0..2 {
            f[8 + 2 * b] -= self.mass[8 + 2 * b] * au[4 + b];
        }
        f[12] -= self.mass[12] * au[6];
        // Wheel–rail forces.
        for w in 0..4 {
            if !active[w] {
                continue;
            }
            let hint = hints.as_deref().map(|h| h[w]).filter(|h| h.0.is_finite());
            let r = self.wheelset_contact_from(
                w,
                s[w],
                q[2 * w],
                q[2 * w + 1],
                v[2 * w],
                v[2 * w + 1],
                rail[w],
                hint,
            )?;
            if let Some(h) = hints.as_deref_mut() {
                let u = r0_over(self.params.geometry.nominal_radius, r.spin_radius);
                let sl = if r.spin_slope.is_finite() {
                    r.spin_slope
                } else {
                    h[w].1
                };
                h[w] = (u, sl);
            }
            if r.out_of_range {
                return Err(anyhow::Error::new(OutOfContactTable {
                    wheelset: w + 1,
                    s: s[w],
                    y: q[2 * w] - rail[w].y - self.alignment(s[w]),
                }));
            }
            f[2 * w] += r.force_y;
            f[2 * w + 1] += r.moment_z;
            // Flexible track: the wheel–rail lateral force acts on the rails with opposite sign;
            // rails on the track piece (two rail–track spring/dampers in parallel), track piece on
            // the ground.
            if !self.frozen[w] {
                let (yr, yt) = (q[e + w], q[e + 4 + w]);
                let (vr, vt) = (v[ev + w], v[ev + 4 + w]);
                let frt = 2.0 * tr.kyrt * (yr - yt) + 2.0 * tr.cyrt * (vr - vt);
                f[e + w] += -r.force_y - frt;
                f[e + 4 + w] += frt - tr.kytg * yt - tr.cytg * vt;
            }
            if let Some(c) = contacts.as_deref_mut() {
                c[w] = r;
            }
        }
        // Primary suspension: wheelset w on bogie w / 2.
        let pr = &p.primary;
        let (kpy, cpy) = (2.0 * pr.ky, 2.0 * pr.cy);
        let b1sq = pr.semi_spacing * pr.semi_spacing;
        let (kpp, cpp) = (2.0 * pr.kx * b1sq, 2.0 * pr.cx * b1sq);
        for w in 0..4 {
            let b = w / 2;
            let (iw, ib) = (2 * w, 8 + 2 * b);
            let xr = self.x[w] - self.x[4 + b];
            let dh = head[w] - head[4 + b];
            let dh_rate = speed * (kap[w] - kap[4 + b]);
            let dy = q[iw] + 0.5 * xr * dh - q[ib] - q[ib + 1] * xr;
            let dvy = v[iw] + 0.5 * xr * dh_rate - v[ib] - v[ib + 1] * xr;
            let dpsi = q[iw + 1] + dh - q[ib + 1];
            let dvpsi = v[iw + 1] + dh_rate - v[ib + 1];
            let fy = kpy * dy + cpy * dvy;
            let mz = kpp * dpsi + cpp * dvpsi;
            f[iw] -= fy;
            f[iw + 1] -= mz;
            f[ib] += fy;
            f[ib + 1] += fy * xr + mz;
        }
        // Secondary suspension: bogie b under the car body.
        let se = &p.secondary;
        let g = &p.geometry;
        let h_cs = g.car_body_cog_height - g.secondary_height;
        let bssq = se.semi_spacing * se.semi_spacing;
        let bdsq = se.yaw_damper_semi_spacing * se.yaw_damper_semi_spacing;
        let (ksy, csy) = (2.0 * se.ky, se.lateral_damper);
        let (ksp, csp) = (2.0 * se.kx * bssq, 2.0 * se.yaw_damper * bdsq);
        for b in 0..2 {
            let ib = 8 + 2 * b;
            let xr = self.x[4 + b];
            let dh = head[4 + b] - head[6];
            let dh_rate = speed * (kap[4 + b] - kap[6]);
            let dy = q[ib] + 0.5 * xr * dh - q[12] - q[13] * xr - h_cs * q[14];
            let dvy = v[ib] + 0.5 * xr * dh_rate - v[12] - v[13] * xr - h_cs * v[14];
            let dpsi = q[ib + 1] + dh - q[13];
            let dvpsi = v[ib + 1] + dh_rate - v[13];
            let fy = ksy * dy + csy * dvy;
            let mz = ksp * dpsi + csp * dvpsi;
            f[ib] -= fy;
            f[ib + 1] -= mz;
            f[12] += fy;
            f[13] += fy * xr + mz;
            f[14] += h_cs * fy;
        }
        // Car-body roll: secondary vertical springs/dampers and the overturning moment of the
        // body weight acting above the secondary plane.
        f[14] += -4.0 * se.kz * bssq * q[14] - 4.0 * se.cz * bssq * v[14]
            + p.mass.car_body * GRAVITY * h_cs * q[14];
        Ok(f)
    }

    /// Time derivative of the state `(q, v)` at car-body position `s_c`.
    fn derivative(
        &self,
        s_c: f64,
        x: &[f64; 2 * NQ],
        hints: &mut [(f64, f64); 4],
        active: [bool; 4],
    ) -> Result<[f64; 2 * NQ]> {
        let q: [f64; NQ] = core::array::from_fn(|i| x[i]);
        let v: [f64; NQ] = core::array::from_fn(|i| x[NQ + i]);
        let f = self.forces_full(s_c, &q, &v, None, Some(hints), active)?;
        let mut d = [0.0; 2 * NQ];
        for i in 0..NDOF {
            d[i] = v[i];
            d[NQ + i] = f[i] / self.mass[i];
        }
        for i in 0..NEXTRA {
            if !self.frozen[i] {
                d[NDOF + i] = v[NDOF + i];
                d[NQ + NDOF + i] = f[NDOF + i] / self.xmass[i];
            }
        }
        Ok(d)
    }
}

/// Creepages `[ξ, η, φ]` of one contact in the field-side patch frame of wheel `sigma` (+1 left,
/// −1 right): lateral arm `arm = b0 + y_wheel`, rolling radius `r`, spin radius `r0 = V/Ω` of the
/// wheelset (the nominal radius for a wheelset spinning at `V/r_nominal`), contact
/// angle `gamma`, wheelset `[ẏ, ψ, ψ̇]` relative to the track, speed `v`, track curvature `kappa`
/// (module docs; derivation in docs/simulation.md).
#[allow(clippy::too_many_arguments)]
pub fn creepages(
    sigma: f64,
    arm: f64,
    r: f64,
    r0: f64,
    gamma: f64,
    motion: [f64; 3],
    v: f64,
    kappa: f64,
) -> [f64; 3] {
    let [dy, psi, dpsi] = motion;
    let yaw_rate = dpsi / v + kappa;
    let (sg, cg) = (math::sin(gamma), math::cos(gamma));
    [
        1.0 - r / r0 - sigma * arm * yaw_rate,
        sigma * (dy - v * psi) / (v * cg),
        -sg / r0 + sigma * yaw_rate * cg,
    ]
}

fn push_records(
    out: &mut Vec<SampleRecord>,
    distance: f64,
    time: f64,
    q: &[f64; 2 * NQ],
    contacts: &[WheelsetResult; 4],
) {
    for (w, ws) in contacts.iter().enumerate() {
        for (k, wheel) in ws.wheels.iter().enumerate() {
            for (i, c) in wheel.contacts().iter().enumerate() {
                out.push(SampleRecord {
                    distance,
                    s: ws.s,
                    time,
                    wheel: WHEEL_NAMES[2 * w + k],
                    eta: ws.y_rel,
                    yaw: q[2 * w + 1],
                    contact: i,
                    result: *c,
                    wheel_load: ws.wheel_loads[k],
                    rail_y: ws.rail_y,
                });
            }
        }
    }
}

/// Car-body state at one integration step, for a sensor on the car body
/// ([`simulate_observed`], `sim::sensorlog::body_sensor_log`). Positions relative to the track
/// centre line and the local track tangent (module docs), at the centre of gravity.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyState {
    /// Time \[s\] from the start of the run.
    pub t: f64,
    /// Track coordinate of the car-body centre \[m\].
    pub s: f64,
    /// Lateral displacement `y_c` \[m\].
    pub lateral: f64,
    /// Yaw `ψ_c` relative to the track tangent \[rad\].
    pub yaw: f64,
    /// Roll `φ_c` (about +x: positive lifts the left side; outward in a left curve) \[rad\].
    pub roll: f64,
    /// `ẏ_c` \[m/s\].
    pub lateral_velocity: f64,
    /// `ψ̇_c` (relative to the track tangent; the body's yaw rate is `V κ(s) + ψ̇_c`) \[rad/s\].
    pub yaw_velocity: f64,
    /// `φ̇_c` \[rad/s\].
    pub roll_velocity: f64,
    /// `ÿ_c`, from the model's equations of motion at this state \[m/s²\].
    pub lateral_acceleration: f64,
}

/// Runs the coach over `layout` at the layout's speed from rest in the centred position
/// (docs/simulation.md, "Vehicle model"): classical RK4 with steps of at most `opts.step`
/// (multirate sub-steps of `opts.flange_step` for the wheelsets near flange contact) ending on the samples and the kinks of the
/// right-hand side ("Time integration and output"), one
/// sample per `opts.sample_spacing` of running distance (the first at the start).
pub fn simulate(
    params: &VehicleParams,
    layout: &TrackLayout,
    irregularity: Option<&Irregularity>,
    tables: SimTables<'_>,
    opts: &SimOptions,
) -> Result<Vec<SampleRecord>> {
    simulate_observed(params, layout, irregularity, tables, opts, &mut |_| {})
}

/// [`simulate`] that also hands the car-body state at the start of every integration step to
/// `observe` (in time order; the steps are not equally long, [`simulate`]; the records are
/// bit-identical to [`simulate`]'s).
pub fn simulate_observed(
    params: &VehicleParams,
    layout: &TrackLayout,
    irregularity: Option<&Irregularity>,
    tables: SimTables<'_>,
    opts: &SimOptions,
    observe: &mut dyn FnMut(&BodyState),
) -> Result<Vec<SampleRecord>> {
    let veh = Vehicle::new(params, layout, irregularity, tables)?.with_braking(opts.braking)?;
    let h = opts.step;
    if !(h.is_finite() && h > 0.0 && h <= 5e-3) {
        bail!("integration step must lie in (0, 5 ms], got {h} s");
    }
    let v = layout.speed();
    let end = opts.end.unwrap_or(layout.total_length());
    if !(opts.start.is_finite() && end.is_finite() && end > opts.start) {
        bail!("simulation end must lie after its start");
    }
    let spacing = opts
        .sample_spacing
        .unwrap_or(2.0 * core::f64::consts::PI * params.geometry.nominal_radius);
    if !(spacing.is_finite() && spacing > 0.0) {
        bail!("sample spacing must be > 0");
    }
    let length = end - opts.start;
    let h_max = h.min(STEP_PER_SPEED * v).min(veh.track_step_limit());
    let h_flange = match opts.flange_step {
        None => h_max,
        Some(hf) if hf.is_finite() && hf > 0.0 && hf <= 5e-3 => hf.min(h_max),
        Some(hf) => bail!("flange-contact step must lie in (0, 5 ms], got {hf} s"),
    };
    // Break points of the step sequence in running distance `d = s_c − start`
    // (docs/simulation.md "Time integration and output"): the samples (every `spacing`) and the
    // kinks of the right-hand side in time (a body passing a layout section boundary, a
    // wheelset — or the ± LEVEL_DIFF_STEP points of its level differences — passing an
    // irregularity sample). RK4 loses its order on a step that contains a kink; between break
    // points the steps are equal and ≤ `h_max` (≤ the flange step near flange contact).
    let merge = 1e-6 * v * h_max;
    let kinks = kink_distances(&veh, irregularity, opts.start, length, merge);
    let mut x = [0.0; 2 * NQ];
    for (w, &y0) in opts.initial_lateral.iter().enumerate() {
        if !y0.is_finite() {
            bail!("initial lateral displacement must be finite");
        }
        x[2 * w] = y0;
    }
    let mut out = Vec::new();
    let mut contacts = [WheelsetResult::default(); 4];
    let mut hints = [(f64::NAN, f64::NAN); 4];
    let record = |out: &mut Vec<SampleRecord>,
                  contacts: &mut [WheelsetResult; 4],
                  x: &[f64; 2 * NQ],
                  dist: f64|
     -> Result<()> {
        let q: [f64; NQ] = core::array::from_fn(|i| x[i]);
        let vv: [f64; NQ] = core::array::from_fn(|i| x[NQ + i]);
        veh.forces_full(opts.start + dist, &q, &vv, Some(contacts), None, ALL)?;
        push_records(out, dist, dist / v, x, contacts);
        Ok(())
    };
    record(&mut out, &mut contacts, &x, 0.0)?;
    let mut ki = 0;
    let mut k: u64 = 0;
    loop {
        let a = k as f64 * spacing;
        if a >= length - merge {
            break;
        }
        let next = (k + 1) as f64 * spacing;
        let (b, sample) = if next <= length + merge {
            (next, true)
        } else {
            (length, false)
        };
        let mut d0 = a;
        while ki < kinks.len() && kinks[ki] <= d0 + merge {
            ki += 1;
        }
        loop {
            let d1 = match kinks.get(ki) {
                Some(&kd) if kd < b - merge => {
                    ki += 1;
                    kd
                }
                _ => b,
            };
            // Equal steps of at most `h_max` from `d0` to the break point. A step that starts
            // with a wheelset near flange contact is a multirate step: that wheelset's lateral
            // DOFs take sub-steps of at most the flange step ([`multirate_step`]).
            let m = (math::ceil((d1 - d0) / (v * h_max) - 1e-9) as u64).max(1);
            let hs = (d1 - d0) / (v * m as f64);
            let n_sub = (math::ceil(hs / h_flange - 1e-9) as u64).max(1);
            for j in 0..m {
                let dist = d0 + (d1 - d0) * (j as f64 / m as f64);
                let fast = if h_flange < h_max {
                    veh.flange_mask(opts.start + dist, &x)
                } else {
                    [false; 4]
                };
                if n_sub > 1 && fast.iter().any(|&f| f) {
                    multirate_step(
                        &veh,
                        opts.start + dist,
                        dist / v,
                        hs,
                        n_sub,
                        fast,
                        &mut x,
                        &mut hints,
                        observe,
                    )?;
                } else {
                    rk4_step(
                        &veh,
                        opts.start + dist,
                        dist / v,
                        hs,
                        &mut x,
                        &mut hints,
                        observe,
                    )?;
                }
            }
            d0 = d1;
            if d1 == b {
                break;
            }
        }
        if sample {
            record(&mut out, &mut contacts, &x, b)?;
        }
        k += 1;
    }
    Ok(out)
}

/// Running distances `d = s_c − start` in `(merge, length − merge)`, sorted, at which the
/// right-hand side of the equations of motion has a kink in time (see [`simulate_observed`]);
/// break points closer than `merge` to the previous one are dropped.
fn kink_distances(
    veh: &Vehicle<'_>,
    irregularity: Option<&Irregularity>,
    start: f64,
    length: f64,
    merge: f64,
) -> Vec<f64> {
    let x = veh.offsets();
    let mut k = Vec::new();
    for &xi in &x {
        for bnd in veh.layout().boundaries() {
            k.push(bnd - xi - start);
        }
    }
    if let Some(irr) = irregularity {
        for &xw in &x[..4] {
            for &node in irr.distance() {
                for shift in [-LEVEL_DIFF_STEP, 0.0, LEVEL_DIFF_STEP] {
                    k.push(node + shift - xw - start);
                }
            }
        }
    }
    k.retain(|d| d.is_finite() && *d > merge && *d < length - merge);
    k.sort_by(f64::total_cmp);
    let mut out: Vec<f64> = Vec::with_capacity(k.len());
    for d in k {
        if out.last().is_none_or(|&l| d > l + merge) {
            out.push(d);
        }
    }
    out
}

/// One classical RK4 step of length `h` from `x` at car-body position `s_c` (time `t`); hands
/// the car-body state at its start to `observe`.
fn rk4_step(
    veh: &Vehicle<'_>,
    s_c: f64,
    t: f64,
    h: f64,
    x: &mut [f64; 2 * NQ],
    hints: &mut [(f64, f64); 4],
    observe: &mut dyn FnMut(&BodyState),
) -> Result<()> {
    let v = veh.layout().speed();
    let k1 = veh.derivative(s_c, x, hints, ALL)?;
    observe(&body_state(t, s_c, x, &k1));
    let k2 = veh.derivative(s_c + 0.5 * v * h, &axpy(x, 0.5 * h, &k1), hints, ALL)?;
    let k3 = veh.derivative(s_c + 0.5 * v * h, &axpy(x, 0.5 * h, &k2), hints, ALL)?;
    let k4 = veh.derivative(s_c + v * h, &axpy(x, h, &k3), hints, ALL)?;
    for i in 0..2 * NQ {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    if x.iter().any(|e| !e.is_finite()) {
        bail!("integration diverged at t = {t:.4} s (step {h} s too large?)");
    }
    Ok(())
}

/// The car-body state at the start of a step, for `observe`.
fn body_state(t: f64, s_c: f64, x: &[f64; 2 * NQ], k1: &[f64; 2 * NQ]) -> BodyState {
    BodyState {
        t,
        s: s_c,
        lateral: x[12],
        yaw: x[13],
        roll: x[14],
        lateral_velocity: x[NQ + 12],
        yaw_velocity: x[NQ + 13],
        roll_velocity: x[NQ + 14],
        lateral_acceleration: k1[NQ + 12],
    }
}

/// One multirate RK4 step of length `h` (docs/simulation.md "Time integration and output"):
/// the **fast** DOFs — lateral position and yaw of the wheelsets with `fast[w]` (near flange
/// contact) and, on a flexible track, their rail and track-piece lateral DOFs — take `n_sub`
/// classical RK4 sub-steps of `h / n_sub` with only their own wheel–rail forces
/// evaluated and the slow DOFs extrapolated from the step's start (`q + τ q̇ + τ² q̈/2`,
/// `q̇ + τ q̈`); then the **slow** DOFs take one classical RK4 step of `h` with only the other
/// wheelsets' wheel–rail forces evaluated and the fast DOFs taken from their sub-step
/// trajectory at `h/2` (a sub-step end for even `n_sub`, else RK4's continuous extension in
/// the middle sub-step) and `h`. The fastest-first order is fixed, so the result is
/// deterministic. Hands the car-body state at the start to `observe`.
#[allow(clippy::too_many_arguments)]
fn multirate_step(
    veh: &Vehicle<'_>,
    s_c: f64,
    t: f64,
    h: f64,
    n_sub: u64,
    fast: [bool; 4],
    x: &mut [f64; 2 * NQ],
    hints: &mut [(f64, f64); 4],
    observe: &mut dyn FnMut(&BodyState),
) -> Result<()> {
    let v = veh.layout().speed();
    let k1 = veh.derivative(s_c, x, hints, ALL)?;
    observe(&body_state(t, s_c, x, &k1));
    let mut is_fast = [false; 2 * NQ];
    for (w, _) in fast.iter().enumerate().filter(|(_, &f)| f) {
        let mut idx = [2 * w, 2 * w + 1, usize::MAX, usize::MAX];
        if !veh.frozen[w] {
            idx[2] = NDOF + w;
            idx[3] = NDOF + 4 + w;
        }
        for i in idx.into_iter().filter(|&i| i < NQ) {
            is_fast[i] = true;
            is_fast[NQ + i] = true;
        }
    }
    let slow: [bool; 4] = core::array::from_fn(|w| !fast[w]);
    let x0 = *x;
    // The fast DOFs of `f` with the slow DOFs extrapolated to `tau`.
    let merge = |tau: f64, f: &[f64; 2 * NQ]| -> [f64; 2 * NQ] {
        core::array::from_fn(|i| {
            if is_fast[i] {
                f[i]
            } else if i < NQ {
                x0[i] + tau * k1[i] + 0.5 * tau * tau * k1[NQ + i]
            } else {
                x0[i] + tau * k1[i]
            }
        })
    };
    let hf = h / n_sub as f64;
    let mut xf = x0;
    let mut mid = x0;
    for j in 0..n_sub {
        let tau = j as f64 * hf;
        let y0 = merge(tau, &xf);
        let d1 = if j == 0 {
            k1
        } else {
            veh.derivative(s_c + v * tau, &y0, hints, fast)?
        };
        let tm = tau + 0.5 * hf;
        let d2 = veh.derivative(
            s_c + v * tm,
            &merge(tm, &axpy(&y0, 0.5 * hf, &d1)),
            hints,
            fast,
        )?;
        let d3 = veh.derivative(
            s_c + v * tm,
            &merge(tm, &axpy(&y0, 0.5 * hf, &d2)),
            hints,
            fast,
        )?;
        let te = tau + hf;
        let d4 = veh.derivative(s_c + v * te, &merge(te, &axpy(&y0, hf, &d3)), hints, fast)?;
        for i in 0..2 * NQ {
            if is_fast[i] {
                xf[i] = y0[i] + hf / 6.0 * (d1[i] + 2.0 * d2[i] + 2.0 * d3[i] + d4[i]);
            }
        }
        if 2 * (j + 1) == n_sub {
            mid = xf;
        } else if 2 * j + 1 == n_sub {
            // Odd `n`: the middle of this sub-step from RK4's continuous extension at θ = 1/2
            // (weights 5/24, 1/6, 1/6, −1/24; third order, no extra evaluation).
            for i in 0..2 * NQ {
                if is_fast[i] {
                    mid[i] =
                        y0[i] + hf * (5.0 / 24.0 * d1[i] + (d2[i] + d3[i]) / 6.0 - d4[i] / 24.0);
                }
            }
        }
    }
    let with_fast = |y: [f64; 2 * NQ], f: &[f64; 2 * NQ]| -> [f64; 2 * NQ] {
        core::array::from_fn(|i| if is_fast[i] { f[i] } else { y[i] })
    };
    let k2 = veh.derivative(
        s_c + 0.5 * v * h,
        &with_fast(axpy(&x0, 0.5 * h, &k1), &mid),
        hints,
        slow,
    )?;
    let k3 = veh.derivative(
        s_c + 0.5 * v * h,
        &with_fast(axpy(&x0, 0.5 * h, &k2), &mid),
        hints,
        slow,
    )?;
    let k4 = veh.derivative(s_c + v * h, &with_fast(axpy(&x0, h, &k3), &xf), hints, slow)?;
    for i in 0..2 * NQ {
        x[i] = if is_fast[i] {
            xf[i]
        } else {
            x0[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        };
    }
    if x.iter().any(|e| !e.is_finite()) {
        bail!("integration diverged at t = {t:.4} s (step {h} s too large?)");
    }
    Ok(())
}

/// `u = r0/r_s − 1` of a spin radius.
fn r0_over(r0: f64, r_s: f64) -> f64 {
    r0 / r_s - 1.0
}

fn axpy(x: &[f64; 2 * NQ], a: f64, d: &[f64; 2 * NQ]) -> [f64; 2 * NQ] {
    core::array::from_fn(|i| x[i] + a * d[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pure rolling of a conical wheelset in a steady left curve (κ > 0): a cone rolls without
    /// spin about its apex, so the inner (left) wheel of conicity γ (radius falling toward its
    /// field side, apex on the left at `r0/tan γ`) has zero spin when `R = r0/tan γ`; the outer
    /// (right) wheel's spin is the mirror case of a right curve and therefore adds. The inner
    /// wheel rolls on the shorter path without longitudinal slip when `r = r0 (1 − b κ)`; mirror
    /// symmetry: the right wheel in the mirrored motion has the same creepages.
    #[test]
    fn conical_wheel_pure_rolling_signs() {
        let (r0, b, gamma, v) = (0.46, 0.75, 0.05_f64, 20.0);
        let kappa = math::tan(gamma) / r0;
        let l = creepages(
            1.0,
            b,
            r0 * (1.0 - b * kappa),
            r0,
            gamma,
            [0.0; 3],
            v,
            kappa,
        );
        assert!(
            l[0].abs() < 1e-15 && l[1].abs() < 1e-15 && l[2].abs() < 1e-14,
            "{l:?}"
        );
        let r = creepages(
            -1.0,
            b,
            r0 * (1.0 + b * kappa),
            r0,
            gamma,
            [0.0; 3],
            v,
            kappa,
        );
        assert!(r[0].abs() < 1e-15);
        assert!(r[2] < -0.2, "{r:?}");
        // Mirror: right wheel, mirrored motion and curve == left wheel.
        let m = [0.01, -2e-3, 0.05];
        let a = creepages(1.0, 0.76, 0.457, r0, 0.3, m, v, 1.0 / 300.0);
        let c = creepages(
            -1.0,
            0.76,
            0.457,
            r0,
            0.3,
            [-m[0], -m[1], -m[2]],
            v,
            -1.0 / 300.0,
        );
        for k in 0..3 {
            assert!((a[k] - c[k]).abs() < 1e-15);
        }
        // Yawing to the left (ψ > 0) while running straight: the contact slides to the right
        // relative to the rail, i.e. toward the left wheel's flange side: η < 0 on the left wheel.
        let y = creepages(1.0, b, r0, r0, 0.0, [0.0, 1e-3, 0.0], v, 0.0);
        assert!((y[1] + 1e-3).abs() < 1e-15);
    }
}
