//! Tail latency of `Sas::step` on the Fig. 10 line: every call timed on its own, over ≥ 10⁶ calls, idle
//! (nominal IK) and active (the transient through the window), with the machine's noise floor (an empty
//! call timed the same way). Reports median, p99, p99.9, p99.99 and max in ns. On Linux the thread is first
//! pinned to one core (`sched_setaffinity`); the report says whether that worked.
//!
//! Run: `cargo bench -p wristpass --bench step_latency` (about 5 s; `-- --steps N` for another count).
//! Criterion measures medians well (`--bench sas`); this binary exists for the tails, which it cannot show.

use std::hint::black_box;
use std::time::Instant;

#[path = "common/fig10.rs"]
mod fig10;

use wristpass::sas::{Sas, SasOutput, SasStatus};
use wristpass::trajectory::Sample;

/// Default number of timed calls per case.
const STEPS: usize = 1_000_000;

/// Pins the calling thread to the last CPU it may run on. Returns the CPU, or why not.
#[cfg(target_os = "linux")]
fn pin_to_one_core() -> Result<usize, String> {
    // SAFETY: `cpu_set_t` is plain data; the libc calls only read and write the set we own.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Err("sched_getaffinity failed".into());
        }
        let cpu = (0..libc::CPU_SETSIZE as usize).rev().find(|&c| libc::CPU_ISSET(c, &set)).ok_or("no CPU")?;
        let mut one: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut one);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &one) != 0 {
            return Err("sched_setaffinity failed".into());
        }
        Ok(cpu)
    }
}

#[cfg(not(target_os = "linux"))]
fn pin_to_one_core() -> Result<usize, String> {
    Err("pinning is only implemented on Linux".into())
}

/// Times `call` `n` times, one `Instant` pair per call (ns), into `out` (allocated once, before).
fn time_calls(n: usize, out: &mut Vec<u64>, mut call: impl FnMut(usize)) {
    out.clear();
    for i in 0..n {
        let t0 = Instant::now();
        call(i);
        out.push(t0.elapsed().as_nanos() as u64);
    }
}

/// Nearest-rank percentiles of the sorted sample.
fn report(name: &str, ns: &mut [u64]) {
    ns.sort_unstable();
    let q = |p: f64| ns[((p * ns.len() as f64).ceil() as usize).clamp(1, ns.len()) - 1];
    println!(
        "| {name} | {} | {} | {} | {} | {} | {} |",
        ns.len(),
        q(0.5),
        q(0.99),
        q(0.999),
        q(0.9999),
        ns[ns.len() - 1]
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let steps = args
        .iter()
        .position(|a| a == "--steps")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(STEPS);
    let pinned = pin_to_one_core();

    let (sas0, segment, q0, program) = fig10::setup();
    let mut samples = Vec::new();
    let mut s = Sample::default();
    while program.sample(samples.len(), &mut s) {
        samples.push(s);
    }
    // One reference run: which samples are idle before the window, and which are active.
    let mut sas = sas0.clone();
    sas.reset(&q0).unwrap();
    let _ = sas.begin_segment(&segment).unwrap();
    let start = sas.clone();
    let mut out = SasOutput::default();
    let statuses: Vec<SasStatus> = samples.iter().map(|x| sas.step(x, &mut out)).collect();
    let first_active = statuses.iter().position(|st| !matches!(st, SasStatus::Nominal)).expect("no active sample");
    let active_len = statuses[first_active..].iter().take_while(|st| !matches!(st, SasStatus::Nominal)).count();
    assert!(
        statuses[first_active..first_active + active_len]
            .iter()
            .all(|st| matches!(st, SasStatus::Active | SasStatus::BoundsInfeasible)),
        "unexpected status in the window"
    );
    let mut at_window = start.clone();
    for x in &samples[..first_active] {
        let _ = at_window.step(x, &mut out);
    }

    let mut ns = Vec::with_capacity(steps);
    println!(
        "Sas::step on the Fig. 10 line, {steps} timed calls per case ({}); ns per call",
        match &pinned {
            Ok(cpu) => format!("pinned to CPU {cpu}"),
            Err(why) => format!("not pinned: {why}"),
        }
    );
    println!("| case | calls | median | p99 | p99.9 | p99.99 | max |");
    println!("|---|---|---|---|---|---|---|");

    // Noise floor: the same timing around a call that does (almost) nothing.
    time_calls(steps, &mut ns, |i| {
        black_box(i);
    });
    report("noise floor (empty call)", &mut ns);

    // The continuity IK alone along the same samples (each solve hinted by the previous one): the step's
    // IK share, in the same run.
    let robot = *sas0.robot();
    let mut q = q0;
    let mut k = 0;
    time_calls(steps, &mut ns, |_| {
        if k == first_active {
            q = q0;
            k = 0;
        }
        let x = black_box(&samples[k]);
        if let Ok(n) = robot.inverse_near_matrix(&x.position, x.rotation.matrix(), &q) {
            q = n;
        }
        k += 1;
    });
    report("continuity IK alone (same samples)", &mut ns);

    // Idle: the samples before the window, restarting from the segment start (a plain clone) when they run out.
    let mut cur: Sas = start.clone();
    let mut k = 0;
    time_calls(steps, &mut ns, |_| {
        if k == first_active {
            cur = start.clone();
            k = 0;
        }
        black_box(cur.step(black_box(&samples[k]), &mut out));
        k += 1;
    });
    report(&format!("step idle ({first_active} samples, repeated)"), &mut ns);

    // Active: the transient, restarting from the state at the window start.
    let mut cur: Sas = at_window.clone();
    let mut k = 0;
    time_calls(steps, &mut ns, |_| {
        if k == active_len {
            cur = at_window.clone();
            k = 0;
        }
        black_box(cur.step(black_box(&samples[first_active + k]), &mut out));
        k += 1;
    });
    report(&format!("step active ({active_len} samples, repeated)"), &mut ns);
}
