//! The built-in coach model as the MBS of a simulation set (docs/simulation.md): contact
//! geometry table from the in-memory wheel profile and the mounted rail, one creep-force table
//! per process (built once per grid, shared by all cases), the case's type curve as a **left**
//! curve, its friction, braking ([`SimOptions::braking`]), irregularity and seed.

use std::sync::OnceLock;

use anyhow::{anyhow, bail, Context, Result};
use wearcore::contact::sweep::LateralGrid;
use wearcore::contact::{ContactGeometry, DetectionParams};
use wearcore::error::chain;

use super::inputs::Rail;
use crate::record::SampleRecord;
use crate::setup::{self, CliProfile};
use crate::sim::tables::{ContactTable, ContactTableParams, CreepGrid, CreepTable};
use crate::sim::track::{
    Irregularity, IrregularityLevel, TrackLayout, WavelengthBand, DEFAULT_SAMPLE_SPACING,
};
use crate::sim::vehicle::{simulate_observed, BodyState, SimOptions, SimTables, VehicleParams};
use crate::simset::{BuiltinMbs, Case, CreepGridChoice, IrregularitySpec, SimSet};

static CREEP_DEFAULT: OnceLock<Result<CreepTable, String>> = OnceLock::new();
static CREEP_COARSE: OnceLock<Result<CreepTable, String>> = OnceLock::new();

/// The creep-force table of a grid choice (built on first use, then shared).
pub fn creep_table(choice: CreepGridChoice) -> Result<&'static CreepTable> {
    let (cell, grid) = match choice {
        CreepGridChoice::Default => (&CREEP_DEFAULT, CreepGrid::default()),
        CreepGridChoice::Coarse => (&CREEP_COARSE, CreepGrid::coarse()),
    };
    cell.get_or_init(|| CreepTable::build::<30, 30>(&grid).map_err(|e| format!("{e:#}")))
        .as_ref()
        .map_err(|e| anyhow!("creep-force table: {e}"))
}

/// The contact-geometry table of the wheel pair `[left, right]` of a wheelset on the rails
/// `[left, right]` (e.g. a left curve's low and high rail) with the set's track dimensions, the
/// vehicle's nominal radius and material (the geometry of `commands::geometry::Setup`, from
/// in-memory profiles). Both rails must have the same inclination (one track).
pub fn contact_table(
    set: &SimSet,
    opts: &BuiltinMbs,
    [left, right]: [&CliProfile; 2],
    [rail_l, rail_r]: [&Rail; 2],
) -> Result<ContactTable> {
    let rail = rail_l;
    if rail_l.spec.inclination != rail_r.spec.inclination {
        bail!(
            "rails '{}' (left, inclination {:.6} rad) and '{}' (right, {:.6} rad) differ in \
             inclination: one track has one inclination",
            rail_l.spec.name,
            rail_l.spec.inclination,
            rail_r.spec.name,
            rail_r.spec.inclination
        );
    }
    let params = VehicleParams::read(&set.vehicle)?;
    let (wheelset, track) = setup::wheelset_track(
        set.track.gauge * 1e3,
        set.track.flange_back * 1e3,
        params.geometry.nominal_radius * 1e3,
        rail.spec.inclination,
    )?;
    let det = DetectionParams {
        material: set.material.material(),
        ..DetectionParams::default()
    };
    let (rl, rr): (&setup::CliRail, &setup::CliRail) = (&rail_l.mounted, &rail_r.mounted);
    let geo = ContactGeometry::new([left, right], [rl, rr], wheelset, &track, det)
        .map_err(|e| anyhow!("cannot set up the contact problem: {}", chain(&e)))?;
    let d = ContactTableParams::default();
    let tp = ContactTableParams {
        grid: LateralGrid {
            step: opts.contact_step,
            ..d.grid
        },
        ..d
    };
    ContactTable::build(&geo, &tp).with_context(|| {
        format!(
            "contact geometry table (rails {}, step {} mm)",
            if rail_l.spec.name == rail_r.spec.name {
                rail.spec.name.clone()
            } else {
                format!("{} left, {} right", rail_l.spec.name, rail_r.spec.name)
            },
            opts.contact_step * 1e3
        )
    })
}

/// Runs the built-in model for `case` with the prepared contact tables of the wheelsets 1…4.
pub fn run(
    set: &SimSet,
    opts: &BuiltinMbs,
    case: &Case,
    contact: [&ContactTable; 4],
) -> Result<Vec<SampleRecord>> {
    run_observed(set, opts, case, contact, &mut |_| {})
}

/// [`run`] that also hands the car-body state of every integration step to `observe`
/// ([`crate::sim::vehicle::simulate_observed`]).
pub fn run_observed(
    set: &SimSet,
    opts: &BuiltinMbs,
    case: &Case,
    contact: [&ContactTable; 4],
    observe: &mut dyn FnMut(&BodyState),
) -> Result<Vec<SampleRecord>> {
    let mut params = VehicleParams::read(&set.vehicle)?;
    params.friction = case.key.friction;
    let layout =
        TrackLayout::new(&case.curve).map_err(|e| anyhow!("{}", wearcore::error::chain(&e)))?;
    let synth = |level| {
        Irregularity::synthesize(
            level,
            layout.total_length(),
            DEFAULT_SAMPLE_SPACING,
            case.seed,
            WavelengthBand::default(),
        )
        .map_err(|e| anyhow!("irregularity: {}", wearcore::error::chain(&e)))
    };
    let irregularity = match &case.irregularity {
        IrregularitySpec::None => None,
        IrregularitySpec::Low => Some(synth(IrregularityLevel::Low)?),
        IrregularitySpec::High => Some(synth(IrregularityLevel::High)?),
        IrregularitySpec::File(p) => Some(
            Irregularity::read(p)
                .map_err(|e| anyhow!("irregularity: {}", wearcore::error::chain(&e)))?,
        ),
    };
    let creep = creep_table(opts.creep_grid)?;
    let tables = SimTables {
        contact,
        creep,
        material: set.material.material(),
    };
    // Braking (docs/simulation.md "Braking"): the case's deceleration as a brake torque on
    // every wheelset at the curve's constant speed; 0 = free rolling, bit for bit.
    let so = SimOptions {
        step: case.step.unwrap_or(opts.step),
        flange_step: opts.flange_step,
        sample_spacing: set.sample_length,
        braking: case.braking(),
        ..SimOptions::default()
    };
    simulate_observed(
        &params,
        &layout,
        irregularity.as_ref(),
        tables,
        &so,
        observe,
    )
}
