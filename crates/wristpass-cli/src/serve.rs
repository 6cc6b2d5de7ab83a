//! `wristpass serve FILE --rsi HOST:PORT --out DIR`: streams a trajectory file's SAS joints to a KUKA
//! controller over RSI, one reply per controller cycle, then writes `joints.csv` and `summary.json`
//! (all or nothing, like `run`). The protocol, the KUKA side and every fault: `docs/serve.md`.

use std::fs;
use std::io::{BufWriter, Write};
use std::net::{ToSocketAddrs, UdpSocket};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use wristpass::math::Shown;

use clap::Args;
use serde_json::json;
use wristpass::sas::Violation;
use wristpass::{Controller, ControllerError, InitialState, Status};
use wristpass_stream::rsi::Rsi;
use wristpass_stream::server::{serve as serve_session, CycleRecord, Ending, Fault, Phase, Report, ServeConfig};
use wristpass_stream::source::ControllerSource;

use crate::error::{CliError, EXIT_FAILURE};
use crate::outdir::{self, OutputDir, Outputs};
use crate::run::{self, num};
use crate::spec::{self, Overrides, RunProgram, RunSpec, Source, MAX_SAMPLES};

/// The files `serve` writes.
pub const OUTPUT_FILES: [&str; 2] = ["joints.csv", "summary.json"];

/// What `serve` writes, for the shared all-or-nothing output directory (`outdir.rs`).
const OUTPUTS: Outputs = Outputs { command: "serve", files: &OUTPUT_FILES };

/// Arguments of `wristpass serve`.
#[derive(Args, Debug)]
pub struct ServeArgs {
    /// The trajectory file (TOML, see docs/trajectory-format.md); its `sample_time_s` is replaced by the cycle.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// The UDP address to listen on for the controller's RSI datagrams (port 0: any free port; the
    /// address bound is printed).
    #[arg(long, value_name = "HOST:PORT")]
    pub rsi: String,
    /// Output directory for joints.csv and summary.json (created; replaced if it holds only those).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The controller's interpolation cycle (ms): 4 on a KR C4 (IPO_FAST), 12 on older setups.
    #[arg(long, value_name = "MS", default_value_t = 4.0)]
    pub cycle_ms: f64,
    /// After the program (or a stop), keep answering for S seconds; default: until the robot stops sending.
    #[arg(long, value_name = "S")]
    pub hold_s: Option<f64>,
    /// Largest |actual − the setpoint the robot applied| of any joint (°) before the motion is stopped (the
    /// previous command, unless the robot held for a cycle).
    #[arg(long, value_name = "DEG", default_value_t = 5.0)]
    pub max_tracking_deg: f64,
    /// No datagram for this long (ms) means the robot stopped sending.
    #[arg(long, value_name = "MS", default_value_t = 500.0)]
    pub silence_ms: f64,
    /// Give up when no datagram comes within S seconds; default: wait until interrupted.
    #[arg(long, value_name = "S")]
    pub wait_s: Option<f64>,
    /// The robot already moves at the program's start speed when the streaming begins (e.g. examples/fig10.toml,
    /// entered at 0.4 m/s): the first two steps are not checked against a robot at rest.
    #[arg(long)]
    pub moving_start: bool,
    /// Use the predictive look-ahead, overriding `[sas] predictive`.
    #[arg(long)]
    pub predictive: bool,
    /// Most look-ahead samples simulated per cycle, so that planning a segment during the motion fits
    /// the cycle (500: at most about 1.4 ms on the development machine, see docs/serve.md).
    #[arg(long = "samples-per-cycle", value_name = "N", default_value_t = 500)]
    pub samples_per_cycle: usize,
    /// Accept datagrams only from this controller address (and port, if given); datagrams from other
    /// senders are ignored and counted (`foreign_datagrams`). Default: the first sender of a well-formed
    /// datagram becomes the robot.
    #[arg(long = "controller", value_name = "HOST[:PORT]")]
    pub robot: Option<String>,
    /// Print nothing but the listening address and errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Set on SIGINT or SIGTERM, polled by the server loop (every cycle and every receive timeout).
static INTERRUPTED: AtomicBool = AtomicBool::new(false);
/// The signal that set [`INTERRUPTED`].
static SIGNAL: AtomicUsize = AtomicUsize::new(0);

/// SIGINT and SIGTERM only raise a flag: the loop brakes the robot to rest, writes the outputs and
/// returns. (The binary's usual handler, which removes temporaries and exits at once, is not installed
/// for `serve`: see `Command::handles_signals`.)
fn install_interrupt() -> Result<(), CliError> {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let failed = |e: std::io::Error| CliError::failure(format!("cannot catch SIGINT/SIGTERM: {e}"));
        for signal in [SIGINT, SIGTERM] {
            signal_hook::flag::register_usize(signal, &SIGNAL, signal as usize).map_err(failed)?;
            signal_hook::flag::register(signal, &INTERRUPTED).map_err(failed)?;
        }
    }
    Ok(())
}

