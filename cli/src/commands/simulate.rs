//! `wearcore-cli simulate`: run the built-in coach model over one type curve and write the MBS
//! output records as CSV (docs/simulation.md, docs/cli.md).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use wearcore::hertz::Material;

use super::geometry::Setup;
use super::{emit, TrackArgs};
use crate::sim::tables::{ContactTable, ContactTableParams, CreepGrid, CreepTable};
use crate::sim::track::{
    Irregularity, IrregularityLevel, TrackLayout, TypeCurve, WavelengthBand, DEFAULT_SAMPLE_SPACING,
};
use crate::sim::vehicle::{simulate, write_csv, SimOptions, SimTables, VehicleParams};

/// Arguments of `simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Vehicle parameter file (TOML), e.g. fixtures/vehicles/coach.toml.
    #[arg(long, value_name = "FILE")]
    pub vehicle: PathBuf,
    /// Wheel profile (all wheels).
    #[arg(long, value_name = "FILE")]
    pub wheel: PathBuf,
    /// Rail profile (both rails).
    #[arg(long, value_name = "FILE")]
    pub rail: PathBuf,
    /// Type curve: `radius=R|straight,speed=KMH[,cant=MM][,transition=M][,entry=M][,exit=M]`.
    #[arg(long, value_name = "SPEC")]
    pub curve: String,
    /// Length of the circular curve (or of the straight section) [m]; overrides `length=`.
    #[arg(long, value_name = "M")]
    pub length: Option<f64>,
    /// Track irregularity: `none`, `low`, `high` (ERRI B176, seeded) or a measured FILE
    /// (distance m, lateral mm, vertical mm).
    #[arg(long, value_name = "LEVEL|FILE", default_value = "none")]
    pub irregularity: String,
    /// Seed of the random-phase irregularity realisation.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// Integration step [ms] (classical RK4).
    #[arg(long, value_name = "MS", default_value_t = crate::sim::vehicle::DEFAULT_STEP * 1e3)]
    pub step_ms: f64,
    /// Running distance between output samples [m] (default one wheel revolution 2π r0).
    #[arg(long, value_name = "M")]
    pub sample: Option<f64>,
    /// Output CSV (default stdout).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Wheelset/track options.
    #[command(flatten)]
    pub track: TrackArgs,
}

/// Runs `simulate`.
pub fn run(a: &SimulateArgs) -> Result<()> {
    let params = VehicleParams::read(&a.vehicle)?;
    let mut curve = TypeCurve::parse(&a.curve).context("--curve")?;
    if let Some(l) = a.length {
        if !(l.is_finite() && l > 0.0) {
            bail!("--length must be a length > 0 m, got {l}");
        }
        curve.curve_length = l;
    }
    curve.validate().context("--curve")?;
    let layout = TrackLayout::new(&curve).context("--curve")?;
    let irregularity = match a.irregularity.as_str() {
        "none" => None,
        level @ ("low" | "high") => {
            let level = if level == "low" {
                IrregularityLevel::Low
            } else {
                IrregularityLevel::High
            };
            Some(
                Irregularity::synthesize(
                    level,
                    layout.total_length(),
                    DEFAULT_SAMPLE_SPACING,
                    a.seed,
                    WavelengthBand::default(),
                )
                .context("--irregularity")?,
            )
        }
        file => Some(Irregularity::read(std::path::Path::new(file)).context("--irregularity")?),
    };
    let setup = Setup::load(&a.wheel, &a.rail, None, None, &a.track)?;
    let geo = setup.geometry()?;
    let contact = ContactTable::build(&geo, &ContactTableParams::default())
        .context("contact geometry table")?;
    let creep = CreepTable::build::<30, 30>(&CreepGrid::default()).context("creep-force table")?;
    let tables = SimTables {
        contact: &contact,
        creep: &creep,
        material: Material::default(),
    };
    let opts = SimOptions {
        step: a.step_ms * 1e-3,
        sample_spacing: a.sample,
        ..SimOptions::default()
    };
    let records = simulate(&params, &layout, irregularity.as_ref(), tables, &opts)?;
    let mut buf = Vec::new();
    write_csv(&mut buf, &records)?;
    let text = String::from_utf8(buf).context("CSV output")?;
    emit(a.out.as_deref(), &text)
}
