//! Distribution of the planning time, `Sas::begin_segment`, over the paper's test set (issue #14).
//!
//! Criterion (the `lookahead` bench) times two chosen lines; this binary gives the whole distribution that
//! the 2 ms control period has to hold: p50, p90, p99 and max over a deterministic subsample of the test set
//! (every offset of the default campaign, [`subsample`] of its lines, × the 4 speeds). Each trajectory is
//! planned `REPEATS` times and the fastest repeat is kept, so that a busy machine inflates the tail less. The
//! predictive look-ahead ([`LookaheadConfig::predictive`], which commits the first feasible plan), the same
//! with [`LookaheadConfig::least_deviation`] (the search before issue #14's item 3, as the baseline), the
//! same with the other order of its first two runs ([`LookaheadConfig::paper_first`]), the paper's
//! single-plan look-ahead ([`LookaheadConfig::default`]) and `begin_segment` without any look-ahead (the
//! detector and the orientation modifier alone, what every mode pays first) are timed in the same process,
//! interleaved per trajectory, and their ratios are printed. The planning cycle of the spread look-ahead
//! ([`Sas::begin_segment_deferred`] and its first slice of [`DEFAULT_SPREAD_SAMPLES_PER_CYCLE`] samples, what
//! a controller with `samples_per_cycle` runs in the segment's first cycle) is timed the same way.
//!
//! ```text
//! cargo bench -p wristpass-campaign --bench plan_latency                          # 8 lines per offset
//! WRISTPASS_PLAN_LINES=all cargo bench -p wristpass-campaign --bench plan_latency # the full test set
//! ```
//! `WRISTPASS_PLAN_LINES` is the number of lines per offset (or `all`), `WRISTPASS_PLAN_REPEATS` the repeats
//! per trajectory (default 3), `WRISTPASS_PLAN_PRESET` the SAS preset (default: the library's default,
//! [`SasConfig::default`]), so that two presets can be timed in one script. `WRISTPASS_PLAN_SEARCHES` is
//! `all` (the default) or `predictive,paper`: only the predictive SAS and its baseline, the paper's
//! single-plan look-ahead, for a run over the full test set in reasonable time:
//!
//! ```text
//! WRISTPASS_PLAN_LINES=all WRISTPASS_PLAN_REPEATS=1 WRISTPASS_PLAN_SEARCHES=predictive,paper \
//!     cargo bench -p wristpass-campaign --bench plan_latency
//! ```

use std::hint::black_box;
use std::time::Instant;

use wristpass::kinematics::presets;
use wristpass::sas::{LookaheadConfig, Sas, SasConfig, PRESETS};
use wristpass::trajectory::Segment;
use wristpass_campaign::campaign::CampaignConfig;
use wristpass_campaign::run::{Method, DEFAULT_SPREAD_SAMPLES_PER_CYCLE};
use wristpass_campaign::testset::{lines_for_offset, subsample, TestLine};

const DEFAULT_LINES_PER_OFFSET: usize = 8;
const DEFAULT_REPEATS: usize = 3;

/// `Some(n)` lines per offset, `None` for all, from `WRISTPASS_PLAN_LINES`.
fn lines_per_offset() -> Result<Option<usize>, String> {
    match std::env::var("WRISTPASS_PLAN_LINES") {
        Err(_) => Ok(Some(DEFAULT_LINES_PER_OFFSET)),
        Ok(v) if v == "all" => Ok(None),
        Ok(v) => match v.parse::<usize>() {
            Ok(n) if n > 0 => Ok(Some(n)),
            _ => Err(format!("WRISTPASS_PLAN_LINES: {v:?} is neither a positive count nor \"all\"")),
        },
    }
}

fn repeats() -> Result<usize, String> {
    match std::env::var("WRISTPASS_PLAN_REPEATS") {
        Err(_) => Ok(DEFAULT_REPEATS),
        Ok(v) => match v.parse::<usize>() {
            Ok(n) if (1..=1000).contains(&n) => Ok(n),
            _ => Err(format!("WRISTPASS_PLAN_REPEATS: {v:?} is not a count in 1..=1000")),
        },
    }
}

/// Whether every search is timed (`WRISTPASS_PLAN_SEARCHES` unset or `all`) or only the predictive SAS
/// and the paper's (`predictive,paper`).
fn all_searches() -> Result<bool, String> {
    match std::env::var("WRISTPASS_PLAN_SEARCHES") {
        Err(_) => Ok(true),
        Ok(v) if v == "all" => Ok(true),
        Ok(v) if v == "predictive,paper" => Ok(false),
        Ok(v) => Err(format!("WRISTPASS_PLAN_SEARCHES: {v:?} is neither \"all\" nor \"predictive,paper\"")),
    }
}