fn bounded(value: f64, option: &str, unit: &str, lo: f64, hi: f64) -> Result<f64, CliError> {
    if value.is_finite() && value > lo && value <= hi {
        Ok(value)
    } else {
        Err(CliError::input(format!("{option}: expected a value in ({lo}, {hi}] {unit}, got {}", Shown(value))))
    }
}

/// The configuration of the session from the arguments, validated.
fn config(args: &ServeArgs, spec: &RunSpec) -> Result<ServeConfig, CliError> {
    let cycle = bounded(args.cycle_ms, "--cycle-ms", "ms", 0.0, 1000.0)? / 1000.0;
    let mut config = ServeConfig::new(cycle, spec.bounds);
    config.convention = spec.robot.parameters().convention;
    config.limits = *spec.robot.limits();
    config.max_tracking = bounded(args.max_tracking_deg, "--max-tracking-deg", "°", 0.0, 45.0)?.to_radians();
    config.silence = bounded(args.silence_ms, "--silence-ms", "ms", 0.0, 60_000.0)? / 1000.0;
    if config.silence < cycle {
        return Err(CliError::input(format!(
            "--silence-ms: {} ms is shorter than the cycle ({} ms)",
            args.silence_ms, args.cycle_ms
        )));
    }
    if let Some(h) = args.hold_s {
        if !(h.is_finite() && (0.0..=86_400.0).contains(&h)) {
            return Err(CliError::input(format!("--hold-s: expected a value in [0, 86400] s, got {}", Shown(h))));
        }
        config.hold_cycles = Some((h / cycle).round() as u64);
    }
    if let Some(w) = args.wait_s {
        config.first_wait = Some(bounded(w, "--wait-s", "s", 0.0, 1e6)?);
    }
    config.moving_start = args.moving_start;
    config.robot = args.robot.as_deref().map(robot_filter).transpose()?;
    config.validate().map_err(|e| CliError::input(format!("serve: {e}")))?;
    Ok(config)
}

/// `--controller HOST[:PORT]`: an IP address with or without a port, or a host name (its first address).
fn robot_filter(text: &str) -> Result<(std::net::IpAddr, Option<u16>), CliError> {
    let (ip, port) = robot_address(text)?;
    if port == Some(0) {
        return Err(CliError::input(format!(
            "--controller: `{text}`: port 0 is no sender's port; give none or the real one"
        )));
    }
    Ok((ip, port))
}

fn robot_address(text: &str) -> Result<(std::net::IpAddr, Option<u16>), CliError> {
    if let Ok(address) = text.parse::<std::net::SocketAddr>() {
        return Ok((address.ip(), Some(address.port())));
    }
    if let Ok(ip) = text.trim_start_matches('[').trim_end_matches(']').parse::<std::net::IpAddr>() {
        return Ok((ip, None));
    }
    let (host, port) = match text.rsplit_once(':') {
        Some((host, port)) => {
            let port = port.parse::<u16>().map_err(|_| {
                CliError::input(format!("--controller: `{text}`: the port `{port}` is not a number in 0..=65535"))
            })?;
            (host, Some(port))
        }
        None => (text, None),
    };
    let ip = (host, 0)
        .to_socket_addrs()
        .ok()
        .and_then(|mut a| a.next())
        .ok_or_else(|| {
            CliError::input(format!("--controller: `{text}` is not an address or a known host (HOST or HOST:PORT)"))
        })?
        .ip();
    Ok((ip, port))
}

