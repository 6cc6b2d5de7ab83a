//! The whole campaign: test set → trajectories → runs (in parallel, deterministic) → records.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;
use wristpass::math::Shown;

use rayon::prelude::*;
use serde::Serialize;

use crate::run::{Method, Record, Runner, RunnerConfig, Trajectory};
use crate::testset::{lines_for_offset, subsample, TestLine, TestSetConfig, WorkspaceCount};

/// Progress reporting (implemented by the CLI with a progress bar) and cancellation (the Python package's
/// Ctrl-C). Called from worker threads.
pub trait Progress: Sync {
    /// A phase starts with `total` steps.
    fn start(&self, phase: &str, total: u64);
    /// `n` steps done.
    fn inc(&self, n: u64);
    /// The phase is over.
    fn finish(&self);
    /// The caller wants the campaign stopped: [`run_campaign_streaming`] asks while it builds the test set
    /// (before each pose and offset), after it, and before each job (one line at every speed), and then
    /// returns the error [`INTERRUPTED`]. By default never.
    fn cancelled(&self) -> bool {
        false
    }
}

/// The error of a campaign stopped by [`Progress::cancelled`].
pub const INTERRUPTED: &str = "interrupted";

/// No progress reporting.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _phase: &str, _total: u64) {}
    fn inc(&self, _n: u64) {}
    fn finish(&self) {}
}

/// Slowest speed accepted (m/s): below it a 0.58 m line has millions of samples.
pub const MIN_SPEED: f64 = 1e-3;
/// Fastest speed accepted (m/s).
pub const MAX_SPEED: f64 = 5.0;

/// What to run.
#[derive(Clone, Debug)]
pub struct CampaignConfig {
    /// The test set.
    pub testset: TestSetConfig,
    /// Methods and their settings.
    pub runner: RunnerConfig,
    /// Tool speeds (m/s). Paper: 0.1, 0.2, 0.3, 0.4.
    pub speeds: Vec<f64>,
    /// Offsets d (mm). Paper: 0, 1, 2, 5, 10.
    pub offsets_mm: Vec<f64>,
    /// Poses (1-based); empty: all.
    pub poses: Vec<usize>,
    /// At most this many lines per offset (deterministic stride subsample), None: all.
    pub limit_lines: Option<usize>,
    /// Worker threads (a local rayon pool); 0: rayon's default (one per core).
    pub threads: usize,
}

impl CampaignConfig {
    /// The paper's Table II campaign for `robot` with `methods`.
    pub fn paper(robot: wristpass::kinematics::Robot, methods: Vec<Method>) -> Self {
        Self {
            testset: TestSetConfig::default(),
            runner: RunnerConfig::paper(robot, methods),
            speeds: vec![0.1, 0.2, 0.3, 0.4],
            offsets_mm: vec![0.0, 1.0, 2.0, 5.0, 10.0],
            poses: Vec::new(),
            limit_lines: None,
            threads: 0,
        }
    }

    /// Checks the settings.
    ///
    /// # Errors
    /// A message naming the bad setting and value.
    pub fn validate(&self) -> Result<(), String> {
        self.testset.validate()?;
        if self.speeds.is_empty() {
            return Err("speeds: at least one speed is needed".into());
        }
        if let Some(v) = self.speeds.iter().find(|v| !(v.is_finite() && (MIN_SPEED..=MAX_SPEED).contains(*v))) {
            return Err(format!("speeds: {} m/s must lie in [{MIN_SPEED}, {MAX_SPEED}] m/s", Shown(*v)));
        }
        if self.offsets_mm.is_empty() {
            return Err("offsets_mm: at least one offset is needed".into());
        }
        if let Some(v) = self.offsets_mm.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
            return Err(format!("offsets_mm: {} is not an offset >= 0 mm", Shown(*v)));
        }
        let n = self.testset.pose_count();
        if let Some(p) = self.poses.iter().find(|p| **p == 0 || **p > n) {
            return Err(format!("poses: {p} is not a pose index in 1..={n}"));
        }
        if self.limit_lines == Some(0) {
            return Err("limit_lines: must be >= 1".into());
        }
        if (self.testset.sample_time - self.runner.sas.sample_time).abs() > 0.0 {
            return Err(format!(
                "sample_time: the test set's {} s differs from the SAS's {} s",
                self.testset.sample_time, self.runner.sas.sample_time
            ));
        }
        Ok(())
    }
}

/// Wall-clock timings (not deterministic; kept out of the records).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Timing {
    /// Test-set generation (workspace filter) (s).
    pub testset_s: f64,
    /// Runs (s).
    pub runs_s: f64,
    /// Worker threads used.
    pub threads: usize,
    /// Trajectories run.
    pub trajectories: usize,
    /// Mean wall time per trajectory and thread (ms): runs_s · threads / trajectories.
    pub per_trajectory_ms: f64,
}

