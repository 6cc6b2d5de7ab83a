//! `wristpass`: the command-line tool of the wristpass project.
//!
//! * `wristpass robots [--json]`: the robot presets.
//! * `wristpass fk` / `wristpass ik`: forward and inverse kinematics of a preset.
//! * `wristpass run FILE --out DIR`: runs a TOML trajectory through the SAS (see `docs/trajectory-format.md`).
//! * `wristpass campaign` / `wristpass tune`: the evaluation campaign and the coefficient tuning.
//!
//! Every user error (bad argument, bad input file) prints one line on stderr and exits with code 2; I/O
//! failures exit with code 1. See `docs/cli.md`.

mod campaign_cmd;
mod campaign_plots;
mod error;
mod examples;
mod kin;
mod numbers;
mod plots;
mod run;
mod spec;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use crate::error::CliError;

/// Real-time management of wrist singularities (SAS) for 6-axis spherical-wrist robots.
#[derive(Parser, Debug)]
#[command(name = "wristpass", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// List the robot presets: Table-I lengths L1..L5, base, joint limits, sources.
    Robots(kin::RobotsArgs),
    /// Forward kinematics: TCP pose of a preset at the given joints.
    Fk(kin::FkArgs),
    /// Inverse kinematics: every joint solution of a preset for a TCP pose.
    Ik(kin::IkArgs),
    /// Run a TOML trajectory through the SAS and write joints.csv, summary.json and plots to --out.
    Run(RunArgs),
    /// Run the evaluation campaign (the paper's Section IV test set).
    Campaign(campaign_cmd::CampaignArgs),
    /// Tune the SAS coefficients (theta law, activation law) and write a coefficients file.
    Tune(campaign_cmd::TuneArgs),
}

/// Arguments of `wristpass run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// The trajectory file (TOML, see docs/trajectory-format.md).
    #[arg(value_name = "FILE", required_unless_present = "example", conflicts_with = "example")]
    pub file: Option<PathBuf>,
    /// Run a built-in example instead of a file (e.g. `fig10`; `--example list` lists them).
    #[arg(long, value_name = "NAME")]
    pub example: Option<String>,
    /// Output directory (created; replaced if it holds only a previous run's files).
    #[arg(long, value_name = "DIR", required_unless_present = "example")]
    pub out: Option<PathBuf>,
    /// Disable the SAS (plain IK with branch continuity), overriding `[sas] enabled`.
    #[arg(long, conflicts_with = "predictive")]
    pub no_sas: bool,
    /// Use the predictive look-ahead (candidate corrections), overriding `[sas] predictive`.
    #[arg(long)]
    pub predictive: bool,
    /// Spread each segment's look-ahead over the control cycles, at most N simulated samples per cycle
    /// (`Sas::begin_segment_deferred`), as a controller with a short cycle would; default: all at once.
    #[arg(long = "samples-per-cycle", value_name = "N")]
    pub samples_per_cycle: Option<usize>,
    /// Exit with code 1 (after writing every output) when the run is not feasible.
    #[arg(long)]
    pub require_feasible: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

fn dispatch(cli: &Cli) -> Result<(), CliError> {
    match &cli.command {
        Command::Robots(args) => kin::robots(args),
        Command::Fk(args) => kin::fk(args),
        Command::Ik(args) => kin::ik(args),
        Command::Run(args) => run::run(args),
        Command::Campaign(args) => campaign_cmd::campaign(args).map_err(CliError::input),
        Command::Tune(args) => campaign_cmd::tune(args).map_err(CliError::input),
    }
}

/// Rust ignores SIGPIPE, so printing into a closed pipe (`wristpass robots | head -1`) would panic. Unix
/// tools end quietly there instead: restore the default disposition.
fn restore_default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first in `main`, before any other thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    restore_default_sigpipe();
    let cli = Cli::parse();
    match dispatch(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if !e.message.is_empty() {
                eprintln!("error: {}", e.message);
            }
            ExitCode::from(e.code)
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        super::Cli::command().debug_assert();
    }
}