/// Re-plans the file's program on the controller's cycle (its `sample_time_s` is replaced).
fn on_cycle(spec: &mut RunSpec, cycle: f64) -> Result<(), CliError> {
    let mut program = RunProgram::new(cycle).map_err(|e| CliError::input(format!("--cycle-ms: {e}")))?;
    for segment in spec.program.segments() {
        program.push(*segment).map_err(|e| CliError::input(format!("--cycle-ms: {e}")))?;
    }
    if program.sample_count() > MAX_SAMPLES {
        return Err(CliError::input(format!(
            "--cycle-ms: the program lasts {:.3} s, i.e. {} cycles; at most {MAX_SAMPLES} are supported",
            program.duration(),
            program.sample_count()
        )));
    }
    *spec.program = program;
    spec.config.sample_time = cycle;
    Ok(())
}

/// `wristpass serve`.
pub fn serve(args: &ServeArgs) -> Result<(), CliError> {
    let source = Source::read(&args.file)?;
    let mut spec = spec::load(source, Overrides { no_sas: false, predictive: args.predictive })?;
    let file_sample_time = spec.program.sample_time();
    let config = config(args, &spec)?;
    on_cycle(&mut spec, config.cycle)?;
    outdir::check("--out", &args.out, OUTPUTS)?;
    let start_speed = spec.program.segments().first().map_or(0.0, |s| s.time_law.start_speed());
    if start_speed > 0.0 && !args.moving_start {
        return Err(CliError::input(format!(
            "{}: the program starts at {start_speed} m/s, but a robot at rest cannot jump to a speed in one cycle; \
             start with a trapezoid or double-S time law, or pass --moving-start if the robot enters the streaming \
             at that speed",
            spec.source.name
        )));
    }

    if args.samples_per_cycle == 0 {
        return Err(CliError::input("--samples-per-cycle: 0 would never finish the look-ahead (expected >= 1)"));
    }
    let spread = Some(args.samples_per_cycle);
    // Before anything moves: a dry run of the same controller over the whole program, so that a program
    // that would break a bound or fail is refused instead of stopped half-way.
    let dry = run::simulate(&spec, spread)?;
    if let Some((k, joint, value)) = dry.first_limit_violation {
        return Err(CliError::failure(format!(
            "{}: q{joint} = {:.4}° leaves the robot's position limits at cycle {k} (the SAS holds the joints there: \
             docs/sas.md, joint position limits); nothing was sent",
            spec.source.name,
            value.to_degrees()
        )));
    }
    if !dry.feasible() {
        return Err(CliError::failure(format!(
            "{}: the program is not feasible at a {} ms cycle (`wristpass run` with sample_time_s = {} shows why); nothing was sent",
            spec.source.name, args.cycle_ms, config.cycle
        )));
    }
    // What `run` would warn about (e.g. a segment that ends at rest with the tool still tilted): said before
    // anything moves, and kept in summary.json.
    let warnings = run::warnings(&spec, &dry);
    let controller = Controller::new(
        spec.robot,
        spec.bounds,
        run::controller_config(&spec, spread),
        (*spec.program).clone(),
        InitialState::Joints(spec.initial),
    )
    .map_err(|e| run::controller_error(&spec, e))?;
    let mut joints = Box::new(ControllerSource::new(controller));

    let address = args
        .rsi
        .to_socket_addrs()
        .map_err(|e| CliError::input(format!("--rsi: `{}` is not a HOST:PORT address: {e}", args.rsi)))?
        .next()
        .ok_or_else(|| CliError::input(format!("--rsi: `{}` resolves to no address", args.rsi)))?;
    let socket =
        UdpSocket::bind(address).map_err(|e| CliError::failure(format!("--rsi: cannot bind UDP {address}: {e}")))?;
    let bound = socket.local_addr().map_err(|e| CliError::failure(format!("--rsi: {e}")))?;
    install_interrupt()?;
    crate::say!("wristpass serve: listening on {bound} (KUKA RSI, cycle {} ms)", args.cycle_ms);
    let start = config.convention.to_maker(&spec.initial);
    let start: Vec<String> = start.iter().map(|q| format!("{:.4}", q.to_degrees())).collect();
    crate::say!(
        "  the robot must stand at A1..A6 = [{}]° (AIPos and ASPos within {:.4}°) when the first datagram comes",
        start.join(", "),
        config.start_tolerance.to_degrees()
    );
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    let _ = std::io::stdout().flush();

    // The log holds the program, the hold and a braking stop; a longer hold is counted, not stored.
    let hold = config.hold_cycles.unwrap_or((300.0 / config.cycle) as u64) as usize;
    let mut log = Vec::with_capacity(spec.program.sample_count() + hold.min(1 << 20) + 10_000);
    let report = serve_session(&socket, &mut Rsi::new(), joints.as_mut(), &config, &mut log, &INTERRUPTED);

    // From here on the robot has (perhaps) moved: every failure is reported together with the session's
    // ending, never instead of it.
    let written = if report.ending == Ending::NoRobot {
        Ok(())
    } else {
        let planned = Planned { warnings: &warnings, final_deviation: dry.records.last().map_or(0.0, |r| r.deviation) };
        let summary = summary(
            &spec,
            &config,
            &report,
            &log,
            (file_sample_time, args.samples_per_cycle),
            bound.to_string(),
            &planned,
        );
        write_outputs(&args.out, &log, &summary)
    };
    // A stdout that cannot be written (closed, full) loses only the summary lines: the ending goes to
    // stderr as well, and the exit code is the session's.
    let printed = if args.quiet {
        Ok(())
    } else {
        let wrote = report.ending != Ending::NoRobot && written.is_ok();
        print_summary(&spec, &config, &report, &log, file_sample_time, wrote.then_some(args.out.as_path()))
    };
    let session = match report.ending {
        Ending::Completed => Ok(()),
        Ending::Fault { cycle, fault } => {
            Err(CliError { code: EXIT_FAILURE, message: format!("stopped at cycle {cycle}: {fault}") })
        }
        Ending::Interrupted { cycle } => Err(CliError {
            code: u8::try_from(outdir::signal_exit_code(SIGNAL.load(Ordering::Relaxed) as i32)).unwrap_or(130),
            message: format!("interrupted at cycle {cycle}: the robot was braked to rest"),
        }),
        Ending::NoRobot => Err(CliError::failure(format!(
            "no RSI datagram within --wait-s {} s on {bound}{}; nothing written",
            config.first_wait.unwrap_or(0.0),
            if report.foreign > 0 {
                format!(
                    " from --controller {} ({} datagrams from other senders ignored)",
                    args.robot.as_deref().unwrap_or(""),
                    report.foreign
                )
            } else {
                String::new()
            }
        ))),
    };
    finish(session, written, printed, report.cycles, &args.out, args.quiet)
}

