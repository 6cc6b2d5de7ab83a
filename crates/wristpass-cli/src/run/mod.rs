//! `wristpass run`: runs a trajectory file through the SAS and writes `joints.csv`, `summary.json`,
//! `joints.png` and `deviation.png` into the output directory, atomically (everything is written into a
//! temporary directory next to it, which is renamed at the end).
//!
//! The command is laid out by job: [`simulation`] drives the controller, [`summary`] judges the run and
//! reports it, [`output`] writes the files (the plots are drawn by `plots.rs`).

use std::path::PathBuf;

use crate::error::{CliError, EXIT_FAILURE};
use crate::outdir;
use crate::spec::{self, Overrides, Source};
use crate::{examples, RunArgs};

pub mod output;
pub mod simulation;
pub mod summary;

pub use output::{csv_header, num, OUTPUT_FILES};
pub use simulation::{controller_config, controller_error, simulate, simulate_cancellable, Planned, Record, RunResult};
pub use summary::{status_name, summary_value, warnings};

use output::{write_outputs, OUTPUTS};
use summary::{print_summary, verdict};

/// `wristpass run`.
pub fn run(args: &RunArgs) -> Result<(), CliError> {
    let (source, default_out) = match (&args.file, &args.example) {
        (_, Some(name)) if name == "list" => {
            for (name, text) in examples::EXAMPLES {
                let title = text.lines().find_map(|l| l.strip_prefix("title = ")).unwrap_or("").trim_matches('"');
                crate::say!("{name:<20} {title}");
            }
            return Ok(());
        }
        (_, Some(name)) => {
            let text = examples::get(name).ok_or_else(|| {
                CliError::input(format!("--example: unknown example `{name}` (known: {})", examples::names()))
            })?;
            let stem = name.strip_suffix(".toml").unwrap_or(name);
            let source = Source { name: format!("builtin:{stem}.toml"), text: text.to_string(), dir: None };
            (source, Some(PathBuf::from("out").join(stem)))
        }
        (Some(file), None) => (Source::read(file)?, None),
        (None, None) => return Err(CliError::input("give a trajectory FILE or --example NAME")),
    };
    let out = match (&args.out, default_out) {
        (Some(out), _) => out.clone(),
        (None, Some(out)) => out,
        (None, None) => return Err(CliError::input("--out DIR is required")),
    };
    let spec = spec::load(source, Overrides { no_sas: args.no_sas, predictive: args.predictive })?;
    outdir::check("--out", &out, OUTPUTS)?;
    let spread = match args.samples_per_cycle {
        Some(0) => {
            return Err(CliError::input("--samples-per-cycle: 0 would never finish the look-ahead (expected >= 1)"))
        }
        other => other,
    };
    let result = simulate(&spec, spread)?;
    write_outputs(&out, &spec, &result)?;
    if !args.quiet {
        print_summary(&spec, &result, &out)?;
    }
    if args.require_feasible && !result.feasible() {
        return Err(CliError { code: EXIT_FAILURE, message: format!("the run is {}", verdict(&spec, &result)) });
    }
    Ok(())
}
