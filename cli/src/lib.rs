//! Library side of `wearcore-cli`: profile file formats, the command implementations and their
//! machine-readable output. The binary (`src/main.rs`) only parses arguments and reports errors.

pub mod commands;
pub mod formats;
pub mod mbs;
pub mod plot;
mod progress;
pub mod setup;
pub mod sim;
pub mod simset;
pub mod table;
pub mod wearloop;
