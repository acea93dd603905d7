//! The timed phases of a method's preprocess, as the progress display and `--stats`
//! show them, and what became of the photon map and cache files it read or wrote.

use std::path::PathBuf;
use std::time::Instant;

use super::ProgressSink;

/// Seconds per named phase, in order, the method's counts (its own type `C`), and the
/// rays the phases traced.
#[derive(Clone, Debug, Default)]
pub struct PhaseReport<C = ()> {
    pub phases: Vec<(String, f64)>,
    pub counts: C,
    pub rays: u64,
}

impl<C> PhaseReport<C> {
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

    /// Runs `f` as the phase `name` without progress (a file read or written): its wall time
    /// is kept whether it succeeds or not.
    pub fn timed<T, E>(&mut self, name: &str, f: impl FnOnce() -> Result<T, E>) -> Result<T, E> {
        let start = Instant::now();
        let r = f();
        self.phases.push((name.to_string(), start.elapsed().as_secs_f64()));
        r
    }

    /// Adds a phase timed elsewhere.
    pub fn push(&mut self, name: &str, seconds: f64) {
        self.phases.push((name.to_string(), seconds));
    }
}

/// Where a preprocess result came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    Built,
    Loaded,
}

/// What became of a render's photon map.
#[derive(Clone, Debug, PartialEq)]
pub struct PhotonMapReport {
    pub source: Source,
    /// The file it was loaded from.
    pub file: Option<PathBuf>,
    /// The file it was saved to.
    pub saved: Option<PathBuf>,
    pub photons: u64,
    pub radiance_photons: u64,
    pub caustic_photons: u64,
}

/// What became of a render's cache (far-field samples or irradiance records).
#[derive(Clone, Debug, PartialEq)]
pub struct CacheReport {
    pub source: Source,
    pub file: Option<PathBuf>,
    pub saved: Option<PathBuf>,
    pub entries: CacheEntries,
}

/// What a cache holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CacheEntries {
    /// Far-field samples (`decomp`).
    Samples(u64),
    /// Irradiance records (`irrcache`).
    Records(u64),
}
