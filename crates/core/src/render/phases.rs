//! The timed phases of a method's preprocess, as the progress display and `--stats`
//! show them.

use std::time::Instant;

use super::ProgressSink;

/// Seconds per named phase, in order, the method's counts, and the rays the phases traced.
#[derive(Clone, Debug, Default)]
pub struct PhaseReport {
    pub phases: Vec<(String, f64)>,
    pub counts: Vec<(String, f64)>,
    pub rays: u64,
}

impl PhaseReport {
    /// Runs `f` as the phase `name`: shown as one step of progress, its wall time kept.
    pub fn phase<R>(&mut self, progress: &dyn ProgressSink, name: &str, f: impl FnOnce() -> R) -> R {
        let start = Instant::now();
        progress.begin(name, 1);
        let r = f();
        progress.advance(1);
        progress.end();
        self.phases.push((name.to_string(), start.elapsed().as_secs_f64()));
        r
    }

    /// Adds a count.
    pub fn count(&mut self, name: &str, value: f64) {
        self.counts.push((name.to_string(), value));
    }

    /// Adds a phase timed elsewhere.
    pub fn push(&mut self, name: &str, seconds: f64) {
        self.phases.push((name.to_string(), seconds));
    }
}
