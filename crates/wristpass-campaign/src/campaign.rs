//! The whole campaign: test set → trajectories → runs (in parallel, deterministic) → records.

use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::run::{Method, Record, Runner, RunnerConfig, Trajectory};
use crate::testset::{lines_for_offset, subsample, TestLine, TestSetConfig, WorkspaceCount};

/// Progress reporting (implemented by the CLI with a progress bar). Called from worker threads.
pub trait Progress: Sync {
    /// A phase starts with `total` steps.
    fn start(&self, phase: &str, total: u64);
    /// `n` steps done.
    fn inc(&self, n: u64);
    /// The phase is over.
    fn finish(&self);
}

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
            return Err(format!("speeds: {v} m/s must lie in [{MIN_SPEED}, {MAX_SPEED}] m/s"));
        }
        if self.offsets_mm.is_empty() {
            return Err("offsets_mm: at least one offset is needed".into());
        }
        if let Some(v) = self.offsets_mm.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
            return Err(format!("offsets_mm: {v} is not an offset >= 0 mm"));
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
    let robot = config.runner.robot;
    let poses: Vec<usize> =
        if config.poses.is_empty() { (1..=config.testset.pose_count()).collect() } else { config.poses.clone() };
    let jobs: Vec<(usize, usize)> =
        (0..config.offsets_mm.len()).flat_map(|o| poses.iter().map(move |p| (o, *p))).collect();
    let parts: Vec<(Vec<TestLine>, WorkspaceCount)> =
        jobs.par_iter().map(|(o, p)| lines_for_offset(&robot, &config.testset, &[*p], config.offsets_mm[*o])).collect();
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
    (lines, counts)
}

/// The trajectories of the campaign in run (and record) order: offset, speed, then line, after the
/// `limit_lines` subsample; and the lines run per offset. `lines` is [`build_lines`]'s.
pub fn trajectories(config: &CampaignConfig, lines: &[Vec<TestLine>]) -> (Vec<Trajectory>, Vec<(f64, usize)>) {
    let mut trajectories = Vec::new();
    let mut lines_run = Vec::new();
    for (o, offset_lines) in lines.iter().enumerate() {
        let chosen = subsample(offset_lines, config.limit_lines);
        lines_run.push((config.offsets_mm[o], chosen.len()));
        for &speed in &config.speeds {
            for line in &chosen {
                trajectories.push(Trajectory { line: *line, speed });
            }
        }
    }
    (trajectories, lines_run)
}

/// Runs the campaign.
///
/// # Errors
/// A message naming the bad setting.
pub fn run_campaign(config: &CampaignConfig, progress: &dyn Progress) -> Result<CampaignResult, String> {
    config.validate()?;
    let runner = Runner::new(config.runner.clone())?;
    let pool = pool(config.threads)?;
    let threads = pool.current_num_threads();
    let t0 = Instant::now();
    progress.start("test set", 1);
    let (lines, workspace) = pool.install(|| build_lines(config));
    progress.inc(1);
    progress.finish();
    let testset_s = t0.elapsed().as_secs_f64();

    let (trajectories, lines_run) = trajectories(config, &lines);
    let t1 = Instant::now();
    progress.start("trajectories", trajectories.len() as u64);
    let per: Vec<Vec<Record>> = pool.install(|| {
        trajectories
            .par_iter()
            .with_max_len(16)
            .map(|t| {
                let r = runner.run(t);
                progress.inc(1);
                r
            })
            .collect()
    });
    progress.finish();
    let runs_s = t1.elapsed().as_secs_f64();
    let n = trajectories.len();
    let timing = Timing {
        testset_s,
        runs_s,
        threads,
        trajectories: n,
        per_trajectory_ms: if n > 0 { runs_s * threads as f64 * 1e3 / n as f64 } else { 0.0 },
    };
    Ok(CampaignResult { records: per.into_iter().flatten().collect(), workspace, lines_run, timing })
}
