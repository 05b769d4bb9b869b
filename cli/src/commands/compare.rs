//! `wearcore-cli compare DIR_A DIR_B [--json]`: differences of run B to run A (usually A =
//! classic) at B's step distances (docs/cli.md, docs/results.md).

use std::path::PathBuf;

use anyhow::Result;

use super::{emit, to_json, OutputArgs};
use crate::wearloop::compare;

/// Arguments of `compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Reference run directory (written by `run --out`).
    pub a: PathBuf,
    /// Compared run directory.
    pub b: PathBuf,
    /// Output options.
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Runs `compare`.
pub fn run(a: &CompareArgs) -> Result<()> {
    let c = compare::compare(&a.a, &a.b)?;
    let text = if a.output.json {
        to_json(&c)?
    } else {
        compare::text(&c)
    };
    emit(a.output.out.as_deref(), &text)
}
