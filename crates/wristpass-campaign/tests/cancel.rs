//! A campaign stops when its `Progress` says it is cancelled (the Python package's Ctrl-C): the workers take
//! no further job and the campaign returns the error `interrupted`; a `Progress` that never cancels (the
//! trait's default) runs the campaign whole.

use std::sync::atomic::{AtomicU64, Ordering};

use wristpass::kinematics::presets;
use wristpass_campaign::campaign::{run_campaign, CampaignConfig, NoProgress, Progress, INTERRUPTED};
use wristpass_campaign::run::Method;

/// Cancels once `after` trajectories are done; counts them.
struct CancelAfter {
    after: u64,
    done: AtomicU64,
}

impl Progress for CancelAfter {
    fn start(&self, _phase: &str, _total: u64) {}
    fn inc(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }
    fn finish(&self) {}
    fn cancelled(&self) -> bool {
        self.done.load(Ordering::Relaxed) > self.after
    }
}

fn config(threads: usize) -> CampaignConfig {
    let mut cfg = CampaignConfig::paper(presets::comau_smart_six(), vec![Method::Paper]);
    cfg.poses = vec![9];
    cfg.offsets_mm = vec![0.0];
    cfg.speeds = vec![0.4, 0.3];
    cfg.limit_lines = Some(12);
    cfg.threads = threads;
    cfg
}

#[test]
fn a_cancelled_campaign_stops_before_its_next_job() {
    for threads in [1, 2] {
        // The test-set step counts 1; then each job (one line at both speeds) counts 2.
        let progress = CancelAfter { after: 3, done: AtomicU64::new(0) };
        let err = run_campaign(&config(threads), &progress).unwrap_err();
        assert_eq!(err, INTERRUPTED);
        let done = progress.done.load(Ordering::Relaxed);
        // The test set and at most one job per worker after the cancel: far from the 12 lines.
        assert!(done <= 1 + 2 * (1 + threads as u64), "{threads} threads: {done} steps done");
    }
}

#[test]
fn a_campaign_cancelled_during_the_test_set_runs_no_job() {
    let progress = CancelAfter { after: 0, done: AtomicU64::new(0) };
    assert_eq!(run_campaign(&config(1), &progress).unwrap_err(), INTERRUPTED);
    assert_eq!(progress.done.load(Ordering::Relaxed), 1);
}

#[test]
fn the_default_progress_never_cancels() {
    let never = CancelAfter { after: u64::MAX, done: AtomicU64::new(0) };
    let a = run_campaign(&config(2), &never).unwrap();
    let b = run_campaign(&config(1), &NoProgress).unwrap();
    assert_eq!(a.records.len(), 2 * 12);
    assert_eq!(a.records, b.records);
}
