//! `wearcore-cli`: parses the command line, runs the command, prints errors.
//!
//! Exit codes: 0 success, 1 error (`error: …` on stderr, with the file/line/field concerned),
//! 2 command-line usage error (clap).

use clap::Parser;

fn main() {
    let cli = wearcore_cli::commands::Cli::parse();
    if let Err(e) = wearcore_cli::commands::run(cli) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
