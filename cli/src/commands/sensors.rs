//! `wearcore-cli sensors`: the validation chain of the onboard sensor front end without a train
//! (issue 17 §2; docs/cli.md, docs/onboard.md §6): `simulate` writes the sensor log a
//! car-body unit would record while the built-in MBS runs the coach over the type curves of a
//! simulation set; `derive` runs the core's front end (`wearcore::onboard::sensors`) over a
//! log and writes the usage records a unit would send (the input of `run --usage`).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Subcommand, ValueEnum};
use wearcore::onboard::sensors::{FrontEnd, SensorParams};

use wearcore_host::sim::sensorlog::{
    self, append, case_sensor_log, roll_coefficient, true_records, BodyLogParams, LoggedSample,
    SensorErrors,
};
use wearcore_host::sim::vehicle::VehicleParams;
use wearcore_host::simset::SimSet;

/// `sensors` subcommands.
#[derive(Debug, Subcommand)]
pub enum SensorsCommand {
    /// Sensor log of a unit on the car body from the built-in MBS over the set's type curves.
    Simulate(SimulateArgs),
    /// Usage records from a sensor log through the onboard front end.
    Derive(DeriveArgs),
}

/// Log formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    /// CSV in SI units (`t_s,speed_mps,yaw_rate_radps,…`).
    Csv,
    /// Binary 16-bit counts with their LSBs (`wearcore::onboard::rawlog`, magic `WCSL`).
    Raw,
}

/// Arguments of `sensors simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Simulation set (TOML) with the built-in MBS.
    pub simset: PathBuf,
    /// Output log.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Log format.
    #[arg(long, value_enum, default_value_t = LogFormat::Csv)]
    pub format: LogFormat,
    /// Also write the records a unit that knew the track would send (true speed, curvature,
    /// cant; every `--record-length`) as a usage CSV.
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,
    /// Record length of `--truth` [m].
    #[arg(long, value_name = "M", default_value_t = 10.0)]
    pub record_length: f64,
    /// Only these cases (by name; repeatable; default all, in set order).
    #[arg(long, value_name = "NAME")]
    pub case: Vec<String>,
    /// Sample rate [Hz].
    #[arg(long, value_name = "HZ", default_value_t = 100.0)]
    pub rate: f64,
    /// Straight lead-in before every case [m].
    #[arg(long, value_name = "M", default_value_t = 3000.0)]
    pub lead_in: f64,
    /// Seed of the sensor noise (case `i` uses `seed + i`).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// Error-free sensors (no noise, bias or quantisation; not with `--format raw`).
    #[arg(long)]
    pub ideal: bool,
}

/// Arguments of `sensors derive`.
#[derive(Debug, clap::Args)]
pub struct DeriveArgs {
    /// Sensor log (CSV or raw, recognised by its first bytes).
    pub log: PathBuf,
    /// Output usage CSV (`distance_m,speed_mps,curvature_per_m,cant_m,lubricated,braking_ms2`).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Record length [m].
    #[arg(long, value_name = "M", default_value_t = 10.0)]
    pub record_length: f64,
    /// Sample rate of a CSV log [Hz] (a raw log carries its own).
    #[arg(long, value_name = "HZ", default_value_t = 100.0)]
    pub rate: f64,
    /// Car-body roll coefficient k of the front end (default 0: roll neglected).
    #[arg(long, value_name = "K", conflicts_with = "vehicle")]
    pub roll_coefficient: Option<f64>,
    /// Take the roll coefficient of the built-in coach model with this vehicle file.
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// The log stands for this many passes over the same line: every record's distance is
    /// multiplied by it (a long-run usage replay in one pass of the line, records in log order;
    /// the estimator only sums distances per type curve between its wear steps).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub passes: u32,
}

/// Runs a `sensors` subcommand.
pub fn run(c: SensorsCommand) -> Result<()> {
    match c {
        SensorsCommand::Simulate(a) => simulate(&a),
        SensorsCommand::Derive(a) => derive(&a),
    }
}