/// The command's result from the session's ending, the outputs and stdout. The session's exit code wins
/// when it is not 0; a completed session whose outputs were not written fails with the outputs' error.
/// Every message says how the session ended.
fn finish(
    session: Result<(), CliError>,
    written: Result<(), CliError>,
    printed: Result<(), CliError>,
    cycles: u64,
    out: &Path,
    quiet: bool,
) -> Result<(), CliError> {
    match (session, written) {
        (Ok(()), Ok(())) => {
            if let Err(e) = printed {
                eprintln!(
                    "wristpass serve: completed, {cycles} cycles answered; outputs written to {} ({})",
                    out.display(),
                    e.message
                );
            } else if !quiet {
                eprintln!("wristpass serve: completed, {cycles} cycles answered; outputs written to {}", out.display());
            }
            Ok(())
        }
        (Ok(()), Err(e)) => Err(CliError {
            code: e.code,
            message: format!(
                "the session completed ({cycles} cycles answered), but the outputs were not written: {}",
                e.message
            ),
        }),
        (Err(s), Ok(())) => {
            let written = if s.message.starts_with("no RSI datagram") { "" } else { "; outputs written" };
            Err(CliError { code: s.code, message: format!("{}{written}", s.message) })
        }
        (Err(s), Err(e)) => Err(CliError {
            code: s.code,
            message: format!("{}; the outputs were not written: {}", s.message, e.message),
        }),
    }
}

/// `joints.csv` and `summary.json`, all or nothing.
fn write_outputs(dir: &Path, log: &[CycleRecord], summary: &serde_json::Value) -> Result<(), CliError> {
    let out = OutputDir::begin("--out", dir, OUTPUTS)?;
    write_csv(&out.file("joints.csv"), log).map_err(|e| out.failure(format!("joints.csv: {e}")))?;
    let text = serde_json::to_string_pretty(summary).map_err(|e| out.failure(format!("summary.json: {e}")))?;
    fs::write(out.file("summary.json"), text + "\n").map_err(|e| out.failure(format!("summary.json: {e}")))?;
    out.commit()
}

fn status_name(status: &Option<Result<Status, ControllerError>>) -> &'static str {
    match status {
        None => "",
        Some(Ok(Status::Nominal)) => "nominal",
        Some(Ok(Status::Active)) => "active",
        Some(Ok(Status::BoundsInfeasible)) => "bounds-infeasible",
        Some(Ok(Status::Finished)) => "finished",
        Some(Err(ControllerError::IkFailed { .. })) => "ik-failed",
        Some(Err(ControllerError::InvalidSample { .. })) => "invalid-sample",
        Some(Err(_)) => "failed",
    }
}