/// The trajectories of the default campaign (its offsets and speeds), `limit` lines per offset.
fn trajectories(campaign: &CampaignConfig, limit: Option<usize>) -> Vec<(TestLine, Segment)> {
    let mut out = Vec::new();
    for &offset in &campaign.offsets_mm {
        let (lines, _) = lines_for_offset(&campaign.runner.robot, &campaign.testset, &[], offset);
        for line in subsample(&lines, limit) {
            for &speed in &campaign.speeds {
                if let Ok(segment) = line.segment(speed, campaign.testset.sample_time) {
                    out.push((line, segment));
                }
            }
        }
    }
    out
}

/// Runs `call` on a fresh copy of `sas0` reset to `line`'s start, `repeats` times (the reset is not timed),
/// and returns the fastest time (seconds) with the last call's result; `None` when the reset fails.
fn fastest<R>(sas0: &Sas, line: &TestLine, repeats: usize, mut call: impl FnMut(&mut Sas) -> R) -> Option<(f64, R)> {
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..repeats {
        let mut sas = sas0.clone();
        sas.reset(&line.q_start).ok()?;
        let t0 = Instant::now();
        let result = black_box(call(&mut sas));
        best = best.min(t0.elapsed().as_secs_f64());
        last = Some(result);
    }
    last.map(|r| (best, r))
}

/// The fastest of `repeats` plans of `segment` from `line`'s start (seconds), and the work of the plan:
/// simulated samples and candidates tried (deterministic, unlike the time).
fn fastest_plan(sas0: &Sas, line: &TestLine, segment: &Segment, repeats: usize) -> (f64, f64, f64) {
    match fastest(sas0, line, repeats, |sas| sas.begin_segment(black_box(segment))) {
        Some((best, Ok(p))) => (best, p.lookahead.samples_simulated as f64, p.lookahead.candidates_tried as f64),
        Some((best, Err(_))) => (best, f64::NAN, f64::NAN),
        None => (f64::NAN, f64::NAN, f64::NAN),
    }
}

/// The fastest of `repeats` planning cycles of a spread look-ahead (seconds): the call that starts the
/// segment, [`Sas::begin_segment_deferred`] (detection, the paper's plan with its sign of γ, the search set
/// up), then the first slice of [`DEFAULT_SPREAD_SAMPLES_PER_CYCLE`] simulated samples, as the controller
/// runs them in the segment's first cycle with `samples_per_cycle`.
fn fastest_deferred_start(sas0: &Sas, line: &TestLine, segment: &Segment, repeats: usize) -> f64 {
    let cycle = |sas: &mut Sas| {
        if let Ok((_, mut search)) = sas.begin_segment_deferred(black_box(segment), 0.0) {
            black_box(search.advance(sas, DEFAULT_SPREAD_SAMPLES_PER_CYCLE));
        }
    };
    fastest(sas0, line, repeats, cycle).map_or(f64::NAN, |(best, ())| best)
}

/// The value at quantile `q` of sorted `v` (nearest rank).
fn quantile(v: &[f64], q: f64) -> f64 {
    let rank = (q * v.len() as f64).ceil() as usize;
    v[rank.clamp(1, v.len()) - 1]
}

/// Prints and returns p50, p90, p99 and max of the finite values in `v`, scaled by `scale`.
fn summary(name: &str, unit: &str, scale: f64, v: &[f64]) -> [f64; 4] {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        println!("{name:<24} (none)");
        return [f64::NAN; 4];
    }
    v.sort_by(f64::total_cmp);
    let s = [quantile(&v, 0.5), quantile(&v, 0.9), quantile(&v, 0.99), v[v.len() - 1]].map(|x| x * scale);
    println!(
        "{name:<24} p50 {:>9.3} {unit}   p90 {:>9.3} {unit}   p99 {:>9.3} {unit}   max {:>9.3} {unit}",
        s[0], s[1], s[2], s[3]
    );
    s
}

/// The SAS preset named by `WRISTPASS_PLAN_PRESET`, or the default.
fn preset() -> Result<SasConfig, String> {
    match std::env::var("WRISTPASS_PLAN_PRESET") {
        Err(_) => Ok(SasConfig::default()),
        Ok(name) => SasConfig::preset(&name).ok_or_else(|| {
            format!("WRISTPASS_PLAN_PRESET: unknown preset {name:?} (expected one of {})", PRESETS.join(", "))
        }),
    }
}