/// The campaign's output.
#[derive(Clone, Debug)]
pub struct CampaignResult {
    /// Every record, sorted by (offset, speed, pose, centre, direction) then method, the ceiling last.
    pub records: Vec<Record>,
    /// Workspace-filter counts per offset (before any `limit_lines`).
    pub workspace: Vec<WorkspaceCount>,
    /// Lines run per offset (after `limit_lines`).
    pub lines_run: Vec<(f64, usize)>,
    /// Timings.
    pub timing: Timing,
}

/// Builds a local rayon pool with `threads` workers (0: rayon's default).
///
/// # Errors
/// A message if the pool cannot be built.
pub fn pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| format!("--threads {threads}: {e}"))
}

/// The test lines of every offset (parallel over poses, deterministic order), with the filter counts.
pub fn build_lines(config: &CampaignConfig) -> (Vec<Vec<TestLine>>, Vec<WorkspaceCount>) {
    build_lines_cancellable(config, &|| false).unwrap_or_default()
}

/// [`build_lines`], stopped when `cancelled()` (asked before the lines of each pose and offset) returns
/// true: then None.
pub fn build_lines_cancellable(
    config: &CampaignConfig,
    cancelled: &(dyn Fn() -> bool + Sync),
) -> Option<(Vec<Vec<TestLine>>, Vec<WorkspaceCount>)> {
    let robot = config.runner.robot;
    let poses: Vec<usize> =
        if config.poses.is_empty() { (1..=config.testset.pose_count()).collect() } else { config.poses.clone() };
    let jobs: Vec<(usize, usize)> =
        (0..config.offsets_mm.len()).flat_map(|o| poses.iter().map(move |p| (o, *p))).collect();
    let parts: Vec<(Vec<TestLine>, WorkspaceCount)> = jobs
        .par_iter()
        .map(|(o, p)| (!cancelled()).then(|| lines_for_offset(&robot, &config.testset, &[*p], config.offsets_mm[*o])))
        .collect::<Option<_>>()?;
    let mut lines = vec![Vec::new(); config.offsets_mm.len()];
    let mut counts: Vec<WorkspaceCount> =
        config.offsets_mm.iter().map(|d| WorkspaceCount { offset_mm: *d, ..WorkspaceCount::default() }).collect();
    for ((o, _), (l, c)) in jobs.iter().zip(parts) {
        lines[*o].extend(l);
        let t = &mut counts[*o];
        t.candidates += c.candidates;
        t.inside += c.inside;
        t.unreachable += c.unreachable;
        t.limits += c.limits;
        t.per_pose.extend(c.per_pose);
    }
    Some((lines, counts))
}

/// The lines run per offset, after the `limit_lines` subsample, in record order; and their count per
/// offset. `lines` is [`build_lines`]'s.
pub fn chosen_lines(config: &CampaignConfig, lines: &[Vec<TestLine>]) -> (Vec<Vec<TestLine>>, Vec<(f64, usize)>) {
    let chosen: Vec<Vec<TestLine>> = lines.iter().map(|l| subsample(l, config.limit_lines)).collect();
    let lines_run = chosen.iter().zip(&config.offsets_mm).map(|(c, d)| (*d, c.len())).collect();
    (chosen, lines_run)
}

/// The trajectories of the campaign in run (and record) order: offset, speed, then line, after the
/// `limit_lines` subsample; and the lines run per offset. `lines` is [`build_lines`]'s.
pub fn trajectories(config: &CampaignConfig, lines: &[Vec<TestLine>]) -> (Vec<Trajectory>, Vec<(f64, usize)>) {
    let (chosen, lines_run) = chosen_lines(config, lines);
    let mut trajectories = Vec::new();
    for offset_lines in &chosen {
        for &speed in &config.speeds {
            trajectories.extend(offset_lines.iter().map(|line| Trajectory { line: *line, speed }));
        }
    }
    (trajectories, lines_run)
}

/// Where each record goes, in record order (called from the worker threads, one call at a time).
pub type RecordSink<'a> = dyn FnMut(Record) -> Result<(), String> + Send + 'a;

/// The reorder buffer between the workers and the sink. A job is one line at every speed; the records
/// are in (offset, speed, line) order, so the job of line j of an offset block gives its first-speed
/// records as soon as the jobs before it are in, and keeps the others until its whole block is in: at
/// most one offset's records are held, plus the jobs the workers finished ahead of the cursor.
struct Reorder<'s, 'a> {
    /// (first job, job count) of every offset block.
    blocks: Vec<(usize, usize)>,
    speeds: usize,
    /// The finished jobs not yet fully written: per speed, its records.
    done: Vec<Option<Vec<Vec<Record>>>>,
    /// Cursor: block, speed, job.
    block: usize,
    speed: usize,
    job: usize,
    sink: &'s mut RecordSink<'a>,
    error: Option<String>,
}