fn simulate(a: &SimulateArgs) -> Result<()> {
    if !(a.record_length.is_finite() && a.record_length > 0.0) {
        bail!("--record-length must be > 0 m");
    }
    if a.ideal && a.format == LogFormat::Raw {
        bail!("--ideal has no quantisation: a raw log needs it (use --format csv)");
    }
    let set = SimSet::read(&a.simset)?;
    let rails = wearcore_host::mbs::load_rails(&set)?;
    let wheel = wearcore_host::mbs::load_wheel(&set)?;
    let cases = set.cases();
    for name in &a.case {
        if !cases.iter().any(|c| &c.name == name) {
            bail!("--case {name}: no such case in the set");
        }
    }
    let errors = if a.ideal {
        SensorErrors::NONE
    } else {
        SensorErrors::default()
    };
    let mut whole: Vec<LoggedSample> = Vec::new();
    let mut n = 0;
    for (i, case) in cases.iter().enumerate() {
        if !a.case.is_empty() && !a.case.contains(&case.name) {
            continue;
        }
        let p = BodyLogParams {
            sample_rate: a.rate,
            lead_in: a.lead_in,
            errors,
            seed: a.seed.wrapping_add(i as u64),
            ..BodyLogParams::default()
        };
        let (log, _) = case_sensor_log(&set, case, &wheel, &rails, &p)?;
        append(&mut whole, &log, a.rate);
        n += 1;
    }
    match a.format {
        LogFormat::Csv => super::emit(Some(&a.out), &sensorlog::to_csv(&whole))?,
        LogFormat::Raw => {
            let bytes = sensorlog::to_raw(&whole, &errors, a.rate)?;
            wearcore_host::formats::write_bytes(&a.out, &bytes)
                .with_context(|| format!("{}: cannot write", a.out.display()))?;
        }
    }
    if let Some(t) = &a.truth {
        let recs = true_records(&whole, a.rate, a.record_length);
        super::emit(Some(t), &sensorlog::usage_csv(&recs))?;
    }
    let k = roll_coefficient(&VehicleParams::read(&set.vehicle)?);
    eprintln!(
        "{}: {} samples of {n} cases at {} Hz ({:.1} s); car-body roll coefficient of the \
         vehicle k = {k:.6} (sensors derive --roll-coefficient)",
        a.out.display(),
        whole.len(),
        a.rate,
        whole.len() as f64 / a.rate
    );
    Ok(())
}

fn derive(a: &DeriveArgs) -> Result<()> {
    let bytes =
        std::fs::read(&a.log).with_context(|| format!("{}: cannot read", a.log.display()))?;
    let (rate, samples) = if bytes.starts_with(&wearcore::onboard::rawlog::MAGIC) {
        let (s, v) = sensorlog::parse_raw(&bytes).with_context(|| a.log.display().to_string())?;
        (s.sample_rate, v)
    } else {
        let text = String::from_utf8(bytes)
            .with_context(|| format!("{}: neither a raw log nor text", a.log.display()))?;
        let v = sensorlog::parse_csv(&text).with_context(|| a.log.display().to_string())?;
        (a.rate, v)
    };
    let k = match (&a.vehicle, a.roll_coefficient) {
        (Some(v), _) => roll_coefficient(&VehicleParams::read(v)?),
        (None, Some(k)) => k,
        (None, None) => 0.0,
    };
    let p = SensorParams {
        sample_rate: rate,
        record_length: a.record_length,
        roll_coefficient: k,
        ..SensorParams::default()
    };
    let mut fe = FrontEnd::new(&p).map_err(|e| anyhow::anyhow!("front end: {e}"))?;
    let mut recs = Vec::new();
    for s in &samples {
        // A rejected sample is counted by the front end and otherwise skipped.
        if let Ok(Some(r)) = fe.push(s) {
            recs.push(r);
        }
    }
    recs.extend(fe.flush());
    if a.passes == 0 {
        bail!("--passes must be at least 1");
    }
    let passes = f64::from(a.passes);
    for r in &mut recs {
        r.distance *= passes;
    }
    super::emit(Some(&a.out), &sensorlog::usage_csv(&recs))?;
    eprintln!(
        "{}: {} records from {} samples ({} rejected), {:.1} m{}, gyro bias estimate {:.4e} rad/s",
        a.out.display(),
        recs.len(),
        samples.len(),
        fe.rejected(),
        fe.distance(),
        if a.passes > 1 {
            format!(
                " × {} passes = {:.1} km",
                a.passes,
                fe.distance() * passes / 1e3
            )
        } else {
            String::new()
        },
        fe.bias()
    );
    Ok(())
}