fn main() {
    let (limit, repeats, config, all) = match (lines_per_offset(), repeats(), preset(), all_searches()) {
        (Ok(l), Ok(r), Ok(c), Ok(a)) => (l, r, c, a),
        (Err(e), _, _, _) | (_, Err(e), _, _) | (_, _, Err(e), _) | (_, _, _, Err(e)) => {
            eprintln!("plan_latency: {e}");
            std::process::exit(2);
        }
    };
    let mut campaign = CampaignConfig::paper(presets::comau_smart_six(), vec![Method::Paper, Method::Predictive]);
    campaign.runner.sas = config;
    let runner = &campaign.runner;
    let sas = |lookahead: LookaheadConfig| {
        Sas::new(runner.robot, runner.bounds, runner.sas)
            .and_then(|s| s.with_lookahead(lookahead))
            .expect("valid configuration")
    };
    let predictive = sas(runner.predictive_lookahead);
    let least_deviation = sas(LookaheadConfig { least_deviation: true, ..runner.predictive_lookahead });
    let paper = sas(runner.paper_lookahead);
    let no_lookahead = sas(LookaheadConfig { enabled: false, ..runner.paper_lookahead });
    let other_order =
        sas(LookaheadConfig { paper_first: !runner.predictive_lookahead.paper_first, ..runner.predictive_lookahead });

    let cases = trajectories(&campaign, limit);
    let mut predictive_runs = Vec::with_capacity(cases.len());
    let mut least_deviation_runs = Vec::with_capacity(cases.len());
    let mut paper_runs = Vec::with_capacity(cases.len());
    let mut deferred_starts = Vec::with_capacity(cases.len());
    let mut other_order_runs = Vec::with_capacity(cases.len());
    let mut no_lookahead_runs = Vec::with_capacity(cases.len());
    for (line, segment) in &cases {
        paper_runs.push(fastest_plan(&paper, line, segment, repeats));
        predictive_runs.push(fastest_plan(&predictive, line, segment, repeats));
        if all {
            deferred_starts.push(fastest_deferred_start(&predictive, line, segment, repeats));
            least_deviation_runs.push(fastest_plan(&least_deviation, line, segment, repeats));
            other_order_runs.push(fastest_plan(&other_order, line, segment, repeats));
            no_lookahead_runs.push(fastest_plan(&no_lookahead, line, segment, repeats));
        }
    }
    let times = |runs: &[(f64, f64, f64)]| runs.iter().map(|r| r.0).filter(|t| t.is_finite()).collect::<Vec<_>>();
    let times_paper = times(&paper_runs);
    let times_predictive = times(&predictive_runs);
    let times_least_deviation = times(&least_deviation_runs);
    if times_paper.is_empty() || times_predictive.is_empty() || (all && times_least_deviation.is_empty()) {
        eprintln!("plan_latency: no trajectory could be planned");
        std::process::exit(1);
    }
    println!(
        "begin_segment over {} test-set trajectories ({} lines per offset × {} offsets × {} speeds), fastest of {} repeats:",
        times_predictive.len(),
        limit.map_or("all".to_string(), |n| n.to_string()),
        campaign.offsets_mm.len(),
        campaign.speeds.len(),
        repeats
    );
    let p = summary("predictive", "ms", 1e3, &times_predictive);
    let b = summary("paper", "ms", 1e3, &times_paper);
    let ratio = |name: &str, a: [f64; 4], b: [f64; 4]| {
        println!(
            "ratio {name}: p50 {:.2}   p90 {:.2}   p99 {:.2}   max {:.2}",
            a[0] / b[0],
            a[1] / b[1],
            a[2] / b[2],
            a[3] / b[3]
        );
    };
    ratio("predictive/paper", p, b);
    let cycle = campaign.testset.sample_time;
    let over = times_predictive.iter().filter(|t| **t > cycle).count();
    println!("predictive plans longer than one {:.0} ms cycle: {over} of {}", cycle * 1e3, times_predictive.len());
    let column = |runs: &[(f64, f64, f64)], i: usize| runs.iter().map(|r| [r.0, r.1, r.2][i]).collect::<Vec<_>>();
    summary("predictive samples", "  ", 1.0, &column(&predictive_runs, 1));
    summary("predictive candidates", "  ", 1.0, &column(&predictive_runs, 2));
    summary("paper samples", "  ", 1.0, &column(&paper_runs, 1));
    if !all {
        return;
    }
    let l = summary("least deviation", "ms", 1e3, &times_least_deviation);
    let other_name = if runner.predictive_lookahead.paper_first { "nominal first" } else { "paper first" };
    let o = summary(other_name, "ms", 1e3, &times(&other_order_runs));
    summary("no look-ahead", "ms", 1e3, &times(&no_lookahead_runs));
    ratio("predictive/least deviation", p, l);
    ratio(&format!("predictive/{other_name}"), p, o);
    summary(&format!("spread planning cycle ({DEFAULT_SPREAD_SAMPLES_PER_CYCLE})"), "ms", 1e3, &deferred_starts);
    let over = deferred_starts.iter().filter(|t| **t > cycle).count();
    println!("spread planning cycles longer than one {:.0} ms cycle: {over} of {}", cycle * 1e3, deferred_starts.len());
    summary("least deviation samples", "  ", 1.0, &column(&least_deviation_runs, 1));
    summary("least dev. candidates", "  ", 1.0, &column(&least_deviation_runs, 2));
    summary(&format!("{other_name} samples"), "  ", 1.0, &column(&other_order_runs, 1));
}
