//! Provisional onboard workload of the firmware harness (docs/onboard.md), shared by the
//! firmware (`src/main.rs`, thumbv7em-none-eabihf) and the host test `tests/tests/firmware.rs`
//! (which includes this file with `#[path]`). Both compile the **same source** with their own
//! compiler back end and run it on their own machine; each compares the digest with
//! `EXPECTED_DIGEST` of `src/expected.rs` independently.
//!
//! What an onboard unit does per wear step with what exists in `wearcore` today (the streaming
//! `Estimator` of issue 6 §1 replaces this once the look-up table and the wear step land):
//! 1. build the S1002 wheel (EN 13715) and the UIC60 rail mounted at 1:40 with
//!    `wearcore::standard` at a capacity [`N`] that fits the RAM budget;
//! 2. solve the flexible (Winkler) contact of the wheelset at [`POSITIONS`];
//! 3. Hertz on every patch (curvatures `A = cos γ / 2r`, `B = (κ_w − κ_r)/2`), FASTSIM on a
//!    [`GRID`] × [`GRID`] grid with fixed provisional creepages, Archard/Jendel wear per strip
//!    and its distribution on the wheel profile over [`DISTANCE`];
//! 4. round-trip the resulting state through `wearcore::state::save`/`restore` (A/B slots);
//! 5. fold every result's bits (`f64::to_bits`) into an FNV-1a-style digest.
//!
//! No allocation, no panics: the large workspaces come from the caller ([`Scratch`]), so the
//! firmware can place them in static memory and the host in a `Box`.

use wearcore::contact::{ContactGeometry, ContactWork, DetectionParams, MountedRail};
use wearcore::fastsim::{Fastsim, FastsimError, FastsimInput};
use wearcore::hertz::{self, HertzError};
use wearcore::math;
use wearcore::profile::{Profile, ProfileError, ProfileKind};
use wearcore::standard::{self, Inclination, StandardError};
use wearcore::state::{self, StateError};
use wearcore::wear::{
    patch_wear, ContactOnProfile, PatchLateral, StripWear, WearDistribution, WearError, WearModel,
};
use wearcore::wheelset::{Side, TrackGeometry, WheelsetGeometry};

/// Profile capacity (knots): S1002 at [`WHEEL_STEP`] needs 141, UIC60 at [`RAIL_STEP`] 105.
pub const N: usize = 144;
/// Knot spacing of the generated S1002 \[m\].
pub const WHEEL_STEP: f64 = 1.0e-3;
/// Knot spacing (along the arc) of the generated UIC60 \[m\].
pub const RAIL_STEP: f64 = 1.0e-3;
/// Coarse contact-scan capacity per wheel (130 mm of S1002 at 0.5 mm = 261 points).
pub const C: usize = 272;
/// Fine Winkler samples per wheel (≤ 32 per interpenetration region, ≤ 4 regions).
pub const F: usize = 128;
/// FASTSIM grid (the KTH/Jendel 50 × 50).
pub const GRID: usize = 50;
/// Wear-distribution bins on the wheel profile: 2 mm from y = −70 mm (flange back) to +62 mm.
pub const BINS: usize = 66;
/// Wheelset lateral displacements \[m\] of the provisional workload.
pub const POSITIONS: [f64; 3] = [0.0, 4.0e-3, 7.5e-3];
/// Wheel loads `[left, right]` \[N\] (a 10.5 t axle with some curve load transfer).
pub const LOADS: [f64; 2] = [56.0e3, 47.0e3];
/// Provisional creepages: longitudinal ξ, lateral η (spin φ = sin γ / r from the contact angle).
pub const CREEP: [f64; 2] = [-0.6e-3, 1.5e-3];
/// Coefficient of friction.
pub const MU: f64 = 0.4;
/// Speed \[m/s\].
pub const SPEED: f64 = 25.0;
/// Running distance per position for the wear distribution \[m\].
pub const DISTANCE: f64 = 1000.0;
/// Size of one state slot \[bytes\].
pub const SLOT: usize = 640;

/// Parts of the workload, in order (the firmware counts instructions per part).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// Generate and build the wheel and rail profiles, mount the rail.
    Profiles = 0,
    /// Flexible contact of the wheelset at one position.
    Contact = 1,
    /// Hertz on one patch.
    Hertz = 2,
    /// FASTSIM on one patch.
    Fastsim = 3,
    /// Strip wear and its distribution for one patch.
    Wear = 4,
    /// State save to a slot and restore from the A/B pair.
    State = 5,
    /// Digest folding.
    Digest = 6,
}

/// Number of [`Part`]s.
pub const PARTS: usize = 7;