fn write_csv(path: &Path, log: &[CycleRecord]) -> Result<(), String> {
    let file = fs::File::create(path).map_err(|e| e.to_string())?;
    let mut w = csv::Writer::from_writer(BufWriter::new(file));
    let mut header = vec!["cycle".to_string(), "ipoc".into(), "t_s".into(), "phase".into(), "status".into()];
    header.extend((1..=6).map(|i| format!("q{i}_cmd_rad")));
    header.extend((1..=6).map(|i| format!("q{i}_actual_rad")));
    header.extend([
        "tracking_error_rad".into(),
        "latency_us".into(),
        "late_replies".into(),
        "lookahead_samples".into(),
    ]);
    w.write_record(&header).map_err(|e| e.to_string())?;
    for (k, r) in log.iter().enumerate() {
        let mut row = vec![k.to_string(), r.stamp.to_string(), num(r.received), r.phase.name().into()];
        row.push(status_name(&r.status).into());
        row.extend(r.command.iter().map(|v| num(*v)));
        row.extend(r.actual.iter().map(|v| num(*v)));
        row.push(num(r.tracking_error));
        row.push(num(r.latency_ns as f64 / 1000.0));
        row.push(r.late_replies.map_or(String::new(), |d| d.to_string()));
        row.push(r.lookahead_samples.to_string());
        w.write_record(&row).map_err(|e| e.to_string())?;
    }
    w.flush().map_err(|e| e.to_string())
}

/// Reply latency (µs): median, p99, max.
fn latency_us(log: &[CycleRecord]) -> (f64, f64, f64) {
    let mut ns: Vec<u64> = log.iter().map(|r| r.latency_ns).collect();
    if ns.is_empty() {
        return (0.0, 0.0, 0.0);
    }
    ns.sort_unstable();
    let at = |q: f64| ns[((ns.len() - 1) as f64 * q).round() as usize] as f64 / 1000.0;
    (at(0.5), at(0.99), at(1.0))
}

fn ending_json(ending: &Ending) -> serde_json::Value {
    match ending {
        Ending::Completed => json!({ "kind": "completed" }),
        Ending::Interrupted { cycle } => json!({ "kind": "interrupted", "cycle": cycle }),
        Ending::NoRobot => json!({ "kind": "no-robot" }),
        Ending::Fault { cycle, fault } => {
            let kind = match fault {
                Fault::StartMismatch { .. } => "start-mismatch",
                Fault::InvalidConfig(_) => "invalid-config",
                Fault::Malformed(_) => "malformed-datagram",
                Fault::StampNotIncreasing { .. } => "ipoc-not-increasing",
                Fault::Tracking { .. } => "tracking-error",
                Fault::Controller(_) => "controller-failure",
                Fault::Bound(_) => "joint-bound",
                Fault::MissedReply(_) => "missed-reply",
                Fault::RobotSilent => "robot-silent",
                Fault::Encode(_) => "encode",
                Fault::Socket(_) => "socket",
            };
            json!({ "kind": "fault", "fault": kind, "cycle": cycle, "message": fault.to_string() })
        }
    }
}

fn violation_text(v: &Option<Violation>) -> Option<String> {
    v.map(|v| match v {
        Violation::Velocity { k, joint, value } => format!("velocity of q{joint} at cycle {k}: {value} rad/s"),
        Violation::Acceleration { k, joint, value } => format!("acceleration of q{joint} at cycle {k}: {value} rad/s²"),
        Violation::Position { k, joint, value } => {
            format!("position of q{joint} at cycle {k}: {value} rad, outside its limits")
        }
    })
}

/// What the dry run before the session said about the program.
struct Planned<'a> {
    /// `run`'s warnings.
    warnings: &'a [String],
    /// The orientation deviation (rad) at the program's last sample: not 0 when a segment that ends at
    /// rest ends tilted.
    final_deviation: f64,
}

