//! `wristpass run`, output: `joints.csv` and `summary.json`, and the plots (`plots.rs`), written through the
//! shared all-or-nothing output directory (`outdir.rs`).

use std::fs;
use std::io::{BufWriter, Write};
use std::path::Path;

use super::simulation::RunResult;
use super::summary::{status_name, summary};
use crate::error::CliError;
use crate::outdir::{OutputDir, Outputs};
use crate::plots::{write_deviation_plot, write_joint_plot};
use crate::spec::RunSpec;

/// The files a run writes (an existing output directory holding only these may be replaced).
pub const OUTPUT_FILES: [&str; 4] = ["joints.csv", "summary.json", "joints.png", "deviation.png"];

/// What `run` writes, for the shared all-or-nothing output directory (`outdir.rs`).
pub(crate) const OUTPUTS: Outputs = Outputs { command: "run", files: &OUTPUT_FILES };

fn write_all(out: &OutputDir, spec: &RunSpec, result: &RunResult) -> Result<(), String> {
    let name = |f: &str| out.file(f);
    write_csv(&name("joints.csv"), result).map_err(|e| format!("joints.csv: {e}"))?;
    let json = serde_json::to_string_pretty(&summary(spec, result)).map_err(|e| format!("summary.json: {e}"))?;
    fs::write(name("summary.json"), json + "\n").map_err(|e| format!("summary.json: {e}"))?;
    write_joint_plot(&name("joints.png"), spec, result)?;
    write_deviation_plot(&name("deviation.png"), spec, result)?;
    Ok(())
}

/// Writes every output into a temporary directory next to `dir`, then renames it to `dir` (replacing a
/// previous run's directory). On failure nothing is left behind and the previous run is kept.
pub(crate) fn write_outputs(dir: &Path, spec: &RunSpec, result: &RunResult) -> Result<(), CliError> {
    let out = OutputDir::begin("--out", dir, OUTPUTS)?;
    write_all(&out, spec, result).map_err(|e| out.failure(e))?;
    out.commit()
}

/// Shortest representation that parses back to the same `f64` (exponent form for very small or large
/// magnitudes).
pub fn num(v: f64) -> String {
    wristpass::math::Shown(v).to_string()
}

/// The CSV header.
pub fn csv_header() -> Vec<String> {
    let mut h = vec!["t".to_string()];
    for prefix in ["q", "qd", "qdd"] {
        h.extend((1..=6).map(|i| format!("{prefix}{i}")));
    }
    h.extend(
        ["theta", "active", "deviation_rad", "position_error_m", "status", "reference_rad", "segment", "s"]
            .map(String::from),
    );
    h
}

fn write_csv(path: &Path, result: &RunResult) -> Result<(), String> {
    let file = fs::File::create(path).map_err(|e| e.to_string())?;
    let mut w = csv::Writer::from_writer(BufWriter::new(file));
    w.write_record(csv_header()).map_err(|e| e.to_string())?;
    let mut row: Vec<String> = Vec::with_capacity(27);
    for r in &result.records {
        row.clear();
        row.push(num(r.t));
        for v in r.out.q.iter().chain(r.out.qd.iter()).chain(r.out.qdd.iter()) {
            row.push(num(*v));
        }
        row.push(num(r.out.theta));
        row.push(if r.out.active { "1" } else { "0" }.to_string());
        row.push(num(r.deviation));
        row.push(num(r.position_error));
        row.push(status_name(&r.status).to_string());
        row.push(num(r.out.reference));
        row.push(r.segment.to_string());
        row.push(num(r.s));
        w.write_record(&row).map_err(|e| e.to_string())?;
    }
    w.into_inner().map_err(|e| e.to_string())?.flush().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip() {
        for v in [0.0, 0.1, -1.0 / 3.0, 1e-20, 2.5e-300, 1e20, std::f64::consts::PI, -7.0e-6, 123456.789] {
            let s = num(v);
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        assert_eq!(num(0.002), "0.002");
        assert_eq!(csv_header().len(), 1 + 18 + 8);
    }
}