/// Errors of the workload (each wraps the failing module's error).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WorkloadError {
    /// Standard-profile generation.
    Standard(StandardError),
    /// Profile spline.
    Profile(ProfileError),
    /// Contact geometry or solve.
    Contact(wearcore::contact::ContactError),
    /// Hertz.
    Hertz(HertzError),
    /// FASTSIM.
    Fastsim(FastsimError),
    /// Wear.
    Wear(WearError),
    /// State slots.
    State(StateError),
    /// The restored state differs from the saved one.
    StateMismatch,
    /// A position produced no patch at all.
    NoPatch,
}

/// Rows of the depth array in [`OnboardState`] (serde implements arrays up to 32 elements).
pub const DEPTH_ROWS: usize = 3;
/// Bins per row.
pub const DEPTH_COLS: usize = BINS / DEPTH_ROWS;

/// The state an onboard unit would persist after the step (provisional): records processed,
/// running distance \[m\], worn volume per side \[m³\], depth per bin of the left wheel \[m\].
/// A plain tuple, so that it is `Serialize`/`Deserialize` without a derive in the host test crate.
pub type OnboardState = (u32, f64, [f64; 2], [[f64; DEPTH_COLS]; DEPTH_ROWS]);

/// Caller-provided workspaces (91,424 bytes on thumbv7em with the 50 × 50 grid: FASTSIM 69,856,
/// contact search 19,456).
pub struct Scratch {
    /// Contact-search workspace.
    pub contact: ContactWork<C, F>,
    /// FASTSIM grid.
    pub fastsim: Fastsim<GRID, GRID>,
    /// Strip wear of the last patch.
    pub strips: StripWear<GRID>,
    /// A/B state slots.
    pub slots: [[u8; SLOT]; 2],
}

/// Result of the workload.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// Digest of every result bit.
    pub digest: u64,
    /// Patches evaluated.
    pub patches: u32,
    /// Number of f64 values folded into the digest.
    pub values: u32,
    /// Bytes of the saved state record.
    pub state_len: u32,
}

/// FNV-1a-style fold over 64-bit words (prime 0x100000001b3, offset 0xcbf29ce484222325).
#[derive(Debug, Clone, Copy)]
pub struct Digest {
    h: u64,
    n: u32,
}

impl Default for Digest {
    fn default() -> Self {
        Self::new()
    }
}

impl Digest {
    /// Empty digest.
    pub const fn new() -> Self {
        Digest {
            h: 0xcbf2_9ce4_8422_2325,
            n: 0,
        }
    }
    /// Fold one f64 (its bits).
    pub fn f(&mut self, v: f64) {
        self.word(v.to_bits());
    }
    /// Fold one word.
    pub fn word(&mut self, w: u64) {
        self.h = (self.h ^ w).wrapping_mul(0x0000_0100_0000_01b3);
        self.n = self.n.wrapping_add(1);
    }
    /// The digest.
    pub fn value(&self) -> u64 {
        self.h
    }
}

fn profile_points<const M: usize>(
    kind: ProfileKind,
    out: &mut [(f64, f64); M],
) -> Result<Profile<M>, WorkloadError> {
    let n = match kind {
        ProfileKind::Wheel => standard::s1002_blended_points(WHEEL_STEP, out),
        ProfileKind::Rail => standard::uic60_points(Inclination::None, RAIL_STEP, out),
    }
    .map_err(WorkloadError::Standard)?;
    let pts = out.get(..n).ok_or(WorkloadError::NoPatch)?;
    Profile::from_points(kind, pts).map_err(WorkloadError::Profile)
}

