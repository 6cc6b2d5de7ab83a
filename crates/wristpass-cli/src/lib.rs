//! The library behind the `wristpass` command-line tool: argument definitions, trajectory files, runs,
//! campaigns and plots. The binary (`src/main.rs`) only parses and dispatches; other front ends (the
//! Python package) reuse the same file reading and runs.
//!
//! * `wristpass robots [--json]`: the robot presets.
//! * `wristpass fk` / `wristpass ik`: forward and inverse kinematics of a preset.
//! * `wristpass run FILE --out DIR`: runs a TOML trajectory through the SAS (see `docs/trajectory-format.md`).
//! * `wristpass campaign` / `wristpass tune`: the evaluation campaign and the coefficient tuning.
//! * `wristpass serve FILE --rsi HOST:PORT --out DIR`: streams the SAS joints to a KUKA controller over RSI
//!   (see `docs/serve.md`); `wristpass rsi-emulator HOST:PORT` plays the controller's side to try it.
//!
//! Every user error (bad argument, bad input file) prints one line on stderr and exits with code 2; I/O
//! failures exit with code 1. See `docs/cli.md`.

pub mod campaign_cmd;
pub mod campaign_plots;
pub mod error;
pub mod examples;
pub mod fuzzing;
pub mod kin;
pub mod numbers;
pub mod outdir;
pub mod plots;
pub mod rsi_emulator;
pub mod run;
pub mod sas_flags;
pub mod serve;
pub mod spec;
pub mod text;
pub mod tolerances;

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::error::CliError;

/// The command line. Real-time management of wrist singularities (SAS) for 6-axis spherical-wrist robots.
#[derive(Parser, Debug)]
#[command(name = "wristpass", version, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// List the robot presets: Table-I lengths L1..L5, base, joint limits, sources.
    Robots(kin::RobotsArgs),
    /// Forward kinematics: TCP pose of a preset at the given joints.
    Fk(kin::FkArgs),
    /// Inverse kinematics: every joint solution of a preset for a TCP pose.
    Ik(kin::IkArgs),
    /// Run a TOML trajectory through the SAS and write joints.csv, summary.json and plots to --out.
    Run(RunArgs),
    /// Run the evaluation campaign (the paper's Section IV test set).
    #[command(allow_negative_numbers = true)]
    Campaign(campaign_cmd::CampaignArgs),
    /// Tune the SAS coefficients (theta law, activation law) and write a coefficients file.
    #[command(allow_negative_numbers = true)]
    Tune(campaign_cmd::TuneArgs),
    /// Stream a TOML trajectory's SAS joints to a KUKA controller over RSI (UDP/XML), one reply per cycle.
    Serve(serve::ServeArgs),
    /// Play a KUKA controller's side of RSI against `wristpass serve` (to try it without a robot).
    RsiEmulator(rsi_emulator::RsiEmulatorArgs),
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

impl Command {
    /// The command catches SIGINT and SIGTERM itself (`serve` brakes the robot before it ends), so the
    /// binary must not install its clean-up-and-exit handler.
    pub fn handles_signals(&self) -> bool {
        matches!(self, Command::Serve(_))
    }
}

pub fn dispatch(cli: &Cli) -> Result<(), CliError> {
    match &cli.command {
        Command::Robots(args) => kin::robots(args),
        Command::Fk(args) => kin::fk(args),
        Command::Ik(args) => kin::ik(args),
        Command::Run(args) => run::run(args),
        Command::Campaign(args) => campaign_cmd::campaign(args),
        Command::Tune(args) => campaign_cmd::tune(args),
        Command::Serve(args) => serve::serve(args),
        Command::RsiEmulator(args) => rsi_emulator::rsi_emulator(args),
    }
}