impl Reorder<'_, '_> {
    /// Takes the records of job `index` and writes everything that is now in order.
    fn insert(&mut self, index: usize, records: Vec<Vec<Record>>) {
        self.done[index] = Some(records);
        while self.error.is_none() && self.block < self.blocks.len() {
            let (first, count) = self.blocks[self.block];
            if self.job == first + count {
                self.speed += 1;
                self.job = first;
                if self.speed == self.speeds {
                    self.speed = 0;
                    self.block += 1;
                    self.job = self.blocks.get(self.block).map_or(0, |b| b.0);
                }
                continue;
            }
            let Some(job) = self.done[self.job].as_mut() else {
                break;
            };
            for r in std::mem::take(&mut job[self.speed]) {
                if let Err(e) = (self.sink)(r) {
                    self.error = Some(e);
                    break;
                }
            }
            if self.speed + 1 == self.speeds {
                self.done[self.job] = None;
            }
            self.job += 1;
        }
    }
}

/// Runs the campaign.
///
/// # Errors
/// A message naming the bad setting.
pub fn run_campaign(config: &CampaignConfig, progress: &dyn Progress) -> Result<CampaignResult, String> {
    let mut records = Vec::new();
    let mut result = run_campaign_streaming(config, progress, &mut |r| {
        records.push(r);
        Ok(())
    })?;
    result.records = records;
    Ok(result)
}

/// Runs the campaign, handing every record to `sink` in record order (the order of
/// [`CampaignResult::records`], the same for any thread count) while the runs go on; the returned
/// result's `records` is empty. The jobs (one line at all its speeds, sharing its detection,
/// [`Runner::run_line`]) are taken in order by every worker of the pool as it becomes free, so no worker
/// waits for another; memory: at most one offset's records (see the reorder buffer).
///
/// # Errors
/// A message naming the bad setting, the sink's first error (the workers then stop), or [`INTERRUPTED`]
/// once [`Progress::cancelled`] says so (the workers stop before their next job).
pub fn run_campaign_streaming(
    config: &CampaignConfig,
    progress: &dyn Progress,
    sink: &mut RecordSink<'_>,
) -> Result<CampaignResult, String> {
    config.validate()?;
    let runner = Runner::new(config.runner.clone())?;
    let pool = pool(config.threads)?;
    let threads = pool.current_num_threads();
    let t0 = Instant::now();
    progress.start("test set", 1);
    let cancelled = || progress.cancelled();
    let built = pool.install(|| build_lines_cancellable(config, &cancelled));
    progress.inc(1);
    progress.finish();
    let testset_s = t0.elapsed().as_secs_f64();
    let Some((lines, workspace)) = built.filter(|_| !progress.cancelled()) else {
        return Err(INTERRUPTED.into());
    };

    let (chosen, lines_run) = chosen_lines(config, &lines);
    drop(lines);
    let mut blocks = Vec::with_capacity(chosen.len());
    let mut jobs: Vec<TestLine> = Vec::new();
    for c in &chosen {
        blocks.push((jobs.len(), c.len()));
        jobs.extend(c);
    }
    let speeds = &config.speeds;
    let n = jobs.len() * speeds.len();
    let t1 = Instant::now();
    progress.start("trajectories", n as u64);
    let reorder = Mutex::new(Reorder {
        blocks,
        speeds: speeds.len(),
        done: vec![None; jobs.len()],
        block: 0,
        speed: 0,
        job: 0,
        sink,
        error: None,
    });
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let interrupted = AtomicBool::new(false);
    pool.scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|_| {
                while !stop.load(Ordering::Relaxed) {
                    if progress.cancelled() {
                        interrupted.store(true, Ordering::Relaxed);
                        stop.store(true, Ordering::Relaxed);
                        break;
                    }
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(line) = jobs.get(i) else {
                        break;
                    };
                    let records = runner.run_line(line, speeds);
                    progress.inc(speeds.len() as u64);
                    let mut buffer = reorder.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                    buffer.insert(i, records);
                    if buffer.error.is_some() {
                        stop.store(true, Ordering::Relaxed);
                    }
                }
            });
        }
    });
    progress.finish();
    if interrupted.into_inner() {
        return Err(INTERRUPTED.into());
    }
    if let Some(e) = reorder.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner).error {
        return Err(e);
    }
    let runs_s = t1.elapsed().as_secs_f64();
    let timing = Timing {
        testset_s,
        runs_s,
        threads,
        trajectories: n,
        per_trajectory_ms: if n > 0 { runs_s * threads as f64 * 1e3 / n as f64 } else { 0.0 },
    };
    Ok(CampaignResult { records: Vec::new(), workspace, lines_run, timing })
}