/// Run the workload. `mark(part)` is called at the end of every part (the firmware reads its
/// timer there; the host passes a no-op). `inputs` scales nothing: it is the wheel loads, passed
/// at run time so that the firmware's compiler cannot fold the computation.
pub fn run(
    scratch: &mut Scratch,
    loads: [f64; 2],
    mark: &mut dyn FnMut(Part),
) -> Result<Outcome, WorkloadError> {
    let mut d = Digest::new();
    // 1. profiles
    let mut pts = [(0.0, 0.0); N];
    let wheel = profile_points::<N>(ProfileKind::Wheel, &mut pts)?;
    let track = TrackGeometry::default();
    let rail = {
        let raw = profile_points::<N>(ProfileKind::Rail, &mut pts)?;
        MountedRail::new(&raw, track.rail_inclination, track.gauge_depth)
            .map_err(WorkloadError::Contact)?
    };
    d.f(rail.y_top());
    d.f(rail.y_gauge());
    mark(Part::Profiles);

    let params = DetectionParams::default();
    let geo = ContactGeometry::new(
        [&wheel, &wheel],
        [&rail, &rail],
        WheelsetGeometry::default(),
        &track,
        params,
    )
    .map_err(WorkloadError::Contact)?;
    let model = WearModel::default();
    let mut dists = [
        WearDistribution::<BINS>::new(-0.070, 0.002).map_err(WorkloadError::Wear)?,
        WearDistribution::<BINS>::new(-0.070, 0.002).map_err(WorkloadError::Wear)?,
    ];
    let mut volume = [0.0f64; 2];
    let mut patches = 0u32;
    let mut roll = 0.0;
    for &y in POSITIONS.iter() {
        // 2. contact
        let c = geo
            .solve(y, loads, roll, &mut scratch.contact)
            .map_err(WorkloadError::Contact)?;
        roll = c.roll;
        d.f(c.roll);
        d.f(c.height);
        mark(Part::Contact);
        let mut here = 0u32;
        for side in Side::BOTH {
            let w = c.wheel(side);
            d.f(w.approach);
            d.f(w.winkler_stiffness);
            for p in w.flexible.iter() {
                for v in [p.y_wheel, p.y_rail, p.angle, p.rolling_radius, p.load] {
                    d.f(v);
                }
                // 3. Hertz
                let ca = math::cos(p.angle) / (2.0 * p.rolling_radius);
                let cb = 0.5 * (p.curv_wheel - p.curv_rail);
                let hz = hertz::solve(ca, cb, p.load, &params.material, &params.hertz_limits)
                    .map_err(WorkloadError::Hertz)?;
                for v in [hz.a, hz.b, hz.p0, hz.approach] {
                    d.f(v);
                }
                mark(Part::Hertz);
                // 4. FASTSIM (spin from the contact angle, sign by side as the lateral axis)
                let phi = side.sign() * math::sin(p.angle) / p.rolling_radius;
                let input = FastsimInput::from_hertz(&hz, CREEP[0], CREEP[1], phi, MU, SPEED);
                let r = scratch
                    .fastsim
                    .solve(&input, &params.material)
                    .map_err(WorkloadError::Fastsim)?;
                for v in [r.fx, r.fy, r.mz, r.slip_fraction] {
                    d.f(v);
                }
                mark(Part::Fastsim);
                // 5. wear
                let vol = patch_wear(&scratch.fastsim, &model, &mut scratch.strips)
                    .map_err(WorkloadError::Wear)?;
                let lateral = match side {
                    Side::Left => PatchLateral::TowardField,
                    Side::Right => PatchLateral::TowardFlange,
                };
                let place = ContactOnProfile {
                    y_contact: p.y_wheel,
                    contact_angle: p.angle,
                    rolling_radius: p.rolling_radius,
                    lateral,
                };
                let k = side.index();
                if let Some(dist) = dists.get_mut(k) {
                    dist.accumulate(&scratch.strips, &place, DISTANCE)
                        .map_err(WorkloadError::Wear)?;
                }
                if let Some(v) = volume.get_mut(k) {
                    *v += vol * DISTANCE;
                }
                d.f(vol);
                for v in scratch.strips.depth_per_passage.iter() {
                    d.f(*v);
                }
                mark(Part::Wear);
                patches += 1;
                here += 1;
            }
        }
        if here == 0 {
            return Err(WorkloadError::NoPatch);
        }
    }
    for dist in dists.iter() {
        for v in dist.depth().iter() {
            d.f(*v);
        }
    }
    mark(Part::Digest);

    // 6. state round trip through the A/B slots: two saves (seq 1 → A, seq 2 → B), restore.
    let mut depth = [[0.0; DEPTH_COLS]; DEPTH_ROWS];
    for (dst, src) in depth.iter_mut().flatten().zip(dists[0].depth().iter()) {
        *dst = *src;
    }
    let st: OnboardState = (
        POSITIONS.len() as u32,
        DISTANCE * POSITIONS.len() as f64,
        volume,
        depth,
    );
    let [slot_a, slot_b] = &mut scratch.slots;
    slot_a.fill(0xFF);
    slot_b.fill(0xFF);
    let first: OnboardState = (0, st.1, st.2, st.3);
    state::save(&first, 1, slot_a).map_err(WorkloadError::State)?;
    let next = state::next_slot(slot_a, slot_b);
    let len = match next {
        state::SlotId::B => state::save(&st, 2, slot_b),
        state::SlotId::A => state::save(&st, 2, slot_a),
    }
    .map_err(WorkloadError::State)?;
    let back: state::Restored<OnboardState> =
        state::restore(slot_a, slot_b).map_err(WorkloadError::State)?;
    if back.value != st || back.seq != 2 || back.slot != state::SlotId::B {
        return Err(WorkloadError::StateMismatch);
    }
    d.word(u64::from(back.seq));
    d.word(len as u64);
    d.f(back.value.1);
    mark(Part::State);
    Ok(Outcome {
        digest: d.value(),
        patches,
        values: d.n,
        state_len: len as u32,
    })
}