fn summary(
    spec: &RunSpec,
    config: &ServeConfig,
    report: &Report,
    log: &[CycleRecord],
    (file_sample_time, samples_per_cycle): (f64, usize),
    address: String,
    planned: &Planned,
) -> serde_json::Value {
    let (median, p99, max) = latency_us(log);
    let s = &report.statuses;
    let phase_cycles = |p: Phase| log.iter().filter(|r| r.phase == p).count();
    json!({
        "file": spec.source.name,
        "title": spec.title,
        "robot": spec.robot_name,
        "protocol": "KUKA RSI",
        "address": address,
        "peer": report.peer.map(|p| p.to_string()),
        "cycle_s": config.cycle,
        "sample_time_s": {
            "file": file_sample_time,
            "used": config.cycle,
            "overridden": file_sample_time != config.cycle,
        },
        "ending": ending_json(&report.ending),
        "feasible": report.feasible(),
        "cycles": report.cycles,
        "program_cycles": report.program_cycles,
        "program_samples": spec.program.sample_count(),
        "motion_cycles": phase_cycles(Phase::Motion),
        "hold_cycles": phase_cycles(Phase::Hold),
        "stop_cycles": phase_cycles(Phase::Stop),
        "late_replies": report.late_replies,
        "robot_held_cycles": report.held_cycles,
        "malformed_datagrams": report.malformed,
        "foreign_datagrams": report.foreign,
        "log_records_dropped": report.dropped_records,
        "reply_latency_us": { "median": median, "p99": p99, "max": max },
        "max_tracking_error": {
            "joint": report.max_tracking.0,
            "rad": report.max_tracking.1,
            "deg": report.max_tracking.1.to_degrees(),
            "allowed_deg": config.max_tracking.to_degrees(),
        },
        "commands": {
            "checked_from_rest": !config.moving_start,
            "peak_velocity_ratio": report.checker.peak_velocity_ratio,
            "peak_acceleration_ratio": report.checker.peak_acceleration_ratio,
            "first_violation": violation_text(&report.checker.first_violation),
        },
        "samples_per_cycle": samples_per_cycle,
        "lookahead_samples_per_cycle_max": log.iter().map(|r| r.lookahead_samples).max().unwrap_or(0),
        "sas_status_counts": {
            "nominal": s.nominal,
            "active": s.active,
            "bounds_infeasible": s.bounds_infeasible,
            "ik_failed": s.ik_failed,
            "invalid_sample": s.invalid_sample,
            "other_failure": s.other_failure,
        },
        "planned_final_deviation_rad": planned.final_deviation,
        "warnings": planned.warnings,
    })
}

fn print_summary(
    spec: &RunSpec,
    config: &ServeConfig,
    report: &Report,
    log: &[CycleRecord],
    file_sample_time: f64,
    wrote: Option<&Path>,
) -> Result<(), CliError> {
    let (median, p99, max) = latency_us(log);
    crate::say!(
        "{}: {} on {}, KUKA RSI at {} s per cycle",
        spec.source.name,
        spec.title,
        spec.robot_name,
        config.cycle
    );
    if file_sample_time != config.cycle {
        crate::say!("  the file's sample_time_s = {file_sample_time} s was replaced by the controller's cycle");
    }
    let ending = match report.ending {
        Ending::Completed => "completed".to_string(),
        Ending::Interrupted { cycle } => format!("interrupted at cycle {cycle}"),
        Ending::NoRobot => "no robot".to_string(),
        Ending::Fault { cycle, fault } => format!("stopped at cycle {cycle}: {fault}"),
    };
    crate::say!(
        "  {} cycles answered ({} of the program's {}), {ending}; late replies (robot's count) {}, cycles the robot held {}",
        report.cycles,
        report.program_cycles,
        spec.program.sample_count(),
        report.late_replies,
        report.held_cycles
    );
    crate::say!(
        "  reply latency: median {median:.1} µs, p99 {p99:.1} µs, max {max:.1} µs; largest tracking error {:.4}° (q{})",
        report.max_tracking.1.to_degrees(),
        report.max_tracking.0
    );
    crate::say!(
        "  commands: peak |dq|/bound {:.4}, |ddq|/bound {:.4}{}",
        report.checker.peak_velocity_ratio,
        report.checker.peak_acceleration_ratio,
        if config.moving_start { " (moving start: the first two steps are not checked)" } else { "" }
    );
    if report.foreign > 0 {
        crate::say!("  {} datagrams from other senders than the robot were ignored", report.foreign);
    }
    if let Some(out) = wrote {
        crate::say!("  wrote {}/{{{}}}", out.display(), OUTPUT_FILES.join(", "));
    }
    Ok(())
}
