//! `wristpass rsi-emulator HOST:PORT`: plays a KUKA controller's side of RSI against a running
//! `wristpass serve`, on loopback or a test network, to try the server without a robot
//! (`wristpass_stream::emulator`, described in `docs/serve.md`).

use std::net::{ToSocketAddrs, UdpSocket};
use std::path::PathBuf;

use clap::Args;
use wristpass_stream::emulator::{self, EmulatorConfig, EmulatorEnd, Pace};

use crate::error::CliError;
use crate::numbers::parse_list;
use crate::spec::{self, Overrides, Source};

/// Arguments of `wristpass rsi-emulator`.
#[derive(Args, Debug)]
pub struct RsiEmulatorArgs {
    /// The address `wristpass serve` listens on.
    #[arg(value_name = "HOST:PORT")]
    pub server: String,
    /// Start at this trajectory file's initial joints (in the robot's axis convention).
    #[arg(long, value_name = "FILE", required_unless_present = "start_deg", conflicts_with = "start_deg")]
    pub file: Option<PathBuf>,
    /// Start at these axis positions (°, the robot's axis convention), comma-separated.
    #[arg(long, value_name = "A1,..,A6", allow_hyphen_values = true)]
    pub start_deg: Option<String>,
    /// The interpolation cycle (ms).
    #[arg(long, value_name = "MS", default_value_t = 4.0)]
    pub cycle_ms: f64,
    /// Most cycles sent.
    #[arg(long, value_name = "N", default_value_t = 10_000)]
    pub cycles: usize,
    /// Send the next datagram as soon as the reply came, not on the cycle's clock.
    #[arg(long)]
    pub lockstep: bool,
    /// Stop after this many late replies in a row (the controller's limit).
    #[arg(long, value_name = "N", default_value_t = 25)]
    pub max_late: usize,
}

/// `wristpass rsi-emulator`.
pub fn rsi_emulator(args: &RsiEmulatorArgs) -> Result<(), CliError> {
    let start_deg: [f64; 6] = match (&args.file, &args.start_deg) {
        (_, Some(list)) => parse_list::<6>("--start-deg", list)?,
        (Some(file), None) => {
            let spec = spec::load(Source::read(file)?, Overrides::default())?;
            let q = spec.robot.parameters().convention.to_maker(&spec.initial);
            core::array::from_fn(|i| q[i].to_degrees())
        }
        (None, None) => return Err(CliError::input("give --file FILE or --start-deg A1,..,A6")),
    };
    if !(args.cycle_ms.is_finite() && args.cycle_ms > 0.0 && args.cycle_ms <= 1000.0) {
        return Err(CliError::input(format!("--cycle-ms: expected a value in (0, 1000] ms, got {}", args.cycle_ms)));
    }
    if args.cycles == 0 || args.cycles > emulator::MAX_CYCLES {
        return Err(CliError::input(format!(
            "--cycles: expected 1 to {} (the emulator keeps every cycle's axes), got {}",
            emulator::MAX_CYCLES,
            args.cycles
        )));
    }
    if args.max_late == 0 {
        return Err(CliError::input("--max-late: expected >= 1"));
    }
    let server = args
        .server
        .to_socket_addrs()
        .map_err(|e| CliError::input(format!("HOST:PORT: `{}` is not an address: {e}", args.server)))?
        .next()
        .ok_or_else(|| CliError::input(format!("HOST:PORT: `{}` resolves to no address", args.server)))?;
    // A server on loopback is reached from loopback: nothing listens on the other interfaces.
    let local = match (server.is_ipv4(), server.ip().is_loopback()) {
        (true, true) => "127.0.0.1:0",
        (true, false) => "0.0.0.0:0",
        (false, true) => "[::1]:0",
        (false, false) => "[::]:0",
    };
    let socket = UdpSocket::bind(local).map_err(|e| CliError::failure(format!("cannot bind UDP: {e}")))?;
    socket.connect(server).map_err(|e| CliError::failure(format!("cannot reach {server}: {e}")))?;
    let config = EmulatorConfig {
        cycle: args.cycle_ms / 1000.0,
        reply_deadline: args.cycle_ms / 1000.0,
        pace: if args.lockstep { Pace::Lockstep } else { Pace::RealTime },
        max_late_in_row: args.max_late,
        ..EmulatorConfig::new(start_deg, args.cycles)
    };
    let report = emulator::run(&socket, &config).map_err(|e| CliError::failure(format!("emulator: {e}")))?;
    let last = report.joints_deg.last().copied().unwrap_or(start_deg);
    let last: Vec<String> = last.iter().map(|a| format!("{a:.4}")).collect();
    crate::say!(
        "{} cycles sent, {} answered in time, {} late; {}; last axes [{}]°",
        report.joints_deg.len(),
        report.answered,
        report.late,
        match report.end {
            EmulatorEnd::Cycles => "cycle count reached".to_string(),
            EmulatorEnd::ServerSilent =>
                format!("the server stopped answering ({} missing replies in a row)", args.max_late),
        },
        last.join(", ")
    );
    Ok(())
}
